"""A plain-text table of result rows, for the examples and quick looks."""


def _fmt(value, digits):
    if value is None:
        return "-"
    if isinstance(value, float):
        if value != 0 and (abs(value) < 1e-3 or abs(value) >= 1e5):
            return "%.*e" % (max(digits - 1, 1), value)
        return "%.*g" % (digits, value)
    return str(value)


def format_table(rows, columns, digits=4):
    """rows: dicts; columns: [(header, key or callable(row))]. A string."""
    cells = [[h for h, _ in columns]]
    for r in rows:
        line = []
        for _, key in columns:
            v = key(r) if callable(key) else r.get(key)
            line.append(_fmt(v, digits))
        cells.append(line)
    widths = [max(len(c[k]) for c in cells) for k in range(len(columns))]
    out = []
    for n, c in enumerate(cells):
        out.append("  ".join(x.rjust(w) for x, w in zip(c, widths)).rstrip())
        if n == 0:
            out.append("  ".join("-" * w for w in widths))
    return "\n".join(out)
