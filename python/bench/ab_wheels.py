"""Benchmark: two builds of footstrike in one process, called alternately, for an A/B of a
change on a machine whose speed drifts.

    python python/bench/ab_wheels.py A.whl B.whl [--n 100000] [--calls 200]

Each wheel is unpacked into a temporary directory with its package renamed (``footstrike_a``,
``footstrike_b``; the package imports its native module relatively, so both load side by
side), then ``evaluate`` of each is called in turn on the same N random touchdowns (those of
``bench_evaluate.py``), ``--calls`` times each, and the time per touchdown printed at the
minimum, p10, p50 and p90 of the calls, with B's p50 over A's. Alternating call by call puts
both under the same drift, which separate runs minutes apart do not. Not a test: nothing is
asserted. ``RAYON_NUM_THREADS=1`` limits both to one core.
"""

from __future__ import annotations

import argparse
import importlib
import sys
import tempfile
import time
import zipfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_evaluate import touchdowns  # noqa: E402


def unpack(wheel: str, name: str, into: Path):
    """The wheel's package, importable as `name`."""
    with zipfile.ZipFile(wheel) as z:
        for member in z.namelist():
            if member.startswith("footstrike/"):
                target = into / name / member[len("footstrike/") :]
                target.parent.mkdir(parents=True, exist_ok=True)
                target.write_bytes(z.read(member))
    return importlib.import_module(name)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("a", help="wheel A (the baseline)")
    ap.add_argument("b", help="wheel B")
    ap.add_argument("--n", type=int, default=100_000)
    ap.add_argument("--calls", type=int, default=200)
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        sys.path.insert(0, tmp)
        builds = {
            "A": unpack(args.a, "footstrike_a", Path(tmp)),
            "B": unpack(args.b, "footstrike_b", Path(tmp)),
        }
        q, qdot, s = touchdowns(args.n)
        times: dict[str, list[float]] = {k: [] for k in builds}
        for fs in builds.values():
            fs.evaluate(q, qdot, s)  # warm-up: thread pool, page faults
        for _ in range(args.calls):
            for k, fs in builds.items():
                t = time.perf_counter()
                fs.evaluate(q, qdot, s)
                times[k].append(time.perf_counter() - t)
    p50 = {}
    for k, v in times.items():
        v.sort()
        at = {p: v[int(p * (len(v) - 1))] / args.n * 1e9 for p in (0.0, 0.1, 0.5, 0.9)}
        p50[k] = at[0.5]
        print(
            f"{k} ({[args.a, args.b][k == 'B']}): ns per touchdown, "
            f"min {at[0.0]:.1f}  p10 {at[0.1]:.1f}  p50 {at[0.5]:.1f}  p90 {at[0.9]:.1f}"
        )
    print(f"B / A at p50: {p50['B'] / p50['A']:.3f}  ({args.calls} calls each, N = {args.n})")


if __name__ == "__main__":
    main()
