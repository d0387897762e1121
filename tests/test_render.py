"""The overlay renderer: deterministic pixels drawn by anisonav, colours, sizes, cartography.

Independent oracles: imageio (Pillow) decodes the PNG anisonav wrote; rasterio's inverse
transform says which cell a map point falls in; the legend says each unit's colour.
"""
from __future__ import annotations

import io
import subprocess
import sys
from types import SimpleNamespace

import imageio.v3 as iio
import numpy as np
import pytest
from affine import Affine
from legends import EXAMPLE_LEGEND

from anisonav.model.legend import parse_legend
from anisonav.render import (
    IMPASSABLE_COLOUR,
    NODATA_COLOURS,
    PATH_COLOURS,
    PSEUDO_COLOURS,
    SWITCHBACK_COLOUR,
    UNIT_PALETTE,
    encode_png,
    format_number,
    overlay_image,
    render_cost_plot,
    render_overlay,
    unit_colours,
)
from anisonav.render.overlay import build_scene, map_geometry
from anisonav.render.scene import paint

# The example legend plus a meadow.
LEGEND = parse_legend(EXAMPLE_LEGEND.replace("nodata: impassable\n", """\
  - value: 4
    name: meadow
    anisotropy: isotropic
    eigenvalue: 4
nodata: impassable
"""))
MEADOW = """\
units:
  - {value: 1, name: meadow, colour: "#8fbc5a", anisotropy: isotropic, eigenvalue: 1}
  - {value: 2, name: water, colour: "#3070c0", impassable: true}
"""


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


def title_height(img):
    """Rows of the title strip: it ends with a grey rule across the image."""
    rule = np.nonzero((img[:60, :, :3] == 51).all(axis=2).all(axis=1))[0]
    return int(rule[0]) + 1


def test_unit_colours_palette_is_fixed():
    colours = unit_colours(LEGEND)
    assert colours == {"road": "#7f7f7f", "orchard": UNIT_PALETTE[0], "lake": IMPASSABLE_COLOUR,
                       "meadow": UNIT_PALETTE[1]}


def test_png_writer_round_trips_through_an_independent_decoder():
    rng = np.random.default_rng(1)
    for shape in ((1, 1, 3), (37, 53, 3), (8, 5, 4)):
        image = rng.integers(0, 256, shape, dtype=np.uint8)
        data = encode_png(image)
        assert np.array_equal(iio.imread(io.BytesIO(data), extension=".png"), image)
        assert chunks(data) == ["IHDR", "IDAT", "IEND"]


def test_overlay_deterministic_and_metadata_free():
    path = np.array([[2, 2], [10, 22], [25, 20], [29, 39]])
    kwargs = dict(paths=[path], starts=[(2, 2)], goals=[(29, 39)], nodata=255)
    a = render_overlay(labels(), LEGEND, **kwargs)
    b = render_overlay(labels(), LEGEND, **kwargs)
    assert a == b
    assert a[:8] == b"\x89PNG\r\n\x1a\n"
    assert chunks(a) == ["IHDR", "IDAT", "IEND"]
    assert b"matplotlib" not in a.lower() and b"pillow" not in a.lower()


def test_overlay_needs_neither_matplotlib_nor_pillow():
    """The overlay is drawn and written with matplotlib and PIL made unimportable."""
    code = (
        "import sys\n"
        "import numpy as np\n"
        "from anisonav.model.legend import parse_legend\n"
        f"legend = parse_legend({MEADOW!r})\n"   # (colour names are parsed with matplotlib)
        "for name in list(sys.modules):\n"
        "    if name.split('.')[0] in ('matplotlib', 'PIL', 'imageio'):\n"
        "        sys.modules[name] = None\n"
        "from anisonav.render import render_overlay\n"
        "a = np.ones((20, 30), dtype=np.uint8); a[5:9] = 2\n"
        "png = render_overlay(a, legend, [np.array([[1, 1], [18, 28]])], [(1, 1)], [(18, 28)],"
        " name='m.tif')\n"
        "sys.stdout.buffer.write(png)\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, check=True).stdout
    legend = parse_legend(MEADOW)
    a = np.ones((20, 30), dtype=np.uint8)
    a[5:9] = 2
    assert out == render_overlay(a, legend, [np.array([[1, 1], [18, 28]])], [(1, 1)], [(18, 28)],
                                 name="m.tif")


def test_overlay_colours_and_size():
    img = iio.imread(io.BytesIO(render_overlay(labels(), LEGEND, nodata=255)))
    top = title_height(img)
    # small rasters are enlarged by a whole factor: 40 columns → 1600 pixels (40 per cell)
    k = 40
    assert img.shape[1] == 1600 and img.shape[0] == top + 30 * k
    cell = img[top:]
    assert cell[3 * k + 5, 3 * k + 5].tolist() == hex_rgb("#7f7f7f")            # road
    assert cell[10 * k + 5, 10 * k + 5].tolist() == hex_rgb(UNIT_PALETTE[0])    # orchard
    lake = cell[20 * k:28 * k, 25 * k:38 * k].reshape(-1, 3)
    assert hex_rgb(IMPASSABLE_COLOUR) in lake.tolist()                          # hatched
    assert len({tuple(p) for p in lake.tolist()}) == 2
    nodata = cell[28 * k:, :4 * k].reshape(-1, 3).tolist()
    assert {tuple(p) for p in nodata} == {tuple(hex_rgb(c)) for c in NODATA_COLOURS}


def test_png_size_enlarges_small_rasters_and_shrinks_large_ones():
    legend = parse_legend(MEADOW)
    small = np.ones((10, 10), dtype=np.uint8)
    for size in (64, 500, 1600):
        geo = map_geometry(small.shape, Affine(5, 0, 0, 0, -5, 50), size)
        assert (geo.height, geo.width) == (size // 10 * 10, size // 10 * 10)
    big = np.ones((3000, 1200), dtype=np.uint8)
    big[:, 600:] = 2
    img = overlay_image(big, legend, max_size=500)
    top = title_height(img)
    assert img.shape[0] - top == 500
    assert img[top + 250, 50].tolist() == hex_rgb("#8fbc5a")
    assert img[top + 250, 150].tolist() == hex_rgb("#3070c0") or \
        img[top + 250, 150].tolist() == [int(v) * 2 // 5 for v in hex_rgb("#3070c0")]


def test_thin_raster_keeps_a_readable_legend_beside_the_map():
    legend = parse_legend(MEADOW)
    thin = np.ones((2, 400), dtype=np.uint8)
    thin[:, 200:] = 2
    img = overlay_image(thin, legend, max_size=1600)
    top = title_height(img)
    # the map is 1600 × 8; the legend box (≥ 12-pixel text for two units, scale, north) is
    # below it, not squeezed into an 8-pixel map
    assert img.shape[1] == 1600
    assert img.shape[0] - top > 8 + 60
    below = img[top + 8:]
    assert (below != 255).any(axis=2).sum() > 200    # the legend's text and swatches
    assert img[top + 4, 100].tolist() == hex_rgb("#8fbc5a")


def test_overlay_draws_paths_markers_and_loop():
    plain = overlay_image(labels(), LEGEND, nodata=255)
    drawn = overlay_image(
        labels(), LEGEND, paths=[np.array([[15, 2], [15, 24]]), np.array([[18, 2], [18, 24]])],
        starts=[(15, 2)], goals=[(15, 24), (18, 24)], nodata=255,
        loop=np.array([[25, 5], [25, 10], [27, 10]]))
    top = title_height(drawn)
    k = 40
    changed = np.any(plain[top:] != drawn[top:plain.shape[0]], axis=2)
    row = 15 * k + k // 2
    assert changed[row, 4 * k:22 * k].mean() > 0.99  # the first path along row 15
    red, blue = np.array(hex_rgb(PATH_COLOURS[0])), np.array(hex_rgb(PATH_COLOURS[1]))
    assert (drawn[top + row, 4 * k:22 * k] == red).all(axis=1).mean() > 0.99
    assert (drawn[top + 18 * k + k // 2, 4 * k:22 * k] == blue).all(axis=1).mean() > 0.99
    magenta = np.array([255, 0, 255])
    assert (drawn[top + 25 * k + k // 2, 5 * k:10 * k] == magenta).all(axis=1).any()
    # goal squares in their path's colour, the start a white disc
    assert drawn[top + row, 24 * k + k // 2].tolist() == red.tolist()
    assert drawn[top + 18 * k + k // 2, 24 * k + k // 2].tolist() == blue.tolist()
    assert drawn[top + row, 2 * k + k // 2].tolist() == [255, 255, 255]


def test_paths_are_drawn_along_their_map_polyline_with_switchbacks():
    """A Path of issue 10's shape: map-coordinate vertices and Switchback stretches."""
    legend = parse_legend(MEADOW)
    a = np.ones((50, 50), dtype=np.uint8)
    t = Affine(2.0, 0, 1000.0, 0, -2.0, 5000.0)
    # a zig-zag polyline in map coordinates, not through cell centres
    xy = np.array([[1010.3, 4990.1], [1030.7, 4970.2], [1010.3, 4950.4], [1030.7, 4930.9]])
    Switchback = SimpleNamespace
    path = SimpleNamespace(xy=xy, cells=np.array([[4, 5], [45, 15]]), cost=1234.5,
                           switchbacks=(Switchback(first_vertex=1, last_vertex=3,
                                                   azimuths=(135.0, 45.0), shares=(0.5, 0.5),
                                                   saved=12.0),))
    img = overlay_image(a, legend, [path], [], [], transform=t)
    top = title_height(img)
    k = 32  # 1600 // 50 pixels per cell, 16 per map unit
    red, yellow = hex_rgb(PATH_COLOURS[0]), hex_rgb(SWITCHBACK_COLOUR)
    for (x0, y0), (x1, y1) in zip(xy[:-1], xy[1:]):
        mx, my = (x0 + x1) / 2, (y0 + y1) / 2   # segment midpoints, through ~t
        col, row = ~t * (mx, my)
        assert img[top + int(row * k), int(col * k)].tolist() == red
    # the switchback stretch (vertices 1..3) glows yellow beside the path, the first leg not
    col, row = ~t * tuple((xy[1] + xy[2]) / 2)
    near = img[top + int(row * k), int(col * k) - 5:int(col * k) + 6]
    assert yellow in near.tolist()
    col, row = ~t * tuple((xy[0] + xy[1]) / 2)
    near = img[top + int(row * k), int(col * k) - 5:int(col * k) + 6]
    assert yellow not in near.tolist()
    # and a legend entry "switchback", only when the path has some
    from anisonav.render.overlay import legend_entries

    labels_of = [text for _, _, text in legend_entries(build_scene(a, legend, [path], transform=t),
                                                 [path], None)]
    assert "switchback" in labels_of
    plain = SimpleNamespace(xy=xy, cells=path.cells, cost=1.0)
    assert "switchback" not in [text for _, _, text in legend_entries(
        build_scene(a, legend, [plain], transform=t), [plain], None)]


def test_rotated_raster_is_drawn_rotated_in_map_space():
    """Each pixel shows the cell that rasterio's inverse transform finds at its map point."""
    legend = parse_legend(MEADOW)
    rows, cols = 20, 40
    a = np.ones((rows, cols), dtype=np.uint8)
    a[:, cols // 2:] = 2                       # right half water
    t = Affine.translation(500.0, 800.0) * Affine.rotation(30.0) * Affine.scale(10.0, -10.0)
    geo = map_geometry((rows, cols), t, 400)
    body, _ = paint(build_scene(a, legend, transform=t), geo)   # the map, without its legend
    img = overlay_image(a, legend, transform=t, max_size=400)
    top = title_height(img)
    assert (img[top:top + geo.height, :geo.width] == body).all(axis=2).mean() > 0.8
    # the footprint's bounding box: its corners are outside the rotated raster (white)
    assert body[0, 0].tolist() == [255, 255, 255] and body[-1, -1].tolist() == [255, 255, 255]
    xs = [t.c, t.c + t.a * cols, t.c + t.b * rows, t.c + t.a * cols + t.b * rows]
    ys = [t.f, t.f + t.d * cols, t.f + t.e * rows, t.f + t.d * cols + t.e * rows]
    s = geo.width / (max(xs) - min(xs))
    rng = np.random.default_rng(0)
    checked = 0
    for py, px in zip(rng.integers(0, geo.height, 400), rng.integers(0, geo.width, 400)):
        x, y = min(xs) + (px + 0.5) / s, max(ys) - (py + 0.5) / s
        col, row = ~t * (x, y)
        if not (0.05 < col < cols - 0.05 and 0.05 < row < rows - 0.05):
            continue
        if abs(col - cols // 2) < 0.05:
            continue
        expected = "#8fbc5a" if col < cols // 2 else "#3070c0"
        got = body[py, px].tolist()
        if expected == "#3070c0":
            assert got in (hex_rgb(expected), [v * 2 // 5 for v in hex_rgb(expected)]), (px, py)
        else:
            assert got == hex_rgb(expected), (px, py)
        checked += 1
    assert checked > 100
    # rotated 30°: the raster's top-left corner (col 0, row 0) is the footprint's ... not the
    # image's top-left pixel, which an unrotated drawing would put there
    assert body[2, 2].tolist() == [255, 255, 255]


def test_terrain_pseudo_units_have_their_own_legend_entry_and_relief_shades(tmp_path):
    from anisonav.terrain import compile_terrain_field

    legend = parse_legend("""\
terrain: {dem: dem.tif}
units:
  - {value: 1, name: hill, colour: "#c8c8c8", anisotropy: strong, azimuth: uphill,
     eigenvalues: {function: tobler}, max_slope: 20}
""", source=str(tmp_path / "legend.yaml"))
    rows, cols = 40, 40
    yy, xx = np.mgrid[0:rows, 0:cols].astype(float)
    dem = np.where(xx < 20, -0.2 * xx, -4.0 - 10.0 * (xx - 20))  # falls east gently, then a cliff
    t = Affine(1.0, 0, 0, 0, -1.0, float(rows))
    a = np.ones((rows, cols), dtype=np.uint8)
    field = compile_terrain_field(a, legend, transform=t, dem=dem, source="m.tif")
    assert "too steep" in field.names
    shaded = overlay_image(a, legend, transform=t, field=field)
    flat = overlay_image(a, legend, transform=t, field=field, hillshade=False)
    top = title_height(shaded)
    k = 40
    # the cliff (x ≥ 21, slope 84°) is the "too steep" pseudo-unit, hatched in its colour
    cliff = flat[top + 10 * k:top + 11 * k, 30 * k:31 * k].reshape(-1, 3).tolist()
    steep = hex_rgb(PSEUDO_COLOURS["too steep"])
    assert steep in cliff
    # relief: the gentle slope faces east, away from the north-west light: darker than grey
    grey = hex_rgb("#c8c8c8")
    assert flat[top + 10 * k + 5, 10 * k + 5].tolist() == grey
    assert all(s < g for s, g in zip(shaded[top + 10 * k + 5, 10 * k + 5], grey))
    # the legend box names the pseudo-unit
    from anisonav.render.overlay import legend_entries

    entries = legend_entries(build_scene(a, legend, transform=t, field=field), [], None)
    assert ("hatch", PSEUDO_COLOURS["too steep"], "too steep (impassable)") in entries
    assert np.array_equal(flat, overlay_image(a, legend, transform=t, field=field,
                                              hillshade=False))


def test_arrows_point_the_cheapest_way():
    """A strong unit that gains downhill towards the east: arrows are drawn (and only with
    --arrows); an isotropic unit gets none."""
    legend = parse_legend("""\
units:
  - {value: 1, name: slope, colour: "#ffffff", anisotropy: strong, eigenvalues: [4, -1], azimuth: 270}
  - {value: 2, name: flat, colour: "#ffffff", anisotropy: isotropic, eigenvalue: 1}
""")
    a = np.ones((40, 40), dtype=np.uint8)
    a[:, 20:] = 2
    t = Affine(1.0, 0, 0, 0, -1.0, 40.0)
    geo = map_geometry(a.shape, t, 1600)
    plain, _ = paint(build_scene(a, legend, transform=t), geo)
    arrows, _ = paint(build_scene(a, legend, transform=t, arrows=True), geo)
    diff = (plain != arrows).any(axis=2)
    assert diff[:, :800].sum() > 1000       # arrows over the strong unit
    assert diff[:, 800:].sum() == 0         # none over the isotropic one
    # cost per metre along azimuth 270 (west) is 2, towards the east −1 (a gain): every arrow
    # has its head, the wider end, east of its sample point (every 44 pixels from 22)
    ys, xs = np.nonzero(diff[:, :800])
    offset = (xs - 22 + 22) % 44 - 22
    assert (offset > 8).sum() > 1.3 * (offset < -8).sum()


@pytest.mark.parametrize("value, text", [
    (36678.4, "36,678"), (1336.62, "1,336.6"), (-195.21, "−195.2"), (-0.0, "0"), (0.0, "0"),
    (-1e-9, "0"), (2.5e12, "2,500,000,000,000"), (0.000123, "0.000123"), (12.0, "12.00"),
])
def test_costs_formatted_for_people(value, text):
    assert format_number(value) == text
    assert "e" not in format_number(value)


def test_title_names_the_raster_the_points_and_the_cost():
    from anisonav.render.overlay import title_text

    path = SimpleNamespace(cost=-1336.62)
    assert title_text("hill.tif", [(95, 50)], [(4, 50)], [path], None) == \
        "hill.tif  ·  start 50,95 → goal 50,4  ·  cost −1,336.6"
    assert title_text("z.tif", [(1, 2)], [(3, 4)], [], "no path") == "z.tif  ·  start 2,1 → goal 4,3  ·  no path"


def test_scale_bar_is_in_ground_metres():
    from rasterio.crs import CRS

    from anisonav.render.overlay import ground_per_pixel, scale_bar

    t = Affine(10.0, 0, 640000, 0, -10.0, 4930000)
    geo = map_geometry((100, 120), t, 1200)           # 10 px per cell: 1 m per pixel
    per_pixel, unit = ground_per_pixel(geo, t, CRS.from_epsg(32632), 100)
    assert (per_pixel, unit) == (1.0, "m")
    assert scale_bar(per_pixel, unit, 100) == (100, "100 m")
    assert scale_bar(25.0, unit, 100) == (80, "2 km")
    # geographic: metres per degree of longitude at the raster's middle latitude (45°)
    g = Affine(0.001, 0, 10.0, 0, -0.001, 45.05)
    geo = map_geometry((100, 100), g, 1000)
    per_pixel, unit = ground_per_pixel(geo, g, CRS.from_epsg(4326), 100)
    assert unit == "m" and per_pixel == pytest.approx(78.85 * 0.1, rel=1e-3)


def test_cost_plot_deterministic():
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
    from anisonav.render import legend_corner

    # points (row, col) near the top right of a 100 × 100 map: the box goes top left
    assert legend_corner(100, 100, [(5, 95), (10, 90), (50, 50)]) == "upper left"
    # top right and top left taken: lower right
    assert legend_corner(100, 100, [(5, 95), (5, 5)]) == "lower right"
    # nothing drawn, or every corner equally busy: the first preference, upper right
    assert legend_corner(100, 100, np.zeros((0, 2))) == "upper right"
    assert legend_corner(100, 100, [(5, 95), (5, 5), (95, 95), (95, 5)]) == "upper right"
