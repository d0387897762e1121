"""The batch report: one line per job (CSV or JSON Lines), written as each job finishes.

Columns, in this order:

========== ==================================================================================
job        the job's id
status     ``ok``, ``failed`` or ``skipped`` (``--resume``: its outputs were already complete)
exit_code  what ``anisonav plan`` would have exited with: 0, 2 bad input, 3 unreachable goal,
           4 negative loop, 1 anything else (a worker that died included)
cost       the path's cost; with several goals, one per goal (``;``-separated in CSV, a list in
           JSON Lines)
length     the path's ground length, likewise
time       seconds spent on the job: resolving its points, its search (a search shared by
           several jobs counts in each of them) and writing its outputs; reading the raster and
           preparing the graph, shared by all the jobs on a raster, are not included
method     the search that ran: ``astar``, ``dijkstra``, ``label-correcting`` or ``eikonal``
raster     the raster's path
geojson    the GeoJSON written (empty if none)
png        the overlay written (empty if none)
error      the error message of a failed job (one line)
========== ==================================================================================

The file is appended to and flushed line by line while the batch runs (an interrupted batch keeps
the lines of the jobs that finished), then rewritten atomically in job order at the end.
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

__all__ = ["JobRecord", "ReportWriter", "FIELDS", "batch_exit_code", "EXIT_PRIORITY"]

FIELDS = ("job", "status", "exit_code", "cost", "length", "time", "method", "raster", "geojson",
          "png", "error")

#: Which failing exit code the batch exits with when jobs failed with different ones: bad input
#: first (as ``anisonav check``: 2 over 4 over 3), then anything else.
EXIT_PRIORITY = (2, 4, 3, 1)


@dataclass
class JobRecord:
    """What happened to one job."""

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

    @property
    def ok(self) -> bool:
        return self.status in ("ok", "skipped")

    def to_dict(self) -> dict:
        return asdict(self)

    @classmethod
    def from_dict(cls, data: dict) -> "JobRecord":
        known = {k: data[k] for k in cls.__dataclass_fields__ if k in data}
        return cls(**known)

    def row(self) -> dict:
        """The report's columns, JSON-ready (a single goal's cost and length as numbers)."""
        def one_or_list(values):
            values = [_finite(v) for v in values]
            return values[0] if len(values) == 1 else values if values else None

        return {
            "job": self.job, "status": self.status, "exit_code": int(self.exit_code),
            "cost": one_or_list(self.cost), "length": one_or_list(self.length),
            "time": round(float(self.time), 6), "method": self.method or None,
            "raster": self.raster or None, "geojson": self.geojson or None,
            "png": self.png or None, "error": self.error or None,
        }


def _finite(v):
    v = float(v)
    return v if math.isfinite(v) else None


def _csv_cell(value) -> str:
    if value is None:
        return ""
    if isinstance(value, list):
        return ";".join("" if v is None else repr(float(v)) for v in value)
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
        if self.fmt == "jsonl":
            return json.dumps(record.row(), ensure_ascii=False, allow_nan=False) + "\n"
        buf = io.StringIO()
        writer = csv.writer(buf, lineterminator="\n")
        if record is None:
            writer.writerow(FIELDS)
        else:
            row = record.row()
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
