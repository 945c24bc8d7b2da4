"""A minimal reader of the tab-separated TRC marker files of the committed trials, for the
tests that compare what a peer receives with the file (not a general TRC reader)."""

from __future__ import annotations

import math
from pathlib import Path


def read_trc(path: str | Path) -> tuple[list[str], list[float], list[list[float]], str]:
    """Marker names, frame times, each frame's coordinates ``[x0, y0, z0, x1, ...]`` in file
    units (NaN where empty, also for cells missing at the end of a line) and the unit."""
    lines = Path(path).read_text().splitlines()
    header = dict(zip(lines[1].split("\t"), lines[2].split("\t")))
    names = [n for n in lines[3].split("\t")[2:] if n.strip()]
    times, frames = [], []
    for line in lines[5:]:
        cells = line.split("\t")
        if len(cells) < 2 or not cells[0].strip():
            continue
        times.append(float(cells[1]))
        cells = cells[2 : 2 + 3 * len(names)]
        cells += [""] * (3 * len(names) - len(cells))
        frames.append([float(c) if c.strip() else math.nan for c in cells])
    return names, times, frames, header["Units"].strip()
