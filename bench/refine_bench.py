"""Refinement's share of a plan on the bench maps: rows (a) (weak map, corner to corner) and
(b) (hill map, the descent), each round a ``refine=False`` plan, the refined plan and the
refinement of the graph path alone (``refine_path``), medians over the rounds (wall and CPU
time: the CPU time is this process's, whatever else the machine runs).

    python bench/refine_bench.py [--size 1000] [--rounds 5] [--package DIR]

``--package`` imports anisonav from another checkout (e.g. an older commit's, to time its
kernels against this one's in the same session); its kernels are warmed up before timing.
"""
from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import time
from pathlib import Path


def _import_from(package: str | None) -> None:
    if package is None:
        return
    # an editable install's finder would shadow the other checkout
    sys.meta_path[:] = [f for f in sys.meta_path if "editable" not in type(f).__module__]
    sys.path.insert(0, package)


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--size", type=int, default=1000)
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--package", default=None)
    args = ap.parse_args(argv)
    _import_from(args.package)
    sys.path.insert(0, str(Path(__file__).parent))
    from _cases import LEGENDS, corner_query, descent_query, make_map

    import anisonav
    from anisonav.field import compile_field
    from anisonav.model.legend import parse_legend
    from anisonav.search.api import Planner
    from anisonav.search.refine.polyline import Refiner, refine_path

    queries = {"a": ("weak", corner_query(args.size)), "b": ("hill", descent_query(args.size))}
    setups = {}
    for q, (kind, (start, goal)) in queries.items():
        field = compile_field(make_map(kind, args.size), parse_legend(LEGENDS[kind]))
        planner = Planner(field, 32, "segment", "exact")
        planner.plan(start, [goal])  # warm: kernels compiled or loaded, tables built
        graph = planner.plan(start, [goal], refine=False).paths[0]
        setups[q] = (planner, start, goal, Refiner(field, planner.tables), graph)
    times = {f"{q}_{k}": [] for q in queries for k in ("graph", "refined", "refine")}
    cpu = {k: [] for k in times}
    load = os.getloadavg()
    for _ in range(args.rounds):
        for q, (planner, start, goal, refiner, graph) in setups.items():
            for kind, call in (("graph", lambda: planner.plan(start, [goal], refine=False)),
                               ("refined", lambda: planner.plan(start, [goal])),
                               ("refine", lambda: refine_path(refiner, graph))):
                t0, c0 = time.perf_counter(), time.process_time()
                call()
                times[f"{q}_{kind}"].append(time.perf_counter() - t0)
                cpu[f"{q}_{kind}"].append(time.process_time() - c0)
    out = {"anisonav": os.path.dirname(anisonav.__file__), "size": args.size,
           "load": [load, os.getloadavg()],
           "median": {k: statistics.median(v) for k, v in times.items()},
           "best": {k: min(v) for k, v in times.items()},
           "cpu_median": {k: statistics.median(v) for k, v in cpu.items()}}
    for q in queries:
        out[f"{q}_share"] = statistics.median(
            r / g for r, g in zip(times[f"{q}_refined"], times[f"{q}_graph"]))
        out[f"{q}_alone_share"] = out["median"][f"{q}_refine"] / out["median"][f"{q}_graph"]
        out[f"{q}_alone_cpu_share"] = (out["cpu_median"][f"{q}_refine"]
                                       / out["cpu_median"][f"{q}_graph"])
    print(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
