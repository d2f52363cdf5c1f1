"""The book's swap (formation_lib.course.publish): a kill at any step leaves a whole book at OUT.

A kill is simulated before each step in turn: every call of ``os.rename``, ``os.replace``,
``os.symlink``, ``os.unlink`` and ``shutil.rmtree`` (and of each ``os.unlink`` inside it,
so a removal cut in the middle too) and of the one-step exchange raises an exception that
nothing catches, from the first call on, until a swap runs to its end. After each kill
``OUT`` must hold the previous book or the new one, whole, file for file; the next build's
:func:`remove_stale` must leave beside ``OUT`` nothing but the tree it links to, and a
further swap must publish its book. This for a swap over a link (every build after the first),
and for the migration of a real folder from a build older than the link, with the one-step
exchange of Linux and without it (where a kill between its two renames leaves no ``OUT``,
which ``remove_stale`` puts back).
"""

import contextlib
import json
import os
import secrets
import shutil
import subprocess
from pathlib import Path
from unittest import mock

import pytest

from formation_lib.course import publish
from formation_lib.course.book import MARKER

NAME = "book"
#: The fewest kill points a swap must have been cut at: rename, link, replace, removal.
MIN_KILL_POINTS = 4


class Killed(BaseException):
    """A kill: nothing in the code under test catches it."""


def _dead_pid() -> int:
    """The id of a process that has ended (the builder that was killed)."""
    proc = subprocess.Popen(["true"])
    proc.wait()
    return proc.pid


def _write_book(folder: Path, text: str) -> None:
    (folder / "html" / "_static").mkdir(parents=True)
    (folder / MARKER).write_text("built\n")
    (folder / "html" / "index.html").write_text(f"<p>{text}</p>\n")
    for i in range(20):  # enough files that a removal can be cut in the middle
        (folder / "html" / "_static" / f"{i}.js").write_text(f"// {text} {i}\n")


def _tree(folder: Path) -> dict[str, str]:
    return {str(p.relative_to(folder)): p.read_text() for p in sorted(folder.rglob("*")) if p.is_file()}


def _staged(parent: Path, text: str, pid: int) -> Path:
    stage = parent / f".{NAME}.{pid}.{secrets.token_hex(4)}.tmp"
    _write_book(stage, text)
    return stage


def _beside(parent: Path) -> list[str]:
    return sorted(p.name for p in parent.iterdir())


def _book_only(out: Path) -> list[str]:
    """What may lie in the parent of ``out``: ``out`` and the tree it links to, if a link."""
    return sorted([out.name, *filter(None, [publish.target(out)])])


STEPS = [(os, "rename"), (os, "replace"), (os, "symlink"), (os, "unlink"), (shutil, "rmtree")]


@contextlib.contextmanager
def _killed_before(k: int):
    """Every step from the ``k``-th on (0-based) raises Killed instead of running."""
    calls = []

    def cut(name, real):
        def step(*args, **kwargs):
            calls.append(name)
            if len(calls) > k:
                raise Killed(name)
            return real(*args, **kwargs)

        return step

    with contextlib.ExitStack() as stack:
        for module, name in [*STEPS, (publish, "_exchange")]:
            stack.enter_context(mock.patch.object(module, name, cut(name, getattr(module, name))))
        yield calls


def _old_book(parent: Path, how: str) -> None:
    """The previous book at parent/NAME: published as a link, or a real folder of an older build."""
    if how == "link":
        publish.publish(_staged(parent, "v1", _dead_pid()), parent / NAME)
        assert (parent / NAME).is_symlink()
    else:
        _write_book(parent / NAME, "v1")


@pytest.mark.parametrize("how", ["link", "folder", "folder without exchange"])
def test_a_kill_at_any_step_of_the_swap_leaves_a_whole_book(tmp_path, how, monkeypatch):
    if how == "folder without exchange":
        monkeypatch.setattr(publish, "_exchange", lambda a, b: False)
    reference = tmp_path / "reference"
    books = {}
    for text in ("v1", "v2", "v3"):
        _write_book(reference / text, text)
        books[text] = _tree(reference / text)
    seen, missing, k = set(), 0, 0
    while True:
        parent = tmp_path / f"kill{k}"
        parent.mkdir()
        _old_book(parent, how)
        out = parent / NAME
        stage = _staged(parent, "v2", _dead_pid())
        with _killed_before(k) as calls:
            try:
                publish.publish(stage, out)
                finished = True
            except Killed:
                finished = False
        if out.exists():
            now = _tree(out)
            assert now in (books["v1"], books["v2"]), f"killed before step {k} ({calls}): a broken book"
            seen.add("v1" if now == books["v1"] else "v2")
        else:  # only where the folder is migrated in two renames, between them
            assert how == "folder without exchange", f"killed before step {k} ({calls}): no book at all"
            missing += 1
        publish.remove_stale(parent, NAME)  # the next build
        assert _tree(out) in (books["v1"], books["v2"]), f"after the kill before step {k}"
        assert _beside(parent) == _book_only(out), f"left beside after the kill before step {k}"
        publish.publish(_staged(parent, "v3", os.getpid()), out)  # and its swap
        assert _tree(out) == books["v3"]
        assert out.is_symlink() and _beside(parent) == _book_only(out)
        if finished:
            break
        k += 1
    assert k >= MIN_KILL_POINTS, f"the swap was cut at only {k} points"
    assert seen == {"v1", "v2"}
    assert missing <= (1 if how == "folder without exchange" else 0)


def test_the_swap_is_one_replace_of_a_link_beside_it(tmp_path):
    out = tmp_path / NAME
    publish.publish(_staged(tmp_path, "v1", os.getpid()), out)
    first = publish.target(out)
    assert out.is_symlink() and os.readlink(out) == first and "/" not in first
    with mock.patch.object(os, "replace", wraps=os.replace) as replace:
        publish.publish(_staged(tmp_path, "v2", os.getpid()), out)
    assert [call.args[1] for call in replace.call_args_list] == [out]
    assert _beside(tmp_path) == sorted([NAME, publish.target(out)]) and publish.target(out) != first
    moved = tmp_path.parent / f"{tmp_path.name}-moved"
    tmp_path.rename(moved)  # a relative link: the folder that holds both can move
    assert (moved / NAME / "html" / "index.html").read_text() == "<p>v2</p>\n"


def test_a_build_still_running_keeps_what_it_made(tmp_path):
    out = tmp_path / NAME
    publish.publish(_staged(tmp_path, "v1", _dead_pid()), out)
    running = _staged(tmp_path, "v2", os.getppid())  # a live process: a build under way
    dead = _staged(tmp_path, "v3", _dead_pid())
    publish.remove_stale(tmp_path, NAME)
    assert running.is_dir() and not dead.exists()
    assert _tree(out)["html/index.html"] == "<p>v1</p>\n"


def test_only_a_book_made_here_is_replaced(tmp_path):
    notebooks = tmp_path / "notebooks"
    notebooks.mkdir()
    (notebooks / "01.ipynb").write_text("{}")
    book = tmp_path / "old"
    _write_book(book, "v1")
    cases = {
        "missing": None,
        "an empty folder": lambda p: p.mkdir(),
        "a book of an older build": lambda p: _write_book(p, "v1"),
        "a link made by publish": lambda p: publish.publish(_staged(p.parent, "v1", os.getpid()), p),
        "a link made by publish, its tree gone": lambda p: p.symlink_to(f".{p.name}.1.ab.tree"),
        "a folder of other files": lambda p: shutil.copytree(notebooks, p),
        "a file": lambda p: p.write_text("x"),
        "a link to the notebooks": lambda p: p.symlink_to(notebooks),
        "a link to another book": lambda p: p.symlink_to(book),
        "a link named like a tree, elsewhere": lambda p: p.symlink_to(f"../.{p.name}.1.ab.tree"),
        "a link to a sibling that is not a tree": lambda p: p.symlink_to(f".{p.name}.1.ab.tmp"),
    }
    ok = {}
    for i, (case, make) in enumerate(cases.items()):
        out = tmp_path / f"case{i}" / NAME
        out.parent.mkdir()
        if make:
            make(out)
        ok[case] = publish.replaceable(out, MARKER)
    assert [c for c, yes in ok.items() if yes] == list(cases)[:5]


def test_a_swap_that_the_system_refuses_is_one_line(tmp_path, monkeypatch, capsys):
    from formation_lib.course import book

    def refuse(*args, **kwargs):
        raise PermissionError(13, "Permission denied")

    monkeypatch.setattr(book, "_build", lambda stage, folder, names, short, student=False: 0.0)
    monkeypatch.setattr(publish.os, "symlink", refuse)
    folder = tmp_path / "notebooks"
    folder.mkdir()
    for page in book.PAGES:
        (folder / page).write_text("# page\n")
    empty = {"nbformat": 4, "nbformat_minor": 5, "metadata": {}, "cells": []}
    (folder / "01.ipynb").write_text(json.dumps(empty))
    out = tmp_path / NAME
    _write_book(out, "v1")
    assert book.main(["--notebooks", str(folder), "--out", str(out)]) == 1
    assert capsys.readouterr().err == f"book: error: cannot put the book at {out}: Permission denied\n"
    assert _tree(out)["html/index.html"] == "<p>v1</p>\n"
