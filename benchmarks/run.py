"""Benchmark of formation-lab: the figures P1-P6 of the performance issue, and a peer.

Run ``python benchmarks/run.py`` (``make bench``); it prints a table and writes
``benchmarks/results.json``. Every figure is the median of at least five runs, with the
minimum and maximum beside it, and every ratio is taken between figures measured in the same
run, on the same machine, one after the other (the machine may be shared: the load average
is recorded). ``--quick`` takes fewer runs, for trying the script out.

What is measured
----------------
P1  Wall time of ``formation_lib.simulate`` for the paper's scenario (30 s, 3001 samples,
    2 robots) in each mode: the fast engine (the default) and the reference loop, and their
    ratio ("what the compiled engine bought"). Goal: cooperative <= 50 ms.
P2  Detection cost per sample late in the run over its cost in the first 100 samples after
    the first detection, replaying the cooperative run's range points into the fast
    engine's point store (the same code as in the loop, tested to give the run's
    estimates). The reference store (NumPy, also a hull) and a store without the hull
    reduction (all points, all pairs) are measured alike. Goal: <= 1.5.
P3  The heuristic on 10^4 points: all pairs (``formation_lib.heuristic_ellipse``) over hull
    plus rotating calipers (``formation_lib.engine.heuristic_ellipse``), on the stored points
    of a cooperative run, on uniform random points and, as the worst case for a hull, on
    points on a circle (every point is a hull vertex). Goal: >= 100x.
P4  Monte Carlo throughput: the paper's cooperative scenario with the studies' random
    initial conditions (``formation_lib.studies.montecarlo``), full 30 s runs, through
    ``formation_lib.simulate_many`` on all cores with full results back: its default
    (threads, for the fast engine), a process pool (started inside the timing), a process
    pool returning reduced results, and one process. Each also as CPU time per run, which
    says what idle cores would give on a shared machine. Goal: >= 200 runs/s.
P5  Slider round trip of notebook 05_interactive: ``FormationExplorer.update`` (simulate and
    redraw, PNG bytes ready) after a change of sigma. Goal: <= 150 ms.
P6  Cold start: a new Python process that imports formation_lib and simulates the paper's
    cooperative scenario, wall time of the whole process: with the compiled kernels in the
    disk cache, and the first run ever on a machine (an empty numba cache: compiling).
    Goal: <= 3 s.
Peer IR-SIM 2.12 (optional: ``pip install ir-sim==2.12.0`` into this environment or another,
    passed with ``--peer-python``): the same world and run, headless; its time per run and
    per step, and its ratio to our P1 cooperative run.

What each choice buys (the figures are in results.json)
-------------------------------------------------------
* The closed loop compiled with numba (formation_lib/_fast.py) instead of NumPy calls on
  arrays of two robots: the "reference loop" rows of P1, two orders of magnitude; the
  compiler's price is P6's first run on a machine, paid once (on-disk cache).
* The point store reduced to its convex hull: P2's "all points kept" row, whose cost grows
  with the square of the points, against a cost that follows the hull's size (bounded by
  the leader's shape) and not the run's length.
* The hull rebuilt by merging its two sorted chains with the new points (linear) and the
  farthest pair by rotating calipers with a tie filter (instead of all pairs): P3.
* Threads for the fast engine's Monte Carlo runs, since its loop releases the GIL: P4's
  "processes" row pays about 5 ms of CPU a run to pickle and move each 1 MB result.
"""

from __future__ import annotations

import argparse
import copy
import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
import warnings
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

import formation_lib as fl
from formation_lib import engine, scenarios
from formation_lib.detection import PointStore

HERE = Path(__file__).resolve().parent
GOALS = {"P1": 0.050, "P2": 1.5, "P3": 100.0, "P4": 200.0, "P5": 0.150, "P6": 3.0}


def stats(samples) -> dict:
    """Median, min, max and count of a list of numbers."""
    s = [float(x) for x in samples]
    return {"median": statistics.median(s), "min": min(s), "max": max(s), "n": len(s)}


def timed(fn, repeats: int, warmup: int = 1) -> dict:
    """Wall time of ``fn()`` [s], ``repeats`` times after ``warmup`` untimed calls."""
    for _ in range(warmup):
        fn()
    out = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        out.append(time.perf_counter() - t0)
    return stats(out)


def ratio(a: dict, b: dict) -> float:
    return a["median"] / b["median"]


# --------------------------------------------------------------------------- P1


def p1(reps):
    out = {}
    for mode in ("exact", "separate", "cooperative"):
        sc = scenarios.paper(mode)
        fast = timed(lambda sc=sc: fl.simulate(sc), max(reps, 9))
        ref = timed(lambda sc=sc: fl.simulate(sc, engine="reference"), reps, warmup=0)
        out[mode] = {"fast": fast, "reference": ref, "speedup": ratio(ref, fast)}
    return out


# --------------------------------------------------------------------------- P2


def _all_points_store(result, upto):
    """The run's stored points without any reduction, after sample ``upto``, carried."""
    sc = result.scenario
    hits = engine.recorded_hits(result)
    carry = engine.carry_of(engine.leader_trajectory(sc), sc.dt)
    pts = np.empty((0, 2))
    for k in range(upto + 1):
        new = hits[k][np.isfinite(hits[k]).all(axis=1)]
        pts = np.vstack([pts, new])
        if k == upto:
            break
        c, s = np.cos(carry[k, 2]), np.sin(carry[k, 2])
        rel = pts - result.estimate[k, 0]
        pts = np.column_stack([c * rel[:, 0] - s * rel[:, 1], s * rel[:, 0] + c * rel[:, 1]])
        pts = pts + result.estimate[k, 0] + carry[k, :2]
    return pts


def _time_store_window(make_state, feed, reps):
    """Per-sample time of feeding a window, each repeat from a fresh copy of the state."""
    out = []
    for _ in range(reps + 1):
        state = make_state()
        t0 = time.perf_counter()
        n = feed(state)
        out.append((time.perf_counter() - t0) / n)
    return stats(out[1:])


def p2(reps):
    sc = scenarios.paper("cooperative")
    r = fl.simulate(sc)
    hits = engine.recorded_hits(r)
    carry = engine.carry_of(engine.leader_trajectory(sc), sc.dt)
    T = len(r.t)
    k0 = int(np.argmax(np.isfinite(r.ellipse[:, 0, 0])))  # first detection
    first, last = slice(k0, k0 + 100), slice(T - 100, T)
    guess = r.estimate[0, 0]

    def fast_state(upto):
        rep = engine.DetectionReplay(sc, guess)
        rep.run(hits[:upto], carry[:upto])
        return rep

    start_state, end_state = fast_state(first.start), fast_state(last.start)
    fast = {}
    for name, sl, st in (("first", first, start_state), ("end", last, end_state)):
        fast[name] = _time_store_window(
            lambda st=st: st.copy(), lambda s, sl=sl: len(s.run(hits[sl], carry[sl])), max(reps, 20)
        )
    fast["hull_size_end"] = end_state.hull_size
    # The same store at the end of a run twice as long: the cost follows the hull, not time.
    r60 = fl.simulate(scenarios.paper("cooperative", duration=60.0))
    h60 = engine.recorded_hits(r60)
    c60 = engine.carry_of(engine.leader_trajectory(r60.scenario), sc.dt)
    T60 = len(r60.t)
    st60 = engine.DetectionReplay(sc, guess)
    st60.run(h60[: T60 - 100], c60[: T60 - 100])
    fast["end_60s"] = _time_store_window(
        lambda: st60.copy(), lambda s: len(s.run(h60[T60 - 100 :], c60[T60 - 100 :])), max(reps, 20)
    )
    fast["hull_size_end_60s"] = st60.hull_size
    fast["points_end_60s"] = int(r60.n_points[-1, 0])

    def ref_state(upto):
        store, est = PointStore(), guess.copy()
        for k in range(upto):
            if store.add(hits[k]) and store.ready:
                est = np.array(store.ellipse().center)
            store.carry(est, carry[k, :2], float(carry[k, 2]))
            est = est + carry[k, :2]
        return store, est

    def ref_feed(state, sl):
        store, est = state
        for k in range(sl.start, sl.stop):
            if store.add(hits[k]) and store.ready:
                est = np.array(store.ellipse().center)
            store.carry(est, carry[k, :2], float(carry[k, 2]))
            est = est + carry[k, :2]
        return sl.stop - sl.start

    ref = {}
    for name, sl in (("first", first), ("end", last)):
        base = ref_state(sl.start)
        ref[name] = _time_store_window(
            lambda base=base: copy.deepcopy(base), lambda s, sl=sl: ref_feed(s, sl), reps
        )

    # Without the hull: every stored point, all pairs, at one sample of each window.
    naive = {}
    for name, k in (("first", first.start + 50), ("end", T - 1)):
        pts = _all_points_store(r, k)
        naive[name] = timed(lambda pts=pts: fl.heuristic_ellipse(pts), reps, warmup=0)
        naive[name + "_points"] = len(pts)
    return {
        "window_first": [first.start, first.stop],
        "window_end": [last.start, last.stop],
        "fast": {
            **fast,
            "ratio": ratio(fast["end"], fast["first"]),
            "ratio_60s": ratio(fast["end_60s"], fast["first"]),
        },
        "reference": {**ref, "ratio": ratio(ref["end"], ref["first"])},
        "all_points_pairwise": {**naive, "ratio": ratio(naive["end"], naive["first"])},
    }


# --------------------------------------------------------------------------- P3


def p3(reps):
    rng = np.random.default_rng(3)
    long_run = fl.simulate(scenarios.paper("cooperative", duration=60.0))
    k = int(np.searchsorted(long_run.n_points[:, 0], 10_000))
    stored = _all_points_store(long_run, k)[:10_000]
    th = rng.uniform(0.0, 2.0 * np.pi, 10_000)
    sets = {
        "stored points of a cooperative run": stored,
        "uniform in a square": rng.uniform(-0.1, 0.1, (10_000, 2)),
        "on a circle (worst case: all on the hull)": 0.1 * np.column_stack([np.cos(th), np.sin(th)]),
    }
    out = {}
    for name, pts in sets.items():
        pair = timed(lambda pts=pts: fl.heuristic_ellipse(pts), reps, warmup=0)
        fast = timed(lambda pts=pts: engine.heuristic_ellipse(pts), max(reps, 9))
        same = fl.heuristic_ellipse(pts).center == engine.heuristic_ellipse(pts).center
        hull = len(engine._fast().convex_hull(np.ascontiguousarray(pts)))
        out[name] = {
            "pairwise": pair,
            "fast": fast,
            "ratio": ratio(pair, fast),
            "same_pair": same,
            "hull": hull,
        }
    return out


# --------------------------------------------------------------------------- P4


def _final_errors(result):
    return result.steady_state_error()


def p4(reps, n_runs):
    from formation_lib.studies.montecarlo import random_scenarios

    runs = random_scenarios(n_runs, base=scenarios.paper("cooperative"))
    out = {"runs": n_runs, "cores": os.cpu_count()}

    def rate(fn, repeats, count):
        t = timed(fn, repeats, warmup=0)
        # CPU time of one more pass (this process, its threads and its workers): what idle
        # cores would turn into runs per second, whatever else the machine is doing.
        t0 = os.times()
        fn()
        t1 = os.times()
        cpu = sum(t1[i] - t0[i] for i in range(4)) / count
        return {
            "runs_per_s": count / t["median"],
            "min": count / t["max"],
            "max": count / t["min"],
            "n": t["n"],
            "cpu_per_run_s": cpu,
            "idle_cores_runs_per_s": (os.cpu_count() or 1) / cpu,
        }

    def pool_run(**kw):  # a process pool started (and its start-up paid) inside the timing
        with ProcessPoolExecutor(os.cpu_count()) as pool:
            return fl.simulate_many(runs, executor=pool, warn=False, **kw)

    fl.simulate(runs[0])  # kernels loaded before the pool forks
    out["default: threads"] = rate(lambda: fl.simulate_many(runs, warn=False), reps, n_runs)
    out["processes"] = rate(pool_run, reps, n_runs)
    out["processes, reduced"] = rate(lambda: pool_run(reduce=_final_errors), reps, n_runs)
    few = runs[: max(20, n_runs // 10)]
    out["one process"] = rate(lambda: [fl.simulate(sc, warn=False) for sc in few], reps, len(few))
    return out


# --------------------------------------------------------------------------- P5


def p5(reps):
    try:
        from formation_lib.view.interactive import FormationExplorer
    except ImportError:
        FormationExplorer = None
    if FormationExplorer is not None:
        ex = FormationExplorer()
        values = [0.05 * (1.0 + 0.02 * (j % 2)) for j in range(max(reps, 9) + 1)]
        it = iter(values)
        t = timed(lambda: ex.update(sigma=next(it)), max(reps, 9))
        parts = ex.timings[-max(reps, 9) :]
        return {
            "what": "FormationExplorer.update(sigma=...): simulate, redraw, PNG",
            "round_trip": t,
            "simulate": stats([p.simulate for p in parts]),
            "draw": stats([p.draw for p in parts]),
        }
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from formation_lib.view.plotting import plot_errors, plot_trajectory

    fig = plt.figure(figsize=(10, 4.6))
    axes = fig.subplots(1, 3)

    def round_trip():
        r = fl.simulate(scenarios.paper("cooperative"))
        for ax in axes:
            ax.clear()
        plot_trajectory(r, axes[0])
        plot_errors(r, axes[1:])
        fig.canvas.draw()

    return {
        "what": "simulate + plot_trajectory + plot_errors on a reused Agg figure",
        "round_trip": timed(round_trip, reps),
    }


# --------------------------------------------------------------------------- P6

COLD = "import formation_lib; from formation_lib import scenarios; formation_lib.simulate(scenarios.paper())"


def _process(env=None):
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-c", COLD], check=True, env=env, capture_output=True)
    return time.perf_counter() - t0


def p6(reps, first_reps):
    subprocess.run([sys.executable, "-c", COLD], check=True, capture_output=True)  # fill the cache
    cached = stats([_process() for _ in range(reps)])
    first = []
    for _ in range(first_reps):
        with tempfile.TemporaryDirectory() as cache:
            first.append(_process({**os.environ, "NUMBA_CACHE_DIR": cache}))
    bare = "import sys; sys.exit(0)"
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-c", bare], check=True)
    python = time.perf_counter() - t0
    ref = []
    for _ in range(reps):
        t0 = time.perf_counter()
        subprocess.run(
            [
                sys.executable,
                "-c",
                COLD.replace("scenarios.paper())", "scenarios.paper(), engine='reference')"),
            ],
            check=True,
            capture_output=True,
        )
        ref.append(time.perf_counter() - t0)
    return {
        "cached": cached,
        "first_ever": stats(first),
        "reference_engine": stats(ref),
        "bare_python": python,
    }


# --------------------------------------------------------------------------- peer


def peer(reps, python, ours):
    if python is None:
        try:
            import irsim  # noqa: F401

            python = sys.executable
        except ImportError:
            return {"skipped": "IR-SIM is not installed here: pip install ir-sim==2.12.0, or --peer-python"}
    sc = scenarios.paper("cooperative")
    r = fl.simulate(sc)
    lead = engine.leader_trajectory(sc)
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "commands.npz"
        np.savez(
            path,
            dt=sc.dt,
            leader_cmd=np.column_stack([lead.v, lead.omega]),
            robot_cmd=np.stack([r.v, r.omega], axis=-1),
            poses0=np.asarray(sc.initial_poses),
            leader0=np.asarray(sc.leader.start_pose),
            side=sc.leader.side,
            radius=sc.robot.radius,
            max_range=sc.sensors.max_range,
        )
        env = {**os.environ, "MPLBACKEND": "Agg"}
        done = subprocess.run(
            [python, str(HERE / "peer_irsim.py"), str(path), str(reps)],
            capture_output=True,
            text=True,
            env=env,
        )
    if done.returncode != 0:
        return {"skipped": "IR-SIM failed: " + done.stderr.strip().splitlines()[-1]}
    data = json.loads(done.stdout.strip().splitlines()[-1])
    run = stats(data["seconds"])
    return {
        "version": data["version"],
        "run": run,
        "ms_per_step": 1e3 * run["median"] / data["steps"],
        "ratio_to_fast": run["median"] / ours["fast"]["median"],
        "ratio_to_reference": run["median"] / ours["reference"]["median"],
    }


# --------------------------------------------------------------------------- report


def table(res) -> str:
    """The Markdown table of the README."""

    def ms(s):
        return f"{1e3 * s['median']:.1f} ms ({1e3 * s['min']:.1f}-{1e3 * s['max']:.1f})"

    def met(ok):
        return "met" if ok else "**missed**"

    rows = ["| figure | what | measured: median (min-max) | goal | |", "| --- | --- | --- | --- | --- |"]
    P1 = res["P1"]
    for mode in ("exact", "separate", "cooperative"):
        f = P1[mode]
        goal = "≤ 50 ms" if mode == "cooperative" else ""
        ok = met(f["fast"]["median"] <= GOALS["P1"]) if mode == "cooperative" else ""
        rows.append(f"| P1 | one paper run, {mode} | {ms(f['fast'])} | {goal} | {ok} |")
    for mode in ("exact", "separate", "cooperative"):
        f = P1[mode]
        speed = f"fast engine {f['speedup']:.0f}× faster"
        rows.append(f"| P1 | reference loop, {mode} | {ms(f['reference'])}: {speed} | | |")
    P2 = res["P2"]
    f = P2["fast"]
    rows.append(
        f"| P2 | detection per sample, end ÷ first 100 | {f['ratio']:.2f} "
        f"({1e6 * f['end']['median']:.2f} µs ÷ {1e6 * f['first']['median']:.2f} µs; hull of "
        f"{f['hull_size_end']} vertices) | ≤ 1.5 | {met(f['ratio'] <= GOALS['P2'])} |"
    )
    rows.append(
        f"| P2 | same, end of a 60 s run ({f['points_end_60s']} points, hull {f['hull_size_end_60s']}) "
        f"÷ first 100 | {f['ratio_60s']:.2f} ({1e6 * f['end_60s']['median']:.2f} µs) | ≤ 1.5 | "
        f"{met(f['ratio_60s'] <= GOALS['P2'])} |"
    )
    g = P2["reference"]
    rows.append(
        f"| P2 | same, reference store (NumPy hull) | {g['ratio']:.2f} "
        f"({1e6 * g['end']['median']:.0f} µs ÷ {1e6 * g['first']['median']:.0f} µs) | | |"
    )
    h = P2["all_points_pairwise"]
    rows.append(
        f"| P2 | same, all points kept, all pairs | {h['ratio']:.0f} "
        f"({ms(h['end'])} at {h['end_points']} points ÷ {ms(h['first'])} at {h['first_points']}) | | |"
    )
    for name, v in res["P3"].items():
        rows.append(
            f"| P3 | heuristic at 10⁴ points, {name} (hull {v['hull']}) | {v['ratio']:.0f}× "
            f"({ms(v['pairwise'])} ÷ {ms(v['fast'])}) | ≥ 100× | {met(v['ratio'] >= GOALS['P3'])} |"
        )
    P4 = res["P4"]
    for name in ("default: threads", "processes", "processes, reduced", "one process"):
        v = P4[name]
        first = name.startswith("default")
        goal, ok = ("≥ 200 runs/s", met(v["runs_per_s"] >= GOALS["P4"])) if first else ("", "")
        rate = f"{v['runs_per_s']:.0f} runs/s ({v['min']:.0f}-{v['max']:.0f}); "
        rate += f"CPU {1e3 * v['cpu_per_run_s']:.1f} ms a run"
        if name != "one process":
            rate += f": {v['idle_cores_runs_per_s']:.0f} runs/s on {P4['cores']} idle cores"
        rows.append(f"| P4 | Monte Carlo, {P4['runs']} runs, {name} | {rate} | {goal} | {ok} |")
    P5 = res["P5"]
    rows.append(
        f"| P5 | slider round trip: {P5['what']} | {ms(P5['round_trip'])} | ≤ 150 ms | "
        f"{met(P5['round_trip']['median'] <= GOALS['P5'])} |"
    )
    if "simulate" in P5:
        rows.append(f"| P5 | of which simulate / draw | {ms(P5['simulate'])} / {ms(P5['draw'])} | | |")
    P6 = res["P6"]
    s = P6["cached"]
    rows.append(
        f"| P6 | cold start, kernels cached | {s['median']:.2f} s ({s['min']:.2f}-{s['max']:.2f}) | ≤ 3 s | "
        f"{met(s['median'] <= GOALS['P6'])} |"
    )
    s = P6["first_ever"]
    rows.append(
        f"| P6 | cold start, first ever (compiling) | {s['median']:.1f} s ({s['min']:.1f}-{s['max']:.1f}) "
        f"| ≤ 3 s | {met(s['median'] <= GOALS['P6'])} |"
    )
    s = P6["reference_engine"]
    rows.append(f"| P6 | cold start, reference engine (no numba) | {s['median']:.2f} s | | |")
    pe = res["peer"]
    if "skipped" in pe:
        rows.append(f"| peer | IR-SIM | {pe['skipped']} | | |")
    else:
        rows.append(
            f"| peer | IR-SIM {pe['version']}, same world and run, headless | "
            f"{pe['run']['median']:.2f} s a run, {pe['ms_per_step']:.2f} ms a step: our fast engine "
            f"{pe['ratio_to_fast']:.0f}× faster; our reference loop takes "
            f"{1 / pe['ratio_to_reference']:.1f}× its time | | |"
        )
    return "\n".join(rows)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--quick", action="store_true", help="fewer runs (to try the script out)")
    p.add_argument("--peer-python", help="a Python with ir-sim installed (default: this one, if it has it)")
    p.add_argument("--out", default=str(HERE / "results.json"), help="where to write the results")
    args = p.parse_args(argv)
    reps = 2 if args.quick else 5
    warnings.simplefilter("ignore", fl.FeasibilityWarning)
    res = {
        "machine": {
            "cpus": os.cpu_count(),
            "python": platform.python_version(),
            "numpy": np.__version__,
            "numba": __import__("numba").__version__,
            "load_average_before": list(os.getloadavg()),
        },
        "runs_per_figure": reps,
    }
    steps = [
        ("P1", lambda: p1(reps)),
        ("P2", lambda: p2(reps)),
        ("P3", lambda: p3(reps)),
        ("P4", lambda: p4(reps, 100 if args.quick else 400)),
        ("P5", lambda: p5(reps)),
        ("P6", lambda: p6(reps, 1 if args.quick else reps)),
        ("peer", lambda: peer(reps, args.peer_python, res["P1"]["cooperative"])),
    ]
    for name, fn in steps:
        t0 = time.perf_counter()
        print(f"measuring {name} ...", end=" ", flush=True)
        res[name] = fn()
        print(f"{time.perf_counter() - t0:.0f} s", flush=True)
    res["machine"]["load_average_after"] = list(os.getloadavg())
    res["table"] = table(res)
    print()
    print(res["table"])
    load = res["machine"]
    print(f"\nload average before {load['load_average_before']}, after {load['load_average_after']}")
    out = Path(args.out)
    fd, tmp = tempfile.mkstemp(dir=out.parent, prefix=f".{out.name}.", suffix=".tmp")
    with os.fdopen(fd, "w") as fh:
        json.dump(res, fh, indent=2, sort_keys=True)
        fh.write("\n")
    os.replace(tmp, out)
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
