"""Grouping jobs: groups (raster, legend and options), units (one start) and shared searches.

See the ``share`` modes in the docstring of :mod:`anisonav.batch.runner`.
"""
from __future__ import annotations

from collections import OrderedDict
from dataclasses import dataclass

from ..query import SHARE_MODES  # noqa: F401 - re-exported


@dataclass
class Unit:
    """Jobs of one group from one start, run together; ``attempt`` 1 after a worker died."""

    key: tuple
    jobs: list
    attempt: int = 0


def units(jobs) -> "OrderedDict[tuple, list]":
    """Groups (in order of first appearance) → units: jobs with the same start text and kind."""
    groups = OrderedDict()
    for job in jobs:
        groups.setdefault(job.group_key, OrderedDict()).setdefault(
            (job.start, job.starts_file, job.start_raster, job.coords), []).append(job)
    return OrderedDict((key, [Unit(key, list(u)) for u in by_start.values()])
                       for key, by_start in groups.items())


def bundles(prepared, entries, share):
    """Entries that share one search: same start cell(s) and battery (and, unless the search
    is independent of its goals or ``share='always'``, the same goals)."""
    if share == "never" or not entries:
        return [[e] for e in entries]
    merge = share == "always" or prepared.goal_independent
    shared = OrderedDict()
    for e in entries:
        cells = (tuple(s.cell for s in e.starts), e.job.search.battery_model)
        key = cells if merge else (cells, tuple(g.cell for g in e.goals))
        shared.setdefault(key, []).append(e)
    return list(shared.values())
