"""Every file the project writes, written whole or not at all; every file it reads, read safely.

:func:`atomic_write` puts the bytes in a temporary file in the target's folder, flushes it to
disk, gives it the mode the target should have (an existing file's mode, or what the umask
allows a new one), renames it over the target in one step and flushes the folder, so that at
every instant the target is either the old file or the new one. The rename replaces a
symbolic link itself rather than writing through it. A temporary file that a killed writer
left behind (its process is gone) is removed by the next write to the same folder.

:func:`read_bounded` reads a regular file of at most a given size, so that a FIFO, a device
or a huge file is refused in one line rather than hanging or exhausting memory;
:func:`open_bounded` opens one, checked the same way, for a reader that streams it.
"""

from __future__ import annotations

import os
import secrets
import stat
from pathlib import Path

#: Marks the project's temporary files: ``.<name, cut to 100 characters>.<pid>.<random>.fl-tmp``.
TEMP_SUFFIX = ".fl-tmp"
_NAME_CUT = 100  # characters of the target's name in a temporary name: within NAME_MAX (255)


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # another user's process: alive
        return True
    return True


def clean_stale_temporaries(folder: Path) -> list[Path]:
    """Remove the temporary files in ``folder`` whose writing process is gone; the removed."""
    removed = []
    try:
        entries = list(Path(folder).iterdir())
    except OSError:
        return removed
    for p in entries:
        if not p.name.startswith(".") or not p.name.endswith(TEMP_SUFFIX):
            continue
        try:
            pid = int(p.name[: -len(TEMP_SUFFIX)].rsplit(".", 2)[-2])
        except (ValueError, IndexError):
            continue
        if pid != os.getpid() and not _alive(pid):
            try:
                p.unlink()
                removed.append(p)
            except OSError:
                pass
    return removed


def _mode_for(target: Path) -> int:
    try:
        st = os.lstat(target)
        if stat.S_ISREG(st.st_mode):
            return stat.S_IMODE(st.st_mode)
    except OSError:
        pass
    umask = os.umask(0)
    os.umask(umask)
    return 0o666 & ~umask


def _fsync_folder(folder: Path) -> None:
    try:
        fd = os.open(folder, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


def atomic_write(path, data: bytes) -> Path:
    """Write ``data`` to ``path`` whole or not at all (see the module notes); returns the path.

    A failure to write (no folder, a folder that takes no files such as ``/proc``, the disk
    full) is a one-line ValueError naming ``path``; the target is then as it was."""
    target = Path(path)
    folder = target.parent if str(target.parent) else Path(".")
    if not folder.is_dir():
        raise ValueError(f"folder does not exist: {str(folder)!r}")
    if target.is_dir():
        raise ValueError(f"{str(target)!r} is a folder, not a file")
    clean_stale_temporaries(folder)
    tmp = folder / f".{target.name[:_NAME_CUT]}.{os.getpid()}.{secrets.token_hex(4)}{TEMP_SUFFIX}"
    try:
        fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
    except OSError as exc:
        raise ValueError(
            f"cannot write {str(target)!r}: cannot create a file in its folder ({exc.strerror or exc})"
        ) from None
    try:
        try:
            view = memoryview(data)
            while view:
                view = view[os.write(fd, view) :]
            os.fchmod(fd, _mode_for(target))
            os.fsync(fd)
        finally:
            os.close(fd)
        os.replace(tmp, target)
    except OSError as exc:  # the disk full, a quota, the folder gone: the target as it was
        tmp.unlink(missing_ok=True)
        raise ValueError(f"cannot write {str(target)!r} ({exc.strerror or exc}); it is as it was") from None
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    _fsync_folder(folder)
    return target


def _refuse_unless_small_regular(p: Path, st: os.stat_result, limit: int, what: str) -> None:
    if not stat.S_ISREG(st.st_mode):
        raise ValueError(f"{p}: not a regular file (a folder, device or pipe cannot be a {what})")
    if st.st_size > limit:
        raise ValueError(f"{p}: {st.st_size:,} bytes, more than the {limit:,} a {what} may have")


def open_bounded(path, limit: int, what: str = "file"):
    """The regular file ``path``, open for reading in binary, if it holds at most ``limit``
    bytes; else ValueError. Checked by name before it is opened (opening a pipe would wait for
    a writer) and again once open, without blocking (a file swapped in between is refused).
    The file may still grow while it is read: a reader of it counts what it reads."""
    p = Path(path)
    try:
        _refuse_unless_small_regular(p, os.stat(p), limit, what)
        fd = os.open(p, os.O_RDONLY | os.O_NONBLOCK)
    except OSError as exc:
        raise ValueError(f"{p}: cannot read the {what} ({exc.strerror or exc})") from None
    try:
        _refuse_unless_small_regular(p, os.fstat(fd), limit, what)
        os.set_blocking(fd, True)
        return os.fdopen(fd, "rb")
    except BaseException:
        os.close(fd)
        raise


def read_bounded(path, limit: int, what: str = "file") -> bytes:
    """The bytes of the regular file ``path`` if it holds at most ``limit`` bytes; else ValueError."""
    p = Path(path)
    with open_bounded(p, limit, what) as fh:
        try:
            size = os.fstat(fh.fileno()).st_size
            data = fh.read(size + 1)  # a buffer of the file's size, not of the limit
            if len(data) > size:  # it grew since it was opened: read on, within the limit
                data += fh.read(limit + 1 - len(data))
        except OSError as exc:
            raise ValueError(f"{p}: cannot read the {what} ({exc.strerror or exc})") from None
    if len(data) > limit:
        raise ValueError(f"{p}: more than the {limit:,} bytes a {what} may have")
    return data
