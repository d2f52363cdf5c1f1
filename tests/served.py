"""Notebook 05 served to a browser: JupyterLab and the Voila app, and how a page is driven.

One copy for the browser tests (``tests/test_browser.py``) and the browser benchmark
(``benchmarks/browser.py``): a server started on a free port of 127.0.0.1 in a process group
of its own (its kernels with it) and stopped with it, and the few page operations both need
(run every cell, press a slider's key, wait for a new picture). Nothing here needs pytest: a
server that does not start raises :class:`ServerError`.
"""

from __future__ import annotations

import os
import re
import shutil
import signal
import socket
import subprocess
import sys
import time
import urllib.request
from contextlib import contextmanager
from pathlib import Path

from formation_lib.view.app import voila_command

ROOT = Path(__file__).resolve().parents[1]
NOTEBOOK = ROOT / "notebooks" / "05_interactive.ipynb"
TOKEN = "formation-lab-browser-test"
START_TIMEOUT = 90  # [s] for a server to answer on a loaded machine
RUN_TIMEOUT = 180_000  # [ms] for all cells to run (a short run takes seconds)
UPDATE_TIMEOUT = 60_000  # [ms] for the picture to change after a key press
VIEWPORT = {"width": 1024, "height": 768}  # the window of a small laptop or a projector
#: The line Voila prints with the address and the token it drew.
SERVING = re.compile(r"Voilà is running at:\s+(http://127\.0\.0\.1:\d+/\?token=([0-9a-f]+))\s")


class ServerError(RuntimeError):
    """A server exited or did not answer in time; the message ends with its log."""


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def copy_notebook(folder: Path) -> Path:
    """``notebooks/05_interactive.ipynb`` copied into ``folder``, the folder a server serves."""
    return Path(shutil.copy(NOTEBOOK, Path(folder) / NOTEBOOK.name))


def serve(argv, url, folder, env=None, short=True):
    """Start a server in ``folder``, in its own process group; wait until ``url`` answers.

    ``short``: the notebook's short run sizes (``FORMATION_LAB_SHORT=1``). Returns the process
    and its open log file (``folder/server.log``); :func:`stop` ends both.
    """
    env = {**(env or os.environ), "JUPYTER_CONFIG_DIR": str(folder / "config")}
    env.pop("FORMATION_LAB_SHORT", None)
    if short:
        env["FORMATION_LAB_SHORT"] = "1"
    log = open(folder / "server.log", "wb")  # noqa: SIM115  closed with the server
    proc = subprocess.Popen(
        argv, cwd=folder, env=env, stdout=log, stderr=subprocess.STDOUT, start_new_session=True
    )
    deadline = time.monotonic() + START_TIMEOUT
    while True:
        if proc.poll() is not None:
            log.close()
            raise ServerError(
                f"server exited with {proc.returncode}:\n{(folder / 'server.log').read_text()[-3000:]}"
            )
        try:
            with urllib.request.urlopen(url, timeout=5) as response:
                if response.status == 200:
                    break
        except OSError:
            pass
        if time.monotonic() > deadline:
            stop(proc)
            log.close()
            tail = (folder / "server.log").read_text()[-3000:]
            raise ServerError(f"server did not answer within {START_TIMEOUT} s:\n{tail}")
        time.sleep(0.5)
    return proc, log


def stop(proc) -> None:
    # The server and the kernels it started share its process group.
    try:
        os.killpg(proc.pid, signal.SIGTERM)
        proc.wait(timeout=20)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()
    except ProcessLookupError:
        pass


@contextmanager
def jupyterlab(folder: Path, short: bool = True):
    """JupyterLab serving ``folder`` on a free port of 127.0.0.1 with :data:`TOKEN`; yields its base URL."""
    folder = Path(folder)
    port = free_port()
    base = f"http://127.0.0.1:{port}"
    # No toast asking to fetch news: it would lie over the lower right of the notebook.
    notification = folder / "settings" / "@jupyterlab" / "apputils-extension"
    notification.mkdir(parents=True, exist_ok=True)
    (notification / "notification.jupyterlab-settings").write_text('{"fetchNews": "false"}')
    argv = [
        sys.executable,
        "-m",
        "jupyter",
        "lab",
        "--ServerApp.ip=127.0.0.1",
        f"--ServerApp.port={port}",
        "--ServerApp.port_retries=0",
        f"--IdentityProvider.token={TOKEN}",
        "--ServerApp.open_browser=False",
        "--ServerApp.allow_root=True",
        f"--ServerApp.root_dir={folder}",
        "--LabApp.expose_app_in_browser=True",
        "--LabApp.news_url=None",
        "--LabApp.check_for_updates_class=jupyterlab.NeverCheckForUpdate",
        f"--LabApp.workspaces_dir={folder / 'workspaces'}",
        f"--LabApp.user_settings_dir={folder / 'settings'}",
    ]
    proc, log = serve(argv, f"{base}/api/status?token={TOKEN}", folder, short=short)
    try:
        yield base
    finally:
        stop(proc)
        log.close()


@contextmanager
def voila_app(folder: Path, short: bool = True):
    """The app serving ``folder``'s notebook on a free port, as ``make app`` serves it
    (:func:`~formation_lib.view.app.voila_command`); yields (base URL, token, URL).

    No token is given: the app draws its own, and the URL is the one it prints."""
    folder = Path(folder)
    port = free_port()
    argv, env = voila_command(
        folder / NOTEBOOK.name, "--no-browser", f"--port={port}", "--Voila.ip=127.0.0.1"
    )
    # A static file of the app's template answers once the server is up, without running the notebook.
    ready = f"http://127.0.0.1:{port}/voila/templates/formation/static/voila-style.js"
    proc, log = serve(argv, ready, folder, env, short=short)
    try:
        printed = SERVING.search((folder / "server.log").read_text(encoding="utf-8"))
        if not printed:
            raise ServerError("the app did not print its address with a token")
        url, token = printed.groups()
        yield f"http://127.0.0.1:{port}", token, url
    finally:
        stop(proc)
        log.close()


ALL_RUN_AND_IDLE = """
() => {
  const panel = window.jupyterapp.shell.currentWidget;
  if (!panel || !panel.content || !panel.sessionContext.session) return false;
  const kernel = panel.sessionContext.session.kernel;
  const code = panel.content.widgets.filter(c => c.model.type === 'code');
  const failed = code.some(c => {
    for (let i = 0; i < c.model.outputs.length; i++) {
      if (c.model.outputs.get(i).type === 'error') return true;
    }
    return false;
  });
  // Run all stops at an error: then the error is reported rather than waited for.
  return kernel !== null && kernel.status === 'idle' && code.length > 0
         && (failed || code.every(c => c.model.executionCount !== null));
}
"""

ERROR_OUTPUTS = """
() => {
  const panel = window.jupyterapp.shell.currentWidget;
  const errors = [];
  for (const cell of panel.content.widgets) {
    if (cell.model.type !== 'code') continue;
    const outputs = cell.model.outputs;
    for (let i = 0; i < outputs.length; i++) {
      const o = outputs.get(i);
      if (o.type === 'error') errors.push(o.toJSON().ename + ': ' + o.toJSON().evalue);
    }
  }
  return errors;
}
"""

KERNEL_IDLE = """
() => {
  const panel = window.jupyterapp.shell.currentWidget;
  const session = panel && panel.sessionContext && panel.sessionContext.session;
  return !!(session && session.kernel && session.kernel.status === 'idle');
}
"""


def open_in_jupyterlab(page, base: str) -> None:
    """Open the notebook in JupyterLab at ``base`` and run every cell; wait for the kernel to go idle."""
    page.goto(f"{base}/lab/tree/{NOTEBOOK.name}?token={TOKEN}", timeout=RUN_TIMEOUT)
    page.wait_for_function("() => window.jupyterapp !== undefined", timeout=RUN_TIMEOUT)
    page.wait_for_function(KERNEL_IDLE, timeout=RUN_TIMEOUT)
    page.evaluate("() => window.jupyterapp.commands.execute('notebook:run-all-cells')")
    page.wait_for_function(ALL_RUN_AND_IDLE, timeout=RUN_TIMEOUT, polling=500)


def press(page, widget_class: str, key: str, times: int) -> None:
    """Press ``key`` ``times`` on the handle of the slider of class ``widget_class``."""
    handle = page.locator(f".{widget_class} .noUi-handle")
    handle.focus()
    for _ in range(times):
        handle.press(key)


def source(page) -> str:
    """The source of the trajectory's picture."""
    return page.locator("img.formation-trajectory").get_attribute("src")


NEW_PICTURE = (
    "old => { const i = document.querySelector('img.formation-trajectory');"
    " return i.src !== old && i.complete && i.naturalWidth > 0; }"
)


def wait_for_new_picture(page, before: str) -> str:
    """Wait until the trajectory image shows a new picture (a new source, loaded); its source.

    Raises Playwright's TimeoutError after :data:`UPDATE_TIMEOUT`."""
    page.wait_for_function(NEW_PICTURE, arg=before, timeout=UPDATE_TIMEOUT, polling=100)
    return source(page)
