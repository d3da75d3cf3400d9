"""cosim is layered without import cycles (issue 17): fmu -> loop -> scenarios -> the studies ->
cli. Every import between its modules counts, top-level or inside a function."""

import ast
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[1] / "cosim"


def imports(path: Path) -> set:
    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom) and node.level == 1:
            found.update([node.module.split(".")[0]] if node.module else [a.name for a in node.names])
        elif isinstance(node, ast.ImportFrom) and (node.module or "").startswith("cosim."):
            found.add(node.module.split(".")[1])
        elif isinstance(node, ast.Import):
            found.update(a.name.split(".")[1] for a in node.names if a.name.startswith("cosim."))
    return found - {path.stem}


def graph() -> dict:
    return {p.stem: imports(p) for p in PACKAGE.glob("*.py")}


def cycle(g: dict):
    """One import cycle as a list of modules, or None."""
    state = {}

    def visit(m, path):
        state[m] = "open"
        for n in sorted(g.get(m, ())):
            if state.get(n) == "open":
                return path[path.index(n):] + [n]
            if n in g and n not in state:
                found = visit(n, path + [n])
                if found:
                    return found
        state[m] = "done"
        return None

    for m in sorted(g):
        if m not in state:
            found = visit(m, [m])
            if found:
                return found
    return None


def test_cosim_has_no_import_cycle():
    assert cycle(graph()) is None, " -> ".join(cycle(graph()))


def test_the_walker_finds_a_cycle():
    assert cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]
    assert cycle({"a": {"b"}, "b": set()}) is None


def test_the_layers_point_down():
    g = graph()
    assert g["fmu"] == set() and g["loop"] == {"fmu"}
    assert "study" not in g["scenarios"] | g["baselines"] | g["sensing"] | g["identify"]
    assert "cli" not in set().union(*(v for k, v in g.items() if k not in ("__main__",)))
