"""Preparing a group once per process: its raster, legend, field and planner, cached."""
from __future__ import annotations

import threading
import time
from collections import OrderedDict
from dataclasses import dataclass

from .failures import _failure
from .outputs import _stat


@dataclass
class Prepared:
    """A group's raster, legend, field and planner, or the failure that prevented them."""

    legend: object = None
    raster: object = None
    field: object = None
    planner: object = None
    failure: tuple | None = None
    seconds: float = 0.0
    _independent: bool | None = None

    @property
    def nbytes(self) -> int:
        if self.raster is None:
            return 1000
        return int(self.raster.labels.nbytes + self.field.unit_index.nbytes) + 1000

    def goal_independent(self, start) -> bool:
        """Whether a search's paths are independent of its goals (no A* heuristic): then one
        search may serve the goals of several jobs with the bytes each would get alone."""
        if self._independent is None:
            planner = self.planner
            # The label-correcting search covers the whole map whatever the goals; Dijkstra
            # reports itself as 'dijkstra' (not 'astar') exactly when it runs without a
            # heuristic. A search whose only goal is its start stops at once.
            self._independent = (not planner.exact_dijkstra
                                 or planner.plan(start, [start]).method == "dijkstra")
        return self._independent


def _prepare(key, fields: dict | None = None) -> Prepared:
    from ..io.planning import compile_raster, load_inputs
    from ..search.api import Planner

    raster_path, legend_path, neighbourhood, edge_cost, gains, dem, rasters = key
    t0 = time.perf_counter()
    try:
        inputs = (raster_path, legend_path, dem, rasters)
        base = fields.get(inputs) if fields is not None else None
        if base is None:
            legend, raster = load_inputs(raster_path, legend_path)
            base = (legend, raster, compile_raster(raster, legend, dem=dem,
                                                   rasters=dict(rasters) or None))
            if fields is not None:
                fields[inputs] = base
        legend, raster, fld = base
        planner = Planner(fld, neighbourhood=neighbourhood, edge_cost=edge_cost, gains=gains)
    except Exception as err:  # noqa: BLE001 - recorded for every job of the group
        return Prepared(failure=_failure(err), seconds=time.perf_counter() - t0)
    return Prepared(legend=legend, raster=raster, field=fld, planner=planner,
                    seconds=time.perf_counter() - t0)


class PlannerCache:
    """Prepared groups of one process, least recently used first out (thread-safe).

    Keyed by the group and the size and modification time of its raster and legend, so that a
    long-lived worker does not reuse a field whose file has changed.  Fields are kept too
    (a raster planned with several option sets is read and compiled once).
    """

    def __init__(self, capacity: int = 2):
        self.capacity = max(1, int(capacity))
        self._planners = OrderedDict()
        self._fields = OrderedDict()
        self._lock = threading.Lock()
        self._key_locks = {}
        self.builds = 0

    def get(self, key) -> Prepared:
        ident = (tuple(key), _stat(key[0]), _stat(key[1]), key[5] and _stat(key[5]))
        with self._lock:
            key_lock = self._key_locks.setdefault(ident, threading.Lock())
        with key_lock:
            with self._lock:
                if ident in self._planners:
                    self._planners.move_to_end(ident)
                    return self._planners[ident]
            fields = _FieldView(self, ident)
            prepared = _prepare(key, fields)
            with self._lock:
                self.builds += 1
                self._planners[ident] = prepared
                while len(self._planners) > self.capacity:
                    old, _ = self._planners.popitem(last=False)
                    self._key_locks.pop(old, None)
            return prepared

    def clear(self) -> None:
        with self._lock:
            self._planners.clear()
            self._fields.clear()


class _FieldView:
    """The cache's compiled fields, keyed by (raster, legend) and the files' identities."""

    def __init__(self, cache, ident):
        self._cache = cache
        self._suffix = ident[1:]

    def get(self, key):
        with self._cache._lock:
            value = self._cache._fields.get((key, self._suffix))
            if value is not None:
                self._cache._fields.move_to_end((key, self._suffix))
            return value

    def __setitem__(self, key, value):
        with self._cache._lock:
            self._cache._fields[(key, self._suffix)] = value
            while len(self._cache._fields) > self._cache.capacity:
                self._cache._fields.popitem(last=False)
