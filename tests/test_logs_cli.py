import subprocess
import sys

import numpy as np
import pandas as pd
import pytest

from formation_lib import scenarios, simulate
from formation_lib.cli import main
from formation_lib.logs import load_log, write_log


@pytest.fixture(scope="module")
def short_run():
    sc = scenarios.paper("cooperative", duration=2.0, seed=4)
    return sc, simulate(sc)


def test_log_round_trip(tmp_path, short_run):
    sc, r = short_run
    path = write_log(r.to_dataframe(), sc, tmp_path / "run.csv")
    log = load_log(path)
    pd.testing.assert_frame_equal(log.frame, r.to_dataframe())
    assert log.scenario == sc
    assert log.meta["seed"] == 4 and log.meta["library_version"]
    assert not list(tmp_path.glob(".*tmp"))  # no temporary files left


def test_same_scenario_same_bytes(tmp_path, short_run):
    sc, r = short_run
    a = write_log(r.to_dataframe(), sc, tmp_path / "a.csv")
    b = write_log(simulate(sc).to_dataframe(), sc, tmp_path / "b.csv")
    assert a.read_bytes() == b.read_bytes()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.csv", "b.csv"]  # one file a log


def test_cli_simulate_writes_a_log(tmp_path, capsys):
    out = tmp_path / "run.csv"
    assert main(["simulate", "--mode", "exact", "--out", str(out), "--duration", "1"]) == 0
    log = load_log(out)
    assert np.isclose(log.frame["t"].max(), 1.0)
    assert "steady-state error" in capsys.readouterr().out


@pytest.mark.parametrize(
    "argv, match",
    [
        (["simulate", "--mode", "psychic", "--out", "x.csv"], "mode must be one of"),
        (["simulate", "--mode", "exact", "--out", "x.txt"], "must end in .csv"),
        (["simulate", "--mode", "exact", "--out", "x.csv", "--sigma", "-1"], "sigma must be > 0"),
        (["simulate", "--mode", "exact", "--out", "x.csv", "--duration", "abc"], "invalid float"),
        (["simulate", "--mode", "exact", "--out", "/nonexistent/dir/x.csv"], "log folder does not exist"),
        (["explode"], "invalid choice"),
    ],
)
def test_cli_user_errors_are_one_line(argv, match, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("formation-lab: error: ")
    assert match in err
    assert not list(tmp_path.iterdir())  # nothing half written


def test_module_entry_point_exit_status(tmp_path):
    p = subprocess.run(
        [
            sys.executable,
            "-m",
            "formation_lib",
            "simulate",
            "--mode",
            "nope",
            "--out",
            str(tmp_path / "a.csv"),
        ],
        capture_output=True,
        text=True,
    )
    assert p.returncode == 2 and "Traceback" not in p.stderr and len(p.stderr.splitlines()) == 1


#: A file name a hostile or careless user may pass: an OSC title sequence, a CSI colour, a C1
#: control, a newline; and how every line the CLIs print shows it.
HOSTILE = "\x1b]0;x\x07\x1b[31m\x9b\nend"
SHOWN = "\\x1b]0;x\\x07\\x1b[31m\\x9b\\nend"


def test_the_simulate_success_line_escapes_the_path(tmp_path, capsys):
    out = tmp_path / f"{HOSTILE}.csv"
    assert main(["simulate", "--mode", "exact", "--out", str(out), "--duration", "1"]) == 0
    printed = capsys.readouterr().out
    assert printed.startswith(
        f"wrote {tmp_path}/{SHOWN}.csv (101 samples); steady-state error per robot [mm]: "
    )
    assert (
        printed.count("\n") == 1 and "\x1b" not in printed and "\x9b" not in printed and "\x07" not in printed
    )
    assert len(load_log(out).frame) > 0


def fake_figures(out, data, *args, progress=None, **kwargs):
    progress(f"wrote {out}/fig.png")
    return ["fig.png"]


def failing_figures(out, *args, **kwargs):
    raise ValueError(f"cannot write {out}")


@pytest.mark.parametrize("cli", ["formation_lib.cli", "formation_lib.studies.__main__"])
def test_every_line_of_the_figure_commands_escapes_the_path(cli, monkeypatch, capsys):
    import importlib

    module = importlib.import_module(cli)
    target = "formation_lib.view.figures" if cli == "formation_lib.cli" else "formation_lib.studies.figures"
    name = "make_paper_figures" if cli == "formation_lib.cli" else "make_study_figures"
    monkeypatch.setattr(importlib.import_module(target), name, fake_figures)
    assert module.main(["figures", "--out", HOSTILE, "--data", HOSTILE]) == 0
    assert capsys.readouterr().out == f"wrote {SHOWN}/fig.png\nwrote 1 files to {SHOWN}/ and {SHOWN}/\n"
    monkeypatch.setattr(importlib.import_module(target), name, failing_figures)
    assert module.main(["figures", "--out", HOSTILE]) == 2
    prog = "formation-lab" if cli == "formation_lib.cli" else "python -m formation_lib.studies"
    assert capsys.readouterr().err == f"{prog}: error: cannot write {SHOWN}\n"
