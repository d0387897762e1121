#!/usr/bin/env python3
"""Generate the `zigzag-hairpins` sample map.

The zig-zag of Fig. 5 made well posed: each turn is a hairpin unit (strong [5, 1], uphill
azimuth 0) that keeps the two road orientations apart.

Writes zigzag-hairpins.tif, legend.yaml and queries.yaml next to this file; deterministic (no randomness).
Run it directly or through `python sample_maps/make_all.py`.
"""
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from _hillside import main  # noqa: E402

if __name__ == "__main__":
    main(Path(__file__).resolve().parent)
