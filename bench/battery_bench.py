"""A plan with a battery against the plain plan, side by side on the bench maps.

Graph paths (no refinement) and refined paths (the battery's polyline driven segment by
segment), each from one prepared planner and timed as the best of a few runs; the battery is
large and half full, so the two plans are the same search but for the charge's bookkeeping.
Prints one row per map and kind of path with the ratio and the machine's load.

    python bench/battery_bench.py [SIZE]
"""
from __future__ import annotations

import os
import sys
import time

from _cases import LEGENDS, corner_query, descent_query, make_map

from anisonav import Planner, compile_field, parse_legend
from anisonav.search.exact.battery import Battery

RUNS = 3


def best_of(call) -> float:
    times = []
    for _ in range(RUNS):
        t0 = time.perf_counter()
        call()
        times.append(time.perf_counter() - t0)
    return min(times)


def main(size: int) -> None:
    print(f"load {os.getloadavg()[0]:.2f}; {size}² cells, best of {RUNS}")
    print("| map | query | paths | plain (s) | battery (s) | battery / plain |")
    print("|---|---|---|---|---|---|")
    battery = Battery(1e9, "50%")
    for kind, query in (("weak", corner_query), ("hill", descent_query)):
        field = compile_field(make_map(kind, size), parse_legend(LEGENDS[kind]))
        planner = Planner(field)
        start, goal = query(size)
        for paths, refine in (("graph", False), ("refined", True)):
            plain = best_of(lambda: planner.plan(start, [goal], refine=refine))
            charged = best_of(lambda: planner.plan(start, [goal], refine=refine, battery=battery))
            print(f"| {kind} | {query.__name__} | {paths} | {plain:.3f} | {charged:.3f} | "
                  f"{charged / plain:.2f} |")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 1000)
