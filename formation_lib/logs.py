"""Run logs: one file, a header line with every parameter, then the CSV of the tidy frame.

``write_log`` writes ``NAME.csv`` in one step (:func:`formation_lib.files.atomic_write`): the
whole file goes to a temporary file, which is flushed and renamed over the target, so at
every instant either the earlier log or the new one is there, whole. The file's first line is
``#formation-lab-log`` and a JSON object: the scenario, the library version, the seed, the
column types, a SHA-256 of the CSV below it and a SHA-256 of the object itself, which
``load_log`` checks, so a truncated or edited log is reported with the file and the problem.
The rest is the frame as CSV (``pandas.read_csv(path, skiprows=1)`` reads it too). Nothing
time-dependent is written: the same scenario gives byte-identical logs.

Limits: a log holds at most ``MAX_LOG_BYTES``, its header at most ``MAX_HEADER_BYTES``; a
column is a number or a flag (``COLUMN_TYPES``) and has a unique, non-empty name.
"""

from __future__ import annotations

import hashlib
import io
import json
import math
from dataclasses import dataclass
from pathlib import Path

import pandas as pd

from . import _validate as check
from .files import atomic_write, open_bounded
from .parameters import Scenario
from .version import __version__

FORMAT = "formation-lab log"
#: 4: the scenario's world and avoidance, the obstacle columns (clearance, controller, cycle,
#: spin, mislabelled); 3: one file (header line + CSV); 2 and 1 were a CSV with a JSON side file.
FORMAT_VERSION = 4
HEADER = b"#formation-lab-log "
MAX_LOG_BYTES = 1 << 30  # [bytes] 1 GiB: a 3000 s run of 50 robots; larger runs: reduce them first
MAX_HEADER_BYTES = 1 << 20  # [bytes] the parameters and summary of any run fit many times over
_CHUNK = 1 << 20  # [bytes] the buffer a log's checksum is taken through
#: The column types a log holds: what ``SimResult.to_dataframe`` produces and a CSV keeps exactly.
COLUMN_TYPES = ("float64", "int64", "int32", "int16", "int8", "bool")

#: Header fields and the JSON types they must have.
_FIELDS = {
    "format_version": int,
    "library_version": str,
    "seed": int,
    "rows": int,
    "columns": list,
    "csv_sha256": str,
    "meta_sha256": str,
    "summary": dict,
    "scenario": dict,
}


@dataclass(frozen=True)
class Log:
    """A log read back: the frame, the scenario that made it and the header's contents."""

    frame: pd.DataFrame
    scenario: Scenario
    meta: dict


def _path(path) -> Path:
    p = Path(check.path("path", path))
    if p.suffix.lower() != ".csv":
        raise ValueError(f"log path must end in .csv, got {str(p)!r}")
    return p


def _meta_digest(meta: dict) -> str:
    body = {k: v for k, v in meta.items() if k != "meta_sha256"}
    return hashlib.sha256(json.dumps(body, sort_keys=True, separators=(",", ":")).encode()).hexdigest()


def _check_frame(frame: pd.DataFrame) -> None:
    check.instance("frame", frame, pd.DataFrame)
    names = list(frame.columns)
    if not names:
        raise ValueError("frame must have at least one column")
    if not all(isinstance(c, str) for c in names):
        raise ValueError("frame column names must be strings")
    bad = [c for c in names if c == "" or c != c.strip() or any(not ch.isprintable() for ch in c)]
    if bad:
        raise ValueError(
            f"frame column names must be non-empty printable text without outer spaces, got {bad[0]!r}"
        )
    if len(set(names)) != len(names):
        twice = sorted({c for c in names if names.count(c) > 1})
        raise ValueError(f"frame column names must be unique, got {twice} more than once")
    for name, kind in frame.dtypes.items():
        if str(kind) not in COLUMN_TYPES:
            raise ValueError(
                f"frame column {name!r} has type {kind}; a log holds {', '.join(COLUMN_TYPES)} columns"
            )


def write_log(frame: pd.DataFrame, scenario: Scenario, path, summary: dict | None = None) -> Path:
    """Write ``frame`` and its parameters as the log ``path`` (.csv), in one step.

    Parameters
    ----------
    frame : DataFrame
        Usually ``SimResult.to_dataframe()``; columns of ``COLUMN_TYPES`` with unique names.
    scenario : Scenario
        The parameters that produced it.
    path : str or Path
        Target CSV path; its folder must exist.
    summary : dict, optional
        Extra JSON-ready figures to record (steady-state errors, t_c, ...); finite numbers
        (a NaN or inf is refused: JSON has none).

    Returns
    -------
    Path
        The CSV path.
    """
    _check_frame(frame)
    check.instance("scenario", scenario, Scenario)
    if summary is not None and not isinstance(summary, dict):
        raise ValueError(f"summary must be a dict, got {type(summary).__name__}")
    target = _path(path)
    if not target.parent.is_dir():
        raise ValueError(f"log folder does not exist: {str(target.parent)!r}")
    buf = io.StringIO()
    frame.to_csv(buf, index=False, lineterminator="\n")
    data = buf.getvalue().encode()
    meta = {
        "format": FORMAT,
        "format_version": FORMAT_VERSION,
        "library_version": __version__,
        "seed": scenario.seed,
        "rows": len(frame),
        "columns": [[c, str(t)] for c, t in frame.dtypes.items()],
        "csv_sha256": hashlib.sha256(data).hexdigest(),
        "summary": summary or {},
        "scenario": scenario.to_dict(),
    }
    try:
        meta["meta_sha256"] = _meta_digest(meta)
        header = json.dumps(meta, sort_keys=True, separators=(",", ":"), allow_nan=False)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"summary must hold JSON-ready, finite values only ({exc})") from None
    return atomic_write(target, HEADER + header.encode() + b"\n" + data)


def _header(path: Path, line: bytes) -> dict:
    """The header line's object, checked: a log of this format and version, every field typed."""
    meta = _header_json(path, line)
    if not isinstance(meta, dict) or meta.get("format") != FORMAT:
        raise ValueError(f"{path}: not a {FORMAT} header")
    if "format_version" in meta and meta["format_version"] != FORMAT_VERSION:
        raise ValueError(
            f"{path}: log format version {meta['format_version']!r}, expected {FORMAT_VERSION}"
            " (write the log again with this version of the library)"
        )
    _check_fields(path, meta)
    _check_columns(path, meta["columns"])
    return meta


def _header_json(path: Path, line: bytes):
    """The JSON value of the header line, or a ValueError saying why there is none."""
    if not line.startswith(HEADER):
        if line.startswith(b"t,") or line.startswith(b"t\n"):
            raise ValueError(
                f"{path}: a log of an older format (a CSV with a .json side file); write it again with"
                " this version of the library"
            )
        raise ValueError(f"{path}: not a {FORMAT} (its first line is not a {HEADER.decode().strip()} header)")
    try:
        return json.loads(line[len(HEADER) :].decode("utf-8"))
    except UnicodeDecodeError:
        raise ValueError(f"{path}: the header is not UTF-8 text") from None
    except json.JSONDecodeError as exc:
        raise ValueError(f"{path}: the header is not valid JSON ({exc.msg}, column {exc.colno})") from None
    except RecursionError:
        raise ValueError(f"{path}: the header is nested too deeply to be a log's") from None


def _check_fields(path: Path, meta: dict) -> None:
    missing = sorted(set(_FIELDS) - set(meta))
    if missing:
        raise ValueError(f"{path}: the header lacks {missing}")
    for key, kind in _FIELDS.items():
        try:
            check.json_type(repr(key), meta[key], kind)
        except ValueError as exc:
            raise ValueError(f"{path}: {exc}") from None


def _check_columns(path: Path, columns: list) -> None:
    if not all(isinstance(c, list) and len(c) == 2 and all(isinstance(x, str) for x in c) for c in columns):
        raise ValueError(f"{path}: 'columns' must be a list of [name, type] pairs")
    kinds = sorted({t for _, t in columns} - set(COLUMN_TYPES))
    if kinds:
        raise ValueError(f"{path}: column types {kinds} are not among a log's ({', '.join(COLUMN_TYPES)})")


class _Hashing(io.RawIOBase):
    """The rest of the open file ``fh`` as a stream that hashes what it gives and counts it,
    refusing more than ``limit`` bytes (a file that grows while it is read)."""

    def __init__(self, fh, limit: int, path: Path):
        self.fh, self.limit, self.path = fh, limit, path
        self.sha, self.size = hashlib.sha256(), 0

    def readable(self) -> bool:
        return True

    def readinto(self, buffer) -> int:
        n = self.fh.readinto(buffer)
        self.size += n
        if self.size > self.limit:
            raise ValueError(f"{self.path}: grew past the {MAX_LOG_BYTES:,} bytes a log may have while read")
        self.sha.update(memoryview(buffer)[:n])
        return n

    def digest(self) -> str:
        """The hex SHA-256 of everything read so far."""
        return self.sha.hexdigest()


def _drained(stream: _Hashing) -> str:
    """The digest of ``stream`` read to its end, through one bounded buffer."""
    buffer = bytearray(_CHUNK)
    while stream.readinto(buffer):
        pass
    return stream.digest()


def load_log(path) -> Log:
    """Read a log written by :func:`write_log`, checking it against its header.

    The file is streamed, never held whole: its checksum is taken through a bounded buffer
    before anything is parsed, then the CSV is parsed from the same open file, hashed again as
    it is read (a file changed in between is refused). Memory: the frame plus ``_CHUNK``-sized
    buffers, whatever the log's size.

    Parameters
    ----------
    path : str or Path
        The log file (.csv).

    Returns
    -------
    Log
        The frame (same columns, types and values as written), the scenario and the header.

    Raises
    ------
    ValueError
        In one line naming the file and the problem: missing, unreadable, not a regular file
        or larger than ``MAX_LOG_BYTES``; a header that is not a formation-lab log's, lacks a
        field or has one of the wrong type or an unknown column type; a CSV whose checksum,
        row count, columns or types differ from what the header records; a header edited
        after it was written; or parameters that no longer validate.
    """
    p = _path(path)
    with open_bounded(p, MAX_LOG_BYTES, "log") as fh:
        try:
            meta, scenario, start = _checked_header(p, fh)
            fh.seek(start)
            frame = _frame(p, _Hashing(fh, MAX_LOG_BYTES - start, p), meta)
        except OSError as exc:
            raise ValueError(f"{p}: cannot read the log ({exc.strerror or exc})") from None
    return Log(frame=frame, scenario=scenario, meta=meta)


def _checked_header(p: Path, fh) -> tuple[dict, Scenario, int]:
    """The header of the open log ``fh``, the CSV's checksum checked against it (read through
    a bounded buffer), its own checksum and its scenario; and where the CSV starts."""
    line = fh.readline(MAX_HEADER_BYTES + len(HEADER) + 1)
    if not line.endswith(b"\n"):
        raise ValueError(f"{p}: no header line within {MAX_HEADER_BYTES:,} bytes (not a log, or truncated)")
    meta = _header(p, line[:-1])
    start = len(line)
    if _drained(_Hashing(fh, MAX_LOG_BYTES - start, p)) != meta["csv_sha256"]:
        raise ValueError(f"{p}: contents differ from the checksum in its header (truncated or edited)")
    if _meta_digest(meta) != meta["meta_sha256"]:
        raise ValueError(f"{p}: the header differs from its own checksum (edited)")
    try:
        scenario = Scenario.from_dict(meta["scenario"])
    except ValueError as exc:
        raise ValueError(f"{p}: invalid scenario: {exc}") from None
    except RecursionError:
        raise ValueError(f"{p}: invalid scenario: nested too deeply") from None
    if meta["seed"] != scenario.seed:
        raise ValueError(f"{p}: seed {meta['seed']} differs from the scenario's {scenario.seed}")
    return meta, scenario, start


def _frame(p: Path, stream: _Hashing, meta: dict) -> pd.DataFrame:
    """The CSV of ``stream`` as the frame the header describes; the stream's checksum again."""
    columns = [tuple(c) for c in meta["columns"]]
    try:
        frame = pd.read_csv(stream, dtype=dict(columns))
    except (ValueError, TypeError, OverflowError, pd.errors.ParserError, pd.errors.EmptyDataError) as exc:
        if _drained(stream) != meta["csv_sha256"]:
            raise _changed(p) from None
        raise ValueError(f"{p}: cannot parse the log ({str(exc).splitlines()[0]})") from None
    if _drained(stream) != meta["csv_sha256"]:
        raise _changed(p)
    if list(frame.columns) != [c for c, _ in columns]:
        raise ValueError(f"{p}: columns {list(frame.columns)[:4]}... differ from the header's")
    if len(frame) != meta["rows"]:
        raise ValueError(f"{p}: {len(frame)} rows, the header records {meta['rows']}")
    for name, kind in columns:
        if str(frame[name].dtype) != kind:
            raise ValueError(f"{p}: column {name!r} reads as {frame[name].dtype}, the header records {kind}")
    return frame


def _changed(p: Path) -> ValueError:
    return ValueError(f"{p}: changed while it was read (written to in place?); read it again")


def finite_summary(values: dict) -> dict:
    """``values`` with every NaN or inf number replaced by None (JSON's null)."""

    def clean(v):
        if isinstance(v, float) and not math.isfinite(v):
            return None
        if isinstance(v, list | tuple):
            return [clean(x) for x in v]
        if isinstance(v, dict):
            return {k: clean(x) for k, x in v.items()}
        return v

    return clean(values)
