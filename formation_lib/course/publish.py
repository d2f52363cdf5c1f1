"""A built folder put at ``OUT`` in one atomic step: ``OUT`` is a symlink to a tree beside it.

A build writes into a hidden stage beside ``OUT``, ``.NAME.<pid>.<hex>.tmp`` (:func:`stage`).
:func:`publish` then

1. renames the stage to its final name, ``.NAME.<pid>.<hex>.tree``;
2. makes a symlink ``.NAME.<pid>.<hex>.link.tmp`` to that name (relative, so the folder that
   holds both can move);
3. puts the link at ``OUT`` with ``os.replace``, one ``rename(2)``: atomic;
4. removes the tree ``OUT`` linked to before.

A kill at any point leaves at ``OUT`` the previous book or the new one, never none. What it
leaves beside them (a stage, a link, a tree ``OUT`` does not link to) :func:`remove_stale`
removes at the next build, never what a build still running made.

An ``OUT`` that is a real folder (a book built before the symlink) is migrated once: where
Linux has ``renameat2(RENAME_EXCHANGE)`` it trades places with the link in one step, and the
old folder is then removed; elsewhere (or on a file system without it) it is renamed aside as
``.NAME.<pid>.<hex>.old.tmp`` and the link put in its place, two steps; a kill between them
leaves no ``OUT`` until the next build, whose :func:`remove_stale` first puts the folder back.
"""

from __future__ import annotations

import ctypes
import errno
import glob
import os
import secrets
import shutil
import sys
from pathlib import Path

KINDS = ("tmp", "link.tmp", "old.tmp", "tree")
AT_FDCWD = -100
RENAME_EXCHANGE = 2


def stage(out: Path) -> Path:
    """A new stage beside ``out`` for this process (not yet made)."""
    return out.parent / f".{out.name}.{os.getpid()}.{secrets.token_hex(4)}.tmp"


def _parts(name: str, out_name: str) -> tuple[int, str] | None:
    """``(pid, kind)`` of a sibling named ``.OUT.<pid>.<hex>.<kind>``, or None."""
    prefix = f".{out_name}."
    if not name.startswith(prefix):
        return None
    pid, _, rest = name[len(prefix) :].partition(".")
    tag, _, kind = rest.partition(".")
    if not (pid.isdigit() and tag and kind in KINDS):
        return None
    return int(pid), kind


def target(out: Path) -> str | None:
    """The name of the tree ``out`` links to, if ``out`` is a link made by :func:`publish`."""
    if not out.is_symlink():
        return None
    name = os.readlink(out)
    parts = _parts(name, out.name)
    return name if "/" not in name and parts is not None and parts[1] == "tree" else None


def replaceable(out: Path, marker: str) -> bool:
    """Whether ``out`` may be replaced: missing, empty, or a book (holding ``marker``) made here."""
    if out.is_symlink():
        name = target(out)
        tree = out.parent / name if name else None
        return tree is not None and (not tree.exists() or (tree / marker).is_file())
    if not out.exists():
        return True
    if not out.is_dir():
        return False
    return (out / marker).is_file() or not any(out.iterdir())


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def _remove(path: Path) -> None:
    if path.is_symlink() or not path.is_dir():
        path.unlink(missing_ok=True)
    else:
        shutil.rmtree(path, ignore_errors=True)


def remove_stale(parent: Path, name: str) -> None:
    """Remove what killed builds of ``parent/name`` left; first put back a book one set aside."""
    out = parent / name
    dead = []
    for p in sorted(parent.glob(f".{glob.escape(name)}.*")):
        parts = _parts(p.name, name)
        if parts is not None and parts[0] != os.getpid() and not _alive(parts[0]):
            dead.append((p, parts[1]))
    if not out.exists() and not out.is_symlink():  # a migration killed between its two steps
        aside = [p for p, kind in dead if kind == "old.tmp"]
        if aside:
            os.rename(aside[-1], out)
    current = target(out)
    for p, _kind in dead:
        if p.name != current and (p.exists() or p.is_symlink()):
            _remove(p)


def _exchange(a: Path, b: Path) -> bool:
    """Trade the names ``a`` and ``b`` in one step; False where the system cannot."""
    if not sys.platform.startswith("linux"):
        return False
    try:
        renameat2 = ctypes.CDLL(None, use_errno=True).renameat2
    except (OSError, AttributeError):
        return False
    renameat2.argtypes = [ctypes.c_int, ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p, ctypes.c_uint]
    if renameat2(AT_FDCWD, os.fsencode(a), AT_FDCWD, os.fsencode(b), RENAME_EXCHANGE) == 0:
        return True
    err = ctypes.get_errno()
    if err in (errno.ENOSYS, errno.EINVAL, errno.ENOTSUP):
        return False
    raise OSError(err, os.strerror(err), str(b))


def publish(staged: Path, out: Path) -> None:
    """Put the finished ``staged`` folder at ``out`` in one atomic step; remove the previous book."""
    base = staged.name[: -len(".tmp")]
    tree, link = staged.with_name(f"{base}.tree"), staged.with_name(f"{base}.link.tmp")
    os.rename(staged, tree)
    os.symlink(tree.name, link, target_is_directory=True)
    previous = target(out)
    if out.is_symlink() or not out.exists():
        os.replace(link, out)
        old = out.parent / previous if previous else None
    elif _exchange(link, out):  # a real folder from an older build: out is now the link
        old = link
    else:
        old = staged.with_name(f"{base}.old.tmp")
        os.rename(out, old)
        os.replace(link, out)
    if old is not None:
        _remove(old)
