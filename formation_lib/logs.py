"""Run logs: a CSV of the tidy frame and a JSON side file with every parameter.

``write_log`` writes ``NAME.csv`` and ``NAME.json`` atomically: both are written in full to
temporary files in the same folder and flushed to disk, and only then renamed over the
targets, so an interrupted run never leaves a half-written log and leaves an earlier log of
the same name as it was. The JSON holds the scenario, the library version, the seed, the
column types, a SHA-256 of the CSV and a SHA-256 of its own contents, which ``load_log``
checks: a truncated or edited log is reported with the file and the problem. Nothing
time-dependent is written, so the same scenario gives byte-identical logs.
"""

from __future__ import annotations

import hashlib
import io
import json
import os
import tempfile
from dataclasses import dataclass
from pathlib import Path

import pandas as pd

from . import _validate as check
from .parameters import Scenario

FORMAT = "formation-lab log"
FORMAT_VERSION = 2  # 2: the side file carries a checksum of its own contents

#: Side-file fields and the JSON types they must have.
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
    """A log read back: the frame, the scenario that made it and the side file's contents."""

    frame: pd.DataFrame
    scenario: Scenario
    meta: dict


def _paths(path) -> tuple[Path, Path]:
    p = Path(check.path("path", path))
    if p.suffix.lower() != ".csv":
        raise ValueError(f"log path must end in .csv, got {str(p)!r}")
    return p, p.with_suffix(".json")


def _meta_digest(meta: dict) -> str:
    body = {k: v for k, v in meta.items() if k != "meta_sha256"}
    return hashlib.sha256(json.dumps(body, sort_keys=True, separators=(",", ":")).encode()).hexdigest()


def _write_temporary(path: Path, data: bytes) -> str:
    """``data`` into a new temporary file beside ``path``, flushed to disk; its name."""
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return tmp


def _atomic_write(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` through a temporary file and a rename."""
    _atomic_write_all([(Path(path), data)])


def _atomic_write_all(files: list[tuple[Path, bytes]]) -> None:
    """Write every ``(path, data)``: all temporary files first, then all renames."""
    temps: list[str] = []
    try:
        for path, data in files:
            temps.append(_write_temporary(path, data))
        for (path, _), tmp in zip(files, temps):
            os.replace(tmp, path)
    except BaseException:
        for tmp in temps:
            Path(tmp).unlink(missing_ok=True)
        raise


def write_log(frame: pd.DataFrame, scenario: Scenario, path, summary: dict | None = None) -> Path:
    """Write ``frame`` as ``path`` (.csv) and its side file (.json), atomically.

    Parameters
    ----------
    frame : DataFrame
        Usually ``SimResult.to_dataframe()``; column names must be strings.
    scenario : Scenario
        The parameters that produced it.
    path : str or Path
        Target CSV path; its folder must exist.
    summary : dict, optional
        Extra JSON-ready figures to record (steady-state errors, t_c, ...).

    Returns
    -------
    Path
        The CSV path.
    """
    from . import __version__

    check.instance("frame", frame, pd.DataFrame)
    check.instance("scenario", scenario, Scenario)
    if not all(isinstance(c, str) for c in frame.columns):
        raise ValueError("frame column names must be strings")
    if summary is not None and not isinstance(summary, dict):
        raise ValueError(f"summary must be a dict, got {type(summary).__name__}")
    csv_path, json_path = _paths(path)
    if not csv_path.parent.is_dir():
        raise ValueError(f"log folder does not exist: {str(csv_path.parent)!r}")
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
    except (TypeError, ValueError) as exc:
        raise ValueError(f"summary must hold JSON-ready values only ({exc})") from None
    side = (json.dumps(meta, indent=2, sort_keys=True) + "\n").encode()
    _atomic_write_all([(csv_path, data), (json_path, side)])
    return csv_path


def _read_side_file(json_path: Path) -> dict:
    try:
        meta = json.loads(json_path.read_bytes().decode("utf-8"))
    except OSError as exc:
        raise ValueError(f"{json_path}: cannot read the side file ({exc.strerror or exc})") from None
    except UnicodeDecodeError:
        raise ValueError(f"{json_path}: side file is not UTF-8 text") from None
    except json.JSONDecodeError as exc:
        raise ValueError(f"{json_path}: side file is not valid JSON ({exc.msg}, line {exc.lineno})") from None
    if not isinstance(meta, dict) or meta.get("format") != FORMAT:
        raise ValueError(f"{json_path}: not a {FORMAT} side file")
    missing = sorted(set(_FIELDS) - set(meta))
    if "format_version" in meta and meta["format_version"] != FORMAT_VERSION:
        raise ValueError(
            f"{json_path}: log format version {meta['format_version']!r}, expected {FORMAT_VERSION}"
            " (write the log again with this version of the library)"
        )
    if missing:
        raise ValueError(f"{json_path}: side file lacks {missing}")
    for key, kind in _FIELDS.items():
        value = meta[key]
        if not isinstance(value, kind) or (kind is int and isinstance(value, bool)):
            raise ValueError(f"{json_path}: {key!r} must be a JSON {kind.__name__}, got {value!r}")
    columns = meta["columns"]
    if not all(isinstance(c, list) and len(c) == 2 and all(isinstance(x, str) for x in c) for c in columns):
        raise ValueError(f"{json_path}: 'columns' must be a list of [name, type] pairs")
    return meta


def load_log(path) -> Log:
    """Read a log written by :func:`write_log`, checking it against its side file.

    Parameters
    ----------
    path : str or Path
        The CSV path; the side file is the same name with ``.json``.

    Returns
    -------
    Log
        The frame (same columns, types and values as written), the scenario and the side
        file's contents.

    Raises
    ------
    ValueError
        Naming the file and the problem: missing or unreadable files, a side file that is
        not a formation-lab log, lacks a field or has one of the wrong type, a CSV whose
        checksum, row count, columns or types differ from what the side file records, a side
        file edited after it was written, or parameters that no longer validate.
    """
    csv_path, json_path = _paths(path)
    try:
        data = csv_path.read_bytes()
    except OSError as exc:
        raise ValueError(f"{csv_path}: cannot read the log ({exc.strerror or exc})") from None
    meta = _read_side_file(json_path)
    if hashlib.sha256(data).hexdigest() != meta["csv_sha256"]:
        raise ValueError(
            f"{csv_path}: contents differ from the checksum in its side file (truncated or edited)"
        )
    try:
        scenario = Scenario.from_dict(meta["scenario"])
    except ValueError as exc:
        raise ValueError(f"{json_path}: invalid scenario: {exc}") from None
    if _meta_digest(meta) != meta["meta_sha256"]:
        raise ValueError(f"{json_path}: contents differ from their own checksum (edited)")
    if meta["seed"] != scenario.seed:
        raise ValueError(f"{json_path}: seed {meta['seed']} differs from the scenario's {scenario.seed}")
    columns = [tuple(c) for c in meta["columns"]]
    try:
        frame = pd.read_csv(io.BytesIO(data), dtype=dict(columns))
    except (ValueError, TypeError, pd.errors.ParserError) as exc:
        raise ValueError(f"{csv_path}: cannot parse the log ({exc})") from None
    if list(frame.columns) != [c for c, _ in columns]:
        raise ValueError(f"{csv_path}: columns {list(frame.columns)} differ from the side file's")
    if len(frame) != meta["rows"]:
        raise ValueError(f"{csv_path}: {len(frame)} rows, the side file records {meta['rows']}")
    for name, kind in columns:
        if str(frame[name].dtype) != kind:
            raise ValueError(
                f"{csv_path}: column {name!r} reads as {frame[name].dtype}, the side file records {kind}"
            )
    return Log(frame=frame, scenario=scenario, meta=meta)
