"""Acceptance tests of the neighbourhood stencils (paper §3, Fig. 1) and of the segment rule's
cell traversal (docs/model.md §2)."""
from __future__ import annotations

import math
from fractions import Fraction

import numpy as np
import pytest

from anisonav.model.stencils import NEIGHBOURHOODS, segment_cells, stencil

RADIUS = {8: 1, 16: 2, 32: 3, 48: 4}


def _primitive_ring(radius):
    return {
        (m, n)
        for m in range(-radius, radius + 1)
        for n in range(-radius, radius + 1)
        if (m, n) != (0, 0) and math.gcd(m, n) == 1
    }


def _as_set(offsets):
    return {tuple(int(x) for x in o) for o in offsets}


class TestStencils:
    def test_sizes(self):
        assert NEIGHBOURHOODS == (4, 8, 16, 32, 48)
        for size in NEIGHBOURHOODS:
            s = stencil(size)
            assert s.shape == (size, 2) and s.dtype == np.int64
            assert len(_as_set(s)) == size  # no duplicates

    def test_default_is_the_papers_32(self):
        assert np.array_equal(stencil(), stencil(32))

    @pytest.mark.parametrize("size", [0, 3, 5, 24, 33, 64, 80])
    def test_other_sizes_are_rejected(self, size):
        with pytest.raises(ValueError, match="neighbourhood"):
            stencil(size)

    def test_von_neumann(self):
        assert _as_set(stencil(4)) == {(1, 0), (0, 1), (-1, 0), (0, -1)}

    @pytest.mark.parametrize("size", [8, 16, 32, 48])
    def test_primitive_vectors_of_a_chebyshev_radius(self, size):
        assert _as_set(stencil(size)) == _primitive_ring(RADIUS[size])

    def test_papers_32_by_ring(self):
        # Paper §3, Fig. 1: 4 axial + 4 diagonal neighbours, 8 at Chebyshev distance 2 (the
        # knight's moves), 16 at distance 3.
        s = stencil(32)
        ring = np.max(np.abs(s), axis=1)
        axial = np.sum((ring == 1) & (np.min(np.abs(s), axis=1) == 0))
        diagonal = np.sum((ring == 1) & (np.min(np.abs(s), axis=1) == 1))
        assert (axial, diagonal, np.sum(ring == 2), np.sum(ring == 3)) == (4, 4, 8, 16)
        # The knight's moves and the ring of 3, explicitly.
        assert _as_set(s[ring == 2]) == {(a * p, b * q) for a, b in ((1, 2), (2, 1)) for p in (1, -1) for q in (1, -1)}
        assert _as_set(s[ring == 3]) == {
            (a * p, b * q) for a, b in ((1, 3), (3, 1), (2, 3), (3, 2)) for p in (1, -1) for q in (1, -1)
        }
        # The paper's own description: |m| + |n| ≤ 5 and no multiple of a shorter vector; with
        # max(|m|, |n|) ≤ 3 (the 7×7 window of Fig. 1) that is the same set.
        paper = {
            (m, n)
            for m in range(-3, 4)
            for n in range(-3, 4)
            if 1 <= abs(m) + abs(n) <= 5 and math.gcd(m, n) == 1
        }
        assert _as_set(s) == paper

    @pytest.mark.parametrize("size", NEIGHBOURHOODS)
    def test_all_primitive(self, size):
        # A non-primitive offset would duplicate (and shortcut) repeated shorter moves.
        for m, n in stencil(size):
            assert math.gcd(int(m), int(n)) == 1

    @pytest.mark.parametrize("size", NEIGHBOURHOODS)
    def test_symmetric(self, size):
        s = _as_set(stencil(size))
        assert {(-m, -n) for m, n in s} == s

    @pytest.mark.parametrize("size", NEIGHBOURHOODS)
    def test_nested(self, size):
        smaller = [k for k in NEIGHBOURHOODS if k < size]
        for k in smaller:
            assert _as_set(stencil(k)) <= _as_set(stencil(size))

    @pytest.mark.parametrize("size", NEIGHBOURHOODS)
    def test_fixed_order(self, size):
        # Nearer rings first, then counter-clockwise from east as seen on a north-up map (row
        # index grows southwards): a fixed order, hence fixed tie-breaking in the search.
        s = stencil(size)
        assert np.array_equal(s, stencil(size))
        ring = np.max(np.abs(s), axis=1)
        angle = np.arctan2(-s[:, 1], s[:, 0]) % (2 * np.pi)
        keys = list(zip(ring.tolist(), angle.tolist()))
        assert keys == sorted(keys) and len(set(keys)) == size
        assert s[0].tolist() == [1, 0]

    def test_fixed_order_literal(self):
        assert stencil(8).tolist() == [[1, 0], [1, -1], [0, -1], [-1, -1], [-1, 0], [-1, 1], [0, 1], [1, 1]]
        assert stencil(16)[8:].tolist() == [
            [2, -1], [1, -2], [-1, -2], [-2, -1], [-2, 1], [-1, 2], [1, 2], [2, 1],
        ]

    def test_returned_array_is_a_copy(self):
        s = stencil(32)
        s[:] = 0
        assert stencil(32)[0].tolist() == [1, 0]


# ============================================================================ segment cells
def _exact_segment_cells(dcol, drow):
    """Independent exact reference: clip the segment to every unit square of its bounding box.

    The segment runs from (0, 0) to (dcol, drow); cell (i, j) is [i−½, i+½] × [j−½, j+½].  The
    parameter interval of the segment inside each square is found by Liang–Barsky clipping in
    exact rational arithmetic; cells with an empty interior interval (corners touched) drop out.
    """
    half = Fraction(1, 2)
    out = []
    for i in range(min(0, dcol) - 1, max(0, dcol) + 2):
        for j in range(min(0, drow) - 1, max(0, drow) + 2):
            t0, t1 = Fraction(0), Fraction(1)
            for p, lo, hi in ((dcol, i - half, i + half), (drow, j - half, j + half)):
                if p == 0:
                    if not (lo <= 0 <= hi):
                        t0, t1 = Fraction(1), Fraction(0)
                    continue
                a, b = Fraction(lo, 1) / p, Fraction(hi, 1) / p
                t0, t1 = max(t0, min(a, b)), min(t1, max(a, b))
            if t1 > t0:
                out.append((t0, i, j, t1 - t0))
    out.sort()
    return [(i, j, frac) for _, i, j, frac in out]


class TestSegmentCells:
    def test_axis_and_diagonal(self):
        assert segment_cells(1, 0) == [(0, 0, 0.5), (1, 0, 0.5)]
        assert segment_cells(0, -1) == [(0, 0, 0.5), (0, -1, 0.5)]
        # corners touched give no cell: (1, 1) crosses only its two end cells
        assert segment_cells(1, 1) == [(0, 0, 0.5), (1, 1, 0.5)]
        assert segment_cells(-1, 1) == [(0, 0, 0.5), (-1, 1, 0.5)]

    def test_knight_move(self):
        cells = segment_cells(2, 1)
        assert [c[:2] for c in cells] == [(0, 0), (1, 0), (1, 1), (2, 1)]
        assert np.allclose([c[2] for c in cells], 0.25, atol=1e-15)

    def test_odd_odd_offset_passes_a_corner_at_its_midpoint(self):
        # (3, 1) goes through the corner (1.5, 0.5): cells (1, 1) and (2, 0) are only touched.
        cells = segment_cells(3, 1)
        assert [c[:2] for c in cells] == [(0, 0), (1, 0), (2, 1), (3, 1)]
        assert np.allclose([c[2] for c in cells], [1 / 6, 1 / 3, 1 / 3, 1 / 6], atol=1e-15)

    @pytest.mark.parametrize("offset", [tuple(o) for o in stencil(48).tolist()])
    def test_against_exact_clipping(self, offset):
        dc, dr = offset
        got = segment_cells(dc, dr)
        want = _exact_segment_cells(dc, dr)
        assert [g[:2] for g in got] == [w[:2] for w in want]
        for (_, _, f), (_, _, exact) in zip(got, want):
            assert abs(f - float(exact)) < 1e-12
        assert sum(w[2] for w in want) == 1

    @pytest.mark.parametrize("offset", [tuple(o) for o in stencil(48).tolist()])
    def test_fractions_and_endpoints(self, offset):
        dc, dr = offset
        cells = segment_cells(dc, dr)
        assert math.isclose(math.fsum(f for *_, f in cells), 1.0, abs_tol=1e-12)
        assert all(f > 0 for *_, f in cells)
        # both endpoints included, in order along the segment, each with half a cell's worth
        assert cells[0][:2] == (0, 0) and cells[-1][:2] == (dc, dr)
        assert math.isclose(cells[0][2], cells[-1][2], abs_tol=1e-12)
        assert math.isclose(cells[0][2], 0.5 / max(abs(dc), abs(dr)), abs_tol=1e-12)
        # consecutive cells share an edge (a corner crossing would be a diagonal step)
        for (i0, j0, _), (i1, j1, _) in zip(cells, cells[1:]):
            assert abs(i1 - i0) + abs(j1 - j0) == 1 or (abs(i1 - i0), abs(j1 - j0)) == (1, 1)
        # no cell listed twice
        assert len({c[:2] for c in cells}) == len(cells)

    @pytest.mark.parametrize("offset", [tuple(o) for o in stencil(48).tolist()])
    def test_reversal_symmetry(self, offset):
        # The cells of −v are the mirror images of those of v, with the same fractions.
        dc, dr = offset
        fwd = segment_cells(dc, dr)
        back = segment_cells(-dc, -dr)
        assert [(-i, -j) for i, j, _ in fwd] == [c[:2] for c in back]
        assert np.allclose([f for *_, f in fwd], [f for *_, f in back], atol=1e-15)

    def test_eight_neighbours_isotropic_is_the_classic_average(self):
        # docs/model.md §2: for 8 neighbours and isotropic costs, segment = (c1 + c2)/2 × length.
        c1, c2 = 3.0, 7.0
        for dc, dr in stencil(8).tolist():
            cells = segment_cells(dc, dr)
            cost = sum(f * (c1 if (i, j) == (0, 0) else c2) for i, j, f in cells) * math.hypot(dc, dr)
            assert math.isclose(cost, (c1 + c2) / 2 * math.hypot(dc, dr), rel_tol=1e-15)
