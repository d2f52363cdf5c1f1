"""The compile switch (formation_lib.jit): a damaged or impossible cache is never an error."""

import os
import subprocess
import sys

#: Two small kernels, one calling another (a fraction of a second to compile: the cache's
#: behaviour does not depend on a kernel's size, and each run here compiles anew).
PROBE = (
    "import warnings; warnings.simplefilter('always');"
    "import formation_lib as f;"
    "from formation_lib.kinematics import arc, local_point;"
    "print(f.COMPILED, arc(0.3, 0.1, 0.5, 0.1), local_point(1.0, 2.0, 0.5, 0.25, 0.3))"
)


def run(code, **env):
    full = {k: v for k, v in os.environ.items() if k not in ("FORMATION_LAB_JIT", "NUMBA_CACHE_DIR")}
    full.update(env)
    return subprocess.run([sys.executable, "-c", code], env=full, capture_output=True, text=True, timeout=600)


def test_a_corrupted_cache_is_compiled_again_with_one_warning(tmp_path):
    cache = tmp_path / "cache"
    first = run(PROBE, NUMBA_CACHE_DIR=str(cache))
    assert first.returncode == 0, first.stderr
    assert first.stdout.startswith("True ") and "CompileWarning" not in first.stderr
    entries = [p for p in cache.rglob("*") if p.suffix in (".nbi", ".nbc")]
    assert entries  # the kernels were cached there
    for p in entries:
        p.write_bytes(b"\x80\x04not a pickle")
    damaged = run(PROBE, NUMBA_CACHE_DIR=str(cache))
    assert damaged.returncode == 0, damaged.stderr
    assert damaged.stdout == first.stdout  # the same answer, compiled
    assert damaged.stderr.count("CompileWarning: a cached compiled kernel could not be read") == 1
    again = run(PROBE, NUMBA_CACHE_DIR=str(cache))  # the entries were written anew
    assert again.returncode == 0 and again.stdout == first.stdout and "CompileWarning" not in again.stderr


def test_no_cache_folder_compiles_without_caching_and_says_so():
    code = (  # every cache folder refuses to be created or written, as on a read-only install
        "import numba.core.caching as c\n"
        "def refuse(self): raise OSError(30, 'Read-only file system')\n"
        "c._CacheLocator.ensure_cache_path = refuse\n" + PROBE
    )
    p = run(code)
    assert p.returncode == 0, p.stderr
    assert p.stdout.startswith("True ")
    assert p.stderr.count("CompileWarning: compiled kernels cannot be cached here") == 1


def test_numba_that_fails_on_import_runs_interpreted_and_says_so():
    code = (
        "import sys, types; bad = types.ModuleType('numba');"
        "bad.__getattr__ = lambda name: (_ for _ in ()).throw(OSError('broken install'));"
        "sys.modules['numba'] = bad\n" + PROBE
    )
    p = run(code)
    assert p.returncode == 0, p.stderr
    assert p.stdout.startswith("False ")
    assert "CompileWarning: formation_lib runs interpreted" in p.stderr


def test_the_fast_entry_runs_the_loop_numba_chose_and_types_other_kinds_anew():
    """``jit.entry``: the compiled loop called directly, after numba typed a first call, gives
    the log numba's own call gives, bit for bit; arguments of another kind (a read-only
    array, another dtype) are not taken for the kind kept."""
    import numpy as np

    from formation_lib import jit, scenarios
    from formation_lib.closed_loop import closed_loop
    from formation_lib.run_plan import guesses_of, leader_motion, new_run, nodes_of, plan_run, world_of

    if not jit.COMPILED:
        assert jit.entry(closed_loop) is closed_loop
        return
    sc = scenarios.paper("cooperative").replace(duration=3.0)
    leader = leader_motion(sc)
    plan = plan_run(sc, leader, nodes_of(sc, leader), guesses_of(sc))
    fast, logs = jit.entry(closed_loop), []
    for call in (closed_loop, fast, fast):  # numba, numba again (kept), the kept entry
        state, stores, objects, log = new_run(plan)
        call(plan, world_of(plan), state, stores, objects, np.random.default_rng(7), log)
        logs.append(log)
    for log in logs[1:]:
        assert log.tobytes() == logs[0].tobytes()
    a = np.zeros(3)
    assert jit._kind(a) != jit._kind(a.astype(np.float32))
    frozen = a.copy()
    frozen.flags.writeable = False
    assert jit._kind(a) != jit._kind(frozen)
    assert jit._kind(a) != jit._kind(np.zeros((3, 2))[:, 0])  # not contiguous: another layout
    assert jit._kind((1, 2.0)) != jit._kind((1.0, 2.0))
    assert jit._kind(2**63) != jit._kind(1)  # uint64 against int64
    assert jit._kind([1.0]) is jit._UNKNOWN  # a list: numba's call every time
