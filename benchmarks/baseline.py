"""The baseline of ``benchmarks/run.py``: the same figures measured on an earlier version.

``python benchmarks/baseline.py REPS`` imports whatever ``formation_lib`` is first on the
path (run.py puts an earlier commit's package there) and prints one JSON line: P1, one paper
run per mode, and P3, the public ``heuristic_ellipse`` and, where that version has one, the
compiled ``engine.heuristic_ellipse`` on the sets of :func:`point_sets`.

``python benchmarks/baseline.py serve`` is a timing server for interleaved measurements: each
line read, ``MODE DRIVE`` (a mode of the paper's scenario and a drive, or ``default``), is
answered by one line, the wall time [s] of one ``simulate`` of that scenario (the first call of
a scenario runs it once untimed, to compile). run.py starts one server on today's package and
one on an earlier commit's and asks them in turn, so that both see the same machine load.
"""

from __future__ import annotations

import json
import statistics
import sys
import time
import warnings

import numpy as np


def point_sets(n: int, seed: int = 3) -> dict:
    """The P3 sets of ``n`` points: uniform in a square, and on a circle (all on the hull)."""
    rng = np.random.default_rng(seed)
    th = rng.uniform(0.0, 2.0 * np.pi, n)
    return {
        "uniform in a square": rng.uniform(-0.1, 0.1, (n, 2)),
        "on a circle (worst case: all on the hull)": 0.1 * np.column_stack([np.cos(th), np.sin(th)]),
    }


def timed(fn, repeats: int, warmup: int = 1) -> dict:
    """Median, min, max and count of the wall time of ``fn()`` [s]."""
    for _ in range(warmup):
        fn()
    out = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        out.append(time.perf_counter() - t0)
    return {"median": statistics.median(out), "min": min(out), "max": max(out), "n": len(out)}


def main(reps: int) -> dict:
    import formation_lib as fl
    from formation_lib import scenarios

    warnings.simplefilter("ignore")
    out = {"P1": {}, "P3": {}, "version": getattr(fl, "__file__", "")}
    for mode in ("exact", "separate", "cooperative"):
        sc = scenarios.paper(mode)
        out["P1"][mode] = timed(lambda sc=sc: fl.simulate(sc), max(reps, 9))
    try:
        from formation_lib import engine

        fast = engine.heuristic_ellipse
    except ImportError:
        fast = None
    for name, pts in point_sets(10_000).items():
        row = {"public": timed(lambda pts=pts: fl.heuristic_ellipse(pts), min(reps, 3), warmup=0)}
        if fast is not None:
            row["compiled"] = timed(lambda pts=pts: fast(pts), reps)
        out["P3"][name] = row
    return out


def serve() -> None:
    import formation_lib as fl
    from formation_lib import scenarios

    warnings.simplefilter("ignore")
    made = {}
    for line in sys.stdin:
        mode, drive = line.split()
        if (mode, drive) not in made:
            robot = {} if drive == "default" else {"robot": fl.RobotParams(drive=drive)}
            made[mode, drive] = scenarios.paper(mode, **robot)
            fl.simulate(made[mode, drive])
        t0 = time.perf_counter()
        fl.simulate(made[mode, drive])
        print(time.perf_counter() - t0, flush=True)


if __name__ == "__main__":
    if sys.argv[1] == "serve":
        serve()
    else:
        print(json.dumps(main(int(sys.argv[1]))))
