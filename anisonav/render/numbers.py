"""Numbers for people: thousands separators, no scientific notation, no "−0"."""
from __future__ import annotations

import math

__all__ = ["format_number"]

MINUS = "\u2212"


def _decimals(a: float) -> int:
    """Decimal places that keep about four significant digits, none past 10,000, at most six."""
    for bound, places in ((10000.0, 0), (100.0, 1), (1.0, 2), (0.1, 3), (0.01, 4), (0.001, 5)):
        if a >= bound:
            return places
    return 6


def format_number(value) -> str:
    """``value`` as a person reads it.

    Examples
    --------
    >>> [format_number(v) for v in (36678.4, 1336.62, -195.21, 3.14159, 0.000123, -0.0, 1e-9)]
    ['36,678', '1,336.6', '−195.2', '3.14', '0.000123', '0', '0']
    >>> format_number(2.5e12), format_number(float("inf"))
    ('2,500,000,000,000', '∞')
    """
    value = float(value)
    if math.isnan(value):
        return "n/a"
    if math.isinf(value):
        return "∞" if value > 0 else MINUS + "∞"
    text = f"{abs(value):,.{_decimals(abs(value))}f}"
    if not any(ch in "123456789" for ch in text):
        return "0"
    return (MINUS if value < 0 else "") + text
