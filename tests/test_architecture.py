"""The layer picture of docs/architecture.md, checked on the source: no import cycle, no import up
the layers, numba only inside beekin._kernels, and _kernels importing nothing else of beekin."""

import ast
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src"
PACKAGE = SRC / "beekin"

# Lowest first: a module may import its own level or any level below it.
LAYERS = [
    ["beekin.exceptions", "beekin._version", "beekin._lazy"],
    ["beekin._optional"],
    ["beekin._validate", "beekin.orientation", "beekin._files", "beekin._cluster"],
    ["beekin.robot"],
    ["beekin._kernels"],
    ["beekin.kinematics", "beekin._seeding"],
    ["beekin.scene"],
    ["beekin.problem", "beekin.result", "beekin.targets", "beekin.goals"],
    ["beekin.solvers"],
    ["beekin.multi", "beekin.batch", "beekin.path", "beekin.planning", "beekin.targets_io", "beekin.goal_search",
     "beekin.goal_families"],
    ["beekin.ik"],
    ["beekin.api"],
    ["beekin.stats", "beekin.plotting", "beekin.viewer"],
    ["beekin.experiments"],
    ["beekin.cli", "beekin.__main__", "beekin"],
]


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(SRC).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _imports(path: Path) -> set[str]:
    """Every beekin module `path` imports, anywhere in the file (lazy imports included)."""
    name = _module_name(path)
    package = name if path.name == "__init__.py" else name.rsplit(".", 1)[0]
    found = set()
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names if alias.name.split(".")[0] == "beekin")
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[: len(base) - (node.level - 1)]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            if target.split(".")[0] != "beekin":
                continue
            for alias in node.names:  # `from . import x` names a module when x is one
                candidate = f"{target}.{alias.name}"
                found.add(candidate if _is_module(candidate) else target)
    found.discard(name)
    return found


def _is_module(dotted: str) -> bool:
    path = SRC.joinpath(*dotted.split("."))
    return path.with_suffix(".py").exists() or (path / "__init__.py").exists()


def _layer(module: str) -> int:
    best, level = -1, None
    for i, prefixes in enumerate(LAYERS):
        for prefix in prefixes:
            if (module == prefix or module.startswith(prefix + ".")) and len(prefix) > best:
                best, level = len(prefix), i
    assert level is not None, f"{module} is in no layer of docs/architecture.md"
    return level


MODULES = {_module_name(p): p for p in PACKAGE.rglob("*.py")}
GRAPH = {name: _imports(path) for name, path in MODULES.items()}


def test_every_module_has_a_layer():
    for name in MODULES:
        _layer(name)


@pytest.mark.parametrize("name", sorted(MODULES))
def test_no_import_goes_up_the_layers(name):
    if name in ("beekin", "beekin.__main__"):
        return
    mine = _layer(name)
    upward = sorted(m for m in GRAPH[name] if _layer(m) > mine)
    assert not upward, f"{name} (layer {mine}) imports {upward}"


def test_no_import_cycle():
    """Depth-first search over module-level and lazy imports; package __init__ files re-exporting
    their own modules are not edges back into the package."""
    edges = {name: {m for m in targets if m in MODULES and not name.startswith(m + ".")}
             for name, targets in GRAPH.items()}
    state, stack = {}, []

    def visit(node):
        state[node] = "open"
        stack.append(node)
        for nxt in sorted(edges[node]):
            if state.get(nxt) == "open":
                cycle = stack[stack.index(nxt):] + [nxt]
                pytest.fail("import cycle: " + " -> ".join(cycle))
            if nxt not in state:
                visit(nxt)
        stack.pop()
        state[node] = "done"

    for node in sorted(edges):
        if node not in state:
            visit(node)


def test_numba_only_in_kernels_and_kernels_import_only_themselves():
    for name, path in MODULES.items():
        text = path.read_text()
        in_kernels = name.startswith("beekin._kernels")
        tree = ast.parse(text)
        roots = {alias.name.split(".")[0] for node in ast.walk(tree) if isinstance(node, ast.Import)
                 for alias in node.names}
        roots |= {(node.module or "").split(".")[0] for node in ast.walk(tree)
                  if isinstance(node, ast.ImportFrom) and not node.level}
        if not in_kernels:
            assert "numba" not in roots, f"{name} imports numba: compiled code belongs in beekin._kernels"
        else:
            allowed = {"numba", "numpy", "math", "typing", "__future__", "time"}
            if name == "beekin._kernels.clock":  # binds the C library's clock_gettime for compiled code
                allowed |= {"ctypes", "llvmlite"}
            assert roots <= allowed, (name, roots)
            assert all(m.startswith("beekin._kernels") for m in GRAPH[name]), (name, GRAPH[name])


def test_no_record_built_by_hand_and_no_solver_probed():
    """Problems are aimed at a target through IKProblem.aimed_at (NamedTuple._replace), never built
    with __new__ or by field index; what a solver can do is declared in solvers/base.py, never probed
    with hasattr / getattr."""
    solver_names = {"instance", "engine", "solver", "analytic"}
    for name, path in MODULES.items():
        tree = ast.parse(path.read_text())
        for node in ast.walk(tree):
            if not isinstance(node, ast.Call):
                continue
            func = node.func
            if isinstance(func, ast.Attribute) and func.attr == "__new__":
                owner = ast.unparse(func.value)
                assert owner not in ("tuple", "ProblemRecord", "IKProblem"), f"{name}: {ast.unparse(node)}"
                if owner == "object" and node.args:
                    assert ast.unparse(node.args[0]) not in ("IKProblem", "ProblemRecord"), f"{name}: {ast.unparse(node)}"
            if isinstance(func, ast.Name) and func.id in ("hasattr", "getattr") and node.args and name != "beekin.solvers.base":
                subject = ast.unparse(node.args[0])
                assert subject.split(".")[-1].lstrip("_") not in solver_names, f"{name} probes a solver: {ast.unparse(node)}"
