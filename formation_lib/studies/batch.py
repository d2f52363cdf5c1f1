"""Running many scenarios: on any ``concurrent.futures.Executor``, reduced to small summaries.

A study needs a few numbers per run, not the run's full arrays, so each run is reduced to a
:class:`RunSummary` (:mod:`~formation_lib.studies.summary`) where it was simulated (a worker
process, or a machine of a cluster) and only that travels back. Results come back in the
order of the scenarios whatever the executor, and a run depends only on its scenario (its
seed included), so a sweep gives the same numbers serially, on local processes or across
machines.

Running on a cluster: any object with the ``concurrent.futures.Executor`` interface will do,
for instance Dask's::

    from dask.distributed import Client
    from formation_lib.studies import montecarlo

    client = Client("tcp://scheduler:8786")  # or Client() for a local cluster
    mc = montecarlo.monte_carlo(n_runs=1000, executor=client.get_executor())

The workers need ``formation_lib`` installed (the same version, for the same numbers).

The runs go through the library's batch simulator (:func:`formation_lib.simulate_many`),
reduced where they ran, in tasks of at least :data:`formation_lib.batch.TASK_SECONDS` of
work each, so a scheduler's cost per task stays small. With
``store=`` they go through the resumable sweep (:func:`formation_lib.studies.sweep.sweep`):
each finished batch of summaries is committed to a folder, and a rerun computes only the
batches it lacks.
"""

from __future__ import annotations

from collections.abc import Sequence
from concurrent.futures import Executor, Future

from ..batch import check_scenarios, simulate_many
from ..parameters import Scenario
from .summary import STEADY_FRACTION, RunSummary, summarize
from .sweep import sweep

__all__ = ["STEADY_FRACTION", "RunSummary", "SerialExecutor", "run_summaries", "summarize"]


class SerialExecutor(Executor):
    """An executor that runs each call at once in the calling thread (for small sweeps)."""

    def submit(self, fn, /, *args, **kwargs):
        future = Future()
        try:
            future.set_result(fn(*args, **kwargs))
        except BaseException as exc:  # handed to the caller through the future, as executors do
            future.set_exception(exc)
        return future


def run_summaries(
    scenarios: Sequence[Scenario],
    executor: Executor | None = None,
    progress: bool = False,
    desc: str = "runs",
    store=None,
) -> list[RunSummary]:
    """Simulate every scenario and return their summaries, in order.

    Parameters
    ----------
    scenarios : sequence of Scenario
    executor : concurrent.futures.Executor, optional
        Where to run: a ``ProcessPoolExecutor``, ``ThreadPoolExecutor``, Dask's
        ``Client.get_executor()``, :class:`SerialExecutor`, ... Default: that of
        :func:`formation_lib.simulate_many`, one thread per core.
    progress : bool
        Show a ``tqdm`` progress bar (a widget in Jupyter).
    desc : str
        Label of the progress bar.
    store : str or os.PathLike, optional
        A folder: run through the resumable sweep (:func:`formation_lib.studies.sweep.sweep`),
        which commits each finished batch of summaries there and, rerun with the same
        scenarios and code, computes only the batches it lacks. Default: nothing stored.

    Returns
    -------
    list of RunSummary
        The same values, bit for bit, with or without a store, on any executor.
    """
    from tqdm.auto import tqdm

    scenarios = check_scenarios(scenarios)
    if not scenarios:
        return []
    if executor is not None and not isinstance(executor, Executor):
        raise ValueError(f"executor must be a concurrent.futures.Executor, got {type(executor).__name__}")
    if store is not None:
        done = sweep(scenarios, store, executor, reduce=summarize, progress=progress, desc=desc)
        rows = done.table.to_dict("records")
        return [RunSummary.from_columns(row, sc.n_robots) for row, sc in zip(rows, scenarios)]
    with tqdm(total=len(scenarios), desc=desc, disable=not progress, leave=False) as bar:
        return simulate_many(
            scenarios,
            executor=executor,
            progress=lambda done, total: bar.update(done - bar.n),
            warn=False,
            reduce=summarize,
        )
