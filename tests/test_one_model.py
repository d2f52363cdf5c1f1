"""One model, written once: the code that runs is the code a reader edits.

* The guard against a second copy: a mutation of eq. (17) or eq. (16) in the one line where
  it is written, on a copy of the package with a fresh numba cache, changes the default run.
* Each equation of the model stands in one line of the source.
* The interpreted model (``FORMATION_LAB_JIT=0``, the same functions left as Python) gives
  the compiled one's results. They differ only where the compiled code calls the C library's
  ``hypot`` and Python its own, a few units in the last place; the closed loop must not
  amplify that. Tolerance: ``TOL`` = 1e-9 on every logged quantity, in metres or radians
  (angles compared modulo their period), and on the commands as what they do over one sample
  (v dt [m], omega dt [rad]); counts and flags exactly. This holds on the scenarios of
  ``tests/cases.py``; chaotic runs (see the README) amplify any rounding, there too.
* The Python point store (the benchmark's) is the closed loop's store.
"""

import os
import re
import shutil
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np
import pytest
from cases import CASES

import formation_lib
from formation_lib import (
    FeasibilityWarning,
    PointStore,
    RobotParams,
    jit,
    scenarios,
    simulate,
    simulate_many,
)
from formation_lib.kinematics import arc_displacement
from formation_lib.parameters import default_initial_guess
from formation_lib.sensing import cast_rays

TOL = 1e-9  # [m] or [rad]
PACKAGE = Path(formation_lib.__file__).parent
TESTS = Path(__file__).parent


def _env(**extra):
    env = {k: v for k, v in os.environ.items() if k not in ("FORMATION_LAB_JIT", "NUMBA_CACHE_DIR")}
    env.update(extra)
    return env


# --------------------------------------------------------------------------- a second copy cannot return


#: The one line of each mutation: (file, the line's text, the mutated text). Each must stand
#: exactly once in the package.
MUTATIONS = {
    "eq. (17): K_p theta~ times 2": (
        "controller.py",
        "return omega_s + k_p * theta_sp",
        "return omega_s + 2.0 * k_p * theta_sp",
    ),
    "eq. (16): sigma times 2": (
        "controller.py",
        "math.exp(-(d_s * d_s) / (sigma * sigma))",
        "math.exp(-(d_s * d_s) / ((2.0 * sigma) * (2.0 * sigma)))",
    ),
}

#: The phases of a cluttered world (``world is not None`` in the loop): a run in an empty world
#: must compile none of them (:func:`formation_lib.run_plan.world_of`).
CLUTTERED_PHASES = (
    "segmentation.segment",
    "avoidance.remember",
    "avoidance.select_controller",
    "avoidance.steer",
    "avoidance.braked_speed",
)

_PROBE = (
    "import importlib, formation_lib as f, numpy as np;"
    "r = f.simulate(f.scenarios.paper('cooperative'));"
    f"phases = {CLUTTERED_PHASES!r};"
    "kernel = lambda m, name: getattr(importlib.import_module('formation_lib.' + m), name);"
    "built = [p for p in phases if kernel(*p.split('.')).signatures] or ['none'];"
    "print(f.__file__, f.COMPILED, repr(float(np.abs(r.pose).sum())),"
    "      repr(float(r.steady_state_error().max())), ','.join(built))"
)


def _copy(root):
    shutil.copytree(PACKAGE, root / "formation_lib", ignore=shutil.ignore_patterns("__pycache__"))
    return root


def _mutate(root, name):
    file, line, mutated = MUTATIONS[name]
    path = root / "formation_lib" / file
    source = path.read_text()
    assert source.count(line) == 1, f"{name}: the line must stand once in {file}"
    path.write_text(source.replace(line, mutated))


def _start(root, cache):
    env = _env(PYTHONPATH=str(root), NUMBA_CACHE_DIR=str(cache))
    return subprocess.Popen([sys.executable, "-c", _PROBE], env=env, cwd=root, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)  # fmt: skip


def _finish(proc, root, where):
    out, err = proc.communicate(timeout=900)
    assert proc.returncode == 0, err
    path, compiled, pose_sum, worst, built = out.split()
    assert Path(path).is_relative_to(root) and compiled == "True", where  # the copy ran, compiled
    # compiled anew for an empty world: none of the cluttered world's phases with it
    assert built == "none", f"{where}: a run in an empty world compiled {built}"
    return float(pose_sum), float(worst)


def _package_cache(root, cache):
    """Fill ``cache`` (a NUMBA_CACHE_DIR) for the copy at ``root`` with the package's own
    compiled kernels, where numba looks for the copy's: its first run loads them, compiling
    nothing (without a cache of the package's, it compiles them and writes its own)."""
    from numba.core.caching import UserProvidedCacheLocator

    from formation_lib.closed_loop import closed_loop

    ours = getattr(getattr(closed_loop, "_cache", None), "_cache_path", None)
    if not ours or not Path(ours).is_dir():
        return
    module = root / "formation_lib" / "closed_loop.py"  # numba's folder is the module's folder's
    where = cache / UserProvidedCacheLocator.get_suitable_cache_subpath(str(module))
    where.mkdir(parents=True)
    for entry in Path(ours).iterdir():
        if entry.suffix in (".nbi", ".nbc"):
            shutil.copy2(entry, where / entry.name)


def test_a_mutated_equation_changes_every_default_run(tmp_path):
    """The project's guard that no second copy of the model can return: the default paper run
    of a package copy whose eq. (17) or eq. (16) was changed in its one line differs; and so
    does a run that reuses the compiled cache from before the edit (the cache of the loop is
    stamped with every model module, not only its own): the pristine copy runs first on the
    package's own compiled kernels, and the K_p copy is that copy edited, its cache kept. Each
    of the edited runs, compiled anew, compiles none of the phases of a cluttered world."""
    base = simulate(scenarios.paper("cooperative"))
    expected = (float(np.abs(base.pose).sum()), float(base.steady_state_error().max()))
    edited, cache = _copy(tmp_path / "edited"), tmp_path / "edited-cache"
    _package_cache(edited, cache)
    assert _finish(_start(edited, cache), edited, "pristine copy") == expected  # the copy is the package
    sigma = _copy(tmp_path / "sigma")
    _mutate(sigma, "eq. (16): sigma times 2")
    _mutate(edited, "eq. (17): K_p theta~ times 2")  # controller.py edited, the loop's cache kept
    runs = {"sigma": (_start(sigma, tmp_path / "sigma-cache"), sigma), "K_p": (_start(edited, cache), edited)}
    for where, (proc, root) in runs.items():  # the two compile side by side
        changed = _finish(proc, root, where)
        assert changed[0] != expected[0] and changed[1] != expected[1], f"{where} left the run unchanged"


def _source_lines(pattern):
    regex = re.compile(pattern)
    return [
        f"{p.relative_to(PACKAGE)}:{i}"
        for p in sorted(PACKAGE.rglob("*.py"))
        for i, line in enumerate(p.read_text().splitlines(), 1)
        if regex.search(line)
    ]


@pytest.mark.parametrize(
    "equation, pattern",
    [
        ("eq. (17), the K_p term", r"k_p \* \w*theta"),
        ("eq. (16), the speed blend", r"math\.exp\(-\("),
        ("eq. (16), sigma", r"sigma \* sigma"),
        ("eq. (14), the arcsin", r"math\.asin\("),
        ("eq. (1), the node's x", r"D \* math\.cos\("),
        ("eq. (2), the arc's chord", r"math\.sin\(half\) / half"),
        ("the ray cast's slab test", r"\(-h - p\) / d"),
        ("eq. (20), b_i", r"yk / math\.sqrt\(den\)"),
        ("eq. (21), the pair's frame", r"-s \* rx \+ c \* ry"),
    ],
)
def test_each_equation_is_written_once(equation, pattern):
    assert len(_source_lines(pattern)) == 1, f"{equation}: {_source_lines(pattern)}"


# --------------------------------------------------------------------------- compiled and interpreted


def assert_same_run(a, b, dt, where, tol=TOL):
    for name in a:
        x, y = a[name], b[name]
        assert x.shape == y.shape and x.dtype == y.dtype, f"{where}: {name}"
        if x.dtype.kind in "bi":
            assert np.array_equal(x, y), f"{where}: {name}"
            continue
        assert np.array_equal(np.isnan(x), np.isnan(y)), f"{where}: {name}: NaN in different places"
        diff = np.nan_to_num(y - x)
        if name in ("e_theta", "theta_tilde"):  # wrapped to [-pi, pi)
            diff = (diff + np.pi) % (2 * np.pi) - np.pi
        elif name == "pose":
            diff[..., 2] = (diff[..., 2] + np.pi) % (2 * np.pi) - np.pi
        elif name == "ellipse":  # the major axis's direction, modulo pi
            diff[..., 4] = (diff[..., 4] + 0.5 * np.pi) % np.pi - 0.5 * np.pi
        elif name in ("v", "omega"):
            diff = diff * dt
        worst = float(np.abs(diff).max())
        assert worst <= tol, f"{where}: {name}: compiled and interpreted differ by {worst:.3g}"


def test_interpreted_model_gives_the_compiled_results(tmp_path):
    assert jit.COMPILED, jit.WHY_INTERPRETED
    out = tmp_path / "interpreted.npz"
    subprocess.run(
        [sys.executable, str(TESTS / "cases.py"), str(out)],
        env=_env(FORMATION_LAB_JIT="0"),
        check=True,
        timeout=600,
    )
    interpreted = np.load(out)
    amplified = []
    for case, sc in CASES.items():
        compiled = simulate(sc, warn=False).log._asdict()
        other = {name: interpreted[f"{case}/{name}"] for name in compiled}
        # A run may amplify rounding (a robot whose own sparse data give its first ellipses):
        # there the two may differ ten times as much as the run moves when one robot's start
        # moves by one unit in the last place (conditioning); on the others, TOL.
        tol = TOL
        sensitivity = conditioning(sc)
        if sensitivity > 0.1 * TOL:
            amplified.append(case)
            tol = max(TOL, 10.0 * sensitivity)
        assert_same_run(compiled, other, sc.dt, case, tol)
    # measured: the separate runs (2-3e-6 m per ulp) and three random starts (4-5e-10 m);
    # every other case moves by less than 1e-11 m and is held to TOL
    assert len(amplified) <= 6 and "cooperative" not in amplified and "exact" not in amplified, amplified


def test_interpreted_runs_say_why(tmp_path):
    code = (
        "import warnings; warnings.simplefilter('error');"
        "import formation_lib as f;"
        "print(f.COMPILED, f.jit.WHY_INTERPRETED, f.simulate(f.Scenario(duration=0.1), warn=False).d_S.shape)"
    )
    asked = subprocess.run(
        [sys.executable, "-c", code], env=_env(FORMATION_LAB_JIT="0"), capture_output=True, text=True
    )
    assert asked.returncode == 0, asked.stderr  # asked for: no warning
    assert asked.stdout.split() == ["False", "FORMATION_LAB_JIT=0", "(11,", "2)"]
    broken = "import sys; sys.modules['numba'] = None\n" + code.replace(
        "simplefilter('error')", "simplefilter('always')"
    )
    missing = subprocess.run([sys.executable, "-c", broken], env=_env(), capture_output=True, text=True)
    assert missing.returncode == 0, missing.stderr
    assert missing.stdout.startswith("False numba cannot be imported")
    assert "CompileWarning: formation_lib runs interpreted" in missing.stderr


def conditioning(sc) -> float:
    """How far a run moves [m] when one robot's start moves by one unit in the last place (in
    y), the largest over the robots: what a single rounding does to it."""
    if sc.initial_guess is None:  # the guesses stay where they were
        sc = sc.replace(initial_guess=tuple(map(tuple, default_initial_guess(sc))))
    a = simulate(sc, warn=False)
    worst = 0.0
    for i in range(len(sc.initial_poses)):
        poses = [list(p) for p in sc.initial_poses]
        poses[i][1] = float(np.nextafter(poses[i][1], np.inf))
        b = simulate(sc.replace(initial_poses=tuple(map(tuple, poses))), warn=False)
        worst = max(worst, float(np.abs(b.pose[..., :2] - a.pose[..., :2]).max()))
    return worst


def test_same_scenario_same_bits():
    sc = CASES["noise, cooperative"]
    a, b = simulate(sc), simulate(sc)
    for name, value in a.log._asdict().items():
        assert value.tobytes() == getattr(b, name).tobytes(), name


# --------------------------------------------------------------------------- the store from Python


def test_the_python_store_is_the_loops_store():
    """The detection the benchmark replays (P2) through PointStore is the one inside the loop."""
    r = simulate(scenarios.paper("cooperative"))
    sc = r.scenario
    store = PointStore()
    estimate = r.estimate[0, 0].copy()
    for k in range(len(r.t)):
        hits, _ = cast_rays(
            r.pose[k],
            sc.robot.radius,
            sc.sensors.directions,
            sc.sensors.max_range,
            r.leader[k],
            sc.leader.side,
        )
        if store.add(hits):
            estimate = np.array(store.ellipse().center)
        assert np.array_equal(estimate, r.estimate[k, 0]), f"sample {k}"
        v, w = sc.leader.profile.commands(r.t[k])
        dx, dy, dth = (float(a) for a in arc_displacement(r.leader[k, 2], v, w, sc.dt))
        store.carry(estimate, (dx, dy), dth)
        estimate = estimate + (dx, dy)
    assert len(store.points) < 200 < r.n_points[-1, 0]  # the store is a small hull of many points


# --------------------------------------------------------------------------- many runs


def _short(i):
    from cases import random_poses

    poses, guess = random_poses(100 + i, 2)
    return scenarios.paper("cooperative", duration=2.0, initial_poses=poses, initial_guess=guess, seed=i)


def _final_pose(result):
    return result.pose[-1]


def test_simulate_many_keeps_the_order_on_any_executor():
    runs = [_short(i) for i in range(6)]
    alone = [simulate(sc) for sc in runs]
    default = simulate_many(runs, chunksize=2)  # threads: the compiled loop releases the GIL
    with ThreadPoolExecutor(2) as pool:
        threads = simulate_many(runs, executor=pool, chunksize=1)
    reduced = simulate_many(runs, chunksize=4, reduce=_final_pose)
    for a, b, c, d in zip(alone, default, threads, reduced):
        assert a.pose.tobytes() == b.pose.tobytes() == c.pose.tobytes()
        assert np.array_equal(d, a.pose[-1])
    assert [r.scenario for r in default] == runs


def test_simulate_many_reports_bad_input_and_warns_once():
    with pytest.raises(ValueError, match=r"scenarios\[1\] must be a Scenario"):
        simulate_many([_short(0), "run"])
    with pytest.raises(ValueError, match="chunksize must be an integer >= 1"):
        simulate_many([_short(0)], chunksize=0)
    slow = scenarios.paper("exact", duration=12.0, robot=RobotParams(v_max=0.12))  # the turn needs 0.16
    with pytest.warns(FeasibilityWarning) as caught:
        with ThreadPoolExecutor(1) as pool:
            simulate_many([slow, slow, slow], executor=pool)
    assert len([w for w in caught if issubclass(w.category, FeasibilityWarning)]) == 1
    assert simulate_many([]) == []
