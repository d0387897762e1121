#!/usr/bin/env python3
"""Generate the `zigzag` sample map.

The paper's Fig. 5, a zig-zag road (legs azimuth 45 / 315, strong [5, -3]) on the hillside with
meadows [50, 3]. The legs touch at the turns, which admits negative-cost loops: anisonav refuses
to plan here (exit code 4).

Writes zigzag.tif, legend.yaml and queries.yaml next to this file; deterministic (no randomness).
Run it directly or through `python sample_maps/make_all.py`.
"""
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from _hillside import main  # noqa: E402

if __name__ == "__main__":
    main(Path(__file__).resolve().parent)
