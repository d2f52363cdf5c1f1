"""Many simulations at once, for Monte Carlo studies: :func:`simulate_many`.

The runs are cut into chunks, consecutive runs in the order given, and the chunks handed to a
:class:`concurrent.futures.Executor`; results come back in the order of the scenarios,
whatever the order the chunks finish in. A chunk is one task of the executor, and each task
costs something besides its simulations (a local thread pool little, a cluster's scheduler
much more; Dask's ``Executor.map`` also ignores ``chunksize``). By default a chunk holds at
least :data:`TASK_SECONDS` of estimated work (:func:`run_cost`), so that even a cluster
spends a small part of its time on its tasks rather than on the runs.

By default one worker per core (:func:`local_executor`). The compiled loop releases the GIL,
so the workers are threads: they share the results without pickling them (a full run's
arrays are large, and a process pool would spend a good part of a run moving them; the
benchmarks measure it, see benchmarks/run.py, P4). When the model runs interpreted
(:mod:`formation_lib.jit`) the loop holds the GIL and the runs go to local processes.
``reduce`` keeps only what a study needs, computed where the run is, which also makes a
process pool or a cluster cheap.

:func:`run_chunk`, :func:`local_executor` and :func:`check_scenarios` are the pieces
:func:`simulate_many` is made of; the resumable sweep (:mod:`formation_lib.studies.sweep`)
schedules its own tasks with them.
"""

from __future__ import annotations

import os
import sys
import warnings
from collections.abc import Callable, Iterable, Sequence
from concurrent.futures import Executor, ProcessPoolExecutor, ThreadPoolExecutor

from . import _validate as check
from .jit import COMPILED
from .parameters import Scenario
from .simulation import FeasibilityWarning, simulate

#: [s] the least estimated work of a default chunk (one task of the executor). choice: a
#: hundred times what a cluster's scheduler spends on a task, so a cluster loses about 1 % to
#: its tasks (benchmarks/README.md measures the cost of a task).
TASK_SECONDS = 0.1

#: [s] compiled cost of one sample of one follower, by detection mode: the closed loop's
#: time divided by samples x robots, on the paper's scenario (2 robots, 6 beams, hull memory,
#: the heuristic ellipse), from the fastest of the studies' random starts (benchmarks/run.py
#: measures them), so a chunk's estimate is about a lower bound of its time. They only size
#: the chunks; more beams, more points or another enclosing method cost more, which makes a
#: chunk longer, never shorter.
SAMPLE_COST = {"exact": 0.28e-6, "separate": 1.4e-6, "cooperative": 1.0e-6}
#: Cost factor of the interpreted model (``FORMATION_LAB_JIT=0``), against the compiled one.
INTERPRETED_FACTOR = 30.0


def run_cost(scenario: Scenario) -> float:
    """Estimated time of one run of ``scenario`` on one core [s]: samples x robots x a constant.

    The constant (:data:`SAMPLE_COST`) depends on the detection mode; the estimate is for
    the model as it runs here (compiled or interpreted, :data:`formation_lib.COMPILED`).
    """
    cost = (scenario.steps + 1) * scenario.n_robots * SAMPLE_COST[scenario.mode]
    return cost if COMPILED else cost * INTERPRETED_FACTOR


def plan_chunks(runs: Sequence[Scenario], chunksize: int | None = None) -> list[range]:
    """Cut ``runs`` into chunks of consecutive runs: the index ranges, in order, covering all.

    Parameters
    ----------
    runs : sequence of Scenario
    chunksize : int, optional
        Runs per chunk (the last one may hold fewer). Default: each chunk takes runs until
        their estimated cost (:func:`run_cost`) reaches :data:`TASK_SECONDS`; a remainder
        that would fall short joins the chunk before it, so every chunk reaches it unless
        all the runs together do not.

    Returns
    -------
    list of range
    """
    n = len(runs)
    if chunksize is not None:
        return [range(i, min(i + chunksize, n)) for i in range(0, n, chunksize)]
    chunks, start, cost = [], 0, 0.0
    for i, sc in enumerate(runs):
        cost += run_cost(sc)
        if cost >= TASK_SECONDS:
            chunks.append(range(start, i + 1))
            start, cost = i + 1, 0.0
    if start < n:
        if chunks:
            chunks[-1] = range(chunks[-1].start, n)
        else:
            chunks.append(range(0, n))
    return chunks


def run_chunk(scenarios: Sequence[Scenario], warn: bool, reduce: Callable | None) -> list[tuple]:
    """Simulate a chunk of runs, one after another: one task of :func:`simulate_many`.

    Parameters
    ----------
    scenarios : sequence of Scenario
    warn : bool
        Passed to :func:`~formation_lib.simulate`.
    reduce : callable or None
        Applied to each result here, where it was computed.

    Returns
    -------
    list of (value, list of str)
        Per scenario, its result (or ``reduce`` of it) and the messages of the
        :class:`~formation_lib.FeasibilityWarning` it issued, for the caller to issue.
    """
    out = []
    for sc in scenarios:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always", FeasibilityWarning)
            r = simulate(sc, warn=warn)
        msgs = [str(w.message) for w in caught if issubclass(w.category, FeasibilityWarning)]
        out.append((r if reduce is None else reduce(r), msgs))
    return out


def local_executor(n_chunks: int) -> Executor:
    """The default executor for ``n_chunks`` tasks: one worker per core, at most one per task.

    Threads when the model is compiled (its loop releases the GIL), processes when it runs
    interpreted (its loop holds the GIL). The caller shuts it down.
    """
    n = max(1, min(os.cpu_count() or 1, n_chunks))
    return ThreadPoolExecutor(max_workers=n) if COMPILED else ProcessPoolExecutor(max_workers=n)


def _check_options(executor, warn, reduce, chunksize, progress) -> int | None:
    """The options of :func:`simulate_many` checked, in order; the chunk size as an int or None."""
    if executor is not None and not isinstance(executor, Executor):
        raise ValueError(
            f"executor must be a concurrent.futures.Executor or None, got {type(executor).__name__}"
        )
    check.flag("warn", warn)
    if reduce is not None and not callable(reduce):
        raise ValueError(f"reduce must be a callable or None, got {type(reduce).__name__}")
    if chunksize is not None:
        chunksize = check.integer("chunksize", chunksize, minimum=1)
    if not (isinstance(progress, bool) or callable(progress)):
        raise ValueError(f"progress must be True, False or a callable, got {type(progress).__name__}")
    return chunksize


def check_scenarios(scenarios: Iterable) -> list[Scenario]:
    """``scenarios`` as a list, or a one-line ValueError: for a single Scenario or anything else
    that is no iterable of them, and naming the first entry that is no Scenario."""
    if isinstance(scenarios, Scenario):
        raise ValueError("scenarios must be an iterable of Scenario, got one Scenario; pass [scenario]")
    if isinstance(scenarios, str | bytes | dict) or not isinstance(scenarios, Iterable):
        got = check.describe(scenarios)
        raise ValueError(f"scenarios must be an iterable of Scenario (a list, tuple or generator), got {got}")
    runs = list(scenarios)
    for i, sc in enumerate(runs):
        if not isinstance(sc, Scenario):
            raise ValueError(f"scenarios[{i}] must be a Scenario, got {type(sc).__name__}")
    return runs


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
        Where the chunks run; it is used, not shut down: any Executor, a Dask client's
        ``get_executor()`` included. None: one worker per core, created and shut down
        here: threads when the model is compiled (its loop releases the GIL, and the results
        need no pickling), local processes when it runs interpreted. A single chunk runs in
        this process.
    progress : bool or callable
        True: a progress bar (tqdm if installed, else a line on standard error); a callable
        is called as ``progress(done, total)`` whenever a chunk finishes.
    chunksize : int, optional
        Scenarios per task. Default: tasks of at least :data:`TASK_SECONDS` of estimated
        work each (:func:`plan_chunks`).
    warn : bool
        Issue each distinct :class:`~formation_lib.FeasibilityWarning` of the runs once.
    reduce : callable, optional
        Applied to each :class:`~formation_lib.SimResult` where it was computed, and its
        value returned instead; it must be picklable (a module-level function) for a
        process pool or a cluster.

    Returns
    -------
    list
        One :class:`~formation_lib.SimResult` (or ``reduce`` of it) per scenario; the same
        values, bit for bit, on any executor and for any chunk size.
    """
    runs = check_scenarios(scenarios)
    chunksize = _check_options(executor, warn, reduce, chunksize, progress)
    if not runs:
        return []
    chunks = [runs[c.start : c.stop] for c in plan_chunks(runs, chunksize)]
    report, bar = _reporter(progress, len(runs))
    try:
        results = _run_chunks(chunks, executor, warn, reduce, report)
    finally:
        if bar is not None:
            bar.close()
    return _issue_warnings(results, warn)


def _run_chunks(chunks, executor, warn, reduce, report) -> list:
    """Every chunk's :func:`run_chunk`, in order: here if one chunk and no executor, else on
    ``executor`` (a :func:`local_executor` made and shut down here if None)."""
    total = sum(map(len, chunks))
    if executor is None and len(chunks) == 1:
        results = [run_chunk(chunks[0], warn, reduce)]
        if report:
            report(total, total)
        return results
    own = executor is None
    if own:
        executor = local_executor(len(chunks))
    try:
        futures = [executor.submit(run_chunk, c, warn, reduce) for c in chunks]
        results, done = [], 0
        for chunk, f in zip(chunks, futures):
            results.append(f.result())
            done += len(chunk)
            if report:
                report(done, total)
        return results
    finally:
        if own:
            executor.shutdown(cancel_futures=True)


def _issue_warnings(results, warn: bool) -> list:
    """The chunks' values, flattened in order; each distinct feasibility message issued once."""
    out, seen = [], set()
    for chunk in results:
        for value, msgs in chunk:
            out.append(value)
            for m in msgs:
                if warn and m not in seen:
                    seen.add(m)
                    warnings.warn(FeasibilityWarning(m), stacklevel=3)
    return out
