"""Small argument checks shared by the parameter dataclasses and public functions.

Every check raises :class:`ValueError` whose message names the parameter and says what is
allowed, so that a user's mistake is answered in one readable line.
"""

from __future__ import annotations

import math

import numpy as np


def finite(name: str, value: float) -> float:
    """Return ``value`` as a float, or raise if it is not a finite real number."""
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a finite number, got {value!r}") from None
    if not math.isfinite(x):
        raise ValueError(f"{name} must be a finite number, got {value!r}")
    return x


def positive(name: str, value: float) -> float:
    """Return ``value`` as a float, or raise unless it is finite and > 0."""
    x = finite(name, value)
    if x <= 0.0:
        raise ValueError(f"{name} must be > 0, got {value!r}")
    return x


def non_negative(name: str, value: float) -> float:
    """Return ``value`` as a float, or raise unless it is finite and >= 0."""
    x = finite(name, value)
    if x < 0.0:
        raise ValueError(f"{name} must be >= 0, got {value!r}")
    return x


def choice(name: str, value: str, allowed: tuple[str, ...]) -> str:
    """Return ``value``, or raise unless it is one of ``allowed``."""
    if value not in allowed:
        raise ValueError(f"{name} must be one of {', '.join(map(repr, allowed))}; got {value!r}")
    return value


def points_array(name: str, points, min_points: int = 0) -> np.ndarray:
    """Return ``points`` as a float array of shape (n, 2) with finite entries."""
    try:
        p = np.asarray(points, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be an array of shape (n, 2) of numbers") from None
    if p.ndim != 2 or p.shape[1] != 2:
        raise ValueError(f"{name} must have shape (n, 2), got shape {p.shape}")
    if not np.all(np.isfinite(p)):
        bad = int(np.count_nonzero(~np.isfinite(p).all(axis=1)))
        raise ValueError(f"{name} must be finite; {bad} row(s) hold NaN or inf")
    if p.shape[0] < min_points:
        raise ValueError(f"{name} needs at least {min_points} points, got {p.shape[0]}")
    return p
