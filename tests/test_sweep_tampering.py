"""A sweep's store notices tampering: each batch checked against its record in the manifest.

A tampered batch (a value, a column, its type, its rows, its runs, its bytes, its record) is
computed again on resume, with one warning line naming it and what differed, and the table is
that of the untampered store bit for bit; a malformed manifest is refused in one line, always
a ValueError. The pristine store is made once (three batches of two short runs) and copied
into each test.
"""

import hashlib
import json
import re
import shutil
import warnings

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

import formation_lib as fl
from formation_lib.studies import SerialExecutor
from formation_lib.studies import sweep as sw
from formation_lib.studies import sweep_store as ss
from formation_lib.studies.montecarlo import random_scenarios

#: Levels of nesting of the deeply nested manifests: past the JSON parser's recursion limit.
DEEP = 100_000
#: Levels of a nested value the parser does read: refused as a value of the wrong type.
SHALLOW = 500
#: The batch tampered with (of three).
TAMPERED = 1


def _runs():
    return random_scenarios(6, base=fl.Scenario(duration=1.0), seed=7)


@pytest.fixture(scope="module")
def pristine(tmp_path_factory):
    """A complete store of three batches, its table and its files' bytes."""
    store = tmp_path_factory.mktemp("pristine") / "store"
    done = sw.sweep(_runs(), store, SerialExecutor(), batch_size=2)
    assert done.computed == (0, 1, 2)
    return store, done.table, {p.name: p.read_bytes() for p in store.iterdir()}


@pytest.fixture
def store(tmp_path, pristine):
    copy = tmp_path / "store"
    shutil.copytree(pristine[0], copy)
    return copy


def _same_table(a: pd.DataFrame, b: pd.DataFrame) -> None:
    pd.testing.assert_frame_equal(a, b, check_exact=True)
    for name in a.columns:
        assert a[name].to_numpy().tobytes() == b[name].to_numpy().tobytes(), name


def _frame(store, k=TAMPERED) -> pd.DataFrame:
    return pq.read_table(store / sw.batch_name(k)).to_pandas()


def _put(store, frame, k=TAMPERED) -> None:
    pq.write_table(pa.Table.from_pandas(frame, preserve_index=False), store / sw.batch_name(k))


def _manifest(store) -> dict:
    return json.loads((store / sw.MANIFEST).read_text())


def _put_manifest(store, data) -> None:
    (store / sw.MANIFEST).write_text(json.dumps(data))


def _records(manifest) -> dict:
    """Each batch's record, its schema's columns in place of their index."""
    return {k: r | {"schema": manifest["schemas"][r["schema"]]} for k, r in manifest["batches"].items()}


# --- tampered batches: computed again, one warning line each ------------------------------------

#: What a changed value is said to be: the checksum differs, nothing else.
VALUE = (
    r"its checksum differs from the recorded one \(its columns, rows and runs as recorded: a value differs\)"
)


def _a_value(store):
    f = _frame(store)
    f.loc[0, "steady_state_error_1"] = np.nextafter(f.loc[0, "steady_state_error_1"], np.inf)  # one ulp
    _put(store, f)


def _a_flag(store):
    f = _frame(store)
    f.loc[1, "saturated"] = not f.loc[1, "saturated"]
    _put(store, f)


def _dropped_column(store):
    _put(store, _frame(store).drop(columns="saturated"))


def _extra_column(store):
    _put(store, _frame(store).assign(bonus=1.0))


def _only_run(store):
    _put(store, _frame(store)[["run"]])


def _another_batch_renumbered(store):
    _put(store, _frame(store, 0).assign(run=[2, 3]))


def _another_batch_as_is(store):
    shutil.copyfile(store / sw.batch_name(0), store / sw.batch_name(TAMPERED))


def _a_column_retyped(store):
    _put(store, _frame(store).astype({"saturated": str}))


def _columns_reordered(store):
    f = _frame(store)
    _put(store, f[[*f.columns[::-1]]])


def _a_row_dropped(store):
    _put(store, _frame(store).iloc[:1])


def _a_row_added(store):
    f = _frame(store)
    _put(store, pd.concat([f, f.iloc[[-1]].assign(run=4)], ignore_index=True))


def _rows_swapped(store):
    _put(store, _frame(store).iloc[::-1])


def _truncated(store):
    path = store / sw.batch_name(TAMPERED)
    path.write_bytes(path.read_bytes()[:-100])


def _garbage(store):
    (store / sw.batch_name(TAMPERED)).write_bytes(b"not a batch")


def _empty(store):
    (store / sw.batch_name(TAMPERED)).write_bytes(b"")


def _huge(store):
    (store / sw.batch_name(TAMPERED)).write_bytes(b"\0" * (5 << 20))


def _a_dangling_link(store):
    path = store / sw.batch_name(TAMPERED)
    path.unlink()
    path.symlink_to(store / "nowhere.parquet")


def _unrecorded(store):
    data = _manifest(store)
    del data["batches"][str(TAMPERED)]
    _put_manifest(store, data)


def _record_retyped(store):
    data = _manifest(store)
    schema = [[n, "string" if n == "saturated" else t] for n, t in data["schemas"][0]]
    data["schemas"].append(schema)
    data["batches"][str(TAMPERED)]["schema"] = 1
    _put_manifest(store, data)


def _record_checksum(store):
    data = _manifest(store)
    data["batches"][str(TAMPERED)]["sha256"] = "0" * 64
    _put_manifest(store, data)


TAMPERINGS = [
    (_a_value, VALUE),
    (_a_flag, VALUE),
    (_dropped_column, r"\(column 'saturated' missing\)"),
    (_extra_column, r"\(column 'bonus' not recorded\)"),
    (_only_run, r"\(column 'steady_state_error_1' missing, .* missing, .* missing, \.\.\.\)"),
    (_another_batch_renumbered, VALUE),
    (_another_batch_as_is, r"\(its runs are 0, 1; recorded 2-3 in order\)"),
    (_a_column_retyped, r"\(column 'saturated' is (large_)?string, recorded bool\)"),
    (_columns_reordered, r"\(its columns are in another order\)"),
    (_a_row_dropped, r"\(1 rows, recorded 2\)"),
    (_a_row_added, r"\(3 rows, recorded 2\)"),
    (_rows_swapped, r"\(its runs are 3, 2; recorded 2-3 in order\)"),
    (_truncated, r"\(not a Parquet file any more \("),
    (_garbage, r"\(not a Parquet file any more \("),
    (_empty, r"\(not a Parquet file any more \("),
    (_huge, r"it cannot be read as recorded \(5,242,880 bytes, more than the .* a batch may have\)"),
    (_a_dangling_link, r"it cannot be read as recorded \(cannot read the batch"),
    (_unrecorded, r"the manifest.json holds no record of it"),
    (
        _record_retyped,
        r"its record in manifest.json differs from it \(column 'saturated' is bool, recorded",
    ),
    (_record_checksum, VALUE),
]


@pytest.mark.parametrize("tamper, said", TAMPERINGS, ids=[t.__name__.strip("_") for t, _ in TAMPERINGS])
def test_a_tampered_batch_is_computed_again_with_one_warning_line(store, pristine, tamper, said):
    _, table, files = pristine
    tamper(store)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        done = sw.sweep(_runs(), store, SerialExecutor())
    assert [w.category for w in caught] == [sw.BatchRecomputedWarning], [str(w.message) for w in caught]
    message = str(caught[0].message)
    assert "\n" not in message
    assert message.startswith(f"{store / sw.batch_name(TAMPERED)}: computed again, ")
    assert caught[0].filename == __file__  # the warning names the caller's line
    assert re.search(said, message), message
    assert done.computed == (TAMPERED,)
    _same_table(done.table, table)
    assert (store / sw.batch_name(TAMPERED)).read_bytes() == files[sw.batch_name(TAMPERED)]
    assert _records(_manifest(store)) == _records(json.loads(files[sw.MANIFEST]))  # as made
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # and the store is whole again: no warning, nothing to do
        assert sw.sweep(_runs(), store, SerialExecutor()).computed == ()


def test_every_written_batch_is_recorded_with_its_checksum_and_schema(pristine):
    store, table, files = pristine
    data = json.loads(files[sw.MANIFEST])
    assert set(data) == ss.HEADER_KEYS and data["format"] == sw.FORMAT == 2
    assert len(data["schemas"]) == 1
    assert data["schemas"][0] == [[n, str(pa.Table.from_pandas(table).schema.field(n).type)] for n in table]
    for k in range(3):
        record, raw = data["batches"][str(k)], files[sw.batch_name(k)]
        assert set(record) == ss.RECORD_KEYS
        assert record["sha256"] == hashlib.sha256(raw).hexdigest() and record["bytes"] == len(raw)
        assert record["rows"] == 2 and record["runs"] == [2 * k, 2 * k + 1] and record["schema"] == 0


def test_a_batch_recorded_but_never_written_is_computed_silently(store, pristine):
    """A process killed between a batch's record and its file: nothing was tampered with."""
    (store / sw.batch_name(TAMPERED)).unlink()
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        done = sw.sweep(_runs(), store, SerialExecutor())
    assert done.computed == (TAMPERED,)
    _same_table(done.table, pristine[1])


def test_a_folder_in_a_batchs_place_is_refused_in_one_line(store):
    (store / sw.batch_name(TAMPERED)).unlink()
    (store / sw.batch_name(TAMPERED)).mkdir()
    with pytest.warns(sw.BatchRecomputedWarning, match="not a regular file"):
        with pytest.raises(ValueError, match="is a folder, not a file") as info:
            sw.sweep(_runs(), store, SerialExecutor())
    assert "\n" not in str(info.value)


def test_a_keyed_store_of_the_older_format_is_replaced(tmp_path, monkeypatch):
    runs = _runs()[:2]
    new = sw.keyed_store(tmp_path, runs, "study")
    monkeypatch.setattr(sw, "FORMAT", 1)
    assert sw.keyed_store(tmp_path, runs, "study") != new  # the format is part of the key


# --- malformed manifests: one line, always a ValueError -------------------------------------------


def _edit(change):
    def text(store):
        data = _manifest(store)
        change(data)
        return json.dumps(data)

    return text


def _set(key, value):
    return _edit(lambda d: d.__setitem__(key, value))


def _drop(key):
    return _edit(lambda d: d.pop(key))


def _set_record(key, value):
    return _edit(lambda d: d["batches"]["1"].__setitem__(key, value))


def _drop_record(key):
    return _edit(lambda d: d["batches"]["1"].pop(key))


def _deep_in(key):
    def text(store):
        data = _manifest(store)
        data[key] = "DEEP"
        return json.dumps(data).replace('"DEEP"', "[" * DEEP + "]" * DEEP)

    return text


def _raw(text):
    return lambda store: text


MALFORMED = {
    "deeply nested list": (_raw("[" * DEEP + "]" * DEEP), r"\(nested too deep\)"),
    "deeply nested object": (_raw('{"a":' * DEEP + "1" + "}" * DEEP), r"\(nested too deep\)"),
    "deeply nested batches": (_deep_in("batches"), r"\(nested too deep\)"),
    "deeply nested format": (_deep_in("format"), r"\(nested too deep\)"),
    "nested batches": (
        _set("batches", json.loads("[" * SHALLOW + "]" * SHALLOW)),
        r"\(batches must be an object, got a list\)",
    ),
    "nested runs": (
        _set("runs", json.loads("[" * SHALLOW + "]" * SHALLOW)),
        r"\(runs must be a positive integer, got a list\)",
    ),
    "format true": (_set("format", True), r"\(format must be a positive integer, got True \(bool\)\)"),
    "format 2.0": (_set("format", 2.0), r"\(format must be a positive integer, got 2.0\)"),
    "format text": (_set("format", "2"), r"\(format must be a positive integer, got '2' \(str\)\)"),
    "format 0": (_set("format", 0), r"\(format must be a positive integer, got 0\)"),
    "format 1": (_set("format", 1), r"a sweep store of format 1; this code reads 2: use another store"),
    "runs true": (_set("runs", True), r"\(runs must be a positive integer, got True \(bool\)\)"),
    "runs 6.0": (_set("runs", 6.0), r"\(runs must be a positive integer, got 6.0\)"),
    "batch_size false": (_set("batch_size", False), r"\(batch_size must be a positive integer, got False"),
    "batch_size 0": (_set("batch_size", 0), r"\(batch_size must be a positive integer, got 0\)"),
    "scenarios short": (_set("scenarios", "abc"), r"\(scenarios must be 64 hexadecimal digits"),
    "code a number": (_set("code", 7), r"\(code must be 64 hexadecimal digits, got 7\)"),
    "reduce empty": (_set("reduce", ""), r"\(reduce must be a name"),
    "reduce null": (_set("reduce", None), r"\(reduce must be a name, got None"),
    "unknown key": (_set("extra\n\x1b[31m", 1), r"unknown extra \\x1b\[31m\)"),
    "schemas an object": (_set("schemas", {}), r"\(schemas must be a list, got a dict\)"),
    "schemas of text": (_set("schemas", ["run"]), r"\(schemas\[0\] must be a list of distinct"),
    "schema of a bool": (_set("schemas", [[["run", True]]]), r"\(schemas\[0\] must be a list of distinct"),
    "schema without run": (_set("schemas", [[["value", "double"]]]), r"the first \['run', 'int64'\]"),
    "schema of run as text": (_set("schemas", [[["run", "string"]]]), r"the first \['run', 'int64'\]"),
    "schema twice a name": (
        _set("schemas", [[["run", "int64"], ["run", "double"]]]),
        r"\(schemas\[0\] must be a list of distinct",
    ),
    "batch not a number": (_edit(lambda d: d["batches"].update(x={})), r"numbered 0-2, got 'x' \(str\)\)"),
    "batch 01": (_edit(lambda d: d["batches"].update({"01": {}})), r"numbered 0-2, got '01'"),
    "batch -1": (_edit(lambda d: d["batches"].update({"-1": {}})), r"numbered 0-2, got '-1'"),
    "batch 3": (_edit(lambda d: d["batches"].update({"3": {}})), r"numbered 0-2, got '3'"),
    "record a list": (_edit(lambda d: d["batches"].update({"1": []})), r"batches\[1\] must be an object"),
    "record unknown key": (_set_record("note", 1), r"batches\[1\] must hold .*: unknown note\)"),
    "sha256 a number": (_set_record("sha256", 1), r"batches\[1\].sha256 must be 64 hexadecimal digits"),
    "sha256 upper case": (
        _edit(lambda d: d["batches"]["1"].update(sha256=d["batches"]["1"]["sha256"].upper())),
        r"batches\[1\].sha256 must be 64 hexadecimal digits",
    ),
    "bytes true": (_set_record("bytes", True), r"batches\[1\].bytes must be a positive integer, got True"),
    "bytes 0": (_set_record("bytes", 0), r"batches\[1\].bytes must be a positive integer, got 0"),
    "rows true": (_set_record("rows", True), r"batches\[1\].rows must be 2\)"),
    "rows 3": (_set_record("rows", 3), r"batches\[1\].rows must be 2\)"),
    "runs of another batch": (_set_record("runs", [0, 1]), r"batches\[1\].runs must be \[2, 3\]\)"),
    "runs as floats": (_set_record("runs", [2.0, 3.0]), r"batches\[1\].runs must be \[2, 3\]\)"),
    "runs nested": (_set_record("runs", [[2], 3]), r"batches\[1\].runs must be \[2, 3\]\)"),
    "schema past the schemas": (_set_record("schema", 1), r"batches\[1\].schema is not one of the schemas"),
    "schema false": (_set_record("schema", False), r"batches\[1\].schema must be an integer >= 0"),
    "a key twice": (
        lambda store: (store / sw.MANIFEST).read_text().replace('"format":2', '"format":2,"format":2'),
        r"\(the key 'format' given twice\)",
    ),
    "NaN": (_raw('{"format": NaN}'), r"\(NaN is not JSON\)"),
    "a list": (_raw("[]"), r"\(the manifest must be an object, got a list\)"),
    "a number": (_raw("2"), r"\(the manifest must be an object, got 2\)"),
    "null": (_raw("null"), r"\(the manifest must be an object, got None"),
    "not JSON": (_raw("{not json"), r"damaged sweep manifest \(Expecting property name"),
    "not text": (lambda store: b"{\xff}", r"damaged sweep manifest \('utf-8' codec can't decode"),
    "empty": (_raw(""), r"damaged sweep manifest \(Expecting value"),
    **{
        f"missing {key}": (_drop(key), rf"\(the manifest must hold .*: missing {key}\)")
        for key in sorted(ss.HEADER_KEYS - {"format"})
    },
    "missing format": (_drop("format"), r"\(the manifest must hold .*: missing format\)"),
    **{
        f"record missing {key}": (_drop_record(key), rf"\(batches\[1\] must hold .*: missing {key}\)")
        for key in sorted(ss.RECORD_KEYS)
    },
}


@pytest.mark.parametrize("case", MALFORMED)
def test_a_malformed_manifest_is_refused_in_one_line(store, pristine, case):
    make, pattern = MALFORMED[case]
    text = make(store)
    (store / sw.MANIFEST).write_bytes(text if isinstance(text, bytes) else text.encode())
    with pytest.raises(ValueError, match=pattern) as info:  # a ValueError, no other type
        sw.sweep(_runs(), store, SerialExecutor())
    message = str(info.value)
    assert "\n" not in message and len(message) < 400, message
    assert message.startswith(f"{store / sw.MANIFEST}: ")
    assert {p.name: p.read_bytes() for p in store.iterdir() if p.name != sw.MANIFEST} == {
        name: data for name, data in pristine[2].items() if name != sw.MANIFEST
    }  # nothing written
