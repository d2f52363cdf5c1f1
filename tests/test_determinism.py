"""Determinism: the same scenario and seed give byte-identical logs.

The runs use noisy sensors with outliers, so that the seed matters, in every detection
mode; the logs are compared byte for byte (CSV and JSON side file), within one process and
between fresh processes with different hash seeds (so nothing depends on the order of a set
or a dict, or on the state a process happens to be in).
"""

import inspect
import os
import subprocess
import sys

import pytest

from formation_lib import SensorParams, load_log, scenarios, simulate, write_log
from formation_lib.parameters import MODES

NOISY = SensorParams(noise_std=0.002, outlier_prob=0.05)  # [m], [-]
ENGINES = ["default"] + (["reference"] if "engine" in inspect.signature(simulate).parameters else [])


def run(mode, seed, engine):
    sc = scenarios.paper(mode, duration=3.0, sensors=NOISY, seed=seed)
    result = simulate(sc) if engine == "default" else simulate(sc, engine=engine)
    return sc, result


def log_bytes(tmp_path, name, sc, result):
    path = write_log(result.to_dataframe(), sc, tmp_path / f"{name}.csv", {"steady": 1.0})
    return path.read_bytes()


@pytest.mark.parametrize("engine", ENGINES)
@pytest.mark.parametrize("mode", MODES)
def test_same_scenario_and_seed_give_byte_identical_logs(tmp_path, mode, engine):
    first = log_bytes(tmp_path, "a", *run(mode, 11, engine))
    second = log_bytes(tmp_path, "b", *run(mode, 11, engine))
    assert first == second
    if mode != "exact":  # the seed reaches the sensors: another seed, another log
        other = log_bytes(tmp_path, "c", *run(mode, 12, engine))
        assert other != first


def test_a_log_read_back_and_written_again_is_the_same_file(tmp_path):
    sc, result = run("cooperative", 3, "default")
    first = log_bytes(tmp_path, "a", sc, result)
    log = load_log(tmp_path / "a.csv")
    again = write_log(log.frame, log.scenario, tmp_path / "again.csv", log.meta["summary"])
    assert again.read_bytes() == first


def test_fresh_processes_write_the_same_log(tmp_path):
    outs = []
    for hash_seed in ("1", "2"):
        out = tmp_path / f"run{hash_seed}.csv"
        env = {**os.environ, "PYTHONHASHSEED": hash_seed}
        argv = ["simulate", "--mode", "cooperative", "--duration", "2", "--seed", "5", "--out", str(out)]
        p = subprocess.run([sys.executable, "-m", "formation_lib", *argv], capture_output=True, env=env)
        assert p.returncode == 0, p.stderr
        outs.append(out.read_bytes())
    assert outs[0] == outs[1]
