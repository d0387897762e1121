"""A plan with a battery against the plain plan, side by side on the bench maps.

Both are graph paths (no refinement) from one prepared planner, each timed as the best of a
few runs; the battery is large and half full, so the two plans are the same search but for the
charge's bookkeeping.  Prints one row per map with the ratio and the machine's load.

    python bench/battery_bench.py [SIZE]
"""
from __future__ import annotations

import os
import sys
import time

from _cases import LEGENDS, corner_query, descent_query, make_map

from anisonav import Planner, compile_field, parse_legend
from anisonav.search.battery import Battery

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
    print("| map | query | plain (s) | battery (s) | battery / plain |")
    print("|---|---|---|---|---|")
    battery = Battery(1e9, "50%")
    for kind, query in (("weak", corner_query), ("hill", descent_query)):
        field = compile_field(make_map(kind, size), parse_legend(LEGENDS[kind]))
        planner = Planner(field, refine=False)
        start, goal = query(size)
        plain = best_of(lambda: planner.plan(start, [goal]))
        charged = best_of(lambda: planner.plan(start, [goal], battery=battery))
        print(f"| {kind} | {query.__name__} | {plain:.3f} | {charged:.3f} | "
              f"{charged / plain:.2f} |")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 1000)
