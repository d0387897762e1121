"""Typed errors; each carries the exit code the command line reports (docs/cli.md, "Exit codes")."""
from __future__ import annotations


class AnisonavError(Exception):
    """Base of anisonav's errors. ``exit_code`` 1: anything not covered below."""

    exit_code = 1


class InputError(AnisonavError, ValueError):
    """Bad input or usage: a file, option, coordinate or legend that cannot be used (exit 2)."""

    exit_code = 2


class LegendError(InputError):
    """A legend with one or more problems, each ``file:line: unit: what is wrong``."""

    def __init__(self, problems):
        self.problems = list(problems)
        super().__init__("\n".join(self.problems))


class UnreachableError(AnisonavError):
    """A goal that no path from the start reaches (exit 3)."""

    exit_code = 3

    def __init__(self, message, goals=()):
        self.goals = list(goals)
        super().__init__(message)


class NegativeLoopError(AnisonavError):
    """The map holds a closed loop of negative total cost: no least-cost path exists (exit 4).

    Attributes
    ----------
    cells : list of (row, col)
        The loop's cells, in travel order (the first is not repeated at the end).
    xy : list of (x, y)
        Their centres in the raster's coordinates.
    units : list of str
        Names of the units the loop runs through, in order of first visit.
    cost : float
        The loop's total cost (negative).
    """

    exit_code = 4

    def __init__(self, message, cells=(), xy=(), units=(), cost=float("nan")):
        self.cells = list(cells)
        self.xy = list(xy)
        self.units = list(units)
        self.cost = cost
        super().__init__(message)
