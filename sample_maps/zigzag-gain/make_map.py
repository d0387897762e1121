#!/usr/bin/env python3
"""Generate the `zigzag-gain` sample map.

The paper's Fig. 6, the zig-zag of Fig. 5 with meadows [50, -1]. Like `zigzag` it admits
negative-cost loops (exit code 4).

Writes zigzag-gain.tif, legend.yaml and queries.yaml next to this file; deterministic (no randomness).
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
        "zigzag-gain",
        "zigzag-gain: a zig-zag road climbing a hillside, gain downhill, as in the paper (Fig. 6)",
        meadow=(50, -1), zigzag=True, hairpins=False,
    )


if __name__ == "__main__":
    main()
