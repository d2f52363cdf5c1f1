"""Many simulations at once, for Monte Carlo studies: :func:`simulate_many`.

The runs are cut into chunks and the chunks handed to a :class:`concurrent.futures.Executor`;
results come back in the order of the scenarios, whatever the order the chunks finish in.
Chunks amortise what each task costs besides its simulations.

By default one worker per core. The compiled loop releases the GIL, so the workers are
threads: they share the results without pickling them (about 1 MB each for the paper's 30 s
run; a process pool spends about 5 ms of CPU a run moving one, more than half the run
itself, see benchmarks/run.py, P4). When the model runs interpreted (:mod:`formation_lib.jit`)
the loop holds the GIL and the runs go to local processes. ``reduce`` keeps only what a
study needs, computed where the run is, which also makes a process pool cheap.
"""

from __future__ import annotations

import math
import os
import sys
import warnings
from collections.abc import Callable, Iterable
from concurrent.futures import Executor, ProcessPoolExecutor, ThreadPoolExecutor

from . import _validate as check
from .jit import COMPILED
from .parameters import Scenario
from .simulation import FeasibilityWarning, simulate


def _run_chunk(scenarios, warn, reduce):
    """Simulate a chunk; returns [(result or reduce(result), [feasibility messages])]."""
    out = []
    for sc in scenarios:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always", FeasibilityWarning)
            r = simulate(sc, warn=warn)
        msgs = [str(w.message) for w in caught if issubclass(w.category, FeasibilityWarning)]
        out.append((r if reduce is None else reduce(r), msgs))
    return out


def _reporter(progress, total):
    if callable(progress):
        return progress, None
    if not progress:
        return None, None
    try:
        from tqdm.auto import tqdm
    except ImportError:

        def line(done, total):
            print(f"\rsimulated {done}/{total}", end="\n" if done == total else "", file=sys.stderr)

        return line, None
    bar = tqdm(total=total, unit="run")
    return (lambda done, total: bar.update(done - bar.n)), bar


def simulate_many(
    scenarios: Iterable[Scenario],
    executor: Executor | None = None,
    progress: bool | Callable[[int, int], None] = False,
    *,
    chunksize: int | None = None,
    warn: bool = True,
    reduce: Callable | None = None,
) -> list:
    """Simulate every scenario, in parallel; results in the order of ``scenarios``.

    Parameters
    ----------
    scenarios : iterable of Scenario
    executor : concurrent.futures.Executor, optional
        Where the chunks run; it is used, not shut down. None: one worker per core, created
        and shut down here: threads when the model is compiled (its loop releases the GIL,
        and the results need no pickling), local processes when it runs interpreted. A
        single chunk runs in this process.
    progress : bool or callable
        True: a progress bar (tqdm if installed, else a line on standard error); a callable
        is called as ``progress(done, total)`` whenever a chunk finishes.
    chunksize : int, optional
        Scenarios per task; default: about four tasks per worker.
    warn : bool
        Issue each distinct :class:`~formation_lib.FeasibilityWarning` of the runs once.
    reduce : callable, optional
        Applied to each :class:`~formation_lib.SimResult` where it was computed, and its
        value returned instead; it must be picklable (a module-level function) for a
        process pool.

    Returns
    -------
    list
        One :class:`~formation_lib.SimResult` (or ``reduce`` of it) per scenario.
    """
    runs = list(scenarios)
    for i, sc in enumerate(runs):
        if not isinstance(sc, Scenario):
            raise ValueError(f"scenarios[{i}] must be a Scenario, got {type(sc).__name__}")
    if executor is not None and not isinstance(executor, Executor):
        raise ValueError(
            f"executor must be a concurrent.futures.Executor or None, got {type(executor).__name__}"
        )
    if chunksize is not None:
        chunksize = check.integer("chunksize", chunksize, minimum=1)
    check.flag("warn", warn)
    if not (isinstance(progress, bool) or callable(progress)):
        raise ValueError(f"progress must be True, False or a callable, got {type(progress).__name__}")
    if reduce is not None and not callable(reduce):
        raise ValueError(f"reduce must be a callable or None, got {type(reduce).__name__}")
    if not runs:
        return []
    workers = getattr(executor, "_max_workers", None) or os.cpu_count() or 1
    size = chunksize or max(1, math.ceil(len(runs) / (4 * workers)))
    chunks = [runs[i : i + size] for i in range(0, len(runs), size)]
    report, bar = _reporter(progress, len(runs))

    own = executor is None and len(chunks) > 1
    if own:
        n = min(workers, len(chunks))
        # the compiled loop releases the GIL; the interpreted one does not
        executor = ThreadPoolExecutor(max_workers=n) if COMPILED else ProcessPoolExecutor(max_workers=n)
    results: list = [None] * len(chunks)
    try:
        if executor is None:
            results[0] = _run_chunk(chunks[0], warn, reduce)
            if report:
                report(len(runs), len(runs))
        else:
            futures = [executor.submit(_run_chunk, c, warn, reduce) for c in chunks]
            done = 0
            for i, f in enumerate(futures):
                results[i] = f.result()
                done += len(chunks[i])
                if report:
                    report(done, len(runs))
    finally:
        if own:
            executor.shutdown(cancel_futures=True)
        if bar is not None:
            bar.close()
    out, seen = [], set()
    for chunk in results:
        for value, msgs in chunk:
            out.append(value)
            for m in msgs:
                if warn and m not in seen:
                    seen.add(m)
                    warnings.warn(FeasibilityWarning(m), stacklevel=2)
    return out
