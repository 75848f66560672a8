"""The package's seams: every module of biped/ imports, no module imports
another's private names, and the imports between modules go one way (no circle, counting
the imports inside functions and under TYPE_CHECKING: a circle is a circle however it is
hidden).  From the source's syntax tree, and one import of each module: a few seconds."""

from __future__ import annotations

import ast
import importlib
import importlib.util
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "biped"


def _modules() -> dict[str, Path]:
    out = {}
    for p in sorted(PACKAGE.rglob("*.py")):
        parts = list(p.relative_to(ROOT).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = p
    return out


MODULES = _modules()


def _imports(name: str, path: Path) -> list[tuple[str, str | None, int]]:
    """(module imported, the name taken from it or None, line) for each biped import."""
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    out = []
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            out += [(a.name, None, node.lineno) for a in node.names if a.name in MODULES]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[:len(package.split(".")) - node.level + 1]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            if target not in MODULES:
                continue
            for a in node.names:
                sub = f"{target}.{a.name}"
                # `from biped.gait import cache` imports a module, not a name of the package
                out.append((sub, None, node.lineno) if sub in MODULES else
                           (target, a.name, node.lineno))
    return out


GRAPH = {m: _imports(m, p) for m, p in MODULES.items()}


def _cycles(edges: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    found: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in sorted(edges[v]):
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
                found.append(sorted(comp))

    for v in sorted(edges):
        if v not in index:
            visit(v)
    return found


def test_the_finder_sees_a_circle_and_the_imports_inside_functions():
    # the checks below are only as good as what they can see: a made-up circle of three
    assert _cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
    assert _cycles({"a": {"b"}, "b": set()}) == []
    # and the parse finds the imports of a real module, those inside a function too
    taken = {(m, n) for m, n, _ in GRAPH["biped.gait.limits"]}
    assert ("biped.gait.body", "Body") in taken  # at the top
    assert ("biped.servo.mapping", "ServoMap") in taken  # in config_limits
    # a name is judged by what it is called where it is defined, not by its alias here
    assert ("biped.protocol.packets", "MAX_ID") in {(m, n) for m, n, _ in
                                                    GRAPH["biped.bus.ping"]}


def test_no_module_imports_another_modules_private_names():
    bad = [f"{m} line {line}: {n} from {target}"
           for m, imports in GRAPH.items() for target, n, line in imports
           if n is not None and n.startswith("_") and not n.startswith("__")
           and target != m]
    assert not bad, "private names imported:\n" + "\n".join(bad)


def test_the_imports_between_modules_go_one_way():
    edges = {m: {t for t, _, _ in imports if t != m} for m, imports in GRAPH.items()}
    circles = _cycles(edges)
    assert not circles, "import circles: " + "; ".join(" <-> ".join(c) for c in circles)


def test_every_module_imports():
    # optional dependencies are imported where used, but for the simulated robot's modules,
    # which need MuJoCo (the sim extra) and say so where it is absent; biped/__main__ runs
    # the command line
    from biped.sim import SimUnavailable

    for name in MODULES:
        if name.endswith("__main__"):
            continue
        try:
            importlib.import_module(name)
        except SimUnavailable:
            absent = importlib.util.find_spec("mujoco") is None
            assert name.startswith("biped.sim.") and absent, name


def test_the_gait_package_reads_in_its_order():
    """Each module of biped.gait imports only modules before it in the documented order
    (biped.gait.READING_ORDER), but for the one seam the package names: the track asks
    moodgait for a mood's parameters."""
    from biped.gait import READING_ORDER

    gait = sorted(m.rpartition(".")[2] for m in MODULES if m.startswith("biped.gait."))
    assert sorted(READING_ORDER) == gait
    rank = {f"biped.gait.{m}": i for i, m in enumerate(READING_ORDER)}
    late = sorted(f"{m} imports {t}" for m, imports in GRAPH.items() if m in rank
                  for t, _, _ in imports if t in rank and rank[t] > rank[m])
    assert late == ["biped.gait.track imports biped.gait.moodgait"]
