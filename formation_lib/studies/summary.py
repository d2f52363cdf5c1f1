"""One run reduced to the few numbers a study uses: :class:`RunSummary`, :func:`summarize`.

The reduction runs where the run was simulated (a worker thread or process, a machine of a
cluster), so only the summary travels back; it is also the default ``reduce`` of the
resumable sweep (:func:`formation_lib.studies.sweep.sweep`), whose table's columns
:meth:`RunSummary.from_columns` reads back.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from ..claims import STEADY_FRACTION
from ..simulation import SimResult

__all__ = ["STEADY_FRACTION", "RunSummary", "summarize"]


@dataclass(frozen=True)
class RunSummary:
    """The figures of one run that the studies use.

    Attributes
    ----------
    steady_state_error : tuple of float
        Mean distance error d_S over the last ``STEADY_FRACTION`` of the run, per robot [m].
    estimate_error : tuple of float
        Mean distance of each robot's leader estimate from the true leader over the same
        window [m] (0 in ``exact`` mode).
    first_detection : float
        Time of the first detection by any robot [s]; NaN if none (always in ``exact``).
    saturated : bool
        Whether the set-point of eq. (14) was clipped anywhere.
    """

    steady_state_error: tuple[float, ...]
    estimate_error: tuple[float, ...]
    first_detection: float
    saturated: bool

    @classmethod
    def from_columns(cls, row: Mapping, n_robots: int) -> RunSummary:
        """The summary of one row of a sweep's table (:func:`formation_lib.studies.sweep.columns`)."""
        return cls(
            steady_state_error=tuple(float(row[f"steady_state_error_{i}"]) for i in range(1, n_robots + 1)),
            estimate_error=tuple(float(row[f"estimate_error_{i}"]) for i in range(1, n_robots + 1)),
            first_detection=float(row["first_detection"]),
            saturated=bool(row["saturated"]),
        )

    @property
    def worst_error(self) -> float:
        """Steady-state formation error of the worse robot [m]."""
        return max(self.steady_state_error)

    @property
    def worst_estimate_error(self) -> float:
        """Steady-state detection error of the worse robot [m]."""
        return max(self.estimate_error)


def summarize(result: SimResult, fraction: float = STEADY_FRACTION) -> RunSummary:
    """Reduce a run to its :class:`RunSummary`."""
    start = int(np.floor(len(result.t) * (1.0 - fraction)))
    detected = np.isfinite(result.ellipse[..., 0]).any(axis=1)
    first = float(result.t[np.argmax(detected)]) if detected.any() else math.nan
    return RunSummary(
        steady_state_error=tuple(float(e) for e in result.steady_state_error(fraction)),
        estimate_error=tuple(float(e) for e in result.estimate_error[start:].mean(axis=0)),
        first_detection=first,
        saturated=bool(result.saturated.any()),
    )
