"""Command line: ``python -m formation_lib figures|simulate|show``.

A user's mistake (a bad argument, an unknown mode, an unwritable path, an unreadable or
damaged log) is answered with one line on standard error and exit status 2; no traceback.
Every line printed, success or error, has its control characters escaped
(:func:`formation_lib._validate.printable`): a path or a log's text holding an escape code or
a newline cannot reach the terminal raw.
"""

from __future__ import annotations

import argparse
import sys
import warnings
from pathlib import Path

import numpy as np

from . import scenarios
from ._validate import printable as clean
from .parameters import MODES, ControllerParams

PROG = "formation-lab"


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line instead of usage + message
        raise SystemExit(_fail(message))


def _say(line) -> None:
    """Print ``line`` to standard output, its control characters escaped (:func:`clean`)."""
    print(clean(line), flush=True)


def _fail(message: str) -> int:
    print(f"{PROG}: error: {clean(message)}", file=sys.stderr)
    return 2


def _parser() -> argparse.ArgumentParser:
    p = _Parser(prog=PROG, description="Cooperative on-line object detection in a multi-robot formation.")
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)
    f = sub.add_parser("figures", help="simulate the paper's scenarios and draw Figs. 7-12")
    f.add_argument(
        "--style",
        default="screen",
        help="figure style: screen or paper, one IEEE column or both (default: screen)",
    )
    f.add_argument("--out", help="folder for the figures (default: figures; figures/paper for --style paper)")
    f.add_argument("--data", default="data", help="folder for the logs (default: data)")
    s = sub.add_parser("simulate", help="simulate one scenario and write its log")
    s.add_argument("--mode", required=True, help=f"detection mode: {', '.join(MODES)}")
    s.add_argument("--out", required=True, help="log file, FILE.csv (one file: a header line, then the CSV)")
    s.add_argument("--duration", type=float, help="simulated time [s] (default: the paper scenario's)")
    s.add_argument("--sigma", type=float, help="sigma of eq. (16) [m]")
    s.add_argument("--kp", type=float, help="K_p of eq. (17) [1/s]")
    s.add_argument("--seed", type=int, default=0, help="seed recorded with the run")
    w = sub.add_parser("show", help="check a log and print what it holds")
    w.add_argument("log", help="log file, FILE.csv")
    return p


def _show(args) -> int:
    from .logs import load_log

    log = load_log(args.log)
    sc, meta = log.scenario, log.meta
    _say(
        f"{args.log}: {sc.mode} mode, {sc.duration:g} s at dt = {sc.dt:g} s, {sc.n_robots} robots, "
        f"seed {sc.seed}, {meta['rows']} rows, library {meta['library_version']}"
    )
    for key, value in sorted(meta["summary"].items()):
        _say(f"  {key}: {value}")
    return 0


def _simulate(args) -> int:
    from .logs import write_log
    from .simulation import simulate
    from .view.figures import summary

    changes = {"seed": args.seed}
    if args.duration is not None:
        changes["duration"] = args.duration
    if args.sigma is not None or args.kp is not None:
        base = ControllerParams()
        changes["controller"] = ControllerParams(
            sigma=base.sigma if args.sigma is None else args.sigma,
            k_p=base.k_p if args.kp is None else args.kp,
        )
    out = Path(args.out)
    scenario = scenarios.paper(args.mode, **changes)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        result = simulate(scenario)
    for w in caught:
        print(f"{PROG}: warning: {clean(w.message)}", file=sys.stderr)
    finite = np.isfinite(result.pose).all(axis=(1, 2))
    if not finite.all():
        k = int(np.argmin(finite))
        raise ValueError(
            f"the run diverged: non-finite poses from t = {result.t[k]:.2f} s (check sigma, kp and the"
            " duration); no log written"
        )
    write_log(result.to_dataframe(), scenario, out, summary(result))
    ss = ", ".join(f"{e * 1000:.2f}" for e in result.steady_state_error())
    _say(f"wrote {out} ({len(result.t)} samples); steady-state error per robot [mm]: {ss}")
    return 0


def _figures(args) -> int:
    from .view.figures import make_paper_figures
    from .view.styles import style_folder

    out = args.out if args.out is not None else style_folder(args.style)
    written = make_paper_figures(out, args.data, progress=_say, style=args.style)
    _say(f"wrote {len(written)} files to {out}/ and {args.data}/")
    return 0


def main(argv=None) -> int:
    """Entry point; returns the exit status."""
    try:
        args = _parser().parse_args(argv)
    except SystemExit as exc:
        return int(exc.code or 0)
    try:
        return {"simulate": _simulate, "figures": _figures, "show": _show}[args.command](args)
    except ValueError as exc:
        return _fail(str(exc))
    except OSError as exc:
        where = repr(str(exc.filename)) if exc.filename else ""
        return _fail(f"{where}: {exc.strerror or exc}".lstrip(": "))
    except KeyboardInterrupt:
        return _fail("interrupted")
