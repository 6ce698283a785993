"""Tables: plain text for the terminal (the error table ``make run`` prints) and markdown for
the README (every benchmark's and campaign's table)."""

from __future__ import annotations

import math


def _fmt(value):
    if isinstance(value, float):
        if math.isnan(value):
            return "-"
        if math.isinf(value):
            return "never"
        return f"{value:.3g}" if abs(value) < 1000 else f"{value:.0f}"
    return str(value)


def table(rows: list[dict], columns: list[tuple[str, str]]) -> str:
    """Format ``rows`` as an aligned text table; ``columns`` are (key, heading)."""
    cells = [[heading for _, heading in columns]]
    cells += [[_fmt(row.get(key, "")) for key, _ in columns] for row in rows]
    widths = [max(len(r[i]) for r in cells) for i in range(len(columns))]
    lines = [
        "  ".join(c.rjust(w) if i else c.ljust(w) for i, (c, w) in enumerate(zip(r, widths)))
        for r in cells
    ]
    lines.insert(1, "  ".join("-" * w for w in widths))
    return "\n".join(lines)


def markdown_table(headings, rows) -> str:
    """A markdown table: ``headings`` and ``rows`` (sequences of cells, already formatted)."""
    lines = ["| " + " | ".join(headings) + " |", "|" + "---|" * len(headings)]
    lines += ["| " + " | ".join(str(cell) for cell in row) + " |" for row in rows]
    return "\n".join(lines)
