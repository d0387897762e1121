"""The C++ engine's segment rule, refinement, accounting, traversal and envelope hull against the
corpus the numba kernels recorded (tests/corpus/record_refine.py): floats to 1e-12 relative,
integers (cells, edge codes, gaps, hull vertices) and vertex counts exactly."""
from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import numpy as np
import pytest

CORPUS = Path(__file__).parent / "corpus"
RTOL = 1e-12


def _recorder():
    spec = importlib.util.spec_from_file_location("record_refine", CORPUS / "record_refine.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


recorder = _recorder()
corpus = np.load(CORPUS / "refine.npz")
description = json.loads(str(corpus["description"]))


def close(got, want, what):
    np.testing.assert_allclose(np.asarray(got, float), want, rtol=RTOL, atol=0.0, err_msg=what)


def entries(name):
    prefix = f"{name}__"
    return {k[len(prefix):]: corpus[k] for k in corpus.files if k.startswith(prefix)}


@pytest.fixture(scope="module", params=description["cases"], ids=lambda c: c["name"])
def case(request):
    field, planner, _ = recorder.build(request.param)
    model, scratch = recorder.model_of(field, planner)
    return request.param, field, model, scratch, entries(request.param["name"])


def test_segments_and_pieces(case):
    _, _, model, scratch, want = case
    got = recorder.segment_entries(model, scratch, want["ends"], want["cells"])
    cost, ground, piece, cell = (got[k] for k in ("segment_cost", "ground", "piece", "cell"))
    close(cost, want["segment_cost"], "segment_cost")
    close(ground, want["ground"], "ground_vector")
    close(piece, want["piece"], "piece_cost")
    close(cell, want["cell"], "cell_cost")


def test_refined_polylines_and_accounting(case):
    from anisonav.search.refine.any_angle import account_polyline, polyline_cost, refine_polyline

    _, field, model, scratch, want = case
    queries = sorted({k.split("_")[0] for k in want if k.startswith("q") and k.endswith("_in")})
    for q in queries:
        px, py = want[f"{q}_in"]
        rx, ry = refine_polyline(model, scratch, px, py)
        assert len(rx) == want[f"{q}_refined"].shape[1], q
        close(np.stack([rx, ry]), want[f"{q}_refined"], f"{q} refined")
        close([polyline_cost(model, scratch, px, py), polyline_cost(model, scratch, rx, ry)],
              want[f"{q}_cost"], f"{q} cost")
        for which, (x, y) in (("graph", (px, py)), ("refined", want[f"{q}_refined"])):
            lengths, costs, segment, saved, gap, leg1, leg2, _ = account_polyline(
                model, scratch, np.ascontiguousarray(x), np.ascontiguousarray(y),
                len(field.names))
            close(np.stack([lengths, costs]), want[f"{q}_account_{which}_units"], which)
            close(np.stack([segment, saved, leg1, leg2]), want[f"{q}_account_{which}_segments"],
                  which)
            np.testing.assert_array_equal(gap, want[f"{q}_account_{which}_gap"])


# Per-cell fields are never relaxed: the corpus holds relaxed costs of the per-unit maps only.
RELAXED = [c for c in description["cases"] if f"{c['name']}__relaxed_ground" in corpus.files]


@pytest.mark.parametrize("spec", RELAXED, ids=lambda c: c["name"])
def test_relaxed_unit_costs(spec):
    from anisonav.model.envelope import gap_table
    from anisonav.search.refine.segments import model_arrays, relaxed_unit_costs

    field, _, _ = recorder.build(spec)
    want = entries(spec["name"])
    gap_ptr, gaps, _ = gap_table(field)
    got = relaxed_unit_costs(model_arrays(field, True, False, gap_ptr, gaps),
                             want["relaxed_ground"])
    close(got, want["relaxed_cost"], "relaxed_unit_costs")


def test_segment_pieces_and_tabulated_arcs():
    from anisonav.model.stencils import segment_cells, stencil
    from anisonav.model.traversal import segment_pieces

    want = entries("traversal")
    got_counts, got = [], []
    for x0, y0, x1, y1 in want["pieces_ends"]:
        size = int(abs(x1 - x0) + abs(y1 - y0)) + 3
        cols, rows = np.empty(size, np.int64), np.empty(size, np.int64)
        fracs, edges = np.empty(size), np.empty(size, np.int64)
        n = segment_pieces(x0, y0, x1, y1, cols, rows, fracs, edges)
        got_counts.append(n)
        got.append(np.column_stack([cols[:n], rows[:n], fracs[:n], edges[:n]]))
    np.testing.assert_array_equal(got_counts, want["pieces_count"])
    got = np.concatenate(got)
    np.testing.assert_array_equal(got[:, [0, 1, 3]], want["pieces"][:, [0, 1, 3]])
    close(got[:, 2], want["pieces"][:, 2], "fractions")
    tabulated = [np.array(segment_cells(int(dc), int(dr)), float).reshape(-1, 3)
                 for dc, dr in stencil(48)]
    np.testing.assert_array_equal([len(t) for t in tabulated], want["cells_count"])
    close(np.concatenate(tabulated), want["cells"], "segment_cells")


def test_envelope_gaps_and_hull():
    from anisonav.model.envelope import hull_vertices, strong_gaps

    want = entries("envelope")
    rows = []
    for c, r in description["strong"]:
        strong_gaps.cache_clear()
        gaps = strong_gaps(c, r)
        if gaps is None:
            rows.append([c, r] + [np.nan] * 5)
        for g in gaps or ():
            rows.append([c, r, g.first, g.second, g.costs[0], g.costs[1], g.saving])
        if gaps == ():
            rows.append([c, r] + [-1.0] * 5)
    close(rows, want["gaps"], "strong_gaps")
    start = 0
    for n, count in zip((3, 10, 200, 2000), want["hull_count"]):
        points = want["hull_points"][start:start + n]
        start += n
        hull = hull_vertices(points[:, 0], points[:, 1])
        assert len(hull) == count
    np.testing.assert_array_equal(
        np.concatenate([hull_vertices(*want["hull_points"][a:a + n].T) for a, n in
                        zip(np.cumsum([0, 3, 10, 200]), (3, 10, 200, 2000))]), want["hull"])


def test_wrong_dtype_is_a_type_error():
    from anisonav import _engine

    cols = np.empty(8, np.int32)
    with pytest.raises(TypeError, match="cols"):
        _engine.model_segment_pieces(0.0, 0.0, 2.0, 1.0, cols, np.empty(8, np.int64),
                                     np.empty(8), np.empty(8, np.int64))
    with pytest.raises(ValueError, match="entries"):
        _engine.model_segment_pieces(0.0, 0.0, 20.0, 1.0, np.empty(8, np.int64),
                                     np.empty(8, np.int64), np.empty(8), np.empty(8, np.int64))
