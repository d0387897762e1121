"""The cost-to-go figure (``plan --plot``): matplotlib, Agg backend, default style.

Unlike the overlay this picture is matplotlib's: its pixels follow matplotlib's version.
"""
from __future__ import annotations

import io

import numpy as np

from ..io.formats import PLOT_FORMATS, plot_format
from .scene import PATH_COLOURS

__all__ = ["render_cost_plot", "plot_format", "PLOT_FORMATS", "axis_labels", "contour_label"]

#: The metadata of each ``--plot`` format (:data:`~anisonav.io.formats.PLOT_FORMATS`) that would
#: make two runs differ.
_PLOT_METADATA = {"png": {"Software": None},
                  "pdf": {"Creator": None, "Producer": None, "CreationDate": None},
                  "svg": {"Creator": None, "Date": None}}


def _figure(width_px: int, height_px: int, layout=None):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width_px / 100.0, height_px / 100.0), dpi=100, layout=layout)
    FigureCanvasAgg(fig)
    return fig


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


def axis_labels(crs, rectilinear: bool = True) -> tuple:
    """The plot's ``(x label, y label)``: the CRS's axes and units.

    Examples
    --------
    >>> from rasterio.crs import CRS
    >>> axis_labels(CRS.from_epsg(32632))
    ('easting (metre)', 'northing (metre)')
    >>> axis_labels(CRS.from_epsg(4326))
    ('longitude (degrees)', 'latitude (degrees)')
    >>> axis_labels(None), axis_labels(CRS.from_epsg(32632), rectilinear=False)
    (('x (raster units)', 'y (raster units)'), ('column', 'row'))
    """
    if not rectilinear:
        return "column", "row"
    if crs is None:
        return "x (raster units)", "y (raster units)"
    if crs.is_geographic:
        return "longitude (degrees)", "latitude (degrees)"
    try:
        unit = crs.linear_units or "unknown unit"
    except Exception:  # pragma: no cover - a CRS without units
        unit = "unknown unit"
    unit = {"m": "metre", "metre": "metre", "meter": "metre"}.get(str(unit).lower(), unit)
    return f"easting ({unit})", f"northing ({unit})"


def contour_label(value: float) -> str:
    """A contour's label: a plain number, no exponent (``175000``, ``2.5``, ``0``).

    >>> [contour_label(v) for v in (1.75e5, 2.5, -0.0, 0.125, 1234567.0)]
    ['175000', '2.5', '0', '0.125', '1234567']
    """
    value = float(value) + 0.0
    if value == int(value) and abs(value) < 1e15:
        return str(int(value))
    return f"{value:.6f}".rstrip("0").rstrip(".")


def render_cost_plot(cost, paths=(), starts=(), goals=(), transform=None, title=None,
                     units_label: str = "cost", max_size: int = 800, fmt: str = "png",
                     crs=None) -> bytes:
    """A matplotlib figure of the cost-to-go field, its contours and the path(s), as bytes.

    ``fmt``: ``png`` (default), ``pdf`` or ``svg`` (:func:`plot_format`); the files carry no
    date or software name, so two runs give the same bytes.

    Parameters
    ----------
    cost : (rows, cols) float array
        Accumulated cost from the start; ``inf`` (unreachable) is left blank.
    paths, starts, goals : as for :func:`render_overlay`.
    transform : affine.Affine, optional
        When north-up, the axes are in map coordinates; otherwise column and row.
    crs : rasterio.crs.CRS, optional
        Names the axes and their units (:func:`axis_labels`).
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
        from ..io.coords import apply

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
            ax.clabel(cs, fontsize=6, fmt=contour_label)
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
        xlabel, ylabel = axis_labels(crs, rectilinear)
        ax.set_xlabel(xlabel)
        ax.set_ylabel(ylabel)
        ax.set_title(title or "cost to go from the start")
        buf = io.BytesIO()
        fig.savefig(buf, format=fmt, metadata=_PLOT_METADATA[fmt], dpi=100)
    return buf.getvalue()
