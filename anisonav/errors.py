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

    @classmethod
    def for_goals(cls, goals, *, several_starts=False, max_cost=None) -> UnreachableError:
        """The one message for goal cells ``(row, col)`` that no path reaches (within
        ``max_cost`` when given).

        >>> str(UnreachableError.for_goals([(4, 2)], max_cost=50))
        'no path from the start reaches goal cell(s) (col 2, row 4) within max_cost 50'
        """
        goals = [tuple(int(v) for v in g) for g in goals]
        shown = ", ".join(f"(col {c}, row {r})" for r, c in goals)
        which = "any start" if several_starts else "the start"
        within = "" if max_cost is None else f" within max_cost {max_cost:g}"
        return cls(f"no path from {which} reaches goal cell(s) {shown}{within}", goals)


class NegativeLoopError(AnisonavError):
    """The map holds a closed loop of negative total cost: no least-cost path exists (exit 4).

    Attributes
    ----------
    loop : anisonav.search.results.NegativeLoop
        The loop (cells in travel order, the first not repeated at the end; their centres in
        the raster's coordinates; the units it runs through, in order of first visit; its
        total cost, negative).
    cells, xy, units, cost :
        The loop's, as lists of tuples and a float (None loop: empty, NaN).
    """

    exit_code = 4

    def __init__(self, message, loop=None):
        self.loop = loop
        super().__init__(message)

    @property
    def cells(self) -> list:
        return [] if self.loop is None else [tuple(int(v) for v in c) for c in self.loop.cells]

    @property
    def xy(self) -> list:
        return [] if self.loop is None else [tuple(float(v) for v in p) for p in self.loop.xy]

    @property
    def units(self) -> list:
        return [] if self.loop is None else list(self.loop.units)

    @property
    def cost(self) -> float:
        return float("nan") if self.loop is None else float(self.loop.cost)


class MemoryLimitError(AnisonavError):
    """The window a plan needs would not fit in the memory allowed (exit 1)."""
