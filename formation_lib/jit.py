"""How the model runs: compiled by numba when it imports and works, plain Python otherwise.

Every equation of the model is written once, as a small function in the module named after
its idea (:mod:`~formation_lib.kinematics`, :mod:`~formation_lib.controller`, ...), and
decorated with :func:`kernel`. This module alone decides what that decorator does:

* **compiled** (the default when numba imports and compiles a probe): ``numba.njit`` with an
  on-disk cache, the GIL released (so threads run simulations side by side) and NumPy's
  error model (a division by zero gives inf or NaN, as in NumPy, rather than raising);
* **interpreted**, the very same functions left as Python: when numba is missing or broken,
  or when the environment variable ``FORMATION_LAB_JIT=0`` asks for it (for teaching,
  stepping through the loop in a debugger, or a machine without numba). It is about a
  hundred times slower and otherwise the same model, step for step.

The choice is made once, when the package is imported; :data:`COMPILED` says which, and
:data:`WHY_INTERPRETED` why not compiled. A user who did not ask for the interpreted model
gets one :class:`CompileWarning` naming the reason.
"""

from __future__ import annotations

import os
import warnings

#: Environment variable: "0" runs the model interpreted; anything else (or unset) compiles it.
ENV = "FORMATION_LAB_JIT"

#: Options of every compiled kernel: cached on disk (only the first use on a machine compiles),
#: no GIL (threads in parallel), NumPy's floating-point error model.
OPTIONS = {"cache": True, "nogil": True, "error_model": "numpy"}


class CompileWarning(RuntimeWarning):
    """The model runs interpreted although compilation was not turned off."""


def _probe(numba):
    """Compile (or load from the cache) a two-line kernel and run it: does numba work here?"""

    def twice(x):
        return 2.0 * x

    return numba.njit(**OPTIONS)(twice)(1.5) == 3.0


def _decide():
    if os.environ.get(ENV, "").strip() == "0":
        return None, f"{ENV}=0"
    try:
        import numba
    except Exception as exc:  # not installed, or an install that fails on import
        return None, f"numba cannot be imported ({type(exc).__name__}: {exc})"
    try:
        if not _probe(numba):
            return None, "numba compiles a probe kernel to a wrong result"
    except Exception as exc:  # no compiler back end, an unusable cache, ...
        return None, f"numba cannot compile here ({type(exc).__name__}: {exc})"
    return numba, None


_NUMBA, WHY_INTERPRETED = _decide()

#: Whether the kernels are compiled (True) or run as plain Python (False).
COMPILED = _NUMBA is not None

if not COMPILED and not WHY_INTERPRETED.startswith(ENV):
    warnings.warn(
        f"formation_lib runs interpreted, about 100 times slower: {WHY_INTERPRETED}",
        CompileWarning,
        stacklevel=2,
    )


def kernel(fn):
    """Compile ``fn`` with numba (see :data:`OPTIONS`), or return it unchanged if interpreted."""
    if _NUMBA is None:
        return fn
    return _NUMBA.njit(**OPTIONS)(fn)


def python_function(fn):
    """The plain Python function behind a kernel (``fn`` itself when interpreted)."""
    return getattr(fn, "py_func", fn)
