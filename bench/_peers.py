"""The peers' inputs, built from the engine's own tables in vectorised numpy.

* :func:`csr_graph`: the explicit stencil graph of the ``segment`` rule as a scipy CSR matrix,
  built from the definition (for each offset ``k``, every cell's arc cost at once from the
  field's ``unit_index`` and the Planner's tables ``cost``, ``seg_ptr/seg_dcol/seg_drow/seg_frac``;
  an arc touching an impassable cell does not exist).  Optionally reduced by the Planner's
  linear potential (``w − ⟨ℓ, g_k⟩ ≥ 0``), which makes scipy's Dijkstra valid on maps with gains.
* :func:`isotropic_equivalent`: per-cell scalar costs for scikit-image's MCP, which knows
  nothing of direction: the mean, over the stencil's directions, of the unit's |cost per metre|.
* :func:`write_r_cost_script`: the GRASS session that imports a friction GeoTIFF, runs
  ``r.cost`` from a point (timing the module alone) and exports its cost raster.
"""
from __future__ import annotations

import numpy as np


def arc_weights(field, tables, reduction=None) -> np.ndarray:
    """Arc costs ``(cells, K)``: ``W[r*cols + c, k]`` for the arc leaving (r, c) by offset k,
    ``+inf`` where the arc does not exist (off the raster or touching an impassable cell)."""
    if not field.uniform:
        raise ValueError("the benchmark's explicit graph assumes one ground Jacobian (projected map)")
    if getattr(field, "coefficients", None) is not None:
        raise ValueError("the benchmark's explicit graph assumes per-unit cost tables "
                         "(no per-cell coefficients)")
    unit_index = field.unit_index.astype(np.intp)
    rows, cols = unit_index.shape
    offsets = tables.offsets
    n_k = len(offsets)
    weights = np.full((rows, cols, n_k), np.inf)
    for k, (dcol, drow) in enumerate(offsets.tolist()):
        # Sources whose target (row + drow, col + dcol) is inside the raster.
        r0, r1 = max(0, -drow), rows - max(0, drow)
        c0, c1 = max(0, -dcol), cols - max(0, dcol)
        if r1 <= r0 or c1 <= c0:
            continue
        table = tables.cost[0, :, k]            # cost of the whole arc inside each unit
        w = np.zeros((r1 - r0, c1 - c0))
        ok = np.ones((r1 - r0, c1 - c0), dtype=bool)
        for s in range(tables.seg_ptr[k], tables.seg_ptr[k + 1]):
            dr, dc = int(tables.seg_drow[s]), int(tables.seg_dcol[s])
            units = unit_index[r0 + dr:r1 + dr, c0 + dc:c1 + dc]
            w += tables.seg_frac[s] * table[units]
            ok &= field.passable[units]
        if reduction is not None:
            w -= reduction[k]
        w[~ok] = np.inf
        weights[r0:r1, c0:c1, k] = w
    return weights.reshape(rows * cols, n_k)


def csr_graph(field, tables, reduction=None):
    """The explicit graph as ``scipy.sparse.csr_matrix`` (rows: tails, columns: heads).

    With ``reduction`` (per offset ``⟨ℓ, g_k⟩``), weights are reduced costs, clipped at 0 for
    rounding exactly as the engine does (the potential guarantees ``w ≥ −tiny``).
    Explicit zero weights are kept: scipy.sparse.csgraph treats them as arcs.
    """
    import scipy.sparse as sp

    rows, cols = field.shape
    n = rows * cols
    weights = arc_weights(field, tables, reduction)
    if reduction is not None:
        finite = np.isfinite(weights)
        low = weights[finite].min() if finite.any() else 0.0
        scale = max(1.0, float(np.abs(tables.cost).max()))
        if low < -1e-9 * scale:
            raise ValueError(f"reduced arc cost {low} < 0: the potential does not make costs ≥ 0")
        np.maximum(weights, 0.0, out=weights)
    mask = np.isfinite(weights)
    counts = mask.sum(axis=1)
    indptr = np.zeros(n + 1, dtype=np.int64)
    np.cumsum(counts, out=indptr[1:])
    flat = np.flatnonzero(mask)                  # row-major: sorted by tail, then by offset
    data = weights.reshape(-1)[flat]
    del weights, mask
    rel = tables.offsets[:, 1] * cols + tables.offsets[:, 0]
    heads = flat // len(rel) + rel[flat % len(rel)]
    del flat
    if n < 2**31 and len(data) < 2**31:
        heads = heads.astype(np.int32)
        indptr = indptr.astype(np.int32)
    return sp.csr_matrix((data, heads, indptr), shape=(n, n))


def potential_reduction(planner) -> np.ndarray:
    """Per offset ``⟨ℓ, g_k⟩`` for the Planner's linear potential ``ℓ`` (zeros if none)."""
    return planner.tables.ground[0] @ planner.potential


def potential_shift(planner, start, goal) -> float:
    """``⟨ℓ, X_goal − X_start⟩``: added to a reduced distance gives the true cost."""
    jac = planner.field.jacobians[0]
    step = np.array([goal[1] - start[1], goal[0] - start[0]], dtype=float)   # (dcol, drow)
    return float(planner.potential @ (jac @ step))


def isotropic_equivalent(field, tables) -> np.ndarray:
    """Per-cell scalar cost for MCP: mean over stencil directions of the unit's |cost per metre|.

    Impassable cells get ``-1`` (MCP treats negative costs as impassable).
    """
    per_length = np.abs(tables.unit_costs_per_length()[0]).mean(axis=1)   # (U,)
    per_length = np.where(field.passable, per_length, -1.0)
    return per_length[field.unit_index]


def mcp_offsets(tables) -> np.ndarray:
    """The engine's offsets as MCP wants them: ``(drow, dcol)`` along the array axes."""
    return np.ascontiguousarray(tables.offsets[:, ::-1])


def write_r_cost_script(path, x, y, knight=False) -> None:
    """A bash script for ``grass --exec``: ``friction.tif`` in, ``r.cost`` (``-k``: 16
    neighbours, else 8) from ``(x, y)``, the module's start and end times in ``times.txt``,
    its cost raster out as ``cost.tif`` (float64), all in the script's folder."""
    flag = "-k " if knight else ""
    with open(path, "w") as fh:
        fh.write("set -e\nr.in.gdal -o input=friction.tif output=f --quiet --overwrite\n"
                 "g.region raster=f\nt0=$(date +%s.%N)\n"
                 f"r.cost {flag}input=f output=c start_coordinates={x},{y} --quiet --overwrite\n"
                 "t1=$(date +%s.%N)\necho \"$t0 $t1\" > times.txt\n"
                 "r.out.gdal -c input=c output=cost.tif format=GTiff type=Float64 "
                 "--quiet --overwrite\n")
