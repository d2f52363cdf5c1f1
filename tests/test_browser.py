"""Notebook 05 in a real browser: JupyterLab (and Voila) driven by Playwright through Chromium.

A fixture starts JupyterLab on 127.0.0.1 with a fixed token on a free port, serving a
temporary folder that holds a copy of ``notebooks/05_interactive.ipynb``; Playwright drives
the system Chromium (Debian's ``chromium`` package; ``playwright install`` is not needed).
The test runs all cells, waits for the kernel to go idle, moves the sigma slider and the
Phi_1 slider with the keyboard, and checks that the plot image changed and that no cell shows
an error. A second test serves the notebook alone with Voila, as ``make app`` does.

Without Chromium (at ``/usr/bin/chromium``, or where ``CHROMIUM`` names it) the tests are
skipped, saying why; with ``CI=true`` they must run, and fail instead.
"""

import os
import shutil
import signal
import socket
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
NOTEBOOK = ROOT / "notebooks" / "05_interactive.ipynb"
CHROMIUM = os.environ.get("CHROMIUM", "/usr/bin/chromium")
CHROMIUM_ARGS = [
    "--no-sandbox",
    "--disable-gpu",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
]
TOKEN = "formation-lab-browser-test"
START_TIMEOUT = 90  # [s] for a server to answer on a loaded machine
RUN_TIMEOUT = 180_000  # [ms] for all cells to run (a short run takes seconds)
UPDATE_TIMEOUT = 60_000  # [ms] for the picture to change after a key press


def _unavailable(reason: str):
    if os.environ.get("CI") == "true":
        pytest.fail(f"the browser test must run under CI=true: {reason}")
    pytest.skip(reason)


@pytest.fixture(scope="module")
def browser():
    if not (Path(CHROMIUM).is_file() and os.access(CHROMIUM, os.X_OK)):
        _unavailable(f"no Chromium at {CHROMIUM} (install Debian's package: apt-get install chromium)")
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        _unavailable("the playwright package is not installed")
    with sync_playwright() as p:
        chromium = p.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS, headless=True)
        try:
            yield chromium
        finally:
            chromium.close()


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _serve(argv, url, tmp):
    """Start a server in its own process group; wait until ``url`` answers."""
    env = {**os.environ, "FORMATION_LAB_SHORT": "1", "JUPYTER_CONFIG_DIR": str(tmp / "config")}
    log = open(tmp / "server.log", "wb")  # noqa: SIM115  closed with the server
    proc = subprocess.Popen(
        argv, cwd=tmp, env=env, stdout=log, stderr=subprocess.STDOUT, start_new_session=True
    )
    deadline = time.monotonic() + START_TIMEOUT
    while True:
        if proc.poll() is not None:
            log.close()
            pytest.fail(f"server exited with {proc.returncode}:\n{(tmp / 'server.log').read_text()[-3000:]}")
        try:
            with urllib.request.urlopen(url, timeout=5) as response:
                if response.status == 200:
                    break
        except OSError:
            pass
        if time.monotonic() > deadline:
            _stop(proc)
            log.close()
            pytest.fail(
                f"server did not answer within {START_TIMEOUT} s:\n{(tmp / 'server.log').read_text()[-3000:]}"
            )
        time.sleep(0.5)
    return proc, log


def _stop(proc) -> None:
    # The server and the kernels it started share its process group.
    try:
        os.killpg(proc.pid, signal.SIGTERM)
        proc.wait(timeout=20)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()
    except ProcessLookupError:
        pass


@pytest.fixture
def served_notebook(tmp_path):
    shutil.copy(NOTEBOOK, tmp_path / NOTEBOOK.name)
    return tmp_path


@pytest.fixture
def lab(served_notebook, browser):
    """JupyterLab on a free port of 127.0.0.1 with a fixed token; yields its base URL."""
    port = _free_port()
    base = f"http://127.0.0.1:{port}"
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
        f"--ServerApp.root_dir={served_notebook}",
        "--LabApp.expose_app_in_browser=True",
        "--LabApp.news_url=None",
        "--LabApp.check_for_updates_class=jupyterlab.NeverCheckForUpdate",
        f"--LabApp.workspaces_dir={served_notebook / 'workspaces'}",
        f"--LabApp.user_settings_dir={served_notebook / 'settings'}",
    ]
    proc, log = _serve(argv, f"{base}/api/status?token={TOKEN}", served_notebook)
    try:
        yield base
    finally:
        _stop(proc)
        log.close()


@pytest.fixture
def voila(served_notebook, browser):
    """Voila serving the notebook alone, as ``make app`` does; yields its URL."""
    port = _free_port()
    argv = [
        sys.executable,
        "-m",
        "voila",
        str(served_notebook / NOTEBOOK.name),
        "--no-browser",
        f"--port={port}",
        "--Voila.ip=127.0.0.1",
        f"--token={TOKEN}",
    ]
    url = f"http://127.0.0.1:{port}/?token={TOKEN}"
    proc, log = _serve(argv, url, served_notebook)
    try:
        yield url
    finally:
        _stop(proc)
        log.close()


def _press(page, widget_class: str, key: str, times: int) -> None:
    handle = page.locator(f".{widget_class} .noUi-handle")
    handle.focus()
    for _ in range(times):
        handle.press(key)


def _wait_for_new_picture(page, before: bytes, what: str) -> bytes:
    image = page.locator("img.formation-plots")
    deadline = time.monotonic() + UPDATE_TIMEOUT / 1000
    while time.monotonic() < deadline:
        page.wait_for_timeout(250)
        now = image.screenshot()
        if now != before:
            return now
    pytest.fail(f"the plot image did not change after moving {what}")


def _readout(page, widget_class: str) -> str:
    return page.locator(f".{widget_class} .widget-readout").inner_text()


def _move_sliders_and_check(page) -> None:
    image = page.locator("img.formation-plots")
    image.wait_for(state="visible", timeout=RUN_TIMEOUT)
    before = image.screenshot()
    sigma = _readout(page, "formation-sigma")
    _press(page, "formation-sigma", "ArrowRight", 3)
    after_sigma = _wait_for_new_picture(page, before, "the sigma slider")
    assert _readout(page, "formation-sigma") != sigma
    phi = _readout(page, "formation-phi1")
    _press(page, "formation-phi1", "ArrowLeft", 2)
    _wait_for_new_picture(page, after_sigma, "the Phi_1 slider")
    assert _readout(page, "formation-phi1") != phi
    assert "update" in page.locator(".formation-status").inner_text()


NO_ERROR_SHOWN = """
() => Array.from(document.querySelectorAll('.jp-OutputArea-output, .jp-RenderedText'))
      .filter(e => e.getAttribute('data-mime-type') === 'application/vnd.jupyter.stderr'
                   || /Traceback|Error:/.test(e.textContent))
      .map(e => e.textContent.slice(0, 300))
"""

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


def test_sliders_in_jupyterlab(lab, browser):
    page = browser.new_page(viewport={"width": 1400, "height": 1000})
    try:
        page.goto(f"{lab}/lab/tree/{NOTEBOOK.name}?token={TOKEN}", timeout=RUN_TIMEOUT)
        page.wait_for_function("() => window.jupyterapp !== undefined", timeout=RUN_TIMEOUT)
        page.wait_for_function(KERNEL_IDLE, timeout=RUN_TIMEOUT)
        page.evaluate("() => window.jupyterapp.commands.execute('notebook:run-all-cells')")
        page.wait_for_function(ALL_RUN_AND_IDLE, timeout=RUN_TIMEOUT, polling=500)
        assert page.evaluate(ERROR_OUTPUTS) == []
        _move_sliders_and_check(page)
        page.wait_for_function(KERNEL_IDLE, timeout=RUN_TIMEOUT)
        assert page.evaluate(ERROR_OUTPUTS) == []
        assert page.evaluate(NO_ERROR_SHOWN) == []
    finally:
        page.close()


def test_sliders_in_voila(voila, browser):
    page = browser.new_page(viewport={"width": 1400, "height": 1000})
    try:
        page.goto(voila, timeout=RUN_TIMEOUT)
        _move_sliders_and_check(page)
        assert page.evaluate(NO_ERROR_SHOWN) == []
    finally:
        page.close()
