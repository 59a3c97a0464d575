"""The import rule of heavylift's subpackages, checked by reading every module's imports (ast).

Layers, lowest first; a module may import its own subpackage and any lower layer, never a higher
one (docs/architecture.md states the same map):

    exceptions (and the package root)  <  io  <  robots  <  core  <  scenario  <  sim
    <  analysis  <  reports  <  studies  <  cli

So the core (the paper's controller) never imports the plant, the scenario reader, the studies, the
reports or the CLI; nothing imports the CLI. Imports inside functions count as well.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

SRC = Path(__file__).parent.parent / "src" / "heavylift"
LAYERS = ["exceptions", "io", "robots", "core", "scenario", "sim", "analysis", "reports", "studies", "cli"]
RANK = {name: i for i, name in enumerate(LAYERS)}


def layer(module: str) -> str:
    """The layer of dotted module ``module`` (``heavylift.core.loop`` → ``core``)."""
    parts = module.split(".")
    if len(parts) == 1 or not ((SRC / parts[1]).is_dir() or (SRC / f"{parts[1]}.py").is_file()):
        return "exceptions"  # the package root (``from heavylift import __version__``): a leaf
    return parts[1]


def module_name(path: Path) -> str:
    rel = path.relative_to(SRC.parent).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def imported(tree: ast.AST, here: str) -> list[tuple[int, str]]:
    """Every heavylift module the tree imports, with its line."""
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out += [(node.lineno, a.name) for a in node.names if a.name.split(".")[0] == "heavylift"]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = here.split(".")[: -node.level]
                name = ".".join(base + ([node.module] if node.module else []))
            else:
                name = node.module or ""
            if name.split(".")[0] == "heavylift":
                # `from heavylift import x` imports the submodule x when there is one
                targets = [f"{name}.{a.name}" for a in node.names] if name == "heavylift" else [name]
                out += [(node.lineno, t) for t in targets]
    return out


MODULES = sorted(SRC.rglob("*.py"))


def test_every_module_sits_in_a_known_layer() -> None:
    strays = [module_name(p) for p in MODULES if layer(module_name(p)) not in RANK and module_name(p) != "heavylift"]
    assert not strays, f"modules outside the layer map: {strays}"


@pytest.mark.parametrize("path", MODULES, ids=lambda p: module_name(p))
def test_imports_follow_the_layer_rule(path: Path) -> None:
    here = module_name(path)
    mine = RANK[layer(here)] if here != "heavylift" else 0
    bad = [(line, name) for line, name in imported(ast.parse(path.read_text(encoding="utf-8")), here)
           if RANK.get(layer(name), 99) > mine]
    assert not bad, f"{here} imports a higher layer: {bad}"


def test_the_rule_catches_an_upward_import() -> None:
    tree = ast.parse("def f():\n    from heavylift.sim.runner import run_scenario\n")
    names = [name for _, name in imported(tree, "heavylift.core.loop")]
    assert names == ["heavylift.sim.runner"] and RANK[layer(names[0])] > RANK["core"]


@pytest.mark.parametrize("path", MODULES, ids=lambda p: module_name(p))
def test_no_private_name_is_imported_across_modules(path: Path) -> None:
    """A leading underscore means "this module's own": another module importing it is a hidden coupling."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    private = [(node.lineno, alias.name) for node in ast.walk(tree) if isinstance(node, ast.ImportFrom)
               and (node.module or "").startswith("heavylift") for alias in node.names
               if alias.name.startswith("_") and not alias.name.startswith("__")]
    assert not private, f"{module_name(path)} imports private names of other modules: {private}"


def module_exists(name: str) -> bool:
    """``name`` is a module or package of src/heavylift."""
    rel = Path(*name.split(".")[1:]) if "." in name else Path()
    return (SRC / rel).with_suffix(".py").is_file() or (SRC / rel / "__init__.py").is_file()


def dependencies(path: Path) -> set[str]:
    """The heavylift modules ``path`` imports (at the top or inside a function), ``from pkg import
    name`` counted as the submodule ``pkg.name`` where there is one, else as ``pkg``."""
    here, out = module_name(path), set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            out |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom):
            base = here.split(".")[: -node.level] if node.level else []
            pkg = ".".join(base + ([node.module] if node.module else []))
            out |= {f"{pkg}.{a.name}" if module_exists(f"{pkg}.{a.name}") else pkg for a in node.names}
    return {name for name in out if name.split(".")[0] == "heavylift" and name != here and module_exists(name)}


def import_cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan): each an import circle."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    cycles: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        for w in sorted(graph.get(v, ())):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                cycles.append(sorted(component))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return cycles


def test_no_import_circle_in_src() -> None:
    """No two modules of src/ import each other, directly or round a longer loop (a lazy import
    inside a function counts: it hides the circle from the interpreter, not from the design)."""
    graph = {module_name(p): dependencies(p) for p in MODULES}
    assert not import_cycles(graph), f"import circles: {import_cycles(graph)}"


def test_the_circle_finder_finds_a_three_module_loop_and_not_a_chain() -> None:
    assert import_cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
    assert import_cycles({"a": {"b"}, "b": {"c"}, "c": set()}) == []


# The core's own floors, lowest first (docs/architecture.md): the paper's parts build on each other in
# this order, and a module may import its own floor or a lower one. The control loop sits on top.
CORE_FLOORS = [("checks", "constants", "smoothing"), ("tasks",), ("model",), ("estimation",), ("planning",),
               ("control",), ("safety",), ("loop", "recorder", "robot_interface")]
CORE_RANK = {name: i for i, names in enumerate(CORE_FLOORS) for name in names}


def core_floor(module: str) -> str | None:
    """The core floor of ``module`` (``heavylift.core.control.qp.kernel`` → ``control``), or None."""
    parts = module.split(".")
    return parts[2] if len(parts) > 2 and parts[:2] == ["heavylift", "core"] else None


def test_every_core_module_sits_on_a_known_floor() -> None:
    strays = [module_name(p) for p in MODULES if core_floor(module_name(p)) not in (None, *CORE_RANK)]
    assert not strays, f"core modules outside the floor map: {strays}"


@pytest.mark.parametrize("path", [p for p in MODULES if core_floor(module_name(p))], ids=lambda p: module_name(p))
def test_core_imports_go_down_the_floors(path: Path) -> None:
    here = module_name(path)
    mine = CORE_RANK[core_floor(here) or ""]
    bad = [(line, name) for line, name in imported(ast.parse(path.read_text(encoding="utf-8")), here)
           if core_floor(name) and CORE_RANK.get(core_floor(name) or "", 99) > mine]
    assert not bad, f"{here} imports a higher core floor: {bad}"
