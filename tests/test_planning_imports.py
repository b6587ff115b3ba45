"""The modules of ``sonarnav.planning`` import each other one way: no cycle (imports under
``TYPE_CHECKING`` included) and no ``TYPE_CHECKING`` import between them."""

import ast
from pathlib import Path

import grimp

import sonarnav.planning

PACKAGE = "sonarnav.planning"


def planning_imports() -> dict[str, set[str]]:
    """Module → the planning modules it imports (the package ``__init__``, which imports
    every planner to register it, left out)."""
    graph = grimp.build_graph("sonarnav")
    modules = set(graph.find_descendants(PACKAGE))
    return {m: graph.find_modules_directly_imported_by(m) & modules for m in modules}


def find_cycle(edges: dict[str, set[str]]) -> list[str]:
    """One import cycle of ``edges`` as a list of modules, or [] if there is none."""
    state: dict[str, int] = {}        # 1 = on the current path, 2 = done
    path: list[str] = []

    def visit(module: str) -> list[str]:
        state[module] = 1
        path.append(module)
        for imported in sorted(edges[module]):
            if state.get(imported) == 1:
                return [*path[path.index(imported):], imported]
            if imported not in state and (cycle := visit(imported)):
                return cycle
        state[module] = 2
        path.pop()
        return []

    for module in sorted(edges):
        if module not in state and (cycle := visit(module)):
            return cycle
    return []


def test_the_cycle_finder_finds_a_cycle():
    assert find_cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]
    assert find_cycle({"a": {"b"}, "b": set(), "c": {"a", "b"}}) == []


def test_planning_modules_import_each_other_without_a_cycle():
    edges = planning_imports()
    assert {f"{PACKAGE}.records", f"{PACKAGE}.motion", f"{PACKAGE}.vfh_star"} <= set(edges)
    assert find_cycle(edges) == []


def test_no_planning_module_imports_another_only_for_type_checking():
    guarded = {}
    for path in sorted(Path(sonarnav.planning.__file__).parent.glob("*.py")):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.If) and ast.unparse(node.test).endswith("TYPE_CHECKING"):
                guarded[path.stem] = [ast.unparse(i) for i in ast.walk(node)
                                      if isinstance(i, ast.ImportFrom)
                                      and (i.module or "").startswith(PACKAGE)]
    assert "base" in guarded            # base keeps its guarded imports of other packages
    assert {module: found for module, found in guarded.items() if found} == {}
