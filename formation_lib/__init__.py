"""formation_lib: cooperative on-line object detection with a multi-robot formation.

A reimplementation of the paper's model (sections II-V): unicycle followers keep a dynamical
virtual structure around a leader whose position they estimate on-line by enclosing their
range data with an ellipse.
"""

from . import jit, scenarios
from .batch import simulate_many
from .detection import PointStore
from .ellipse import Ellipse, heuristic_ellipse
from .jit import COMPILED
from .leader import LeaderProfile
from .logs import load_log, write_log
from .parameters import (
    ControllerParams,
    DetectionParams,
    Formation,
    LeaderParams,
    RobotParams,
    Scenario,
    SensorParams,
)
from .simulation import (
    CollisionWarning,
    FeasibilityWarning,
    InformationWarning,
    SimResult,
    check_feasibility,
    simulate,
)
from .version import __version__  # noqa: E402

__all__ = [
    "ControllerParams",
    "DetectionParams",
    "Ellipse",
    "CollisionWarning",
    "FeasibilityWarning",
    "InformationWarning",
    "COMPILED",
    "PointStore",
    "Formation",
    "LeaderParams",
    "LeaderProfile",
    "RobotParams",
    "Scenario",
    "SensorParams",
    "SimResult",
    "check_feasibility",
    "heuristic_ellipse",
    "jit",
    "load_log",
    "scenarios",
    "simulate",
    "simulate_many",
    "write_log",
    "__version__",
]
