"""Direction rasters: the back-link of every cell of a cost-to-go field, in two encodings.

``anisonav`` (the default): three bands, ``back_azimuth`` (degrees clockwise from grid north, on
the ground) and ``back_dcol``, ``back_drow`` (the pixel step to the cell the path comes from).

``grass``: one band as GRASS ``r.cost outdir=`` / ``r.walk outdir=`` write it, so that
``r.path`` (and ``r.drain -d``) follow it: at each cell, the direction **to the cell the least-cost
path comes from** (towards the start), in degrees counter-clockwise from east on the grid, with
GRASS's nominal values: multiples of 45 for the 8 neighbours (east is 360, not 0: ``r.path``
stops at cells whose direction is ≤ 0) and 22.5 + 45·k for the knight's moves of 16 neighbours
(``r.cost -k``); nodata (NaN, GRASS's null) at the start and where no path arrives, where
``r.path`` stops.  GRASS has no code for
the longer moves of 32 or 48 neighbours, so the format needs ``--neighbourhood`` 4, 8 or 16.

Examples
--------
>>> grass_degrees(np.array([[1, 0], [0, -1], [-2, 1]]))   # back steps (dcol, drow)
array([360. ,  90. , 202.5])
"""
from __future__ import annotations

import numpy as np

from ..errors import InputError
from ..model import libm

__all__ = ["DIRECTION_FORMATS", "GRASS_NEIGHBOURHOODS", "grass_degrees", "grass_direction_band",
           "check_direction_format"]

#: The encodings of ``--direction-format``.
DIRECTION_FORMATS = ("anisonav", "grass")
#: Neighbourhoods whose moves GRASS's direction codes cover.
GRASS_NEIGHBOURHOODS = (4, 8, 16)


def grass_degrees(back_steps) -> np.ndarray:
    """GRASS's direction codes of pixel steps ``(dcol, drow)`` (rows grow southwards).

    The angle of the step on the grid, counter-clockwise from east, rounded to GRASS's nominal
    22.5° (exact for the 8 neighbours; the knight's moves' 26.57° → 22.5, 63.43° → 67.5, as
    ``r.cost -k`` writes them); east is 360.

    Raises
    ------
    ValueError
        A step longer than a knight's move, which GRASS cannot encode.
    """
    steps = np.asarray(back_steps, dtype=float).reshape(-1, 2)
    size = np.abs(steps)
    if ((size.max(axis=1) > 2) | (size.min(axis=1) == 2)).any():
        raise ValueError("GRASS direction codes cover 16 neighbours at most")
    angle = np.degrees(libm.arctan2(-steps[:, 1], steps[:, 0]))
    nominal = np.round(angle / 22.5) * 22.5 % 360.0
    return np.where(nominal == 0.0, 360.0, nominal)


def grass_direction_band(ctg) -> np.ndarray:
    """The ``r.cost outdir=`` band of a :class:`~anisonav.search.results.CostToGo` (float32
    degrees; NaN, GRASS's null, at the start and where no path arrives)."""
    direction = np.asarray(ctg.direction)
    offsets = np.asarray(ctg.offsets)
    try:
        codes = grass_degrees(-offsets)  # the back step of the arriving arc
    except ValueError:
        raise InputError("--direction-format grass: the search used moves longer than a "
                         "knight's move, which GRASS cannot encode; use --neighbourhood 4, 8 "
                         "or 16") from None
    valid = direction >= 0
    band = np.where(valid, codes[np.where(valid, direction, 0)], np.nan)
    return band.astype(np.float32)


def check_direction_format(fmt: str, neighbourhood: int, solver: str = "graph") -> None:
    """Refuse, before any work, a GRASS direction raster of a search GRASS cannot encode."""
    if fmt != "grass":
        return
    if int(neighbourhood) not in GRASS_NEIGHBOURHOODS:
        raise InputError(f"--direction-format grass: GRASS direction codes cover 8 neighbours "
                         f"and 16 (r.cost -k), not {neighbourhood}; use --neighbourhood 4, 8 or "
                         "16")
    if solver == "eikonal":
        raise InputError("--direction-format grass: the eikonal solver's directions are not "
                         "moves between cells; use --solver graph")
