"""The package's import graph has no circle: imports follow the arrow (STYLE, habit 1).

The graph is read from the source, never by importing: for every module of the package, each
``import lit_symplan.x`` / ``from lit_symplan.x import y`` / ``from ..x import y`` (a name that
is itself a submodule is an edge to that submodule) is an edge. ``top_level`` keeps only the
imports that run when the module is imported (not those inside functions or methods); the
deep graph keeps every import, since a circle closed by an import inside a function is still
a circle (the helper both sides need belongs on a lower floor). Circles are the strongly
connected components with more than one module (Tarjan).
"""
from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = "lit_symplan"


def modules(root: Path, package: str) -> dict[str, tuple[Path, bool]]:
    """{dotted name: (file, is a package __init__)} for every .py file under root/package."""
    out = {}
    for p in sorted((root / package).rglob("*.py")):
        parts = list(p.relative_to(root).with_suffix("").parts)
        is_pkg = parts[-1] == "__init__"
        out[".".join(parts[:-1] if is_pkg else parts)] = (p, is_pkg)
    return out


def _import_nodes(tree: ast.Module, top_level: bool):
    if not top_level:
        yield from (n for n in ast.walk(tree) if isinstance(n, (ast.Import, ast.ImportFrom)))
        return
    todo = list(tree.body)
    while todo:                     # module body, if/try/with blocks and class bodies; not functions
        n = todo.pop()
        if isinstance(n, (ast.Import, ast.ImportFrom)):
            yield n
        elif not isinstance(n, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda)):
            todo.extend(c for c in ast.iter_child_nodes(n) if isinstance(c, ast.stmt))


def import_graph(root: Path, package: str = PACKAGE, top_level: bool = True) -> dict[str, set[str]]:
    """{module: modules of the package it imports} (see module docstring)."""
    mods = modules(root, package)
    graph: dict[str, set[str]] = {m: set() for m in mods}
    for m, (path, is_pkg) in mods.items():
        for n in _import_nodes(ast.parse(path.read_text(), str(path)), top_level):
            if isinstance(n, ast.Import):
                targets = [a.name for a in n.names]
            else:
                if n.level:
                    base = m.split(".") if is_pkg else m.split(".")[:-1]
                    base = base[:len(base) - (n.level - 1)] + ([n.module] if n.module else [])
                    base = ".".join(base)
                else:
                    base = n.module or ""
                targets = [f"{base}.{a.name}" if f"{base}.{a.name}" in mods else base for a in n.names]
            for t in targets:
                while t and t not in mods and "." in t:        # `import pkg.mod.attr` -> pkg.mod
                    t = t.rsplit(".", 1)[0]
                if t in mods and t != m:
                    graph[m].add(t)
    return graph


def circles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components of more than one node, each sorted (Tarjan, iterative)."""
    index, low, stack, on, out, counter = {}, {}, [], set(), [], [0]
    for root in graph:
        if root in index:
            continue
        work = [(root, iter(sorted(graph[root])))]
        index[root] = low[root] = counter[0]
        counter[0] += 1
        stack.append(root)
        on.add(root)
        while work:
            v, it = work[-1]
            w = next(it, None)
            if w is not None:
                if w not in index:
                    index[w] = low[w] = counter[0]
                    counter[0] += 1
                    stack.append(w)
                    on.add(w)
                    work.append((w, iter(sorted(graph.get(w, ())))))
                elif w in on:
                    low[v] = min(low[v], index[w])
                continue
            work.pop()
            if work:
                low[work[-1][0]] = min(low[work[-1][0]], low[v])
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
    return out


def test_no_circle_at_import_time():
    graph = import_graph(ROOT)
    assert len(graph) > 50 and graph["lit_symplan.geometry.sdf"] >= {"lit_symplan.geometry.scene"}
    assert circles(graph) == []


# eval's own deferred circle is not this test's to police yet; every other subpackage is clean.
DEFERRED_EXEMPT: tuple[str, ...] = ()


def test_no_circle_through_deferred_imports():
    graph = import_graph(ROOT, top_level=False)
    graph = {m: {t for t in ts if not t.startswith(DEFERRED_EXEMPT)}
             for m, ts in graph.items() if not m.startswith(DEFERRED_EXEMPT)}
    assert circles(graph) == []


def _write(root: Path, files: dict[str, str]) -> None:
    for name, text in files.items():
        p = root / name
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_text(text)


@pytest.mark.parametrize("where", ["top", "deferred"])
def test_negative_control_a_synthetic_circle_is_found(tmp_path, where):
    """a -> b -> c -> a, closed at import time or inside a function; d hangs off the circle."""
    closing = ("from .a import f\n" if where == "top" else
               "def g():\n    from .a import f\n    return f\n")
    _write(tmp_path, {"pkg/__init__.py": "", "pkg/a.py": "from . import b\n\ndef f():\n    pass\n",
                      "pkg/b.py": "import pkg.c\n", "pkg/c.py": closing,
                      "pkg/d.py": "from .a import f\n", "pkg/sub/__init__.py": "from ..d import f\n"})
    deep = circles(import_graph(tmp_path, "pkg", top_level=False))
    top = circles(import_graph(tmp_path, "pkg", top_level=True))
    assert deep == [["pkg.a", "pkg.b", "pkg.c"]]
    assert top == (deep if where == "top" else [])
    del_closing = {"pkg/c.py": ""}                   # cut the circle: nothing is found
    _write(tmp_path, del_closing)
    assert circles(import_graph(tmp_path, "pkg", top_level=False)) == []


def _upward(graph) -> list[str]:
    readers = ("lit_symplan.report", "lit_symplan.cli")
    return sorted(f"{m} -> {t}" for m, ts in graph.items() for t in ts
                  if t.startswith("lit_symplan.report") and not m.startswith(readers))


def test_measuring_never_imports_presenting():
    """eval/ (and everything below it) measures and writes results files; report/ reads them. No
    module outside report/ and cli/ imports report/, deferred imports included (negative control:
    a planted edge is found)."""
    graph = import_graph(ROOT, top_level=False)
    assert _upward(graph) == []
    graph["lit_symplan.eval.metrics"].add("lit_symplan.report.table")
    assert _upward(graph) == ["lit_symplan.eval.metrics -> lit_symplan.report.table"]
