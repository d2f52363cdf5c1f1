"""Running many scenarios: on any ``concurrent.futures.Executor``, reduced to small summaries.

A study needs a few numbers per run, not the run's full arrays, so each run is reduced to a
:class:`RunSummary` where it was simulated (a worker process, or a machine of a cluster) and
only that travels back. Results come back in the order of the scenarios whatever the
executor, and a run depends only on its scenario (its seed included), so a sweep gives the
same numbers serially, on local processes or across machines.

Running on a cluster: any object with the ``concurrent.futures.Executor`` interface will do,
for instance Dask's::

    from dask.distributed import Client
    from formation_lib.studies import montecarlo

    client = Client("tcp://scheduler:8786")  # or Client() for a local cluster
    mc = montecarlo.monte_carlo(n_runs=1000, executor=client.get_executor())

The workers need ``formation_lib`` installed (the same version, for the same numbers).

The runs go through the library's batch simulator (:func:`formation_lib.simulate_many`),
reduced where they ran, in tasks of at least 0.1 s of work each
(:data:`formation_lib.batch.TASK_SECONDS`), so a scheduler's cost per task stays small. With
``store=`` they go through the resumable sweep (:func:`formation_lib.studies.sweep.sweep`):
each finished batch of summaries is committed to a folder, and a rerun computes only the
batches it lacks.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from concurrent.futures import Executor, Future
from dataclasses import dataclass

import numpy as np

from ..batch import simulate_many
from ..parameters import Scenario
from ..simulation import SimResult

#: [-] fraction of the run over which steady-state quantities are averaged (the last 10 %,
#: as for the paper's claims in the README).
STEADY_FRACTION = 0.1


@dataclass(frozen=True)
class RunSummary:
    """The figures of one run that the studies use.

    Attributes
    ----------
    steady_state_error : tuple of float
        Mean distance error d_S over the last ``STEADY_FRACTION`` of the run, per robot [m].
    estimate_error : tuple of float
        Mean distance of each robot's leader estimate from the true leader over the same
        window [m] (0 in ``exact`` mode).
    first_detection : float
        Time of the first detection by any robot [s]; NaN if none (always in ``exact``).
    saturated : bool
        Whether the set-point of eq. (14) was clipped anywhere.
    """

    steady_state_error: tuple[float, ...]
    estimate_error: tuple[float, ...]
    first_detection: float
    saturated: bool

    @classmethod
    def from_columns(cls, row: Mapping, n_robots: int) -> RunSummary:
        """The summary of one row of a sweep's table (:func:`formation_lib.studies.sweep.columns`)."""
        return cls(
            steady_state_error=tuple(float(row[f"steady_state_error_{i}"]) for i in range(1, n_robots + 1)),
            estimate_error=tuple(float(row[f"estimate_error_{i}"]) for i in range(1, n_robots + 1)),
            first_detection=float(row["first_detection"]),
            saturated=bool(row["saturated"]),
        )

    @property
    def worst_error(self) -> float:
        """Steady-state formation error of the worse robot [m]."""
        return max(self.steady_state_error)

    @property
    def worst_estimate_error(self) -> float:
        """Steady-state detection error of the worse robot [m]."""
        return max(self.estimate_error)


def summarize(result: SimResult, fraction: float = STEADY_FRACTION) -> RunSummary:
    """Reduce a run to its :class:`RunSummary`."""
    start = int(np.floor(len(result.t) * (1.0 - fraction)))
    detected = np.isfinite(result.ellipse[..., 0]).any(axis=1)
    first = float(result.t[np.argmax(detected)]) if detected.any() else math.nan
    return RunSummary(
        steady_state_error=tuple(float(e) for e in result.steady_state_error(fraction)),
        estimate_error=tuple(float(e) for e in result.estimate_error[start:].mean(axis=0)),
        first_detection=first,
        saturated=bool(result.saturated.any()),
    )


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

    scenarios = list(scenarios)
    for i, sc in enumerate(scenarios):
        if not isinstance(sc, Scenario):
            raise ValueError(f"scenarios[{i}] must be a Scenario, got {type(sc).__name__}")
    if not scenarios:
        return []
    if executor is not None and not isinstance(executor, Executor):
        raise ValueError(f"executor must be a concurrent.futures.Executor, got {type(executor).__name__}")
    if store is not None:
        from .sweep import sweep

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
