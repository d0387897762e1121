#!/usr/bin/env python3
"""Generate the `zigzag-hairpins` sample map.

The zig-zag of Fig. 5 made well posed: each turn is a hairpin unit (strong [5, 1], uphill
azimuth 0) that keeps the two road orientations apart.

Writes zigzag-hairpins.tif, legend.yaml and queries.yaml next to this file; deterministic (no randomness).
Run it directly or through `python sample_maps/make_all.py`.
"""
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))

from _hillside import make  # noqa: E402


def main() -> None:
    make(
        HERE,
        "zigzag-hairpins",
        "zigzag-hairpins: the zig-zag of Fig. 5 with hairpin bends, well posed",
        meadow=(50, 3), zigzag=True, hairpins=True,
    )


if __name__ == "__main__":
    main()
