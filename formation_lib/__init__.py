"""formation_lib: cooperative on-line object detection with a multi-robot formation.

A reimplementation of the paper's model (sections II-V): unicycle followers keep a dynamical
virtual structure around a leader whose position they estimate on-line by enclosing their
range data with an ellipse.
"""

from . import scenarios
from .batch import simulate_many
from .ellipse import Ellipse, heuristic_ellipse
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
from .simulation import FeasibilityWarning, SimResult, check_feasibility, simulate

__version__ = "0.1.0"

__all__ = [
    "ControllerParams",
    "DetectionParams",
    "Ellipse",
    "FeasibilityWarning",
    "Formation",
    "LeaderParams",
    "LeaderProfile",
    "RobotParams",
    "Scenario",
    "SensorParams",
    "SimResult",
    "check_feasibility",
    "heuristic_ellipse",
    "load_log",
    "scenarios",
    "simulate",
    "simulate_many",
    "write_log",
    "__version__",
]
