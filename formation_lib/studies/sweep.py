"""Resumable sweeps: many runs on any executor, each finished batch committed to a store on disk.

A sweep of 10^5 runs outlives a notebook's kernel, a laptop's lid or a cluster job's wall
time. :func:`sweep` cuts the runs into batches of consecutive runs and writes each batch,
once all its runs are done, as one Parquet file of the store folder, written whole or not at
all (:func:`formation_lib.files.atomic_write`: one commit per batch). Rerun with the same
scenarios and the same code, it computes only the batches the store lacks, so a sweep may be
interrupted at any moment (Ctrl-C, a killed process, a lost cluster) and loses at most the
batches in flight. A batch it finds is used only if it is the file the sweep wrote: its
checksum and schema are recorded in the manifest, and a batch that differs from its record
(a value, a column, its rows or runs changed) is computed again, with one warning line
naming it (:mod:`formation_lib.studies.sweep_store`, where this choice is argued).

The store::

    store/
        manifest.json          what the store holds: the sweep, and each batch's checksum and
                               schema, committed before that batch's file
        batch-000000.parquet   runs 0 .. batch_size - 1
        batch-000001.parquet   runs batch_size .. 2 batch_size - 1
        ...

The manifest records a hash of the scenarios (of their ``to_dict()``, in order), a hash of
the code (every model module of the package, :func:`formation_lib.jit.package_stamp`, and
the source of the module that defines ``reduce``), the ``reduce`` used and the batch size. A
store made by other scenarios, another code version, another ``reduce`` or another batch
size is refused in one line naming it: its batches would not be these runs' results. So is
a manifest that is damaged (not JSON, nested past reason, a key missing, a value of another
type, ``true`` where a number belongs): one line naming the file and the key.

A batch file holds one row per run: ``run`` (the run's index in the sweep) and the value of
``reduce`` for that run as flat columns (:func:`columns`): a dataclass's or mapping's fields,
a tuple field (one value per robot) as ``name_1``, ``name_2``, ... Parquet stores floats
exactly, so a table read back is bit for bit the values computed.

The batches are written by the calling process, not by the workers, so the store needs no
file system shared with a cluster; the tasks inside a batch are those of
:func:`formation_lib.simulate_many` (at least :data:`formation_lib.batch.TASK_SECONDS` of
work each), and all the tasks of the missing batches are submitted at once, in order, so
the workers never wait for a batch to be written.
"""

from __future__ import annotations

import hashlib
import inspect
import json
import math
import numbers
import queue
import re
import shutil
from collections.abc import Callable, Iterable, Mapping
from concurrent.futures import Executor
from dataclasses import asdict, dataclass, field, fields, is_dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from .. import _validate as check
from ..batch import check_scenarios, local_executor, plan_chunks, run_chunk, run_cost
from ..files import TEMP_SUFFIX, atomic_write, clean_stale_temporaries
from ..jit import package_stamp
from ..parameters import Scenario
from .summary import summarize
from .sweep_store import (
    FORMAT,
    MANIFEST,
    BatchRecomputedWarning,
    Store,
    batch_name,
    manifest_bytes,
    parquet_modules,
    read_manifest,
)

__all__ = [
    "BATCH_SECONDS",
    "FORMAT",
    "MANIFEST",
    "BatchRecomputedWarning",
    "SweepResult",
    "batch_name",
    "code_hash",
    "columns",
    "keyed_store",
    "scenarios_hash",
    "sweep",
]

#: [s] default batch: about this much work of one core (:func:`formation_lib.batch.run_cost`).
#: choice: long enough that writing a batch file costs little beside its runs, short enough
#: that an interruption, which loses at most the batches in flight, loses little.
BATCH_SECONDS = 2.0


@dataclass(frozen=True)
class SweepResult:
    """What a sweep holds, and what this call of :func:`sweep` computed.

    Attributes
    ----------
    table : DataFrame
        One row per run, in the order of the scenarios: ``run`` (its index) and the columns
        of ``reduce`` (:func:`columns`).
    store : Path
        The store folder.
    batch_size : int
        Runs per batch (the last batch may hold fewer).
    batches : int
        Batches of the sweep.
    computed : tuple of int
        The batches this call simulated and wrote, in the order they were written; the
        others were in the store already.
    """

    table: pd.DataFrame
    store: Path
    batch_size: int
    batches: int
    computed: tuple[int, ...]

    @property
    def skipped(self) -> int:
        """Batches found in the store, not simulated again."""
        return self.batches - len(self.computed)


def _scalar(value) -> bool:
    return isinstance(value, bool | np.bool_ | numbers.Real | str) and not isinstance(value, np.ndarray)


def _plain(value):
    return value.item() if isinstance(value, np.generic) else value


def columns(value) -> dict:
    """The flat columns of one run's reduced value: ``{name: scalar}``.

    A dataclass or a mapping gives one column per field; a field holding a sequence (one
    value per robot, as the tuples of :class:`~formation_lib.studies.RunSummary`) gives one
    column per entry, ``name_1``, ``name_2``, ... (robots are numbered from 1); a bare
    scalar is the column ``value``. Scalars are bools, numbers and strings.

    Raises
    ------
    ValueError
        For anything else (nested structures, arrays of more than one dimension), or a
        column named ``run`` or twice.
    """
    if is_dataclass(value) and not isinstance(value, type):
        items = [(f.name, getattr(value, f.name)) for f in fields(value)]
    elif isinstance(value, Mapping):
        items = list(value.items())
    else:
        items = [("value", value)]
    out: dict = {}

    def put(name, v):
        if name == "run" or name in out:
            raise ValueError(f"reduce's value gives the column {name!r} twice (or names it 'run', the index)")
        out[name] = _plain(v)

    for name, v in items:
        if not isinstance(name, str) or not name:
            raise ValueError(f"reduce's value must have text field names, got {name!r}")
        if _scalar(v):
            put(name, v)
        elif isinstance(v, list | tuple | np.ndarray) and np.ndim(v) == 1 and all(_scalar(x) for x in v):
            for i, x in enumerate(v, start=1):
                put(f"{name}_{i}", x)
        else:
            raise ValueError(
                f"reduce's value must hold scalars or flat sequences of them; "
                f"{name!r} is a {type(v).__name__}"
            )
    return out


_JSON = {"sort_keys": True, "separators": (",", ":")}


def _scenario_json(sc: Scenario, memo: dict) -> str:
    """``json.dumps(sc.to_dict(), **_JSON)``, with each nested parameter object dumped once.

    The scenarios of a sweep share their parameter objects (``replace`` keeps them), and
    ``asdict`` of the nested ones is most of the cost: here each distinct object (frozen, so
    its id stands for its value while ``memo`` holds it) is dumped once.
    """
    parts = []
    for name in sorted(f.name for f in fields(sc)):
        value = getattr(sc, name)
        if is_dataclass(value):
            held = memo.get(id(value))
            if held is None:  # the memo holds the object too, so that its id is not reused
                data = (
                    value.to_dict() if hasattr(value, "to_dict") else asdict(value)
                )  # a world keeps its kinds
                held = memo[id(value)] = (value, json.dumps(data, **_JSON))
            text = held[1]
        else:
            try:
                text = json.dumps(value, **_JSON)
            except TypeError:  # a container of parameter objects: the plain way
                return json.dumps(sc.to_dict(), **_JSON)
        parts.append(json.dumps(name) + ":" + text)
    return "{" + ",".join(parts) + "}"


def scenarios_hash(runs: Iterable[Scenario]) -> str:
    """SHA-256 of the scenarios' ``to_dict()`` as JSON (sorted keys), one line each, in order."""
    digest, memo = hashlib.sha256(), {}
    for sc in runs:
        digest.update(_scenario_json(sc, memo).encode() + b"\n")
    return digest.hexdigest()


def _reduce_name(reduce) -> str:
    module = getattr(reduce, "__module__", None) or type(reduce).__module__
    name = getattr(reduce, "__qualname__", None) or type(reduce).__qualname__
    return f"{module}.{name}"


def code_hash(reduce: Callable) -> str:
    """SHA-256 of the model's sources (every module of the package), of ``reduce``'s module and
    of the store's format (:data:`FORMAT`), so that a keyed store of an older format is replaced."""
    digest = hashlib.sha256(package_stamp().encode())
    digest.update(f"{_reduce_name(reduce)} store format {FORMAT}".encode())
    try:
        source = inspect.getsourcefile(reduce if inspect.isroutine(reduce) else type(reduce))
    except TypeError:  # a builtin: no source to change
        source = None
    if source:
        try:
            digest.update(Path(source).read_bytes())
        except OSError:
            pass
    return digest.hexdigest()


def keyed_store(folder, runs: Iterable[Scenario], prefix: str, reduce: Callable = summarize) -> Path:
    """The store of these runs in a folder of stores: ``folder/<prefix>-<key>``.

    ``key`` is a hash of the runs' scenarios and of the code (:func:`scenarios_hash`,
    :func:`code_hash`), so a cache of a study's runs is found again by the same runs and the
    same code, and any other scenarios or code get a store of their own rather than a refusal.
    The other stores of ``prefix`` in ``folder``, made by older runs or code, are removed: they
    can never be read again. Nothing is made here; :func:`sweep` makes the store.

    Parameters
    ----------
    folder : str or os.PathLike
        The folder of stores (made by :func:`sweep` if missing).
    runs : iterable of Scenario
    prefix : str
        The stores' name before the key, letters, digits, ``_`` or ``-``: one per study.
    reduce : callable
        As given to :func:`sweep`.

    Returns
    -------
    Path
    """
    check.path("folder", folder)
    if not isinstance(prefix, str) or not _PREFIX.fullmatch(prefix):
        raise ValueError(f"prefix must be letters, digits, '_' or '-', got {prefix!r}")
    runs = check_scenarios(runs)
    key = hashlib.sha256(f"{scenarios_hash(runs)} {code_hash(reduce)}".encode()).hexdigest()[:_KEY]
    target = Path(folder) / f"{prefix}-{key}"
    if Path(folder).is_dir():
        for old in Path(folder).iterdir():
            stale = re.fullmatch(rf"{re.escape(prefix)}-[0-9a-f]{{{_KEY}}}", old.name) and old != target
            if stale and old.is_dir() and (old / MANIFEST).is_file():
                shutil.rmtree(old, ignore_errors=True)
    return target


_PREFIX = re.compile(r"[A-Za-z0-9_-]+")
_KEY = 16  # hexadecimal digits of a keyed store's name


def _batch_size(value) -> int | None:
    if value is None:
        return None
    return check.integer("batch_size", value, minimum=1)


def _folder(store) -> Path:
    check.path("store", store)
    path = Path(store)
    if path.exists() and not path.is_dir():
        raise ValueError(f"store {str(path)!r} is a file, not a folder")
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ValueError(f"store {str(path)!r} cannot be made ({exc.strerror or exc})") from None
    return path


def _open_store(store, runs, reduce, batch_size) -> Store:
    """The store and its manifest: written if new, checked against these runs if not."""
    path = _folder(store)
    clean_stale_temporaries(path)
    manifest = {
        "format": FORMAT,
        "runs": len(runs),
        "scenarios": scenarios_hash(runs),
        "code": code_hash(reduce),
        "reduce": _reduce_name(reduce),
    }
    where = path / MANIFEST
    if not where.exists():
        if any(not p.name.endswith(TEMP_SUFFIX) for p in path.iterdir()):
            raise ValueError(f"store {str(path)!r} is not empty and holds no {MANIFEST}: not a sweep's store")
        if batch_size is None:
            mean = sum(run_cost(sc) for sc in runs) / len(runs)
            batch_size = max(1, min(len(runs), math.ceil(BATCH_SECONDS / mean)))
        manifest |= {"batch_size": batch_size, "batches": {}, "schemas": []}
        atomic_write(where, manifest_bytes(manifest))
        return Store(path, manifest)
    old = read_manifest(where)
    if old["runs"] != manifest["runs"] or old["scenarios"] != manifest["scenarios"]:
        raise ValueError(
            f"store {str(path)!r} holds a sweep of other scenarios ({old['runs']} runs, hash "
            f"{str(old['scenarios'])[:12]}; these: {len(runs)} runs, {manifest['scenarios'][:12]}): "
            "use another store"
        )
    if old["reduce"] != manifest["reduce"] or old["code"] != manifest["code"]:
        raise ValueError(
            f"store {str(path)!r} was made by another code version (model sources or reduce "
            f"{old['reduce']!r} changed since): use another store"
        )
    if batch_size is not None and batch_size != old["batch_size"]:
        raise ValueError(
            f"store {str(path)!r} holds batches of {old['batch_size']} runs, not {batch_size}: "
            "pass that batch_size or none"
        )
    return Store(path, old)


def _batch_frame(rows: range, values: list) -> pd.DataFrame:
    records = [{"run": i} | columns(v) for i, v in zip(rows, values)]
    return pd.DataFrame.from_records(records)


def sweep(
    scenarios: Iterable[Scenario],
    store,
    executor: Executor | None = None,
    *,
    reduce: Callable = summarize,
    batch_size: int | None = None,
    progress: bool = False,
    desc: str = "runs",
    on_batch: Callable[[int], None] | None = None,
) -> SweepResult:
    """Simulate every scenario, committing each finished batch to ``store``; resumable.

    Parameters
    ----------
    scenarios : iterable of Scenario
        The runs, at least one; the same list (by value, in order) resumes a store.
    store : str or os.PathLike
        The store folder (made if missing): empty, or the store of this sweep.
    executor : concurrent.futures.Executor, optional
        Where the runs go: any Executor, a Dask client's ``get_executor()`` included; used,
        not shut down. None: that of :func:`formation_lib.simulate_many`, one thread per
        core (a single task runs in this process).
    reduce : callable
        Applied to each run where it was simulated; its value must flatten to columns
        (:func:`columns`). Default :func:`~formation_lib.studies.summarize`, a
        :class:`~formation_lib.studies.RunSummary` per run. A module-level function, for a
        process pool or a cluster.
    batch_size : int, optional
        Runs per batch. Default: a new store takes about :data:`BATCH_SECONDS` of one core's
        work per batch; an existing store keeps its own.
    progress : bool
        Show a ``tqdm`` progress bar (a widget in Jupyter), counting runs; the stored ones
        count from the start.
    desc : str
        Label of the progress bar.
    on_batch : callable, optional
        Called as ``on_batch(index)`` right after batch ``index`` was written.

    Returns
    -------
    SweepResult
        The table of every run, as stored (each batch's bytes checked against its record, or
        the bytes just written), and which batches were computed.

    Raises
    ------
    ValueError
        In one line: no scenarios or not Scenario, a bad batch size, executor or store path;
        a store of other scenarios, code, ``reduce``, batch size or store format; a damaged
        manifest (named, with the key at fault); a folder in a batch file's place.

    Warns
    -----
    BatchRecomputedWarning
        One line per stored batch that did not match its record and was computed again.
    """
    from tqdm.auto import tqdm

    runs = check_scenarios(scenarios)
    if not runs:
        raise ValueError("scenarios must hold at least one Scenario")
    if not callable(reduce):
        raise ValueError(f"reduce must be a callable, got {type(reduce).__name__}")
    if executor is not None and not isinstance(executor, Executor):
        raise ValueError(f"executor must be a concurrent.futures.Executor, got {type(executor).__name__}")
    size = _batch_size(batch_size)
    check.flag("progress", progress)
    if on_batch is not None and not callable(on_batch):
        raise ValueError(f"on_batch must be a callable or None, got {type(on_batch).__name__}")
    parquet_modules()  # before any run: a missing pyarrow is said at once
    kept = _open_store(store, runs, reduce, size)
    size = kept.manifest["batch_size"]
    n_batches = math.ceil(len(runs) / size)
    spans = [range(k * size, min((k + 1) * size, len(runs))) for k in range(n_batches)]
    frames = {}  # batch: its table as stored, None to compute (a loop: warnings name the caller)
    for k in range(n_batches):
        frames[k] = kept.stored(k, spans[k])
    todo = [k for k in range(n_batches) if frames[k] is None]
    stored = len(runs) - sum(len(spans[k]) for k in todo)
    with tqdm(
        total=len(runs), initial=stored, desc=desc, unit="run", disable=not progress, leave=False
    ) as bar:
        missing = _MissingBatches(runs, spans, todo, kept, reduce, on_batch, bar, frames)
        _compute(missing, executor)
    table = pd.concat([frames[k] for k in range(n_batches)], ignore_index=True)
    return SweepResult(
        table=table, store=kept.path, batch_size=size, batches=n_batches, computed=tuple(missing.computed)
    )


@dataclass
class _MissingBatches:
    """The batches a store lacks: their tasks, and each batch written once its last task is done.

    ``tasks`` are ``(batch, the runs of one task)``, every task of every missing batch, in
    order (:func:`formation_lib.batch.plan_chunks` within each batch).
    """

    runs: list
    spans: list  # the runs of each batch of the sweep, a range each
    todo: list  # the batches to compute
    store: Store
    reduce: Callable
    on_batch: Callable | None
    bar: object  # the progress bar, updated by runs
    frames: dict  # batch: its table as stored, filled in here as each is written
    tasks: list = field(init=False)
    parts: dict = field(init=False)  # batch: {first run of a task: its values}
    left: dict = field(init=False)  # batch: its tasks not yet done
    computed: list = field(init=False)  # the batches written, in order

    def __post_init__(self):
        spans = self.spans
        self.tasks = [
            (k, range(spans[k].start + c.start, spans[k].start + c.stop))
            for k in self.todo
            for c in plan_chunks(self.runs[spans[k].start : spans[k].stop])
        ]
        self.parts = {k: {} for k in self.todo}
        self.left = {k: 0 for k in self.todo}
        for k, _ in self.tasks:
            self.left[k] += 1
        self.computed = []

    def run(self, chunk: range) -> tuple:
        """The arguments of :func:`formation_lib.batch.run_chunk` for the task of ``chunk``."""
        return self.runs[chunk.start : chunk.stop], False, self.reduce

    def finish(self, k: int, chunk: range, out: list) -> None:
        """Take a task's results; write its batch if it was the batch's last task."""
        self.bar.update(len(chunk))
        self.parts[k][chunk.start] = [value for value, _ in out]
        self.left[k] -= 1
        if self.left[k]:
            return
        got = self.parts.pop(k)
        values = [v for start in sorted(got) for v in got[start]]
        self.frames[k] = self.store.write(k, _batch_frame(self.spans[k], values))
        self.computed.append(k)
        if self.on_batch is not None:
            self.on_batch(k)


def _compute(missing: _MissingBatches, executor: Executor | None) -> None:
    """Simulate the missing batches, writing each as soon as its last task is done."""
    if len(missing.tasks) == 1 and executor is None:  # one task: here, as simulate_many does
        k, chunk = missing.tasks[0]
        missing.finish(k, chunk, run_chunk(*missing.run(chunk)))
        return
    own = executor is None
    pool = local_executor(len(missing.tasks)) if own else executor
    try:
        _submit_all(missing, pool)
    finally:
        if own:
            pool.shutdown(cancel_futures=True)


def _submit_all(missing: _MissingBatches, pool: Executor) -> None:
    """Submit every task at once, in order; the batches are written here, in this thread, as
    their tasks finish, never by a worker."""
    finished: queue.SimpleQueue = queue.SimpleQueue()  # filled by the executor's callbacks
    futures: dict = {}

    def collect(block: bool) -> None:
        while futures:
            try:
                f = finished.get(timeout=0.5) if block else finished.get_nowait()
            except queue.Empty:
                if block:
                    continue
                return
            missing.finish(*futures.pop(f), f.result())

    try:
        for k, chunk in missing.tasks:
            f = pool.submit(run_chunk, *missing.run(chunk))
            futures[f] = (k, chunk)
            f.add_done_callback(finished.put)
            collect(block=False)  # a task done already (a serial executor) is written at once
        collect(block=True)
    finally:
        for f in futures:
            f.cancel()
