"""Numbers and tables for a person to read: a few significant digits and units.

The commands print these beside the JSON files that keep every digit, so a
line reads ``last passing 0.834 x, first failing none`` instead of
``last passing 0.8343750000000001 first failing None``, and an update time of
a fraction of a microsecond reads ``850 ns``, never ``0.0 us``.
"""

from __future__ import annotations

import math

#: Significant digits of a printed number.
DIGITS = 3
#: Time units, largest first: (name, seconds).
_TIME_UNITS = (("s", 1.0), ("ms", 1e-3), ("us", 1e-6), ("ns", 1e-9))


def sig(value, digits: int = DIGITS, unit: str = "") -> str:
    """``value`` with ``digits`` significant digits and its unit.

    None prints as "none", a non-finite float as it is ("inf", "nan").
    """
    if value is None:
        return "none"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, int):
        text = str(value)
    else:
        value = float(value)
        if not math.isfinite(value):
            text = str(value)
        elif value == round(value) and abs(value) < 1e6:
            # Whole numbers as they are: 1000 Hz, not 1e+03 Hz.
            text = str(int(round(value)))
        else:
            text = f"{value:.{digits}g}"
    if unit and unit not in ("-", ""):
        return f"{text} {unit}"
    return text


def seconds(value, digits: int = DIGITS) -> str:
    """A duration [s] in the unit that gives it 1 to 3 digits before the point."""
    if value is None or not math.isfinite(value):
        return sig(value)
    for name, scale in _TIME_UNITS:
        if abs(value) >= scale or name == "ns":
            return sig(value / scale, digits, name)
    raise AssertionError("unreachable")


def table(columns, rows) -> str:
    """A plain-text table: the columns left-aligned under their names.

    Args:
        columns: the column names.
        rows: lists of cells (strings, or numbers printed with :func:`sig`).
    """
    cells = [[c if isinstance(c, str) else sig(c) for c in row] for row in rows]
    widths = [
        max(len(str(columns[k])), *(len(r[k]) for r in cells))
        for k in range(len(columns))
    ]
    lines = ["  ".join(str(c).ljust(w) for c, w in zip(columns, widths, strict=True))]
    lines.append("  ".join("-" * w for w in widths))
    for r in cells:
        lines.append("  ".join(c.ljust(w) for c, w in zip(r, widths, strict=True)))
    return "\n".join(line.rstrip() for line in lines)


def poles(values, digits: int = DIGITS) -> str:
    """Poles [1/s] as "4 x -300" for a repeated one, else listed.

    Args:
        values: complex numbers, or ``[re, im]`` pairs as in the JSON files.
    """
    zs = [complex(*v) if isinstance(v, list | tuple) else complex(v) for v in values]
    groups: list[list] = []
    for z in zs:
        for g in groups:
            if abs(g[0] - z) <= 1e-9 * max(abs(z), 1.0):
                g[1] += 1
                break
        else:
            groups.append([z, 1])
    parts = []
    for z, count in groups:
        text = sig(z.real, digits)
        if abs(z.imag) > 1e-12 * max(abs(z), 1.0):
            text += f"{z.imag:+.{digits}g}j"
        parts.append(f"{count} x {text}" if count > 1 else text)
    return ", ".join(parts)
