"""One benchmark measurement, run by ``bench/run.py`` in a subprocess of its own.

``python bench/_worker.py JOB PARAMS_JSON`` prints one JSON line: times in seconds, memory in
bytes.  Running each measurement in a fresh process keeps peaks separable and numba's
compilation out of the other processes.

Peak memory: before each timed call the process's RSS high-water mark is reset (Linux
``/proc/self/clear_refs`` ← 5) and read back after it (``VmHWM``), so ``peak`` is the call's
own peak RSS and ``delta`` = peak − RSS just before the call (what the call itself added).
Freed heap memory is handed back to the OS first (glibc ``malloc_trim``), so that
the RSS before the call holds no reusable free chunks.  Where the reset is not allowed, ``getrusage(RUSAGE_SELF).ru_maxrss`` is used (a process-wide
high-water mark) and ``hwm_reset`` is false.
"""
from __future__ import annotations

import gc
import json
import os
import resource
import statistics
import sys
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)


# ----------------------------------------------------------------------------- memory
def _status_kb(key: str) -> int | None:
    try:
        with open("/proc/self/status") as fh:
            for line in fh:
                if line.startswith(key + ":"):
                    return int(line.split()[1])
    except OSError:
        return None
    return None


def rss_now() -> int:
    kb = _status_kb("VmRSS")
    return (kb or 0) * 1024


def _reset_hwm() -> bool:
    try:
        with open("/proc/self/clear_refs", "w") as fh:
            fh.write("5")
        return True
    except OSError:
        return False


def _malloc_trim() -> None:
    """Return freed heap memory to the OS so that RSS before a call holds no free chunks."""
    try:
        import ctypes

        ctypes.CDLL("libc.so.6").malloc_trim(0)
    except (OSError, AttributeError):
        pass


def process_peak() -> int:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024


class Measure:
    """``with Measure() as m: ...`` → ``m.seconds``, ``m.peak``, ``m.delta`` (bytes)."""

    def __enter__(self):
        gc.collect()
        _malloc_trim()
        self.before = rss_now()
        self.hwm_reset = _reset_hwm()
        self.t0 = time.perf_counter()
        return self

    def __exit__(self, *exc):
        self.seconds = time.perf_counter() - self.t0
        hwm = _status_kb("VmHWM") if self.hwm_reset else None
        self.peak = hwm * 1024 if hwm is not None else process_peak()
        self.delta = max(0, self.peak - self.before)
        return False

    def record(self) -> dict:
        return {"seconds": self.seconds, "peak": self.peak, "delta": self.delta,
                "hwm_reset": self.hwm_reset}


def best(records: list[dict]) -> dict:
    """Fastest time, largest peak and delta over repeats, and every time."""
    return {
        "seconds": min(r["seconds"] for r in records),
        "all_seconds": [r["seconds"] for r in records],
        "peak": max(r["peak"] for r in records),
        "delta": max(r["delta"] for r in records),
        "hwm_reset": all(r["hwm_reset"] for r in records),
    }


# ----------------------------------------------------------------------------- set-up
def _field(path, legend_kind):
    from _cases import LEGENDS

    from anisonav.field import compile_field
    from anisonav.model.legend import parse_legend

    labels = np.load(path)
    legend = parse_legend(LEGENDS[legend_kind], source=f"<bench {legend_kind}>")
    return labels, legend, compile_field(labels, legend, source=os.path.basename(path))


def _warm_up(labels, legend):
    """Plan and cost-to-go on a small corner of the map: numba compiles or loads its cache."""
    from anisonav.field import compile_field
    from anisonav.search.api import Planner

    m = min(40, labels.shape[0], labels.shape[1])
    small = compile_field(np.ascontiguousarray(labels[:m, :m]), legend)
    planner = Planner(small, 32)
    t0 = time.perf_counter()
    planner.plan((0, 0), [(m - 1, m - 1)])
    planner.cost_to_go((0, 0))
    return time.perf_counter() - t0


# ----------------------------------------------------------------------------- jobs
def job_anisonav(p):
    """anisonav ``plan`` (point to point) or ``cost_to_go`` after a warm-up, best of repeats."""
    from anisonav.search.api import Planner

    t0 = time.perf_counter()
    labels, legend, field = _field(p["map"], p["legend"])
    t_field = time.perf_counter() - t0
    warm = _warm_up(labels, legend)
    del labels
    t0 = time.perf_counter()
    planner = Planner(field, 32, "segment", "exact")
    t_planner = time.perf_counter() - t0
    start, goal = tuple(p["start"]), tuple(p["goal"])
    records, out = [], {}
    for _ in range(p["repeats"]):
        with Measure() as m:
            if p["query"] == "plan":
                result = planner.plan(start, [goal])
            else:
                result = planner.cost_to_go(start)
        records.append(m.record())
        if p["query"] == "plan":
            path = result.paths[0]
            out.update(cost=path.cost, settled=result.settled, method=result.method,
                       length=path.length, graph_cost=path.graph_cost,
                       graph_vertices=len(path.cells), vertices=len(path.xy),
                       switchbacks=len(path.switchbacks),
                       per_unit={k: [v.length, v.cost] for k, v in path.per_unit.items()})
        else:
            out.update(cost=float(result.cost[goal]), method=result.method,
                       settled=int(np.isfinite(result.cost).sum()))
        del result
    out.update(best(records))
    out.update(field_seconds=t_field, planner_seconds=t_planner, warm_up_seconds=warm,
               margin=planner.margin, potential=planner.potential.tolist(),
               cells=int(field.unit_index.size), process_peak=process_peak())
    return out


def job_scipy(p):
    """The explicit CSR graph (timed) and ``scipy.sparse.csgraph.dijkstra`` from the start."""
    from _peers import csr_graph, potential_reduction, potential_shift
    from scipy.sparse import csgraph

    from anisonav.search.api import Planner

    _, _, field = _field(p["map"], p["legend"])
    planner = Planner(field, 32, "segment", "exact")
    reduction = potential_reduction(planner) if p.get("reduced") else None
    with Measure() as build:
        graph = csr_graph(field, planner.tables, reduction)
    cols = field.shape[1]
    start, goal = tuple(p["start"]), tuple(p["goal"])
    s_node, g_node = start[0] * cols + start[1], goal[0] * cols + goal[1]
    records = []
    for _ in range(p["repeats"]):
        with Measure() as m:
            dist = csgraph.dijkstra(graph, directed=True, indices=s_node)
        records.append(m.record())
        cost = float(dist[g_node])
        del dist
    shift = potential_shift(planner, start, goal) if reduction is not None else 0.0
    return {"build": build.record(), "search": best(records), "cost": cost + shift,
            "nnz": int(graph.nnz), "graph_bytes": int(graph.data.nbytes + graph.indices.nbytes
                                                      + graph.indptr.nbytes),
            "process_peak": process_peak()}


def job_paired(p):
    """The target ratios, robust to a shared machine's drifting load: in one process, the
    queries (a), (b), (c) and scipy's dijkstra on the prebuilt graph of (a) are run in turn,
    round after round, and each keeps its best time."""
    from _peers import csr_graph
    from scipy.sparse import csgraph

    from anisonav.search.api import Planner
    from anisonav.search.refine.polyline import Refiner, refine_path

    labels_a, legend_a, field_a = _field(p["a"]["map"], p["a"]["legend"])
    labels_b, legend_b, field_b = _field(p["b"]["map"], p["b"]["legend"])
    _warm_up(labels_a, legend_a)
    _warm_up(labels_b, legend_b)
    del labels_a, labels_b
    planner_a = Planner(field_a, 32, "segment", "exact")
    planner_b = Planner(field_b, 32, "segment", "exact")
    graph = csr_graph(field_a, planner_a.tables)
    a_s, a_g = tuple(p["a"]["start"]), tuple(p["a"]["goal"])
    b_s, b_g = tuple(p["b"]["start"]), tuple(p["b"]["goal"])
    s_node = a_s[0] * field_a.shape[1] + a_s[1]
    # refinement on its own: the refined polyline of each query's graph path, as plan() does it
    graph_paths = {"a": planner_a.plan(a_s, [a_g], refine=False).paths[0],
                   "b": planner_b.plan(b_s, [b_g], refine=False).paths[0]}
    refiners = {"a": Refiner(field_a, planner_a.tables), "b": Refiner(field_b, planner_b.tables)}
    calls = {
        "a_graph": lambda: planner_a.plan(a_s, [a_g], refine=False),
        "a": lambda: planner_a.plan(a_s, [a_g]),
        "b_graph": lambda: planner_b.plan(b_s, [b_g], refine=False),
        "b": lambda: planner_b.plan(b_s, [b_g]),
        "a_refine": lambda: refine_path(refiners["a"], graph_paths["a"]),
        "b_refine": lambda: refine_path(refiners["b"], graph_paths["b"]),
        "c": lambda: planner_a.cost_to_go(a_s),
        "scipy": lambda: csgraph.dijkstra(graph, directed=True, indices=s_node),
    }
    times = {name: [] for name in calls}
    cpu = {name: [] for name in calls}
    load_start = os.getloadavg()
    for _ in range(p["rounds"]):
        for name, call in calls.items():
            gc.collect()
            t0, c0 = time.perf_counter(), time.process_time()
            result = call()
            times[name].append(time.perf_counter() - t0)
            cpu[name].append(time.process_time() - c0)
            del result
    # refinement's share, each round's refined plan over the graph plan run just before it
    # (the load of that moment hits both): medians over the rounds, wall and CPU time
    share = {q: {"wall": statistics.median(r / g for r, g in zip(times[q], times[f"{q}_graph"])),
                 "cpu": statistics.median(r / g for r, g in zip(cpu[q], cpu[f"{q}_graph"])),
                 "refined": statistics.median(times[q]),
                 "graph": statistics.median(times[f"{q}_graph"]),
                 "alone_cpu": statistics.median(cpu[f"{q}_refine"]),
                 "graph_cpu": statistics.median(cpu[f"{q}_graph"])}
             for q in ("a", "b")}
    return {"best": {k: min(v) for k, v in times.items()}, "all": times, "cpu": cpu,
            "rounds": p["rounds"], "refine_share": share,
            "load": [load_start, os.getloadavg()]}


def _per_cell_weak(labels):
    """Row (a)'s weak field, and the same costs given per cell (weak units' costs from rasters)."""
    import re

    from _cases import WEAK_LEGEND

    from anisonav.field import compile_field
    from anisonav.model.legend import parse_legend
    from anisonav.terrain import compile_terrain_field

    legend = parse_legend(WEAK_LEGEND)
    rasters = {}
    text = "rasters: {%s}\n" % ", ".join(f"a{u.value}: a{u.value}.tif" for u in legend.units)
    for line in WEAK_LEGEND.splitlines():
        match = re.search(r"value: (\d+).*anisotropy: weak, eigenvalues: \[(\S+), (\S+)\]", line)
        if match:
            value, along, across = match.groups()
            rasters[f"a{value}"] = np.full(labels.shape, float(along))
            line = line.replace(f"eigenvalues: [{along}, {across}]",
                                f"eigenvalues: [{{raster: a{value}}}, {across}]")
        text += line + "\n"
    per_cell = parse_legend(text)
    return compile_field(labels, legend), compile_terrain_field(labels, per_cell, rasters=rasters)


def job_percell(p):
    """Per-cell costs against fixed units, side by side (issue 14): one map, two fields with
    the same costs — an isotropic legend (one cost per unit: the per-unit table) and the cost
    surface of those costs (``--cost-surface``: per-cell coefficients) — whose cost-to-go
    field and corner-to-corner plan run in turn, round after round, best time of each."""
    from _cases import PERCELL_COSTS, PERCELL_LEGEND

    from anisonav.field import compile_field
    from anisonav.model.legend import parse_legend
    from anisonav.search.api import Planner
    from anisonav.terrain.surface import cost_surface_field

    labels = np.load(p["map"])
    legend = parse_legend(PERCELL_LEGEND, source="<bench per-cell>")
    fixed = compile_field(labels, legend)
    t0 = time.perf_counter()
    costs = np.asarray(PERCELL_COSTS, dtype=float)[labels]
    surface = cost_surface_field(costs)
    t_surface = time.perf_counter() - t0
    m = min(40, labels.shape[0])
    for small in (compile_field(np.ascontiguousarray(labels[:m, :m]), legend),
                  cost_surface_field(np.ascontiguousarray(costs[:m, :m]))):
        warm = Planner(small, 32)
        warm.plan((0, 0), [(m - 1, m - 1)])
        warm.cost_to_go((0, 0))
    # the weak map of row (a) with its fixed units, and with each weak unit's costs from a
    # raster holding them (the same costs; the general per-cell path: six coefficients a cell)
    weak = _per_cell_weak(labels)
    del labels, costs
    planners = {"fixed": Planner(fixed, 32), "percell": Planner(surface, 32),
                "weakfixed": Planner(weak[0], 32), "weakcell": Planner(weak[1], 32)}
    start, goal = tuple(p["start"]), tuple(p["goal"])
    queries = {"ctg": lambda pl: pl.cost_to_go(start),
               "graph": lambda pl: pl.plan(start, [goal], refine=False),
               "plan": lambda pl: pl.plan(start, [goal])}
    calls = {f"{q}_{kind}": (lambda q=q, pl=pl: queries[q](pl))
             for q in queries for kind, pl in planners.items()
             if q == "ctg" or not kind.startswith("weak")}
    times = {name: [] for name in calls}
    costs_out = {}
    for _ in range(p["rounds"]):
        for name, call in calls.items():
            gc.collect()
            t0 = time.perf_counter()
            result = call()
            times[name].append(time.perf_counter() - t0)
            costs_out[name] = (float(result.cost[goal]) if name.startswith("ctg")
                               else float(result.paths[0].graph_cost))
            del result
    return {"best": {k: min(v) for k, v in times.items()}, "all": times, "rounds": p["rounds"],
            "cost": costs_out, "surface_seconds": t_surface,
            "coefficient_bytes": int(surface.coefficients.nbytes),
            "methods": {k: pl.method for k, pl in planners.items()},
            "buckets": {k: pl.uses_buckets for k, pl in planners.items()}}


def job_grass(p):
    """GRASS ``r.cost -k`` (16 neighbours, where ``grass`` is installed) on the cost surface of
    the per-cell row, against anisonav's cost-to-go with ``--cost-surface -n 16``: the module's
    own time (r.in.gdal and r.out.gdal excluded), the whole command's, and the largest relative
    difference of the fields (r.cost charges per cell width: anisonav's / the cell size)."""
    import shutil
    import subprocess
    import tempfile

    import rasterio
    from _cases import PERCELL_COSTS
    from _peers import write_r_cost_script
    from rasterio.transform import from_origin

    from anisonav.search.api import Planner
    from anisonav.terrain.surface import cost_surface_field

    grass = shutil.which("grass")
    if grass is None:
        return {"skipped": "grass is not installed"}
    costs = np.asarray(PERCELL_COSTS, dtype=float)[np.load(p["map"])]
    rows, cols = costs.shape
    start = tuple(p["start"])
    transform = from_origin(500000.0, 5000000.0, 1.0, 1.0)
    with tempfile.TemporaryDirectory(prefix="anisonav-grass-") as tmp:
        tif = os.path.join(tmp, "friction.tif")
        with rasterio.open(tif, "w", driver="GTiff", width=cols, height=rows, count=1,
                           dtype="float64", crs="EPSG:32632", transform=transform) as dst:
            dst.write(costs, 1)
        x, y = transform * (start[1] + 0.5, start[0] + 0.5)
        script = os.path.join(tmp, "run.sh")
        write_r_cost_script(script, x, y, knight=True)
        t0 = time.perf_counter()
        done = subprocess.run([grass, "--tmp-location", "EPSG:32632", "--exec", "bash", script],
                              cwd=tmp, capture_output=True, text=True)
        wall = time.perf_counter() - t0
        if done.returncode != 0:
            return {"error": done.stderr.strip().splitlines()[-1] if done.stderr else "grass"}
        with open(os.path.join(tmp, "times.txt")) as fh:
            a, b = (float(v) for v in fh.read().split())
        with rasterio.open(os.path.join(tmp, "cost.tif")) as src:
            theirs = src.read(1)
    planner = Planner(cost_surface_field(costs, transform=transform), 16)  # 1 m, projected
    planner.cost_to_go((0, 0))  # the first search's allocations out of the timing
    times = []
    for _ in range(p["repeats"]):
        t0 = time.perf_counter()
        ours = planner.cost_to_go(start).cost
        times.append(time.perf_counter() - t0)
    rel = float(np.max(np.abs(ours - theirs) / np.maximum(np.abs(theirs), 1e-300)))
    return {"r_cost": b - a, "grass_wall": wall, "anisonav": min(times), "max_rel": rel}


def job_arcslope(p):
    """Arc-slope models (issue 14) against today's fixed-unit search, side by side: in one
    process, cost-to-go fields over the same labels (isotropic frictions) with and without a
    ``slope_model:`` (r.walk, Tobler, vertical factor; the DEM of ``_cases.dem_map``), and from
    ten starts at once, round after round, each keeping its best time."""
    from _cases import CELL_METRES, FRICTION_LEGEND, SLOPE_MODELS, dem_map, spread_starts
    from affine import Affine

    from anisonav.field import compile_field
    from anisonav.model.legend import parse_legend
    from anisonav.search.api import Planner
    from anisonav.terrain.compile import compile_terrain_field

    labels = np.load(p["map"])
    size = labels.shape[0]
    dem = dem_map(size)
    transform = Affine(CELL_METRES, 0, 0, 0, -CELL_METRES, 0)
    base = compile_field(labels, parse_legend(FRICTION_LEGEND), transform=transform)
    fields = {"fixed": base}
    for name, block in SLOPE_MODELS.items():
        legend = parse_legend(f"slope_model: {block}\n" + FRICTION_LEGEND)
        fields[name] = compile_terrain_field(labels, legend, dem=dem, transform=transform)
    n = p["neighbourhood"]
    planners = {k: Planner(f, n, refine=False) for k, f in fields.items()}
    start = (0, 0)
    starts = spread_starts(size)
    m = min(40, size)  # warm-up: numba loads (or compiles) every kernel used below
    for k, f in fields.items():
        small = compile_terrain_field(np.ascontiguousarray(labels[:m, :m]), f.legend,
                                      dem=np.ascontiguousarray(dem[:m, :m]), transform=transform)
        Planner(small, n, refine=False).cost_to_go((0, 0))
        Planner(small, n, refine=False).cost_to_go(starts=[(0, 0), (m - 1, m - 1)])
    calls = {k: (lambda pl=pl: pl.cost_to_go(start)) for k, pl in planners.items()}
    calls["fixed_10_starts"] = lambda: planners["fixed"].cost_to_go(starts=starts)
    calls["r.walk_10_starts"] = lambda: planners["r.walk"].cost_to_go(starts=starts)
    times = {name: [] for name in calls}
    for _ in range(p["rounds"]):
        for name, call in calls.items():
            gc.collect()
            t0 = time.perf_counter()
            result = call()
            times[name].append(time.perf_counter() - t0)
            del result
    methods = {k: ("buckets" if pl.uses_buckets else pl.method) for k, pl in planners.items()}
    return {"best": {k: min(v) for k, v in times.items()}, "all": times, "rounds": p["rounds"],
            "neighbourhood": n, "methods": methods, "size": size}


def job_scipy_negative(p):
    """Negative weights, raw costs: scipy's ``bellman_ford`` and ``johnson`` vs anisonav."""
    from _peers import csr_graph
    from scipy.sparse import csgraph

    from anisonav.search.api import Planner

    labels, legend, field = _field(p["map"], p["legend"])
    _warm_up(labels, legend)
    planner = Planner(field, 32, "segment", "exact")
    start, goal = tuple(p["start"]), tuple(p["goal"])
    records = []
    for _ in range(p["repeats"]):
        with Measure() as m:
            result = planner.plan(start, [goal])
        records.append(m.record())
    out = {"anisonav": best(records) | {"cost": result.paths[0].cost,
                                        "method": result.method}}
    with Measure() as build:
        graph = csr_graph(field, planner.tables)
    out["build"] = build.record()
    out["min_weight"] = float(graph.data.min())
    cols = field.shape[1]
    s_node, g_node = start[0] * cols + start[1], goal[0] * cols + goal[1]
    for name in ("bellman_ford", "johnson"):
        with Measure() as m:
            dist = getattr(csgraph, name)(graph, directed=True, indices=s_node)
        out[name] = m.record() | {"cost": float(dist[g_node])}
    out["process_peak"] = process_peak()
    return out


def job_mcp(p):
    """``skimage.graph.MCP`` with the same 32 offsets on per-cell isotropic-equivalent costs."""
    from _peers import isotropic_equivalent, mcp_offsets
    from skimage.graph import MCP

    from anisonav.search.api import Planner

    _, _, field = _field(p["map"], p["legend"])
    planner = Planner(field, 32, "segment", "exact")
    costs = isotropic_equivalent(field, planner.tables)
    offsets = mcp_offsets(planner.tables)
    start, goal = tuple(p["start"]), tuple(p["goal"])
    ends = [goal] if p["query"] == "plan" else None
    records, inits = [], []
    for _ in range(p["repeats"]):
        with Measure() as m_init:
            mcp = MCP(costs, offsets=offsets, fully_connected=True)
        inits.append(m_init.record())
        with Measure() as m:
            cum, _ = mcp.find_costs([start], ends)
        records.append(m.record())
        reached = int(np.isfinite(cum).sum())
        cost = float(cum[goal])
        del mcp, cum
    return {"init": best(inits), "search": best(records), "reached": reached,
            "cost": cost, "process_peak": process_peak()}


def job_compile(p):
    """First calls in a fresh process: numba compilation (empty cache) or cache loading."""
    t0 = time.perf_counter()
    from _cases import LEGENDS, make_map

    import anisonav.search.api  # noqa: F401  (numba, the kernels' modules)
    from anisonav.field import compile_field
    from anisonav.model.legend import parse_legend
    from anisonav.search.api import Planner
    t_import = time.perf_counter() - t0

    labels = make_map("weak", 40)
    field = compile_field(labels, parse_legend(LEGENDS["weak"]))
    planner = Planner(field, 32)
    times = {}
    for name in ("first_plan", "second_plan"):
        t0 = time.perf_counter()
        planner.plan((0, 0), [(39, 39)])
        times[name] = time.perf_counter() - t0
    for name in ("first_cost_to_go", "second_cost_to_go"):
        t0 = time.perf_counter()
        planner.cost_to_go((0, 0))
        times[name] = time.perf_counter() - t0
    # The label-correcting kernel (maps with no linear potential); not used by the benchmark.
    t0 = time.perf_counter()
    _compile_bellman()
    times["label_correcting"] = time.perf_counter() - t0
    return {"import": t_import, **times,
            "cache_dir": os.environ.get("NUMBA_CACHE_DIR", "(package __pycache__)")}


ZIGZAG_LEGEND = """\
units:
  - {value: 1, name: meadow, anisotropy: strong, eigenvalues: [50, -1], azimuth: 0}
  - {value: 2, name: road_ne, anisotropy: strong, eigenvalues: [5, -3], azimuth: 45}
  - {value: 3, name: road_nw, anisotropy: strong, eigenvalues: [5, -3], azimuth: 315}
"""


def _compile_bellman():
    """One label-correcting search (public API) on a 40 × 40 map with no linear potential."""
    from anisonav.field import compile_field
    from anisonav.model.legend import parse_legend
    from anisonav.search.api import find_negative_loop

    labels = np.ones((40, 40), dtype=np.uint8)
    labels[:, 18:20] = 2
    labels[:, 20:22] = 3
    find_negative_loop(compile_field(labels, parse_legend(ZIGZAG_LEGEND)))


JOBS = {
    "anisonav": job_anisonav,
    "scipy": job_scipy,
    "scipy-negative": job_scipy_negative,
    "paired": job_paired,
    "percell": job_percell,
    "grass": job_grass,
    "arcslope": job_arcslope,
    "mcp": job_mcp,
    "compile": job_compile,
}


def main(argv):
    job, params = argv[1], json.loads(argv[2])
    out = JOBS[job](params)
    sys.stdout.write("\n" + json.dumps(out) + "\n")


if __name__ == "__main__":
    main(sys.argv)
