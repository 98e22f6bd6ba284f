"""The import graph keeps the layers of ARCHITECTURE.md: a module imports only from its own
layer or the layers below, peers (scene and motion, train and eval) do not import each
other, and no modules import each other in a circle. Every import counts, lazy ones inside
functions and ``TYPE_CHECKING`` ones included."""

from __future__ import annotations

import ast
from pathlib import Path

import humanise

PACKAGE = Path(humanise.__file__).parent

# low to high; modules of one rank are peers and must not import each other
LAYERS: list[set[str]] = [
    {"errors"}, {"io_utils", "cache", "version", "versioned", "extras"},
    {"geometry"}, {"body"}, {"scene", "motion"}, {"data", "export"}, {"synth"}, {"model"},
    {"train", "eval"}, {"inbetween"}, {"viz"}, {"demo"}, {"cli"}, {"__main__", ""},
]
RANK = {layer: rank for rank, layers in enumerate(LAYERS) for layer in layers}


def module_name(path: Path) -> str:
    parts = ["humanise", *path.relative_to(PACKAGE).with_suffix("").parts]
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def import_graph() -> dict[str, set[str]]:
    """Each module's imports of other humanise modules (``from X import name`` counts as
    ``X.name`` when that is a module, else as ``X``)."""
    modules = {module_name(path): path for path in PACKAGE.rglob("*.py")}
    graph: dict[str, set[str]] = {name: set() for name in modules}
    for name, path in modules.items():
        package = name if path.name == "__init__.py" else name.rpartition(".")[0]
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            if isinstance(node, ast.Import):
                targets = [alias.name for alias in node.names]
            elif isinstance(node, ast.ImportFrom):
                base = node.module or ""
                if node.level:
                    anchor = package.split(".")[:len(package.split(".")) - node.level + 1]
                    base = ".".join([*anchor, *([base] if base else [])])
                targets = [f"{base}.{a.name}" if f"{base}.{a.name}" in modules else base
                           for a in node.names]
            else:
                continue
            graph[name].update(t for t in targets if t in modules and t != name)
    return graph


def layer(module: str) -> str:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else ""


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found: list[list[str]] = []

    def visit(node: str) -> None:
        index[node] = low[node] = len(index)
        stack.append(node)
        on_stack.add(node)
        for other in sorted(graph[node]):
            if other not in index:
                visit(other)
                low[node] = min(low[node], low[other])
            elif other in on_stack:
                low[node] = min(low[node], index[other])
        if low[node] == index[node]:
            component = []
            while True:
                member = stack.pop()
                on_stack.discard(member)
                component.append(member)
                if member == node:
                    break
            if len(component) > 1:
                found.append(sorted(component))

    for node in sorted(graph):
        if node not in index:
            visit(node)
    return found


def test_every_module_has_a_layer():
    assert {layer(m) for m in import_graph()} <= set(RANK)


def test_no_import_from_a_higher_layer_or_a_peer():
    bad = [f"{a} -> {b}" for a, targets in import_graph().items() for b in sorted(targets)
           if layer(a) != layer(b) and RANK[layer(b)] >= RANK[layer(a)]]
    assert bad == []


def test_no_import_cycles():
    assert cycles(import_graph()) == []


def test_the_walk_sees_every_kind_of_import():
    # the graph is not vacuous: known edges of each kind are in it
    graph = import_graph()
    assert "humanise.data.checkpoint" in graph["humanise.model.generator"]  # in a method
    assert "humanise.errors" in graph["humanise.io_utils"]  # at the top
    assert "humanise.synth.placement" in graph["humanise.synth.actions.walk"]  # TYPE_CHECKING
    assert "humanise.body" in graph["humanise.model.generator"]  # from humanise import body


def test_cycles_finds_a_circle():
    assert cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
    assert cycles({"a": {"b"}, "b": set()}) == []


def test_no_function_in_the_model_training_or_evaluation_is_over_80_lines():
    long = []
    for layer in ("model", "train", "eval"):
        for path in sorted((PACKAGE / layer).rglob("*.py")):
            for node in ast.walk(ast.parse(path.read_text(), str(path))):
                if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                    lines = (node.end_lineno or node.lineno) - node.lineno + 1
                    if lines > 80:
                        long.append(f"{path.relative_to(PACKAGE)}:{node.name} ({lines})")
    assert not long, "split these: " + ", ".join(long)
