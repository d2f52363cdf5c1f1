"""Shared fixtures: the paper's three runs are simulated once per test session.

Hypothesis profiles: ``ci`` (loaded when the environment has ``CI=true``) is derandomised,
so every CI run tries the same examples, with a fixed number of them; ``dev`` (otherwise)
draws fresh examples each run and keeps failures in ``.hypothesis/`` to replay them.
``HYPOTHESIS_PROFILE=ci`` selects a profile by hand. Tests that run simulations per example
set their own, smaller ``max_examples``. ``make test-random`` runs every Hypothesis test (the
``hypothesis`` marker, which Hypothesis gives them) with ``dev``: fresh examples each run.
"""

import os

import matplotlib
import pytest
from hypothesis import settings

matplotlib.use("Agg")

settings.register_profile("ci", derandomize=True, max_examples=400, deadline=None, database=None)
# dev: a failure prints the line that reproduces it (print_blob) and is replayed from
# .hypothesis/ on every run until fixed; fixed ones are pinned with @example in the test.
settings.register_profile("dev", max_examples=200, deadline=None, print_blob=True)
settings.load_profile(
    os.environ.get("HYPOTHESIS_PROFILE") or ("ci" if os.environ.get("CI") == "true" else "dev")
)

from formation_lib import scenarios, simulate  # noqa: E402
from formation_lib.parameters import MODES  # noqa: E402


@pytest.fixture(scope="session")
def paper_results():
    """``{mode: SimResult}`` for the paper's scenario in every detection mode."""
    return {mode: simulate(scenarios.paper(mode)) for mode in MODES}
