#!/usr/bin/env python3
"""Generate the `zigzag-gain-hairpins` sample map.

The zig-zag of Fig. 6 (meadows [50, -1]) made well posed with the hairpins of `zigzag-hairpins`.

Writes zigzag-gain-hairpins.tif, legend.yaml and queries.yaml next to this file; deterministic (no randomness).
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
        "zigzag-gain-hairpins",
        "zigzag-gain-hairpins: the zig-zag of Fig. 6 with hairpin bends, well posed",
        meadow=(50, -1), zigzag=True, hairpins=True,
    )


if __name__ == "__main__":
    main()
