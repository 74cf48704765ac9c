"""A plain-text table of results, for the examples and quick looks."""

from __future__ import annotations

from typing import Any, Callable, List, Sequence, Tuple, Union

Column = Tuple[str, Union[str, Callable[[Any], Any]]]


def _fmt(value: Any, digits: int) -> str:
    if value is None:
        return "-"
    if isinstance(value, float):
        if value != value:
            return "-"
        if value != 0 and (abs(value) < 1e-3 or abs(value) >= 1e5):
            return "%.*e" % (max(digits - 1, 1), value)
        return "%.*g" % (digits, value)
    return str(value)


def _get(row: Any, key: str) -> Any:
    """A key of a mapping, an attribute, or one of JobResult.values()."""
    if isinstance(row, dict):
        return row.get(key)
    if hasattr(row, key.replace(".", "_")) and key.isidentifier():
        return getattr(row, key)
    if hasattr(row, "values") and callable(row.values):
        return row.values().get(key)
    return None


def format_table(rows: Sequence[Any], columns: Sequence[Column], digits: int = 4) -> str:
    """rows: JobResults or dicts; columns: [(header, key or callable(row))],
    a key being a field ("state"), or "I_seg_5", "a_2_1[1-7]", "n_5". A string."""
    cells: List[List[str]] = [[h for h, _ in columns]]
    for r in rows:
        cells.append([_fmt(key(r) if callable(key) else _get(r, key), digits) for _, key in columns])
    widths = [max(len(c[k]) for c in cells) for k in range(len(columns))]
    out = []
    for n, c in enumerate(cells):
        out.append("  ".join(x.rjust(w) for x, w in zip(c, widths)).rstrip())
        if n == 0:
            out.append("  ".join("-" * w for w in widths))
    return "\n".join(out)
