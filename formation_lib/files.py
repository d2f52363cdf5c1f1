"""Every file the project writes, written whole or not at all; every file it reads, read safely.

:func:`atomic_write` puts the bytes in a temporary file in the target's folder, flushes it to
disk, gives it the mode the target should have (an existing file's mode, or what the umask
allows a new one), renames it over the target in one step and flushes the folder, so that at
every instant the target is either the old file or the new one. The rename replaces a
symbolic link itself rather than writing through it. A temporary file that a killed writer
left behind (its process is gone) is removed by the next write to the same folder.

:func:`read_bounded` reads a regular file of at most a given size, so that a FIFO, a device
or a huge file is refused in one line rather than hanging or exhausting memory.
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
    """Write ``data`` to ``path`` whole or not at all (see the module notes); returns the path."""
    target = Path(path)
    folder = target.parent if str(target.parent) else Path(".")
    if not folder.is_dir():
        raise ValueError(f"folder does not exist: {str(folder)!r}")
    if target.is_dir():
        raise ValueError(f"{str(target)!r} is a folder, not a file")
    clean_stale_temporaries(folder)
    tmp = folder / f".{target.name[:_NAME_CUT]}.{os.getpid()}.{secrets.token_hex(4)}{TEMP_SUFFIX}"
    fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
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
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    _fsync_folder(folder)
    return target


def read_bounded(path, limit: int, what: str = "file") -> bytes:
    """The bytes of the regular file ``path`` if it holds at most ``limit`` bytes; else ValueError."""
    p = Path(path)
    try:
        st = os.stat(p)
    except OSError as exc:
        raise ValueError(f"{p}: cannot read the {what} ({exc.strerror or exc})") from None
    if not stat.S_ISREG(st.st_mode):
        raise ValueError(f"{p}: not a regular file (a folder, device or pipe cannot be a {what})")
    if st.st_size > limit:
        raise ValueError(f"{p}: {st.st_size:,} bytes, more than the {limit:,} a {what} may have")
    try:
        with open(p, "rb") as fh:
            data = fh.read(limit + 1)
    except OSError as exc:
        raise ValueError(f"{p}: cannot read the {what} ({exc.strerror or exc})") from None
    if len(data) > limit:
        raise ValueError(f"{p}: more than the {limit:,} bytes a {what} may have")
    return data
