"""Grouping jobs: groups (raster, legend and options), units (one start) and shared searches.

See the ``share`` modes in the docstring of :mod:`anisonav.batch.runner`.
"""
from __future__ import annotations

from collections import OrderedDict
from dataclasses import dataclass


SHARE_MODES = ("auto", "always", "never")


@dataclass
class _Unit:
    key: tuple
    jobs: list
    attempt: int = 0


def _units(jobs) -> "OrderedDict[tuple, list]":
    """Groups (in order of first appearance) → units: jobs with the same start text and kind."""
    groups = OrderedDict()
    for job in jobs:
        groups.setdefault(job.group_key, OrderedDict()).setdefault(
            (job.start, job.coords), []).append(job)
    return OrderedDict((key, [_Unit(key, list(u)) for u in units.values()])
                       for key, units in groups.items())


def _bundles(prepared, entries, share):
    """Entries that share one search: same start cell (and, unless the search is independent
    of its goals or ``share='always'``, the same goals)."""
    if share == "never" or not entries:
        return [[e] for e in entries]
    merge = share == "always" or prepared.goal_independent(entries[0].start.cell)
    bundles = OrderedDict()
    for e in entries:
        key = e.start.cell if merge else (e.start.cell, tuple(g.cell for g in e.goals))
        bundles.setdefault(key, []).append(e)
    return list(bundles.values())
