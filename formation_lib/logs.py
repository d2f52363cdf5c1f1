"""Run logs: a CSV of the tidy frame and a JSON side file with every parameter.

``write_log`` writes ``NAME.csv`` and ``NAME.json`` atomically (each to a temporary file in
the same folder, flushed, then renamed over the target), so an interrupted run never leaves
a half-written log. The JSON holds the scenario, the library version, the seed, the column
types and a SHA-256 of the CSV, which ``load_log`` checks: a truncated or edited log is
reported with the file and the problem. Nothing time-dependent is written, so the same
scenario gives byte-identical logs.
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

from .parameters import Scenario

FORMAT = "formation-lab log"
FORMAT_VERSION = 1


@dataclass(frozen=True)
class Log:
    """A log read back: the frame, the scenario that made it and the side file's contents."""

    frame: pd.DataFrame
    scenario: Scenario
    meta: dict


def _paths(path) -> tuple[Path, Path]:
    p = Path(path)
    if p.suffix.lower() != ".csv":
        raise ValueError(f"log path must end in .csv, got {str(p)!r}")
    return p, p.with_suffix(".json")


def _atomic_write(path: Path, data: bytes) -> None:
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def write_log(frame: pd.DataFrame, scenario: Scenario, path, summary: dict | None = None) -> Path:
    """Write ``frame`` as ``path`` (.csv) and its side file (.json), atomically.

    Parameters
    ----------
    frame : DataFrame
        Usually ``SimResult.to_dataframe()``.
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
    side = (json.dumps(meta, indent=2, sort_keys=True) + "\n").encode()
    _atomic_write(json_path, side)
    _atomic_write(csv_path, data)
    return csv_path


def load_log(path) -> Log:
    """Read a log written by :func:`write_log`, checking it against its side file.

    Raises
    ------
    ValueError
        Naming the file and the problem: missing or unreadable files, a side file that is
        not a formation-lab log, a CSV whose checksum, row count, columns or types differ
        from what the side file records, or parameters that no longer validate.
    """
    csv_path, json_path = _paths(path)
    try:
        data = csv_path.read_bytes()
    except OSError as exc:
        raise ValueError(f"{csv_path}: cannot read the log ({exc.strerror or exc})") from None
    try:
        meta = json.loads(json_path.read_text())
    except OSError as exc:
        raise ValueError(f"{json_path}: cannot read the side file ({exc.strerror or exc})") from None
    except json.JSONDecodeError as exc:
        raise ValueError(f"{json_path}: side file is not valid JSON ({exc.msg}, line {exc.lineno})") from None
    if not isinstance(meta, dict) or meta.get("format") != FORMAT:
        raise ValueError(f"{json_path}: not a {FORMAT} side file")
    missing = {"format_version", "rows", "columns", "csv_sha256", "scenario"} - set(meta)
    if missing:
        raise ValueError(f"{json_path}: side file lacks {sorted(missing)}")
    if meta["format_version"] != FORMAT_VERSION:
        raise ValueError(
            f"{json_path}: log format version {meta['format_version']!r}, expected {FORMAT_VERSION}"
        )
    if hashlib.sha256(data).hexdigest() != meta["csv_sha256"]:
        raise ValueError(
            f"{csv_path}: contents differ from the checksum in its side file (truncated or edited)"
        )
    try:
        columns = [(str(c), str(t)) for c, t in meta["columns"]]
    except (TypeError, ValueError):
        raise ValueError(f"{json_path}: 'columns' must be a list of [name, type] pairs") from None
    try:
        frame = pd.read_csv(io.BytesIO(data), dtype=dict(columns))
    except (ValueError, TypeError, pd.errors.ParserError) as exc:
        raise ValueError(f"{csv_path}: cannot parse the log ({exc})") from None
    if list(frame.columns) != [c for c, _ in columns]:
        raise ValueError(f"{csv_path}: columns {list(frame.columns)} differ from the side file's")
    if len(frame) != meta["rows"]:
        raise ValueError(f"{csv_path}: {len(frame)} rows, the side file records {meta['rows']}")
    try:
        scenario = Scenario.from_dict(meta["scenario"])
    except ValueError as exc:
        raise ValueError(f"{json_path}: invalid scenario: {exc}") from None
    return Log(frame=frame, scenario=scenario, meta=meta)
