"""A job's failure as a record: the exit code and one-line message ``anisonav plan`` would give."""
from __future__ import annotations

import traceback

from ..errors import AnisonavError
from .jobs import Job
from .report import JobRecord, one_line


def failure_of(err: BaseException) -> tuple:
    """``(exit code, one-line message, traceback)`` of an exception, as ``anisonav plan`` says it."""
    if isinstance(err, AnisonavError):
        message = "\n".join(err.problems) if getattr(err, "problems", None) else str(err)
        return err.exit_code, one_line(message or type(err).__name__), ""
    if isinstance(err, MemoryError):
        return 1, "out of memory (try a smaller raster or neighbourhood)", ""
    detail = str(err).splitlines()[0] if str(err) else ""
    message = f"unexpected {type(err).__name__}" + (f": {detail}" if detail else "")
    return 1, message, "".join(traceback.format_exception(type(err), err, err.__traceback__))


def failed(job: Job, failure: tuple, seconds: float = 0.0) -> JobRecord:
    code, message, tb = failure
    return JobRecord(job=job.id, status="failed", exit_code=int(code), time=seconds,
                     raster=job.raster, error=one_line(message), traceback=tb)
