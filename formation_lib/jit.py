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

The on-disk cache is an optimisation, never a failure: a kernel that cannot be cached (no
writable cache folder) is compiled anew in each process, and a cache entry that cannot be
read (corrupted, truncated, of another numba) is compiled again and rewritten; each says so
once in a :class:`CompileWarning`.
"""

from __future__ import annotations

import hashlib
import os
import warnings
from pathlib import Path

import numpy as np

#: Environment variable: "0" runs the model interpreted; anything else (or unset) compiles it.
ENV = "FORMATION_LAB_JIT"

#: Options of every compiled kernel: cached on disk (only the first use on a machine compiles),
#: no GIL (threads in parallel), NumPy's floating-point error model.
OPTIONS = {"cache": True, "nogil": True, "error_model": "numpy"}


class CompileWarning(RuntimeWarning):
    """The model runs interpreted although compilation was not turned off."""


_told: set[str] = set()


def _tell(kind: str, message: str) -> None:
    if kind not in _told:
        _told.add(kind)
        warnings.warn(message, CompileWarning, stacklevel=3)


def _guarded(method, kind: str, message: str, damaged=None):
    def call(*args, **kwargs):
        try:
            return method(*args, **kwargs)
        except Exception as exc:  # a damaged entry is a cache miss, not an error
            _tell(kind, f"{message} ({type(exc).__name__}: {exc})")
            if damaged is not None:
                damaged()
            return None

    return call


def _forget(cache):
    """Remove a kernel's unreadable cache index, so that the next save writes a fresh one."""

    def remove():
        index = getattr(getattr(cache, "_cache_file", None), "_index_path", None)
        if index:
            try:
                os.remove(index)
            except OSError:
                pass

    return remove


def _compile(numba, fn, options=OPTIONS):
    """``numba.njit`` with ``options``, and a cache that cannot fail (see the module notes)."""
    try:
        compiled = numba.njit(**options)(fn)
    except RuntimeError as exc:  # numba finds no folder to cache in
        _tell("uncached", f"compiled kernels cannot be cached here ({exc}); each process compiles them anew")
        return numba.njit(**{**options, "cache": False})(fn)
    _unliteral_calls(numba, compiled)
    cache = getattr(compiled, "_cache", None)
    if cache is not None and hasattr(cache, "load_overload") and hasattr(cache, "save_overload"):
        cache.load_overload = _guarded(
            cache.load_overload,
            "load",
            "a cached compiled kernel could not be read; it is compiled again",
            _forget(cache),
        )
        cache.save_overload = _guarded(
            cache.save_overload,
            "save",
            "a compiled kernel could not be written to the cache; it stays in memory",
        )
    return compiled


def _unliteral_calls(numba, compiled) -> None:
    """Compile a kernel once for the types of its arguments, never for their literal values.

    numba types a constant argument of a call between kernels (``0``, ``False``, a method
    code) as its literal value and compiles the callee anew for each; a kernel here is written
    for the type, so every call is compiled for the type alone (fewer signatures to compile).
    """
    unliteral = numba.core.types.unliteral
    template = compiled.get_call_template

    def get_call_template(args, kws):
        return template(tuple(unliteral(a) for a in args), {k: unliteral(v) for k, v in kws.items()})

    compiled.get_call_template = get_call_template


def package_stamp() -> str:
    """A hash of every module of the package's model: the stamp of all its cached kernels."""
    digest = hashlib.sha256()
    for path in sorted(Path(__file__).parent.glob("*.py")):
        digest.update(path.name.encode() + b"\0" + path.read_bytes())
    return digest.hexdigest()


def _install_locators(numba) -> None:
    """Stamp the cache of every kernel of this package with the hash of all its model modules.

    numba stamps a cached function with its own source file only, so a kernel that calls
    another module's (the loop calls the controller's) would keep running the old callee
    after that module was edited. Here any edit of any model module invalidates every
    cached kernel: the code that runs is the code a reader edits.
    """
    from numba.core import caching

    stamp = package_stamp()
    root = str(Path(__file__).parent) + os.sep

    def ours(base):
        class Locator(base):
            def get_source_stamp(self):
                return stamp

            @classmethod
            def from_function(cls, py_func, py_file):
                if not str(py_file).startswith(root):
                    return None  # another package's function: numba's own rules
                return super().from_function(py_func, py_file)

        Locator.__name__ = Locator.__qualname__ = f"FormationLab{base.__name__}"
        return Locator

    bases = (caching.UserProvidedCacheLocator, caching.InTreeCacheLocator, caching.UserWideCacheLocator)
    mine = [ours(b) for b in bases]
    caching.CacheImpl._locator_classes = mine + [
        c for c in caching.CacheImpl._locator_classes if not c.__name__.startswith("FormationLab")
    ]


def _probe(numba):
    """Compile (or load from the cache) a two-line kernel and run it: does numba work here?"""

    def twice(x):
        return 2.0 * x

    return _compile(numba, twice)(1.5) == 3.0


def _decide():
    if os.environ.get(ENV, "").strip() == "0":
        return None, f"{ENV}=0"
    try:
        import numba
    except Exception as exc:  # not installed, or an install that fails on import
        return None, f"numba cannot be imported ({type(exc).__name__}: {exc})"
    try:
        _install_locators(numba)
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
    return fn if _NUMBA is None else _compile(_NUMBA, fn)


def phase(fn):
    """A phase of the loop: a :func:`kernel` that numba inlines into its caller.

    A compiled call counts the references of every array in the records it is handed; a
    phase called once a sample with the run's records would spend more on that than on its
    arithmetic. Inlined, its body is compiled as part of the caller, as if written there,
    and stays a function of its own for the reader (and interpreted, for the debugger).
    """
    return fn if _NUMBA is None else _compile(_NUMBA, fn, {**OPTIONS, "inline": "always"})


def python_function(fn):
    """The plain Python function behind a kernel (``fn`` itself when interpreted)."""
    return getattr(fn, "py_func", fn)


_UNKNOWN = object()
#: Argument types whose numba type is their Python type alone.
_PLAIN = (float, bool, type(None), np.float64, np.int64, np.int8, np.bool_, np.random.Generator)


def _kind(x):
    """What numba's type of the argument ``x`` depends on, cheaply: an array's dtype, number of
    dimensions, layout, whether it is writeable and aligned; a tuple's class and members; an
    int's range (int64 or uint64); else ``_UNKNOWN``, which the fast entry does not keep."""
    t = type(x)
    if t is np.ndarray:
        f = x.flags
        return (x.dtype, x.ndim, f.c_contiguous, f.f_contiguous, f.writeable, f.aligned)
    if isinstance(x, tuple):
        kinds = tuple(_kind(v) for v in x)
        return _UNKNOWN if any(k is _UNKNOWN for k in kinds) else (t, kinds)
    if t is int:
        return (t, -(2**63) <= x < 2**63)
    return t if t in _PLAIN else _UNKNOWN


def entry(compiled):
    """``compiled`` (a kernel) for calls from Python, without numba's typing of every argument.

    numba types each argument of a call anew, member by member: for the loop's records of
    arrays that is about 0.7 ms a call (the log's record dtype alone 0.2 ms), against 35 us
    for the compiled function itself. The first call with arguments of a kind goes through
    numba as usual; the compiled function it chose is kept under the arguments' kinds
    (:func:`_kind`: what numba's types depend on) and called directly from then on. An
    argument of any other kind always goes through numba. Interpreted, ``compiled`` itself.
    """
    if _NUMBA is None:
        return compiled
    kept = {}

    def call(*args):
        kinds = tuple(_kind(a) for a in args)
        known = kept.get(kinds) if _UNKNOWN not in kinds else None
        if known is not None:
            return known(*args)
        result = compiled(*args)
        if _UNKNOWN not in kinds:
            chosen = compiled.overloads.get(tuple(compiled.typeof_pyval(a) for a in args))
            if chosen is not None:
                kept[kinds] = chosen.entry_point
        return result

    call.__doc__, call.__name__, call.__wrapped__ = compiled.__doc__, compiled.__name__, compiled
    return call
