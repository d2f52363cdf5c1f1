"""The package's import graph: no cycles, and no private name used across modules.

Every module of ``formation_lib`` is read as source (``ast``, nothing imported), with its
imports at the top and inside functions alike, relative ones resolved. A module's edges are
the modules it names; the parent packages that Python imports on the way are not edges (every
module would otherwise depend on ``formation_lib/__init__``, which imports most of them).

A private name is one with a leading underscore that is not a dunder. ``from .. import
_validate`` is allowed: ``_validate`` is a module private to the package, shared by its
modules; what it defines without an underscore is its public face. What is refused is a
module reaching into another's private names, ``from ..batch import _run_chunk`` or
``jit._package_stamp()``.
"""

import ast
import re
from pathlib import Path

import formation_lib

ROOT = Path(formation_lib.__file__).parent
PACKAGE = "formation_lib"


def _module_name(path: Path) -> str:
    parts = (PACKAGE, *path.relative_to(ROOT).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


#: {module name: its source file}, every module of the package.
MODULES = {_module_name(p): p for p in sorted(ROOT.rglob("*.py"))}


def _is_private(name: str) -> bool:
    return name.startswith("_") and not (name.startswith("__") and name.endswith("__"))


def _package_of(module: str) -> str:
    return module if MODULES[module].name == "__init__.py" else module.rpartition(".")[0]


def _resolve(module: str, node: ast.ImportFrom) -> str:
    """The absolute name of the module ``from ... import`` reads from."""
    if not node.level:
        return node.module or ""
    base = _package_of(module).split(".")
    base = base[: len(base) - (node.level - 1)]
    return ".".join(base + ([node.module] if node.module else []))


def _imports(module: str):
    """``(target module, imported name or None, bound alias, line)`` of every import of ``module``."""
    tree = ast.parse(MODULES[module].read_text(), filename=str(MODULES[module]))
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                if alias.name == PACKAGE or alias.name.startswith(PACKAGE + "."):
                    yield alias.name, None, alias.asname, node.lineno
        elif isinstance(node, ast.ImportFrom):
            source = _resolve(module, node)
            if source == PACKAGE or source.startswith(PACKAGE + "."):
                for alias in node.names:
                    yield source, alias.name, alias.asname or alias.name, node.lineno


def _edges(module: str) -> dict[str, int]:
    """``{module imported: first line}`` of ``module``'s imports within the package."""
    out: dict[str, int] = {}
    for source, name, _, line in _imports(module):
        target = f"{source}.{name}" if name and f"{source}.{name}" in MODULES else source
        if target in MODULES and target != module:
            out.setdefault(target, line)
    return out


GRAPH = {m: _edges(m) for m in MODULES}


def _cycles(graph: dict[str, dict[str, int]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan), each sorted."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in graph[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                found.append(sorted(component))

    for v in graph:
        if v not in index:
            visit(v)
    return found


def _describe(component: list[str]) -> str:
    inside = set(component)
    return "; ".join(
        f"{m} -> {t} (line {line})" for m in component for t, line in GRAPH[m].items() if t in inside
    )


def test_the_walk_sees_the_package():
    """The test reads what it claims to: model, studies and view modules, and their imports."""
    for name in ("formation_lib.batch", "formation_lib.studies.sweep", "formation_lib.view.plotting"):
        assert name in MODULES
    assert "formation_lib.parameters" in GRAPH["formation_lib.batch"]
    assert "formation_lib._validate" in GRAPH["formation_lib.studies.sweep"]  # `from .. import _validate`


def test_cycle_finder_finds_a_cycle():
    graph = {"a": {"b": 1}, "b": {"c": 1}, "c": {"a": 1}, "d": {"a": 1}}
    assert _cycles(graph) == [["a", "b", "c"]]


#: Cycles known and not yet fixed, each with why (none today: ``__version__`` lives in a leaf
#: module that the package and ``logs`` both import). A fixed one must leave too.
KNOWN_CYCLES: dict[tuple, str] = {}


def test_no_import_cycle():
    cycles = [c for c in _cycles(GRAPH) if tuple(c) not in KNOWN_CYCLES]
    assert not cycles, "import cycles: " + " | ".join(_describe(c) for c in cycles)


def test_the_known_cycles_are_still_there():
    """A known cycle that is gone must leave :data:`KNOWN_CYCLES` too."""
    fixed = set(KNOWN_CYCLES) - {tuple(c) for c in _cycles(GRAPH)}
    assert not fixed, f"fixed, remove from KNOWN_CYCLES: {sorted(fixed)}"


def _private_uses(module: str) -> list[str]:
    """Where ``module`` imports or reads a private name of another module of the package."""
    found = []
    aliases = {}  # local name bound to a package module: {name: module}
    for source, name, bound, line in _imports(module):
        if name is None:  # `import formation_lib.x as y`
            if bound:
                aliases[bound] = source
            continue
        target = f"{source}.{name}"
        if target in MODULES:  # a module of the package (a private one included, see the notes)
            aliases[bound] = target
        elif _is_private(name):
            found.append(f"{module}:{line} imports {name} from {source}")
    tree = ast.parse(MODULES[module].read_text())
    for node in ast.walk(tree):
        if (
            isinstance(node, ast.Attribute)
            and isinstance(node.value, ast.Name)
            and node.value.id in aliases
            and _is_private(node.attr)
            and aliases[node.value.id] != module
        ):
            found.append(f"{module}:{node.lineno} reads {aliases[node.value.id]}.{node.attr}")
    return found


def test_no_private_name_across_modules():
    found = [use for m in MODULES for use in _private_uses(m)]
    assert not found, "private names used across modules:\n" + "\n".join(found)


#: The layers, lowest first: the model (every top-level module), the presentation
#: (``view``), the studies beyond the paper (``studies``, which draw with ``view``), and the
#: commands and course builders on top. A module imports its own layer or those below it.
LAYERS = {"view": 1, "studies": 2, "course": 3, "formation_lib.cli": 3, "formation_lib.__main__": 3}


def _layer(module: str) -> int:
    parts = module.split(".")
    return LAYERS.get(module, LAYERS.get(parts[1], 0) if len(parts) > 1 else 0)


def test_the_model_is_below_the_view_and_the_view_below_the_studies():
    upward = [
        f"{m} -> {t} (line {line})"
        for m, edges in GRAPH.items()
        for t, line in edges.items()
        if _layer(t) > _layer(m)
    ]
    assert not upward, "imports from a higher layer:\n" + "\n".join(upward)
    assert _layer("formation_lib.view.interactive") == 1 and _layer("formation_lib.studies") == 2
    assert _layer("formation_lib.world") == 0 and _layer("formation_lib.cli") == 3


def test_no_mode_name_is_compared_outside_the_modes_table():
    """A detection mode's meaning is asked of the scenario (``Scenario.detects``, ``pooled``) or
    of ``parameters.MODE_TABLE``; no module compares a mode's name, only parameters defines them."""
    from formation_lib.parameters import MODES

    names = "|".join(MODES)
    compared = re.compile(rf"""(==|!=)\s*["']({names})["']|["']({names})["']\s*(==|!=)""")
    found = [
        f"{path.relative_to(ROOT)}:{n}: {line.strip()}"
        for module, path in MODULES.items()
        if module != "formation_lib.parameters"
        for n, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1)
        if compared.search(line)
    ]
    assert not found, "mode names compared: " + " | ".join(found)
