"""Notebook 05 in a real browser: JupyterLab and the Voila app driven by Playwright through Chromium.

A fixture starts JupyterLab (the servers and page helpers are ``tests/served.py``'s, shared
with the browser benchmark) on 127.0.0.1 with a fixed token on a free port, serving a
temporary folder that holds a copy of ``notebooks/05_interactive.ipynb``; Playwright drives
the system Chromium (Debian's ``chromium`` package; ``playwright install`` is not needed).
The JupyterLab test runs all cells, waits for the kernel to go idle, moves the sigma slider
and the Phi_1 slider with the keyboard, and checks that the plot image changed and that no
cell shows an error. The Voila test serves the notebook as ``make app`` does
(:func:`formation_lib.view.app.voila_command`), with the random token the app draws and
prints, and opens the URL it prints; a test without the browser checks that a request without
that token (or with another) is refused, with 403 or a redirect to the login page. Another
checks that the browser ``make app`` opens gets the address with the token through a file
only this user can read, not on its command line.

Both look at the page as a 1024 x 768 window shows it: the sliders' labels and readouts lie
inside the window and clear of every picture, no picture is shown wider than drawn or below
:data:`LEGIBLE` of its drawn width, and no request leaves 127.0.0.1. The Voila test also takes
screenshots (into the test's temporary folder): the page is not blank, a typed value outside a
slider's range is said in the message line, and the plots' region changes with a slider.

Without Chromium (at ``/usr/bin/chromium``, or where ``CHROMIUM`` names it) the tests are
skipped, saying why; with ``CI=true`` they must run, and fail instead.
"""

import http.client
import threading
import types
from pathlib import Path
from urllib.parse import urlsplit

import numpy as np
import pytest
import served
from chromium import headless_chromium
from PIL import Image
from served import ERROR_OUTPUTS, KERNEL_IDLE, RUN_TIMEOUT, UPDATE_TIMEOUT, VIEWPORT

from formation_lib.view.interactive import FONT_PT, PLOT_DPI

#: The narrowest a picture may be shown, as a fraction of its drawn width: its smallest text,
#: min(FONT_PT) = 8 pt = 11.1 CSS px as drawn, stays at 9 CSS px or more.
LEGIBLE = 9.0 / (min(FONT_PT.values()) * PLOT_DPI / 72.0)
TOKEN_HEX = 48  # hex digits of the token jupyter_server draws (24 random bytes)


@pytest.fixture(scope="module")
def browser():
    yield from headless_chromium()


@pytest.fixture
def served_notebook(tmp_path):
    served.copy_notebook(tmp_path)
    return tmp_path


def _started(server):
    """Enter a server's context; a server that does not start fails the test, with its log."""
    try:
        return server.__enter__()
    except served.ServerError as exc:
        pytest.fail(str(exc))


@pytest.fixture
def lab(served_notebook, browser):
    """JupyterLab on a free port of 127.0.0.1 with a fixed token; yields its base URL."""
    server = served.jupyterlab(served_notebook)
    base = _started(server)
    try:
        yield base
    finally:
        server.__exit__(None, None, None)


@pytest.fixture
def app_server(served_notebook):
    """The app on a free port, as ``make app`` serves it (voila_command); yields (base URL, token, URL).

    No token is given: the app draws its own, and the URL is the one it prints."""
    server = served.voila_app(served_notebook)
    base, token, url = _started(server)
    try:
        assert url.startswith(f"{base}/") and len(token) >= TOKEN_HEX
        yield base, token, url
    finally:
        server.__exit__(None, None, None)


@pytest.fixture
def voila(app_server, browser):
    """The app's URL, token included, as it prints it."""
    return app_server[2]


def _status(url: str) -> tuple[int, str]:
    """The status and the Location header of a GET of ``url``, redirects not followed."""
    parts = urlsplit(url)
    connection = http.client.HTTPConnection(parts.hostname, parts.port, timeout=30)
    try:
        connection.request("GET", parts.path + (f"?{parts.query}" if parts.query else ""))
        response = connection.getresponse()
        response.read()
        return response.status, response.getheader("Location") or ""
    finally:
        connection.close()


def test_the_app_refuses_a_request_without_its_token(app_server):
    base, token, _ = app_server
    kernel = "/api/kernels/00000000-0000-0000-0000-000000000000"  # no such kernel
    # with the token: let in (the page is the browser test's; a kernel that is not there is 404)
    assert _status(f"{base}{kernel}?token={token}")[0] == 404
    other = "0" * len(token) if token != "0" * len(token) else "1" * len(token)
    for path in (
        "/",
        f"/?token={other}",
        "/?token=",
        "/05_interactive.ipynb",
        kernel,
        f"{kernel}?token={other}",
    ):
        status, location = _status(f"{base}{path}")
        refused = status == 403 or (status in (301, 302, 303, 307) and location.startswith("/login"))
        assert refused, f"GET {path} without the token answered {status} {location}"
    # the kernel's websocket too: a plain GET of it is refused before any upgrade
    assert _status(f"{base}{kernel}/channels")[0] == 403


def test_the_browser_the_app_opens_is_sent_to_the_address_with_its_token(monkeypatch):
    from formation_lib.view import app as app_module

    opened, done = [], threading.Event()

    class Browser:
        def open(self, uri, new=0):
            opened.append(uri)
            done.set()

    monkeypatch.setattr(app_module.webbrowser, "get", lambda name=None: Browser())
    token = "0123456789abcdef" * 3
    voila = types.SimpleNamespace(
        browser="",
        identity_provider=types.SimpleNamespace(token=token),
        connection_url="http://localhost:8866/",
        webbrowser_open_new=2,
        log=None,
        opened=None,
    )
    app_module._app().launch_browser(voila)
    assert done.wait(10) and len(opened) == 1
    page = Path(urlsplit(opened[0]).path)
    try:
        assert token not in opened[0]  # what the browser's command line holds: a file, not the token
        assert page.stat().st_mode & 0o077 == 0, "another user can read the file with the token"
        assert f'url=http://localhost:8866/?token={token}"' in page.read_text(encoding="utf-8")
    finally:
        page.unlink()


_press, _source = served.press, served.source


def _wait_for_new_picture(page, before: str, what: str) -> str:
    """Wait until the trajectory image shows a new picture (a new source, loaded)."""
    from playwright.sync_api import TimeoutError as PlaywrightTimeout

    try:
        return served.wait_for_new_picture(page, before)
    except PlaywrightTimeout:
        pytest.fail(f"the plot image did not change after {what}")


def _readout(page, widget_class: str) -> str:
    return page.locator(f".{widget_class} .formation-readout input").input_value()


def _move_sliders_and_check(page) -> None:
    """One key press on the sigma and on the Phi_1 slider: one update each, a new picture and readout."""
    page.locator("img.formation-trajectory").wait_for(state="visible", timeout=RUN_TIMEOUT)
    for widget_class, key in (("formation-sigma", "ArrowRight"), ("formation-phi1", "ArrowLeft")):
        picture, value = _source(page), _readout(page, widget_class)
        _press(page, widget_class, key, 1)
        _wait_for_new_picture(page, picture, f"moving the slider {widget_class}")
        page.wait_for_function(
            "([cls, old]) => document.querySelector(`.${cls} .formation-readout input`).value !== old",
            arg=[widget_class, value],
            timeout=UPDATE_TIMEOUT,
        )
    assert "update" in page.locator(".formation-status").inner_text()


def _record_requests(page) -> list[str]:
    """Every URL the page asks for from now on, websockets included."""
    urls = []
    page.on("request", lambda request: urls.append(request.url))
    page.on("websocket", lambda socket: urls.append(socket.url))
    return urls


def _off_host(urls) -> list[str]:
    """The URLs that leave 127.0.0.1 (data: URLs leave nothing; a blob: URL is its origin's)."""
    out = []
    for url in urls:
        if url.startswith("data:"):
            continue
        if urlsplit(url.removeprefix("blob:")).hostname != "127.0.0.1":
            out.append(url)
    return out


LAYOUT = """
() => {
  const box = e => { const r = e.getBoundingClientRect(); return [r.left, r.top, r.right, r.bottom]; };
  const name = e => {
    const row = e.closest('.formation-control');
    const own = [...(row || e).classList]
      .filter(c => c.startsWith('formation-') && c !== 'formation-control');
    return own.join(' ') + ' ' + (e.tagName === 'INPUT' ? 'readout' : e.className.split(' ')[0]);
  };
  const pictures = [...document.querySelectorAll('img.formation-plots, img.formation-animation')].map(i => ({
    name: [...i.classList].filter(c => c.startsWith('formation-')).pop(),
    box: box(i), shown: i.clientWidth, drawn: i.naturalWidth,
  }));
  const selector = '.formation-control .widget-slider > .widget-label, .formation-control .noUi-target, '
    + '.formation-readout input, .formation-mode button, .formation-message, .formation-status';
  const parts = [...document.querySelectorAll(selector)].map(e => {
    const b = box(e);
    // covered: the element at its centre is neither it nor inside it (only where the window shows it)
    const inside = b[1] >= 0 && b[3] <= window.innerHeight;
    const top = inside ? document.elementFromPoint((b[0] + b[2]) / 2, (b[1] + b[3]) / 2) : null;
    return {
      name: name(e), box: b, cut: e.matches('label, button, input') && e.scrollWidth > e.clientWidth + 1,
      checked: inside, covered: inside && !(top && (top === e || e.contains(top) || top.contains(e)))
        && (top ? top.tagName + '.' + top.className : 'nothing'),
    };
  });
  return {pictures, parts, width: document.documentElement.clientWidth};
}
"""


def _overlap(a, b) -> bool:
    return min(a[2], b[2]) - max(a[0], b[0]) > 0.5 and min(a[3], b[3]) - max(a[1], b[1]) > 0.5


def _check_layout(page) -> None:
    """At the window's size: labels and readouts inside it, clear of the pictures and not cut;
    pictures never shown wider than drawn, nor narrower than LEGIBLE of it."""
    page.evaluate("() => document.querySelector('.formation-controls').scrollIntoView({block: 'center'})")
    # drawn: the pictures loaded, and every control laid out (a notebook draws a cell it
    # scrolled to a moment later)
    page.wait_for_function(
        "() => [...document.querySelectorAll('img.formation-plots, img.formation-animation')]"
        ".every(i => i.complete && i.naturalWidth > 0)"
        " && [...document.querySelectorAll('.formation-control .widget-slider > .widget-label')]"
        ".every(e => e.getBoundingClientRect().width > 0)",
        timeout=UPDATE_TIMEOUT,
    )
    seen = page.evaluate(LAYOUT)
    width = seen["width"]
    assert 0 < width <= VIEWPORT["width"]
    pictures = seen["pictures"]
    assert sorted(p["name"] for p in pictures) == [
        "formation-animation",
        "formation-errors",
        "formation-trajectory",
    ]
    for p in pictures:
        name, shown, drawn = p["name"], p["shown"], p["drawn"]
        assert shown <= drawn, f"{name} is shown {shown} px wide, enlarged from its {drawn} px"
        assert shown >= LEGIBLE * drawn, (
            f"{name} is shown {shown} px wide, under {LEGIBLE:.2f} of its {drawn} px"
        )
        assert p["box"][0] >= 0 and p["box"][2] <= width, f"{name} reaches outside the window"
    parts = seen["parts"]
    assert len(parts) >= 3 * 8 + 3 + 2  # label, track and readout of eight sliders, three modes, two lines
    for part in parts:
        name, box = part["name"], part["box"]
        assert box[0] >= 0 and box[2] <= width, f"{name} reaches outside the window: {box}"
        assert not part["cut"], f"the text of {name} is cut"
        assert not part["covered"], f"{name} is covered by {part['covered']}"
        for p in pictures:
            assert not _overlap(box, p["box"]), f"{name} overlaps the {p['name']} picture"
    assert sum(p["checked"] for p in parts) >= 6  # the covering was looked at where the window shows it


def _screenshot(page, path: Path, selector: str | None = None) -> np.ndarray:
    """A screenshot of the window, saved to ``path``; with ``selector``, cut to that element's box."""
    if selector is not None:
        page.locator(selector).scroll_into_view_if_needed()
    page.screenshot(path=str(path))
    pixels = np.asarray(Image.open(path).convert("RGB")).astype(int)
    if selector is None:
        return pixels
    box = page.locator(selector).bounding_box()
    x0, y0 = max(0, round(box["x"])), max(0, round(box["y"]))
    return pixels[y0 : round(box["y"] + box["height"]), x0 : round(box["x"] + box["width"])]


NO_ERROR_SHOWN = """
() => Array.from(document.querySelectorAll('.jp-OutputArea-output, .jp-RenderedText'))
      .filter(e => e.getAttribute('data-mime-type') === 'application/vnd.jupyter.stderr'
                   || /Traceback|Error:/.test(e.textContent))
      .map(e => e.textContent.slice(0, 300))
"""


def test_sliders_in_jupyterlab(lab, browser):
    page = browser.new_page(viewport=VIEWPORT)
    urls = _record_requests(page)
    try:
        served.open_in_jupyterlab(page, lab)
        assert page.evaluate(ERROR_OUTPUTS) == []
        # beside the file browser: one picture a row, each at its drawn size
        _check_layout(page)
        assert page.locator(".jp-RenderedImage").count() == 0  # the live widgets, not the still
        _move_sliders_and_check(page)
        page.wait_for_function(KERNEL_IDLE, timeout=RUN_TIMEOUT)
        assert page.evaluate(ERROR_OUTPUTS) == []
        assert page.evaluate(NO_ERROR_SHOWN) == []
        assert _off_host(urls) == []
    finally:
        page.close()


#: What the notebook shows and the app leaves out (cells tagged notebook-only).
NOTEBOOK_ONLY_TEXT = (
    "Learning goals",
    "Suggested slider experiments",
    "Exercise 5.1",
    "How long an update takes",
)


def test_app_in_voila_at_1024_by_768(voila, browser, tmp_path):
    page = browser.new_page(viewport=VIEWPORT)
    urls = _record_requests(page)
    try:
        page.goto(voila, timeout=RUN_TIMEOUT)
        page.locator("img.formation-trajectory").wait_for(state="visible", timeout=RUN_TIMEOUT)
        _check_layout(page)
        # the explorer and its how-to, none of the notebook's other material
        text = page.inner_text("body")
        assert "The explorer" in text and "driven from code" not in text
        assert [t for t in NOTEBOOK_ONLY_TEXT if t in text] == []
        assert page.locator("img.formation-trajectory").count() == 1
        assert page.locator(".jp-RenderedImage").count() == 0  # the live widgets, not the still
        # a page, not a blank: the window's pixels vary
        shown = _screenshot(page, tmp_path / "voila-1024x768.png")
        assert shown.shape == (VIEWPORT["height"], VIEWPORT["width"], 3)
        assert shown.std() > 20.0
        before = _screenshot(page, tmp_path / "voila-plots-before.png", "img.formation-trajectory")
        _move_sliders_and_check(page)
        # a typed value outside the slider's range: set to its end, and said
        picture = _source(page)
        box = page.locator(".formation-sigma .formation-readout input")
        box.fill("5")
        box.press("Enter")
        _wait_for_new_picture(page, picture, "typing sigma = 5")
        message = page.locator(".formation-message")
        message.wait_for(state="visible", timeout=UPDATE_TIMEOUT)
        assert "typed 5 m" in message.inner_text() and "0.01 to 0.3 m" in message.inner_text()
        assert _readout(page, "formation-sigma") == "0.3"
        _check_layout(page)  # the message line too
        after = _screenshot(page, tmp_path / "voila-plots-after.png", "img.formation-trajectory")
        assert before.shape == after.shape and before.shape[0] > 100
        changed = (np.abs(after - before).sum(axis=-1) > 30).mean()
        assert changed > 0.01, f"only {changed:.2%} of the plot's pixels changed"
        # the widgets' own icon font, loaded from the app's server: nothing from a CDN
        assert page.evaluate(
            "() => [...document.fonts].some(f => /font ?awesome/i.test(f.family) && f.status === 'loaded')"
        )
        assert _off_host(urls) == [], "requests left 127.0.0.1"
        assert page.evaluate(NO_ERROR_SHOWN) == []
    finally:
        page.close()


FOLD = VIEWPORT["height"]  # [CSS px] the lower edge of the window, the page scrolled to its top
#: A step of a slider changes at least this fraction of the trajectory's pixels.
VISIBLE = 0.003
#: One step of every slider, in the order a student tries them: (widget class, key).
SLIDER_STEPS = (
    ("formation-sigma", "ArrowRight"),
    ("formation-k_p", "ArrowRight"),
    ("formation-D1", "ArrowRight"),
    ("formation-phi1", "ArrowLeft"),
    ("formation-obstacles", "ArrowRight"),
    ("formation-obstacle_size", "ArrowLeft"),  # with an obstacle: in the empty world it is off
)
PLOT_SOURCES = "() => [...document.querySelectorAll('img.formation-plots')].map(i => i.src).join(' ')"


def _plot_box(page, name: str) -> dict:
    page.evaluate("() => window.scrollTo(0, 0)")
    return page.locator(f"img.formation-{name}").bounding_box()


def _trajectory_in_window(page, path: Path) -> np.ndarray:
    """The trajectory's pixels as the window shows them, the page at its top."""
    box = _plot_box(page, "trajectory")
    pixels = _screenshot(page, path)
    x0, y0 = round(box["x"]), round(box["y"])
    return pixels[y0 : y0 + round(box["height"]), x0 : x0 + round(box["width"])]


def test_voila_plots_above_the_fold_change_with_every_slider(voila, browser, tmp_path):
    """At 1024 x 768 the trajectory is in the window whole, beside the sliders, and the errors
    start in it; one step of any slider changes the trajectory's picture visibly."""
    page = browser.new_page(viewport=VIEWPORT)
    try:
        page.goto(voila, timeout=RUN_TIMEOUT)
        page.locator("img.formation-trajectory").wait_for(state="visible", timeout=RUN_TIMEOUT)
        page.wait_for_function(
            "() => [...document.querySelectorAll('img.formation-plots')]"
            ".every(i => i.complete && i.naturalWidth > 0)",
            timeout=UPDATE_TIMEOUT,
        )
        trajectory, errors = _plot_box(page, "trajectory"), _plot_box(page, "errors")
        page.screenshot(path=str(tmp_path / "voila-top.png"))
        assert trajectory["y"] >= 0 and trajectory["y"] + trajectory["height"] <= FOLD, trajectory
        assert errors["y"] < FOLD, f"the errors start at y = {errors['y']:.0f} px, below the fold"
        controls = page.locator(".formation-controls").bounding_box()
        assert controls["x"] + controls["width"] <= trajectory["x"]  # beside the sliders
        size = page.locator(".formation-obstacle_size .formation-readout input")
        assert size.is_disabled()  # no obstacle: its size would change nothing the plots show
        for k, (widget_class, key) in enumerate(SLIDER_STEPS):
            before = _trajectory_in_window(page, tmp_path / f"before-{k}.png")
            sources = page.evaluate(PLOT_SOURCES)
            _press(page, widget_class, key, 1)
            page.wait_for_function(
                f"old => ({PLOT_SOURCES})() !== old"
                " && [...document.querySelectorAll('img.formation-plots')].every(i => i.complete)",
                arg=sources,
                timeout=UPDATE_TIMEOUT,
                polling=100,
            )
            after = _trajectory_in_window(page, tmp_path / f"after-{k}.png")
            assert before.shape == after.shape and before.shape[0] > 300
            changed = (np.abs(after - before).sum(axis=-1) > 30).mean()
            assert changed > VISIBLE, f"{widget_class}: {changed:.2%} of the trajectory's pixels changed"
        assert not size.is_disabled()
    finally:
        page.close()


BOOK_COLUMN = 688  # [CSS px] the book's text column at a 1280 px window


def _png_data_url(width: int, height: int) -> str:
    import base64
    import io

    buffer = io.BytesIO()
    Image.new("RGB", (width, height), (40, 120, 200)).save(buffer, format="png")
    return "data:image/png;base64," + base64.b64encode(buffer.getvalue()).decode()


def test_a_book_figure_shown_shrunk_opens_at_full_size_on_a_click(browser):
    from formation_lib.course.book import SPHINX_CONFIG
    from formation_lib.view.zoom import SHRUNK_CLASS, VIEW_CLASS, ZOOM_SCRIPT

    assert (None, {"body": ZOOM_SCRIPT}) in SPHINX_CONFIG["html_js_files"]  # on every page of the book
    wide, small = _png_data_url(1308, 400), _png_data_url(300, 200)
    page = browser.new_page(viewport={"width": 1280, "height": 800})
    try:
        page.set_content(
            f"<html><body><div style='width:{BOOK_COLUMN}px'>"
            f"<div class='cell_output'><img id='wide' src='{wide}' style='max-width:100%'></div>"
            f"<div class='cell_output'><img id='small' src='{small}' style='max-width:100%'></div>"
            f"</div><script>{ZOOM_SCRIPT}</script></body></html>",
            wait_until="load",
        )
        page.wait_for_function(f"() => document.querySelector('#wide').classList.contains('{SHRUNK_CLASS}')")
        assert page.locator("#wide").bounding_box()["width"] <= BOOK_COLUMN
        assert not page.evaluate(
            f"() => document.querySelector('#small').classList.contains('{SHRUNK_CLASS}')"
        )
        page.locator("#small").click()
        assert page.locator(f".{VIEW_CLASS}").count() == 0  # shown at its size already: nothing to open
        page.locator("#wide").click()
        view = page.locator(f".{VIEW_CLASS} img")
        view.wait_for(state="visible")
        assert view.bounding_box()["width"] == pytest.approx(1308, abs=1)  # one image pixel a CSS pixel
        page.keyboard.press("Escape")
        assert page.locator(f".{VIEW_CLASS}").count() == 0
        page.locator("#wide").click()
        page.locator(f".{VIEW_CLASS}").click()  # a click on the view closes it too
        assert page.locator(f".{VIEW_CLASS}").count() == 0
    finally:
        page.close()
