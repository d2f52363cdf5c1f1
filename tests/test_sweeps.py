"""Sweeps beyond one machine: a Dask cluster, tasks of >= 100 ms, resumable stores, refusals.

The cluster is a ``dask.distributed.LocalCluster`` of two worker processes on the loopback
address, closed by each test that starts it; the interrupted sweep is a subprocess killed
with SIGKILL, waited for. Every wait is bounded.
"""

import hashlib
import json
import logging
import os
import signal
import subprocess
import sys
import time
from concurrent.futures import Executor, Future, ProcessPoolExecutor, ThreadPoolExecutor

import numpy as np
import pandas as pd
import pytest

import formation_lib as fl
from formation_lib import batch
from formation_lib.files import TEMP_SUFFIX
from formation_lib.studies import SerialExecutor, run_summaries, summarize
from formation_lib.studies import sweep as sw
from formation_lib.studies.montecarlo import random_scenarios

#: [s] bound of the test that starts a two-process Dask cluster (start-up, three sweeps, close).
CLUSTER_SECONDS = 40.0
#: [s] bound of the interrupted sweep's subprocess.
KILL_SECONDS = 30.0


def _runs(n, seed=7, duration=3.0, modes=("cooperative",)):
    drawn = random_scenarios(n, base=fl.Scenario(duration=duration), seed=seed)
    return [sc.replace(mode=m) for m in modes for sc in drawn]


def _bits(summaries) -> bytes:
    """Every number of the summaries, as the bytes of their float64s (NaN and -0.0 included)."""
    rows = [[*s.steady_state_error, *s.estimate_error, s.first_detection, s.saturated] for s in summaries]
    return np.asarray(rows, dtype=np.float64).tobytes()


def _same_table(a: pd.DataFrame, b: pd.DataFrame) -> None:
    pd.testing.assert_frame_equal(a, b, check_exact=True)
    for name in a.columns:
        assert a[name].to_numpy().tobytes() == b[name].to_numpy().tobytes(), name


def _seed(result):
    return result.scenario.seed


def test_a_dask_cluster_gives_the_local_results_bit_for_bit(tmp_path):
    distributed = pytest.importorskip("dask.distributed")
    runs = _runs(12, modes=("cooperative", "separate", "exact"))
    local = fl.simulate_many(runs, executor=SerialExecutor(), warn=False, reduce=summarize)
    local_table = sw.sweep(runs, tmp_path / "local", SerialExecutor(), batch_size=8).table
    t0 = time.monotonic()
    with (
        distributed.LocalCluster(
            n_workers=2,
            threads_per_worker=1,
            processes=True,
            host="127.0.0.1",
            dashboard_address=None,
            silence_logs=logging.CRITICAL,  # a worker's last heartbeat as the cluster closes
        ) as cluster,
        distributed.Client(cluster) as client,
    ):
        workers = client.run(os.getpid)
        executor = client.get_executor()
        remote = fl.simulate_many(runs, executor=executor, warn=False, reduce=summarize, chunksize=5)
        stored = sw.sweep(runs, tmp_path / "cluster", executor, batch_size=8)
        summaries = run_summaries(runs, executor, store=tmp_path / "summaries")
    assert time.monotonic() - t0 < CLUSTER_SECONDS
    assert len(set(workers.values()) - {os.getpid()}) == 2  # two worker processes, not this one
    assert _bits(remote) == _bits(local)
    assert sorted(stored.computed) == list(range(stored.batches)) == [0, 1, 2, 3, 4]
    _same_table(stored.table, local_table)
    assert _bits(summaries) == _bits(local)


def test_any_executor_gives_the_same_table_and_the_hash_is_that_of_to_dict(tmp_path):
    runs = _runs(6, duration=1.0, modes=("cooperative", "exact"))
    serial = sw.sweep(runs, tmp_path / "serial", SerialExecutor(), batch_size=5)
    assert serial.computed == (0, 1, 2) and len(serial.table) == 12
    with ThreadPoolExecutor(2) as threads:
        _same_table(sw.sweep(runs, tmp_path / "threads", threads, batch_size=5).table, serial.table)
    with ProcessPoolExecutor(2) as processes:
        _same_table(sw.sweep(runs, tmp_path / "processes", processes, batch_size=5).table, serial.table)
    _same_table(sw.sweep(runs, tmp_path / "default", batch_size=5).table, serial.table)
    plain = hashlib.sha256()
    for sc in runs:
        plain.update(json.dumps(sc.to_dict(), sort_keys=True, separators=(",", ":")).encode() + b"\n")
    assert sw.scenarios_hash(runs) == plain.hexdigest()
    assert json.loads((tmp_path / "serial" / sw.MANIFEST).read_text())["scenarios"] == plain.hexdigest()


def test_runs_of_different_robot_counts_share_a_store(tmp_path):
    from formation_lib.studies.robots import rear_arc_formation

    runs = [fl.Scenario(duration=1.0, formation=rear_arc_formation(n), seed=n) for n in (2, 3, 2, 4)]
    stored = run_summaries(runs, SerialExecutor(), store=tmp_path / "store")
    assert [len(s.steady_state_error) for s in stored] == [2, 3, 2, 4]
    assert _bits_ragged(stored) == _bits_ragged(run_summaries(runs, SerialExecutor()))


def _bits_ragged(summaries) -> list[bytes]:
    return [_bits([s]) for s in summaries]


class Recording(Executor):
    """Runs each task on a thread pool and records the runs it was handed."""

    def __init__(self):
        self.pool, self.tasks = ThreadPoolExecutor(2), []

    def submit(self, fn, /, *args, **kwargs) -> Future:
        self.tasks.append(list(args[0]))
        return self.pool.submit(fn, *args, **kwargs)

    def shutdown(self, wait=True, **kwargs):
        self.pool.shutdown(wait=wait)


def test_default_tasks_hold_at_least_100_ms_of_work_and_keep_the_order():
    runs = (
        _runs(150, duration=1.0) + _runs(40, seed=8, modes=("exact", "separate")) + _runs(50, duration=30.0)
    )
    chunks = batch.plan_chunks(runs)
    assert [i for c in chunks for i in c] == list(range(len(runs)))  # consecutive, in order, all
    estimated = [sum(batch.run_cost(runs[i]) for i in c) for c in chunks]
    assert batch.TASK_SECONDS == 0.1 and len(chunks) >= 3
    assert min(estimated) >= 0.1
    recording = Recording()
    try:
        seeds = fl.simulate_many(runs, executor=recording, warn=False, reduce=_seed)
    finally:
        recording.shutdown()
    assert [len(t) for t in recording.tasks] == [len(c) for c in chunks]
    assert seeds == [sc.seed for sc in runs]
    # the estimate is about a lower bound: one default task of the paper's runs takes >= 80 ms
    paper = _runs(40, duration=30.0)
    first = batch.plan_chunks(paper)[0]
    assert 10 <= len(first) <= 25
    t0 = time.perf_counter()
    fl.simulate_many([paper[i] for i in first], executor=SerialExecutor(), warn=False, reduce=_seed)
    assert time.perf_counter() - t0 >= 0.08


KILLED = """
import sys, time
import formation_lib as fl
from formation_lib.studies import SerialExecutor
from formation_lib.studies.montecarlo import random_scenarios
from formation_lib.studies.sweep import sweep

runs = random_scenarios(40, base=fl.Scenario(duration=3.0), seed=11)
sweep(runs, sys.argv[1], SerialExecutor(), batch_size=4, on_batch=lambda k: time.sleep(0.25))
"""


def _batches(store):
    return sorted(p.name for p in store.glob("batch-*.parquet"))


def test_a_killed_sweep_resumes_with_only_the_missing_batches(tmp_path):
    store, whole = tmp_path / "killed", tmp_path / "whole"
    runs = random_scenarios(40, base=fl.Scenario(duration=3.0), seed=11)
    child = subprocess.Popen([sys.executable, "-c", KILLED, str(store)], stderr=subprocess.PIPE)
    try:
        deadline = time.monotonic() + KILL_SECONDS
        while len(_batches(store)) < 3 and child.poll() is None and time.monotonic() < deadline:
            time.sleep(0.01)
    finally:
        child.send_signal(signal.SIGKILL)
        _, err = child.communicate(timeout=KILL_SECONDS)
    assert child.returncode == -signal.SIGKILL, err.decode()
    kept = {name: (store / name).read_bytes() for name in _batches(store)}
    assert 3 <= len(kept) < 10, kept.keys()
    resumed = sw.sweep(runs, store, SerialExecutor(), progress=True)  # the store's batch size
    assert resumed.batches == 10 and resumed.batch_size == 4
    assert resumed.skipped == len(kept) and len(resumed.computed) == 10 - len(kept)
    assert {sw.batch_name(k) for k in resumed.computed} == {
        f"batch-{k:06d}.parquet" for k in range(10)
    } - set(kept)
    assert all((store / name).read_bytes() == data for name, data in kept.items())  # not written again
    assert not list(store.glob(f"*{TEMP_SUFFIX}"))  # a killed writer's temporary file is removed
    _same_table(resumed.table, sw.sweep(runs, whole, SerialExecutor(), batch_size=4).table)
    assert sw.sweep(runs, store).computed == ()  # complete: nothing to do


def _other_reduce(result):
    return {"error": float(result.steady_state_error().max())}


def test_a_store_of_other_runs_or_code_is_refused_in_one_line(tmp_path, monkeypatch):
    runs = _runs(4, duration=1.0)
    store = tmp_path / "store"
    sw.sweep(runs, store, batch_size=2)

    def refused(pattern, *args, **kwargs):
        with pytest.raises(ValueError, match=pattern) as info:
            sw.sweep(*args, **kwargs)
        assert str(store) in str(info.value) and "\n" not in str(info.value)

    refused("holds a sweep of other scenarios", _runs(4, seed=8, duration=1.0), store)
    refused("holds a sweep of other scenarios", runs[:3], store)
    refused("another code version", runs, store, reduce=_other_reduce)
    refused("holds batches of 2 runs, not 3", runs, store, batch_size=3)
    with monkeypatch.context() as m:
        m.setattr(sw, "package_stamp", lambda: "an edited model")
        refused("another code version", runs, store)
    assert sw.sweep(runs, store).computed == ()  # the store itself is untouched
    (store / sw.MANIFEST).write_text("{not json")
    refused("damaged sweep manifest", runs, store)
    foreign = tmp_path / "foreign"
    foreign.mkdir()
    (foreign / "notes.txt").write_text("a folder of something else")
    with pytest.raises(ValueError, match="is not empty and holds no manifest.json"):
        sw.sweep(runs, foreign)


@pytest.mark.parametrize(
    "kwargs, pattern",
    [
        ({"batch_size": 0}, r"batch_size must be an integer >= 1, got 0"),
        ({"batch_size": -3}, r"batch_size must be an integer >= 1"),
        ({"batch_size": 2.5}, r"batch_size must be an integer"),
        ({"batch_size": True}, r"batch_size must be an integer"),
        ({"batch_size": "4"}, r"batch_size must be an integer"),
        ({"store": 3}, r"store must be a file path"),
        ({"store": ""}, r"store must be a file path"),
        ({"store": None}, r"store must be a file path"),
        ({"store": "FILE"}, r"is a file, not a folder"),
        ({"store": "FILE/store"}, r"cannot be made"),
        ({"scenarios": []}, r"scenarios must hold at least one Scenario"),
        ({"scenarios": ["paper"]}, r"scenarios\[0\] must be a Scenario, got str"),
        ({"executor": "dask"}, r"executor must be a concurrent.futures.Executor"),
        ({"reduce": 3}, r"reduce must be a callable"),
        ({"progress": "yes"}, r"progress must be True or False"),
        ({"on_batch": 1}, r"on_batch must be a callable or None"),
    ],
)
def test_bad_input_is_one_line(tmp_path, kwargs, pattern):
    (tmp_path / "FILE").write_text("a file")
    args = {"scenarios": _runs(2, duration=1.0), "store": tmp_path / "store"} | kwargs
    if isinstance(args["store"], str) and args["store"].startswith("FILE"):
        args["store"] = tmp_path / args["store"]
    with pytest.raises(ValueError, match=pattern) as info:
        sw.sweep(args.pop("scenarios"), args.pop("store"), **args)
    assert "\n" not in str(info.value)


def _nested(result):
    return {"pose": result.pose}


def test_a_reduce_must_give_flat_columns(tmp_path):
    assert sw.columns(summarize(fl.simulate(fl.Scenario(duration=1.0), warn=False))).keys() == {
        "steady_state_error_1",
        "steady_state_error_2",
        "estimate_error_1",
        "estimate_error_2",
        "first_detection",
        "saturated",
    }
    assert sw.columns(np.float64(2.5)) == {"value": 2.5}
    with pytest.raises(ValueError, match="'pose' is a ndarray"):
        sw.sweep(_runs(1, duration=1.0), tmp_path / "store", reduce=_nested)
    with pytest.raises(ValueError, match="names it 'run'"):
        sw.columns({"run": 1})
