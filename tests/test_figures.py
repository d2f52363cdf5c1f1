from pathlib import Path

import pytest

from formation_lib.view.figures import PAPER_FIGURES, claims_table, paper_figure, save_figure

ROOT = Path(__file__).resolve().parents[1]


def test_figures_are_deterministic(tmp_path, paper_results):
    import matplotlib.pyplot as plt

    for number in (7, 12):
        mode = PAPER_FIGURES[number][0]
        files = []
        for run in ("a", "b"):
            fig = paper_figure(number, paper_results[mode])
            files.append(save_figure(fig, tmp_path / f"{run}{number}"))
            plt.close(fig)
        for x, y in zip(*files):
            assert x.read_bytes() == y.read_bytes(), x.suffix
        assert b"CreationDate" not in files[0][1].read_bytes()


def test_figure_number_is_checked(paper_results):
    with pytest.raises(ValueError, match="number must be one of"):
        paper_figure(13, paper_results["exact"])
    with pytest.raises(ValueError, match="shows the 'exact' mode"):
        paper_figure(7, paper_results["cooperative"])


def test_readme_table_is_the_measured_one(paper_results):
    readme = (ROOT / "README.md").read_text()
    assert claims_table(paper_results) in readme


def test_committed_figures_exist():
    for number in PAPER_FIGURES:
        for ext in ("png", "pdf"):
            assert (ROOT / "figures" / f"fig{number:02d}.{ext}").stat().st_size > 1000
