#!/usr/bin/env python3
"""Regenerate the pictures of docs/battery.md: each one the overlays of two battery plans side
by side, as `anisonav plan --battery ... --png` draws them (the path coloured by its charge).

    .venv/bin/python docs/battery/pictures.py          # or: make battery-pictures

Deterministic: the overlays are anisonav's own pixels (docs/overlays.md), composed here with
numpy and written by anisonav's PNG writer; tests/test_battery.py checks that the committed
pictures are what this script draws.
"""
from __future__ import annotations

import sys
import tempfile
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
MAPS = ROOT / "sample_maps"
GAP = 8
SIZE = 720

#: picture → [(map, start, goal, battery options)], left to right.
PICTURES = {
    "descent.png": [
        ("hillside-gain", "62,4", "40,96", ["--battery", "3000", "--charge", "10%"]),
        ("hillside-gain", "62,4", "40,96", ["--battery", "1000", "--charge", "10%"]),
    ],
    "detour.png": [
        ("battery-detour", "13,10", "63,19", ["--battery", "1600", "--charge", "1000"]),
        ("battery-detour", "13,10", "63,19", ["--battery", "1600", "--charge", "900"]),
    ],
}


def overlay(folder: Path, name: str, start: str, goal: str, extra: list) -> np.ndarray:
    """The RGB pixels of one plan's overlay."""
    import imageio.v3 as iio

    from anisonav.cli.main import cli

    png = folder / f"{name}-{len(list(folder.iterdir()))}.png"
    cli.main(["plan", str(MAPS / name / f"{name}.tif"), "--legend",
              str(MAPS / name / "legend.yaml"), "--pixel", "--start", start, "--goal", goal,
              *extra, "--png", str(png), "--png-size", str(SIZE), "-o",
              str(png.with_suffix(".geojson"))], standalone_mode=False)
    return np.asarray(iio.imread(png))[..., :3]


def pictures() -> dict:
    """``{file name: RGB array}`` of every picture."""
    from anisonav.testing import side_by_side

    with tempfile.TemporaryDirectory() as tmp:
        return {name: side_by_side([overlay(Path(tmp), *panel) for panel in panels], GAP)
                for name, panels in PICTURES.items()}


def main() -> None:
    from anisonav.render import encode_png

    for name, rgb in pictures().items():
        (HERE / name).write_bytes(encode_png(rgb))
        print(f"wrote {HERE / name}", file=sys.stderr)


if __name__ == "__main__":
    main()
