#!/usr/bin/env python3
"""Generate the `zigzag-gain-hairpins` sample map.

The zig-zag of Fig. 6 (meadows [50, -1]) made well posed with the hairpins of `zigzag-hairpins`.

Writes zigzag-gain-hairpins.tif, legend.yaml and queries.yaml next to this file; deterministic (no randomness).
Run it directly or through `python sample_maps/make_all.py`.
"""
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from _hillside import main  # noqa: E402

if __name__ == "__main__":
    main(Path(__file__).resolve().parent)
