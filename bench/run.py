"""anisonav benchmark (`make bench`): anisonav vs scipy.sparse.csgraph vs scikit-image MCP.

Usage::

    .venv/bin/python bench/run.py                 # full run, writes bench/RESULTS.md
    .venv/bin/python bench/run.py --quick         # smoke run on small maps, prints only
    .venv/bin/python bench/run.py --size 500 -o /tmp/results.md

Every measurement runs in a subprocess of its own (``bench/_worker.py``) so that its peak
memory is its own and its first calls stay out of the timed ones.  See bench/README.md
for what each row means and how fair each comparison is.
"""
from __future__ import annotations

import argparse
import datetime as _dt
import json
import os
import platform
import subprocess
import sys
import tempfile
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
sys.path.insert(0, HERE)

from _cases import SEED, corner_query, descent_query, make_map  # noqa: E402

WORKER = os.path.join(HERE, "_worker.py")
DEFAULT_OUTPUT = os.path.join(HERE, "RESULTS.md")
MB = 1e6
GB_TARGET = 2e9


# ----------------------------------------------------------------------------- machine
def cpu_model() -> str:
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                if line.lower().startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def memory_total() -> str:
    try:
        with open("/proc/meminfo") as fh:
            for line in fh:
                if line.startswith("MemTotal:"):
                    return f"{int(line.split()[1]) / 1024 ** 2:.1f} GiB"
    except OSError:
        pass
    return "unknown"


def versions() -> dict:
    import scipy
    import skimage

    try:
        from importlib.metadata import version
        anisonav_version = version("anisonav")
    except Exception:  # noqa: BLE001
        anisonav_version = "?"
    try:
        commit = subprocess.run(["git", "-C", ROOT, "rev-parse", "--short", "HEAD"],
                                capture_output=True, text=True, timeout=10).stdout.strip()
        dirty = subprocess.run(["git", "-C", ROOT, "status", "--porcelain", "--", "anisonav"],
                               capture_output=True, text=True, timeout=10).stdout.strip()
        if commit and dirty:
            commit += ", with uncommitted changes in anisonav/"
    except Exception:  # noqa: BLE001
        commit = ""
    return {"python": platform.python_version(), "numpy": np.__version__,
            "scipy": scipy.__version__,
            "scikit-image": skimage.__version__,
            "anisonav": anisonav_version + (f" (git {commit})" if commit else "")}


def machine() -> dict:
    try:
        usable = len(os.sched_getaffinity(0))
    except AttributeError:
        usable = os.cpu_count()
    return {"cpu": cpu_model(), "cores": os.cpu_count(), "usable": usable,
            "memory": memory_total(), "os": f"{platform.system()} {platform.release()}",
            "date": _dt.datetime.now(_dt.timezone.utc).strftime("%Y-%m-%d %H:%M UTC"),
            "load": load_average()}


def load_average() -> str:
    try:
        return " ".join(f"{x:.2f}" for x in os.getloadavg())
    except OSError:
        return "?"


#: The last line of this script's part of RESULTS.md: what follows it, the other scripts wrote.
LAST_LINE = "Total benchmark wall time:"


def _keep_scale_section(path, text):
    """Carry over the sections the other benchmark scripts wrote after this script's part
    (the legend check, ``bench/scale_bench.py`` between its markers, the eikonal solver)."""
    from scale_bench import BEGIN, END

    try:
        with open(path, encoding="utf-8") as fh:
            old = fh.read()
    except OSError:
        return text
    if LAST_LINE in old:
        rest = old[old.index(LAST_LINE):].split("\n", 1)[1].strip("\n")
        return text.rstrip("\n") + ("\n\n" + rest + "\n" if rest else "\n")
    if BEGIN not in old or END not in old:
        return text
    section = old[old.index(BEGIN):old.index(END) + len(END)]
    return text.rstrip("\n") + "\n\n" + section + "\n"


# ----------------------------------------------------------------------------- running jobs
def run_job(job: str, params: dict, label: str, env_extra: dict | None = None,
            timeout: float = 1800) -> dict:
    env = dict(os.environ)
    env["PYTHONPATH"] = ROOT + os.pathsep + env.get("PYTHONPATH", "")
    if env_extra:
        env.update(env_extra)
    t0 = time.perf_counter()
    print(f"  {label} ...", end="", file=sys.stderr, flush=True)
    try:
        proc = subprocess.run([sys.executable, WORKER, job, json.dumps(params)],
                              capture_output=True, text=True, env=env, timeout=timeout)
    except subprocess.TimeoutExpired:
        print(f" TIMEOUT after {timeout:.0f} s", file=sys.stderr)
        return {"error": f"timed out after {timeout:.0f} s"}
    wall = time.perf_counter() - t0
    if proc.returncode != 0:
        tail = (proc.stderr.strip().splitlines() or ["?"])[-1]
        print(f" FAILED ({tail})", file=sys.stderr)
        sys.stderr.write(proc.stderr[-3000:])
        return {"error": tail}
    print(f" {wall:.1f} s", file=sys.stderr)
    out = json.loads(proc.stdout.strip().splitlines()[-1])
    out["wall"] = wall
    return out


# ----------------------------------------------------------------------------- formatting
def fs(x) -> str:
    """Seconds with 3 significant digits."""
    if x is None:
        return "—"
    if x >= 100:
        return f"{x:.0f}"
    if x >= 10:
        return f"{x:.1f}"
    if x >= 1:
        return f"{x:.2f}"
    return f"{x:.3f}"


def fm(b) -> str:
    return "—" if b is None else f"{b / MB:,.0f}"


def peak_delta(rec) -> str:
    if not rec or "peak" not in rec:
        return "—"
    return f"{fm(rec['peak'])} (Δ {fm(rec['delta'])})"


def ok(rec) -> bool:
    return bool(rec) and "error" not in rec


def rel(a, b) -> str:
    if a is None or b is None:
        return "—"
    return f"{abs(a - b) / max(abs(a), abs(b), 1e-300):.1e}"


def verdict(value, target, less_equal=False) -> str:
    if value is None:
        return "not measured"
    met = value <= target if less_equal else value < target
    return "**met**" if met else "**missed**"


# ----------------------------------------------------------------------------- the report
def report(cfg, mach, vers, r) -> str:
    n, big, neg = cfg["size"], cfg["large"], cfg["negative_size"]
    a, b, c = r["a"], r["b"], r["c"]
    sa, sb, sn = r["scipy_a"], r["scipy_b"], r["scipy_neg"]
    ma, mb, mc = r["mcp_a"], r["mcp_b"], r["mcp_c"]
    large = r.get("large")
    L = []
    w = L.append
    w("# anisonav benchmark results")
    w("")
    w(f"Generated by `make bench` (`bench/run.py{cfg['argv']}`); do not edit by hand. "
      "See `bench/README.md` for what each row means and how fair each comparison is.")
    w("")
    w("| machine | |")
    w("|---|---|")
    w(f"| date | {mach['date']} |")
    w(f"| CPU | {mach['cpu']} |")
    w(f"| cores | {mach['cores']} logical ({mach['usable']} usable by this process); "
      "every search here is single-threaded |")
    w(f"| memory | {mach['memory']} |")
    w(f"| OS | {mach['os']} |")
    w(f"| load average (1, 5, 15 min) | at start {mach['load']}; at the end {cfg.get('load_end', '?')} "
      "(the machine may be shared: see *Targets* for load-robust ratios) |")
    w("| versions | " + ", ".join(f"{k} {v}" for k, v in vers.items()) + " |")
    w("")
    w(f"Maps are {n} × {n} cells, 32 neighbours, `segment` arc-cost rule, `gains='exact'`; "
      f"seed {SEED}. Times in seconds, the best of {cfg['repeat']} runs after a warm-up "
      "call (first calls excluded; see *Set-up*). Memory: peak RSS of the "
      "measured call in MB (10⁶ bytes), and Δ = that peak minus the RSS just before the "
      "call, each measured in a subprocess of its own.")
    w("")
    w("## Timings and memory")
    w("")
    w("| row | query | anisonav | scipy graph build | scipy search | skimage MCP ⁽ᵐ⁾ | "
      "anisonav peak RSS | scipy peak RSS: build / search | MCP peak RSS |")
    w("|---|---|---:|---:|---:|---:|---:|---:|---:|")

    def settled(rec):
        if not ok(rec):
            return ""
        frac = rec["settled"] / rec["cells"]
        return f"{rec['method']}, settles {frac:.0%} of cells"

    def err(rec):
        return f"failed: {rec.get('error', '?')}" if not ok(rec) else None

    def t(rec, key="seconds"):
        if not ok(rec):
            return err(rec)
        return fs(rec[key])

    def scipy_cells(rec, name="dijkstra"):
        if not ok(rec):
            return err(rec), err(rec), "—"
        return (fs(rec["build"]["seconds"]), f"{fs(rec['search']['seconds'])} ({name})",
                f"{peak_delta(rec['build'])} / {peak_delta(rec['search'])}")

    def mcp_cells(rec):
        if not ok(rec):
            return err(rec), "—"
        return fs(rec["search"]["seconds"]), peak_delta(rec["search"])

    s_build, s_search, s_mem = scipy_cells(sa)
    m_t, m_mem = mcp_cells(ma)
    w(f"| (a) weak/isotropic blobs, {n}² | plan corner → corner, {settled(a)} | "
      f"{t(a)} | {s_build} | {s_search} ⁽¹⁾ | {m_t} | {peak_delta(a) if ok(a) else '—'} | "
      f"{s_mem} | {m_mem} |")
    s_build, s_search, s_mem = scipy_cells(sb, "dijkstra on costs reduced by ℓ")
    m_t, m_mem = mcp_cells(mb)
    w(f"| (b) hill side with gains, {n}² | descent plan, {settled(b)} | {t(b)} | {s_build} | "
      f"{s_search} ⁽²⁾ | {m_t} ⁽ᵐ⁾ | {peak_delta(b) if ok(b) else '—'} | {s_mem} | {m_mem} |")
    if ok(sn):
        w(f"| (b′) the same hill side, {neg}² | descent plan on raw negative weights | "
          f"{fs(sn['anisonav']['seconds'])} | {fs(sn['build']['seconds'])} | "
          f"{fs(sn['bellman_ford']['seconds'])} (bellman_ford); "
          f"{fs(sn['johnson']['seconds'])} (johnson) ⁽³⁾ | — | "
          f"{peak_delta(sn['anisonav'])} | {peak_delta(sn['build'])} / "
          f"{peak_delta(sn['bellman_ford'])} | — |")
    else:
        w(f"| (b′) the same hill side, {neg}² | raw negative weights | — | — | {err(sn)} | — | — | — | — |")
    s_build, s_search, s_mem = scipy_cells(sa)
    m_t, m_mem = mcp_cells(mc)
    w(f"| (c) cost-to-go on map (a), {n}² | full field from the corner, {c.get('method', '')} | "
      f"{t(c)} | {s_build} | {s_search} ⁽¹⁾ | {m_t} | {peak_delta(c) if ok(c) else '—'} | "
      f"{s_mem} | {m_mem} |")
    if large is not None:
        if ok(large):
            w(f"| (L) map (a) kind, {big}² | plan corner → corner, {settled(large)} | "
              f"{fs(large['seconds'])} ⁽⁴⁾ | — | — | — | {peak_delta(large)}; whole process "
              f"{fm(large['process_peak'])} | — | — |")
        else:
            w(f"| (L) map (a) kind, {big}² | plan corner → corner | {err(large)} | — | — | — | — | — | — |")
    w("")
    w("⁽¹⁾ scipy's `dijkstra(indices=start)` has no target, so it always computes the whole "
      "field: rows (a) and (c) show the same run. For (a) the corner goal is also the farthest "
      "cell, so a Dijkstra without heuristic (scipy, MCP) settles every cell anyway; anisonav "
      "uses A*." + (f" The prebuilt graph has {sa['nnz'] / 1e6:.1f} M arcs and holds "
                    f"{sa['graph_bytes'] / MB:,.0f} MB (anisonav: about 1 byte per cell plus "
                    "small per-unit tables); the build's peak is that of the vectorised "
                    "construction." if ok(sa) else "") + "  ")
    w("⁽²⁾ scipy's `dijkstra` is not valid with negative weights (it only warns). The graph "
      "is the same one reduced by anisonav's linear potential ℓ (w − ⟨ℓ, g⟩ ≥ 0, docs/model.md §3), "
      "on which Dijkstra is exact; ⟨ℓ, X_goal − X_start⟩ is added back. It is the same "
      "algorithm anisonav runs, without A*.  ")
    w(f"⁽³⁾ On the raw (negative) weights scipy's `bellman_ford` and `johnson` are the valid "
      f"methods, but they are {'far too slow at ' + str(n) + '²' if n >= 500 else 'slow'}: "
      f"they are timed on a {neg} × {neg} map "
      "instead (once each). For scale: on 250 × 250 (62,500 cells, 2.0 M arcs) they took "
      "277 s and 246 s on this machine when the benchmark was written; their cost grows "
      "like cells × arcs" + (f", so {n}² would take hours.  " if n >= 500 else ".  "))
    if large is not None:
        w("⁽⁴⁾ One run (after the warm-up), not the best of several.  ")
    w("⁽ᵐ⁾ scikit-image `MCP` with the same 32 offsets is a **speed reference only**: it "
      "cannot express anisotropy, charges a move the destination cell's cost whatever the "
      "move's length (`MCP_Geometric`, which weights by length, refuses offsets beyond ±1), "
      "and takes no negative costs. Its per-cell cost is the unit's mean |cost per metre| "
      "over the 32 directions. Its costs are therefore not comparable.")
    w("")

    # ---------------------------------------------------------------- correctness cross-check
    w("## Cost agreement (the peers solve the same graph)")
    w("")
    w("| row | anisonav cost | peer | peer cost | relative difference |")
    w("|---|---:|---|---:|---:|")
    def graph(rec):
        return rec.get("graph_cost", rec["cost"])

    if ok(a) and ok(sa):
        w(f"| (a) graph path | {graph(a):.9g} | scipy dijkstra | {sa['cost']:.9g} | "
          f"{rel(graph(a), sa['cost'])} |")
    if ok(c) and ok(sa):
        w(f"| (c) at the goal of (a) | {c['cost']:.9g} | scipy dijkstra | {sa['cost']:.9g} | "
          f"{rel(c['cost'], sa['cost'])} |")
    if ok(b) and ok(sb):
        w(f"| (b) graph path | {graph(b):.9g} | scipy dijkstra on reduced costs + ⟨ℓ, ΔX⟩ | "
          f"{sb['cost']:.9g} | {rel(graph(b), sb['cost'])} |")
    if ok(sn):
        an = sn["anisonav"]["cost"]
        for name in ("bellman_ford", "johnson"):
            w(f"| (b′) | {an:.9g} | scipy {name} | {sn[name]['cost']:.9g} | "
              f"{rel(an, sn[name]['cost'])} |")
    w("")
    for key, rec in (("a", a), ("b", b)):
        if ok(rec) and "graph_cost" in rec:
            w(f"Refined path ({key}): cost {rec['cost']:.6g} against the graph path's "
              f"{rec['graph_cost']:.6g} ({rel(rec['cost'], rec['graph_cost'])}), "
              f"{rec['vertices']} vertices instead of {rec['graph_vertices']}, "
              f"{rec['switchbacks']} switchback stretch(es).  ")
    w("")
    if ok(b):
        shares = ", ".join(f"{k} {v[0]:.0f} m costing {v[1]:.0f}" for k, v in b["per_unit"].items())
        w(f"Path (b): length {b['length']:.0f}, cost {b['cost']:.1f} ({shares}); "
          f"linear potential ℓ = ({b['potential'][0]:.4f}, {b['potential'][1]:.4f}), "
          f"margin {b['margin']:.4f} per metre (the A* heuristic's scale).")
        w("")

    # ---------------------------------------------------------------- targets
    w("## Targets (issue 3)")
    w("")
    pr = r.get("paired")
    if ok(pr):
        pb = pr["best"]
        w(f"Ratios from the **paired run**: one process runs (a), (b), (c) and scipy's "
          f"`dijkstra` (prebuilt graph of (a)) in turn, {pr['rounds']} rounds, best time of "
          "each, so that a shared machine's changing load hits all four alike. The last "
          "column gives the same ratio from the separate processes of the table above. "
          "Refinement's rows pair each refined plan with the `refine=False` plan of the same "
          "query run just before it in the same round.")
        if "load" in pr:
            w("")
            w("Load average (1, 5, 15 min) during the paired run: at its start "
              f"{' '.join(f'{x:.2f}' for x in pr['load'][0])}, at its end "
              f"{' '.join(f'{x:.2f}' for x in pr['load'][1])} (2 cores).")
    w("")
    w("| ratio | value | target | | separate processes |")
    w("|---|---:|---:|---|---:|")
    r_c = c["seconds"] / sa["search"]["seconds"] if ok(c) and ok(sa) else None
    r_ac = a["seconds"] / c["seconds"] if ok(a) and ok(c) else None
    r_ba = b["seconds"] / a["seconds"] if ok(a) and ok(b) else None
    if ok(pr):
        p_c, p_ac, p_ba = pb["c"] / pb["scipy"], pb["a"] / pb["c"], pb["b"] / pb["a"]
        times = (f" ({fs(pb['c'])} s / {fs(pb['scipy'])} s)", f" ({fs(pb['a'])} s / {fs(pb['c'])} s)",
                 f" ({fs(pb['b'])} s / {fs(pb['a'])} s)")
    else:
        p_c, p_ac, p_ba = r_c, r_ac, r_ba
        times = ("", "", "")
    w(f"| (c) / scipy dijkstra | {_num(p_c)}{times[0]} | < 1.0 | {verdict(p_c, 1.0)} | {_num(r_c)} |")
    w(f"| (a) / (c) | {_num(p_ac)}{times[1]} | < 1 | {verdict(p_ac, 1.0)} | {_num(r_ac)} |")
    w(f"| (b) / (a) | {_num(p_ba)}{times[2]} | ≤ 1.5 | {verdict(p_ba, 1.5, less_equal=True)} | "
      f"{_num(r_ba)} |")
    if ok(pr) and "refine_share" in pr:
        for q in ("a", "b"):
            sh = pr["refine_share"][q]
            w(f"| ({q}) refined / ({q}) graph path (refinement's share, issue 10): median over "
              f"the rounds of refined ÷ the graph plan just before | {_num(sh['wall'])} "
              f"(medians {fs(sh['refined'])} s / {fs(sh['graph'])} s; CPU time "
              f"{_num(sh['cpu'])}; best {fs(pb[q])} s / {fs(pb[f'{q}_graph'])} s) | ≤ 1.2 | "
              f"{verdict(sh['wall'], 1.2, less_equal=True)} | |")
        for q in ("a", "b"):
            sh = pr["refine_share"][q]
            if "alone_cpu" in sh:
                ratio = 1.0 + sh["alone_cpu"] / sh["graph_cpu"]
                w(f"| ({q}) 1 + refinement alone / ({q}) graph path, CPU time (medians) | "
                  f"{_num(ratio)} ({fs(sh['alone_cpu'])} s / {fs(sh['graph_cpu'])} s) | ≤ 1.2 | "
                  f"{verdict(ratio, 1.2, less_equal=True)} | |")
    if large is not None:
        pk = large.get("process_peak") if ok(large) else None
        w(f"| (L) {big}² plan, whole-process peak RSS | "
          f"{'—' if pk is None else f'{pk / 1e9:.2f} GB'} | < 2 GB | {verdict(pk, GB_TARGET)} | |")
    if ok(c) and ok(mc):
        w(f"| (c) / MCP full field (speed reference) | — | — | | "
          f"{_num(c['seconds'] / mc['search']['seconds'])} |")
    w("")

    percell_section(w, r.get("percell"), r)

    w("Arc-slope models (r.walk, Tobler, vertical factors) against fixed units, and several "
      "starts: `bench/arcslope_bench.py`, in [ARCSLOPE.md](ARCSLOPE.md).")
    w("")

    # ---------------------------------------------------------------- set-up and compile
    w("## Set-up and compile time")
    w("")
    w("| | seconds |")
    w("|---|---:|")
    for key, rec in (("a", a), ("b", b)):
        if ok(rec):
            w(f"| ({key}) `compile_field` (label raster → field) / `Planner` (arc tables + potential LP) | "
              f"{fs(rec['field_seconds'])} / {fs(rec['planner_seconds'])} |")
    rec = r["compile_warm"]
    if ok(rec):
        first = max(0.0, rec["first_plan"] - rec["second_plan"])
        ctg = max(0.0, rec["first_cost_to_go"] - rec["second_cost_to_go"])
        w(f"| first call in a new process (nothing is compiled at run time): `plan` / "
          f"`cost_to_go` / label-correcting search (import of anisonav: {fs(rec['import'])}) | "
          f"{fs(first)} / {fs(ctg)} / {fs(rec['label_correcting'])} |")
    else:
        w(f"| first call in a new process | {err(rec)} |")
    w("")
    w("The first-call times are the first call minus a second identical call on a 40 × 40 "
      "map; the label-correcting search (maps with no linear potential) is not used by any row "
      "above and is timed by one call on a 40 × 40 map.")
    w("")

    # ---------------------------------------------------------------- profile
    prof = r.get("profile")
    w("## Profile: where the engine's time goes")
    w("")
    if ok(prof) and ok(c):
        e, le = prof["engine"], prof["specialised"]
        arcs = e["arcs"]
        fn = prof["engine_function"]
        w(f"Map (a) has {arcs / 1e6:.1f} M arcs. A full cost-to-go (row c) settles every cell "
          "and costs each arc leaving it whose head is not settled yet: about half of them "
          "(each pair of neighbours is costed from whichever end is settled first). "
          f"Costing *all* of them once through the engine's `{fn}`, in a plain "
          "compiled loop with no queue (`bench/_profile.py`):")
        w("")
        w("| | seconds | ns per arc of the map | vs (c) |")
        w("|---|---:|---:|---:|")
        w(f"| (c) `cost_to_go`, whole search | {fs(c['seconds'])} | "
          f"{c['seconds'] / arcs * 1e9:.0f} | 100% |")
        w(f"| every arc once through the engine's `{fn}` (half of it is what (c) costs) | "
          f"{fs(e['seconds'])} | {e['seconds'] / arcs * 1e9:.0f} | "
          f"{e['seconds'] / c['seconds']:.0%} |")
        w(f"| reference: a hand-written segment-rule, per-unit-table loop, no run-time "
          f"branches | {fs(le['seconds'])} | "
          f"{le['seconds'] / arcs * 1e9:.0f} | {le['seconds'] / c['seconds']:.0%} |")
        if ok(sa):
            w(f"| scipy `dijkstra` on the prebuilt graph, whole search | "
              f"{fs(sa['search']['seconds'])} | {sa['search']['seconds'] / arcs * 1e9:.0f} | "
              f"{sa['search']['seconds'] / c['seconds']:.0%} |")
        w("")
        same = abs(e["total"] - le["total"]) <= 1e-9 * abs(e["total"]) and e["arcs"] == le["arcs"]
        w(f"Both loops give the same sum of costs ({'identical' if same else 'DIFFERENT'}: "
          f"{e['total']:.6e} over {e['arcs']} arcs; {prof['segment_entries']} crossed-cell "
          "entries per cell for the 32 offsets).")
        w("")
        share = 0.5 * e["seconds"]
        w(f"Estimate: arc costing takes about half of the engine loop, {fs(share)} s, i.e. "
          f"~{share / c['seconds']:.0%} of (c); the heap and bookkeeping take the remaining "
          f"~{fs(max(c['seconds'] - share, 0.0))} s.")
    else:
        w(f"not measured ({(prof or {}).get('error', 'skipped')})")
    w("")
    w(f"{LAST_LINE} {cfg['wall']:.0f} s.")
    return "\n".join(L) + "\n"


def percell_section(w, pc, r=None) -> None:
    """Per-cell costs (``--cost-surface``, ``cost: {raster: NAME}``) against fixed units."""
    w("## Per-cell costs against fixed units (issue 14)")
    w("")
    if not ok(pc):
        w(f"not measured ({(pc or {}).get('error', 'skipped')})")
        w("")
        return
    best, cost = pc["best"], pc["cost"]
    w(f"Map (a)'s labels with one isotropic cost per unit (`bench/_cases.py` PERCELL_COSTS): "
      "the fixed-unit field (a legend; the per-unit arc table) against the cost surface of the "
      "same costs (`--cost-surface`: per-cell coefficients, "
      f"{pc['coefficient_bytes'] / 1e6:.0f} MB, compiled in {fs(pc['surface_seconds'])} s), "
      f"in one process, {pc['rounds']} interleaved rounds, best time of each; 32 neighbours, "
      "segment rule.")
    w("")
    w("| query | fixed units | per-cell costs | ratio | target | | same cost |")
    w("|---|---:|---:|---:|---:|---|---|")
    rows = (("ctg", "percell", "cost-to-go, whole field"),
            ("graph", "percell", "corner to corner plan, graph path"),
            ("plan", "percell", "corner to corner plan, refined"),
            ("ctg", "weakcell", "map (a)'s weak units, costs from rasters: cost-to-go"))
    for q, kind, label in rows:
        base = "weakfixed" if kind == "weakcell" else "fixed"
        f, c = best[f"{q}_{base}"], best[f"{q}_{kind}"]
        same = abs(cost[f"{q}_{base}"] - cost[f"{q}_{kind}"]) <= 1e-9 * abs(cost[f"{q}_{base}"])
        w(f"| {label} | {fs(f)} s | {fs(c)} s | {c / f:.2f} | ≤ 1.5 | "
          f"{verdict(c / f, 1.5, less_equal=True)} | {'yes' if same else 'NO'} |")
    w("")
    gr = r.get("grass") if r is not None else None
    if ok(gr) and "skipped" not in gr:
        w(f"GRASS `r.cost -k` on the same cost surface (1 m cells, 16 neighbours): the module "
          f"{fs(gr['r_cost'])} s (the whole `grass --exec` with import and export "
          f"{fs(gr['grass_wall'])} s); anisonav's cost-to-go `-n 16` {fs(gr['anisonav'])} s, "
          f"r.cost / anisonav {gr['r_cost'] / gr['anisonav']:.2f}; largest relative "
          f"difference of the fields {gr['max_rel']:.1e}.")
        w("")
    elif gr is not None:
        w(f"GRASS row: {gr.get('skipped') or gr.get('error')}.")
        w("")
    w("Isotropic per-cell fields (friction maps, `cost: {raster: NAME}` on isotropic units) "
      "search on one cost per cell (8 bytes, no square root); anisotropic ones on six "
      "coefficients a cell (the last row). Same cost: the graph costs agree to 1e-9.")
    w("")


def _num(x) -> str:
    return "—" if x is None else f"{x:.2f}"


# ----------------------------------------------------------------------------- main
def parse_args(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true",
                    help="smoke run: 150² maps, 300² large plan, 30² negative-weight map, "
                         "2 repeats; prints the table and writes no file unless -o is given")
    ap.add_argument("--size", type=int, default=None, help="side of the main maps (default 1000)")
    ap.add_argument("--large", type=int, default=None,
                    help="side of the large plan (default 4000; 0 skips it)")
    ap.add_argument("--negative-size", type=int, default=None,
                    help="side of the map for scipy's bellman_ford/johnson (default 100)")
    ap.add_argument("--repeat", type=int, default=None, help="timed runs per measurement (default 3)")
    ap.add_argument("--rounds", type=int, default=None,
                    help="interleaved rounds of the paired target-ratio run (default 5)")
    ap.add_argument("-o", "--output", default=None,
                    help="markdown file to write (default bench/RESULTS.md for a full-size run)")
    args = ap.parse_args(argv)
    quick = args.quick
    cfg = {
        "size": args.size or (150 if quick else 1000),
        "large": args.large if args.large is not None else (300 if quick else 4000),
        "negative_size": args.negative_size or (30 if quick else 100),
        "repeat": args.repeat or (2 if quick else 3),
        "rounds": args.rounds or (2 if quick else 5),
    }
    full = not quick and cfg["size"] == 1000 and cfg["large"] == 4000
    cfg["output"] = args.output or (DEFAULT_OUTPUT if full else None)
    given = [a for a in (argv if argv is not None else sys.argv[1:])]
    cfg["argv"] = (" " + " ".join(given)) if given else ""
    return cfg


def main(argv=None):
    cfg = parse_args(argv)
    t_start = time.perf_counter()
    mach, vers = machine(), versions()
    n, big, neg, rep = cfg["size"], cfg["large"], cfg["negative_size"], cfg["repeat"]
    print(f"anisonav benchmark: {n}² maps, large {big or 'skipped'}, negative-weight map {neg}², "
          f"{rep} repeats", file=sys.stderr)
    with tempfile.TemporaryDirectory(prefix="anisonav-bench-") as tmp:
        maps = {}
        for kind, size in (("weak", n), ("hill", n), ("hill", neg)) + ((("weak", big),) if big else ()):
            path = os.path.join(tmp, f"{kind}-{size}.npy")
            if path not in maps.values():
                np.save(path, make_map(kind, size))
            maps[(kind, size)] = path
        a_s, a_g = corner_query(n)
        b_s, b_g = descent_query(n)
        n_s, n_g = descent_query(neg)
        weak, hill = maps[("weak", n)], maps[("hill", n)]
        A = {"map": weak, "legend": "weak", "start": a_s, "goal": a_g, "repeats": rep}
        B = {"map": hill, "legend": "hill", "start": b_s, "goal": b_g, "repeats": rep}
        r = {}
        r["a"] = run_job("anisonav", A | {"query": "plan"}, "(a) anisonav plan")
        r["b"] = run_job("anisonav", B | {"query": "plan"}, "(b) anisonav descent plan")
        r["c"] = run_job("anisonav", A | {"query": "ctg"}, "(c) anisonav cost-to-go")
        r["scipy_a"] = run_job("scipy", A, "(a)/(c) scipy graph build + dijkstra")
        r["scipy_b"] = run_job("scipy", B | {"reduced": True}, "(b) scipy reduced graph + dijkstra")
        r["scipy_neg"] = run_job(
            "scipy-negative",
            {"map": maps[("hill", neg)], "legend": "hill", "start": n_s, "goal": n_g,
             "repeats": rep},
            f"(b') scipy bellman_ford + johnson, {neg}²")
        r["paired"] = run_job("paired", {"a": A, "b": B, "rounds": cfg["rounds"]},
                              f"target ratios, {cfg['rounds']} interleaved rounds in one process")
        r["percell"] = run_job("percell", A | {"rounds": cfg["rounds"]},
                               f"per-cell costs vs fixed units, {cfg['rounds']} interleaved "
                               "rounds in one process")
        r["grass"] = run_job("grass", A, "GRASS r.cost -k on the cost surface (if installed)")
        r["mcp_a"] = run_job("mcp", A | {"query": "plan"}, "(a) skimage MCP")
        r["mcp_b"] = run_job("mcp", B | {"query": "plan"}, "(b) skimage MCP")
        r["mcp_c"] = run_job("mcp", A | {"query": "ctg"}, "(c) skimage MCP")
        if big:
            ls, lg = corner_query(big)
            r["large"] = run_job("anisonav", {"map": maps[("weak", big)], "legend": "weak",
                                              "start": ls, "goal": lg, "repeats": 1,
                                              "query": "plan"}, f"(L) anisonav plan {big}²",
                                 timeout=3600)
        r["compile_warm"] = run_job("compile", {}, "first-call time in a new process")
    cfg["wall"] = time.perf_counter() - t_start
    cfg["load_end"] = load_average()
    text = report(cfg, mach, vers, r)
    print(text)
    if cfg["output"]:
        tmp_out = cfg["output"] + ".tmp"
        text = _keep_scale_section(cfg["output"], text)
        with open(tmp_out, "w", encoding="utf-8") as fh:
            fh.write(text)
        os.replace(tmp_out, cfg["output"])
        print(f"wrote {os.path.relpath(cfg['output'])}", file=sys.stderr)
    failed = [k for k, v in r.items() if v is not None and "error" in v]
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
