"""Figure S of the benchmark: a slider's release to the new picture, in Chromium.

Notebook 05 is served at full length (the paper's 30 s run, as a reader opens it), once by
JupyterLab (every cell run) and once as the app (Voila, as ``make app`` serves it), with the
servers and page helpers of the browser tests (``tests/served.py``, ``tests/chromium.py``).
Headless Chromium, at 1024 x 768, presses an arrow key on the sigma slider's handle
``presses`` + 1 times to the right (0.05 m up in steps of 0.005 m: a new run every time),
waiting each time for the new pictures and the status line. The page itself times each
press: from the ``keydown`` (a key press on a slider is its release: the value is sent at
once) to the animation frame after a new picture has loaded and decoded, for each of the two
plots (the trajectory and the errors; the view from the leader shows the run's first sample,
which sigma does not change); the later of the two is the press's time. Nothing polls the
page meanwhile (a poll at every frame makes the page draw, and take a processor from the
kernel). The first press is reported on its own (in Voila it is the first update of the
app's kernel); the others give the median, minimum and maximum. The status line's in-kernel
time of the same updates (simulation and drawing), the processor time the browser and the
server with its kernel took from the key to the pictures (``cpu browser``, ``cpu server and
kernel``; with psutil) and the load average are recorded beside them.

``python benchmarks/browser.py [--presses N]`` prints the figure as JSON;
``benchmarks/run.py`` measures it as ``S``.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import statistics
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))
import chromium  # noqa: E402
import served  # noqa: E402

PRESSES = 20  # key presses timed in each page, after the first
GOAL = 0.150  # [s] median from a slider's release to the new picture
SLIDER = "formation-sigma"
KEY = "ArrowRight"
#: The pictures a step of sigma changes: the view from the leader shows the first sample, the
#: same for every sigma (the same bytes: the widget sends nothing).
PICTURES = ("trajectory", "errors")
SETTLE = 0.2  # [s] between a press's last message and the next press

#: Records the time of every key press and of every picture shown, in the page's clock.
INSTALL = """
() => {
  const bench = window.formationBench = {keys: [], shown: {}, waiting: null};
  document.addEventListener('keydown', () => bench.keys.push(performance.now()), true);
  for (const img of document.querySelectorAll('img.formation-plots')) {
    const name = [...img.classList].filter(c => c.startsWith('formation-')).pop().slice(10);
    const shown = bench.shown[name] = [];
    img.addEventListener('load', () => {
      img.decode().catch(() => {}).then(() => requestAnimationFrame(() => {
        shown.push(performance.now());
        if (bench.waiting) bench.waiting();
      }));
    });
  }
}
"""
COUNTS = (
    "() => Object.fromEntries(Object.entries(window.formationBench.shown).map(([k, v]) => [k, v.length]))"
)
#: Resolves once every picture has been shown once more than ``n`` counts: no polling, which
#: would make the page draw frames (and take the processor) while the kernel computes.
ALL_NEW = """
([n, timeout]) => new Promise((resolve, reject) => {
  const bench = window.formationBench;
  setTimeout(() => reject(new Error(`no new pictures within ${timeout} ms`)), timeout);
  const check = () => {
    if (Object.entries(n).every(([k, c]) => bench.shown[k].length > c)) {
      bench.waiting = null;
      resolve(true);
    }
  };
  bench.waiting = check;
  check();
})
"""
STATUS = "() => document.querySelector('.formation-status').innerText"
NEW_STATUS = f"old => ({STATUS})() !== old"
#: The status line's timing of an update, in the kernel.
IN_KERNEL = re.compile(r"update (\d+\.\d+) s = simulation (\d+\.\d+) s \+ drawing (\d+\.\d+) s")


def stats(samples) -> dict:
    """Median, min, max and count."""
    s = [float(x) for x in samples]
    return {"median": statistics.median(s), "min": min(s), "max": max(s), "n": len(s)}


def processor_times() -> dict:
    """Processor time [s] so far of this benchmark's children: the browser's processes and the
    server's with its kernel (empty without psutil)."""
    try:
        import psutil
    except ImportError:
        return {}
    out = {"browser": 0.0, "server and kernel": 0.0}
    for child in psutil.Process().children(recursive=True):
        try:
            name, times = " ".join(child.cmdline()[:3]), child.cpu_times()
        except psutil.Error:
            continue  # gone meanwhile
        if "chrom" in name:
            out["browser"] += times.user + times.system
        elif "jupyter" in name or "voila" in name or "ipykernel" in name:
            out["server and kernel"] += times.user + times.system
    return out


def _one_press(page, key: str) -> dict:
    counts, status = page.evaluate(COUNTS), page.evaluate(STATUS)
    before = processor_times()
    served.press(page, SLIDER, key, 1)
    page.evaluate(ALL_NEW, [counts, served.UPDATE_TIMEOUT])
    after = processor_times()
    page.wait_for_function(NEW_STATUS, arg=status, timeout=served.UPDATE_TIMEOUT, polling=50)
    times = page.evaluate(
        "n => { const b = window.formationBench, key = b.keys[b.keys.length - 1];"
        " return Object.fromEntries(Object.entries(n).map(([k, c]) => [k, (b.shown[k][c] - key) / 1000])); }",
        counts,
    )
    kernel = IN_KERNEL.search(page.evaluate(STATUS))
    total, simulate, draw = (float(x) for x in kernel.groups()) if kernel else (None, None, None)
    time.sleep(SETTLE)
    cpu = {f"cpu {k}": after[k] - before[k] for k in after}
    return {"shown": max(times.values()), **times, "kernel": total, "simulate": simulate, "draw": draw, **cpu}


def release_to_picture(page, presses: int) -> dict:
    """Time ``presses`` + 1 key presses on the sigma slider of the explorer shown in ``page``."""
    page.locator("img.formation-trajectory").wait_for(state="visible", timeout=served.RUN_TIMEOUT)
    page.evaluate("() => document.querySelector('.formation-controls').scrollIntoView({block: 'center'})")
    page.evaluate(INSTALL)
    runs = [_one_press(page, KEY) for _ in range(presses + 1)]
    first, rest = runs[0], runs[1:]
    out = {"first": first["shown"], "presses": len(rest)}
    for name in ("shown", *PICTURES, "kernel", "simulate", "draw", "cpu browser", "cpu server and kernel"):
        values = [r[name] for r in rest if r.get(name) is not None]
        if values:
            out[name] = stats(values)
    out["goal"] = GOAL
    out["met"] = out["shown"]["median"] <= GOAL
    return out


def in_jupyterlab(browser, presses: int) -> dict:
    with tempfile.TemporaryDirectory() as folder:
        folder = Path(folder)
        served.copy_notebook(folder)
        with served.jupyterlab(folder, short=False) as base:
            page = browser.new_page(viewport=served.VIEWPORT)
            try:
                served.open_in_jupyterlab(page, base)
                errors = page.evaluate(served.ERROR_OUTPUTS)
                if errors:
                    raise RuntimeError(f"notebook 05 failed in JupyterLab: {errors}")
                return release_to_picture(page, presses)
            finally:
                page.close()


def in_voila(browser, presses: int) -> dict:
    with tempfile.TemporaryDirectory() as folder:
        folder = Path(folder)
        served.copy_notebook(folder)
        with served.voila_app(folder, short=False) as (_, _, url):
            page = browser.new_page(viewport=served.VIEWPORT)
            try:
                page.goto(url, timeout=served.RUN_TIMEOUT)
                return release_to_picture(page, presses)
            finally:
                page.close()


def measure(presses: int = PRESSES) -> dict:
    """Figure S: ``{"jupyterlab": ..., "voila": ...}``, or ``{"skipped": why}`` without Chromium."""
    reason = chromium.missing()
    if reason:
        return {"skipped": reason}
    from playwright.sync_api import sync_playwright

    out = {
        "what": "sigma slider, key press to the new pictures shown, Chromium 1024 x 768, full-length run",
        "goal": GOAL,
        "load_average_before": list(os.getloadavg()),
    }
    with sync_playwright() as p:
        browser = chromium.launch(p)
        try:
            out["jupyterlab"] = in_jupyterlab(browser, presses)
            out["voila"] = in_voila(browser, presses)
        finally:
            browser.close()
    out["load_average_after"] = list(os.getloadavg())
    return out


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--presses", type=int, default=PRESSES, help="key presses timed in each page")
    args = p.parse_args(argv)
    print(json.dumps(measure(args.presses), indent=1))


if __name__ == "__main__":
    main()


def _ms(s: dict) -> str:
    return f"{1e3 * s['median']:.0f} ms ({1e3 * s['min']:.0f}-{1e3 * s['max']:.0f})"


WHERE = {"jupyterlab": "JupyterLab", "voila": "Voila (the app)"}


def rows(figure: dict) -> list[str]:
    """Figure S as rows of the benchmark's table (``| figure | what | measured | goal | |``)."""
    if "skipped" in figure:
        return [f"| S | slider release to the new picture, in Chromium | skipped: {figure['skipped']} | | |"]
    out = []
    for key, where in WHERE.items():
        f = figure[key]
        kernel = f"; in the kernel {_ms(f['kernel'])}" if "kernel" in f else ""
        out.append(
            f"| S | slider release to the new picture, Chromium, {where}, {f['presses']} presses | "
            f"{_ms(f['shown'])}; first press {1e3 * f['first']:.0f} ms{kernel} | "
            f"≤ {1e3 * GOAL:.0f} ms | {'met' if f['met'] else '**missed**'} |"
        )
    return out


def markdown(res: dict) -> str:
    """The sliders' figures of a benchmark run (``results.json``): the table that
    ``benchmarks/README.md`` includes."""
    figure, p5 = res.get("S", {"skipped": "not measured"}), res["P5"]
    lines = [
        "| where | release to the new picture: median (min-max) | first press | "
        "in the kernel: update, and its parts (medians: they need not add up) | goal | |",
        "| --- | --- | --- | --- | --- | --- |",
    ]
    if "skipped" in figure:
        lines.append(f"| Chromium | skipped: {figure['skipped']} | | | | |")
    else:
        for key, where in WHERE.items():
            f = figure[key]
            first = f"{1e3 * f['first']:.0f} ms"
            lines.append(
                f"| Chromium, {where}, {f['presses']} presses | {_ms(f['shown'])} | {first} | "
                f"{_ms(f['kernel'])}: simulation {_ms(f['simulate'])}, drawing {_ms(f['draw'])} | "
                f"≤ {1e3 * GOAL:.0f} ms | {'met' if f['met'] else '**missed**'} |"
            )
    parts = f": simulation {_ms(p5['simulate'])}, drawing {_ms(p5['draw'])}" if "simulate" in p5 else ""
    lines.append(
        f"| in process (P5), {p5['round_trip']['n']} updates, no browser | | | "
        f"{_ms(p5['round_trip'])}{parts} | ≤ {1e3 * GOAL:.0f} ms | "
        f"{'met' if p5['round_trip']['median'] <= GOAL else '**missed**'} |"
    )
    if "skipped" not in figure:
        before, after = figure["load_average_before"][0], figure["load_average_after"][0]
        lines += ["", f"Load average (1 min) {before:.1f} before and {after:.1f} after the browser figure."]
        cpu = [
            f"{where}: the browser {_ms(figure[key]['cpu browser'])}, the server and its kernel "
            f"{_ms(figure[key]['cpu server and kernel'])}"
            for key, where in WHERE.items()
            if "cpu browser" in figure[key]
        ]
        if cpu:
            lines += ["", f"Processor time from the key to the pictures, a press: {'; '.join(cpu)}."]
    return "\n".join(lines) + "\n"
