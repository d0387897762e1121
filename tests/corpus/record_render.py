"""The render corpus: what the overlay rasteriser draws today, kept to check its C++ port.

Usage::

    .venv/bin/python tests/corpus/record_render.py     # writes tests/corpus/render.npz

Every case goes through the public functions of ``anisonav.render`` (``stroke_coverage``,
``add_polygon``, ``blend``, ``stroke``, ``fill``, ``classes_of``, ``paint``, ``overlay_image``)
and so through every kernel of the rasteriser: strokes and discs, even-odd polygons, the
quantised blend (opacities up to 1.5, whose weights pass 255), the cell painter (class colours,
hatching, the nodata checkerboard, transparent nodata, the hillshade at one and at several
cells per pixel, north-up, rotated and shrunk geometries, one- and two-byte class indices) and
the classes' presence count. Inputs are drawn from seeded generators or the sample maps, and
the drawn paths, loops and points are stored with the outputs, so that
``tests/test_engine_render.py`` redraws each case from the file alone (no search involved).
"""
from __future__ import annotations

import os
import sys

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
CORPUS = os.path.join(HERE, "render.npz")
#: Sample maps drawn whole: (map, max_size, rotation in degrees or None).
SAMPLE_VIEWS = (
    ("hillside", 200, None), ("hillside-gain", 200, None), ("countryside", 240, None),
    ("zigzag", 200, None), ("zigzag-gain-hairpins", 200, 25.0), ("jacksboro", 240, None),
    ("jacksboro", 150, None), ("jacksboro", 200, 30.0),
)
#: Synthetic label rasters with nodata and unknown labels: (shape, max_size, rotation, field).
LABEL_VIEWS = (((30, 40), 200, None, False), ((30, 40), 160, 20.0, True),
               ((500, 600), 200, None, False), ((500, 600), 180, -35.0, True))
#: A strong road, an isotropic orchard, an impassable lake, a weak meadow; nodata impassable.
LABEL_LEGEND = """\
units:
  - {value: 1, name: road, colour: "#7f7f7f", anisotropy: strong, eigenvalues: [5, -3], azimuth: 45}
  - {value: 2, name: orchard, anisotropy: isotropic, eigenvalue: 50}
  - {value: 3, name: lake, impassable: true}
  - {value: 4, name: meadow, anisotropy: weak, eigenvalues: [4, 1], azimuth: 30}
nodata: impassable
"""


# -- inputs ---------------------------------------------------------------------------------------

def random_polyline(rng, h, w, n):
    """``n`` points scattered over (and a little past) an ``h × w`` canvas."""
    return rng.uniform(-4.0, w + 4.0, n), rng.uniform(-4.0, h + 4.0, n)


def stroke_inputs(seed):
    rng = np.random.default_rng(seed)
    h, w = (int(v) for v in rng.integers(12, 48, 2))
    n = int(rng.integers(1, 7))
    xs, ys = random_polyline(rng, h, w, n)
    if seed % 5 == 0 and n > 1:
        xs[1], ys[1] = xs[0], ys[0]  # a segment of zero length inside a polyline
    width = float(rng.choice([0.5, 1.4, 3.0, 6.0, 11.0, rng.uniform(0.2, 14.0)]))
    initial = rng.uniform(0.0, 1.0, (h, w)) * (rng.uniform(size=(h, w)) < 0.3)
    return dict(xs=xs, ys=ys, width=width, initial=initial)


def polygon_inputs(seed):
    rng = np.random.default_rng(1000 + seed)
    h, w = (int(v) for v in rng.integers(10, 40, 2))
    n = int(rng.integers(3, 9))
    xs, ys = random_polyline(rng, h, w, n)
    if seed % 4 == 0:  # vertices on whole and half pixels: samples exactly on edges
        xs, ys = np.round(xs * 2.0) / 2.0, np.round(ys * 2.0) / 2.0
    samples = int(rng.integers(1, 6))
    initial = rng.uniform(0.0, 0.5, (h, w))
    return dict(xs=xs, ys=ys, samples=samples, initial=initial)


def blend_inputs(seed):
    rng = np.random.default_rng(2000 + seed)
    h, w = (int(v) for v in rng.integers(8, 40, 2))
    canvas = rng.integers(0, 256, (h + 5, w + 3, 3), dtype=np.uint8)
    coverage = rng.uniform(-0.3, 1.3, (h, w))
    coverage[rng.uniform(size=(h, w)) < 0.2] = 0.0
    coverage[rng.uniform(size=(h, w)) < 0.1] = 1.0
    colour = rng.integers(0, 256, 3)
    opacity = float(rng.choice([1.0, 0.75, 0.3, 0.0, 1.5, rng.uniform(0.0, 1.0)]))
    return dict(canvas=canvas, coverage=coverage, colour=colour, opacity=opacity)


def shapes_inputs(seed):
    rng = np.random.default_rng(3000 + seed)
    h, w = (int(v) for v in rng.integers(30, 70, 2))
    canvas = rng.integers(0, 256, (h, w, 3), dtype=np.uint8)
    lines = [random_polyline(rng, h, w, int(rng.integers(2, 6))) for _ in range(2)]
    polygons = [random_polyline(rng, h, w, int(rng.integers(3, 7))) for _ in range(2)]
    return dict(canvas=canvas, lines=lines, polygons=polygons,
                width=float(rng.uniform(1.0, 9.0)), colour=rng.integers(0, 256, 3),
                opacity=float(rng.choice([1.0, 0.75])))


def sample_inputs(name, seed):
    """A sample map compiled with its legend (terrain included), a path, a loop, two points."""
    import anisonav
    from anisonav.io.raster import read_labels
    from anisonav.terrain.load import field_of_raster

    folder = os.path.join(ROOT, "sample_maps", name)
    raster = read_labels(os.path.join(folder, f"{name}.tif"))
    legend = anisonav.load_legend(os.path.join(folder, "legend.yaml"))
    field = field_of_raster(raster, legend)
    rows, cols = raster.labels.shape
    rng = np.random.default_rng(4000 + seed)
    walk = np.cumsum(rng.normal(0.0, 0.08 * max(rows, cols), (12, 2)), axis=0)
    path = (np.array([cols, rows]) / 2.0 + walk).clip(0.5, [cols - 0.5, rows - 0.5])
    ring = np.linspace(0.0, 2.0 * np.pi, 9)[:-1]
    loop = np.stack([cols * (0.3 + 0.1 * np.cos(ring)), rows * (0.6 + 0.1 * np.sin(ring))], 1)
    start = (int(path[0, 1]), int(path[0, 0]))
    goal = (int(path[-1, 1]), int(path[-1, 0]))
    return raster, legend, field, path, loop, start, goal


# -- drawing --------------------------------------------------------------------------------------

def draw_stroke(c):
    from anisonav.render.draw import add_stroke, stroke_coverage

    fresh = stroke_coverage(c["initial"].shape, c["xs"], c["ys"], c["width"])
    onto = add_stroke(c["initial"].copy(), c["xs"], c["ys"], c["width"])
    return dict(fresh=fresh, onto=onto)


def draw_polygon(c):
    from anisonav.render.draw import add_polygon, polygon_coverage

    fresh = polygon_coverage(c["initial"].shape, c["xs"], c["ys"], c["samples"])
    onto = add_polygon(c["initial"].copy(), c["xs"], c["ys"], c["samples"])
    return dict(fresh=fresh, onto=onto)


def draw_blend(c):
    from anisonav.render.draw import blend

    canvas = c["canvas"].copy()
    h, w = c["coverage"].shape
    blend(canvas[2:2 + h, 1:1 + w], c["coverage"], tuple(c["colour"]), c["opacity"])
    return dict(canvas=canvas)


def draw_shapes(c):
    from anisonav.render.draw import dashes, fill, stroke

    canvas = c["canvas"].copy()
    (x0, y0), (x1, y1) = c["lines"]
    stroke(canvas, [(x0, y0)] + dashes(x1, y1, on=5.0, off=3.0), c["width"],
           tuple(c["colour"]), c["opacity"])
    fill(canvas, c["polygons"], tuple(c["colour"][::-1]), c["opacity"],
         extra=[(x0, y0, 1.4)])
    return dict(canvas=canvas)


def geometry_of(raster, max_size, rotation):
    from affine import Affine

    from anisonav.render.overlay import map_geometry

    transform = raster.transform
    if rotation is not None:
        transform = transform * Affine.rotation(rotation)
    return map_geometry(raster.labels.shape, transform, max_size)


def draw_sample(name, max_size, rotation, seed):
    from anisonav.render.overlay import build_scene
    from anisonav.render.scene import paint

    raster, legend, field, path, loop, start, goal = sample_inputs(name, seed)
    scene = build_scene(raster.labels, legend, [path_item(path)], [start], [goal],
                        loop=path_item(loop), nodata=raster.nodata, field=field, arrows=True)
    geo = geometry_of(raster, max_size, rotation)
    canvas, inside = paint(scene, geo)
    clear, mask = paint(scene, geo, outside=(10, 20, 30), transparent_nodata=True)
    return dict(canvas=canvas, inside=inside, clear=clear, mask=mask,
                present=scene.classes.present, path=path, loop=loop,
                points=np.array([start, goal]))


def label_inputs(shape, seed, unknown):
    """Blocks of every unit, a band of nodata (255), one of an unknown label (7), a path."""
    rng = np.random.default_rng(6000 + seed)
    rows, cols = shape
    labels = rng.integers(1, 5, (rows // 5 + 1, cols // 5 + 1)).astype(np.uint8)
    labels = np.kron(labels, np.ones((5, 5), np.uint8))[:rows, :cols].copy()
    labels[rows - rows // 6:, : cols // 8] = 255
    if unknown:
        labels[: rows // 10, cols - cols // 7:] = 7
    walk = np.cumsum(rng.normal(0.0, 0.1 * max(rows, cols), (8, 2)), axis=0)
    path = (np.array([cols, rows]) / 2.0 + walk).clip(0.5, [cols - 0.5, rows - 0.5])
    return labels, path


def draw_labels(shape, max_size, rotation, with_field, seed):
    from affine import Affine

    from anisonav.field import compile_field
    from anisonav.model.legend import parse_legend
    from anisonav.render.overlay import build_scene, map_geometry
    from anisonav.render.scene import paint

    labels, path = label_inputs(shape, seed, unknown=not with_field)
    legend = parse_legend(LABEL_LEGEND)
    transform = Affine.translation(500.0, 800.0) * Affine.scale(10.0, -10.0)
    if rotation is not None:
        transform = transform * Affine.rotation(rotation)
    field = compile_field(labels, legend, transform=transform, nodata=255) if with_field else None
    scene = build_scene(labels, legend, [path_item(path)], [], [], nodata=255,
                        transform=transform, field=field, arrows=with_field)
    geo = map_geometry(labels.shape, transform, max_size)
    canvas, inside = paint(scene, geo)
    clear, mask = paint(scene, geo, transparent_nodata=True)
    return dict(canvas=canvas, inside=inside, clear=clear, mask=mask,
                present=scene.classes.present, path=path)


def path_item(points):
    """A path (or loop) as the overlay takes one: its polyline in cell coordinates."""
    from types import SimpleNamespace

    return SimpleNamespace(pixels=points)


def draw_overlay(name, seed):
    """The whole composed picture (title, legend box, text): labels + legend, no field."""
    from anisonav.render import overlay_image

    raster, legend, _, path, loop, start, goal = sample_inputs(name, seed)
    image = overlay_image(raster.labels, legend, [path_item(path)], [start], [goal],
                          nodata=raster.nodata, max_size=320, transform=raster.transform,
                          crs=raster.crs, name=f"{name}.tif", arrows=True)
    return dict(image=image, path=path, points=np.array([start, goal]))


def wide_index_inputs():
    """More than 256 classes: a two-byte class index and its presence."""
    rng = np.random.default_rng(5000)
    index = rng.integers(0, 300, (37, 23)).astype(np.uint16)
    index[index == 17] = 18  # one class absent
    return dict(index=index)


def draw_wide_index(c):
    from anisonav.render.scene import Geometry, Scene, paint
    from anisonav.render.terrain import Class, Classes, present_classes

    index = c["index"]
    k = 300
    classes = tuple(Class(f"c{i}", "#%02x%02x%02x" % ((37 * i) % 256, (11 * i) % 256, i % 256),
                          hatched=i % 3 == 0, nodata=i % 7 == 0) for i in range(k))
    cls = Classes(index, classes, present_classes(index, k))
    geo = Geometry(index.shape[0] * 3, index.shape[1] * 3, ((3.0, 0.0, 0.0), (0.0, 3.0, 0.0)))
    canvas, inside = paint(Scene(classes=cls), geo, transparent_nodata=True)
    return dict(canvas=canvas, inside=inside, present=cls.present)


# -- the corpus -----------------------------------------------------------------------------------

def cases():
    """``[(name, inputs, draw)]``: every case of the corpus, inputs as plain arrays."""
    out = []
    for seed in range(24):
        out.append((f"stroke/{seed}", stroke_inputs(seed), draw_stroke))
    for seed in range(24):
        out.append((f"polygon/{seed}", polygon_inputs(seed), draw_polygon))
    for seed in range(18):
        out.append((f"blend/{seed}", blend_inputs(seed), draw_blend))
    for seed in range(6):
        out.append((f"shapes/{seed}", shapes_inputs(seed), draw_shapes))
    out.append(("wide_index", wide_index_inputs(), draw_wide_index))
    return out


def flatten(prefix, values, into):
    for key, value in values.items():
        if isinstance(value, (list, tuple)) and value and isinstance(value[0], tuple):
            for i, (x, y) in enumerate(value):
                into[f"{prefix}/{key}/{i}/x"] = np.asarray(x)
                into[f"{prefix}/{key}/{i}/y"] = np.asarray(y)
        else:
            into[f"{prefix}/{key}"] = np.asarray(value)


def record() -> dict:
    arrays = {}
    for name, inputs, draw in cases():
        flatten(f"{name}/in", inputs, arrays)
        flatten(f"{name}/out", draw(inputs), arrays)
    for k, (name, max_size, rotation) in enumerate(SAMPLE_VIEWS):
        flatten(f"sample/{k}/out", draw_sample(name, max_size, rotation, k), arrays)
    for k, (shape, max_size, rotation, with_field) in enumerate(LABEL_VIEWS):
        flatten(f"labels/{k}/out", draw_labels(shape, max_size, rotation, with_field, k), arrays)
    for k, name in enumerate(("hillside-gain", "zigzag-gain", "countryside")):
        flatten(f"overlay/{k}/out", draw_overlay(name, 100 + k), arrays)
    return arrays


def main() -> int:
    sys.path.insert(0, ROOT)
    arrays = record()
    np.savez_compressed(CORPUS, **arrays)
    print(f"{CORPUS}: {len(arrays)} arrays, {os.path.getsize(CORPUS) / 1e6:.2f} MB")
    return 0


if __name__ == "__main__":
    sys.exit(main())
