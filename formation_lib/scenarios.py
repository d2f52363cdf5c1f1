"""Ready-made scenarios: the paper's three (section V), one per detection mode.

The values themselves, and the reasons for those the paper leaves open, live in
:mod:`formation_lib.parameters`; this module only picks them.
"""

from __future__ import annotations

from dataclasses import fields

from . import _validate as check
from .parameters import MODES, Scenario

#: The figures of the paper each mode reproduces: (trajectory figure, error figure).
PAPER_FIGURES = {"exact": (7, 8), "separate": (9, 10), "cooperative": (11, 12)}


def paper(mode: str = "cooperative", **changes) -> Scenario:
    """The paper's scenario for a detection mode, with optional field changes.

    Parameters
    ----------
    mode : {"exact", "separate", "cooperative"}
        ``exact``: accurate leader position (Figs. 7-8); ``separate``: each robot detects the
        leader from its own range data (Figs. 9-10); ``cooperative``: from the data of all
        robots (Figs. 11-12).
    **changes
        Any :class:`~formation_lib.parameters.Scenario` field, e.g. ``duration=5.0``.
    """
    check.choice("mode", mode, MODES)
    allowed = {f.name for f in fields(Scenario)} - {"mode"}
    unknown = sorted(set(changes) - allowed)
    if unknown:
        raise ValueError(f"unknown scenario field(s) {unknown}; allowed: {', '.join(sorted(allowed))}")
    return Scenario(mode=mode, **changes)
