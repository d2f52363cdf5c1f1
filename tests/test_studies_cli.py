"""``python -m formation_lib.studies``: one-line errors, and figures that are byte-reproducible."""

import importlib

from formation_lib import Scenario
from formation_lib.studies import SerialExecutor, montecarlo, obstacles
from formation_lib.studies.__main__ import main
from formation_lib.studies.figures import StudySizes, markdown_table, qualified, short_run
from formation_lib.view.figures import save_figure


def test_bad_arguments_exit_with_status_2(capsys):
    assert main(["figures", "--workers", "0"]) == 2
    assert "--workers must be >= 1" in capsys.readouterr().err


def test_short_sizes_follow_the_switch(monkeypatch):
    monkeypatch.setenv("FORMATION_LAB_SHORT", "1")
    assert short_run()
    monkeypatch.setenv("FORMATION_LAB_SHORT", "0")
    assert not short_run()
    assert StudySizes().mc_runs >= 200  # the minimum for the full study


def test_study_figure_bytes_are_reproducible(tmp_path):
    import matplotlib.pyplot as plt

    mc = montecarlo.monte_carlo(2, base=Scenario(duration=2.0), executor=SerialExecutor())
    files = []
    for run in ("a", "b"):
        fig = montecarlo.plot_error_distribution(mc)
        files.append(save_figure(fig, tmp_path / f"mc_{run}"))
        plt.close(fig)
    for x, y in zip(*files):
        assert x.read_bytes() == y.read_bytes(), x.suffix
    table = markdown_table(montecarlo.summary_table(mc))
    assert table.splitlines()[0].startswith("| mode | runs | median [mm]")


def test_a_caption_names_a_function_that_exists():
    """The tables' captions take a function's name from the function: it imports back to it."""
    for function in (obstacles.obstacle_table, obstacles.headline, markdown_table):
        module, _, name = qualified(function).rpartition(".")
        assert getattr(importlib.import_module(module), name) is function


class _Terminal:
    """Standard error as a terminal shows it."""

    def __init__(self):
        self.text = ""

    def isatty(self):
        return True

    def write(self, text):
        self.text += text

    def flush(self):
        pass


def test_progress_bars_only_on_a_terminal(tmp_path, monkeypatch, capsys):
    import formation_lib.studies.figures as figures

    asked = []
    monkeypatch.setattr(figures, "make_study_figures", lambda *a, bars, **kw: asked.append(bars) or [])
    assert main(["figures", "--out", str(tmp_path)]) == 0  # stderr captured: a pipe, not a terminal
    monkeypatch.setattr("sys.stderr", _Terminal())
    assert main(["figures", "--out", str(tmp_path)]) == 0
    assert asked == [False, True]


def test_a_log_of_the_studies_holds_no_progress_bar(tmp_path, capsys):
    args = ["figures", "--short", "--only", "validity", "--out", str(tmp_path), "--data", str(tmp_path)]
    assert main(args) == 0
    out, err = capsys.readouterr()
    assert "validity map" in out and "\r" not in out + err and "run/s" not in err and "%|" not in err
