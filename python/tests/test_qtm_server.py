"""Our QTM real-time server (`footstrike-qtm-server`) read by Qualisys's own Python client,
``qtm_rt`` (PyPI ``qtm-rt``): it connects, negotiates the protocol version, reads the
parameters (3D labels, force plates) and streams 3D and force frames, whose contents equal
the trial's files, read here on their own (TRC and MOT text, not through footstrike).
"""

from __future__ import annotations

import asyncio
import math
import os
import subprocess
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10: the same parser, as the package tomli
    import tomli as tomllib

if os.environ.get("CI"):
    import qtm_rt  # .ci/run installs it: a skip there would hide the check
else:
    qtm_rt = pytest.importorskip("qtm_rt")

from trc import read_trc  # noqa: E402

REPO = Path(__file__).resolve().parents[2]
TRIAL = REPO / "data/gait/opensim-rajagopal-running/run4.toml"


def read_mot(path: Path) -> dict[str, list[float]]:
    lines = path.read_text().splitlines()
    end = next(i for i, l in enumerate(lines) if l.strip().lower() == "endheader")
    names = lines[end + 1].split()
    columns: dict[str, list[float]] = {n: [] for n in names}
    for line in lines[end + 2 :]:
        if line.strip():
            for n, v in zip(names, line.split()):
                columns[n].append(float(v))
    return columns


class Server:
    """``footstrike-qtm-server TRIAL --listen 127.0.0.1:0 --as-fast-as-possible [args]``."""

    def __init__(self, binary: Path, args: list[str]) -> None:
        self.process = subprocess.Popen(
            [str(binary), str(TRIAL), "--listen", "127.0.0.1:0", "--as-fast-as-possible", *args],
            stdin=subprocess.DEVNULL,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        assert self.process.stdout is not None
        line = self.process.stdout.readline().strip()
        assert line, self.process.stderr.read() if self.process.stderr else "no address"
        self.host, port = line.rsplit(":", 1)
        self.port = int(port)

    def close(self) -> None:
        if self.process.poll() is None:
            self.process.kill()
        self.process.wait(timeout=30)


@pytest.fixture
def server(qtm_server_bin: Path):
    s = Server(qtm_server_bin, [])
    yield s
    s.close()


def stream(server: Server, frames_wanted: int):
    async def main():
        conn = await qtm_rt.connect(server.host, port=server.port, version="1.24", timeout=30)
        assert conn is not None, "qtm_rt could not connect (or the version was refused)"
        xml = await conn.get_parameters(parameters=["general", "3d", "force"])
        frames = []
        done = asyncio.Event()

        def on_packet(packet):
            _, markers = packet.get_3d_markers()
            _, forces = packet.get_force()
            frames.append((packet.framenumber, packet.timestamp, markers, forces))
            if len(frames) >= frames_wanted:
                done.set()

        await conn.stream_frames(components=["3d", "force"], on_packet=on_packet)
        await asyncio.wait_for(done.wait(), timeout=60)
        await conn.stream_frames_stop()
        conn.disconnect()
        return xml, frames

    return asyncio.run(main())


def test_qtm_rt_reads_parameters_and_frames_equal_to_the_files(server: Server) -> None:
    manifest = tomllib.loads(TRIAL.read_text())
    names, times, trc, unit = read_trc(TRIAL.parent / manifest["markers"]["file"])
    mm = {"mm": 1.0, "m": 1000.0}[unit]
    mot = read_mot(TRIAL.parent / manifest["forces"]["file"])
    n = 200
    xml, frames = stream(server, n)

    root = ET.fromstring(xml)
    assert root.tag == "QTM_Parameters_Ver_1.24"
    assert float(root.find("General/Frequency").text) == 100.0
    three_d = root.find("The_3D")
    labels = [l.find("Name").text for l in three_d.findall("Label")]
    assert labels == names
    assert int(three_d.find("Labels").text) == len(names)
    assert three_d.find("AxisUpwards").text == manifest["axes"]["up"]
    plates = root.find("Force").findall("Plate")
    assert len(plates) == len(manifest["forces"]["plates"])
    mot_rate = round(1.0 / (mot["time"][1] - mot["time"][0]))
    assert [float(p.find("Frequency").text) for p in plates] == [mot_rate] * len(plates)

    assert len(frames) >= n
    samples: dict[int, list] = {}
    for i, (number, timestamp, markers, forces) in enumerate(frames[:n]):
        assert number == i + 1
        assert abs(timestamp - times[i] * 1e6) <= 1.0
        assert len(markers) == len(names)
        for k, got in enumerate(markers):
            want = trc[i][3 * k : 3 * k + 3]
            for g, w in zip((got.x, got.y, got.z), want):
                if math.isnan(w):
                    assert math.isnan(g)
                else:
                    assert abs(g - w * mm) <= 1e-3 * max(1.0, abs(w * mm) / 1000.0)
        for plate, force_list in forces:
            got = samples.setdefault(plate.id, [])
            first = round(mot["time"][0] * mot_rate)
            assert plate.force_number == first + len(got), "force numbers run on without gaps"
            got.extend(force_list)
    assert sorted(samples) == [1, 2]
    for k, spec in enumerate(manifest["forces"]["plates"]):
        got = samples[k + 1]
        # Every sample up to the last frame's time, in order.
        assert len(got) >= (n - 1) * mot_rate // 100
        fx, fy, fz = (mot[c] for c in spec["force"])
        px, py, pz = (mot[c] for c in spec["cop"])
        for j, s in enumerate(got):
            for g, w in zip((s.x, s.y, s.z), (fx[j], fy[j], fz[j])):
                assert abs(g - w) <= 1e-6 * max(1.0, abs(w)), (k, j)
            up = fy[j]  # the manifest's up is +Y
            if up >= 20.0:  # loaded (detection.off_n): the centre of pressure, in mm
                for g, w in zip((s.x_a, s.y_a, s.z_a), (px[j], py[j], pz[j])):
                    assert abs(g - w * 1000.0) <= 1e-2, (k, j)
            else:
                assert math.isnan(s.x_a)


def test_qtm_rt_is_refused_a_version_the_server_does_not_speak(qtm_server_bin: Path) -> None:
    s = Server(qtm_server_bin, ["--max-version", "1.10"])
    try:

        async def main():
            return await qtm_rt.connect(s.host, port=s.port, version="1.24", timeout=10)

        assert asyncio.run(main()) is None
    finally:
        s.close()
