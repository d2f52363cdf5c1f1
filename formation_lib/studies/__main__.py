"""``python -m formation_lib.studies figures --out figures --data data``: every study's output.

``--style paper`` draws the figures one IEEE column wide (a tall one both) into
``figures/paper`` (see :mod:`formation_lib.view.styles`). The sweeps' progress bars are drawn
when standard error is a terminal, and left out of a log written to a file or a pipe.
"""

from __future__ import annotations

import argparse
import sys

from .._validate import printable

PROG = "python -m formation_lib.studies"


def _say(line) -> None:
    """Print ``line``, its control characters escaped (a path cannot reach the terminal raw)."""
    print(printable(line), flush=True)


def _fail(message, prog: str = PROG) -> int:
    print(f"{printable(prog)}: error: {printable(message)}", file=sys.stderr)
    return 2


def _terminal(stream) -> bool:
    """Whether ``stream`` is a terminal: progress bars go there alone, so that a log written
    to a file or a pipe (``make figures > log``, a CI job) holds the stage lines and no bars."""
    isatty = getattr(stream, "isatty", None)
    return bool(isatty and isatty())


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line instead of usage + message
        raise SystemExit(_fail(message, self.prog))


def main(argv=None) -> int:
    """Entry point; returns the exit status (2 and one line on standard error for a mistake)."""
    parser = _Parser(prog=PROG, description="The studies beyond the paper.")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    f = sub.add_parser("figures", help="run every study and write its figures and tables")
    f.add_argument(
        "--style",
        default="screen",
        help="figure style: screen or paper, one IEEE column or both (default: screen)",
    )
    f.add_argument(
        "--out",
        default=None,
        help="folder for the figures (default: figures; figures/paper for --style paper)",
    )
    f.add_argument("--data", default="data", help="folder for the tables (default: data)")
    f.add_argument("--short", action="store_true", help="tiny sizes (as FORMATION_LAB_SHORT=1)")
    f.add_argument("--workers", type=int, default=None, help="local worker processes (default: one per core)")
    f.add_argument("--only", default=None, help="one study alone: validity or irsim (default: every study)")
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:
        return int(exc.code or 0)

    from concurrent.futures import ProcessPoolExecutor

    from ..view.styles import style_folder
    from .figures import StudySizes, make_study_figures

    if args.workers is not None and args.workers < 1:
        return _fail(f"--workers must be >= 1, got {args.workers}")
    try:
        out = args.out if args.out is not None else style_folder(args.style)
    except ValueError as exc:
        return _fail(f"--{exc}")
    sizes = StudySizes.short() if args.short else None
    try:
        executor = None if args.workers is None else ProcessPoolExecutor(args.workers)
        try:
            written = make_study_figures(
                out,
                args.data,
                sizes,
                executor,
                progress=_say,
                bars=_terminal(sys.stderr),
                style=args.style,
                only=args.only,
            )
        finally:
            if executor is not None:
                executor.shutdown()
    except (ValueError, OSError) as exc:
        return _fail(exc)
    _say(f"wrote {len(written)} files to {out}/ and {args.data}/")
    return 0


if __name__ == "__main__":
    sys.exit(main())
