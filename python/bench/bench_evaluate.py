"""Benchmark: footstrike.evaluate against a straightforward numpy implementation of the same
equations (numpy_model.py), on N random touchdowns (default 100 000).

    python python/bench/bench_evaluate.py [--n 100000] [--repeat 7]

Prints the best wall time of each over ``--repeat`` runs, per touchdown, and the ratio; then
the ratio paired round by round (``--rounds`` rounds, each as many footstrike calls as take
about one numpy call, one numpy call, the footstrike calls again and numpy again; the ratio
of the mean times), so that both sides of each ratio are averaged over the same stretch of a
machine whose speed drifts; and the same numpy code
called once per touchdown (``--loop-n`` of them) for comparison. Not a test: nothing is
asserted. ``RAYON_NUM_THREADS=1`` limits footstrike to one core.
"""

from __future__ import annotations

import argparse
import os
import platform
import sys
import time
from pathlib import Path

import numpy as np

import footstrike

sys.path.insert(0, str(Path(__file__).resolve().parent))
import numpy_model  # noqa: E402


def touchdowns(n: int, seed: int = 1) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    q = np.column_stack(
        [
            rng.uniform(-0.3, 0.3, n),
            rng.uniform(-0.05, 0.05, n),
            rng.uniform(-0.5, 0.5, n),
            rng.uniform(-0.7, 0.7, n),
            rng.uniform(-0.7, 0.7, n),
        ]
    )
    qdot = rng.normal(0.0, [2.0, 1.5, 5.0, 5.0, 5.0], (n, 5))
    return q, qdot, rng.uniform(0.0, 1.0, n)


def best(f, repeat: int) -> float:
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        f()
        times.append(time.perf_counter() - t)
    return min(times)


def timed(f) -> float:
    t = time.perf_counter()
    f()
    return time.perf_counter() - t


def paired_ratios(fs, np_, rounds: int, calls: int) -> list[float]:
    """Per round: `calls` calls of fs, one of np_, again `calls` of fs and one of np_; the
    ratio of np_'s mean time to fs's. With `calls` chosen so that both take about as long,
    each ratio compares the two over the same stretch of time, their noise alike."""
    def repeated():
        for _ in range(calls):
            fs()  # each result dropped before the next call, as in a loop over trials

    ratios = []
    for _ in range(rounds):
        a = timed(repeated)
        b = timed(np_)
        c = timed(repeated)
        d = timed(np_)
        ratios.append(((b + d) / 2) / ((a + c) / (2 * calls)))
    return ratios


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=100_000)
    ap.add_argument("--repeat", type=int, default=7)
    ap.add_argument("--rounds", type=int, default=10, help="paired rounds (0: skip them)")
    ap.add_argument(
        "--loop-n",
        type=int,
        default=2000,
        help="touchdowns for the per-touchdown numpy loop (0: skip it)",
    )
    args = ap.parse_args()
    q, qdot, s = touchdowns(args.n)
    params = footstrike.Body().to_dict()

    # Warm-up (thread pool, page faults) and a check that both compute the same thing.
    ours = footstrike.evaluate(q, qdot, s)
    ref = numpy_model.evaluate(params, q, qdot, s)
    worst = max(
        float(np.max(np.abs(ours[k] - ref[k]) / np.maximum(np.abs(ref[k]), 1.0)))
        for k in footstrike.PAPER_RESULT_KEYS
    )

    t_fs = best(lambda: footstrike.evaluate(q, qdot, s), args.repeat)
    t_np = best(lambda: numpy_model.evaluate(params, q, qdot, s), max(3, args.repeat // 2))
    ratios = paired_ratios(
        lambda: footstrike.evaluate(q, qdot, s),
        lambda: numpy_model.evaluate(params, q, qdot, s),
        args.rounds,
        max(1, round(t_np / t_fs)),
    )
    n = args.n
    m = min(args.loop_n, n)
    if m > 0:
        # The same numpy code called once per touchdown, as a script over a list of steps would.
        rows = [(q[i : i + 1], qdot[i : i + 1], s[i : i + 1]) for i in range(m)]
        t_loop = best(lambda: [numpy_model.evaluate(params, *r) for r in rows], 3) / m
    print(f"python {platform.python_version()}, numpy {np.__version__}, footstrike {footstrike.__version__}")
    print(f"cores: {os.cpu_count()}, RAYON_NUM_THREADS={os.environ.get('RAYON_NUM_THREADS', '(all)')}")
    print(f"N = {n} touchdowns, largest relative difference footstrike vs numpy: {worst:.1e}")
    print(f"footstrike.evaluate  {t_fs * 1e3:9.2f} ms  {t_fs / n * 1e9:9.1f} ns per touchdown")
    print(f"numpy (eq. 2-13)     {t_np * 1e3:9.2f} ms  {t_np / n * 1e9:9.1f} ns per touchdown")
    print(f"ratio                {t_np / t_fs:9.1f} x")
    if ratios:
        ratios.sort()
        half = len(ratios) // 2
        median = ratios[half] if len(ratios) % 2 else (ratios[half - 1] + ratios[half]) / 2
        print(f"paired ratio of mean times over {len(ratios)} rounds: median {median:.1f} x, "
              f"lowest {ratios[0]:.1f} x, highest {ratios[-1]:.1f} x")
    if m > 0:
        print(f"numpy, one touchdown per call ({m} calls): {t_loop * 1e6:.1f} us per touchdown, "
              f"{t_loop / (t_fs / n):.0f} x footstrike.evaluate's time per touchdown")


if __name__ == "__main__":
    main()
