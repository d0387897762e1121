"""The batch report: one row per (job, goal), CSV or JSON Lines, written as each job finishes.

Columns, in this order (JSON Lines: the same keys on every line, numbers as numbers, ``null``
where there is nothing; CSV: the same, an empty cell for ``null``):

================= ===========================================================================
job               the job's id
map               the raster's name: ``<stem>`` of ``anisonav batch RASTERS --queries`` (the
                  part of the job id before the query's), else the raster file's stem
query             the query's id (``--queries``), else the job's id
goal_index        the goal's index in the job (0, 1, …; null for a job without goals)
start             the start the goal's path comes from, as given (``X,Y``); a job's several
                  starts joined with ``|`` when it has no path
goal              the goal, as given (``X,Y``, or the file of goals it came from)
status            ``ok``, ``failed`` or ``skipped`` (``--resume``: its outputs were complete)
exit_code         what ``anisonav plan`` would have exited with: 0, 2 bad input, 3 unreachable
                  goal, 4 negative loop, 1 anything else (a worker that died included)
cost              the path's cost (the GeoJSON's ``cost``), one number
length            the path's length in the grid (the GeoJSON's ``length``, raster units)
ground_length     its geodesic length in metres on the WGS84 ellipsoid (the GeoJSON's
                  ``ground_length``; null without a CRS)
method            the search that ran: ``astar``, ``dijkstra``, ``label-correcting``, ``eikonal``
time              seconds spent on the job (the same on each of its rows): resolving its points,
                  its search (a search shared by several jobs counts in each of them) and
                  writing its outputs; reading the raster and preparing the graph, shared by
                  all the jobs on a raster, are not included
resumed           true when the row comes from an earlier run (``--resume``: complete outputs,
                  or a failure with exit 2, 3 or 4 recorded for the same inputs)
raster            the raster's path
geojson, png, cost_raster, direction_raster, allocation_raster
                  the files the job writes (null if none); the same on each of its rows
error             the error message of a failed job (one line)
================= ===========================================================================

The file is appended to and flushed job by job while the batch runs (an interrupted batch keeps
the rows of the jobs that finished), then rewritten atomically in job order at the end.
"""
from __future__ import annotations

import csv
import io
import json
import math
import os
import sys
from dataclasses import asdict, dataclass, field

from ..query import REPORT_FORMATS

__all__ = ["JobRecord", "ReportWriter", "FIELDS", "OUTPUT_COLUMNS", "DETERMINISTIC_EXITS",
           "batch_exit_code", "EXIT_PRIORITY"]

#: The files a job writes, as columns (the job file's output columns).
OUTPUT_COLUMNS = ("geojson", "png", "cost_raster", "direction_raster", "allocation_raster")

FIELDS = ("job", "map", "query", "goal_index", "start", "goal", "status", "exit_code", "cost",
          "length", "ground_length", "method", "time", "resumed", "raster", *OUTPUT_COLUMNS,
          "error")

#: Exit codes of failures that the same inputs give again (bad input, unreachable, a negative
#: loop): ``--resume`` does not run such a job again, ``--retry-failed`` does.
DETERMINISTIC_EXITS = (2, 3, 4)

#: Which failing exit code the batch exits with when jobs failed with different ones: bad input
#: first (as ``anisonav check``: 2 over 4 over 3), then anything else.
EXIT_PRIORITY = (2, 4, 3, 1)


@dataclass
class JobRecord:
    """What happened to one job (its report rows: :meth:`rows`)."""

    job: str
    status: str
    exit_code: int
    cost: list = field(default_factory=list)
    length: list = field(default_factory=list)
    time: float = 0.0
    method: str = ""
    raster: str = ""
    geojson: str = ""
    png: str = ""
    error: str = ""
    traceback: str = ""  # unexpected errors only; not written to the report
    map: str = ""
    query: str = ""
    starts: list = field(default_factory=list)   # per path: the start it comes from, as given
    goals: list = field(default_factory=list)    # per goal, as given
    ground_length: list = field(default_factory=list)
    cost_raster: str = ""
    direction_raster: str = ""
    allocation_raster: str = ""
    resumed: bool = False

    @property
    def ok(self) -> bool:
        return self.status in ("ok", "skipped")

    def to_dict(self) -> dict:
        return asdict(self)

    @classmethod
    def from_dict(cls, data: dict) -> "JobRecord":
        known = {k: data[k] for k in cls.__dataclass_fields__ if k in data}
        return cls(**known)

    def rows(self) -> list:
        """The report's rows, JSON-ready: one per goal (one with a null ``goal_index`` for a
        job without goals), every number a number or None."""
        count = max(len(self.goals), len(self.cost), 1)
        common = {"job": self.job, "map": self.map or None, "query": self.query or None,
                  "status": self.status, "exit_code": int(self.exit_code),
                  "method": self.method or None, "time": round(float(self.time), 6),
                  "resumed": bool(self.resumed), "raster": self.raster or None,
                  **{k: getattr(self, k) or None for k in OUTPUT_COLUMNS},
                  "error": self.error or None}
        rows = []
        for i in range(count):
            has_goal = i < len(self.goals) or i < len(self.cost)
            row = dict(common, goal_index=i if has_goal else None,
                       start=_nth(self.starts, i) if self.cost else (
                           "|".join(self.starts) or None),
                       goal=_nth(self.goals, i),
                       cost=_finite(_nth(self.cost, i)), length=_finite(_nth(self.length, i)),
                       ground_length=_finite(_nth(self.ground_length, i)))
            rows.append({k: row[k] for k in FIELDS})
        return rows


def _nth(values, i):
    return values[i] if i < len(values) else None


def _finite(v):
    if v is None:
        return None
    v = float(v)
    return v if math.isfinite(v) else None


def _csv_cell(value) -> str:
    if value is None:
        return ""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value)
    return str(value)


def one_line(message: str) -> str:
    """An error message on one line (a legend's problems joined by ``; ``)."""
    return "; ".join(part.strip() for part in str(message).splitlines() if part.strip())


class _WholeLines:
    """A file appended to line by line, each line whole or not at all: a write that fails (a
    full disk) is cut back to the end of the previous line, and raised as an
    :class:`~anisonav.io.atomic.OutputError` naming the file."""

    def __init__(self, path: str):
        self.path = path
        self._fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o666)
        self.closed = False

    def write(self, text: str) -> None:
        data = memoryview(text.encode("utf-8"))
        try:
            start = os.lseek(self._fd, 0, os.SEEK_CUR)
        except OSError:  # a FIFO or a device: nothing to cut back
            start = None
        try:
            while data:
                data = data[os.write(self._fd, data):]
        except OSError as err:
            if start is not None:
                try:
                    os.ftruncate(self._fd, start)
                    os.lseek(self._fd, start, os.SEEK_SET)
                except OSError:
                    pass
            from ..io.atomic import OutputError

            raise OutputError(f"cannot write the report {self.path}: "
                              f"{err.strerror or err}; its lines so far are whole") from None

    def flush(self) -> None:
        pass

    def close(self) -> None:
        if not self.closed:
            os.close(self._fd)
            self.closed = True


class ReportWriter:
    """Stream records to ``path`` (``-``: stdout), one flushed line each; :meth:`finish` rewrites
    the file in job order, atomically.

    ``fmt``: ``csv`` or ``jsonl``; by default from the extension (``.jsonl``, ``.ndjson``,
    ``.json`` → JSON Lines, else CSV).
    """

    def __init__(self, path, fmt: str | None = None):
        self.path = os.fspath(path)
        if fmt is None:
            ext = os.path.splitext(self.path)[1].lower()
            fmt = "jsonl" if ext in (".jsonl", ".ndjson", ".json") else "csv"
        if fmt not in REPORT_FORMATS:
            raise ValueError(f"report format must be csv or jsonl, not {fmt!r}")
        self.fmt = fmt
        if self.path == "-":
            self._fh = sys.stdout
        else:
            directory = os.path.dirname(os.path.abspath(self.path))
            os.makedirs(directory, exist_ok=True)
            self._fh = _WholeLines(self.path)
        self._fh.write(self._header())
        self._fh.flush()

    def _header(self) -> str:
        return self._line(None) if self.fmt == "csv" else ""

    def _line(self, record) -> str:
        """A record's rows as text (``None``: the CSV header)."""
        if self.fmt == "jsonl":
            return "".join(json.dumps(row, ensure_ascii=False, allow_nan=False) + "\n"
                           for row in record.rows())
        buf = io.StringIO()
        writer = csv.writer(buf, lineterminator="\n")
        if record is None:
            writer.writerow(FIELDS)
        else:
            for row in record.rows():
                writer.writerow([_csv_cell(row[k]) for k in FIELDS])
        return buf.getvalue()

    def write(self, record: JobRecord) -> None:
        self._fh.write(self._line(record))
        self._fh.flush()

    def finish(self, records) -> None:
        """Close the stream; a file is rewritten with ``records`` (in job order) atomically."""
        if self.path == "-":
            self._fh.flush()
            return
        self._fh.close()
        from ..io.atomic import write_text_atomic

        write_text_atomic(self.path, self._header() + "".join(self._line(r) for r in records))

    def close(self) -> None:
        if self.path != "-" and not self._fh.closed:
            self._fh.close()


def batch_exit_code(records) -> int:
    """0 if every job succeeded (or was skipped), else the failing jobs' most important exit
    code in :data:`EXIT_PRIORITY` order."""
    codes = {int(r.exit_code) for r in records if not r.ok}
    if not codes:
        return 0
    for code in EXIT_PRIORITY:
        if code in codes:
            return code
    return 1
