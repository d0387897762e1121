#!/usr/bin/env python3
"""Generate the `hillside-gain` sample map.

The paper's Fig. 4, the hillside of Fig. 3 with meadows [50, -1] (a slight gain going downhill).

Writes hillside-gain.tif, legend.yaml and queries.yaml next to this file; deterministic (no randomness).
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
        "hillside-gain",
        "hillside-gain: a straight road climbing a hillside, gain downhill (paper Fig. 4)",
        meadow=(50, -1), zigzag=False, hairpins=False,
    )


if __name__ == "__main__":
    main()
