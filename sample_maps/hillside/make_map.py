#!/usr/bin/env python3
"""Generate the `hillside` sample map.

The paper's Fig. 3, a straight road (strong [5, -3], azimuth 45) across a hillside (meadow
strong [50, 3], uphill north).

Writes hillside.tif, legend.yaml and queries.yaml next to this file; deterministic (no randomness).
Run it directly or through `python sample_maps/make_all.py`.
"""
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from _hillside import main  # noqa: E402

if __name__ == "__main__":
    main(Path(__file__).resolve().parent)
