"""The system Chromium for the browser tests (tests/test_browser.py, tests/test_book.py)
and the browser benchmark (benchmarks/browser.py).

Playwright drives Debian's ``chromium`` package (``playwright install`` is not needed), at
``/usr/bin/chromium`` or where ``CHROMIUM`` names it. Without it a test is skipped, saying
why; with ``CI=true`` it must run, and fails instead.
"""

import os
from pathlib import Path

import pytest

CHROMIUM = os.environ.get("CHROMIUM", "/usr/bin/chromium")
CHROMIUM_ARGS = [
    "--no-sandbox",
    "--disable-gpu",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
]


def missing() -> str | None:
    """Why Chromium cannot be driven here (no browser, no playwright), or None."""
    if not (Path(CHROMIUM).is_file() and os.access(CHROMIUM, os.X_OK)):
        return f"no Chromium at {CHROMIUM} (install Debian's package: apt-get install chromium)"
    try:
        import playwright.sync_api  # noqa: F401
    except ImportError:
        return "the playwright package is not installed"
    return None


def launch(playwright):
    """Headless Chromium through a started ``sync_playwright()``."""
    return playwright.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS, headless=True)


def unavailable(reason: str):
    """Skip the test, or fail it under ``CI=true``, where the browser tests must run."""
    if os.environ.get("CI") == "true":
        pytest.fail(f"the browser test must run under CI=true: {reason}")
    pytest.skip(reason)


def headless_chromium():
    """Yield a headless Chromium browser (a generator for a pytest fixture), closed after."""
    reason = missing()
    if reason:
        unavailable(reason)
    from playwright.sync_api import sync_playwright

    with sync_playwright() as p:
        chromium = launch(p)
        try:
            yield chromium
        finally:
            chromium.close()
