"""The tables the studies write, copied into the README between include markers.

A study writes its figures once, as a Markdown table in ``data/*.md`` (``make figures``). The
book's pages include those files with MyST's ``{include}`` directive; GitHub cannot include a
file in a README, so the README marks where a table goes and this module copies it there::

    <!-- include: data/claims.md -->

    | mode | figures | robot 1 [mm] | ...

    <!-- end include -->

``python -m formation_lib.course.includes [FILE ...]`` (the last step of ``make figures``;
``FILE`` defaults to ``README.md``) rewrites the text between each pair of markers from the
named file as it is now, and writes the result atomically (a temporary file renamed over the
old one), only when something changed. A marker without its end, a path outside the
repository or a missing file prints one line and exits with status 1; nothing is written.
"""

from __future__ import annotations

import argparse
import re
import sys
from pathlib import Path

from formation_lib._validate import printable
from formation_lib.files import atomic_write

ROOT = Path(__file__).resolve().parents[2]
PROG = "includes"
OPEN = re.compile(r"^<!-- include: (?P<path>[^\s]+) -->[ \t]*$", re.M)
END = "<!-- end include -->"
BLOCK = re.compile(
    r"^<!-- include: (?P<path>[^\s]+) -->[ \t]*\n(?P<body>.*?)^<!-- end include -->[ \t]*$", re.M | re.S
)


class IncludeError(Exception):
    """A README whose include markers cannot be filled; its message is the one line printed."""


def blocks(text: str) -> list[tuple[str, str]]:
    """The include blocks of ``text``: (path as written, content between the markers, stripped)."""
    if len(OPEN.findall(text)) != len(BLOCK.findall(text)) or text.count(END) != len(BLOCK.findall(text)):
        raise IncludeError(f"every '<!-- include: PATH -->' needs its own '{END}' after it")
    return [(m["path"], m["body"].strip()) for m in BLOCK.finditer(text)]


def source(path: str, root: Path = ROOT) -> Path:
    """The file an include marker names, relative to ``root``; refused outside it or missing."""
    target = (root / path).resolve()
    if Path(path).is_absolute() or not target.is_relative_to(root.resolve()):
        raise IncludeError(f"{path}: an include names a file inside the repository, by a relative path")
    if not target.is_file():
        raise IncludeError(f"{path}: no such file (make figures writes the tables of data/)")
    return target


def rewrite(text: str, root: Path = ROOT) -> str:
    """``text`` with each include block filled with the current content of its file."""
    blocks(text)  # the markers pair up

    def fill(m: re.Match) -> str:
        content = source(m["path"], root).read_text(encoding="utf-8").strip()
        return f"<!-- include: {m['path']} -->\n\n{content}\n\n{END}"

    return BLOCK.sub(fill, text)


def update(path: Path, root: Path = ROOT) -> bool:
    """Rewrite the include blocks of the file ``path`` in place; whether it changed."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise IncludeError(f"{path}: {exc.strerror or exc}") from None
    try:
        new = rewrite(text, root)
    except IncludeError as exc:
        raise IncludeError(f"{path}: {exc}") from None
    if new == text:
        return False
    atomic_write(path, new.encode("utf-8"))
    return True


def main(argv=None) -> int:
    prog = "python -m formation_lib.course.includes"
    p = argparse.ArgumentParser(prog=prog, description=__doc__.splitlines()[0])
    p.add_argument("files", nargs="*", default=[str(ROOT / "README.md")], help="files with include markers")
    args = p.parse_args(argv)
    try:
        for name in args.files:
            changed = update(Path(name))
            done = "rewritten from its tables" if changed else "already holds its tables"
            print(printable(f"{PROG}: {name} {done}"))
    except (IncludeError, ValueError) as exc:
        print(printable(f"{PROG}: error: {exc}"), file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
