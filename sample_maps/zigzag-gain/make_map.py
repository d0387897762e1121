#!/usr/bin/env python3
"""Generate the `zigzag-gain` sample map.

The paper's Fig. 6, the zig-zag of Fig. 5 with meadows [50, -1]. Like `zigzag` it admits
negative-cost loops (exit code 4).

Writes zigzag-gain.tif, legend.yaml and queries.yaml next to this file; deterministic (no randomness).
Run it directly or through `python sample_maps/make_all.py`.
"""
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from _hillside import main  # noqa: E402

if __name__ == "__main__":
    main(Path(__file__).resolve().parent)
