"""A plan's start and goal cells, checked against the field before any search."""
from __future__ import annotations

from ..errors import InputError


def checked_starts(field, start, starts) -> list:
    """The start cells, checked, duplicates dropped (first kept): one of ``start`` and
    ``starts`` is given."""
    if (start is None) == (starts is None):
        raise InputError("give either one start or a list of starts, not both"
                         if start is not None else "no start given")
    if start is not None:
        return [field.check_cell(start, "start")]
    cells, seen = [], set()
    for i, cell in enumerate(starts):
        cell = field.check_cell(cell, f"start {i + 1}")
        if cell not in seen:  # a set: a start raster may hold many cells
            seen.add(cell)
            cells.append(cell)
    if not cells:
        raise InputError("no start given (an empty list of starts)")
    return cells


def checked_points(field, start, goals, starts=None) -> tuple[list, list]:
    """``(starts, goals)``: the start cells (:func:`checked_starts`) and the goal cells, checked."""
    starts = checked_starts(field, start, starts)
    goals = [field.check_cell(g, f"goal {i + 1}") for i, g in enumerate(goals)]
    return starts, goals
