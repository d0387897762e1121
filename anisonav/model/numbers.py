"""Numbers given by users: a number or its text, never a boolean (YAML's ``yes``, JSON's
``true``), which Python's ``float`` would take for 1."""
from __future__ import annotations


def number_of(value) -> float:
    """``float`` of a number or of numeric text (surrounding blanks allowed); ValueError for a
    boolean or anything else.  Infinities and NaN pass: each caller says what it accepts."""
    if isinstance(value, bool):
        raise ValueError(f"{value!r} is a boolean")
    try:
        return float(value.strip() if isinstance(value, str) else value)
    except TypeError:
        raise ValueError(f"{value!r} is not a number") from None
