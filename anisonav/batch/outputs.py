"""A job's outputs: written atomically (all or none), then its completion marker; ``resume``.

A job's fingerprint (its inputs, options, outputs and the anisonav version), where its marker
goes, and :func:`completed_record`, which tells whether an earlier run's outputs are complete.
"""
from __future__ import annotations

import hashlib
import json
import os
import re
import time

from ..io.geojson import net_cost
from .jobs import Job
from .report import JobRecord

MARKER_SUFFIX = ".anisonav-batch.json"


def file_identity(path):
    try:
        st = os.stat(path)
    except (OSError, TypeError, ValueError):
        return None
    return (st.st_size, st.st_mtime_ns)


def fingerprint(job: Job) -> str:
    """A digest of everything a job's outputs depend on: inputs (paths, sizes, modification
    times), points, options, output paths and the anisonav version."""
    from .. import __version__
    from ..query import BATTERY_OPTIONS, options

    data = {k: getattr(job, k) for k in ("raster", "legend", "start", "coords", "starts_file",
                                         "start_raster")}
    if job.snap is not None:  # (absent otherwise: earlier markers stay valid)
        data["snap"] = job.snap
    if job.terrain.friction_per_cell:
        data["friction_per_cell"] = True
    for part in (job.search, job.output):
        data.update((name, getattr(part, name)) for name, (spec, _) in options(type(part)).items()
                    if spec.column and not (name in BATTERY_OPTIONS and getattr(part, name) is None))
    dem = job.terrain.dem
    data.update(geojson=job.geojson, png=job.png, dem=dem, goals=list(job.goals),
                cost_raster=job.output.cost_raster, direction_raster=job.output.direction_raster,
                allocation_raster=job.output.allocation_raster,
                cost_surface=job.terrain.cost_surface,
                point_files=[file_identity(p) for p in (job.starts_file, job.start_raster,
                                                        *job.points.starts, *job.goals)
                             if p and os.path.isfile(p)],
                raster_stat=file_identity(job.raster), legend_stat=file_identity(job.legend),
                version=__version__,
                rasters=[list(r) + [file_identity(r[1])] for r in job.terrain.rasters],
                dem_stat=file_identity(dem) if dem else None)
    return hashlib.sha256(json.dumps(data, sort_keys=True).encode("utf-8")).hexdigest()


def marker_path(job: Job) -> str:
    """Where the completion marker of ``job`` goes: beside its first output, hidden."""
    directory, name = os.path.split(job.outputs[0])
    return os.path.join(directory, f".{name}{MARKER_SUFFIX}")


def leftover_temporaries(job: Job) -> list:
    """The temporary files an earlier run of ``job`` left beside its outputs and its marker
    when it was killed (``kill -9``: no handler ran): ``.<name>.<8 characters>.tmp<suffix>``
    (:mod:`anisonav.io.atomic`'s names) and the GDAL side files of those; nothing else."""
    found = []
    targets = list(job.outputs) + ([marker_path(job)] if job.outputs else [])
    for target in targets:
        directory, name = os.path.split(os.path.abspath(target))
        pattern = re.compile(r"\." + re.escape(name) + r"\.[A-Za-z0-9_]{8}\.tmp[^/]*\Z")
        try:
            entries = os.listdir(directory)
        except OSError:
            continue
        found += [os.path.join(directory, e) for e in sorted(entries) if pattern.match(e)]
    return found


def remove_leftover_temporaries(job: Job) -> int:
    """Delete :func:`leftover_temporaries` (regular files only); how many were removed."""
    removed = 0
    for path in leftover_temporaries(job):
        try:
            if os.path.isfile(path) and not os.path.islink(path):
                os.unlink(path)
                removed += 1
        except OSError:
            pass
    return removed


def _sha256_file(path):
    digest = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def completed_record(job: Job, retry_failed: bool = False):
    """The record of an earlier run of ``job`` if its outputs are complete, or if it failed
    with exit 2, 3 or 4 on the same inputs (unless ``retry_failed``); else None.

    Complete: the marker exists and parses, its fingerprint is the job's, and every output the
    job names exists with the SHA-256 the marker recorded.
    """
    if job.error is not None or not job.outputs:
        return None
    try:
        with open(marker_path(job), encoding="utf-8") as fh:
            marker = json.load(fh)
        if marker.get("fingerprint") != (job.fingerprint or fingerprint(job)):
            return None
        if marker.get("failed"):
            if retry_failed:
                return None
            record = JobRecord.from_dict(marker["record"])
            record.resumed = True
            return record
        digests = marker.get("outputs", {})
        if sorted(digests) != sorted(job.outputs):
            return None
        for path in job.outputs:
            if _sha256_file(path) != digests[path]:
                return None
        record = JobRecord.from_dict(marker["record"])
    except (OSError, ValueError, KeyError, TypeError, AttributeError):
        return None
    record.status = "skipped"
    record.resumed = True
    return record


def _streams(job: Job) -> bool:
    """Whether an output is a device or FIFO (written through): such a job leaves no marker
    (none goes into /dev) and is run again by ``resume``."""
    from ..io.atomic import output_kind

    try:
        return any(output_kind(path)[0] == "stream" for path in job.outputs)
    except Exception:  # noqa: BLE001 - an output that cannot be written fails elsewhere
        return True


def _write_marker(job: Job, digests: dict, record: JobRecord) -> None:
    from ..io.atomic import write_text_atomic

    if _streams(job):
        return

    marker = {"job": job.id, "fingerprint": job.fingerprint or fingerprint(job),
              "outputs": digests, "record": record.to_dict()}
    write_text_atomic(marker_path(job), json.dumps(marker, indent=1, sort_keys=True) + "\n")


def _digest(item) -> str:
    """SHA-256 of an output as written: its bytes, or the file a writer made (GeoTIFF)."""
    if item.kind == "bytes":
        return hashlib.sha256(item.payload).hexdigest()
    try:
        return _sha256_file(item.path)
    except OSError:  # a device or FIFO: no marker is written for such a job
        return ""


def _text(point) -> str | None:
    """A point as given (its text, spaces dropped)."""
    return None if point is None else "".join(str(point.text).split())


def _ground(raster, path):
    from ..io.geojson import ground_length

    return ground_length(raster, path.xy)


def describe(record: JobRecord, job: Job) -> JobRecord:
    """Fill in what the report says of the job itself: map, query, points, output paths."""
    from .report import OUTPUT_COLUMNS

    record.map, record.query = job.map_label, job.query_label
    if not record.goals:
        record.goals = [str(g) for g in job.goals]
    if not record.starts:
        record.starts = [str(s) for s in job.points.starts]
    outputs = dict(job.labelled_outputs)
    for column in OUTPUT_COLUMNS:
        setattr(record, column, outputs.get(column) or "")
    return record


def record_failure(job: Job, record: JobRecord) -> None:
    """Leave the marker of a failure the same inputs give again (exit 2, 3 or 4), so that
    ``resume`` does not run the job again (``retry_failed`` does); nothing for a job without
    outputs, one that streams, or one whose marker cannot be written."""
    from .report import DETERMINISTIC_EXITS

    if (record.status != "failed" or record.resumed or job.error is not None
            or int(record.exit_code) not in DETERMINISTIC_EXITS or not job.outputs
            or _streams(job)):
        return
    from ..io.atomic import write_text_atomic

    marker = {"job": job.id, "fingerprint": job.fingerprint or fingerprint(job),
              "failed": True, "outputs": {}, "record": record.to_dict()}
    try:
        os.makedirs(os.path.dirname(marker_path(job)), exist_ok=True)
        write_text_atomic(marker_path(job), json.dumps(marker, indent=1, sort_keys=True) + "\n")
    except Exception:  # noqa: BLE001 - an unwritable place: the job simply runs again
        pass


def write_job(outcome, job: Job, seconds, t1) -> JobRecord:
    """Write a job's outputs (all or none), then its marker; its record."""
    from .. import app

    items = app.outputs(outcome)
    for item in items:
        os.makedirs(os.path.dirname(item.path), exist_ok=True)
    app.write(items, outcome.raster)
    result = outcome.result
    record = JobRecord(
        job=job.id, status="ok", exit_code=0, cost=[net_cost(p) for p in result.paths],
        length=[float(p.length) for p in result.paths],
        ground_length=[_ground(outcome.raster, p) for p in result.paths],
        starts=[_text(outcome.start_of(p)[1]) for p in result.paths],
        goals=[_text(g) for g in outcome.goals],
        method=result.method, raster=job.raster, geojson=job.geojson or "", png=job.png or "",
        time=seconds + time.perf_counter() - t1)
    describe(record, job)
    _write_marker(job, {item.path: _digest(item) for item in items if item.path in job.outputs},
                  record)
    return record
