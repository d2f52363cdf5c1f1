"""The paper's claims about its three runs (section V), as tests of any three runs.

One starting configuration is simulated in the three detection modes; the claims compare
their steady-state errors (the distance error d_S averaged over the last
``STEADY_FRACTION`` of the run, per robot):

* **C1** (Figs. 7-8): with the exact leader position the robots converge: every robot's
  error is under ``C1_BOUND``.
* **C2** (Figs. 9-10): with each robot's own detection they do not: the separate error is at
  least ``C2_RATIO`` times the cooperative one. The paper says it of the formation; it is
  stated twice, for the worse robot (``c2_worse``) and for every robot (``c2_both``), which
  hold in different regions.
* **C3** (Figs. 11-12): with the pooled detection they converge: every robot's error is
  under ``C3_BOUND``, and the worse robot does better than with separate detection.

The paper's C4 (the ellipse encloses the range data) is a property of the heuristic alone,
tested on its own (``tests/test_claims.py``, ``tests/test_properties.py``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import _validate as check

#: [-] fraction of a run over which the steady-state error is averaged: the last 10 %.
STEADY_FRACTION = 0.1
#: [m] C1: every robot within 5 mm of its node with the exact leader (the README's bound).
C1_BOUND = 0.005
#: [-] C2: the separate error at least twice the cooperative one.
C2_RATIO = 2.0
#: [m] C3: every robot within 1 cm of its node with the pooled detection.
C3_BOUND = 0.01


@dataclass(frozen=True)
class Claims:
    """Which claims hold for one starting configuration, and the errors behind them [m]."""

    c1: bool
    c2_worse: bool
    c2_both: bool
    c3: bool
    exact: tuple[float, ...]
    separate: tuple[float, ...]
    cooperative: tuple[float, ...]


def evaluate(exact, separate, cooperative) -> Claims:
    """The claims for the steady-state errors (one per robot, [m]) of the three modes' runs."""
    e, s, c = (
        check.real_array(name, value, shape=(None,), what="(N,), one error per robot [m]")
        for name, value in (("exact", exact), ("separate", separate), ("cooperative", cooperative))
    )
    if not len(e) == len(s) == len(c) >= 1:
        raise ValueError(
            f"exact, separate and cooperative need one error per robot each, got {len(e)}, {len(s)}, {len(c)}"
        )
    return Claims(
        c1=bool(np.all(e < C1_BOUND)),
        c2_worse=bool(s.max() >= C2_RATIO * c.max()),
        c2_both=bool(np.all(s >= C2_RATIO * c)),
        c3=bool(np.all(c < C3_BOUND) and c.max() < s.max()),
        exact=tuple(map(float, e)),
        separate=tuple(map(float, s)),
        cooperative=tuple(map(float, c)),
    )
