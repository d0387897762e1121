#!/usr/bin/env python3
"""Generate the `hillside` sample map.

The paper's Fig. 3, a straight road (strong [5, -3], azimuth 45) across a hillside (meadow
strong [50, 3], uphill north).

Writes hillside.tif, legend.yaml and queries.yaml next to this file; deterministic (no randomness).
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
        "hillside",
        "hillside: a straight road climbing a hillside (paper Fig. 3)",
        meadow=(50, 3), zigzag=False, hairpins=False,
    )


if __name__ == "__main__":
    main()
