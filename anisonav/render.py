"""Pictures: the PNG overlay of paths on the label raster, and the cost-to-go plot.

Both are rendered with matplotlib's Agg backend under matplotlib's default style (whatever the
user's ``matplotlibrc`` says), and the overlay's pixels are written by Pillow with no text chunks:
the same inputs give the same bytes on every run (no timestamp, no software version). The bytes
may differ between matplotlib/FreeType/zlib versions, as rasterised text and compression do.

The overlay is drawn in the raster's grid (column right, row down), so a rotated raster appears
unrotated; small rasters are enlarged by a whole factor and large ones shrunk (nearest cell,
deterministic) so that the longer side is at most ``max_size`` pixels.
"""
from __future__ import annotations

import io

import numpy as np

__all__ = [
    "UNIT_PALETTE",
    "PATH_COLOURS",
    "unit_colours",
    "render_overlay",
    "render_cost_plot",
    "write_png",
]

#: Colours of units whose legend gives none, in legend order (ColorBrewer Set3, light terrain tints).
UNIT_PALETTE = (
    "#8dd3c7", "#ffffb3", "#bebada", "#fb8072", "#80b1d3", "#fdb462",
    "#b3de69", "#fccde5", "#d9d9d9", "#bc80bd", "#ccebc5", "#ffed6f",
)
#: Colour of impassable units with no colour of their own.
IMPASSABLE_COLOUR = "#4d4d4d"
#: Nodata cells (when nodata is impassable): a grey checkerboard.
NODATA_COLOURS = ("#bdbdbd", "#f0f0f0")
#: Unknown label values (no unit): black.
UNKNOWN_COLOUR = "#000000"
#: Path colours, one per goal (cycled).
PATH_COLOURS = (
    "#d62728", "#1f77b4", "#ff7f0e", "#9467bd", "#2ca02c",
    "#8c564b", "#e377c2", "#17becf", "#bcbd22", "#000000",
)
LOOP_COLOUR = "#ff00ff"
#: Switchbacks: the stretches a path drives as a zig-zag, dashed over the path.
SWITCHBACK_COLOUR = "#ffd400"
ENLARGE_TO = 800


def _rgb(hex_colour: str) -> np.ndarray:
    h = hex_colour.lstrip("#")
    if len(h) == 3:
        h = "".join(ch * 2 for ch in h)
    return np.array([int(h[i:i + 2], 16) for i in (0, 2, 4)], dtype=np.uint8)


def unit_colours(legend) -> dict:
    """``{unit name: '#rrggbb'}``: the legend's colours, else the fixed palette in legend order."""
    colours, k = {}, 0
    for unit in legend.units:
        if unit.colour:
            colours[unit.name] = unit.colour
        elif unit.impassable:
            colours[unit.name] = IMPASSABLE_COLOUR
        else:
            colours[unit.name] = UNIT_PALETTE[k % len(UNIT_PALETTE)]
            k += 1
    return colours


def _output_shape(rows: int, cols: int, max_size: int) -> tuple[int, int, float]:
    longest = max(rows, cols)
    if longest > max_size:
        scale = max_size / longest
    else:
        scale = float(max(1, min(ENLARGE_TO, max_size) // longest))
    return max(1, int(round(rows * scale))), max(1, int(round(cols * scale))), scale


def _sample_index(n_out: int, n_in: int) -> np.ndarray:
    return np.minimum(((np.arange(n_out) + 0.5) * n_in / n_out).astype(np.int64), n_in - 1)


def _cells_of(item) -> np.ndarray:
    cells = getattr(item, "cells", item)
    return np.asarray(cells, dtype=float).reshape(-1, 2)


def _polyline_of(item) -> np.ndarray:
    """A path's vertices in pixel coordinates ``(col, row)`` (cell centres at +0.5): the
    refined polyline's ``pixels`` when the path has them, else its cells' centres."""
    pixels = getattr(item, "pixels", None)
    if pixels is not None:
        return np.asarray(pixels, dtype=float).reshape(-1, 2)
    cells = _cells_of(item)
    return np.stack([cells[:, 1] + 0.5, cells[:, 0] + 0.5], axis=-1)


def _terrain(labels, legend, nodata, out_rows, out_cols):
    """RGB image of the label raster at the output size, and which units/nodata appear."""
    ri = _sample_index(out_rows, labels.shape[0])
    ci = _sample_index(out_cols, labels.shape[1])
    small = labels[np.ix_(ri, ci)]
    img = np.empty(small.shape + (3,), dtype=np.uint8)
    img[...] = _rgb(UNKNOWN_COLOUR)
    colours = unit_colours(legend)
    nodata_mask = np.zeros(small.shape, dtype=bool) if nodata is None else small == nodata
    nodata_unit = None if legend.nodata == "impassable" else legend.unit_named(legend.nodata)
    yy, xx = np.indices(small.shape)
    hatch = ((xx + yy) % 8) < 2
    shown = []
    for unit in legend.units:
        mask = (small == unit.value) & ~nodata_mask
        if nodata_unit is not None and unit.name == nodata_unit.name:
            mask |= nodata_mask
        if not mask.any():
            continue
        img[mask] = _rgb(colours[unit.name])
        if unit.impassable:
            dark = (img[mask & hatch].astype(np.int32) * 2 // 5).astype(np.uint8)
            img[mask & hatch] = dark
        shown.append(unit)
    has_nodata = bool(nodata_mask.any()) and nodata_unit is None
    if has_nodata:
        checker = ((xx // 8 + yy // 8) % 2).astype(bool)
        img[nodata_mask & checker] = _rgb(NODATA_COLOURS[0])
        img[nodata_mask & ~checker] = _rgb(NODATA_COLOURS[1])
    return img, shown, has_nodata, colours


def _figure(width_px: int, height_px: int, layout=None):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width_px / 100.0, height_px / 100.0), dpi=100, layout=layout)
    FigureCanvasAgg(fig)
    return fig


def _png_bytes(rgb: np.ndarray) -> bytes:
    """PNG of an RGB array with no ancillary text or time chunks."""
    from PIL import Image

    buf = io.BytesIO()
    Image.fromarray(np.ascontiguousarray(rgb), mode="RGB").save(
        buf, format="PNG", optimize=False, compress_level=6
    )
    return buf.getvalue()


#: Corners the legend box may take, in order of preference, with their (row, col) fractions.
_LEGEND_CORNERS = (("upper right", (0.0, 1.0)), ("upper left", (0.0, 0.0)),
                   ("lower right", (1.0, 1.0)), ("lower left", (1.0, 0.0)))


def _legend_corner(rows, cols, points, box=(0.35, 0.45)) -> str:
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


def render_overlay(labels, legend, paths=(), starts=(), goals=(), loop=None, nodata=None,
                   max_size: int = 1600, title: str | None = None) -> bytes:
    """The overlay PNG: terrain in legend colours, paths, start and goal markers, a legend box.

    Parameters
    ----------
    labels : (rows, cols) int array
        The label raster.
    legend : anisonav.model.legend.Legend
    paths : sequence of Path or (N, 2) ``(row, col)`` arrays
        One per goal; drawn in :data:`PATH_COLOURS` order.
    starts, goals : sequence of ``(row, col)``
        Markers: white discs for starts, squares in the path's colour for goals.
    loop : NegativeLoop or (N, 2) ``(row, col)`` array, optional
        A negative-cost loop, drawn closed, dashed magenta.
    nodata : int, optional
        The raster's nodata label (checkerboard when the legend makes nodata impassable).
    max_size : int
        Longest side of the image in pixels.
    title : str, optional
        A caption in the top-left corner.

    Returns
    -------
    bytes
        A PNG file. Identical inputs give identical bytes.
    """
    import matplotlib
    import matplotlib.style
    from matplotlib import patheffects
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    labels = np.asarray(labels)
    rows, cols = labels.shape
    out_rows, out_cols, scale = _output_shape(rows, cols, int(max_size))
    img, shown, has_nodata, colours = _terrain(labels, legend, nodata, out_rows, out_cols)

    with matplotlib.style.context("default"), matplotlib.rc_context(
        {"path.simplify": False, "font.family": "DejaVu Sans", "svg.hashsalt": "anisonav"}
    ):
        fig = _figure(out_cols, out_rows)
        ax = fig.add_axes((0, 0, 1, 1))
        ax.set_axis_off()
        ax.imshow(img, interpolation="nearest", extent=(0, cols, rows, 0), resample=False)
        ax.set_xlim(0, cols)
        ax.set_ylim(rows, 0)
        lw = 2.2
        halo = [patheffects.withStroke(linewidth=lw + 2.0, foreground="white")]
        handles = []
        for unit in shown:
            handles.append(Patch(facecolor=colours[unit.name], edgecolor="#333333",
                                 hatch="////" if unit.impassable else None,
                                 label=unit.name + (" (impassable)" if unit.impassable else "")))
        if has_nodata:
            handles.append(Patch(facecolor=NODATA_COLOURS[0], edgecolor="#333333", hatch="..",
                                 label="nodata"))
        if loop is not None:
            cells = _cells_of(loop)
            if len(cells):
                closed = np.vstack([cells, cells[:1]])
                ax.plot(closed[:, 1] + 0.5, closed[:, 0] + 0.5, color=LOOP_COLOUR, lw=lw + 0.8,
                        ls=(0, (4, 2)), path_effects=halo, zorder=4, solid_capstyle="round")
                cost = getattr(loop, "cost", None)
                text = "negative loop" + (f" (cost {cost:.4g})" if cost is not None else "")
                handles.append(Line2D([], [], color=LOOP_COLOUR, lw=lw, ls=(0, (4, 2)), label=text))
        switchbacks = False
        for i, path in enumerate(paths):
            line = _polyline_of(path)
            if not len(line):
                continue
            colour = PATH_COLOURS[i % len(PATH_COLOURS)]
            ax.plot(line[:, 0], line[:, 1], color=colour, lw=lw, zorder=5,
                    path_effects=halo, solid_capstyle="round", solid_joinstyle="round")
            for sb in getattr(path, "switchbacks", ()) or ():
                # a zig-zag between two legs: the stretch dashed over in yellow
                stretch = line[sb.first_vertex:sb.last_vertex + 1]
                ax.plot(stretch[:, 0], stretch[:, 1], color=SWITCHBACK_COLOUR, lw=lw * 0.7,
                        zorder=5.5, ls=(0, (2, 1.5)), solid_capstyle="butt")
                switchbacks = True
            label = "path" if len(paths) == 1 else f"path to goal {i}"
            cost = getattr(path, "cost", None)
            if cost is not None:
                label += f" (cost {cost:.4g})"
            handles.append(Line2D([], [], color=colour, lw=lw, label=label))
        if switchbacks:
            handles.append(Line2D([], [], color=SWITCHBACK_COLOUR, lw=lw * 0.7, ls=(0, (2, 1.5)),
                                  path_effects=[patheffects.withStroke(linewidth=lw,
                                                                       foreground=PATH_COLOURS[0])],
                                  label="switchbacks (zig-zag)"))
        ms = 9.0
        for r, c in starts:
            ax.plot([c + 0.5], [r + 0.5], marker="o", ms=ms, mfc="white", mec="black", mew=1.5,
                    ls="none", zorder=6)
        for i, (r, c) in enumerate(goals):
            ax.plot([c + 0.5], [r + 0.5], marker="s", ms=ms - 1,
                    mfc=PATH_COLOURS[i % len(PATH_COLOURS)], mec="black", mew=1.5, ls="none",
                    zorder=6)
        if starts:
            handles.append(Line2D([], [], marker="o", ms=7, mfc="white", mec="black", ls="none",
                                  label="start"))
        if goals:
            handles.append(Line2D([], [], marker="s", ms=6, mfc=PATH_COLOURS[0], mec="black",
                                  ls="none", label="goal" if len(goals) == 1 else "goals"))
        if handles:
            fontsize = 8 if min(out_rows, out_cols) >= 300 else 6
            drawn = [_cells_of(p) for p in paths] + [np.asarray(starts), np.asarray(goals)]
            if loop is not None:
                drawn.append(_cells_of(loop))
            drawn = [d.reshape(-1, 2) for d in drawn if np.size(d)]
            corner = _legend_corner(rows, cols, np.vstack(drawn) if drawn else np.zeros((0, 2)))
            ax.legend(handles=handles, loc=corner, fontsize=fontsize, framealpha=0.85,
                      fancybox=False, edgecolor="#333333", borderpad=0.5, handlelength=1.6)
        if title:
            ax.text(0.01, 0.99, title, transform=ax.transAxes, ha="left", va="top", fontsize=8,
                    bbox=dict(facecolor="white", alpha=0.8, edgecolor="none", pad=2))
        fig.canvas.draw()
        rgba = np.asarray(fig.canvas.buffer_rgba())
        rgb = rgba[..., :3].copy()
    return _png_bytes(rgb)


#: Formats of ``--plot``, by file suffix, and the metadata that would make two runs differ.
PLOT_FORMATS = {".png": "png", ".pdf": "pdf", ".svg": "svg"}
_PLOT_METADATA = {"png": {"Software": None},
                  "pdf": {"Creator": None, "Producer": None, "CreationDate": None},
                  "svg": {"Creator": None, "Date": None}}


def plot_format(path) -> str:
    """The figure format of ``--plot PATH``, from its suffix (``.png``, ``.pdf``, ``.svg``).

    Raises
    ------
    InputError
        Another suffix (the bytes would not be what the name says).

    Examples
    --------
    >>> plot_format("cost.PDF")
    'pdf'
    """
    import os

    from .errors import InputError

    suffix = os.path.splitext(os.fspath(path))[1].lower()
    if suffix not in PLOT_FORMATS:
        raise InputError(f"--plot {path}: unknown figure format {suffix or '(no suffix)'!r}; "
                         f"name it {', '.join('*' + s for s in PLOT_FORMATS)}")
    return PLOT_FORMATS[suffix]


def render_cost_plot(cost, paths=(), starts=(), goals=(), transform=None, title=None,
                     units_label: str = "cost", max_size: int = 800, fmt: str = "png") -> bytes:
    """A matplotlib figure of the cost-to-go field, its contours and the path(s), as bytes.

    ``fmt``: ``png`` (default), ``pdf`` or ``svg`` (:func:`plot_format`); the files carry no
    date or software name, so two runs give the same bytes.

    Parameters
    ----------
    cost : (rows, cols) float array
        Accumulated cost from the start; ``inf`` (unreachable) is left blank.
    paths, starts, goals : as for :func:`render_overlay`.
    transform : affine.Affine, optional
        When north-up, the axes are labelled in map coordinates; otherwise column and row.
    """
    import matplotlib
    import matplotlib.style
    from matplotlib.ticker import MaxNLocator

    cost = np.asarray(cost, dtype=float)
    rows, cols = cost.shape
    step = max(1, int(np.ceil(max(rows, cols) / max_size)))
    small = cost[::step, ::step]
    finite = np.isfinite(small)
    rectilinear = transform is not None and transform.b == 0 and transform.d == 0
    if rectilinear:
        from .io.coords import apply

        x0, y0 = apply(transform, 0, 0)
        x1, y1 = apply(transform, cols, rows)

        def to_xy(r, c):
            return apply(transform, np.asarray(c, dtype=float) + 0.5, np.asarray(r, dtype=float) + 0.5)

        extent = (x0, x1, y1, y0)
    else:
        def to_xy(r, c):
            return np.asarray(c) + 0.5, np.asarray(r) + 0.5

        extent = (0, cols, rows, 0)

    with matplotlib.style.context("default"), matplotlib.rc_context({"svg.hashsalt": "anisonav"}):
        aspect = rows / cols if cols else 1.0
        width = 7.0
        fig = _figure(int(width * 100), int(max(3.0, min(12.0, width * aspect * 0.9 + 1.0)) * 100),
                      layout="constrained")
        ax = fig.add_subplot(1, 1, 1)
        masked = np.ma.masked_invalid(small)
        im = ax.imshow(masked, cmap="viridis", interpolation="nearest", extent=extent,
                       origin="upper", aspect="equal")
        fig.colorbar(im, ax=ax, label=units_label, shrink=0.85)
        if finite.sum() >= 4 and np.ptp(small[finite]) > 0 and min(small.shape) >= 2:
            levels = MaxNLocator(nbins=12).tick_values(small[finite].min(), small[finite].max())
            rr = (np.arange(small.shape[0]) * step + 0.5 * step)
            cc = (np.arange(small.shape[1]) * step + 0.5 * step)
            if rectilinear:
                X = transform.c + transform.a * cc
                Y = transform.f + transform.e * rr
            else:
                X, Y = cc, rr
            filled = np.where(finite, small, np.nan)
            cs = ax.contour(X, Y, filled, levels=levels, colors="white", linewidths=0.6)
            ax.clabel(cs, fontsize=6, fmt="%.4g")
        for i, path in enumerate(paths):
            line = _polyline_of(path)
            if len(line):
                x, y = to_xy(line[:, 1] - 0.5, line[:, 0] - 0.5)
                ax.plot(x, y, color=PATH_COLOURS[i % len(PATH_COLOURS)], lw=2)
        for r, c in starts:
            x, y = to_xy(r, c)
            ax.plot([x], [y], "o", mfc="white", mec="black", ms=8)
        for i, (r, c) in enumerate(goals):
            x, y = to_xy(r, c)
            ax.plot([x], [y], "s", mfc=PATH_COLOURS[i % len(PATH_COLOURS)], mec="black", ms=7)
        ax.ticklabel_format(useOffset=False, style="plain")
        ax.set_xlabel("x" if rectilinear else "column")
        ax.set_ylabel("y" if rectilinear else "row")
        ax.set_title(title or "cost to go from the start")
        buf = io.BytesIO()
        fig.savefig(buf, format=fmt, metadata=_PLOT_METADATA[fmt], dpi=100)
    return buf.getvalue()


def write_png(path, data: bytes) -> None:
    """Write PNG bytes atomically."""
    from .io.atomic import write_bytes_atomic

    write_bytes_atomic(path, data)
