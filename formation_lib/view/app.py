"""Notebook 05 alone as a web app: Voila with the project's template and settings.

``python -m formation_lib.view.app [NOTEBOOK] [Voila options]`` (``make app``) serves the
explorer of ``notebooks/05_interactive.ipynb`` as ``voila NOTEBOOK`` does, with three
differences, all in :func:`voila_command`:

- it serves with a random token (``--Voila.auto_token=True``; Voila 0.5 serves with none
  unless asked): a request for the page, a kernel or its websocket without the token is
  refused (a redirect to the login page, or 403); only the template's static files answer
  without it. Another user of a shared machine can neither open the app nor run code in its
  kernel. Voila prints the address with the token (``Voilà is running at:`` then
  ``http://localhost:8866/?token=…``): open that one. The browser that :func:`main` opens is
  sent there through a file only this user can read (mode 0600), as JupyterLab does, so the
  token is on no command line. ``--token=SECRET`` chooses the token (then it is on the
  command line, where every local user can read it);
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

import html
import os
import sys
import tempfile
import threading
import webbrowser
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
        ``python -m voila NOTEBOOK --template=formation --Voila.auto_token=True ...`` and
        ``options``.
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
        "--Voila.auto_token=True",  # a random token unless options give one
        "--TagRemovePreprocessor.enabled=True",
        f"--TagRemovePreprocessor.remove_cell_tags={NOTEBOOK_ONLY}",
        *options,
    ]
    paths = [str(DATA_DIR), *filter(None, os.environ.get("JUPYTER_PATH", "").split(os.pathsep))]
    return argv, {**os.environ, "JUPYTER_PATH": os.pathsep.join(paths)}


def _app():
    """Voila, opening the browser on the address with the token.

    Voila 0.5 opens its bare address, which with a token shows only the login page."""
    from voila.app import Voila

    class App(Voila):
        opened = None

        def launch_browser(self):
            try:
                browser = webbrowser.get(self.browser or None)
            except webbrowser.Error as exc:
                self.log.warning(f"No web browser found: {exc}.")
                return
            token = self.identity_provider.token
            url = self.connection_url + (f"?token={token}" if token else "")
            fd, self.opened = tempfile.mkstemp(suffix=".html")  # mode 0600: only this user reads it
            with open(fd, "w", encoding="utf-8") as page:
                page.write(f'<meta http-equiv="refresh" content="0;url={html.escape(url)}">\n')
            uri, new = Path(self.opened).as_uri(), self.webbrowser_open_new
            threading.Thread(target=browser.open, args=(uri,), kwargs={"new": new}).start()

        def stop(self):
            super().stop()
            if self.opened:
                Path(self.opened).unlink(missing_ok=True)

    return App


def main(argv: list[str] | None = None) -> int:
    """Serve the app until interrupted; ``argv``: an optional notebook, then Voila options."""
    args = list(sys.argv[1:] if argv is None else argv)
    notebook = args.pop(0) if args and not args[0].startswith("-") else NOTEBOOK
    command, env = voila_command(notebook, *args)
    os.environ["JUPYTER_PATH"] = env["JUPYTER_PATH"]
    _app().launch_instance(argv=command[3:])
    return 0


if __name__ == "__main__":
    sys.exit(main())
