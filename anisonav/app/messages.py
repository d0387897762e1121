"""What the user is told about a negative loop: where it is, and the way out."""
from __future__ import annotations

__all__ = ["loop_message", "summary"]


def loop_message(raster, loop) -> str:
    """Where a negative loop is: cost, units, cells, map (and lon/lat) coordinates, the way out.

    ``loop``: a :class:`~anisonav.search.results.NegativeLoop`; ``raster``: the
    :class:`~anisonav.io.raster.LabelRaster` (for lon/lat), or None.
    """
    cells = [tuple(int(v) for v in c) for c in loop.cells]
    parts = [f"the map holds a closed loop of negative cost {loop.cost:.6g}"]
    if loop.units:
        parts.append(f"through {', '.join(loop.units)}")
    if cells:
        rows = [r for r, _ in cells]
        cols = [c for _, c in cells]
        shown = " → ".join(f"{c},{r}" for r, c in cells[:6]) + (" → …" if len(cells) > 6 else "")
        parts.append(f"over {len(cells)} cells (COL,ROW {shown}; cols {min(cols)}–{max(cols)}, "
                     f"rows {min(rows)}–{max(rows)})")
        if len(loop.xy):
            x, y = (float(v) for v in loop.xy[0])
            where = f"at x={x:.10g} y={y:.10g}"
            if raster is not None and raster.crs is not None:
                from ..io.coords import map_to_lonlat

                lon, lat = map_to_lonlat(raster.crs, [x], [y])
                where += f" (lon {lon[0]:.6f}, lat {lat[0]:.6f})"
            parts.append(f"starting {where}")
    return (" ".join(parts) + ": gains there are unbounded, so no least-cost path exists; "
            "use --gains clamp to plan with negative arc costs set to zero")


def _units(raster) -> str:
    if raster.crs is not None:
        return " m"
    return " map units" if getattr(raster, "georeferenced", True) else " pixels"


def summary(outcome, seconds: float) -> str:
    """The one line ``anisonav plan`` ends with on stderr: cost and length of each path, the
    method and the time, e.g. ``1 path (astar, 0.21 s): cost 5351.95, length 1197 m``."""
    from ..io.geojson import net_cost

    result = outcome.result
    unit = _units(outcome.raster)
    parts = []
    several = len(outcome.all_starts) > 1
    for i, path in enumerate(result.paths):
        label = f"goal {i}: " if len(result.paths) > 1 else ""
        if several:
            label += f"from start {outcome.start_of(path)[0]}, "
        text = f"{label}cost {net_cost(path):.6g}, length {path.length:.6g}{unit}"
        use = getattr(path, "battery", None)
        if use is not None:
            text += (f", charge {use.charge_start:.6g} → {use.charge_end:.6g} (least "
                     f"{use.min_charge:.6g}, wasted gain {use.wasted_gain:.6g})")
        parts.append(text)
    count = len(result.paths)
    head = f"{count} path{'s' if count != 1 else ''} ({result.method}, {seconds:.2f} s)"
    if not count and outcome.cost_to_go is not None:
        import numpy as np

        reached = int(np.isfinite(outcome.cost_to_go.cost).sum())
        return f"cost field from the start ({result.method}, {seconds:.2f} s): {reached} cells reached"
    return head + ": " + "; ".join(parts)
