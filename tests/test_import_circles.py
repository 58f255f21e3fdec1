"""No import circle inside ``thesislib``: module-level and function-level imports alike.

A circle that works because one side imports inside a function is still a knot a reader only
finds by running into it; each pair is split by what each module owns instead.
"""

import ast
from pathlib import Path

import thesislib

ROOT = Path(thesislib.__file__).resolve().parent


def _modules() -> dict[str, tuple[Path, bool]]:
    out = {}
    for f in ROOT.rglob("*.py"):
        parts = list(f.relative_to(ROOT.parent).with_suffix("").parts)
        is_pkg = parts[-1] == "__init__"
        out[".".join(parts[:-1] if is_pkg else parts)] = (f, is_pkg)
    return out


def import_graph() -> dict[str, set[str]]:
    """``{module: modules of thesislib it imports}``, every import statement of the module
    (inside functions too); ``from pkg import name`` counts as importing ``pkg.name`` when
    that is a module, else ``pkg``."""
    mods = _modules()
    graph = {}
    for mod, (path, is_pkg) in mods.items():
        base = mod.split(".") if is_pkg else mod.split(".")[:-1]
        targets = set()
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Import):
                for alias in node.names:
                    name = alias.name
                    while name.startswith("thesislib") and name not in mods:
                        name = name.rpartition(".")[0]
                    if name in mods:
                        targets.add(name)
            elif isinstance(node, ast.ImportFrom):
                if node.level:
                    pkg = base[: len(base) - node.level + 1]
                    target = ".".join(pkg + ([node.module] if node.module else []))
                elif (node.module or "").startswith("thesislib"):
                    target = node.module
                else:
                    continue
                for alias in node.names:
                    sub = f"{target}.{alias.name}"
                    targets.add(sub if sub in mods else target)
        targets.discard(mod)
        graph[mod] = {t for t in targets if t in mods}
    return graph


def circles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan)."""
    index, low, stack, on, out = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in sorted(graph.get(v, ())):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def test_the_graph_sees_function_level_imports():
    # the checker itself: a circle closed inside a function is found
    graph = import_graph()
    assert "thesislib.runner.timings" in graph["thesislib.runner.report"]
    assert "thesislib.viz.recording.rrd" in graph["thesislib.viz.recording.gait"]
    knot = {"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}
    assert circles(knot) == [["a", "b", "c"]]


def test_no_import_circle_inside_thesislib():
    found = circles(import_graph())
    assert not found, "import circles: " + "; ".join(" <-> ".join(c) for c in found)
