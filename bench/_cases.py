"""The benchmark maps: label rasters, legends and queries (deterministic, fixed seed).

* ``weak``: smooth random blobs of five units (two isotropic, three weak with different
  azimuths), the map of rows (a), (c) and the large plan.
* ``hill``: the paper's Fig. 4 kind of hill side: strong meadow [50, -1] uphill to grid north,
  with gains downhill, crossed SW→NE by a straight strong road [5, -3] azimuth 45, about five
  cells wide.  Row (b) descends it.

Queries are ``(row, col)`` cells.
"""
from __future__ import annotations

import numpy as np

SEED = 20240607
BLOB_SIGMA = 12.0        # cells: the blobs' texture is the same at every map size
ROAD_HALF_WIDTH = 2.0    # cells within 2 px of the centre line: about 5 cells across

WEAK_LEGEND = """\
units:
  - {value: 1, name: grass, anisotropy: isotropic, eigenvalue: 1}
  - {value: 2, name: scrub, anisotropy: isotropic, eigenvalue: 4}
  - {value: 3, name: furrows_n, anisotropy: weak, eigenvalues: [1, 9], azimuth: 0}
  - {value: 4, name: furrows_ene, anisotropy: weak, eigenvalues: [2, 8], azimuth: 60}
  - {value: 5, name: furrows_ese, anisotropy: weak, eigenvalues: [1, 16], azimuth: 120}
nodata: impassable
"""

HILL_LEGEND = """\
units:
  - {value: 1, name: meadow, anisotropy: strong, eigenvalues: [50, -1], azimuth: 0}
  - {value: 2, name: road, anisotropy: strong, eigenvalues: [5, -3], azimuth: 45}
nodata: impassable
"""

LEGENDS = {"weak": WEAK_LEGEND, "hill": HILL_LEGEND}

#: Costs per metre of the weak map's labels 1..5 (index 0 unused) for the per-cell row: the
#: fixed-unit field is PERCELL_LEGEND, the per-cell one the cost surface ``PERCELL_COSTS[labels]``.
PERCELL_COSTS = (0.0, 1.0, 2.0, 1.5, 3.0, 0.7)
PERCELL_LEGEND = "units:\n" + "".join(
    f"  - {{value: {v}, name: u{v}, anisotropy: isotropic, cost: {c}}}\n"
    for v, c in enumerate(PERCELL_COSTS) if v)


def weak_map(size: int, seed: int = SEED) -> np.ndarray:
    """Smooth random blobs of units 1..5: per unit a smoothed white noise, the largest wins."""
    from scipy import ndimage

    rng = np.random.default_rng(seed)
    best = None
    labels = np.ones((size, size), dtype=np.uint8)
    for value in range(1, 6):
        noise = rng.standard_normal((size, size), dtype=np.float32)
        field = ndimage.gaussian_filter(noise, BLOB_SIGMA, mode="wrap")
        del noise
        if best is None:
            best = field
            continue
        wins = field > best
        np.maximum(best, field, out=best)
        labels[wins] = value
        del field, wins
    return labels


def hill_map(size: int) -> np.ndarray:
    """Meadow (1) with a straight road (2) from near the SW corner to near the NE corner."""
    y, x = np.mgrid[0:size, 0:size].astype(float)
    p = np.array([0.02, 0.98]) * (size - 1)   # (col, row): SW
    q = np.array([0.98, 0.02]) * (size - 1)   # NE
    d = q - p
    t = np.clip(((x - p[0]) * d[0] + (y - p[1]) * d[1]) / (d @ d), 0.0, 1.0)
    dist = np.hypot(x - (p[0] + t * d[0]), y - (p[1] + t * d[1]))
    return np.where(dist <= ROAD_HALF_WIDTH, 2, 1).astype(np.uint8)


def make_map(kind: str, size: int) -> np.ndarray:
    return weak_map(size) if kind == "weak" else hill_map(size)


def corner_query(size: int):
    """(a): NW corner to SE corner."""
    return (0, 0), (size - 1, size - 1)


def descent_query(size: int):
    """(b): the sample map's query (b) scaled: from high up NW of the road to low down SE of it."""
    start = (int(round(0.08 * (size - 1))), int(round(0.66 * (size - 1))))
    goal = (int(round(0.92 * (size - 1))), int(round(0.30 * (size - 1))))
    return start, goal


# -- arc-slope models (issue 14) ---------------------------------------------------------------

#: The weak map's five labels as isotropic frictions (seconds per metre, r.walk's sense); the
#: fixed-unit search of the arc-slope rows.
FRICTION_LEGEND = """\
units:
  - {value: 1, name: grass, anisotropy: isotropic, cost: 0.2}
  - {value: 2, name: scrub, anisotropy: isotropic, cost: 1.0}
  - {value: 3, name: heath, anisotropy: isotropic, cost: 0.5}
  - {value: 4, name: bog, anisotropy: isotropic, cost: 2.0}
  - {value: 5, name: wood, anisotropy: isotropic, cost: 0.8}
nodata: impassable
"""

#: ``slope_model:`` blocks timed against the fixed-unit search (the DEM is given as an array).
SLOPE_MODELS = {
    "r.walk": "{model: r.walk}",
    "tobler": "{model: tobler}",
    "vertical_factor": "{model: vertical_factor, table: [[-45, 2.5], [-10, 0.8], [0, 1], "
                       "[20, 2], [45, 4]]}",
}
#: A strong slope-table unit with gains, oriented uphill: on the bench DEM about nine cells in
#: ten have a negative eigenvalue (costs relaxed cell by cell).
STRONG_GAINS_LEGEND = """
terrain: {dem: dem.tif}
units:
  - value: 1
    name: meadow
    anisotropy: strong
    eigenvalues: {slope_table: [[0, [9, 4]], [10, [9, -1]], [30, [16, -4]]]}
    azimuth: uphill
"""
CELL_METRES = 10.0       # the arc-slope rows' pixel size
RELIEF_METRES = 150.0    # standard deviation of the smooth DEM


def dem_map(size: int, seed: int = SEED + 1) -> np.ndarray:
    """A smooth random DEM (metres) on the benchmark grid: slopes of a few to ~30 degrees."""
    from scipy import ndimage

    rng = np.random.default_rng(seed)
    noise = rng.standard_normal((size, size))
    dem = ndimage.gaussian_filter(noise, 3 * BLOB_SIGMA, mode="reflect")
    return (dem - dem.mean()) / dem.std() * RELIEF_METRES


def spread_starts(size: int, count: int = 10):
    """``count`` start cells spread over the map (the multi-source row)."""
    ring = np.linspace(0.1, 0.9, count)
    return [(int(round(a * (size - 1))), int(round(b * (size - 1))))
            for a, b in zip(ring, ring[::-1] if count > 1 else ring)]
