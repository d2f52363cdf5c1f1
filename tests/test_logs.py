"""Logs: one file, one commit point; damage reported in one line naming the file.

Every step of a write is interrupted in turn (an exception, and a SIGKILL of a writing
process): at every instant the earlier log or the new one loads, whole.
"""

import hashlib
import json
import os
import signal
import stat
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest

from formation_lib import Scenario, scenarios, simulate
from formation_lib import files as files_module
from formation_lib.cli import main
from formation_lib.files import TEMP_SUFFIX, atomic_write
from formation_lib.logs import FORMAT_VERSION, HEADER, _meta_digest, load_log, write_log


@pytest.fixture(scope="module")
def logged_run():
    sc = scenarios.paper("cooperative", duration=1.0, seed=7)
    return sc, simulate(sc, warn=False).to_dataframe()


@pytest.fixture
def log_path(tmp_path, logged_run):
    sc, frame = logged_run
    return write_log(frame, sc, tmp_path / "run.csv", {"note": 1.5})


def test_a_log_reads_back_into_the_same_frame_and_parameters(log_path, logged_run):
    sc, frame = logged_run
    log = load_log(log_path)
    pd.testing.assert_frame_equal(log.frame, frame, check_exact=True)
    assert log.scenario == sc and log.meta["summary"] == {"note": 1.5}
    assert list(log.frame.dtypes.astype(str)) == list(frame.dtypes.astype(str))
    assert log_path.read_bytes().startswith(HEADER)
    plain = pd.read_csv(log_path, skiprows=1)  # the CSV below the header reads without the library
    assert list(plain.columns) == list(frame.columns) and len(plain) == len(frame)


def split(path):
    raw = path.read_bytes()
    end = raw.index(b"\n")
    return json.loads(raw[len(HEADER) : end]), raw[end + 1 :]


def rewrite(path, change_meta=None, change_csv=None, reseal=False):
    """Edit the header and/or the CSV; ``reseal``: fix both checksums, as a careful editor would."""
    meta, data = split(path)
    if change_csv:
        data = change_csv(data)
    if change_meta:
        change_meta(meta)
    if reseal:
        meta["csv_sha256"] = hashlib.sha256(data).hexdigest()
        meta["meta_sha256"] = _meta_digest(meta)
    path.write_bytes(HEADER + json.dumps(meta).encode() + b"\n" + data)


def nested(depth):
    return "[" * depth + "]" * depth


DAMAGE = {
    "truncated": (
        lambda p: p.write_bytes(p.read_bytes()[:-100]),
        r"run\.csv: contents differ .*truncated or edited",
    ),
    "edited": (
        lambda p: rewrite(p, change_csv=lambda d: d.replace(b"0.", b"1.", 1)),
        r"run\.csv: contents differ .*truncated or edited",
    ),
    "no-log": (lambda p: p.unlink(), r"run\.csv: cannot read the log \(No such file"),
    "no-header": (lambda p: p.write_bytes(b"t,robot\n0.0,0\n"), r"run\.csv: a log of an older format"),
    "not-a-log": (lambda p: p.write_bytes(b"hello\n"), r"run\.csv: not a formation-lab log"),
    "empty": (lambda p: p.write_bytes(b""), r"run\.csv: no header line"),
    "bad-json": (lambda p: p.write_bytes(HEADER + b"{\n1\n"), r"run\.csv: the header is not valid JSON"),
    "not-utf8": (lambda p: p.write_bytes(HEADER + b"\xff\xfe\n"), r"run\.csv: the header is not UTF-8"),
    "deep": (
        lambda p: p.write_bytes(HEADER + nested(100_000).encode() + b"\n"),
        r"run\.csv: the header is nested too deeply",
    ),
    "missing-field": (
        lambda p: rewrite(p, lambda m: m.pop("rows")),
        r"run\.csv: the header lacks \['rows'\]",
    ),
    "wrong-type": (lambda p: rewrite(p, lambda m: m.update(rows="10")), r"'rows' must be a JSON int"),
    "old-format": (
        lambda p: rewrite(p, lambda m: m.update(format_version=2)),
        rf"log format version 2, expected {FORMAT_VERSION}",
    ),
    "bad-columns": (
        lambda p: rewrite(p, lambda m: m.update(columns=[1, 2])),
        r"'columns' must be a list of \[name",
    ),
    "exotic-dtype": (
        lambda p: rewrite(p, lambda m: m["columns"][0].__setitem__(1, "datetime64[ns, UTC]"), reseal=True),
        r"run\.csv: column types \['datetime64\[ns, UTC\]'\] are not among a log's",
    ),
    "edited-parameters": (
        lambda p: rewrite(p, lambda m: m["scenario"]["controller"].update(sigma=0.07)),
        r"run\.csv: the header differs from its own checksum \(edited\)",
    ),
    "invalid-parameters": (
        lambda p: rewrite(p, lambda m: m["scenario"]["controller"].update(sigma=-1.0), reseal=True),
        r"run\.csv: invalid scenario: sigma must be > 0",
    ),
    "deep-parameters": (
        lambda p: rewrite(
            p, lambda m: m["scenario"].update(initial_guess=json.loads(nested(900))), reseal=True
        ),
        r"run\.csv: invalid scenario",
    ),
    "rows": (
        lambda p: rewrite(p, change_csv=lambda d: d[: d.rstrip(b"\n").rfind(b"\n") + 1], reseal=True),
        r"run\.csv: \d+ rows, the header records \d+",
    ),
    "renamed-column": (
        lambda p: rewrite(p, change_csv=lambda d: d.replace(b"t,robot,", b"time,robot,", 1), reseal=True),
        r"run\.csv: columns \['time', .*differ from the header's",
    ),
    "unparsable": (
        lambda p: rewrite(p, change_csv=lambda d: d.replace(b"\n0.0,0,", b"\n0.0,zero,", 1), reseal=True),
        r"run\.csv: cannot parse the log",
    ),
}


@pytest.mark.parametrize("case", list(DAMAGE))
def test_a_damaged_log_is_reported_in_one_line(log_path, case):
    damage, match = DAMAGE[case]
    damage(log_path)
    with pytest.raises(ValueError, match=match) as caught:
        load_log(log_path)
    assert "\n" not in str(caught.value)


def test_folders_devices_pipes_and_huge_files_are_refused(tmp_path, monkeypatch):
    (tmp_path / "dir.csv").mkdir()
    with pytest.raises(ValueError, match=r"dir\.csv: not a regular file"):
        load_log(tmp_path / "dir.csv")
    os.mkfifo(tmp_path / "pipe.csv")
    with pytest.raises(ValueError, match=r"pipe\.csv: not a regular file"):  # and no hang
        load_log(tmp_path / "pipe.csv")
    os.symlink("/dev/zero", tmp_path / "zero.csv")
    with pytest.raises(ValueError, match=r"zero\.csv: not a regular file"):
        load_log(tmp_path / "zero.csv")
    import formation_lib.logs as logs

    big = tmp_path / "big.csv"
    big.write_bytes(b"#" * 2000)
    monkeypatch.setattr(logs, "MAX_LOG_BYTES", 1000)
    with pytest.raises(ValueError, match=r"big\.csv: 2,000 bytes, more than the 1,000 a log may have"):
        load_log(big)


@pytest.mark.parametrize(
    "frame, match",
    [
        ("frame", r"frame must be a DataFrame, got str"),
        (pd.DataFrame(), r"frame must have at least one column"),
        (pd.DataFrame({0: [0.0]}), r"frame column names must be strings"),
        (pd.DataFrame([[1.0, 2.0]], columns=["a", "a"]), r"frame column names must be unique, got \['a'\]"),
        (pd.DataFrame({"": [0.0]}), r"frame column names must be non-empty printable text"),
        (pd.DataFrame({"a\nb": [0.0]}), r"frame column names must be non-empty printable text"),
        (pd.DataFrame({"when": pd.to_datetime(["2012-01-01"])}), r"column 'when' has type datetime64"),
        (pd.DataFrame({"for": pd.to_timedelta(["1s"])}), r"column 'for' has type timedelta64"),
        (pd.DataFrame({"name": ["x"]}), r"column 'name' has type (object|str)"),
    ],
)
def test_write_log_refuses_frames_it_could_not_read_back(tmp_path, frame, match):
    with pytest.raises(ValueError, match=match):
        write_log(frame, Scenario(), tmp_path / "x.csv")
    assert not list(tmp_path.iterdir())


def test_write_log_checks_path_and_summary(tmp_path, logged_run):
    sc, frame = logged_run
    with pytest.raises(ValueError, match=r"log path must end in \.csv"):
        write_log(frame, sc, tmp_path / "run.txt")
    with pytest.raises(ValueError, match=r"path must be a file path \(str or pathlib\.Path\), got 5"):
        write_log(frame, sc, 5)
    with pytest.raises(ValueError, match=r"log folder does not exist"):
        write_log(frame, sc, tmp_path / "missing" / "run.csv")
    with pytest.raises(ValueError, match=r"summary must hold JSON-ready, finite values only"):
        write_log(frame, sc, tmp_path / "run.csv", {"when": object()})
    with pytest.raises(ValueError, match=r"summary must hold JSON-ready, finite values only"):
        write_log(frame, sc, tmp_path / "run.csv", {"error": float("nan")})  # JSON has no NaN
    with pytest.raises(ValueError, match=r"summary must be a dict, got list"):
        write_log(frame, sc, tmp_path / "run.csv", [1, 2])
    (tmp_path / "taken.csv").mkdir()
    with pytest.raises(ValueError, match=r"taken\.csv' is a folder"):
        write_log(frame, sc, tmp_path / "taken.csv")
    with pytest.raises(ValueError, match=r"path must be a file path"):
        load_log(None)
    assert [p.name for p in tmp_path.iterdir()] == ["taken.csv"]  # nothing written by a refused call


def test_a_long_legal_name_is_written(tmp_path, logged_run):
    sc, frame = logged_run
    path = write_log(frame, sc, tmp_path / ("r" * 248 + ".csv"))  # 252 characters: legal
    assert len(load_log(path).frame) == len(frame)


#: The steps of a write, in order: the call interrupted in each case.
STEPS = [
    ("open", "os.open"),
    ("write", "os.write"),
    ("mode", "os.fchmod"),
    ("flush", "os.fsync"),
    ("commit", "os.replace"),
]


@pytest.mark.parametrize("step", [name for name, _ in STEPS])
def test_an_interrupted_write_leaves_the_old_log(tmp_path, logged_run, monkeypatch, step):
    """An exception at any step of a write (the disk full, a Ctrl-C) leaves the earlier log as it
    was, whole, and no temporary file; a system call's failure is a one-line ValueError naming
    the log."""
    sc, frame = logged_run
    path = write_log(frame.iloc[:10], sc, tmp_path / "run.csv")
    before = {p.name: p.read_bytes() for p in tmp_path.iterdir()}
    target = dict(STEPS)[step]

    def fail(*args, **kwargs):
        raise KeyboardInterrupt if step == "commit" else OSError(28, "No space left on device")

    monkeypatch.setattr(files_module.os, target.split(".")[1], fail)
    if step == "commit":
        with pytest.raises(KeyboardInterrupt):
            write_log(frame, sc, path)
    else:
        where = ": cannot create a file in its folder (" if step == "open" else " ("
        tail = ")" if step == "open" else "); it is as it was"
        with pytest.raises(ValueError) as caught:
            write_log(frame, sc, path)
        assert str(caught.value) == f"cannot write {str(path)!r}{where}No space left on device{tail}"
    monkeypatch.undo()
    after = {p.name: p.read_bytes() for p in tmp_path.iterdir()}
    assert after == before  # same files (no temporary one), same bytes
    assert len(load_log(path).frame) == 10


KILLER = """
import os, signal, sys
import formation_lib.files as files
from formation_lib import scenarios, simulate
from formation_lib.logs import write_log
step = sys.argv[2]
real = {"flush": files.os.fsync, "commit": files.os.replace, "folder": files._fsync_folder}[step]
def kill(*args):
    if step == "folder":
        real(*args)  # the rename is done: killed before the folder is flushed
    os.kill(os.getpid(), signal.SIGKILL)
if step == "folder":
    files._fsync_folder = kill
else:
    setattr(files.os, {"flush": "fsync", "commit": "replace"}[step], kill)
sc = scenarios.paper("cooperative", duration=2.0)
write_log(simulate(sc, warn=False).to_dataframe(), sc, sys.argv[1])
"""


@pytest.mark.parametrize("step", ["flush", "commit", "folder"])
def test_a_killed_writer_leaves_a_log_that_loads_and_the_next_write_cleans_up(tmp_path, logged_run, step):
    sc, frame = logged_run
    path = write_log(frame.iloc[:10], sc, tmp_path / "run.csv")
    p = subprocess.run([sys.executable, "-c", KILLER, str(path), step], capture_output=True)
    assert p.returncode == -signal.SIGKILL
    rows = len(load_log(path).frame)  # the old log or the new one, whole
    assert rows == (10 if step != "folder" else 2 * 201)
    stale = [q for q in tmp_path.iterdir() if q.name.endswith(TEMP_SUFFIX)]
    assert len(stale) == (1 if step != "folder" else 0)
    write_log(frame, sc, tmp_path / "other.csv")  # the next write to the folder removes it
    assert not [q for q in tmp_path.iterdir() if q.name.endswith(TEMP_SUFFIX)]


def test_new_files_follow_the_umask_and_an_overwrite_keeps_the_mode(tmp_path):
    old = os.umask(0o022)
    try:
        a = atomic_write(tmp_path / "a.md", b"x")
        assert stat.S_IMODE(a.stat().st_mode) == 0o644
        os.chmod(a, 0o640)
        atomic_write(a, b"y")
        assert stat.S_IMODE(a.stat().st_mode) == 0o640 and a.read_bytes() == b"y"
    finally:
        os.umask(old)


def test_a_symlink_is_replaced_not_written_through(tmp_path):
    elsewhere = tmp_path / "elsewhere.md"
    elsewhere.write_bytes(b"keep")
    link = tmp_path / "claims.md"
    os.symlink(elsewhere, link)
    atomic_write(link, b"new")
    assert elsewhere.read_bytes() == b"keep" and not link.is_symlink() and link.read_bytes() == b"new"


def test_show_prints_what_a_log_holds_safely(tmp_path, logged_run, capsys):
    sc, frame = logged_run
    path = write_log(frame, sc, tmp_path / "run.csv", {"note\x1b[31m": "red\x1b[0m\nline"})
    assert main(["show", str(path)]) == 0
    out = capsys.readouterr().out
    assert "\x1b" not in out and "\\x1b[31m" in out and len(out.splitlines()) == 2
    assert np.isclose(load_log(path).frame["t"].max(), 1.0)


KINDS = "must be one of 'circle', 'rectangle', 'polygon'"


@pytest.mark.parametrize(
    "kind, shown",
    [(["circle"], "['circle'] (list)"), ({}, "{} (dict)"), (None, "None (NoneType)"), (1, "1 (int)")],
    ids=["list", "dict", "null", "number"],
)
def test_a_crafted_obstacle_in_a_resealed_log_is_one_line_from_show(log_path, capsys, kind, shown):
    """An obstacle's type of another JSON type in a log's world, both checksums recomputed (as
    anyone can): ``load_log`` and ``show`` answer in one line naming the field."""
    obstacle = {"type": kind, "x": 0.0, "y": 0.0, "radius": 1.0}
    rewrite(log_path, lambda m: m["scenario"]["world"].update(obstacles=[obstacle]), reseal=True)
    message = f"{log_path}: invalid scenario: scenario.world.obstacles[0].type {KINDS}; got {shown}"
    with pytest.raises(ValueError) as caught:
        load_log(log_path)
    assert str(caught.value) == message
    assert main(["show", str(log_path)]) == 2
    assert capsys.readouterr().err == f"formation-lab: error: {message}\n"


def test_a_crafted_world_version_in_a_resealed_log_is_refused(log_path):
    rewrite(log_path, lambda m: m["scenario"]["world"].update(version=1.0), reseal=True)
    with pytest.raises(ValueError) as caught:
        load_log(log_path)
    assert (
        str(caught.value)
        == f"{log_path}: invalid scenario: scenario.world.version must be a JSON integer, got 1.0"
    )


def test_writing_into_a_folder_that_takes_no_files_is_one_line(logged_run):
    if not os.path.isdir("/proc/self"):
        pytest.skip("no /proc here")
    sc, frame = logged_run
    with pytest.raises(ValueError) as caught:
        write_log(frame.iloc[:3], sc, "/proc/x.csv")
    assert str(caught.value) == (
        "cannot write '/proc/x.csv': cannot create a file in its folder (No such file or directory)"
    )


BIG_LOG = """
import os, resource, sys
from formation_lib.logs import load_log
big, small, slack = sys.argv[1], sys.argv[2], int(sys.argv[3])
load_log(small)  # every module and parser loaded before the limit is set
vm = next(int(line.split()[1]) * 1024 for line in open("/proc/self/status") if line.startswith("VmSize:"))
limit = vm + os.path.getsize(big) + slack
resource.setrlimit(resource.RLIMIT_AS, (limit, limit))
print(len(load_log(big).frame))
"""


def synthetic_log(path, rows: int) -> int:
    """A log of one float64 column and ``rows`` rows, written in blocks (never held whole)."""
    write_log(pd.DataFrame({"x": [0.5]}), Scenario(duration=0.01), path)
    meta, _ = split(path)
    block = b"0.12345678901234567\n" * 100_000
    sha = hashlib.sha256(b"x\n")
    for _ in range(rows // 100_000):
        sha.update(block)
    meta.update(rows=rows // 100_000 * 100_000, csv_sha256=sha.hexdigest())
    meta["meta_sha256"] = _meta_digest(meta)
    with open(path, "wb") as out:
        out.write(HEADER + json.dumps(meta).encode() + b"\nx\n")
        for _ in range(rows // 100_000):
            out.write(block)
    return meta["rows"]


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc/self/status")
def test_a_large_log_loads_in_its_own_size_of_memory_plus_a_bounded_buffer(tmp_path):
    """A 120 MB log loads with the address space limited to what the process held before, plus
    the log's size, plus 64 MiB: the file is streamed through bounded buffers, never held whole
    (reading it whole, then copying its CSV, needs twice its size; a buffer of MAX_LOG_BYTES,
    1 GiB)."""
    big, small = tmp_path / "big.csv", tmp_path / "small.csv"
    rows = synthetic_log(big, 6_000_000)
    synthetic_log(small, 100_000)
    assert big.stat().st_size > 120_000_000
    slack = 64 << 20  # [bytes] the bounded part: buffers of the checksum and of the CSV parser
    p = subprocess.run([sys.executable, "-c", BIG_LOG, str(big), str(small), str(slack)], capture_output=True)
    assert p.returncode == 0, p.stderr.decode()[-500:]
    assert p.stdout.decode().split() == [str(rows)]
