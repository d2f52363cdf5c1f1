"""A sweep's store on disk: its manifest, and each batch file checked against it on resume.

The manifest (``manifest.json``, JSON) records what the store holds: the sweep
(``format``, ``runs``, ``batch_size``, the ``scenarios`` and ``code`` hashes, ``reduce``)
and, for every batch written, a record of that batch::

    "batches": {"3": {"sha256": "<hex>", "bytes": 2811, "rows": 5, "runs": [15, 19],
                      "schema": 0}, ...},
    "schemas": [[["run", "int64"], ["steady_state_error_1", "double"], ...], ...]

``sha256`` and ``bytes`` are those of the batch file, ``rows`` its row count, ``runs`` the
first and last run it holds (its ``run`` column is every index between, in order) and
``schema`` the index of its columns (names and Arrow types, in order) in ``schemas`` (the
batches of one sweep mostly share one schema, so each is written once).

The record is committed before its batch file, each of them whole or not at all
(:func:`formation_lib.files.atomic_write`): a process killed in between leaves a record
without its file, and the batch is computed again; every batch file a sweep wrote is
recorded. The manifest is written whole again with each batch, about 140 bytes a batch (the
records are kept as text, so only the new one is serialised): at 10^4 batches a rewrite (1.4 MB)
takes tens of milliseconds, mostly its flush to disk, beside the seconds of work of a batch.

On resume, a batch file whose bytes do not match its record (another checksum or size, a file
that is no longer Parquet, columns, types, rows or runs other than those recorded), or a batch
file the manifest does not record, is **computed again**, with one warning line
(:class:`BatchRecomputedWarning`) naming the file and what differed. choice: recomputed rather
than refused, because a batch is a function of the scenarios and the code the manifest
checks, so computing it again gives the right values with nothing for the user to do, while a
refusal would leave them to find and delete the file by hand; the warning says it happened,
and the new file replaces the damaged one. What is checked is the file against its record: an
edit of both a batch and its record (the checksum recomputed, as anyone can) is not noticed;
this is a check against damage and careless edits, not a signature.

A manifest that is not such a record (not JSON, nested past any sense, a key missing or
unknown, a value of the wrong type such as ``true`` for a number, a record of a batch the
sweep does not have or of runs other than that batch's) is refused in one line: it is the
root of the checks, and a store whose manifest cannot be trusted cannot say which runs it
holds.
"""

from __future__ import annotations

import hashlib
import json
import re
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from .. import _validate as check
from ..files import atomic_write, read_bounded

#: Name of the manifest in a store.
MANIFEST = "manifest.json"
#: Format of the store; a store of another format is refused.
FORMAT = 2
#: The keys of a manifest, and of one batch's record in it.
HEADER_KEYS = frozenset({"format", "runs", "batch_size", "scenarios", "code", "reduce", "batches", "schemas"})
RECORD_KEYS = frozenset({"sha256", "bytes", "rows", "runs", "schema"})
_MANIFEST_LIMIT = 64 << 20  # [bytes] about 140 bytes a batch: room for over 4 10^5 batches
_HEX64 = re.compile(r"[0-9a-f]{64}")
_INDEX = re.compile(r"0|[1-9][0-9]{0,8}")
_JSON = {"sort_keys": True, "separators": (",", ":")}


class BatchRecomputedWarning(UserWarning):
    """A stored batch did not match its record in the manifest and was computed again."""


def batch_name(index: int) -> str:
    """The file name of batch ``index`` in a store."""
    return f"batch-{index:06d}.parquet"


def parquet_modules():
    """pyarrow and its Parquet module, or an ImportError that says how to install them."""
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError as exc:
        raise ImportError(
            f"a sweep's store is Parquet, which needs pyarrow ({exc}): pip install 'formation-lab[cluster]'"
        ) from None
    return pa, pq


# --- the manifest -----------------------------------------------------------------------------


def _damaged(path: Path, what: str) -> ValueError:
    return ValueError(f"{path}: damaged sweep manifest ({what})")


def _shown(value) -> str:
    """A manifest's value in a message: containers by their type (they may be nested deep)."""
    return f"a {type(value).__name__}" if isinstance(value, list | dict) else check.describe(value)


def _line(text: str, limit: int = 80) -> str:
    """Text of a manifest (a key, say) in a message: one printable line, cut to ``limit``."""
    text = check.printable(" ".join(text.split()))
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _unique_keys(pairs):
    out = dict(pairs)
    if len(out) != len(pairs):
        twice = next(k for i, (k, _) in enumerate(pairs) if any(k == j for j, _ in pairs[:i]))
        raise ValueError(f"the key {_line(repr(twice))} given twice")
    return out


def _no_constant(name):
    raise ValueError(f"{name} is not JSON")


def _parse(path: Path) -> object:
    try:
        raw = read_bounded(path, _MANIFEST_LIMIT, "sweep manifest")
        return json.loads(raw, object_pairs_hook=_unique_keys, parse_constant=_no_constant)
    except (ValueError, RecursionError) as exc:  # JSONDecodeError, UnicodeDecodeError, read_bounded's
        if isinstance(exc, RecursionError):
            text = "nested too deep"
        else:
            text = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise _damaged(path, f"{text}") from None


def _whole(path: Path, where: str, value, minimum: int) -> int:
    if type(value) is not int or value < minimum:
        kind = "a positive integer" if minimum else "an integer >= 0"
        raise _damaged(path, f"{where} must be {kind}, got {_shown(value)}")
    return value


def _keys(path: Path, where: str, data, keys: frozenset) -> None:
    if not isinstance(data, dict):
        raise _damaged(path, f"{where} must be an object, got {_shown(data)}")
    if set(data) != keys:
        missing, unknown = sorted(keys - set(data)), sorted(set(data) - keys)
        said = "; ".join(
            [f"missing {', '.join(missing)}"] * bool(missing)
            + [f"unknown {', '.join(unknown)}"] * bool(unknown)
        )
        raise _damaged(path, f"{where} must hold {', '.join(sorted(keys))}: {_line(said)}")


def _header(path: Path, data) -> None:
    """The sweep's part of a manifest, checked: the format first, so an older store says so."""
    if isinstance(data, dict) and "format" in data:
        fmt = _whole(path, "format", data["format"], 1)
        if fmt != FORMAT:
            raise ValueError(
                f"{path}: a sweep store of format {fmt}; this code reads {FORMAT}: use another store"
            )
    _keys(path, "the manifest", data, HEADER_KEYS)
    _whole(path, "runs", data["runs"], 1)
    _whole(path, "batch_size", data["batch_size"], 1)
    for key in ("scenarios", "code"):
        if not isinstance(data[key], str) or not _HEX64.fullmatch(data[key]):
            raise _damaged(path, f"{key} must be 64 hexadecimal digits, got {_shown(data[key])}")
    if not isinstance(data["reduce"], str) or not data["reduce"]:
        raise _damaged(path, f"reduce must be a name, got {_shown(data['reduce'])}")


def _schemas(path: Path, schemas) -> None:
    if not isinstance(schemas, list):
        raise _damaged(path, f"schemas must be a list, got {_shown(schemas)}")
    for i, schema in enumerate(schemas):
        ok = isinstance(schema, list) and all(
            isinstance(c, list) and len(c) == 2 and all(isinstance(s, str) and s for s in c) for c in schema
        )
        if not ok or len({c[0] for c in schema}) != len(schema) or schema[:1] != [["run", "int64"]]:
            raise _damaged(
                path,
                f"schemas[{i}] must be a list of distinct [column name, type] pairs, the first "
                f"['run', 'int64'], got {_shown(schema)}",
            )


def _record(path: Path, data: dict, key, record) -> None:
    """One batch's record, checked against the sweep it belongs to."""
    n_batches = -(-data["runs"] // data["batch_size"])
    if not isinstance(key, str) or not _INDEX.fullmatch(key) or int(key) >= n_batches:
        raise _damaged(path, f"batches must be numbered 0-{n_batches - 1}, got {_shown(key)}")
    where = f"batches[{key}]"
    _keys(path, where, record, RECORD_KEYS)
    if not isinstance(record["sha256"], str) or not _HEX64.fullmatch(record["sha256"]):
        raise _damaged(path, f"{where}.sha256 must be 64 hexadecimal digits")
    _whole(path, f"{where}.bytes", record["bytes"], 1)
    _whole(path, f"{where}.schema", record["schema"], 0)
    if record["schema"] >= len(data["schemas"]):
        raise _damaged(path, f"{where}.schema is not one of the schemas")
    first = int(key) * data["batch_size"]
    last = min(first + data["batch_size"], data["runs"]) - 1
    if record["runs"] != [first, last] or any(type(r) is not int for r in record["runs"]):
        raise _damaged(path, f"{where}.runs must be [{first}, {last}]")
    if type(record["rows"]) is not int or record["rows"] != last - first + 1:
        raise _damaged(path, f"{where}.rows must be {last - first + 1}")


def read_manifest(path: Path) -> dict:
    """The manifest at ``path``, every key and type checked; ValueError in one line if not."""
    data = _parse(path)
    _header(path, data)
    _schemas(path, data["schemas"])
    if not isinstance(data["batches"], dict):
        raise _damaged(path, f"batches must be an object, got {_shown(data['batches'])}")
    for key, record in data["batches"].items():
        _record(path, data, key, record)
    return data


def manifest_bytes(manifest: dict, records: dict | None = None) -> bytes:
    """The manifest as written: JSON, one line; ``records`` holds the batches' records as JSON
    text already, if given (so that a manifest of many batches is not serialised anew each time)."""
    if records is None:
        return (json.dumps(manifest, **_JSON) + "\n").encode()
    head = json.dumps({k: v for k, v in manifest.items() if k != "batches"}, **_JSON)
    batches = ",".join(f'"{k}":{records[k]}' for k in sorted(records, key=int))
    return ('{"batches":{' + batches + "}," + head[1:] + "\n").encode()


# --- the batches ------------------------------------------------------------------------------


def _columns(table) -> list:
    return [[f.name, str(f.type)] for f in table.schema]


def _decode(data: bytes):
    """The Arrow table of a batch file's bytes, or the reason it is none, in one line."""
    pa, pq = parquet_modules()
    try:
        return pq.read_table(pa.BufferReader(data)), None
    except Exception as exc:  # pyarrow's errors: bytes not written by a sweep
        text = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        return None, f"not a Parquet file any more ({text[:80]})"


def _difference(table, columns: list, runs: range) -> str | None:
    """What differs between a batch's table and its record, in a few words; None if nothing."""
    have, want = dict(map(tuple, _columns(table))), dict(map(tuple, columns))
    missing, extra = [c for c in want if c not in have], [c for c in have if c not in want]
    if missing or extra:
        said = [f"column {c!r} missing" for c in missing] + [f"column {c!r} not recorded" for c in extra]
        return ", ".join(said[:3]) + (", ..." if len(said) > 3 else "")
    changed = [c for c in want if have[c] != want[c]]
    if changed:
        return f"column {changed[0]!r} is {have[changed[0]]}, recorded {want[changed[0]]}"
    if list(have) != list(want):
        return "its columns are in another order"
    if "run" not in have:  # a record of no run column: the manifest's schemas say otherwise
        return "it has no 'run' column"
    if table.num_rows != len(runs):
        return f"{table.num_rows} rows, recorded {len(runs)}"
    got = table.column("run").to_numpy()
    if not np.array_equal(got, np.arange(runs.start, runs.stop)):
        shown = ", ".join(map(str, got[:4])) + (", ..." if len(got) > 4 else "")
        return f"its runs are {shown}; recorded {runs.start}-{runs.stop - 1} in order"
    return None


@dataclass
class Store:
    """A store folder and its manifest: the batches stored, checked, and new ones written."""

    path: Path
    manifest: dict
    _records: dict = field(init=False, repr=False)  # each batch's record as JSON text

    def __post_init__(self):
        self._records = {k: json.dumps(r, **_JSON) for k, r in self.manifest["batches"].items()}

    def _schema_index(self, columns: list) -> int:
        schemas = self.manifest["schemas"]
        if columns not in schemas:
            schemas.append(columns)
        return schemas.index(columns)

    def stored(self, k: int, runs: range) -> pd.DataFrame | None:
        """Batch ``k`` (of ``runs``) as stored, if its file matches its record; None if it is
        missing, and also, with a :class:`BatchRecomputedWarning`, if it does not match."""
        file = self.path / batch_name(k)
        if not file.exists() and not file.is_symlink():
            return None
        table, reason = self._checked(file, self.manifest["batches"].get(str(k)), runs)
        if reason is None:
            return table.to_pandas()
        warnings.warn(f"{file}: computed again, {_line(reason, 300)}", BatchRecomputedWarning, stacklevel=3)
        return None

    def _checked(self, file: Path, record: dict | None, runs: range):
        """The batch's table and None, or None and what differs from its record."""
        if record is None:
            return None, f"the {MANIFEST} holds no record of it"
        try:  # a file much larger than recorded differs, and is not read whole
            data = read_bounded(file, 4 * record["bytes"] + (1 << 20), "batch")
        except ValueError as exc:
            return None, f"it cannot be read as recorded ({str(exc).removeprefix(f'{file}: ')})"
        table, reason = _decode(data)
        columns = self.manifest["schemas"][record["schema"]]
        if reason is None:
            reason = _difference(table, columns, runs)
        if hashlib.sha256(data).hexdigest() != record["sha256"]:
            said = reason or "its columns, rows and runs as recorded: a value differs"
            return None, f"its checksum differs from the recorded one ({said})"
        if reason is not None:
            return None, f"its record in {MANIFEST} differs from it ({reason})"
        return table, None

    def write(self, k: int, frame: pd.DataFrame) -> pd.DataFrame:
        """Write batch ``k``: its record in the manifest, then its file; the table as stored."""
        pa, pq = parquet_modules()
        sink = pa.BufferOutputStream()
        pq.write_table(pa.Table.from_pandas(frame, preserve_index=False), sink)
        data = sink.getvalue().to_pybytes()
        table, _ = _decode(data)
        record = self.manifest["batches"][str(k)] = {
            "sha256": hashlib.sha256(data).hexdigest(),
            "bytes": len(data),
            "rows": table.num_rows,
            "runs": [int(frame["run"].iloc[0]), int(frame["run"].iloc[-1])],
            "schema": self._schema_index(_columns(table)),
        }
        self._records[str(k)] = json.dumps(record, **_JSON)
        atomic_write(self.path / MANIFEST, manifest_bytes(self.manifest, self._records))
        atomic_write(self.path / batch_name(k), data)
        return table.to_pandas()
