"""Small argument checks shared by the parameter dataclasses and public functions.

Every check raises :class:`ValueError` whose message names the parameter and says what is
allowed, so that a user's mistake is answered in one readable line. A number is a real
number: ``bool`` (an ``int`` subclass) and strings such as ``"0.5"`` are refused, not
converted, so that a flag or an unparsed text field cannot pass for a value.
"""

from __future__ import annotations

import math
import numbers
from os import PathLike

import numpy as np

_REAL_KINDS = "iuf"  # numpy dtype kinds that hold real numbers (signed, unsigned, float)
_SMALL = 32  # arrays up to this size are checked element by element


def is_real(value) -> bool:
    """Whether ``value`` is a real number (not a bool, not a string, not a container)."""
    if isinstance(value, bool | np.bool_):
        return False
    if isinstance(value, numbers.Real):
        return True
    return isinstance(value, np.ndarray) and value.ndim == 0 and value.dtype.kind in _REAL_KINDS


def printable(text) -> str:
    """``text`` on one line, safe to print to a terminal: every character that is not printable
    (C0 and C1 controls such as ESC, BEL and newline, format characters such as a bidirectional
    override, lone surrogates of an undecodable file name) escaped as ``repr`` would write it."""
    return "".join(c if c.isprintable() else repr(c)[1:-1] for c in str(text))


def describe(value) -> str:
    """``value`` for an error message: one printable line of at most 60 characters, with its
    type unless it is a real number."""
    text = printable(" ".join(repr(value).split()))  # one line, whatever the value's repr
    if len(text) > 60:
        text = text[:57] + "..."
    return f"{text} ({type(value).__name__})" if not is_real(value) else text


def finite(name: str, value) -> float:
    """Return ``value`` as a float, or raise if it is not a finite real number."""
    if not is_real(value):
        raise ValueError(f"{name} must be a finite number, got {describe(value)}")
    try:
        x = float(value)
    except OverflowError:  # an integer beyond any float
        raise ValueError(
            f"{name} must be a finite number, got an integer of {len(str(abs(value)))} digits"
        ) from None
    if not math.isfinite(x):
        raise ValueError(f"{name} must be a finite number, got {value!r}")
    return x


def positive(name: str, value) -> float:
    """Return ``value`` as a float, or raise unless it is finite and > 0."""
    x = finite(name, value)
    if x <= 0.0:
        raise ValueError(f"{name} must be > 0, got {value!r}")
    return x


def non_negative(name: str, value) -> float:
    """Return ``value`` as a float, or raise unless it is finite and >= 0."""
    x = finite(name, value)
    if x < 0.0:
        raise ValueError(f"{name} must be >= 0, got {value!r}")
    return x


def in_range(name: str, value, low: float, high: float) -> float:
    """Return ``value`` as a float, or raise unless ``low <= value <= high``."""
    x = finite(name, value)
    if not low <= x <= high:
        raise ValueError(f"{name} must be in [{low:g}, {high:g}], got {value!r}")
    return x


def integer(name: str, value, minimum: int | None = None, maximum: int | None = None) -> int:
    """Return ``value`` as an int, or raise unless it is an integer (not a bool) in [minimum, maximum]."""
    bound = "" if minimum is None else f" >= {minimum}"
    bound += "" if maximum is None else f"{' and' if bound else ''} <= {maximum:,}"
    if isinstance(value, bool | np.bool_) or not isinstance(value, numbers.Integral):
        raise ValueError(f"{name} must be an integer{bound}, got {describe(value)}")
    if (minimum is not None and value < minimum) or (maximum is not None and value > maximum):
        raise ValueError(f"{name} must be an integer{bound}, got {describe(int(value))}")
    return int(value)


def choice(name: str, value, allowed: tuple[str, ...]) -> str:
    """Return ``value``, or raise unless it is one of ``allowed``."""
    if not isinstance(value, str) or value not in allowed:
        got = repr(value) if isinstance(value, str) else describe(value)
        if is_real(value):  # a number where a name belongs
            got += f" ({type(value).__name__})"
        raise ValueError(f"{name} must be one of {', '.join(map(repr, allowed))}; got {got}")
    return value


def flag(name: str, value) -> bool:
    """Return ``value``, or raise unless it is a bool."""
    if not isinstance(value, bool | np.bool_):
        raise ValueError(f"{name} must be True or False, got {describe(value)}")
    return bool(value)


#: The JSON types a field read from a file may be required to have, and their names.
_JSON_TYPES = {int: "integer", str: "string", list: "list", dict: "object"}


def json_type(name: str, value, kind: type):
    """Return ``value``, or raise unless it has the JSON type ``kind`` (int, str, list or dict).

    What a file's reader gets from :func:`json.loads`: an integer is an ``int``, not a float
    of the same value (``1.0``) nor a bool (``true``)."""
    if not isinstance(value, kind) or (kind is int and isinstance(value, bool)):
        raise ValueError(f"{name} must be a JSON {_JSON_TYPES[kind]}, got {describe(value)}")
    return value


def instance(name: str, value, cls: type):
    """Return ``value``, or raise unless it is an instance of ``cls``."""
    if not isinstance(value, cls):
        raise ValueError(f"{name} must be a {cls.__name__}, got {type(value).__name__}")
    return value


def path(name: str, value):
    """Return ``value``, or raise unless it is a file path (str or os.PathLike)."""
    if not isinstance(value, str | PathLike) or str(value) == "":
        raise ValueError(f"{name} must be a file path (str or pathlib.Path), got {describe(value)}")
    return value


def _non_number(value):
    """The first entry of a nested list/tuple that is not a real number, or None."""
    stack = [value]
    while stack:
        item = stack.pop()
        if isinstance(item, list | tuple):
            stack.extend(reversed(item))
        elif isinstance(item, np.ndarray):
            if item.dtype.kind not in _REAL_KINDS:
                return item
        elif not is_real(item):
            return item
    return None


def _non_array(name: str, value, what: str) -> str | None:
    """What makes ``value`` no array of numbers (for the message), or None if it may be one."""
    if isinstance(value, np.ndarray):
        bad = value
    elif isinstance(value, list | tuple):
        bad = _non_number(value)
    elif is_real(value):
        bad = None
    else:
        bad = value
    if bad is None:
        return None
    kind = f"dtype {bad.dtype}" if isinstance(bad, np.ndarray) else describe(bad)
    return f"{name} must be an array of numbers{' of shape ' + what if what else ''}, got {kind}"


def _as_floats(name: str, value, what: str) -> np.ndarray:
    """``value`` as a float array, or a ValueError saying why it is none."""
    if isinstance(value, np.ma.MaskedArray | np.matrix):
        raise ValueError(f"{name} must be a plain array of numbers, got a {type(value).__name__}")
    if isinstance(value, np.ndarray) and value.dtype.kind in _REAL_KINDS:  # the common case, fast
        return value if value.dtype == np.float64 else value.astype(float)
    if type(value) is float or type(value) is np.float64:  # a plain number
        return np.float64(value)
    message = _non_array(name, value, what)
    if message:
        raise ValueError(message)
    try:
        return np.asarray(value, dtype=float)
    except (TypeError, ValueError, OverflowError):  # ragged nesting, or an int beyond float
        raise ValueError(
            f"{name} must be a rectangular array of numbers{' of shape ' + what if what else ''}"
        ) from None


def _check_shape(name: str, arr: np.ndarray, shape: tuple | None, trailing: tuple, what: str) -> None:
    expected = what or (str(shape) if shape is not None else f"(..., {', '.join(map(str, trailing))})")
    if shape is not None and (
        arr.ndim != len(shape) or any(s is not None and s != n for s, n in zip(shape, arr.shape))
    ):
        raise ValueError(f"{name} must have shape {expected}, got shape {arr.shape}")
    if trailing and (arr.ndim < len(trailing) or arr.shape[arr.ndim - len(trailing) :] != tuple(trailing)):
        raise ValueError(f"{name} must have shape {expected}, got shape {arr.shape}")


def _small_ok(name: str, arr: np.ndarray, allow_nan: bool, low: float | None) -> bool:
    """Whether a small array passes, checked in plain Python (faster there than NumPy for the
    per-sample calls of a simulation); False sends it to :func:`_check_values` for the message."""
    values = arr.ravel().tolist()
    if any(map(math.isinf, values)) or not (allow_nan or all(map(math.isfinite, values))):
        return False
    if low is not None and any(x < low for x in values):
        raise ValueError(f"{name} must be >= {low:g}, got {min(x for x in values if x == x)!r}")
    return True


def _check_values(name: str, arr: np.ndarray, allow_nan: bool, low: float | None) -> None:
    ok = ~np.isinf(arr) if allow_nan else np.isfinite(arr)
    if not ok.all():
        rows = int(np.count_nonzero(~ok.reshape(arr.shape[0], -1).all(axis=1))) if arr.ndim > 1 else None
        where = f"; {rows} row(s) hold {'inf' if allow_nan else 'NaN or inf'}" if rows else ""
        raise ValueError(f"{name} must be finite{where}")
    if low is not None and np.any(arr < low):
        raise ValueError(f"{name} must be >= {low:g}, got {float(np.nanmin(arr))!r}")


def real_array(
    name: str,
    value,
    *,
    shape: tuple | None = None,
    trailing: tuple = (),
    allow_nan: bool = False,
    low: float | None = None,
    what: str = "",
) -> np.ndarray:
    """Return ``value`` as a float array of real, finite numbers, or raise.

    Parameters
    ----------
    name : str
        The parameter's name, for the message.
    shape : tuple, optional
        Required shape; ``None`` entries match any length.
    trailing : tuple
        Required trailing dimensions, e.g. ``(3,)`` for poses of shape ``(..., 3)``.
    allow_nan : bool
        Accept NaN (a documented "missing" value); inf is refused anyway.
    low : float, optional
        Smallest allowed value (NaN entries, where allowed, are not compared).
    what : str
        How to describe the expected shape in the message, e.g. ``"(n, 2)"``.
    """
    arr = _as_floats(name, value, what)
    _check_shape(name, arr, shape, trailing, what)
    if arr.size <= _SMALL and _small_ok(name, arr, allow_nan, low):
        return arr
    _check_values(name, arr, allow_nan, low)
    return arr


def numbers_tuple(name: str, value, min_length: int = 1) -> tuple[float, ...]:
    """A scalar or a flat sequence of finite numbers as a tuple of floats."""
    if is_real(value):
        items = (value,)
    elif isinstance(value, np.ndarray) and value.ndim == 1:
        items = tuple(value)
    elif isinstance(value, list | tuple) and not any(isinstance(x, list | tuple | np.ndarray) for x in value):
        items = tuple(value)
    else:
        raise ValueError(f"{name} must be a number or a flat sequence of numbers, got {describe(value)}")
    out = tuple(finite(name, x) for x in items)
    if len(out) < min_length:
        raise ValueError(f"{name} must hold at least {min_length} number(s), got {len(out)}")
    return out


#: [m] largest coordinate a point set may have: the squares of larger ones (distances, the
#: ellipse's b_i) overflow a float.
MAX_COORDINATE = 1e150


def points_array(name: str, points, min_points: int = 0) -> np.ndarray:
    """Return ``points`` as a float array of shape (n, 2) with finite entries below ``MAX_COORDINATE``."""
    p = real_array(name, points, shape=(None, 2), what="(n, 2)")
    if p.shape[0] < min_points:
        raise ValueError(f"{name} needs at least {min_points} points, got {p.shape[0]}")
    if p.size and np.abs(p).max() > MAX_COORDINATE:
        raise ValueError(
            f"{name} must have coordinates of magnitude at most {MAX_COORDINATE:g} (their squares overflow), "
            f"got {np.abs(p).max():g}"
        )
    return p
