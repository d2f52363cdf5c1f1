"""Whether an output folder stands apart from an input folder, so that writing cannot reach it.

:func:`overlap` compares folders by device and inode, every link resolved, so that another
spelling, a symbolic link or a bind mount of the same folder is recognised too; a folder
that does not exist yet is placed by the nearest folder above it that does.
"""

from __future__ import annotations

import os
from pathlib import Path


def _identity(path: Path):
    try:
        st = os.stat(path)
    except (OSError, ValueError):
        return None
    return st.st_dev, st.st_ino


def _real(path: Path) -> Path:
    try:
        return Path(path).resolve()
    except (OSError, RuntimeError) as exc:  # a loop of links
        raise ValueError(f"cannot resolve {str(path)!r} ({' '.join(str(exc).split())})") from None


def _chain(path: Path) -> list:
    """The identities of ``path`` (links followed) and of every folder above it that exists."""
    real = _real(path)
    found = (_identity(p) for p in (real, *real.parents))
    return [i for i in found if i is not None]


def overlap(source, target, names) -> str | None:
    """Why writing the files ``names`` into the folder ``target`` could change the folder
    ``source`` or its files ``names``, in a few words; None if it cannot.

    It could when ``target`` is ``source``, lies inside it or holds it, or when one of the
    files ``target/name`` is one of the files of ``source`` (a link to it, a second name)."""
    source, target = Path(source), Path(target)
    here, there = _identity(_real(source)), _identity(_real(target))
    if here == there:
        return "out is the notebooks folder"
    if here in _chain(target):
        return "out is inside the notebooks folder"
    if there is not None and there in _chain(source):
        return "out holds the notebooks folder"
    given = {_identity(source / name): name for name in names}
    given.pop(None, None)
    for name in names:
        other = given.get(_identity(target / name))
        if other is not None:
            return f"out's {name} is the notebook {other} itself"
    return None
