"""The PNG overlay: the scene in map space (north up), a title, a legend box with a scale bar
and a north arrow; all drawn by anisonav (numpy, its C++ engine) and written by its own PNG writer.

The picture's pixels depend only on anisonav and the inputs — not on matplotlib, Pillow,
FreeType or numpy — so they are the same on every platform and with every supported version of
the dependencies; its bytes are the same too for the same zlib (:mod:`.png`).
"""
from __future__ import annotations

import numpy as np

from .charge import CHARGE_RAMP, charge_colour, charge_fractions
from .draw import add_polygon, add_stroke, blend, hex_rgb
from .numbers import format_number
from .scene import (
    LOOP_COLOUR,
    PATH_COLOURS,
    PATH_WIDTH,
    SWITCHBACK_COLOUR,
    SWITCHBACK_WIDTH,
    Geometry,
    Line,
    Scene,
    goal_marker,
    paint,
    start_marker,
)
from .terrain import NODATA_COLOURS, classes_of
from .text import BOLD, font

__all__ = ["render_overlay", "overlay_image", "build_scene", "map_geometry"]

BOX_EDGE, BOX_FILL, TEXT = (51, 51, 51), (255, 255, 255), (17, 17, 17)
PAD, SWATCH_W, SWATCH_H, GAP = 6, 24, 12, 6


# -- the scene -----------------------------------------------------------------------------------

def _affine(transform, rows):
    from affine import Affine

    return transform if transform is not None else Affine(1.0, 0.0, 0.0, 0.0, -1.0, float(rows))


def _cell_points(item, inverse):
    """``(col, row)`` points of a path or loop, and whether they are its polyline: its
    ``pixels`` (the refined polyline in cell coordinates) when it has them, else its map
    polyline ``xy`` through the inverse transform when known, else the centres of its
    ``cells`` (``(row, col)``)."""
    pixels = getattr(item, "pixels", None)
    if pixels is not None and np.size(pixels):
        return np.asarray(pixels, dtype=float).reshape(-1, 2), True
    xy = getattr(item, "xy", None)
    if inverse is not None and xy is not None and np.size(xy):
        xy = np.asarray(xy, dtype=float).reshape(-1, 2)
        (a, b, c), (d, e, f) = inverse
        return np.stack([a * xy[:, 0] + b * xy[:, 1] + c, d * xy[:, 0] + e * xy[:, 1] + f], 1), True
    cells = np.asarray(getattr(item, "cells", item), dtype=float).reshape(-1, 2)
    return cells[:, ::-1] + 0.5, False


def build_scene(labels, legend, paths=(), starts=(), goals=(), loop=None, nodata=None,
                transform=None, field=None, arrows=False, hillshade=None) -> Scene:
    """Everything the overlays draw, in cell coordinates (see :mod:`.scene`)."""
    labels = np.asarray(labels)
    classes = classes_of(labels, legend, nodata, field)
    inverse = None
    if transform is not None:
        inv = ~transform
        inverse = ((inv.a, inv.b, inv.c), (inv.d, inv.e, inv.f))
    heights = getattr(field, "heights", None)
    shade = heights is not None and hillshade is not False
    if arrows and field is None:
        from ..field import compile_field

        field = compile_field(labels, legend, transform=transform, nodata=nodata)
    scene = Scene(classes=classes, field=field, arrows=bool(arrows))
    if shade:
        scene.heights, scene.jacobians, scene.row_class = heights, field.jacobians, field.row_class
    for i, path in enumerate(paths):
        points, from_xy = _cell_points(path, inverse)
        if not len(points):
            continue
        stretches = []
        if from_xy:
            for sb in getattr(path, "switchbacks", ()) or ():
                piece = points[int(sb.first_vertex):int(sb.last_vertex) + 1]
                if len(piece):
                    stretches.append(piece)
        charges = charge_fractions(path)
        if charges is not None and len(charges) != len(points):
            charges = None
        scene.lines.append(Line(points, PATH_COLOURS[i % len(PATH_COLOURS)], stretches, charges))
    if loop is not None:
        scene.loop = _cell_points(loop, inverse)[0]
    scene.starts = [(c + 0.5, r + 0.5) for r, c in starts]
    scene.goals = [((c + 0.5, r + 0.5), PATH_COLOURS[i % len(PATH_COLOURS)])
                   for i, (r, c) in enumerate(goals)]
    return scene


# -- geometry: map space, north up ---------------------------------------------------------------

def map_geometry(shape, transform, max_size: int) -> Geometry:
    """The canvas of the map: its footprint's bounding box in map coordinates, north up, the
    longer side ``max_size`` pixels; a north-up raster of square cells smaller than that is
    enlarged by a whole factor (crisp cells), a larger one shrunk."""
    rows, cols = shape
    t = transform
    xs = [t.c, t.c + t.a * cols, t.c + t.b * rows, t.c + t.a * cols + t.b * rows]
    ys = [t.f, t.f + t.d * cols, t.f + t.e * rows, t.f + t.d * cols + t.e * rows]
    x0, y1 = min(xs), max(ys)
    width_m, height_m = max(xs) - x0, y1 - min(ys)
    longest = max(rows, cols)
    if t.b == 0 and t.d == 0 and abs(t.a) == abs(t.e) and longest <= max_size:
        s = (max_size // longest) / abs(t.a)
    else:
        s = max_size / max(width_m, height_m)
    width = max(1, int(round(width_m * s)))
    height = max(1, int(round(height_m * s)))
    m = ((s * t.a, s * t.b, s * (t.c - x0)), (-s * t.d, -s * t.e, s * (y1 - t.f)))
    return Geometry(height, width, m)


# -- legend, title, scale bar ------------------------------------------------------------------

def legend_entries(scene: Scene, paths, loop):
    """``[(kind, colour, text)]`` of the legend box, in drawing order."""
    out = []
    for cls, present in zip(scene.classes.classes, scene.classes.present):
        if present:
            out.append(("nodata" if cls.nodata else "hatch" if cls.hatched else "fill",
                        cls.colour, cls.label))
    if loop is not None:
        cost = getattr(loop, "cost", None)
        out.append(("dash", LOOP_COLOUR, "negative loop" + (
            f" (cost {format_number(cost)})" if cost is not None else "")))
    for i, line in enumerate(scene.lines):
        # Goals are numbered from 0, as the GeoJSON's goal_index and the summary line say.
        label = "path" if len(scene.lines) == 1 else f"path to goal {i}"
        cost = getattr(paths[i], "cost", None) if i < len(paths) else None
        if cost is not None:
            label += f": cost {format_number(cost)}"
        out.append(("line+goal" if i < len(scene.goals) else "line", line.colour, label))
    if any(line.stretches for line in scene.lines):
        out.append(("switchback", scene.lines[0].colour, "switchback"))
    capacities = [p.battery.capacity for p, line in zip(paths, scene.lines)
                  if line.charges is not None]
    if capacities:
        out.append(("ramp", CHARGE_RAMP[-1], f"charge 0 → {format_number(capacities[0])}"))
    if scene.arrows:
        out.append(("arrow", "#1a1a1a", "cheapest direction"))
    if scene.starts:
        out.append(("start", "#ffffff", "start"))
    if len(scene.goals) == 1 and not scene.lines:
        out.append(("goal", scene.goals[0][1], "goal"))
    elif scene.goals and not scene.lines:
        out += [("goal", colour, f"goal {i}") for i, (_, colour) in enumerate(scene.goals)]
    return out


def _swatch(canvas, x, y, kind, colour):
    """One legend symbol in the box ``[x, x + SWATCH_W) × [y, y + SWATCH_H)``."""
    shape = canvas.shape[:2]
    rgb = hex_rgb(colour)
    cx, cy = x + SWATCH_W / 2, y + SWATCH_H / 2
    if kind in ("fill", "hatch", "nodata"):
        box = canvas[y:y + SWATCH_H, x:x + SWATCH_W]
        box[...] = rgb
        if kind == "hatch":
            yy, xx = np.indices(box.shape[:2])
            stripe = ((xx + yy) % 8) < 2
            box[stripe] = (box[stripe].astype(np.int32) * 2 // 5).astype(np.uint8)
        if kind == "nodata":
            yy, xx = np.indices(box.shape[:2])
            checker = ((xx // 4 + yy // 4) % 2).astype(bool)
            box[checker] = hex_rgb(NODATA_COLOURS[0])
            box[~checker] = hex_rgb(NODATA_COLOURS[1])
        canvas[y, x:x + SWATCH_W] = BOX_EDGE
        canvas[y + SWATCH_H - 1, x:x + SWATCH_W] = BOX_EDGE
        canvas[y:y + SWATCH_H, x] = BOX_EDGE
        canvas[y:y + SWATCH_H, x + SWATCH_W - 1] = BOX_EDGE
    elif kind == "line+goal":
        blend(canvas, add_stroke(np.zeros(shape), [x + 2.0, x + SWATCH_W - 8.0], [cy, cy],
                                 PATH_WIDTH), rgb)
        goal_marker(canvas, x + SWATCH_W - 5.0, cy, colour, half=4.0)
    elif kind in ("line", "switchback", "dash"):
        xs, ys = [x + 3.0, x + SWATCH_W - 3.0], [cy, cy]
        if kind == "switchback":
            blend(canvas, add_stroke(np.zeros(shape), xs, ys, SWITCHBACK_WIDTH - 1), hex_rgb(SWITCHBACK_COLOUR))
        if kind == "dash":
            cov = np.zeros(shape)
            for a in (x + 2.0, x + 14.0):
                add_stroke(cov, [a, a + 7.0], ys, PATH_WIDTH + 0.5)
            blend(canvas, cov, rgb)
        else:
            blend(canvas, add_stroke(np.zeros(shape), xs, ys, PATH_WIDTH), rgb)
    elif kind == "ramp":  # the charge's colours, empty (left) to full
        for j in range(SWATCH_W):
            canvas[y:y + SWATCH_H, x + j] = charge_colour(j / (SWATCH_W - 1))
    elif kind == "arrow":
        cov = add_stroke(np.zeros(shape), [x + 3.0, x + SWATCH_W - 6.0], [cy, cy], 1.4)
        add_polygon(cov, [x + SWATCH_W - 2.0, x + SWATCH_W - 9.0, x + SWATCH_W - 9.0],
                    [cy, cy - 3.5, cy + 3.5])
        blend(canvas, np.minimum(cov, 1.0), rgb, opacity=0.75)
    elif kind == "start":
        start_marker(canvas, cx, cy, radius=5.0)
    elif kind == "goal":
        goal_marker(canvas, cx, cy, colour, half=5.0)


def _nice(target: float) -> float:
    """The largest of 1, 2, 5 × 10ⁿ not above ``target``."""
    from decimal import Decimal

    exponent = Decimal(repr(float(target))).adjusted()
    for mantissa in (5, 2, 1):
        value = float(Decimal(mantissa).scaleb(exponent))
        if value <= target:
            return value
    return float(Decimal(1).scaleb(exponent - 1))


def ground_per_pixel(geo: Geometry, transform, crs, rows: int):
    """Ground metres (or raster units) per canvas pixel along x, and the unit's name."""
    if crs is None:
        return 1.0 / geo.m[0][0] if geo.m[0][1] == 0 else 1.0 / geo.pixels_per_cell, "cells"
    per_map_unit = np.hypot(geo.m[0][0], geo.m[0][1]) / np.hypot(transform.a, transform.d)
    metres = 1.0
    if crs.is_geographic:
        from ..model.geometry import metres_per_degree

        latitude = transform.f + transform.e * rows / 2.0 + transform.d * 0.0
        metres = float(metres_per_degree(latitude)[0])
    elif crs.is_projected:
        metres = float(crs.linear_units_factor[1])
    return metres / per_map_unit, "m"


def _scale_label(length: float, unit: str) -> str:
    """``'500 m'``, ``'2 km'``, ``'0.5 m'``: a round length as it is said."""
    if unit == "m" and length >= 1000:
        length, unit = length / 1000, "km"
    text = f"{length:,.0f}" if float(length).is_integer() else f"{length:,.{_places(length)}f}"
    return f"{text} {unit}"


def _places(value: float) -> int:
    places = 0
    while round(value, places) != value and places < 12:
        places += 1
    return places


def scale_bar(per_pixel: float, unit: str, max_px: int):
    """``(pixels, label)`` of a scale bar of a round ground length at most ``max_px`` long."""
    length = _nice(per_pixel * max_px)
    return int(round(length / per_pixel)), _scale_label(length, unit)


def _legend_box(scene, paths, loop, scale):
    """The legend box as an RGB image (white, edged), with the scale bar and north arrow."""
    f = font()
    entries = legend_entries(scene, paths, loop)
    row_h = max(f.line_height, SWATCH_H) + 3
    bar_px, bar_label = scale
    text_w = max([f.width(t) for _, _, t in entries] + [0])
    width = max(PAD + SWATCH_W + GAP + text_w + PAD, PAD + bar_px + 12 + 24 + PAD,
                PAD + f.width(bar_label) + 40)
    scale_h = f.line_height + 18
    height = PAD + row_h * len(entries) + scale_h + PAD
    box = np.full((height, width, 3), BOX_FILL, dtype=np.uint8)
    y = PAD
    for kind, colour, label in entries:
        _swatch(box, PAD, y + (row_h - SWATCH_H) // 2, kind, colour)
        f.draw(box, PAD + SWATCH_W + GAP, y + (row_h + f.ascent - f.descent) // 2, label, TEXT)
        y += row_h
    # scale bar: two halves, black and white, with end ticks; its label above
    f.draw(box, PAD, y + f.ascent, bar_label, TEXT)
    top = y + f.line_height + 4
    half = bar_px // 2
    box[top:top + 6, PAD:PAD + bar_px] = (0, 0, 0)
    box[top + 1:top + 5, PAD + half:PAD + bar_px - 1] = (255, 255, 255)
    # north arrow (grid north: the map is drawn north up), right of the scale bar
    nx, ny = width - PAD - 12.0, float(y + 4)
    shape = box.shape[:2]
    cov = add_polygon(np.zeros(shape), [nx, nx + 6.0, nx, nx - 6.0],
                      [ny, ny + 18.0, ny + 13.0, ny + 18.0])
    blend(box, np.minimum(cov, 1.0), (0, 0, 0))
    f.draw(box, int(nx) - f.width("N") // 2 - 14, int(ny) + 13, "N", TEXT)
    box[0, :] = BOX_EDGE
    box[-1, :] = BOX_EDGE
    box[:, 0] = BOX_EDGE
    box[:, -1] = BOX_EDGE
    return box


#: Corners the legend box may take, in order of preference, with their (row, col) fractions.
_LEGEND_CORNERS = (("upper right", (0.0, 1.0)), ("upper left", (0.0, 0.0)),
                   ("lower right", (1.0, 1.0)), ("lower left", (1.0, 0.0)))


def legend_corner(rows, cols, points, box=(0.35, 0.45)) -> str:
    """The corner whose box (a share of the map) covers fewest drawn points; ties in fixed order.

    Keeps the legend box off the paths, starts, goals and loop wherever the map allows it.
    """
    points = np.asarray(points, dtype=float).reshape(-1, 2)
    best, best_count = _LEGEND_CORNERS[0][0], None
    for name, (fr, fc) in _LEGEND_CORNERS:
        near_r = np.abs(points[:, 0] - fr * rows) <= box[0] * rows
        near_c = np.abs(points[:, 1] - fc * cols) <= box[1] * cols
        count = int(np.count_nonzero(near_r & near_c))
        if best_count is None or count < best_count:
            best, best_count = name, count
    return best


def _drawn_points(scene, geo):
    """``(y, x)`` canvas pixels of everything drawn over the terrain."""
    pts = [line.points for line in scene.lines] + [np.asarray(scene.starts).reshape(-1, 2),
                                                   np.asarray([p for p, _ in scene.goals]).reshape(-1, 2)]
    if scene.loop is not None:
        pts.append(scene.loop)
    pts = np.vstack([p for p in pts if len(p)] or [np.zeros((0, 2))])
    x, y = geo.to_pixels(pts)
    return np.stack([y, x], 1)


def title_text(name, starts, goals, paths, title, route=None):
    """The title line; ``route`` (the points as the user gave them, see :func:`route_text`)
    replaces the cells' ``COL,ROW``."""
    parts = [str(name)] if name else []
    if route:
        parts.append(route)
    elif starts and goals:
        (sr, sc) = starts[0]
        if len(goals) == 1:
            parts.append(f"start {sc},{sr} → goal {goals[0][1]},{goals[0][0]}")
        else:
            parts.append(f"start {sc},{sr} → {len(goals)} goals")
    if title:
        parts.append(title)
    elif len(paths) == 1 and getattr(paths[0], "cost", None) is not None:
        parts.append(f"cost {format_number(paths[0].cost)}")
    return "  ·  ".join(parts)


#: How the title names each way of giving points (pixel cells need no note: ``COL,ROW`` is what
#: the title has always shown).
_MODE_NOTES = {"pixel": "", "map": " (map x,y)", "lonlat": " (lon,lat)"}


def route_text(start, goals) -> str:
    """``start X,Y → goal X,Y (mode)`` in the coordinates the user gave: ``start`` and each of
    ``goals`` a ``(text, mode)`` pair (``mode`` ``pixel``, ``map`` or ``lonlat``); one note at
    the end when all points share a mode, else one after each point.

    >>> route_text(("10.76743,44.50105", "lonlat"), [("10.76768,44.50924", "lonlat")])
    'start 10.76743,44.50105 → goal 10.76768,44.50924 (lon,lat)'
    >>> route_text(("640505,4929045", "map"), [("50,4", "pixel")])
    'start 640505,4929045 (map x,y) → goal 50,4 (COL,ROW)'
    >>> route_text(("50,95", "pixel"), [("50,4", "pixel"), ("5,5", "pixel")])
    'start 50,95 → 2 goals'
    """
    if start is None or not goals:
        return ""
    if len({start[1], *(mode for _, mode in goals)}) == 1:
        target = f"goal {goals[0][0]}" if len(goals) == 1 else f"{len(goals)} goals"
        return f"start {start[0]} → {target}{_MODE_NOTES.get(start[1], '')}"

    def one(point):
        return f"{point[0]}{_MODE_NOTES.get(point[1]) or ' (COL,ROW)'}"

    target = f"goal {one(goals[0])}" if len(goals) == 1 else f"{len(goals)} goals"
    return f"start {one(start)} → {target}"


# -- the picture ---------------------------------------------------------------------------------

def overlay_image(labels, legend, paths=(), starts=(), goals=(), loop=None, nodata=None,
                  max_size: int = 1600, title: str | None = None, *, transform=None, crs=None,
                  field=None, name=None, arrows=False, hillshade=None,
                  route=None) -> np.ndarray:
    """The overlay as an RGB array (see :func:`render_overlay`)."""
    labels = np.asarray(labels)
    rows, cols = labels.shape
    t = _affine(transform, rows)
    paths = list(paths)
    scene = build_scene(labels, legend, paths, starts, goals, loop, nodata,
                        transform=transform, field=field, arrows=arrows, hillshade=hillshade)
    geo = map_geometry((rows, cols), t, int(max_size))
    picture, _ = paint(scene, geo)
    per_pixel, unit = ground_per_pixel(geo, t, crs, rows)
    box = _legend_box(scene, paths, loop, scale_bar(per_pixel, unit, 100))
    text = title_text(name, list(starts), list(goals), paths, title, route)
    return compose(picture, box, text, scene, geo)


def title_strip_height() -> int:
    """Rows of the title strip above the map."""
    return font(BOLD).line_height + 10


def compose(picture, box, text, scene, geo):
    """The map with the legend box in its emptiest corner when it fits (else beside or below
    the map), under a title strip."""
    bold = font(BOLD)
    h, w = picture.shape[:2]
    bh, bw = box.shape[:2]
    margin = 8
    inside = bh + 2 * margin <= 0.6 * h and bw + 2 * margin <= 0.6 * w
    if inside:
        corner = legend_corner(h, w, _drawn_points(scene, geo),
                                box=((bh + margin) / h, (bw + margin) / w))
        y = margin if corner.startswith("upper") else h - bh - margin
        x = margin if corner.endswith("left") else w - bw - margin
        picture = picture.copy()
        picture[y:y + bh, x:x + bw] = box
        body = picture
    elif w >= h:  # wide and thin: the legend below
        bwid = max(w, bw + 2 * margin)
        body = np.full((h + bh + 2 * margin, bwid, 3), 255, dtype=np.uint8)
        body[:h, :w] = picture
        body[h + margin:h + margin + bh, margin:margin + bw] = box
    else:         # tall and narrow: the legend to the right
        body = np.full((max(h, bh + 2 * margin), w + bw + 2 * margin, 3), 255, dtype=np.uint8)
        body[:h, :w] = picture
        body[margin:margin + bh, w + margin:w + margin + bw] = box
    strip_h = title_strip_height()
    width = max(body.shape[1], bold.width(text) + 2 * margin)
    out = np.full((strip_h + body.shape[0], width, 3), 255, dtype=np.uint8)
    out[strip_h:, :body.shape[1]] = body
    bold.draw(out, margin, 5 + bold.ascent, text, TEXT)
    out[strip_h - 1, :] = BOX_EDGE
    return out


def render_overlay(labels, legend, paths=(), starts=(), goals=(), loop=None, nodata=None,
                   max_size: int = 1600, title: str | None = None, *, transform=None, crs=None,
                   field=None, name=None, arrows=False, hillshade=None,
                   route=None) -> bytes:
    """The overlay PNG: terrain in legend colours, paths, start and goal markers, a title, a
    legend box with a scale bar and a north arrow.

    Parameters
    ----------
    labels : (rows, cols) int array
        The label raster.
    legend : anisonav.model.legend.Legend
    paths : sequence of Path or (N, 2) ``(row, col)`` arrays
        One per goal, drawn in :data:`PATH_COLOURS` order. A :class:`~anisonav.search.results.Path`
        is drawn along its map polyline ``xy`` when ``transform`` is given (else through its
        cell centres); its ``switchbacks`` (if any) get a yellow glow and a legend entry.
    starts, goals : sequence of ``(row, col)``
        Markers: white discs for starts, squares in the path's colour for goals.
    loop : NegativeLoop or (N, 2) ``(row, col)`` array, optional
        A negative-cost loop, drawn closed, dashed magenta.
    nodata : int, optional
        The raster's nodata label (checkerboard when the legend makes nodata impassable).
    max_size : int
        Longest side of the map in pixels: small rasters are enlarged (by a whole factor when
        north-up with square cells), large ones shrunk; nearest cell.
    title : str, optional
        Replaces the cost at the end of the title line.
    transform : affine.Affine, optional
        The raster's transform: the map is drawn north up in map space (a rotated raster
        appears rotated). None: north-up unit cells.
    crs : rasterio.crs.CRS, optional
        For the scale bar's ground metres (None: the bar counts cells).
    field : anisonav.field.Field, optional
        The compiled field: terrain pseudo-units ("too steep"), heights for the hillshade,
        per-cell azimuths for the arrows.
    name : str, optional
        The raster's name, first in the title.
    route : str, optional
        The points as the user gave them (:func:`route_text`), after the name; by default the
        start's and goal's cells as ``COL,ROW``.
    arrows : bool
        Draw the cheapest direction of travel of the units on a grid of arrows.
    hillshade : bool or None
        Shade the relief of the field's heights (None: when it has heights).

    Returns
    -------
    bytes
        A PNG file. Identical inputs give identical pixels everywhere, identical bytes for the
        same zlib.

    Examples
    --------
    >>> import numpy as np
    >>> from anisonav.model.legend import parse_legend
    >>> legend = parse_legend("units:\\n  - {value: 1, name: meadow, anisotropy: isotropic, eigenvalue: 1}\\n")
    >>> render_overlay(np.ones((4, 6), dtype=np.uint8), legend)[:4]
    b'\\x89PNG'
    """
    from .png import encode_png

    return encode_png(overlay_image(labels, legend, paths, starts, goals, loop, nodata,
                                    max_size, title, transform=transform, crs=crs, field=field,
                                    name=name, arrows=arrows, hillshade=hillshade, route=route))
