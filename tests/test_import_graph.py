"""The packages import one another without a cycle: every import of every source file, at any
level of the file (a function's, a ``TYPE_CHECKING`` block's), read from the source."""

import ast
from pathlib import Path

import networkx as nx

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("hexapod_envs", "agents", "benchmarks")


def source_modules() -> dict[str, Path]:
    """Every module of the packages by dotted name (a package by its own name)."""
    modules = {}
    for package in PACKAGES:
        for path in (ROOT / package).rglob("*.py"):
            parts = path.relative_to(ROOT).with_suffix("").parts
            modules[".".join(parts[:-1] if parts[-1] == "__init__" else parts)] = path
    return modules


def imported(name: str, path: Path, modules: dict[str, Path]) -> set[str]:
    """The modules of ``modules`` that module ``name`` (at ``path``) imports."""
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    targets = []
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            targets += [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                parent = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join([*parent, base] if base else parent)
            for alias in node.names:  # `from a import b`: the module a.b, or a name of a
                submodule = f"{base}.{alias.name}"
                targets.append(submodule if submodule in modules else base)
    found = set()
    for target in targets:
        while target and target not in modules:  # `import a.b.c` of a name: its module
            target = target.rpartition(".")[0]
        if target and target != name:
            found.add(target)
    return found


def import_graph() -> nx.DiGraph:
    modules = source_modules()
    graph = nx.DiGraph()
    for name, path in modules.items():
        graph.add_node(name)
        graph.add_edges_from((name, target) for target in imported(name, path, modules))
    return graph


def test_the_graph_sees_imports_at_every_level():
    graph = import_graph()
    assert {"agents.registry", "agents.episodes"} <= set(graph.successors("agents.base"))
    report = set(graph.successors("benchmarks.throughput.report"))
    assert {"benchmarks.throughput.body_rows", "benchmarks.throughput.kinematic_rows"} <= report
    assert len(graph) > 100


def test_no_import_cycle_in_the_packages():
    cycles = [" -> ".join(cycle) for cycle in nx.simple_cycles(import_graph())]
    assert cycles == []
