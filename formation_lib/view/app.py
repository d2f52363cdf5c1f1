"""Notebook 05 alone as a web app: Voila with the project's template and settings.

``python -m formation_lib.view.app [NOTEBOOK] [Voila options]`` (``make app``) serves the
explorer of ``notebooks/05_interactive.ipynb`` as ``voila NOTEBOOK`` does, with two
differences, both in :func:`voila_command`:

- the cells tagged ``notebook-only`` (:data:`NOTEBOOK_ONLY`: the title and learning goals,
  the exercise, the timing table, how to drive the explorer from code) are removed before
  the notebook runs, so the app shows the explorer and its short how-to, and runs no more
  than they need;
- the page uses the template ``formation``, Voila's ``lab`` template without the two
  Font Awesome style sheets it asks a CDN for (the widgets bring their own icon font): the
  page loads everything from the Voila server itself.

Any further option is passed to Voila, e.g. ``--port=8867`` or ``--no-browser``.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

#: The tag of the cells the app leaves out.
NOTEBOOK_ONLY = "notebook-only"
#: A Jupyter data directory holding the template, ``voila/templates/formation``.
DATA_DIR = Path(__file__).resolve().parent / "voila_app"
NOTEBOOK = Path(__file__).resolve().parents[2] / "notebooks" / "05_interactive.ipynb"


def voila_command(notebook: str | os.PathLike = NOTEBOOK, *options: str) -> tuple[list[str], dict]:
    """The command line and environment that serve ``notebook`` as the app.

    Returns
    -------
    argv : list of str
        ``python -m voila NOTEBOOK --template=formation ...`` and ``options``.
    env : dict
        The current environment with :data:`DATA_DIR` first on ``JUPYTER_PATH``, where
        Voila looks for templates.
    """
    path = Path(notebook)
    if not path.is_file():
        raise ValueError(f"notebook must be an existing .ipynb file, got {str(notebook)!r}")
    argv = [
        sys.executable,
        "-m",
        "voila",
        str(path),
        "--template=formation",
        "--TagRemovePreprocessor.enabled=True",
        f"--TagRemovePreprocessor.remove_cell_tags={NOTEBOOK_ONLY}",
        *options,
    ]
    paths = [str(DATA_DIR), *filter(None, os.environ.get("JUPYTER_PATH", "").split(os.pathsep))]
    return argv, {**os.environ, "JUPYTER_PATH": os.pathsep.join(paths)}


def main(argv: list[str] | None = None) -> int:
    """Serve the app until interrupted; ``argv``: an optional notebook, then Voila options."""
    args = list(sys.argv[1:] if argv is None else argv)
    notebook = args.pop(0) if args and not args[0].startswith("-") else NOTEBOOK
    command, env = voila_command(notebook, *args)
    os.environ["JUPYTER_PATH"] = env["JUPYTER_PATH"]
    from voila.app import main as voila_main

    voila_main(argv=command[3:])
    return 0


if __name__ == "__main__":
    sys.exit(main())
