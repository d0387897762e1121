"""Overlay and cost-plot rendering: deterministic bytes, colours, sizes, no metadata."""
from __future__ import annotations

import io

import imageio.v3 as iio
import numpy as np
import pytest
from legends import EXAMPLE_LEGEND

from anisonav.model.legend import parse_legend
from anisonav.render import (
    IMPASSABLE_COLOUR,
    NODATA_COLOURS,
    UNIT_PALETTE,
    render_cost_plot,
    render_overlay,
    unit_colours,
)

# The example legend plus a meadow.
LEGEND = parse_legend(EXAMPLE_LEGEND.replace("nodata: impassable\n", """\
  - value: 4
    name: meadow
    anisotropy: isotropic
    eigenvalue: 4
nodata: impassable
"""))


def labels():
    a = np.ones((30, 40), dtype=np.uint8)
    a[5:15, 5:20] = 2
    a[20:28, 25:38] = 3
    a[0:10, 30:40] = 4
    a[28:, :4] = 255
    return a


def chunks(png: bytes):
    """PNG chunk types, in order."""
    pos, out = 8, []
    while pos < len(png):
        length = int.from_bytes(png[pos:pos + 4], "big")
        out.append(png[pos + 4:pos + 8].decode("ascii"))
        pos += 12 + length
    return out


def hex_rgb(h):
    return [int(h[i:i + 2], 16) for i in (1, 3, 5)]


def test_unit_colours_palette_is_fixed():
    colours = unit_colours(LEGEND)
    assert colours == {"road": "#7f7f7f", "orchard": UNIT_PALETTE[0], "lake": IMPASSABLE_COLOUR,
                       "meadow": UNIT_PALETTE[1]}


def test_overlay_deterministic_and_metadata_free():
    path = np.array([[2, 2], [10, 22], [25, 20], [29, 39]])
    kwargs = dict(paths=[path], starts=[(2, 2)], goals=[(29, 39)], nodata=255)
    a = render_overlay(labels(), LEGEND, **kwargs)
    b = render_overlay(labels(), LEGEND, **kwargs)
    assert a == b
    assert a[:8] == b"\x89PNG\r\n\x1a\n"
    kinds = chunks(a)
    assert kinds[0] == "IHDR" and kinds[-1] == "IEND"
    assert not {"tEXt", "zTXt", "iTXt", "tIME"} & set(kinds)
    assert b"matplotlib" not in a.lower() and b"pillow" not in a.lower()


def test_overlay_colours_and_size():
    img = iio.imread(io.BytesIO(render_overlay(labels(), LEGEND, nodata=255)))
    # small rasters are enlarged by a whole factor: 40 columns → 800 pixels
    assert img.shape == (600, 800, 3)
    k = 20
    assert img[3 * k + 5, 3 * k + 5].tolist() == hex_rgb("#7f7f7f")          # road
    assert img[10 * k + 5, 10 * k + 5].tolist() == hex_rgb(UNIT_PALETTE[0])  # orchard
    lake = img[20 * k:28 * k, 25 * k:38 * k].reshape(-1, 3)
    assert hex_rgb(IMPASSABLE_COLOUR) in lake.tolist()                        # hatched
    assert len({tuple(p) for p in lake.tolist()}) == 2
    nodata = img[28 * k:, :4 * k].reshape(-1, 3).tolist()
    assert {tuple(p) for p in nodata} == {tuple(hex_rgb(c)) for c in NODATA_COLOURS}


def test_overlay_draws_paths_markers_and_loop():
    plain = iio.imread(io.BytesIO(render_overlay(labels(), LEGEND, nodata=255)))
    drawn = iio.imread(io.BytesIO(render_overlay(
        labels(), LEGEND, paths=[np.array([[15, 2], [15, 24]]), np.array([[18, 2], [18, 24]])],
        starts=[(15, 2)], goals=[(15, 24), (18, 24)], nodata=255,
        loop=np.array([[25, 5], [25, 10], [27, 10]]))))
    changed = np.any(plain != drawn, axis=2)
    row = 15 * 20 + 10
    assert changed[row, 100:450].mean() > 0.9  # the first path along row 15
    red = np.array(hex_rgb("#d62728"))
    blue = np.array(hex_rgb("#1f77b4"))
    assert (np.abs(drawn[row, 100:450].astype(int) - red).sum(axis=1) < 30).any()
    assert (np.abs(drawn[18 * 20 + 10, 100:450].astype(int) - blue).sum(axis=1) < 30).any()
    magenta = np.array([255, 0, 255])
    assert (np.abs(drawn[25 * 20 + 10, 100:220].astype(int) - magenta).sum(axis=1) < 30).any()


def test_large_raster_is_bounded():
    big = np.ones((3000, 1200), dtype=np.uint8)
    big[:, 600:] = 2
    img = iio.imread(io.BytesIO(render_overlay(big, LEGEND, max_size=500)))
    assert img.shape == (500, 200, 3)
    assert img[250, 50].tolist() == hex_rgb("#7f7f7f")
    assert img[250, 150].tolist() == hex_rgb(UNIT_PALETTE[0])


def test_cost_plot_deterministic():
    from affine import Affine

    cost = np.add.outer(np.arange(30.0), np.arange(40.0))
    cost[0, 0] = np.inf
    t = Affine(10, 0, 500000, 0, -10, 5000000)
    a = render_cost_plot(cost, [np.array([[1, 1], [20, 30]])], [(1, 1)], [(20, 30)], transform=t)
    b = render_cost_plot(cost, [np.array([[1, 1], [20, 30]])], [(1, 1)], [(20, 30)], transform=t)
    assert a == b and a[:8] == b"\x89PNG\r\n\x1a\n"
    assert "tIME" not in chunks(a) and b"Matplotlib" not in a
    assert iio.imread(io.BytesIO(a)).ndim == 3


@pytest.mark.parametrize("cost", [np.full((5, 5), np.inf), np.zeros((5, 5)), np.ones((1, 7))])
def test_cost_plot_degenerate_fields(cost):
    assert render_cost_plot(cost)[:8] == b"\x89PNG\r\n\x1a\n"


def test_legend_box_takes_the_corner_with_fewest_drawn_points():
    from anisonav.render import _legend_corner

    # points (row, col) near the top right of a 100 × 100 map: the box goes top left
    assert _legend_corner(100, 100, [(5, 95), (10, 90), (50, 50)]) == "upper left"
    # top right and top left taken: lower right
    assert _legend_corner(100, 100, [(5, 95), (5, 5)]) == "lower right"
    # nothing drawn, or every corner equally busy: the first preference, upper right
    assert _legend_corner(100, 100, np.zeros((0, 2))) == "upper right"
    assert _legend_corner(100, 100, [(5, 95), (5, 5), (95, 95), (95, 5)]) == "upper right"
