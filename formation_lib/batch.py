"""Many simulations at once, for Monte Carlo studies: :func:`simulate_many`.

The runs are cut into chunks, consecutive runs in the order given, and the chunks handed to a
:class:`concurrent.futures.Executor`; results come back in the order of the scenarios,
whatever the order the chunks finish in. A chunk is one task of the executor, and each task
costs something besides its simulations: a local thread pool about 50 µs, Dask's scheduler
up to about 1 ms (and its ``Executor.map`` ignores ``chunksize``). By default a chunk holds
at least :data:`TASK_SECONDS` of estimated work (:func:`run_cost`), so that even a cluster
spends about 1 % of its time on its tasks rather than on the runs.

By default one worker per core. The compiled loop releases the GIL, so the workers are
threads: they share the results without pickling them (about 1 MB each for the paper's 30 s
run; a process pool spends about 5 ms of CPU a run moving one, more than half the run
itself, see benchmarks/run.py, P4). When the model runs interpreted (:mod:`formation_lib.jit`)
the loop holds the GIL and the runs go to local processes. ``reduce`` keeps only what a
study needs, computed where the run is, which also makes a process pool or a cluster cheap.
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

#: [s] the least estimated work of a default chunk (one task of the executor): 100 times
#: the ~1 ms a task costs Dask's scheduler, so a cluster loses about 1 % to its tasks.
TASK_SECONDS = 0.1

#: [s] compiled cost of one sample of one follower, by detection mode: the closed loop's
#: time divided by samples x robots. Measured on the paper's scenario (2 robots, 6 beams,
#: hull memory, the heuristic ellipse; 3001 samples) from 30 of the studies' random starts,
#: one run at a time on the 2-core machine of the benchmark: median [fastest] 1.8 [1.7] ms
#: a run exact, 11.0 [8.4] ms separate, 7.7 [6.1] ms cooperative. Each constant is the
#: fastest run's, so a chunk's estimate is about a lower bound of its time. They only size
#: the chunks; more beams, more points or another enclosing method cost more, which makes a
#: chunk longer, never shorter.
SAMPLE_COST = {"exact": 0.28e-6, "separate": 1.4e-6, "cooperative": 1.0e-6}
#: Cost factor of the interpreted model (``FORMATION_LAB_JIT=0``): about 30 times slower (README).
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


def _local_executor(n_chunks: int) -> Executor:
    """One worker per core (at most one per chunk): threads if compiled, processes if not."""
    n = max(1, min(os.cpu_count() or 1, n_chunks))
    # the compiled loop releases the GIL; the interpreted one does not
    return ThreadPoolExecutor(max_workers=n) if COMPILED else ProcessPoolExecutor(max_workers=n)


def _check_common(executor, warn, reduce) -> None:
    if executor is not None and not isinstance(executor, Executor):
        raise ValueError(
            f"executor must be a concurrent.futures.Executor or None, got {type(executor).__name__}"
        )
    check.flag("warn", warn)
    if reduce is not None and not callable(reduce):
        raise ValueError(f"reduce must be a callable or None, got {type(reduce).__name__}")


def _check_scenarios(scenarios) -> list[Scenario]:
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
        work each (:func:`plan_chunks`), about 17 of the paper's cooperative 30 s runs.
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
    runs = _check_scenarios(scenarios)
    _check_common(executor, warn, reduce)
    if chunksize is not None:
        chunksize = check.integer("chunksize", chunksize, minimum=1)
    if not (isinstance(progress, bool) or callable(progress)):
        raise ValueError(f"progress must be True, False or a callable, got {type(progress).__name__}")
    if not runs:
        return []
    chunks = [runs[c.start : c.stop] for c in plan_chunks(runs, chunksize)]
    report, bar = _reporter(progress, len(runs))

    own = executor is None and len(chunks) > 1
    if own:
        executor = _local_executor(len(chunks))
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
