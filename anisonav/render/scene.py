"""The map's content in cell coordinates, and its painting on a canvas through an affine map.

A :class:`Scene` holds what is drawn — cell classes and colours, relief, azimuth arrows, paths
(with their switchback stretches), the negative loop, starts and goals — in continuous cell
coordinates ``(col, row)`` (cell ``(c, r)`` spans ``[c, c+1) × [r, r+1)``). :func:`paint`
draws it on any canvas given the affine map from cell coordinates to canvas pixels: the PNG
overlay (map space, north up, rotated rasters drawn rotated) and the GeoTIFF overlay (the
raster's own grid) are the same scene through two maps.
"""
from __future__ import annotations

from dataclasses import dataclass
from dataclasses import field as dataclass_field

import numpy as np

from .. import _engine
from .charge import stroke_by_charge
from .draw import dashes, fill, hex_rgb, stroke

__all__ = ["PATH_COLOURS", "LOOP_COLOUR", "SWITCHBACK_COLOUR", "Scene", "Geometry", "paint"]

#: Path colours, one per goal (cycled).
PATH_COLOURS = (
    "#d62728", "#1f77b4", "#ff7f0e", "#9467bd", "#2ca02c",
    "#8c564b", "#e377c2", "#17becf", "#bcbd22", "#000000",
)
LOOP_COLOUR = "#ff00ff"
#: Glow under the switchback stretches of a path.
SWITCHBACK_COLOUR = "#ffd400"
ARROW_COLOUR = "#1a1a1a"
WHITE, BLACK = (255, 255, 255), (0, 0, 0)
PATH_WIDTH, HALO_WIDTH, SWITCHBACK_WIDTH = 3.0, 6.0, 11.0
ARROW_SPACING = 44


@dataclass
class Line:
    points: np.ndarray      # (N, 2) (col, row)
    colour: str
    stretches: list = dataclass_field(default_factory=list)  # switchback pieces, (M, 2) each
    charges: np.ndarray | None = None  # (N,) a battery's charge at each point, share of full


@dataclass
class Scene:
    classes: object                       # terrain.Classes
    heights: np.ndarray | None = None     # (rows, cols) for the hillshade, with the field's
    jacobians: np.ndarray | None = None   # ground Jacobians and row classes
    row_class: np.ndarray | None = None
    field: object = None                  # for arrows
    arrows: bool = False
    lines: list = dataclass_field(default_factory=list)
    loop: np.ndarray | None = None        # (N, 2) (col, row), closed implicitly
    starts: list = dataclass_field(default_factory=list)  # (col, row)
    goals: list = dataclass_field(default_factory=list)   # ((col, row), colour)


@dataclass(frozen=True)
class Geometry:
    """Canvas size and the affine map ``(col, row) → (x, y)`` pixels: ``m @ (col, row, 1)``."""

    height: int
    width: int
    m: tuple  # ((m00, m01, m02), (m10, m11, m12))

    def to_pixels(self, points) -> tuple[np.ndarray, np.ndarray]:
        p = np.asarray(points, dtype=float).reshape(-1, 2)
        (a, b, c), (d, e, f) = self.m
        return a * p[:, 0] + b * p[:, 1] + c, d * p[:, 0] + e * p[:, 1] + f

    def cells_of_pixels(self, x, y) -> tuple[np.ndarray, np.ndarray]:
        """Continuous ``(col, row)`` of canvas points (the inverse map)."""
        (a, b, c), (d, e, f) = self.m
        x, y = np.asarray(x, dtype=float) - c, np.asarray(y, dtype=float) - f
        if b == 0 and d == 0:  # north-up: plain divisions, exact for whole enlargement factors
            return x / a, y / e
        det = a * e - b * d
        return (e * x - b * y) / det, (-d * x + a * y) / det

    @property
    def pixels_per_cell(self) -> float:
        (a, b, _), (d, e, _) = self.m
        return float(np.sqrt(abs(a * e - b * d)))


def paint(scene: Scene, geo: Geometry, outside=WHITE, transparent_nodata=False):
    """The scene on a new ``(h, w, 3)`` uint8 canvas, and the ``(h, w)`` mask of pixels on
    raster cells (False outside the raster's footprint and, with ``transparent_nodata``, on
    nodata cells)."""
    canvas, inside = _terrain(scene, geo, outside, transparent_nodata)
    if scene.arrows and scene.field is not None:
        _arrows(canvas, scene, geo)
    if scene.loop is not None and len(scene.loop):
        closed = np.vstack([scene.loop, scene.loop[:1]])
        x, y = geo.to_pixels(closed)
        stroke(canvas, [(x, y)], HALO_WIDTH + 0.5, WHITE)
        stroke(canvas, dashes(x, y, on=9.0, off=5.0), PATH_WIDTH + 0.5, hex_rgb(LOOP_COLOUR))
    for line in scene.lines:
        x, y = geo.to_pixels(line.points)
        if line.stretches:
            stroke(canvas, [geo.to_pixels(s) for s in line.stretches], SWITCHBACK_WIDTH,
                   hex_rgb(SWITCHBACK_COLOUR))
        stroke(canvas, [(x, y)], HALO_WIDTH, WHITE)
        if line.charges is not None:
            stroke_by_charge(canvas, x, y, line.charges, PATH_WIDTH)
        else:
            stroke(canvas, [(x, y)], PATH_WIDTH, hex_rgb(line.colour))
    for point in scene.starts:
        start_marker(canvas, *(v[0] for v in geo.to_pixels([point])))
    for point, colour in scene.goals:
        goal_marker(canvas, *(v[0] for v in geo.to_pixels([point])), colour)
    return canvas, inside


def start_marker(canvas, x, y, radius=6.0):
    """A white disc ringed in black."""
    stroke(canvas, [([x], [y])], 2 * radius + 1.5, BLACK)
    stroke(canvas, [([x], [y])], 2 * radius - 1.5, WHITE)


def goal_marker(canvas, x, y, colour, half=6.0):
    """A square in the goal's path colour, edged in black."""
    for h, c in ((half + 1.0, BLACK), (half - 0.75, hex_rgb(colour))):
        fill(canvas, [([x - h, x + h, x + h, x - h], [y - h, y - h, y + h, y + h])], c)


def _terrain(scene, geo, outside, transparent_nodata):
    """Nearest-cell colours at every pixel centre, relief, hatching and the nodata checkerboard."""
    cls = scene.classes
    rows, cols = cls.index.shape
    py = np.arange(geo.height)[:, None]
    px = np.arange(geo.width)[None, :]
    if geo.m[0][1] == 0 and geo.m[1][0] == 0:  # north-up: columns and rows apart (fast)
        c, _ = geo.cells_of_pixels(px + 0.5, np.zeros_like(px) + geo.m[1][2])
        _, r = geo.cells_of_pixels(np.zeros_like(py) + geo.m[0][2], py + 0.5)
    else:
        c, r = geo.cells_of_pixels(px + 0.5, py + 0.5)
    ci, ri = np.floor(c).astype(np.int64), np.floor(r).astype(np.int64)
    inside = (ci >= 0) & (ci < cols) & (ri >= 0) & (ri < rows)
    shape = (geo.height, geo.width)
    ci = np.broadcast_to(np.clip(ci, 0, cols - 1), shape)
    ri = np.broadcast_to(np.clip(ri, 0, rows - 1), shape)
    inside = np.broadcast_to(inside, shape)
    lut = np.array([hex_rgb(x.colour) for x in cls.classes], dtype=np.int64)
    hatched = np.array([x.hatched for x in cls.classes], dtype=np.bool_)
    nodata = np.array([x.nodata for x in cls.classes], dtype=np.bool_)
    relief, step = _relief(scene, geo)
    out = np.empty(shape + (3,), dtype=np.uint8)
    mask = np.empty(shape, dtype=np.bool_)
    # Per pixel: the cell's class colour, times the relief, darkened on hatch stripes (8-pixel
    # period), the checkerboard on nodata, ``outside`` off the raster; integers only.
    _engine.render_paint_cells(out, mask, np.asarray(cls.index), ri, ci, inside, lut, hatched,
                               nodata, np.asarray(outside, dtype=np.int64),
                               bool(transparent_nodata), relief, step)
    return out, mask


def _relief(scene, geo):
    """``(factor, step)``: the hillshade as a 10-bit factor (1024 on flat ground) on every
    ``step``-th cell (None without heights), ``step`` the cells per canvas pixel (a shrunk map
    is shaded at the resolution it is shown, as a GIS does, and a 10,000² DEM costs no 10,000²
    temporaries)."""
    from .terrain import hillshade

    if scene.heights is None:
        return None, 1
    step = max(1, int(np.floor(1.0 / geo.pixels_per_cell)))
    jac = np.asarray(scene.jacobians, dtype=float) * step
    relief = hillshade(np.asarray(scene.heights)[::step, ::step], jac,
                       np.asarray(scene.row_class)[::step])
    return np.floor(relief * 1024.0 + 0.5).astype(np.int64), step


def _arrows(canvas, scene, geo):
    """The cheapest direction of travel of the unit under a grid of points, as arrows (strong
    anisotropy) or double-headed axes (weak anisotropy, the same both ways)."""
    from .terrain import cheapest_directions

    field = scene.field
    rows, cols = field.shape
    step = ARROW_SPACING
    ys, xs = np.mgrid[step // 2:geo.height:step, step // 2:geo.width:step]
    c, r = geo.cells_of_pixels(xs.ravel() + 0.5, ys.ravel() + 0.5)
    ci, ri = np.floor(c).astype(np.int64), np.floor(r).astype(np.int64)
    ok = (ci >= 0) & (ci < cols) & (ri >= 0) & (ri < rows)
    ci, ri, x0, y0 = ci[ok], ri[ok], xs.ravel()[ok] + 0.5, ys.ravel()[ok] + 0.5
    if not len(ci):
        return
    ground, strong = cheapest_directions(field, ri, ci)
    # ground (east, north) → pixel step (dcol, drow) = J⁻¹ g → canvas direction
    jac = np.asarray(field.jacobians, dtype=float)[np.asarray(field.row_class)[ri]]
    a, b, cc, d = jac[:, 0, 0], jac[:, 0, 1], jac[:, 1, 0], jac[:, 1, 1]
    det = a * d - b * cc
    dcol = (d * ground[:, 0] - b * ground[:, 1]) / det
    drow = (-cc * ground[:, 0] + a * ground[:, 1]) / det
    (m00, m01, _), (m10, m11, _) = geo.m
    vx, vy = m00 * dcol + m01 * drow, m10 * dcol + m11 * drow
    length = np.sqrt(vx * vx + vy * vy)
    keep = length > 0
    half = 0.36 * step
    shafts, heads = [], []
    for x, y, ux, uy, one_way in zip(x0[keep], y0[keep], (vx / np.where(keep, length, 1))[keep],
                                     (vy / np.where(keep, length, 1))[keep], strong[keep]):
        tip, tail = (x + half * ux, y + half * uy), (x - half * ux, y - half * uy)
        shafts.append(([tail[0], tip[0]], [tail[1], tip[1]], 1.4))
        for (hx, hy), s in ((tip, 1.0), (tail, -1.0)) if not one_way else ((tip, 1.0),):
            bx, by = hx - s * 7.0 * ux, hy - s * 7.0 * uy
            heads.append(([hx, bx - 3.5 * uy, bx + 3.5 * uy], [hy, by + 3.5 * ux, by - 3.5 * ux]))
    fill(canvas, heads, hex_rgb(ARROW_COLOUR), opacity=0.75, extra=shafts)
