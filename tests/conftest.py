"""Shared fixtures: the paper's three runs are simulated once per test session."""

import matplotlib
import pytest

matplotlib.use("Agg")

from formation_lib import scenarios, simulate  # noqa: E402
from formation_lib.parameters import MODES  # noqa: E402


@pytest.fixture(scope="session")
def paper_results():
    """``{mode: SimResult}`` for the paper's scenario in every detection mode."""
    return {mode: simulate(scenarios.paper(mode)) for mode in MODES}
