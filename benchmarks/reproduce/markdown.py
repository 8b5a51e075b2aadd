"""The bits of Markdown the tables and the report are made of."""

from __future__ import annotations

from collections.abc import Sequence


def table(header: Sequence[str], rows: Sequence[Sequence[object]], align: str = "") -> str:
    """Return a Markdown table; ``align`` holds one of ``l``/``r`` per column (default: left)."""
    rule = ["---:" if a == "r" else "---" for a in align.ljust(len(header), "l")]
    lines = [header, rule, *rows]
    return "\n".join("| " + " | ".join(str(cell) for cell in line) + " |" for line in lines) + "\n"


def block(text: str) -> str:
    """Return a fenced code block."""
    return f"```\n{text.rstrip()}\n```\n"


def percent(x: float) -> str:
    return f"{100 * x:.4g}%"
