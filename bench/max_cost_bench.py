"""``max_cost`` in the label-correcting search (maps with gains and no linear potential): the
cost-to-go field from one start with a cap, against the same search without one, side by side
in one process (medians of 3), on two 1000 × 1000 maps with 16 neighbours:

* **two small hill sides** (3 × 3 cells each) on flat ground, whose gains point opposite ways
  (no linear potential serves both): the case the cap's bound (the cap plus the largest gain of
  a simple path) is meant for;
* **eight hill sides** of 20 × 20 cells: 3200 gaining cells already make the bound larger than
  any cost on the map;
* **gains everywhere**: two large hill sides with opposite gains (walled apart: no loop), where
  the planner does not prune (half the map may gain) and the search runs whole, then is masked.

The first capped search of a planner includes the one pass over the arcs that computes the
slack (its own column); later searches of the same planner reuse it.  Writes bench/MAXCOST.md.

    python bench/max_cost_bench.py [--size 1000]
"""
from __future__ import annotations

import argparse
import statistics
import time
from pathlib import Path

import numpy as np

from anisonav import Planner, compile_field, parse_legend

LEGEND = """units:
  - {value: 1, name: north slope, anisotropy: strong, eigenvalues: [10.0, -6.0], azimuth: 0}
  - {value: 2, name: south slope, anisotropy: strong, eigenvalues: [10.0, -6.0], azimuth: 180}
  - {value: 3, name: wall, impassable: true}
  - {value: 5, name: flat, anisotropy: isotropic, eigenvalue: 10.0}
"""


def local_gains(n):
    labels = np.full((n, n), 5, np.uint8)
    rng = np.random.default_rng(0)
    for k in range(8):
        r, c = rng.integers(0, n - 20, 2)
        labels[r:r + 20, c:c + 20] = 1 + k % 2
    return labels


def few_gains(n):
    labels = np.full((n, n), 5, np.uint8)
    labels[n // 2 - 40: n // 2 - 37, n // 4: n // 4 + 3] = 1
    labels[n // 2 + 37: n // 2 + 40, n // 4: n // 4 + 3] = 2
    return labels


def gains_everywhere(n):
    labels = np.full((n, n), 5, np.uint8)
    labels[:, : n // 2 - 2] = 1
    labels[:, n // 2 - 2: n // 2 + 2] = 3
    labels[:, n // 2 + 2:] = 2
    return labels


def timed(func):
    t0 = time.perf_counter()
    out = func()
    return time.perf_counter() - t0, out


def case(name, labels, caps):
    field = compile_field(labels, parse_legend(LEGEND))
    n = labels.shape[0]
    start = (n // 2, n // 4)
    full = Planner(field, neighbourhood=16, relax=False, refine=False)
    assert full.method == "label-correcting", full.method
    full.cost_to_go(start)  # compiled
    base = statistics.median(timed(lambda: full.cost_to_go(start))[0] for _ in range(3))
    rows = []
    for cap in caps:
        capped = Planner(field, neighbourhood=16, relax=False, refine=False, max_cost=cap)
        first, _ = timed(lambda: capped.cost_to_go(start))  # with the slack's pass
        again = statistics.median(timed(lambda: capped.cost_to_go(start))[0] for _ in range(3))
        labelled = capped.search([start], [])[3]
        rows.append((name, cap, base, first, again, labelled, labels.size))
    return rows


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--size", type=int, default=1000)
    args = parser.parse_args(argv)
    n = args.size
    rows = (case("two small hill sides", few_gains(n), [100.0, 400.0])
            + case("eight hill sides", local_gains(n), [100.0, 400.0])
            + case("gains everywhere", gains_everywhere(n), [100.0, 400.0]))
    lines = ["# `max_cost` in the label-correcting search", "",
             f"`python bench/max_cost_bench.py --size {n}`: {n} × {n} cells, 16 neighbours, the "
             "cost-to-go field from one start (medians of 3, seconds, one process, side by "
             "side). *first*: the planner's first capped search, with the pass that computes "
             "the slack; *again*: later searches of the same planner.", "",
             "| map | max_cost | no cap | capped, first | capped, again | cells labelled |",
             "|---|---|---|---|---|---|"]
    for name, cap, base, first, again, labelled, cells in rows:
        lines.append(f"| {name} | {cap:g} | {base:.3f} | {first:.3f} | {again:.3f} | "
                     f"{labelled} of {cells} ({100 * labelled / cells:.1f} %) |")
    text = "\n".join(lines) + "\n"
    Path(__file__).with_name("MAXCOST.md").write_text(text)
    print(text)


if __name__ == "__main__":
    main()
