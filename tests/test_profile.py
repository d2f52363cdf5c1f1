"""K, the per-phase profile of the compiled loop (``benchmarks/profile.py``): the instrumented
loop is derived from the library's source and runs the very same run, and its table names
the phases of Fig. 2.

The instrumented loop is compiled once for the module (about ten seconds), on one short run.
"""

import importlib.util
from pathlib import Path

import numpy as np
import pytest

from formation_lib import closed_loop, jit, scenarios

PATH = Path(__file__).resolve().parents[1] / "benchmarks" / "profile.py"

pytestmark = pytest.mark.skipif(not jit.COMPILED, reason="the profile measures the compiled loop")


@pytest.fixture(scope="module")
def profile():
    """benchmarks/profile.py, by path (``profile`` is also a module of the standard library)."""
    spec = importlib.util.spec_from_file_location("benchmark_profile", PATH)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module")
def short():
    return scenarios.paper("cooperative", duration=2.0)


@pytest.fixture(scope="module")
def logs(profile, short):
    """The short run's log tables: the library's loop and the instrumented one (compiled here)."""
    return profile.logs(short)


def test_instrumented_loop_logs_the_library_run_bit_for_bit(logs):
    theirs, ours = logs
    assert theirs.dtype == ours.dtype and theirs.shape == ours.shape
    for name in theirs.dtype.names:
        nan = np.issubdtype(theirs.dtype[name].base, np.inexact)
        assert np.array_equal(theirs[name], ours[name], equal_nan=nan), name


def test_cooperative_table_names_the_phases(profile, short, logs):
    result = profile.phase_profile(short, runs=3)
    phases, samples = result["phases"], result["scenario"]["samples"]
    for name in ("overlaps", "sense", "gather", "detect", "control", "ride", "control.attraction"):
        assert phases[name]["calls"] > 0, name
        assert phases[name]["ms"] > 0, name
    assert phases["sense"]["calls"] == phases["control"]["calls"] == samples
    assert phases["control.attraction"]["calls"] == samples * result["scenario"]["robots"]
    assert phases["control.attraction"]["parent"] == "control"
    top = sum(v["ms"] for v in phases.values() if v["parent"] is None)  # "other" included
    assert top == pytest.approx(result["loop_ms"], rel=0.1)  # medians: need not add up exactly
    table = profile.markdown(result)
    for name in ("sense", "detect", "control", "ride", "· attraction", "other: the loop's own bookkeeping"):
        assert f"| {name} |" in table
    assert "| segment |" not in table  # an empty world segments nothing: no row


def test_a_source_without_its_loop_or_phase_calls_is_refused(profile):
    """The transform never measures nothing: a function of another shape raises."""
    with pytest.raises(ValueError, match="no loop over the samples"):
        profile.instrument((closed_loop.estimate_source,))
    with pytest.raises(ValueError, match="no phase call in formation_lib.closed_loop.record"):
        profile.instrument((closed_loop.closed_loop, closed_loop.record))
