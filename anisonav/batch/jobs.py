"""Batch jobs: what to plan, read from a job file (CSV, JSON Lines or YAML) or made from a glob of
rasters and a shared query file.

A **job** is one ``anisonav plan`` call: a raster, a legend, a start, one or more goals, the
options, and where to write the GeoJSON (and the PNG overlay).  A problem with one row (a missing
column, a bad option value) does not stop the batch: that job is recorded as failed (exit code 2)
with the message, and the others run.  Problems with the batch as a whole (an unreadable job file,
an unknown column, two jobs with the same id or the same output) are :class:`InputError` before
any work is done.

Paths: ``raster`` and ``legend`` are relative to the directory of the file that names them (the
job file, the query file); output names are relative to the output directory.
"""
from __future__ import annotations

import csv
import dataclasses
import glob
import json
import os
import re
from dataclasses import dataclass, field

from ..errors import InputError
from ..query import GroupKey, OutputOptions, Points, Query, SearchOptions, TerrainInputs, options

__all__ = ["Job", "JobDefaults", "read_rows", "jobs_from_rows", "load_jobs", "jobs_for_rasters",
           "check_jobs", "COLUMNS"]

def _option_columns(*classes) -> tuple:
    return tuple(name for cls in classes for name, (spec, _) in options(cls).items()
                 if spec.column)


#: Recognised columns (keys), in documentation order; ``-`` in a header is read as ``_``.  The
#: option columns are the declared options of :mod:`anisonav.query`.
COLUMNS = (
    "id", "raster", "legend", "start", "start_x", "start_y", "starts", "start_raster", "goal",
    "goals", "goal_x",
    "goal_y", *_option_columns(Points, SearchOptions, OutputOptions, TerrainInputs), "geojson",
    "png", "cost_raster", "direction_raster", "allocation_raster", "note", "dem", "rasters",
)
ALIASES = {"name": "id", "neighborhood": "neighbourhood", "mode": "coords"}
_NO_OUTPUT = ("-", "none")


@dataclass(frozen=True)
class JobDefaults:
    """Options for the jobs that do not set them (the command line's options)."""

    out_dir: str = "."
    legend: str | None = None
    coords: str = "map"
    snap: str | None = None
    search: SearchOptions = SearchOptions()
    output: OutputOptions = OutputOptions()
    png: bool = False
    terrain: TerrainInputs = TerrainInputs()
    starts_file: str | None = None
    start_raster: str | None = None
    #: Let jobs write outside ``out_dir`` (an absolute path, ``..``, a link that leads out):
    #: ``--allow-outside-outputs``; refused per job otherwise.
    allow_outside: bool = False


@dataclass(frozen=True)
class Job:
    """One query: ``anisonav plan RASTER --legend LEGEND --start START --goal GOAL ...``.

    Paths are absolute; ``output`` holds the GeoJSON and PNG paths (None: not written).
    ``start`` is one point text or a tuple of several (a multi-source search, as ``plan
    --start`` repeated), ``starts_file`` a file of start points (``plan --starts``); ``legend``
    is None for a cost surface.  ``error`` is set when the row could not be read; such a job
    fails with exit code 2 without being run.
    """

    id: str
    raster: str = ""
    legend: str | None = ""
    start: str | tuple = ""
    goals: tuple = ()
    coords: str = "map"
    search: SearchOptions = SearchOptions()
    output: OutputOptions = OutputOptions()
    terrain: TerrainInputs = TerrainInputs()
    source: str = ""
    error: str | None = None
    fingerprint: str = field(default="", compare=False)
    starts_file: str | None = None
    start_raster: str | None = None
    map_name: str = ""
    query_name: str = ""
    snap: str | None = None

    @property
    def map_label(self) -> str:
        """The report's ``map``: the raster's name among ``--queries``' rasters, else its stem."""
        if self.map_name:
            return self.map_name
        return os.path.splitext(os.path.basename(self.raster))[0] if self.raster else ""

    @property
    def query_label(self) -> str:
        """The report's ``query``: the query's id (``--queries``), else the job's id."""
        return self.query_name or self.id

    @property
    def points(self) -> Points:
        return Points(self.start or None, self.goals, coords=self.coords,
                      starts_file=self.starts_file, start_raster=self.start_raster,
                      snap=self.snap)

    @property
    def query(self) -> Query:
        """The job as the query ``anisonav plan`` would run."""
        return Query(self.raster, self.legend, self.points, self.search, self.terrain,
                     self.output)

    @property
    def group_key(self) -> GroupKey:
        """Jobs with the same key share one field and one prepared graph (a ``Planner``):
        whatever their batteries."""
        return GroupKey(self.raster, self.legend, self.search.without_battery(), self.terrain)

    @property
    def geojson(self) -> str | None:
        return self.output.geojson

    @property
    def png(self) -> str | None:
        return self.output.png

    @property
    def outputs(self) -> list:
        """The files the job writes (its completion marker goes beside the first)."""
        return [path for _, path in self.labelled_outputs]

    @property
    def labelled_outputs(self) -> list:
        """``[(column, path)]`` of the files the job writes."""
        return [(what, path) for what, path in (
            ("geojson", self.geojson), ("png", self.png),
            ("cost_raster", self.output.cost_raster),
            ("direction_raster", self.output.direction_raster),
            ("allocation_raster", self.output.allocation_raster)) if path]


# -- reading files ---------------------------------------------------------------------------

def _format_of(path: str, text: str) -> str:
    ext = os.path.splitext(path)[1].lower()
    if ext in (".csv", ".tsv", ".txt"):
        return "tsv" if ext == ".tsv" else "csv"
    if ext in (".jsonl", ".ndjson", ".json"):
        return "json"
    if ext in (".yaml", ".yml"):
        return "yaml"
    first = text.lstrip()[:1]
    return "json" if first in ("{", "[") else "csv"


def read_rows(path) -> list:
    """``[(source, row dict or error message)]`` from a CSV, JSON Lines (or JSON array) or YAML
    file; ``source`` is ``file:line`` (``file: item N`` for YAML).

    CSV: a header row names the columns; lines starting with ``#`` and blank lines are skipped.
    JSON Lines: one object per line (``#`` lines skipped).  YAML: a list of mappings, or a
    mapping with a ``jobs:`` or ``queries:`` list (the sample maps' ``queries.yaml``).

    Raises
    ------
    InputError
        The file cannot be read, or it has an unknown column (a CSV header, checked up front
        since it would fail every row).
    """
    name = os.fspath(path)
    try:
        with open(name, encoding="utf-8-sig", newline="") as fh:
            text = fh.read()
    except OSError as err:
        raise InputError(f"{name}: cannot read the job file: {err.strerror or err}") from None
    except UnicodeDecodeError:
        raise InputError(f"{name}: not a UTF-8 text file") from None
    kind = _format_of(name, text)
    if kind in ("csv", "tsv"):
        return _csv_rows(name, text, "\t" if kind == "tsv" else ",")
    if kind == "yaml":
        return _yaml_rows(name, text)
    return _json_rows(name, text)


def _key(name: str) -> str:
    key = str(name).strip().lower().replace("-", "_")
    return ALIASES.get(key, key)


def _csv_rows(name, text, delimiter):
    lines = text.splitlines(keepends=True)
    numbered = [(i + 1, line) for i, line in enumerate(lines)
                if line.strip() and not line.lstrip().startswith("#")]
    if not numbered:
        raise InputError(f"{name}: the job file is empty")
    header_no, header_line = numbered[0]
    header = [_key(h) for h in next(csv.reader([header_line], delimiter=delimiter))]
    unknown = [h for h in header if h not in COLUMNS]
    if unknown:
        raise InputError(f"{name}:{header_no}: unknown column(s) {', '.join(map(repr, unknown))}; "
                         f"known columns: {', '.join(COLUMNS)}")
    if len(set(header)) != len(header):
        raise InputError(f"{name}:{header_no}: a column is named twice")
    rows = []
    for number, line in numbered[1:]:
        source = f"{name}:{number}"
        try:
            values = next(csv.reader([line], delimiter=delimiter))
        except csv.Error as err:
            rows.append((source, f"not a CSV row ({err})"))
            continue
        if len(values) > len(header):
            rows.append((source, f"{len(values)} fields but the header names {len(header)} "
                                 "columns (quote a value that holds a comma: \"X,Y\")"))
            continue
        rows.append((source, {k: v for k, v in zip(header, values) if v.strip() != ""}))
    return rows


def _json_rows(name, text):
    stripped = text.lstrip()
    if stripped.startswith("["):  # a JSON array of objects
        try:
            items = json.loads(text)
        except json.JSONDecodeError as err:
            raise InputError(f"{name}:{err.lineno}: not valid JSON ({err.msg})") from None
        return [(f"{name}: item {i + 1}", _mapping(item)) for i, item in enumerate(items)]
    rows = []
    for number, line in enumerate(text.splitlines(), start=1):
        if not line.strip() or line.lstrip().startswith("#"):
            continue
        source = f"{name}:{number}"
        try:
            rows.append((source, _mapping(json.loads(line))))
        except json.JSONDecodeError as err:
            rows.append((source, f"not a JSON object ({err.msg}, column {err.colno})"))
    return rows


def _yaml_rows(name, text):
    import yaml

    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as err:
        mark = getattr(err, "problem_mark", None)
        where = f":{mark.line + 1}" if mark is not None else ""
        raise InputError(f"{name}{where}: not valid YAML") from None
    if isinstance(data, dict):
        data = data.get("jobs", data.get("queries"))
    if not isinstance(data, list):
        raise InputError(f"{name}: expected a list of jobs (or a `jobs:` / `queries:` list)")
    return [(f"{name}: item {i + 1}", _mapping(item)) for i, item in enumerate(data)]


def _mapping(item):
    if not isinstance(item, dict):
        return f"expected an object with keys such as raster, start, goal, not {type(item).__name__}"
    return {_key(k): v for k, v in item.items() if v is not None and v != ""}


# -- rows to jobs ----------------------------------------------------------------------------

class _RowError(Exception):
    pass


def _number_text(v) -> str:
    if isinstance(v, bool):
        raise _RowError(f"{v!r} is not a number")
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        return repr(v)
    return str(v).strip()


def _point(value, what) -> str:
    """``"X,Y"`` from ``"X,Y"`` or ``[X, Y]``."""
    if isinstance(value, (list, tuple)):
        if len(value) != 2:
            raise _RowError(f"{what} {value!r}: expected [X, Y]")
        return ",".join(_number_text(v) for v in value)
    if isinstance(value, str):
        return value.strip()
    raise _RowError(f"{what} {value!r}: expected \"X,Y\" or [X, Y]")


def _points(value, what) -> list:
    """Goals from ``"X,Y"``, ``"X,Y;X,Y"``, ``[X, Y]`` or a list of those."""
    if isinstance(value, str):
        return [p.strip() for p in value.split(";") if p.strip()]
    if isinstance(value, (list, tuple)):
        if len(value) == 2 and all(isinstance(v, (int, float)) and not isinstance(v, bool)
                                   for v in value):
            return [_point(value, what)]
        return [_point(v, what) for v in value]
    raise _RowError(f"{what} {value!r}: expected \"X,Y\", \"X,Y;X,Y\" or a list of points")


def _starts(row, base):
    """The start text (one point), or a tuple of several (``"X,Y;X,Y"`` or a list of points,
    as goals are written), or None."""
    xy = _xy_columns(row, "start")
    if xy is not None and "start" in row:
        raise _RowError("give start or start_x/start_y, not both")
    if xy is not None:
        return xy
    if "start" not in row:
        return None
    starts = [_point_or_file(p, base) for p in _points(row["start"], "start")]
    return starts[0] if len(starts) == 1 else (tuple(starts) or None)


def _point_or_file(text: str, base: str) -> str:
    """A point text, or the path of a file of points (by its suffix) resolved from ``base``."""
    from ..io.points import POINT_FILE_SUFFIXES

    if os.path.splitext(text)[1].lower() in POINT_FILE_SUFFIXES:
        return _resolve(base, text)
    return text


def _xy_columns(row, prefix):
    x, y = row.get(f"{prefix}_x"), row.get(f"{prefix}_y")
    if x is None and y is None:
        return None
    if x is None or y is None:
        raise _RowError(f"{prefix}_x and {prefix}_y go together")
    return f"{_number_text(x)},{_number_text(y)}"


def _named_rasters(value, base) -> tuple:
    """``((name, path), ...)`` of a ``rasters`` cell: ``NAME=PATH`` pairs separated by ``;``
    (CSV), or a mapping ``{name: path}`` (JSON Lines, YAML); relative paths start at ``base``."""
    pairs = value.items() if isinstance(value, dict) else (
        item.split("=", 1) for item in str(value).split(";") if item.strip())
    out = []
    for pair in pairs:
        name, path = (list(pair) + [""])[:2]
        if not str(name).strip() or not str(path).strip():
            raise _RowError(f"rasters {value!r}: expected NAME=PATH pairs separated by ';'")
        out.append((str(name).strip(), _resolve(base, path)))
    return tuple(out)


def _resolve(base: str, path) -> str:
    path = os.path.expanduser(str(path).strip())
    if "://" in path or path.startswith("/vsi"):
        return path
    return os.path.abspath(os.path.join(base, path))


def _output(row, key, default_name, out_dir, allow_outside=False):
    value = row.get(key)
    if value is None:
        if not default_name:
            return None
        text = default_name
    else:
        text = str(value).strip()
        if text.lower() in _NO_OUTPUT:
            return None
    path = os.path.abspath(os.path.join(out_dir, os.path.expanduser(text)))
    if not allow_outside:
        _check_inside(key, text, path, out_dir)
    return path


def _check_inside(key, text, path, out_dir) -> None:
    """Refuse (the job fails, exit 2) an output a job file puts outside the output folder: an
    absolute path, a ``..`` component, or a name whose resolved path (links followed) leaves
    the folder.  A job file may come from someone else; ``--allow-outside-outputs`` lets it."""
    given = os.path.expanduser(text)
    parts = given.replace("\\", "/").split("/")
    folder = os.path.realpath(out_dir)
    resolved = os.path.realpath(path)
    inside = os.path.commonpath([folder, resolved]) == folder if resolved != folder else False
    if os.path.isabs(given) or ".." in parts or not inside:
        raise _RowError(f"{key} {text} is outside the output folder {os.path.abspath(out_dir)} "
                        f"(-o): refused (resolves to {resolved}; --allow-outside-outputs lets "
                        "a job write there)")


_SAFE = re.compile(r"[^A-Za-z0-9._+@=-]+")


def _default_id(raster, number) -> str:
    stem = os.path.splitext(os.path.basename(str(raster)))[0] if raster else "job"
    return f"{_SAFE.sub('_', stem) or 'job'}-{number}"


def _job(row, source, number, base, defaults, fixed=None) -> Job:
    """A job from one row; a bad row gives a job carrying the error."""
    fixed = fixed or {}
    if isinstance(row, str):  # the reader could not parse the row
        job_id = fixed["id"](str(number)) if "id" in fixed else _default_id(None, number)
        return Job(id=job_id, source=source, error=row, raster=fixed.get("raster", ""))
    raster_value = fixed.get("raster", row.get("raster"))
    job_id = str(row.get("id", "")).strip() or _default_id(raster_value, number)
    if "id" in fixed:
        job_id = fixed["id"](job_id)
    try:
        unknown = sorted(k for k in row if k not in COLUMNS)
        if unknown:
            raise _RowError(f"unknown key(s) {', '.join(map(repr, unknown))}; known keys: "
                            f"{', '.join(COLUMNS)}")
        if raster_value is None:
            raise _RowError("no raster")
        raster = fixed.get("raster") or _resolve(base, raster_value)
        surface = TerrainInputs.from_mapping(row, defaults.terrain).cost_surface
        if surface and row.get("legend") is not None:
            raise _RowError("a cost surface (cost_surface true) holds its costs itself: give "
                            "no legend")
        if surface:
            legend = None  # the defaults' legend is for the jobs that need one
        elif row.get("legend") is not None:
            legend = _resolve(base, row["legend"])
        elif defaults.legend is not None:
            legend = os.path.abspath(defaults.legend)
        else:
            raise _RowError("no legend (give a legend column, --legend, or cost_surface true)")
        start = _starts(row, base)
        starts_file = _resolve(base, row["starts"]) if row.get("starts") else None
        start_raster = _resolve(base, row["start_raster"]) if row.get("start_raster") else None
        if not start and starts_file is None and start_raster is None:
            starts_file, start_raster = defaults.starts_file, defaults.start_raster
        if not start and starts_file is None and start_raster is None:
            raise _RowError("no start (a start column, start_x/start_y, a starts file or a "
                            "start_raster, or --starts / --start-raster)")
        goals = []
        for key in ("goal", "goals"):
            if key in row:
                goals += [_point_or_file(p, base) for p in _points(row[key], key)]
        xy = _xy_columns(row, "goal")
        if xy is not None:
            goals.append(xy)
        cost_raster = _output(row, "cost_raster", None, defaults.out_dir,
                                   defaults.allow_outside)
        direction_raster = _output(row, "direction_raster", None, defaults.out_dir,
                                        defaults.allow_outside)
        allocation_raster = _output(row, "allocation_raster", None, defaults.out_dir,
                                         defaults.allow_outside)
        if not goals and not (cost_raster or direction_raster or allocation_raster):
            raise _RowError("no goal (a job without goals writes a cost_raster, "
                            "direction_raster or allocation_raster)")
        png_default = f"{job_id}.png" if defaults.png else None
        dem = _resolve(base, row["dem"]) if row.get("dem") else defaults.terrain.dem
        rasters = (_named_rasters(row["rasters"], base) if row.get("rasters")
                   else defaults.terrain.rasters)
        given = Points(coords=row.get("coords", defaults.coords),
                       snap=row["snap"] if row.get("snap") not in (None, "") else defaults.snap)
        coords = given.coords
        job = Job(
            id=job_id, raster=raster, legend=legend, start=start, goals=tuple(goals),
            coords=coords, search=SearchOptions.from_mapping(row, defaults.search),
            output=OutputOptions.from_mapping(
                row, defaults.output,
                geojson=_output(row, "geojson", f"{job_id}.geojson" if goals else None,
                                defaults.out_dir, defaults.allow_outside),
                png=_output(row, "png", png_default, defaults.out_dir, defaults.allow_outside),
                cost_raster=cost_raster, direction_raster=direction_raster,
                allocation_raster=allocation_raster),
            source=source, terrain=TerrainInputs(
                dem, rasters, cost_surface=surface,
                friction_per_cell=TerrainInputs.from_mapping(
                    row, defaults.terrain).friction_per_cell if surface else False),
            starts_file=starts_file, start_raster=start_raster, snap=given.snap,
        )
        if not job.outputs:
            raise _RowError("no output (geojson and png are both '-')")
        job.query  # noqa: B018 - made once here for its own checks (allocation values)
        if job.search.battery is not None:
            from ..app.guard import check_battery_query

            check_battery_query(job.query)
        if direction_raster:
            from ..io.directions import check_direction_format

            check_direction_format(job.output.direction_format, job.search.neighbourhood,
                                   job.search.solver)
        return job
    except (_RowError, InputError) as err:
        raster = fixed.get("raster") or (_resolve(base, raster_value) if raster_value else "")
        return Job(id=job_id, raster=raster, source=source, error=str(err))


def jobs_from_rows(rows, base=".", defaults: JobDefaults = JobDefaults()) -> list:
    """Jobs from ``[(source, row)]`` (as :func:`read_rows` gives) or plain dicts (for scripts);
    ``base`` is the directory relative raster and legend paths start from."""
    jobs = []
    for number, item in enumerate(rows, start=1):
        if isinstance(item, tuple):
            source, row = item
        else:
            source, row = f"job {number}", _mapping(item)
        jobs.append(_job(row, source, number, base, defaults))
    return jobs


def load_jobs(path, defaults: JobDefaults = JobDefaults()) -> list:
    """The jobs of a job file (see :func:`read_rows` for the formats)."""
    rows = read_rows(path)
    return jobs_from_rows(rows, os.path.dirname(os.path.abspath(os.fspath(path))), defaults)


def _expand(patterns) -> list:
    rasters = []
    for pattern in patterns:
        pattern = os.path.expanduser(os.fspath(pattern))
        if glob.has_magic(pattern):
            found = sorted(p for p in glob.glob(pattern, recursive=True) if not os.path.isdir(p))
            if not found:
                raise InputError(f"{pattern}: no raster matches")
            rasters += found
        else:
            rasters.append(pattern)  # a missing file fails its jobs, not the batch
    unique = list(dict.fromkeys(os.path.abspath(p) for p in rasters))
    if not unique:
        raise InputError("no raster given")
    return unique


def _names(rasters) -> dict:
    """A short, distinct name per raster: its stem, or its path below the common directory."""
    stems = [os.path.splitext(os.path.basename(p))[0] for p in rasters]
    if len(set(stems)) == len(stems):
        names = stems
    else:
        common = os.path.commonpath([os.path.dirname(p) for p in rasters])
        names = [os.path.splitext(os.path.relpath(p, common))[0].replace(os.sep, "-")
                 for p in rasters]
    return {p: _SAFE.sub("_", n) for p, n in zip(rasters, names)}


def jobs_for_rasters(patterns, queries, defaults: JobDefaults = JobDefaults()) -> list:
    """Every query of the ``queries`` file on every raster ``patterns`` (paths or globs) match.

    The job of query ``Q`` (its ``id``, else its number) on raster ``R`` is ``<R's stem>-<Q>``;
    its outputs default to ``<job id>.geojson`` (and ``.png``).  The query file has the job
    file's columns except ``raster``.
    """
    rows = read_rows(queries)
    base = os.path.dirname(os.path.abspath(os.fspath(queries)))
    for source, row in rows:
        if isinstance(row, dict) and "raster" in row:
            raise InputError(f"{source}: a query file has no raster column (the rasters are "
                             "the command's arguments)")
    rasters = _names(_expand(patterns))
    jobs = []
    for raster, name in rasters.items():
        for number, (source, row) in enumerate(rows, start=1):
            fixed = {"raster": raster,
                     "id": lambda qid, name=name, number=number: f"{name}-{qid}"}
            if isinstance(row, dict) and not str(row.get("id", "")).strip():
                row = {**row, "id": str(number)}
            job = _job(row, f"{source} on {raster}", number, base, defaults, fixed)
            qid = str(row.get("id", "")).strip() if isinstance(row, dict) else str(number)
            jobs.append(dataclasses.replace(job, map_name=name, query_name=qid or str(number)))
    return jobs


def check_jobs(jobs, report=None, sources=()) -> None:
    """Refuse (before any work) two jobs with one id, and any output that would destroy a file:
    one that is the same file (by identity: links and ``..`` included) as an input of any job
    (raster, legend, DEM, auxiliary raster, or a DEM or raster its legend declares), as the job
    or query file (``sources``: ``(label, path)`` pairs), as another output or the report; and outputs whose directory
    cannot be created or written.  Every message names both paths."""
    seen = {}
    dups = []
    for job in jobs:
        if job.id in seen:
            dups.append(f"{job.id!r} ({seen[job.id]} and {job.source})")
        seen.setdefault(job.id, job.source)
    if dups:
        raise InputError(f"job ids must be unique: {'; '.join(dups[:5])}"
                         + (f" and {len(dups) - 5} more" if len(dups) > 5 else ""))
    from ..io.paths import (
        check_writable,
        file_identity,
        input_files,
        output_files,
        writable_directory,
    )

    identity = _cached(file_identity)
    inputs = {}
    for label, path in sources:  # ("the job file", path), ("the query file", path)
        if path and identity(path) is not None:
            inputs.setdefault(identity(path), (label, path))
    legends = {}
    for job in jobs:
        for given, name in _job_inputs(job, legends):
            for what, path in input_files(given, name):  # a VRT's sources too
                ident = identity(path)
                if ident is not None:
                    inputs.setdefault(ident, (f"job {job.id!r} {what}", path))
    owners = {}
    if report is not None and report != "-":
        check_writable(report, "--report", create_dirs=True)
        ident = identity(report)
        if ident in inputs:
            other, other_path = inputs[ident]
            raise InputError(f"--report {report} is the same file as {other} {other_path}: "
                             "refusing to overwrite an input")
        owners[ident] = ("the report", report)
    directories = set()
    for job in jobs:
        for what, path in [item for given, name in job.labelled_outputs
                           for item in output_files(given, name)]:  # a shapefile's side files
            ident = identity(path)
            label = f"job {job.id!r} {what}"
            if ident in inputs:
                other, other_path = inputs[ident]
                raise InputError(f"{label} {path} is the same file as {other} {other_path}: "
                                 "refusing to overwrite an input")
            if ident is not None and ident in owners:
                other, other_path = owners[ident]
                raise InputError(f"{label} {path} and {other} {other_path} are the same file: "
                                 "give each output its own path")
            owners[ident] = (label, path)
            directory = os.path.dirname(os.path.abspath(path))
            if directory not in directories:
                directories.add(directory)
                why = writable_directory(directory)
                if why is not None:
                    raise InputError(f"{label} {path}: {why}")


def _is_point_file(text) -> bool:
    from ..io.points import is_point_file

    return is_point_file(text)


def _cached(func):
    memo = {}

    def call(path):
        if path not in memo:
            memo[path] = func(path)
        return memo[path]
    return call


def _job_inputs(job, legends: dict):
    """``[(what, path)]`` a job reads: its raster, legend, DEM and auxiliary rasters, and those
    its legend declares (each legend parsed once; one that does not parse fails its jobs later)."""
    items = [("raster", job.raster), ("legend", job.legend), ("starts", job.starts_file),
             ("start_raster", job.start_raster)]
    items += [("start", s) for s in job.points.starts if _is_point_file(s)]
    items += [("goal", g) for g in job.goals if _is_point_file(g)]
    if job.terrain.dem:
        items.append(("dem", job.terrain.dem))
    items += [(f"raster {name!r}", path) for name, path in job.terrain.rasters]
    if job.legend and job.error is None:
        if job.legend not in legends:
            from ..errors import AnisonavError
            from ..model.legend import load_legend

            try:
                legends[job.legend] = load_legend(job.legend)
            except AnisonavError:
                legends[job.legend] = None
        legend = legends[job.legend]
        if legend is not None:
            if legend.dem_path:
                items.append(("legend's DEM", legend.dem_path))
            items += [(f"legend's raster {name!r}", path)
                      for name, path in legend.raster_paths.items()]
    return [(what, path) for what, path in items if path]

