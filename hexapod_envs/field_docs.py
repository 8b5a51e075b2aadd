"""The documentation of a dataclass's fields: the string literal under each field in its source."""

from __future__ import annotations

import ast
import inspect
import itertools
import textwrap
from dataclasses import fields
from functools import cache


@cache
def field_docs(cls: type) -> dict[str, str]:
    """Read the docstring under each field of the dataclass ``cls`` from its source.

    Args:
        cls: a dataclass whose fields carry a string literal on the line after them.

    Returns:
        Field name -> its docstring on one line (whitespace collapsed), in field order, for the
        fields that have one. The dict is cached and shared: do not change it.
    """
    body = ast.parse(textwrap.dedent(inspect.getsource(cls))).body[0].body
    docs = {
        node.target.id: " ".join(after.value.value.split())
        for node, after in itertools.pairwise(body)
        if isinstance(node, ast.AnnAssign)
        and isinstance(node.target, ast.Name)
        and isinstance(after, ast.Expr)
        and isinstance(after.value, ast.Constant)
        and isinstance(after.value.value, str)
    }
    return {f.name: docs[f.name] for f in fields(cls) if f.name in docs}
