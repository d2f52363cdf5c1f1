"""Benchmark of formation-lab: the figures P1-P6, O and F of the performance issues, and a peer.

Run ``python benchmarks/run.py`` (``make bench``); it prints a table and writes
``benchmarks/results.json``. Every figure is the median of at least five runs, with the
minimum and maximum beside it, and every ratio is taken between figures measured in the same
run, on the same machine, one after the other (the machine may be shared: the load average
is recorded). ``--quick`` takes fewer runs, for trying the script out. ``--only S,P5 --merge``
measures those figures again and writes them into the last ``results.json`` (the others kept,
each figure measured again named under ``remeasured`` with the machine's load then).

The baseline: the version before the model was written once (commit ``BASELINE``, its two
copies of the loop), extracted from git into ``.bench/`` and measured in the same run by
``benchmarks/baseline.py`` (P1 and P3), so each table row can be read against it.

What is measured
----------------
P1  Wall time of ``formation_lib.simulate`` for the paper's scenario (30 s, 3001 samples,
    2 robots) in each mode: compiled (the default), interpreted (``FORMATION_LAB_JIT=0``, in
    a process of its own), and the baseline's compiled engine. Goal: cooperative no slower
    than the baseline (aim: <= 3 ms).
P2  Detection cost per sample late in the run over its cost in the first 100 samples after
    the first detection, replaying the cooperative run's range points through the library's
    own store, ``formation_lib.PointStore`` (the loop's kernels, called from Python once a
    sample: the call's overhead is included). Goal: <= 1.5.
P3  ``formation_lib.heuristic_ellipse`` (hull, then rotating calipers) at 10^4 points, on the
    stored points of a cooperative run, uniform random points and points on a circle (every
    point a hull vertex), against the all-pairs oracle of ``tests/oracle.py`` and the
    baseline's public (all-pairs) function; and at 10^6 points. Goals: <= 10 ms at 10^4,
    <= 2 s at 10^6.
P4  Monte Carlo throughput: the paper's cooperative scenario with the studies' random
    initial conditions, full 30 s runs, through ``formation_lib.simulate_many`` with full
    results back: its default (threads), a process pool (started inside the timing), a
    process pool returning reduced results, and one process; each also as CPU time per run.
P5  Slider round trip of notebook 05_interactive: ``FormationExplorer.update`` (simulate and
    redraw, PNG bytes ready) after a change of sigma. Goal: <= 150 ms.
S   The sliders in Chromium (``benchmarks/browser.py``): notebook 05 served by JupyterLab and
    as the Voila app, the sigma slider pressed 20 times (15 with ``--quick``), each press timed
    in the page from the key to the new pictures shown; median, min and max, the first press
    apart, and the kernel's own time of the same updates. Goal: <= 150 ms. Skipped without
    Chromium and playwright. Its table is written to ``benchmarks/sliders.md``, which
    ``benchmarks/README.md`` includes.
P6  Cold start: a new Python process that imports formation_lib and simulates the paper's
    cooperative scenario: with the compiled kernels in the disk cache, the first run ever on
    a machine (an empty numba cache: compiling), and interpreted. Goal: <= 3 s.
T   The cost per sample of each detector: the paper's cooperative run with the heuristic
    ellipse and with the particle-filter trackers (``DetectionParams.tracker``), on the ideal
    sensor and the Khepera III's, interleaved; each over the heuristic's.
O   The paper's cooperative run in the obstacle study's cluttered worlds (10 obstacles each)
    over the same run in the empty world, interleaved; the goal is at most 3x.
K   Where the time of one paper run goes, phase by phase (``benchmarks/profile.py``): the
    compiled closed loop of each mode, and the cooperative run in the first cluttered world,
    run through a copy of the loop instrumented mechanically from the library's own source
    (a cycle counter around every phase call, one around the whole loop: "other" is the
    loop's own bookkeeping), its log checked bit for bit against the library's; the median
    of 11 runs (5 with ``--quick``) of each phase, its share of the loop and its calls, and
    the library's own loop timed beside it. No goal: it explains what P1 leaves. Its tables
    are written to ``benchmarks/profile.md``, which ``benchmarks/README.md`` includes.
F   ``make figures`` (the paper's figures and every study, into a temporary folder), and
    every notebook run top to bottom headless (nbclient, full length). Goals: <= 90 s and
    <= 30 s a notebook.
Peers: IR-SIM 2.12 closed loop, in this interpreter (formation_lib.irsim_adapter: IR-SIM moves,
    senses and collides, our phases decide), the paper's cooperative run, 2 robots, 6 beams,
    3001 steps, headless, interleaved round by round with our compiled run: the CPU time of
    each and their ratio per round. IR-SIM replaying our commands (``--peer-python``: an
    environment of its own, default this one): its own cost alone. irsim-x (C++ lidar and
    collisions, ``--peer-x-python``): skipped unless given, and why.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import logging
import os
import platform
import re
import shutil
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
from formation_lib import PointStore, scenarios
from formation_lib.course import includes
from formation_lib.files import atomic_write
from formation_lib.hull import convex_hull
from formation_lib.kinematics import arc_displacement
from formation_lib.leader import leader_trajectory
from formation_lib.parameters import khepera3_sensors
from formation_lib.sensing import cast_rays

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(ROOT / "tests"))
import browser  # noqa: E402
from baseline import point_sets, timed  # noqa: E402
from oracle import heuristic_all_pairs  # noqa: E402


def _by_path(name: str):
    """The module ``benchmarks/NAME.py``, loaded by its path: ``profile`` is also a module of
    the standard library, which ``import profile`` may find first."""
    spec = importlib.util.spec_from_file_location(f"benchmark_{name}", HERE / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module
    spec.loader.exec_module(module)
    return module


kprofile = _by_path("profile")

#: The version before the model was written once: its compiled engine and its NumPy loop.
BASELINE = "3dc3058"
#: The loop before its phases (one 216-line function): P1 of today's loop is held to it on
#: that version's model, where every wheel was clipped on its own (the drive "wheel-clipped").
LOOP_BASELINE = "ecf93f3"
#: The files of the loop baseline taken from a later commit, so that it computes the same model:
#: the exact convex hull (adaptive orientation test) of 4f11504, which landed while the loop was
#: rewritten and gives the same runs bit for bit at a cost of its own; hull.py did not change
#: between LOOP_BASELINE and that commit's parent.
LOOP_BASELINE_FILES = {"formation_lib/hull.py": "4f11504"}
GOALS = {
    "P1": 0.003,
    "P1_ratio": 0.4,
    "P4": 500.0,
    "M": 300.0,
    "P4_cluster": 0.9,
    "P2": 1.5,
    "P3": 0.010,
    "P3_1e6": 2.0,
    "P5": 0.150,
    "P6": 3.0,
    "P6_first": 15.0,
    "P6_all": 30.0,
    "F": 90.0,
    "F_nb": 30.0,
    "O": 3.0,
}


def stats(samples) -> dict:
    """Median, min, max and count of a list of numbers."""
    s = [float(x) for x in samples]
    return {"median": statistics.median(s), "min": min(s), "max": max(s), "n": len(s)}


def ratio(a: dict, b: dict) -> float:
    return a["median"] / b["median"]


# --------------------------------------------------------------------------- P1


INTERPRETED = """
import json, statistics, time, formation_lib as fl
from formation_lib import scenarios
out = {}
for mode in ("exact", "separate", "cooperative"):
    sc = scenarios.paper(mode)
    fl.simulate(sc, warn=False)
    ts = []
    for _ in range(REPS):
        t0 = time.perf_counter(); fl.simulate(sc, warn=False); ts.append(time.perf_counter() - t0)
    out[mode] = {"median": statistics.median(ts), "min": min(ts), "max": max(ts), "n": len(ts)}
print(json.dumps(out))
"""


def baseline_model(mode: str):
    """The paper's scenario as the baseline version simulated it: the ideal unicycle, and every
    robot's initial guess the leader's true start (its defaults then)."""
    sc = scenarios.paper(mode, robot=fl.RobotParams(drive="unicycle"))
    return sc.replace(initial_guess=(sc.leader.start_pose[:2],) * sc.n_robots)


def p1(reps):
    out = {}
    for mode in ("exact", "separate", "cooperative"):
        sc, same = scenarios.paper(mode), baseline_model(mode)
        out[mode] = {
            "compiled": timed(lambda sc=sc: fl.simulate(sc), max(reps, 9)),
            "baseline_model": timed(lambda sc=same: fl.simulate(sc), max(reps, 9)),
        }
    done = subprocess.run(
        [sys.executable, "-c", INTERPRETED.replace("REPS", str(reps))],
        env={**os.environ, "FORMATION_LAB_JIT": "0"},
        capture_output=True,
        text=True,
        check=True,
    )
    for mode, t in json.loads(done.stdout).items():
        out[mode]["interpreted"] = t
        out[mode]["interpreted_ratio"] = ratio(t, out[mode]["compiled"])
    return out


def extracted(commit, files=None):
    """The package of ``commit`` in ``.bench/``, with ``files`` (a path of the package -> the later
    commit whose version of it to take) replaced; or a dict saying why it cannot be had."""
    files = files or {}
    tag = "".join(f"+{c}" for c in sorted(set(files.values())))
    folder = ROOT / ".bench" / f"baseline-{commit}{tag}"
    try:
        if not (folder / "formation_lib").is_dir():
            folder.mkdir(parents=True, exist_ok=True)
            archive = subprocess.run(
                ["git", "-C", str(ROOT), "archive", commit, "formation_lib"],
                capture_output=True,
                check=True,
            )
            subprocess.run(["tar", "-x", "-C", str(folder)], input=archive.stdout, check=True)
            for path, later in files.items():
                text = subprocess.run(
                    ["git", "-C", str(ROOT), "show", f"{later}:{path}"], capture_output=True, check=True
                ).stdout
                (folder / path).write_bytes(text)
    except (OSError, subprocess.CalledProcessError) as exc:
        return {"skipped": f"commit {commit} cannot be extracted from git ({exc})"}
    return folder


def _env(folder=None):
    """A compiled run's environment: the package of ``folder`` (with a numba cache of its own)
    first on the path, or without ``folder`` the installed one."""
    env = dict(os.environ)
    if folder is not None:
        env.update(PYTHONPATH=str(folder), NUMBA_CACHE_DIR=str(folder / "cache"))
    env.pop("FORMATION_LAB_JIT", None)
    return env


def baseline(reps, commit=BASELINE, files=None):
    """P1 and P3 of ``commit``, measured now by benchmarks/baseline.py; ``files`` as in
    :func:`extracted`."""
    folder = extracted(commit, files)
    if isinstance(folder, dict):
        return folder
    done = subprocess.run(
        [sys.executable, str(HERE / "baseline.py"), str(reps)],
        env=_env(folder),
        capture_output=True,
        text=True,
    )
    if done.returncode != 0:
        return {"skipped": "the baseline failed: " + done.stderr.strip().splitlines()[-1]}
    return {"commit": commit, **json.loads(done.stdout.strip().splitlines()[-1])}


def loop_baseline(reps, commit=LOOP_BASELINE, files=LOOP_BASELINE_FILES):
    """P1 of today's loop against the loop before its phases, on the same model, interleaved.

    Two timing servers (``baseline.py serve``), one importing today's package and one the
    package of ``commit``, each run one paper run in turn, the order swapped every round, so
    that a change of the machine's load falls on both alike. Today's runs use the drive
    "wheel-clipped", the baseline's default then. Returns ``{"P1": {mode: baseline}, "today":
    {mode: today}}``, each the statistics of ``4 * reps`` (at least 21) runs.
    """
    folder = extracted(commit, files)
    if isinstance(folder, dict):
        return folder
    servers = {}
    try:
        for name, path in (("today", None), ("P1", folder)):
            servers[name] = subprocess.Popen(
                [sys.executable, str(HERE / "baseline.py"), "serve"],
                env=_env(path),
                stdin=subprocess.PIPE,
                stdout=subprocess.PIPE,
                text=True,
            )
        ask = {"today": "wheel-clipped", "P1": "default"}
        out = {"commit": commit, "P1": {}, "today": {}}
        for mode in ("exact", "separate", "cooperative"):
            times = {"today": [], "P1": []}
            for i in range(-1, max(4 * reps, 21)):
                order = ("today", "P1") if i % 2 else ("P1", "today")
                for name in order:
                    srv = servers[name]
                    srv.stdin.write(f"{mode} {ask[name]}\n")
                    srv.stdin.flush()
                    line = srv.stdout.readline()
                    if not line:
                        return {"skipped": f"the {name} timing server stopped"}
                    if i >= 0:  # round -1 compiles and warms both
                        times[name].append(float(line))
            for name, ts in times.items():
                out[name][mode] = stats(ts)
        return out
    finally:
        for srv in servers.values():
            srv.stdin.close()
            srv.wait()


# --------------------------------------------------------------------------- O


def o_cluttered(reps, n_worlds=10):
    """The paper's cooperative run in cluttered worlds against the empty one, interleaved.

    The worlds are the obstacle study's (:func:`formation_lib.studies.obstacles.cluttered_worlds`,
    10 obstacles each); every repetition times the free run and each world's run once, in
    turn, so that a change of the machine's load touches both alike. The figure is the ratio
    of the medians: a cluttered run over a free one.
    """
    from formation_lib.studies.obstacles import cluttered_worlds

    base = scenarios.paper("cooperative")
    worlds = [base.replace(world=w) for w in cluttered_worlds(n_worlds)]
    fl.simulate(worlds[0], warn=False)  # compiled already; warm the caches
    free, cluttered = [], []
    for _ in range(max(reps, 5)):
        for sc in worlds:
            t0 = time.perf_counter()
            fl.simulate(base, warn=False)
            free.append(time.perf_counter() - t0)
            t0 = time.perf_counter()
            fl.simulate(sc, warn=False)
            cluttered.append(time.perf_counter() - t0)
    out = {"free": stats(free), "cluttered": stats(cluttered), "worlds": n_worlds}
    out["ratio"] = ratio(out["cluttered"], out["free"])
    return out


# --------------------------------------------------------------------------- K


def k_profile(reps):
    """K: the per-phase profiles of the paper's run in each mode and of the cluttered cooperative
    run (:func:`benchmarks.profile.profiles`), each the median of ``2 reps + 1`` runs, at least 5;
    and where the processor's time goes underneath the phases (:func:`machine_profile`)."""
    out = kprofile.profiles(max(2 * reps + 1, 5))
    out["machine"] = machine_profile()
    return out


#: A process that prints where numba's reference counting lives (NRT_incref, NRT_decref: a
#: few bytes each, the atomic add the hot instruction), then runs the paper's cooperative
#: run RUNS times through simulate().
PERF_PROBE = """
import sys, formation_lib as fl
from numba.core.runtime import rtsys
sc = fl.scenarios.paper("cooperative")
fl.simulate(sc, warn=False)
at = [rtsys.library.get_pointer_to_function(n) for n in ("NRT_incref", "NRT_decref")]
print("NRT", *at, file=sys.stderr, flush=True)
for _ in range(RUNS):
    fl.simulate(sc, warn=False)
"""

#: A sample line of ``perf report --sort dso,symbol``: its share, the object, the symbol.
PERF_LINE = re.compile(r"^\s*([\d.]+)%\s+(.+?)\s+\[\.\]\s+(\S+)")


def machine_profile(runs=600):
    """Where the processor's time goes in ``runs`` cooperative paper runs, sampled by ``perf``
    (skipped without it): the shares of the compiled kernels ([JIT]), of numba's reference
    counting within them (every array view and record member a kernel takes is counted in and
    out, atomically), of the maths library (sin, cos, hypot...) and of Python itself."""
    perf = shutil.which("perf")
    if perf is None:
        return {"skipped": "perf is not installed"}
    with tempfile.TemporaryDirectory() as tmp:
        data = str(Path(tmp) / "perf.data")
        probe = [sys.executable, "-c", PERF_PROBE.replace("RUNS", str(runs))]
        done = subprocess.run(
            [perf, "record", "-F", "2000", "-o", data, *probe], capture_output=True, text=True
        )
        nrt = [line.split()[1:] for line in done.stderr.splitlines() if line.startswith("NRT ")]
        if done.returncode or not nrt:
            return {"skipped": f"perf record failed here ({done.stderr.strip().splitlines()[-1:]})"}
        report = subprocess.run(
            [perf, "report", "-i", data, "--no-children", "--sort", "dso,symbol", "-g", "none", "--stdio"],
            capture_output=True,
            text=True,
        ).stdout
    incref, decref = (int(a) for a in nrt[0])
    share = {"jit": 0.0, "refcounts": 0.0, "libm": 0.0, "python": 0.0}
    for line in report.splitlines():
        hit = PERF_LINE.match(line)
        if not hit:
            continue
        pct, dso, symbol = float(hit[1]), hit[2], hit[3]
        if dso.startswith("[JIT]"):
            share["jit"] += pct
            if symbol.startswith("0x") and min(incref, decref) <= int(symbol, 16) < max(incref, decref) + 16:
                share["refcounts"] += pct
        elif dso.startswith("libm"):
            share["libm"] += pct
        elif dso.startswith("libpython"):
            share["python"] += pct
    return {"runs": runs, "shares_percent": share}


# --------------------------------------------------------------------------- T

#: The detectors T compares, as DetectionParams: the paper's heuristic and the two trackers.
DETECTORS = {
    "heuristic": fl.DetectionParams(),
    "square tracker": fl.DetectionParams(tracker="square"),
    "disc tracker": fl.DetectionParams(tracker="disc"),
}


def t_trackers(reps):
    """The cost per sample of each detector on the paper's cooperative run (ideal sensor and
    the Khepera III's), interleaved round by round, and each over the heuristic's."""
    out = {}
    for sensor, params in (("ideal", fl.SensorParams()), ("khepera3", khepera3_sensors())):
        runs = {
            name: scenarios.paper("cooperative", sensors=params, detection=d) for name, d in DETECTORS.items()
        }
        for sc in runs.values():
            fl.simulate(sc, warn=False)  # compiled already; warm the caches
        times = {name: [] for name in runs}
        for _ in range(max(reps, 5)):
            for name, sc in runs.items():
                t0 = time.perf_counter()
                fl.simulate(sc, warn=False)
                times[name].append((time.perf_counter() - t0) / (sc.steps + 1))
        out[sensor] = {name: stats(t) for name, t in times.items()}
        for name in runs:
            out[sensor][name]["over_heuristic"] = ratio(out[sensor][name], out[sensor]["heuristic"])
    out["particles"] = fl.DetectionParams().particles
    return out


# --------------------------------------------------------------------------- P2


def recorded(result):
    """The run's range points per sample (T, N m, 2), NaN = miss, and the leader's carry (T, 3)."""
    sc = result.scenario
    hits = np.empty((len(result.t), sc.n_robots * len(sc.sensors.directions), 2))
    for k in range(len(result.t)):
        h, _ = cast_rays(
            result.pose[k], sc.robot.radius, sc.sensors.directions, sc.sensors.max_range,
            result.leader[k], sc.leader.side,
        )  # fmt: skip
        hits[k] = h.reshape(-1, 2)
    lead = leader_trajectory(sc.leader.profile, sc.leader.start_pose, sc.dt, sc.steps)
    carry = np.column_stack(arc_displacement(lead.pose[:, 2], lead.v, lead.omega, sc.dt))
    return hits, carry


class Replay:
    """The pooled detection of a run, replayed sample by sample through a PointStore."""

    def __init__(self, guess):
        self.store, self.estimate = PointStore(), np.array(guess, dtype=float)

    def feed(self, hits, carry):
        for k in range(len(hits)):
            if self.store.add(hits[k]):
                self.estimate = np.array(self.store.ellipse().center)
            self.store.carry(self.estimate, carry[k, :2], float(carry[k, 2]))
            self.estimate = self.estimate + carry[k, :2]
        return len(hits)


def _window(make, start, sl, hits, carry, reps):
    """Per-sample time of feeding window ``sl``, each repeat from a fresh replay up to ``start``."""
    out = []
    for _ in range(reps + 1):
        rep = make()
        rep.feed(hits[:start], carry[:start])
        t0 = time.perf_counter()
        n = rep.feed(hits[sl], carry[sl])
        out.append((time.perf_counter() - t0) / n)
    return stats(out[1:]), rep


def p2(reps):
    out = {}
    for duration in (30.0, 60.0):
        r = fl.simulate(scenarios.paper("cooperative", duration=duration))
        hits, carry = recorded(r)
        T = len(r.t)
        k0 = int(np.argmax(np.isfinite(r.ellipse[:, 0, 0])))  # first detection
        make = lambda r=r: Replay(r.estimate[0, 0])  # noqa: E731
        first, _ = _window(make, k0, slice(k0, k0 + 100), hits, carry, reps)
        end, rep = _window(make, T - 100, slice(T - 100, T), hits, carry, reps)
        out[f"{duration:g} s"] = {
            "first": first,
            "end": end,
            "ratio": ratio(end, first),
            "hull_size_end": len(rep.store.points),
            "points_end": int(r.n_points[-1, 0]),
        }
    return out


# --------------------------------------------------------------------------- P3


def stored_points(n):
    """``n`` range points of a long cooperative run, each carried in the leader's frame."""
    r = fl.simulate(scenarios.paper("cooperative", duration=60.0))
    hits, _ = recorded(r)
    pts = []
    for k in range(len(r.t)):
        h = hits[k][np.isfinite(hits[k]).all(axis=1)] - r.leader[k, :2]
        c, s = np.cos(r.leader[k, 2]), np.sin(r.leader[k, 2])
        pts.append(np.column_stack([c * h[:, 0] + s * h[:, 1], -s * h[:, 0] + c * h[:, 1]]))
    return np.vstack(pts)[:n]


def p3(reps):
    sets = {"stored points of a cooperative run": stored_points(10_000), **point_sets(10_000)}
    out = {"1e4": {}, "1e6": {}}
    for name, pts in sets.items():
        lib = timed(lambda pts=pts: fl.heuristic_ellipse(pts), max(reps, 9))
        pairs = timed(lambda pts=pts: heuristic_all_pairs(pts), min(reps, 3), warmup=0)
        out["1e4"][name] = {
            "library": lib,
            "all_pairs": pairs,
            "ratio": ratio(pairs, lib),
            "same": fl.heuristic_ellipse(pts) == heuristic_all_pairs(pts),
            "hull": len(convex_hull(pts)),
        }
    for name, pts in point_sets(1_000_000).items():
        out["1e6"][name] = {
            "library": timed(lambda pts=pts: fl.heuristic_ellipse(pts), reps),
            "hull": len(convex_hull(pts)),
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


def _rate(t: dict, count: int) -> dict:
    """Runs per second from the wall times ``t`` of ``count`` runs (median, and from max / min)."""
    return {"runs_per_s": count / t["median"], "min": count / t["max"], "max": count / t["min"], "n": t["n"]}


def p4_cluster(reps, n_runs):
    """P4 on Dask: one thread, local threads and a LocalCluster of one worker process per core.

    The same runs (the paper's cooperative scenario from the studies' random starts, full
    30 s), reduced where they ran to a RunSummary, in the default tasks of simulate_many
    (at least formation_lib.batch.TASK_SECONDS of estimated work each); the cluster also with
    one run a task, the chunking a plain ``Executor.map`` gives.
    """
    try:
        from dask.distributed import Client, LocalCluster
    except ImportError:
        return {"skipped": "dask[distributed] is not installed (pip install 'formation-lab[cluster]')"}
    from formation_lib.batch import plan_chunks, run_cost
    from formation_lib.studies import SerialExecutor, summarize
    from formation_lib.studies.montecarlo import random_scenarios

    runs = random_scenarios(n_runs, base=scenarios.paper("cooperative"))
    cores = os.cpu_count() or 1
    first = [runs[i] for i in plan_chunks(runs)[0]]
    task = timed(
        lambda: fl.simulate_many(first, executor=SerialExecutor(), warn=False, reduce=summarize), reps
    )
    out = {
        "runs": n_runs,
        "cores": cores,
        "tasks": len(plan_chunks(runs)),
        "task_runs": len(first),
        "task_estimated_s": sum(run_cost(sc) for sc in first),
        "task_measured": task,
    }

    with (
        LocalCluster(
            n_workers=cores,
            threads_per_worker=1,
            processes=True,
            host="127.0.0.1",
            dashboard_address=None,
            silence_logs=logging.CRITICAL,  # a worker's last heartbeat as the cluster closes
        ) as cluster,
        Client(cluster) as client,
    ):
        ways = {
            "one thread": {"executor": SerialExecutor()},
            "local threads": {"executor": None},
            "LocalCluster": {"executor": client.get_executor()},
            "LocalCluster, one run a task": {"executor": client.get_executor(), "chunksize": 1},
        }
        times = {name: [] for name in ways}
        # the ways take turns in every repeat, so that a load that comes and goes on a shared
        # machine falls on each alike; the first round warms the workers up, untimed
        for rep in range(reps + 1):
            for name, kw in ways.items():
                t0 = time.perf_counter()
                fl.simulate_many(runs, warn=False, reduce=summarize, **kw)
                if rep:
                    times[name].append(time.perf_counter() - t0)
    for name, t in times.items():
        out[name] = _rate(stats(t), n_runs)
    out["cluster_over_threads"] = out["LocalCluster"]["runs_per_s"] / out["local threads"]["runs_per_s"]
    out["threads_over_one"] = out["local threads"]["runs_per_s"] / out["one thread"]["runs_per_s"]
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


# --------------------------------------------------------------------------- S


def sliders_in_chromium(presses):
    """Figure S (``benchmarks/browser.py``); a page that fails costs this figure, not the run."""
    try:
        return browser.measure(presses)
    except Exception as exc:
        first = (str(exc).splitlines() or [""])[0]
        return {"skipped": f"failed: {type(exc).__name__}: {first}"}


# --------------------------------------------------------------------------- P6

COLD = "import formation_lib; from formation_lib import scenarios; formation_lib.simulate(scenarios.paper())"


def _process(env=None):
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-c", COLD], check=True, env=env, capture_output=True)
    return time.perf_counter() - t0


#: A process that compiles with numba's compile events recorded: each kernel signature's own
#: time (its callees' compiles taken out), summed per module; then everything (warm_up).
COMPILE_PROFILE = """
import json, sys, time
from numba.core import event
own, stack = {}, []
class Recorder(event.Listener):
    def on_start(self, e):
        stack.append([e.data["dispatcher"].py_func.__module__, time.perf_counter(), 0.0])
    def on_end(self, e):
        module, t0, inner = stack.pop()
        took = time.perf_counter() - t0
        if stack:
            stack[-1][2] += took
        entry = own.setdefault(module, [0.0, 0])
        entry[0] += took - inner
        entry[1] += 1
event.register("numba:compile", Recorder())
t0 = time.perf_counter()
import formation_lib
from formation_lib import scenarios
formation_lib.simulate(scenarios.paper(), warn=False)
first, paper = time.perf_counter() - t0, {m: list(v) for m, v in own.items()}
from formation_lib.simulation import warm_up
warm_up()
print(json.dumps({"first": first, "all": time.perf_counter() - t0, "paper": paper, "everything": own}))
"""


def compile_profile():
    """The first compile on an empty cache, profiled: which modules' kernels take the time."""
    with tempfile.TemporaryDirectory() as cache:
        out = subprocess.run(
            [sys.executable, "-c", COMPILE_PROFILE],
            check=True,
            capture_output=True,
            text=True,
            env={**os.environ, "NUMBA_CACHE_DIR": cache},
        ).stdout
    return json.loads(out.splitlines()[-1])


def p6(reps, first_reps):
    subprocess.run([sys.executable, "-c", COLD], check=True, capture_output=True)  # fill the cache
    cached = stats([_process() for _ in range(reps)])
    first = []
    for _ in range(first_reps):
        with tempfile.TemporaryDirectory() as cache:
            first.append(_process({**os.environ, "NUMBA_CACHE_DIR": cache}))
    interpreted = stats([_process({**os.environ, "FORMATION_LAB_JIT": "0"}) for _ in range(reps)])
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-c", "import sys; sys.exit(0)"], check=True)
    return {
        "cached": cached,
        "first_ever": stats(first),
        "interpreted": interpreted,
        "bare_python": time.perf_counter() - t0,
        "compile_profile": compile_profile(),
    }


# --------------------------------------------------------------------------- F


def f_figures():
    """``make figures`` into a temporary folder: the paper's figures, then every study; the
    time of each stage, from the moment each stage line is printed to the next."""
    stages = []
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        for module in ("formation_lib", "formation_lib.studies"):
            start = time.perf_counter()
            stages.append([module, start])
            proc = subprocess.Popen(
                [sys.executable, "-m", module, "figures", "--out", tmp, "--data", tmp],
                stdout=subprocess.PIPE,
                stderr=subprocess.DEVNULL,
                text=True,
            )
            for line in proc.stdout:
                if line.strip() and module == "formation_lib.studies":
                    stages.append([line.strip(), time.perf_counter()])
            if proc.wait():
                raise subprocess.CalledProcessError(proc.returncode, module)
        end = time.perf_counter()
    ends = [at for _, at in stages[1:]] + [end]
    return {"total": end - t0, "stages": [[name, stop - at] for (name, at), stop in zip(stages, ends)]}


def f_notebooks():
    """Each notebook run top to bottom in a fresh kernel, full length [s]."""
    import nbformat
    from nbclient import NotebookClient

    out = {}
    short = os.environ.pop("FORMATION_LAB_SHORT", None)  # full length; the kernel inherits the environment
    try:
        for path in sorted((ROOT / "notebooks").glob("*.ipynb")):
            nb = nbformat.read(path, as_version=4)
            t0 = time.perf_counter()
            meta = {"metadata": {"path": str(path.parent)}}
            NotebookClient(nb, timeout=600, kernel_name="python3", resources=meta).execute()
            out[path.stem] = time.perf_counter() - t0
    finally:
        if short is not None:
            os.environ["FORMATION_LAB_SHORT"] = short
    return out


# --------------------------------------------------------------------------- M

#: A test's time in pytest's --durations report: "12.34s call     tests/test_x.py::test_y".
DURATION = re.compile(r"^\s*([\d.]+)s (setup|call|teardown)\s+(tests/[^:\s]+)")


def suite():
    """``make test`` with an empty compile cache (the compile included, as on a fresh clone
    whose ``.venv`` exists): its wall time, and every test file's time summed over its tests
    (pytest's durations, in the workers: they add up to more than the wall time)."""
    with tempfile.TemporaryDirectory() as cache:
        env = {**os.environ, "NUMBA_CACHE_DIR": cache, "PYTEST_ADDOPTS": "--durations=0"}
        t0 = time.perf_counter()
        done = subprocess.run(["make", "test"], cwd=ROOT, env=env, capture_output=True, text=True)
        wall = time.perf_counter() - t0
    files: dict[str, float] = {}
    tests = []
    for line in done.stdout.splitlines():
        hit = DURATION.match(line)
        if hit:
            files[hit[3]] = files.get(hit[3], 0.0) + float(hit[1])
            tests.append([line.split()[-1], hit[2], float(hit[1])])
    passed = re.search(r"(\d+) passed", done.stdout)
    return {
        "wall": wall,
        "returncode": done.returncode,
        "passed": int(passed[1]) if passed else 0,
        "files": files,
        "slowest": sorted(tests, key=lambda t: -t[2])[:25],
    }


def _largest(times: dict, count: int) -> list:
    """The ``count`` largest entries of ``times`` (name -> seconds), largest first."""
    return sorted(times.items(), key=lambda kv: -kv[1])[:count]


def suite_rows(m) -> list[str]:
    top = "; ".join(f"{Path(f).stem} {t:.0f} s" for f, t in _largest(m["files"], 5))
    ok = "met" if m["wall"] <= GOALS["M"] and m["returncode"] == 0 else "**missed**"
    state = f"{m['passed']} passed" if m["returncode"] == 0 else f"failed (status {m['returncode']})"
    return [
        f"| M | make test, compile included (an empty cache), {state} | {m['wall'] / 60:.1f} min; "
        f"the largest files (their tests' time on a worker): {top} | ≤ {GOALS['M'] / 60:g} min | {ok} |"
    ]


# --------------------------------------------------------------------------- peer


def peer(reps, python, ours, x_python=None):
    """The peers: IR-SIM closed loop in this interpreter, IR-SIM replaying our commands (in
    ``python``, an environment of its own if given), and irsim-x (in ``x_python``)."""
    return {
        "closed_loop": peer_closed_loop(reps),
        "replay": peer_replay(reps, python, ours),
        "irsim-x": peer_irsimx(reps, x_python, ours),
    }


def peer_closed_loop(reps):
    """The paper's cooperative run in IR-SIM through formation_lib.irsim_adapter (IR-SIM moves,
    senses and collides, our phases decide), interleaved with our compiled run of the same
    scenario, round by round: CPU time of each, and their ratio per round."""
    from formation_lib.claims import C3_BOUND
    from formation_lib.irsim_adapter import INSTALL, irsim_available, irsim_version, simulate_irsim

    if not irsim_available():
        return {"skipped": f"IR-SIM is not installed here: {INSTALL}"}
    sc = scenarios.paper("cooperative")
    fl.simulate(sc)
    simulate_irsim(sc.replace(duration=1.0))  # compiled phases loaded, IR-SIM imported
    times = {"ours": ([], []), "irsim": ([], [])}
    for _ in range(reps):
        for name, run in (("ours", fl.simulate), ("irsim", simulate_irsim)):
            c0, w0 = time.process_time(), time.perf_counter()
            result = run(sc)
            times[name][0].append(time.process_time() - c0)
            times[name][1].append(time.perf_counter() - w0)
        converged = bool(result.steady_state_error().max() < C3_BOUND)
    (cpu_o, _), (cpu_i, wall_i) = times["ours"], times["irsim"]
    return {
        "version": irsim_version(),
        "steps": sc.steps + 1,
        "robots": sc.n_robots,
        "beams": len(sc.sensors.directions_deg),
        "irsim_cpu": stats(cpu_i),
        "irsim_wall": stats(wall_i),
        "ours_cpu": stats(cpu_o),
        "cpu_ratio": stats([a / b for a, b in zip(cpu_i, cpu_o)]),
        "ms_per_step": 1e3 * statistics.median(cpu_i) / (sc.steps + 1),
        "c3_holds": converged,
    }


def _ours(res, out):
    """Our P1 cooperative run as measured now, or as results.json holds it (``--only peer``)."""
    if "P1" in res:
        return res["P1"]["cooperative"]
    try:
        return json.loads(Path(out).read_text())["P1"]["cooperative"]
    except (OSError, KeyError, ValueError):
        return None


def peer_irsimx(reps, python, ours):
    """irsim-x (IR-SIM with C++ lidar and collisions, ``make peer`` puts it in .venv-peer-x: it
    installs as the same ``irsim`` package) replaying our commands, as :func:`peer_replay`. Its
    lidar does not hit robots, so the leader, a robot in that world, is not seen: the figure is
    the cost of moving the robots and casting beams at nothing but the world's edges."""
    if python is None:
        return {"skipped": "irsim-x is not installed: make peer puts it in .venv-peer-x (or --peer-x-python)"}
    out = peer_replay(reps, python, ours)
    if "skipped" not in out:
        out["note"] = f"its lidar does not hit robots: the leader is not seen ({out['hits']} hits)"
    return out


def peer_replay(reps, python, ours):
    """IR-SIM replaying our cooperative run's commands (peer_irsim.py): its own cost alone."""
    if python is None:
        try:
            import irsim  # noqa: F401

            python = sys.executable
        except ImportError:
            return {"skipped": "IR-SIM is not installed here: pip install ir-sim==2.12.0, or --peer-python"}
    sc = scenarios.paper("cooperative")
    r = fl.simulate(sc)
    lead = leader_trajectory(sc.leader.profile, sc.leader.start_pose, sc.dt, sc.steps)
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
    run = stats(data["cpu"])  # CPU time: the machine's load does not count
    return {
        "version": data["version"],
        "hits": data["hits"],
        "run": run,
        "wall": stats(data["seconds"]),
        "ms_per_step": 1e3 * run["median"] / data["steps"],
        "ratio_to_compiled": run["median"] / ours["compiled"]["median"] if ours else float("nan"),
        "ratio_to_interpreted": run["median"] / ours["interpreted"]["median"] if ours else float("nan"),
    }


# --------------------------------------------------------------------------- report


def peer_rows(pe) -> list[str]:
    """The peers' rows of the README table."""
    rows = []
    cl = pe.get("closed_loop", {"skipped": "not measured"})
    if "skipped" in cl:
        rows.append(f"| peer | IR-SIM closed loop | {cl['skipped']} | | |")
    else:
        rows.append(
            f"| peer | IR-SIM {cl['version']} closed loop (formation_lib.irsim_adapter), "
            f"{cl['robots']} robots, {cl['beams']} beams, {cl['steps']} steps, headless | "
            f"{cl['irsim_cpu']['median']:.2f} s CPU a run, {cl['ms_per_step']:.2f} ms a step: "
            f"{cl['cpu_ratio']['median']:.0f}× our compiled run's CPU time (the same rounds, "
            f"{cl['cpu_ratio']['min']:.0f}-{cl['cpu_ratio']['max']:.0f}×) | | |"
        )
    rp = pe.get("replay", {"skipped": "not measured"})
    if "skipped" in rp:
        rows.append(f"| peer | IR-SIM replaying our commands | {rp['skipped']} | | |")
    else:
        rows.append(
            f"| peer | IR-SIM {rp['version']} replaying our commands (moves and beams only) | "
            f"{rp['run']['median']:.2f} s CPU a run, {rp['ms_per_step']:.2f} ms a step: our compiled loop "
            f"{rp['ratio_to_compiled']:.0f}× faster; our interpreted loop takes "
            f"{1 / rp['ratio_to_interpreted']:.1f}× its time | | |"
        )
    rx = pe.get("irsim-x", {"skipped": "not measured"})
    if "skipped" in rx:
        rows.append(f"| peer | irsim-x | {rx['skipped']} | | |")
    else:
        rows.append(
            f"| peer | irsim-x {rx['version']} (C++ lidar and collisions) replaying our commands | "
            f"{rx['run']['median']:.2f} s CPU a run, {rx['ms_per_step']:.2f} ms a step: our compiled loop "
            f"{rx['ratio_to_compiled']:.0f}× faster; {rx['note']} | | |"
        )
    return rows


def arithmetic_estimate(res):
    """The paper's cooperative loop without numba's reference counting: K's loop time scaled by
    the share of the kernels' samples (compiled code and the maths library) that is not counting
    references; None without the machine profile. The estimate published beside the kernel."""
    k = res.get("K", {})
    sh = k.get("machine", {}).get("shares_percent")
    if not sh:
        return None
    kernels = sh["jit"] + sh["libm"]
    return k["profiles"]["cooperative"]["loop_ms"] * (kernels - sh["refcounts"]) / kernels


def compile_rows(cp) -> list[str]:
    """The first compile's profile: the paper's run, then everything, the largest modules."""

    def largest(own, count=4):
        top = sorted(own.items(), key=lambda kv: -kv[1][0])[:count]
        sigs = sum(n for _, n in own.values())
        parts = ", ".join(f"{m.removeprefix('formation_lib.')} {t:.1f} s" for m, (t, _) in top)
        return f"{sigs} signatures; {parts}"

    rows = []
    for key, own, goal, what in (
        ("first", "paper", "P6_first", "the paper's cooperative run alone"),
        ("all", "everything", "P6_all", "everything (warm_up: every mode and method)"),
    ):
        ok = "met" if cp[key] <= GOALS[goal] else "**missed**"
        rows.append(
            f"| P6 | first compile, {what}, the largest modules' own compile time | {cp[key]:.1f} s: "
            f"{largest(cp[own])} | ≤ {GOALS[goal]:g} s | {ok} |"
        )
    return rows


def table(res) -> str:
    """The Markdown table of the README."""

    def ms(s, digits=1):
        return f"{1e3 * s['median']:.{digits}f} ms ({1e3 * s['min']:.{digits}f}-{1e3 * s['max']:.{digits}f})"

    def met(ok):
        return "met" if ok else "**missed**"

    rows = ["| figure | what | measured: median (min-max) | goal | |", "| --- | --- | --- | --- | --- |"]
    P1, base = res["P1"], res["baseline"]
    for mode in ("exact", "separate", "cooperative"):
        f = P1[mode]
        if "skipped" in base:
            was, goal, ok = f"baseline: {base['skipped']}", "", ""
        else:
            b = base["P1"][mode]
            was = f"baseline {BASELINE} {ms(b)}: {ratio(b, f['baseline_model']):.2f}× as long"
            goal = f"≤ {GOALS['P1_ratio']:g}× the baseline" if mode == "cooperative" else ""
            ok = met(ratio(f["baseline_model"], b) <= GOALS["P1_ratio"]) if mode == "cooperative" else ""
        rows.append(
            f"| P1 | one paper run, {mode}, compiled, the baseline's model (unicycle, true guess) | "
            f"{ms(f['baseline_model'])}; {was} | {goal} | {ok} |"
        )
        today = "today's defaults (two wheels, a guess)"
        goal, ok = (
            ("≤ 3 ms", met(f["compiled"]["median"] <= GOALS["P1"])) if mode == "cooperative" else ("", "")
        )
        rows.append(
            f"| P1 | one paper run, {mode}, compiled, {today} | {ms(f['compiled'])} | {goal} | {ok} |"
        )
        loop = res.get("loop baseline", {"skipped": "not measured"})
        if "skipped" in loop:
            rows.append(f"| P1 | the loop before its phases | {loop['skipped']} | | |")
        else:
            b, now = loop["P1"][mode], loop["today"][mode]
            rows.append(
                f"| P1 | one paper run, {mode}, compiled, {LOOP_BASELINE}'s model (wheels clipped each) | "
                f"{ms(now)}; the loop before its phases, {LOOP_BASELINE} with the exact hull of "
                f"{LOOP_BASELINE_FILES['formation_lib/hull.py']}, {ms(b)}: "
                f"{ratio(b, now):.2f}× as long | ≤ {LOOP_BASELINE} | {met(now['median'] <= b['median'])} |"
            )
    for mode in ("exact", "separate", "cooperative"):
        f = P1[mode]
        rows.append(
            f"| P1 | one paper run, {mode}, interpreted | {ms(f['interpreted'], 0)}: "
            f"{f['interpreted_ratio']:.0f}× the compiled time | | |"
        )
    for name, f in res["P2"].items():
        rows.append(
            f"| P2 | detection per sample through PointStore, last 100 ÷ first 100 samples, {name} run "
            f"({f['points_end']} points, hull {f['hull_size_end']}) | {f['ratio']:.2f} "
            f"({1e6 * f['end']['median']:.1f} µs ÷ {1e6 * f['first']['median']:.1f} µs) | ≤ 1.5 | "
            f"{met(f['ratio'] <= GOALS['P2'])} |"
        )
    for name, v in res["P3"]["1e4"].items():
        was = ""
        if "skipped" not in base and name in base["P3"]:
            was = f"; baseline's public (all pairs) {ms(base['P3'][name]['public'], 0)}"
        rows.append(
            f"| P3 | heuristic_ellipse at 10⁴ points, {name} (hull {v['hull']}) | {ms(v['library'], 2)}; "
            f"all-pairs oracle {ms(v['all_pairs'], 0)}, {v['ratio']:.0f}× slower, "
            f"same ellipse: {v['same']}{was} "
            f"| ≤ 10 ms | {met(v['library']['median'] <= GOALS['P3'])} |"
        )
    for name, v in res["P3"]["1e6"].items():
        rows.append(
            f"| P3 | heuristic_ellipse at 10⁶ points, {name} (hull {v['hull']}) | {ms(v['library'], 0)} "
            "| ≤ 2 s | "
            f"{met(v['library']['median'] <= GOALS['P3_1e6'])} |"
        )
    if "O" in res:
        obs = res["O"]
        rows.append(
            f"| O | one paper run, cooperative, in {obs['worlds']} cluttered worlds (10 obstacles) ÷ "
            f"the empty world | {ms(obs['cluttered'])} ÷ {ms(obs['free'])} = {obs['ratio']:.2f}× | "
            f"≤ {GOALS['O']:g}× | {met(obs['ratio'] <= GOALS['O'])} |"
        )
    if "K" in res:
        for name, r in res["K"]["profiles"].items():
            top = ", ".join(
                f"{phase} {v['ms']:.1f} ms ({100 * v['share']:.0f} %)" for phase, v in kprofile.largest(r)
            )
            w = r["wall_ms"]
            rows.append(
                f"| K | where one paper run's time goes, {name}: the compiled loop, its three largest "
                f"phases (benchmarks/profile.md) | {w['median']:.1f} ms ({w['min']:.1f}-{w['max']:.1f}), "
                f"instrumented {r['instrumented_wall_ms']['median']:.1f} ms: {top} | | |"
            )
    mach = res.get("K", {}).get("machine")
    if mach and "skipped" not in mach:
        sh = mach["shares_percent"]
        rows.append(
            f"| K | beneath the phases: {mach['runs']} cooperative paper runs in one process, "
            "sampled by perf | "
            f"compiled kernels {sh['jit']:.0f} % of the processor's time, of which numba's reference "
            f"counting {sh['refcounts']:.0f} % ({sh['refcounts'] / sh['jit']:.0%} of the kernels' time); "
            f"maths library {sh['libm']:.0f} %; Python {sh['python']:.0f} % (the import included) | | |"
        )
        loop, estimate = res["K"]["profiles"]["cooperative"]["loop_ms"], arithmetic_estimate(res)
        rows.append(
            f"| K | the cooperative loop against its arithmetic: the loop's time less the share of "
            f"reference counting | {loop:.1f} ms against {estimate:.1f} ms of arithmetic: "
            f"{loop / estimate:.1f}× | ≤ 1.5× | {met(loop / estimate <= 1.5)} |"
        )
    elif mach:
        rows.append(f"| K | beneath the phases | {mach['skipped']} | | |")
    P4 = res["P4"]
    for name in ("default: threads", "processes", "processes, reduced", "one process"):
        v = P4[name]
        rate = f"{v['runs_per_s']:.0f} runs/s ({v['min']:.0f}-{v['max']:.0f}); "
        rate += f"CPU {1e3 * v['cpu_per_run_s']:.1f} ms a run"
        if name != "one process":
            rate += f": {v['idle_cores_runs_per_s']:.0f} runs/s on {P4['cores']} idle cores"
        goal, ok = ("", "")
        if name == "default: threads":
            goal, ok = f"≥ {GOALS['P4']:g} runs/s", met(v["runs_per_s"] >= GOALS["P4"])
        rows.append(f"| P4 | Monte Carlo, {P4['runs']} runs, {name} | {rate} | {goal} | {ok} |")
    P4c = res["P4 cluster"]
    if "skipped" in P4c:
        rows.append(f"| P4 | Monte Carlo on Dask | {P4c['skipped']} | | |")
    else:
        t = P4c["task_measured"]
        rows.append(
            f"| P4 | default task of simulate_many: {P4c['task_runs']} paper runs, "
            f"{P4c['tasks']} tasks for {P4c['runs']} runs | "
            f"{1e3 * P4c['task_estimated_s']:.0f} ms estimated, "
            f"{ms(t, 0)} measured | ≥ 100 ms estimated | {met(P4c['task_estimated_s'] >= 0.1)} |"
        )
        for name in ("one thread", "local threads", "LocalCluster", "LocalCluster, one run a task"):
            v = P4c[name]
            where = f"{P4c['cores']} worker processes" if name.startswith("LocalCluster") else "this process"
            rows.append(
                f"| P4 | Monte Carlo, {P4c['runs']} runs reduced, {name} ({where}) | "
                f"{v['runs_per_s']:.0f} runs/s ({v['min']:.0f}-{v['max']:.0f}) | | |"
            )
        ok = P4c["cluster_over_threads"] >= GOALS["P4_cluster"]
        rows.append(
            f"| P4 | LocalCluster ÷ local threads, same cores; threads ÷ one thread | "
            f"{P4c['cluster_over_threads']:.2f}×; {P4c['threads_over_one']:.2f}× | "
            f"cluster ≥ {GOALS['P4_cluster']} × threads | {met(ok)} |"
        )
    P5 = res["P5"]
    rows.append(
        f"| P5 | slider round trip: {P5['what']} | {ms(P5['round_trip'])} | ≤ 150 ms | "
        f"{met(P5['round_trip']['median'] <= GOALS['P5'])} |"
    )
    if "simulate" in P5:
        rows.append(f"| P5 | of which simulate / draw | {ms(P5['simulate'])} / {ms(P5['draw'])} | | |")
    if "S" in res:
        rows += browser.rows(res["S"])
    P6 = res["P6"]
    for key, what in (
        ("cached", "kernels cached"),
        ("first_ever", "first ever (compiling)"),
        ("interpreted", "interpreted"),
    ):
        s = P6[key]
        goal = GOALS["P6_first"] if key == "first_ever" else GOALS["P6"]
        rows.append(
            f"| P6 | cold start, {what} | {s['median']:.2f} s ({s['min']:.2f}-{s['max']:.2f}) "
            f"| ≤ {goal:g} s | {met(s['median'] <= goal)} |"
        )
    if "compile_profile" in P6:
        rows += compile_rows(P6["compile_profile"])
    t = res["F"]["figures"]
    stages = []
    if isinstance(t, dict):  # with the time of each stage: the profile of a missed goal
        t, stages = t["total"], sorted(t["stages"], key=lambda st: -st[1])
    where = "; ".join(f"{n} {took:.0f} s" for n, took in stages[:4])
    where = f"; the largest stages: {where}" if where else ""
    ok = met(t <= GOALS["F"])
    rows.append(f"| F | make figures (paper and all studies) | {t:.0f} s{where} | ≤ 90 s | {ok} |")
    for name, t in res["F"]["notebooks"].items():
        rows.append(
            f"| F | notebook {name}, headless, full length | {t:.1f} s | ≤ 30 s | {met(t <= GOALS['F_nb'])} |"
        )
    if "T" in res:
        for sensor in ("ideal", "khepera3"):
            for name, v in res["T"][sensor].items():
                rows.append(
                    f"| T | a sample of the paper's cooperative run, {name}, {sensor} sensor | "
                    f"{v['median'] * 1e6:.1f} µs ({v['min'] * 1e6:.1f}-{v['max'] * 1e6:.1f}); "
                    f"{v['over_heuristic']:.1f}× the heuristic | | |"
                )
    if "M" in res:
        rows += suite_rows(res["M"])
    rows += peer_rows(res["peer"])
    return "\n".join(rows)


def summary(res) -> str:
    """The README's lines on performance: each goal of the performance issue, as measured in
    ``results.json``, met or missed, and where a missed one's profile is."""

    def ms(s):
        return f"{1e3 * s['median']:.1f} ms ({1e3 * s['min']:.1f}-{1e3 * s['max']:.1f})"

    def verdict(ok):
        return "met" if ok else "missed"

    lines = []
    coop = res["P1"]["cooperative"]
    line = (
        f"- **A paper run.** `simulate()` of the cooperative run, its warnings included, takes "
        f"{ms(coop['compiled'])} (goal {1e3 * GOALS['P1']:g} ms: "
        f"{verdict(coop['compiled']['median'] <= GOALS['P1'])})"
    )
    base = res.get("baseline", {})
    if "P1" in base:
        r = ratio(coop["baseline_model"], base["P1"]["cooperative"])
        line += f"; on the baseline's own model {r:.2f}× the time of {BASELINE} in the same run"
        line += f" (goal {GOALS['P1_ratio']:g}×: {verdict(r <= GOALS['P1_ratio'])})"
    if "K" in res:
        k = res["K"]["profiles"]["cooperative"]
        top = sorted(((v["ms"], n) for n, v in k["phases"].items() if v["parent"] is None), reverse=True)[:3]
        line += (
            f". Where its time goes is figure K ([profile](benchmarks/profile.md)): of its loop's "
            f"{k['loop_ms']:.1f} ms, " + ", ".join(f"{n} {t:.1f} ms" for t, n in top)
        )
        mach = res["K"].get("machine", {})
        if "shares_percent" in mach:
            sh = mach["shares_percent"]
            counting = sh["refcounts"] / sh["jit"]
            line += (
                f"; numba's reference counting is {counting:.0%} of the compiled kernels' time, and the "
                f"loop takes {k['loop_ms'] / arithmetic_estimate(res):.1f}× its arithmetic (goal 1.5×)"
            )
    P4 = res["P4"]["default: threads"]
    lines.append(
        f"{line}. Monte Carlo on {res['P4']['cores']} cores: {P4['runs_per_s']:.0f} runs/s "
        f"(goal {GOALS['P4']:g}: {verdict(P4['runs_per_s'] >= GOALS['P4'])})."
    )
    P6 = res["P6"]
    line = (
        "- **The first minute.** A new process imports the package and runs the paper, the compiled "
        f"model cached, in {P6['cached']['median']:.1f} s"
    )
    cp = P6.get("compile_profile")
    first = cp["first"] if cp else P6["first_ever"]["median"]
    line += (
        f"; the first compile on a new machine takes {first:.0f} s for the paper's run "
        f"(goal {GOALS['P6_first']:g} s: {verdict(first <= GOALS['P6_first'])})"
    )
    if cp:
        all_ok = verdict(cp["all"] <= GOALS["P6_all"])
        line += f", {cp['all']:.0f} s for everything (goal {GOALS['P6_all']:g} s: {all_ok})"
    lines.append(line + "; `make` compiles it once, at set-up.")
    F = res["F"]["figures"]
    total = F["total"] if isinstance(F, dict) else F
    line = (
        f"- **`make figures`** with nothing cached: {total / 60:.1f} min "
        f"(goal {GOALS['F'] / 60:g} min: {verdict(total <= GOALS['F'])})"
    )
    if isinstance(F, dict):
        big = sorted(F["stages"], key=lambda st: -st[1])[:3]
        line += "; the largest stages: " + "; ".join(f"{n.rstrip(':')} {t / 60:.1f} min" for n, t in big)
    notebooks = res["F"]["notebooks"]
    slow = [f"{n} ({t:.0f} s)" for n, t in notebooks.items() if t > GOALS["F_nb"]]
    line += f". Every notebook runs headless in under {GOALS['F_nb']:g} s" + (
        f" but {', '.join(slow)}" if slow else ""
    )
    lines.append(line + ".")
    if "M" in res:
        m = res["M"]
        top = "; ".join(f"{Path(f).stem} {t / 60:.1f} min" for f, t in _largest(m["files"], 3))
        lines.append(
            f"- **`make test`** once `.venv` exists, the compile included: {m['wall'] / 60:.1f} min "
            f"(goal {GOALS['M'] / 60:g} min: {verdict(m['wall'] <= GOALS['M'] and m['returncode'] == 0)}); "
            f"the longest files: {top}."
        )
    if "S" in res:
        s = res["S"]
        where = ", ".join(
            f"{name} {1e3 * s[key]['shown']['median']:.0f} ms"
            for key, name in (("jupyterlab", "JupyterLab"), ("voila", "Voilà"))
            if key in s and "shown" in s[key]
        )
        lines.append(
            f"- **The sliders**, from a key press to the new picture in Chromium: {where} "
            f"(goal {1e3 * GOALS['P5']:g} ms; [what the time is](benchmarks/README.md#the-sliders-s))."
        )
    return "\n".join(lines) + "\n"


def write_docs(res) -> list[Path]:
    """The pages written from ``results.json``: the sliders' and K's tables, the whole table and
    the README's summary; then their copies in the READMEs' include blocks."""
    pages = {
        HERE / "sliders.md": browser.markdown(res),
        HERE / "table.md": res["table"] + "\n",
        HERE / "summary.md": summary(res),
    }
    if "K" in res:
        pages[HERE / "profile.md"] = kprofile.document(res["K"])
    for path, text in pages.items():
        atomic_write(path, text.encode("utf-8"))
    includes.update(HERE / "README.md")
    includes.update(ROOT / "README.md")
    return list(pages)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--quick", action="store_true", help="fewer runs (to try the script out)")
    p.add_argument("--peer-python", help="a Python with ir-sim installed (default: this one, if it has it)")
    p.add_argument("--peer-x-python", help="a Python with irsim-x installed (default: irsim-x skipped)")
    p.add_argument("--out", default=str(HERE / "results.json"), help="where to write the results")
    p.add_argument(
        "--only",
        help="measure only these figures (comma-separated) and print them; results.json is kept",
    )
    p.add_argument(
        "--merge",
        action="store_true",
        help="with --only: write the figures measured into the results.json of the last full run",
    )
    p.add_argument(
        "--docs",
        action="store_true",
        help="measure nothing: write the pages of the recorded results.json again",
    )
    args = p.parse_args(argv)
    if args.docs:
        res = json.loads((HERE / "results.json").read_text(encoding="utf-8"))
        res["table"] = table(res)
        print("wrote", ", ".join(str(p) for p in write_docs(res)))
        return
    if args.merge and not args.only:
        p.error("--merge needs --only: the figures to measure again")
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
        ("baseline", lambda: baseline(reps)),
        ("loop baseline", lambda: loop_baseline(reps)),
        ("O", lambda: o_cluttered(reps)),
        ("K", lambda: k_profile(reps)),
        ("T", lambda: t_trackers(reps)),
        ("P2", lambda: p2(reps)),
        ("P3", lambda: p3(reps)),
        ("P4", lambda: p4(reps, 100 if args.quick else 400)),
        ("P4 cluster", lambda: p4_cluster(reps, 100 if args.quick else 400)),
        ("P5", lambda: p5(reps)),
        ("S", lambda: sliders_in_chromium(15 if args.quick else browser.PRESSES)),
        ("P6", lambda: p6(reps, 1 if args.quick else reps)),
        ("F", lambda: {"figures": f_figures(), "notebooks": f_notebooks()}),
        ("M", suite),
        ("peer", lambda: peer(reps, args.peer_python, _ours(res, args.out), args.peer_x_python)),
    ]
    if args.only:
        wanted = {w.strip() for w in args.only.split(",")}
        unknown = wanted - {name for name, _ in steps}
        if unknown:
            p.error(f"--only: unknown figures {sorted(unknown)}; choose from {[n for n, _ in steps]}")
        steps = [(name, fn) for name, fn in steps if name in wanted]
    for name, fn in steps:
        t0 = time.perf_counter()
        print(f"measuring {name} ...", end=" ", flush=True)
        res[name] = fn()
        print(f"{time.perf_counter() - t0:.0f} s", flush=True)
    res["machine"]["load_average_after"] = list(os.getloadavg())
    out = Path(args.out)
    if args.only and args.merge:  # the figures measured again, into the last full run
        measured, machine = {name: res[name] for name, _ in steps}, res["machine"]
        res = json.loads(out.read_text(encoding="utf-8"))
        res.update(measured)
        before = res.get("remeasured", {})
        before = {} if "machine" in before else before  # the older record: one run's figures alone
        res["remeasured"] = {**before, **{name: machine for name in measured}}  # figure -> its machine
    elif args.only:  # a partial run: its figures printed, results.json left as it was
        print(json.dumps({name: res[name] for name, _ in steps}, indent=1))
        return
    res["table"] = table(res)
    print()
    print(res["table"])
    load = res["machine"] if not args.merge else machine
    print(f"\nload average before {load['load_average_before']}, after {load['load_average_after']}")
    fd, tmp = tempfile.mkstemp(dir=out.parent, prefix=f".{out.name}.", suffix=".tmp")
    with os.fdopen(fd, "w") as fh:
        json.dump(res, fh, indent=2, sort_keys=True)
        fh.write("\n")
    os.replace(tmp, out)
    print(f"wrote {out}")
    if out == HERE / "results.json":  # the recorded run: the pages written from it
        written = write_docs(res)
        print(f"wrote {', '.join(str(p) for p in written)} and their copies in the READMEs")


if __name__ == "__main__":
    main()
