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

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))

from _hillside import make  # noqa: E402


def main() -> None:
    make(
        HERE,
        "zigzag",
        "zigzag: a zig-zag road climbing a hillside, as in the paper (Fig. 5)",
        meadow=(50, 3), zigzag=True, hairpins=False,
    )


if __name__ == "__main__":
    main()
