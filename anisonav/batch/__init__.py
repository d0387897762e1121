"""Batch planning: many queries over many maps, in this process, in worker processes or on Dask.

The package is callable: ``anisonav.batch(...)`` is :func:`anisonav.batch.runner.batch`::

    import anisonav
    result = anisonav.batch("jobs.csv", out_dir="out", workers=4)
    print(result.summary(), result.exit_code)

See ``docs/batch.md`` for the job file's columns, the report and the exit codes.
"""
from __future__ import annotations

import sys
import types

from .jobs import COLUMNS, Job, JobDefaults, jobs_for_rasters, load_jobs, read_rows
from .report import FIELDS, JobRecord, batch_exit_code
from .runner import BatchInterrupted, BatchResult, batch, completed_record, run_unit

__all__ = ["batch", "BatchResult", "BatchInterrupted", "Job", "JobDefaults", "JobRecord",
           "load_jobs", "jobs_for_rasters", "read_rows", "run_unit", "completed_record",
           "batch_exit_code", "COLUMNS", "FIELDS"]


class _CallablePackage(types.ModuleType):
    """``anisonav.batch`` is both this package and, called, :func:`~anisonav.batch.runner.batch`
    (so that ``anisonav.batch(...)`` and ``import anisonav.batch.runner`` both work)."""

    def __call__(self, *args, **kwargs):
        return batch(*args, **kwargs)


sys.modules[__name__].__class__ = _CallablePackage
