"""A choice is a row: a new enclosing method, and a new sensor model, are one kernel and one
registry row each, in the module that owns the idea, and nothing else.

On a copy of the package, ``enclosing.py`` gets one kernel and one row of ``METHODS``
("box": the circle about the points' bounding box), and ``sensing.py`` one kernel and one
row of ``SENSOR_MODELS`` ("short": the ideal beam cut at 0.2 m). No other file is touched.
The copy, compiled with a fresh cache, runs the new method in all three detection modes and
in a cluttered world, and the new sensor likewise; what each run logged shows the new row
was the one that ran.
"""

import json
import os
import subprocess
import sys

import pytest
from test_one_model import _copy, _env

#: What a contributor writes for a new enclosing method, and where, in enclosing.py: a kernel
#: (a circle, angle 0, a = b, about the middle of the points' bounding box, through its
#: corners), and a row at the end of METHODS.
METHOD_KERNEL = (
    "#: The enclosing methods, one row each",
    '''@kernel
def box_method(x, y, n, eps, out, ws):
    """The "box" row (a test's): the circle about the bounding box of the points, through its corners."""
    lo_x, hi_x, lo_y, hi_y = x[0], x[0], y[0], y[0]
    for q in range(n):
        lo_x, hi_x = min(lo_x, x[q]), max(hi_x, x[q])
        lo_y, hi_y = min(lo_y, y[q]), max(hi_y, y[q])
    r = 0.5 * math.hypot(hi_x - lo_x, hi_y - lo_y)
    out[0], out[1], out[2], out[3], out[4] = 0.5 * (lo_x + hi_x), 0.5 * (lo_y + hi_y), r, r, 0.0


''',
)
METHOD_ROW = (
    "\n    )\n}\n#: The methods' names",
    '\n        EnclosingMethod("box", box_method, True, "circle about its bounding box"),',
)

#: And for a new sensor model, in sensing.py: a kernel (the ideal beam, lost beyond 0.2 m) and
#: a row at the end of SENSOR_MODELS.
SENSOR_KERNEL = (
    "class SensorModel(NamedTuple):",
    '''@kernel
def short_reading(ranges, rng):
    """The "short" row (a test's): the exact range, lost beyond 0.2 m."""
    r = ranges.reshape(-1)
    for q in range(r.shape[0]):
        if r[q] > 0.2:
            r[q] = np.nan


''',
)
SENSOR_ROW = ("\n}\n_DRAWS", '\n    "short": SensorModel(short_reading, False, "the exact beam, to 0.2 m"),')


PROBE = r"""
import json, warnings
import numpy as np
import formation_lib as f
from formation_lib.parameters import DetectionParams, SensorParams
from formation_lib.scenarios import cluttered_worlds
warnings.simplefilter("ignore")
out = {"compiled": f.COMPILED, "file": f.__file__}
world = cluttered_worlds(1)[0]
for mode in ("exact", "separate", "cooperative"):
    for what, change in (("box", {"detection": DetectionParams(method="box")}),
                         ("short", {"sensors": SensorParams(model="short")})):
        for clutter in (False, True):
            sc = f.scenarios.paper(mode, duration=10.0, **change)
            if clutter:
                sc = sc.replace(world=world)
            r = f.simulate(sc)
            ell = r.ellipse.reshape(-1, 5)
            ell = ell[np.isfinite(ell[:, 0])]
            out[f"{what}-{mode}-{clutter}"] = {
                "detected": int(len(ell)),
                "circles": bool(len(ell) and np.all(ell[:, 4] == 0.0) and np.all(ell[:, 2] == ell[:, 3])),
                "hits": int(r.hits.sum()),
                "seen": int((r.hits > 0).sum()),
                "objects": 0 if r.detected is None else int(sum(len(e) for e in r.detected.ellipses)),
            }
ideal = f.simulate(f.scenarios.paper("cooperative", duration=10.0))
out["ideal-hits"] = int(ideal.hits.sum())
print(json.dumps(out))
"""


def _insert(path, before, text):
    """``text`` inserted in ``path`` just before the one place ``before`` stands."""
    source = path.read_text()
    assert source.count(before) == 1, f"{before!r} must stand once in {path.name}"
    path.write_text(source.replace(before, text + before))


def _add_rows(root):
    """One kernel and one registry row in each registry's module; no other file changes."""
    enclosing, sensing = root / "formation_lib" / "enclosing.py", root / "formation_lib" / "sensing.py"
    for before, text in (METHOD_KERNEL, METHOD_ROW):
        _insert(enclosing, before, text)
    for before, text in (SENSOR_KERNEL, SENSOR_ROW):
        _insert(sensing, before, text)


@pytest.fixture(scope="module")
def copy_run(tmp_path_factory):
    root = _copy(tmp_path_factory.mktemp("registries"))
    _add_rows(root)
    env = _env(PYTHONPATH=str(root), NUMBA_CACHE_DIR=str(root / "cache"))
    proc = subprocess.run(
        [sys.executable, "-c", PROBE], env=env, cwd=root, capture_output=True, text=True, timeout=1800
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    result = json.loads(proc.stdout.strip().splitlines()[-1])
    assert result["compiled"] and os.path.dirname(result["file"]).startswith(str(root))
    return result


@pytest.mark.parametrize("clutter", [False, True])
@pytest.mark.parametrize("mode", ["separate", "cooperative"])
def test_a_new_enclosing_method_is_one_kernel_and_one_row(copy_run, mode, clutter):
    run = copy_run[f"box-{mode}-{clutter}"]
    assert run["detected"] > 100  # robot-samples that used a detected ellipse
    assert run["circles"]  # every one of them the new row's: a circle, angle 0
    if clutter:
        assert run["objects"] >= 1  # and the obstacles were segmented beside it


@pytest.mark.parametrize("clutter", [False, True])
def test_the_new_method_runs_in_exact_mode(copy_run, clutter):
    """Exact mode uses no detection: the run completes and logs none."""
    assert copy_run[f"box-exact-{clutter}"]["detected"] == 0


@pytest.mark.parametrize("clutter", [False, True])
@pytest.mark.parametrize("mode", ["exact", "separate", "cooperative"])
def test_a_new_sensor_model_is_one_kernel_and_one_row(copy_run, mode, clutter):
    run = copy_run[f"short-{mode}-{clutter}"]
    if mode != "exact":  # the robots read their sensors, and see the leader within 0.2 m
        assert run["seen"] > 0
    if mode == "cooperative" and not clutter:
        # cut at 0.2 m the beams return fewer readings than the ideal 0.30 m beam does
        assert 0 < run["hits"] < copy_run["ideal-hits"]
