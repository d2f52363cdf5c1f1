"""K: where the time of one run of the compiled closed loop goes, phase by phase.

The loop measured is the library's own, not a copy typed beside it: the source of
:func:`formation_lib.closed_loop.closed_loop` and of the phase it calls per robot,
:func:`formation_lib.closed_loop.control`, is read with ``inspect``, and an
``ast.NodeTransformer`` (:class:`Instrument`) wraps every statement inside their loops whose
value is a call of one of the module's kernels (``sense(...)``, ``m = gather(...)``,
``stores = detect(...)``, at any depth) between two reads of the processor's cycle counter
(``llvm.readcyclecounter``)::

    _t = _clock()
    stores = detect(...)
    _tm[0, j] += _clock() - _t
    _tm[1, j] += 1

``j`` the row of that call in the table of phases. One more counter spans the whole loop
over the samples, so that what no phase takes, the loop's own bookkeeping, is the loop's
time minus the phases'. The instrumented ``closed_loop`` calls the instrumented ``control``
(with the counters passed on, inlined as the library inlines it); ``control``'s own
sub-phases (attraction, limit, record, ...) are rows of their own under it. The transformed
source is run in a copy of the module's globals and compiled with the library's options
(``numba.njit(nogil=True, error_model="numpy")``, no cache). Should the library's loop change
shape so that the transform finds no phase call, it raises rather than measure nothing.

:func:`phase_profile` runs a scenario's plan through the library's loop and the instrumented
one in turn, ``runs`` times each (their logs compared bit for bit first: the profile is of the
very run the library makes), and converts cycles to seconds by timing the counter against
``time.perf_counter``. The counters cost a little themselves (``counter_ns``, about a pair
of reads): the instrumented loop is somewhat slower than the library's, both are given.

``python benchmarks/profile.py`` prints the tables of the paper's three modes and of the
cooperative run in a cluttered world (``benchmarks/run.py --only K`` records them).
"""

from __future__ import annotations

import ast
import functools
import inspect
import os
import statistics
import textwrap
import time

import numba
import numpy as np
from llvmlite import ir
from numba.core import cgutils, types
from numba.core.dispatcher import Dispatcher
from numba.extending import intrinsic

from formation_lib import closed_loop as loop_module
from formation_lib import jit, scenarios
from formation_lib.parameters import MODES
from formation_lib.run_plan import guesses_of, leader_motion, new_run, nodes_of, plan_run, world_of

#: The functions instrumented: the loop first, then the phases whose own calls are profiled
#: (each called by the loop; its rows are named ``"control.attraction"``, ...).
PROFILED = (loop_module.closed_loop, loop_module.control)
#: The row of the whole loop over the samples (its calls: one a run).
LOOP = "loop"
#: The name of what the loop (or a profiled phase) spends outside its phases' calls.
OTHER = "other"
#: The options the instrumented loop is compiled with: the library's, without its disk cache.
OPTIONS = {key: value for key, value in jit.OPTIONS.items() if key != "cache"}
#: Counters and clock as the transformed source names them.
COUNTERS, CLOCK, START, WHOLE = "_tm", "_clock", "_t", "_t0"


@intrinsic
def _cycles(typingctx):
    """The processor's cycle counter (``llvm.readcyclecounter``: RDTSC on x86-64)."""

    def codegen(context, builder, signature, args):
        fnty = ir.FunctionType(ir.IntType(64), [])
        fn = cgutils.get_or_insert_function(builder.module, fnty, "llvm.readcyclecounter")
        return builder.call(fn, [])

    return types.int64(), codegen


@numba.njit(nogil=True)
def _now():
    return _cycles()


@numba.njit(nogil=True)
def _counter_pairs(n, tm):
    """``n`` timed empty statements, as the transform writes them: the cost of one counter."""
    for _ in range(n):
        t = _cycles()
        tm[0, 1] += _cycles() - t
        tm[1, 1] += 1
    return tm[0, 1]


class Instrument(ast.NodeTransformer):
    """Wrap every kernel call statement inside the loops of one function with a counter.

    ``kernels`` the names of the module's kernels (a call of anything else is not a phase);
    ``profiled`` the names of the functions being instrumented (a call of one gets the
    counters as its last argument); ``rows`` the table of phases, (function, callee) pairs,
    extended as calls are found; ``root`` whether this is the loop (its loops over the
    samples get the whole-loop counter).
    """

    def __init__(self, kernels, profiled, rows, root):
        self.kernels, self.profiled, self.rows, self.root = kernels, profiled, rows, root
        self.function, self.depth, self.found = None, 0, 0

    def visit_FunctionDef(self, node):
        self.function = node.name
        node.decorator_list = []
        node.args.args.append(ast.arg(arg=COUNTERS))
        loop = self.row(LOOP) if self.root else None
        self.generic_visit(node)
        if self.root:  # the whole loop over the samples: the rows' total
            if not any(isinstance(stmt, ast.For) for stmt in node.body):
                raise ValueError(f"the profile found no loop over the samples in {node.name}")
            body = []
            for stmt in node.body:
                body += self.timed(stmt, loop, WHOLE) if isinstance(stmt, ast.For) else [stmt]
            node.body = body
        return node

    def visit_For(self, node):
        self.depth += 1
        self.generic_visit(node)
        self.depth -= 1
        return node

    visit_While = visit_For

    def row(self, callee):
        key = (self.function, callee) if callee != LOOP else (None, LOOP)
        if key not in self.rows:
            self.rows.append(key)
        return self.rows.index(key)

    def timed(self, stmt, j, start=START):
        before = ast.parse(f"{start} = {CLOCK}()").body
        after = ast.parse(f"{COUNTERS}[0, {j}] += {CLOCK}() - {start}\n{COUNTERS}[1, {j}] += 1").body
        return [*before, stmt, *after]

    def phase_call(self, node):
        call = node.value
        if self.depth == 0 or not isinstance(call, ast.Call) or not isinstance(call.func, ast.Name):
            return node
        name = call.func.id
        if name not in self.kernels:
            return node
        if name in self.profiled:  # a profiled phase: its own counters are ours
            call.args.append(ast.Name(id=COUNTERS, ctx=ast.Load()))
        self.found += 1
        return self.timed(node, self.row(name))

    visit_Expr = visit_Assign = visit_AugAssign = phase_call


def kernels_of(namespace: dict) -> set[str]:
    """The names of ``namespace`` bound to a compiled kernel (numba dispatcher)."""
    return {name for name, value in namespace.items() if isinstance(value, Dispatcher)}


def instrument(functions=PROFILED, module=loop_module):
    """The instrumented source of ``functions`` (the loop first) and its table of rows.

    Returns ``(tree, rows)``: the transformed module AST (line numbers those of the library's
    source) and the rows, ``(function, callee)`` pairs, ``(None, "loop")`` the whole loop.
    Raises ``ValueError`` if a function has no phase call inside a loop, or a profiled phase
    is not called by the functions before it: the library's loop changed shape.
    """
    namespace = vars(module)
    kernels = kernels_of(namespace)
    names = [jit.python_function(fn).__name__ for fn in functions]
    rows, body = [], []
    for index, fn in enumerate(functions):
        py = jit.python_function(fn)
        lines, first = inspect.getsourcelines(py)
        tree = ast.parse(textwrap.dedent("".join(lines)))
        ast.increment_lineno(tree, first - 1)
        transform = Instrument(kernels, set(names), rows, root=index == 0)
        tree = transform.visit(tree)
        if not transform.found:
            raise ValueError(
                f"the profile found no phase call in {module.__name__}.{py.__name__}: no statement inside "
                "its loops is a call of one of the module's kernels (the loop changed shape?); "
                "nothing would be measured"
            )
        body += tree.body
    called = {callee for _, callee in rows}
    for name in names[1:]:
        if name not in called:
            raise ValueError(f"the profile's phase {name} is not called by {names[0]}'s loop any more")
    return ast.fix_missing_locations(ast.Module(body=body, type_ignores=[])), rows


@functools.cache
def compiled(functions=PROFILED, module=loop_module):
    """The instrumented loop, compiled (once a process), and its table of rows."""
    if not jit.COMPILED:
        why = jit.WHY_INTERPRETED
        raise RuntimeError(f"the profile measures the compiled loop; the model runs interpreted ({why})")
    tree, rows = instrument(functions, module)
    namespace = dict(vars(module))
    namespace[CLOCK] = _cycles
    exec(compile(tree, module.__file__, "exec"), namespace)
    for fn in reversed(functions):  # callees first: each is its library self, instrumented
        name = jit.python_function(fn).__name__
        inline = getattr(fn, "targetoptions", {}).get("inline", "never")
        namespace[name] = numba.njit(**OPTIONS, inline=inline)(namespace[name])
    return namespace[jit.python_function(functions[0]).__name__], tuple(rows)


def label(row) -> str:
    """A row's name: the callee for the loop's phases, ``"control.attraction"`` for a phase's."""
    function, callee = row
    root = jit.python_function(PROFILED[0]).__name__
    return callee if function in (None, root) else f"{function}.{callee}"


def plan_of(scenario):
    """The run plan of ``scenario``, built as :func:`formation_lib.simulate` builds it."""
    leader = leader_motion(scenario)
    return plan_run(scenario, leader, nodes_of(scenario, leader), guesses_of(scenario))


def _run(loop, plan, seed, *counters):
    state, stores, objects, log = new_run(plan)
    rng = np.random.default_rng(seed)
    t0 = time.perf_counter()
    loop(plan, world_of(plan), state, stores, objects, rng, log, *counters)
    return time.perf_counter() - t0, log


def logs(scenario):
    """The log tables of ``scenario``'s run by the library's loop and by the instrumented one."""
    loop, rows = compiled()
    plan = plan_of(scenario)
    _, ours = _run(loop, plan, scenario.seed, np.zeros((2, len(rows)), np.int64))
    _, theirs = _run(loop_module.closed_loop, plan, scenario.seed)
    return theirs, ours


def differing(a: np.ndarray, b: np.ndarray) -> list[str]:
    """The fields of two log tables that differ (NaN equal to NaN)."""
    return [
        name
        for name in a.dtype.names
        if not np.array_equal(a[name], b[name], equal_nan=np.issubdtype(a.dtype[name].base, np.inexact))
    ]


def cycles_per_second(rounds=5, seconds=0.05) -> float:
    """The cycle counter's rate, timed against ``time.perf_counter`` (median of ``rounds``)."""
    rates = []
    for _ in range(rounds):
        c0, t0 = _now(), time.perf_counter()
        time.sleep(seconds)
        c1, t1 = _now(), time.perf_counter()
        rates.append((c1 - c0) / (t1 - t0))
    rate = statistics.median(rates)
    if not rate > 0:
        raise RuntimeError("the processor's cycle counter does not count here (llvm.readcyclecounter)")
    return rate


def counter_cycles(n=100_000) -> float:
    """What one counter adds to a phase's figure, in cycles: its two reads and the sums."""
    tm = np.zeros((2, 2), np.int64)
    _counter_pairs(10, tm)
    best = np.inf
    for _ in range(5):
        tm[:] = 0
        c0 = _now()
        _counter_pairs(n, tm)
        best = min(best, (_now() - c0) / n)
    return float(best)


def _stats_ms(seconds) -> dict:
    s = [1e3 * x for x in seconds]
    return {"median": statistics.median(s), "min": min(s), "max": max(s), "n": len(s)}


def phase_profile(scenario, runs: int = 11) -> dict:
    """The per-phase profile of one run of ``scenario``'s compiled closed loop.

    The library's loop and the instrumented one run the same plan and seed ``runs`` times
    each, in turn; their logs are first checked to be equal. Returns a dict:
    ``phases`` {name: {"ms": median, "share": of the counted loop, "calls": a run, "parent":
    the profiled phase it is called from or None}}, ``OTHER`` rows the loop's (and each
    profiled phase's) own time outside its phases' calls; ``loop_ms`` the counted loop's
    median; ``wall_ms`` the library's loop and ``instrumented_wall_ms`` the instrumented one
    (median, min, max, n); ``call_ms`` the instrumented run's time outside its loop over the
    samples (the call: its arguments unboxed, the records taken apart before the loop);
    ``counter_ns`` what one counter costs alone, in a tight loop; ``scenario`` what was run.
    """
    loop, rows = compiled()
    plan = plan_of(scenario)
    names = [label(r) for r in rows]
    tm = np.zeros((2, len(rows)), np.int64)
    _, ours = _run(loop, plan, scenario.seed, tm)  # compiles for the plan's types
    _, theirs = _run(loop_module.closed_loop, plan, scenario.seed)
    bad = differing(theirs, ours)
    if bad:
        raise AssertionError(f"the instrumented loop logs other values than the library's: {bad}")
    wall, instrumented, counted = [], [], []
    for _ in range(runs):
        wall.append(_run(loop_module.closed_loop, plan, scenario.seed)[0])
        tm[:] = 0
        instrumented.append(_run(loop, plan, scenario.seed, tm)[0])
        counted.append(tm.copy())
    rate = cycles_per_second()
    cycles = np.array([c[0] for c in counted], dtype=float)  # (runs, rows)
    calls = np.array([c[1] for c in counted])
    ms = 1e3 / rate
    children = {}  # phase -> the rows of its own calls
    for j, (function, _) in enumerate(rows):
        if function is not None:
            children.setdefault(function, []).append(j)
    root = jit.python_function(PROFILED[0]).__name__
    total = float(np.median(cycles[:, names.index(LOOP)]))
    phases = {}
    for j, (function, callee) in enumerate(rows):
        if callee == LOOP:
            continue
        parent = None if function == root else function
        phases[names[j]] = {
            "ms": float(np.median(cycles[:, j])) * ms,
            "share": float(np.median(cycles[:, j])) / total,
            "calls": int(np.median(calls[:, j])),
            "parent": parent,
        }
    for function, js in children.items():  # what a function spends outside its phases' calls
        whole = names.index(LOOP) if function == root else names.index(function)
        own = np.median(cycles[:, whole] - cycles[:, js].sum(axis=1))
        name = OTHER if function == root else f"{function}.{OTHER}"
        phases[name] = {
            "ms": float(own) * ms,
            "share": float(own) / total,
            "calls": None,
            "parent": None if function == root else function,
        }
    loops = cycles[:, names.index(LOOP)] / rate  # [s] the counted loop of each instrumented run
    return {
        "scenario": {
            "mode": scenario.mode,
            "samples": int(plan.track.leader_pose.shape[0]),
            "robots": int(plan.pose0.shape[0]),
            "obstacles": int(len(plan.obstacles.bounds)),
        },
        "runs": runs,
        "phases": phases,
        "loop_ms": total * ms,
        "call_ms": 1e3 * float(np.median(np.array(instrumented) - loops)),
        "wall_ms": _stats_ms(wall),
        "instrumented_wall_ms": _stats_ms(instrumented),
        "counter_ns": 1e9 * counter_cycles() / rate,
        "cycles_per_second": rate,
    }


def largest(result: dict, n: int = 3) -> list[tuple[str, dict]]:
    """The ``n`` phases of the loop (not a phase's own calls, not "other") that take longest."""
    top = [(k, v) for k, v in result["phases"].items() if v["parent"] is None and k != OTHER and v["calls"]]
    return sorted(top, key=lambda kv: -kv[1]["ms"])[:n]


def _range(s: dict) -> str:
    return f"{s['median']:.1f} ms ({s['min']:.1f}-{s['max']:.1f})"


def markdown(result: dict) -> str:
    """The table of one profile: a row a phase, its calls a run, median ms and share of the loop;
    a profiled phase's own calls under it."""
    sc = result["scenario"]
    world = f"{sc['obstacles']} obstacles" if sc["obstacles"] else "the empty world"
    lines = [
        f"{sc['mode']}, {sc['samples']} samples, {sc['robots']} robots, {world}: the library's loop "
        f"{_range(result['wall_ms'])}, the instrumented copy {_range(result['instrumented_wall_ms'])}; "
        f"medians of {result['runs']} runs; a counter alone costs about {result['counter_ns']:.0f} ns.",
        "",
        "| phase | calls a run | median | share of the loop |",
        "| --- | ---: | ---: | ---: |",
    ]

    def line(name, v, indent=""):
        calls = "" if v["calls"] is None else f"{v['calls']}"
        what = name.rpartition(".")[2]
        if what == OTHER:
            own = f"{v['parent']}'s own code" if v["parent"] else "the loop's own bookkeeping"
            what = f"other: {own}"
        return f"| {indent}{what} | {calls} | {v['ms']:.2f} ms | {100 * v['share']:.0f} % |"

    phases = {k: v for k, v in result["phases"].items() if v["calls"] != 0}  # a phase this run skips
    for name, v in phases.items():
        if v["parent"] is not None or name == OTHER:
            continue
        lines.append(line(name, v))
        for sub, w in phases.items():
            if w["parent"] == name:
                lines.append(line(sub, w, indent="· "))
    lines.append(line(OTHER, phases[OTHER]))
    lines.append(f"| the loop, counted | 1 | {result['loop_ms']:.2f} ms | 100 % |")
    lines.append(f"| outside the loop: the call, its arguments unboxed | 1 | {result['call_ms']:.2f} ms | |")
    return "\n".join(lines)


def profiles(runs: int = 11) -> dict:
    """The profiles K records: the paper's run in each mode, and the cooperative one in the first
    of the obstacle study's cluttered worlds (:func:`formation_lib.scenarios.cluttered_worlds`).

    Returns ``{"profiles": {name: phase_profile}, "load_average_before": ..., "..._after": ...}``.
    """
    before = list(os.getloadavg())
    out = {mode: phase_profile(scenarios.paper(mode), runs) for mode in MODES}
    world = scenarios.cluttered_worlds(1)[0]
    out["cooperative, cluttered"] = phase_profile(scenarios.paper("cooperative", world=world), runs)
    return {"profiles": out, "load_average_before": before, "load_average_after": list(os.getloadavg())}


def document(k: dict) -> str:
    """The tables of :func:`profiles`, one after the other under a bold title, and the load."""
    parts = [f"**{name}**\n\n{markdown(r)}" for name, r in k["profiles"].items()]
    before, after = k["load_average_before"][0], k["load_average_after"][0]
    parts.append(f"Load average (1 min) {before:.1f} before and {after:.1f} after the profiles.")
    return "\n\n".join(parts) + "\n"


if __name__ == "__main__":
    print(document(profiles()))
