"""Nothing outside an object reaches its private members (docs/design.md §1.1): every access
``x._name`` in the packages' sources is to the enclosing class's own member (``self._x``,
``cls._x``, or ``other._x`` of a member the class itself defines), and no module imports
another's ``_helper``, but for the few named below, each with its reason."""

import ast
from pathlib import Path

from test_import_graph import ROOT, source_modules

NAMEDTUPLE_API = {"_replace", "_asdict", "_fields", "_make", "_field_defaults"}
"""Public despite the underscore: :func:`collections.namedtuple`'s documented methods."""

ALLOWED = {
    "benchmarks/sweep/executors.py: os._exit": (
        "the standard library's documented way for a pool worker to end without cleanup once "
        "its sweep process is gone; the underscore is the standard library's, not privacy"
    ),
}
"""The allowed violations, by file and expression, with why (at most 2)."""


def is_private(name: str) -> bool:
    return name.startswith("_") and not name.startswith("__") and name not in NAMEDTUPLE_API


def is_self(value: ast.expr) -> bool:
    return isinstance(value, ast.Name) and value.id in ("self", "cls")


def own_members(cls: ast.ClassDef) -> set[str]:
    """The names class ``cls`` itself defines: its body's functions and assignments, and the
    attributes its methods assign on ``self`` or ``cls``."""
    names = set()
    for node in ast.walk(cls):
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef) and node in cls.body:
            names.add(node.name)
        elif isinstance(node, ast.AnnAssign | ast.Assign) and node in cls.body:
            targets = node.targets if isinstance(node, ast.Assign) else [node.target]
            names |= {t.id for t in targets if isinstance(t, ast.Name)}
        elif isinstance(node, ast.Attribute) and isinstance(node.ctx, ast.Store):
            names |= {node.attr} if is_self(node.value) else set()
    return names


def violations_in(path: Path, root: Path = ROOT) -> list[str]:
    """Each private access in ``path`` (a file under ``root``) from outside the object that owns
    it, as ``"file: expression"``."""
    where = path.relative_to(root).as_posix()
    found = []

    def visit(node: ast.AST, members: set[str]) -> None:
        if isinstance(node, ast.ClassDef):
            members = members | own_members(node)
        elif isinstance(node, ast.ImportFrom):
            found.extend(
                f"{where}: from {node.module} import {alias.name}"
                for alias in node.names
                if is_private(alias.name)
            )
        elif (
            isinstance(node, ast.Attribute)
            and is_private(node.attr)
            and not is_self(node.value)
            and node.attr not in members
        ):
            found.append(f"{where}: {ast.unparse(node)}")
        for child in ast.iter_child_nodes(node):
            visit(child, members)

    visit(ast.parse(path.read_text(), str(path)), set())
    return found


def all_violations() -> list[str]:
    return sorted(v for path in source_modules().values() for v in violations_in(path))


def test_the_scan_sees_private_access_from_outside(tmp_path):
    module = tmp_path / "hexapod_envs" / "probe.py"
    module.parent.mkdir()
    module.write_text(
        "from a import _helper, public\n"
        "class Box:\n"
        "    _shared = 1\n"
        "    def __init__(self):\n"
        "        self._x = 0\n"
        "    def copy(self, other):\n"
        "        other._x = self._x + Box._shared + self._y\n"
        "        return other._z\n"
        "def peek(box):\n"
        "    return box._x\n"
    )
    found = {v.split(": ", 1)[1] for v in violations_in(module, tmp_path)}
    assert found == {"from a import _helper", "other._z", "box._x"}


def test_at_most_two_private_accesses_from_outside_each_allowed_with_a_reason():
    found = all_violations()
    assert set(found) <= set(ALLOWED), "\n".join(v for v in found if v not in ALLOWED)
    assert len(found) <= 2 and len(ALLOWED) <= 2
    assert all(reason.strip() for reason in ALLOWED.values())


def test_every_allowed_access_is_still_there():
    assert set(ALLOWED) <= set(all_violations())
