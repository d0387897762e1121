"""The convex relaxation F** (issue 10): against a brute-force envelope over fine angles, the
potential LP's verdict, and the units that keep F."""
from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from anisonav.field import compile_field
from anisonav.model.envelope import (
    envelope_cost,
    leg_lengths,
    strong_cost,
    strong_gaps,
    unit_gaps,
)
from anisonav.model.legend import parse_legend
from anisonav.model.loops import STRONG_RATIO_LIMIT, unit_admits_negative_loop
from anisonav.model.tensors import cost_per_length, tensor
from anisonav.search.costs.arcs import build_arc_tables

FINE = 1440  # brute-force grid: 0.25°


def brute_envelope(cost_of_angle, targets, samples=FINE):
    """min over pairs of grid directions bracketing θ (less than π apart) of a·F1 + b·F2."""
    grid = np.arange(samples) * (2 * np.pi / samples)
    f = cost_of_angle(grid)
    out = []
    for theta in targets:
        best = float(cost_of_angle(np.array([theta]))[0])
        rel = (grid - theta) % (2 * np.pi)
        before = rel > np.pi          # directions clockwise of θ (within π)
        after = (rel > 0) & (rel < np.pi)
        t1, f1 = grid[before], f[before]
        t2, f2 = grid[after], f[after]
        a, b = leg_lengths(t1[:, None], t2[None, :], theta)
        ok = (t2[None, :] - t1[:, None]) % (2 * np.pi) < np.pi
        value = np.where(ok & (a >= 0) & (b >= 0), a * f1[:, None] + b * f2[None, :], np.inf)
        out.append(min(best, float(value.min())))
    return np.array(out)


CASES = [(5.0, -1.0), (5.0, -3.0), (50.0, -1.0), (1.0, -0.5), (9.0, 1.0), (4.0, 0.0)]


@pytest.mark.parametrize("lam", CASES)
def test_envelope_matches_brute_force(lam):
    c, r = 0.5 * (lam[0] + lam[1]), 0.5 * (lam[0] - lam[1])
    gaps = strong_gaps(c, r)
    targets = np.linspace(0, 2 * np.pi, 37)[:-1] + 0.0123
    ours = envelope_cost("strong", tensor("strong", lam, 90.0), np.stack(
        [np.cos(targets), np.sin(targets)], axis=-1), gaps)
    brute = brute_envelope(lambda t: strong_cost(c, r, t), targets)
    plain = strong_cost(c, r, targets)
    assert np.all(ours <= plain + 1e-12)
    # our legs are optimal to 2^-18 of the circle; the brute force's to its coarser grid
    assert np.all(ours <= brute + 1e-9)
    assert np.all(brute - ours <= 5e-4 * max(1.0, np.abs(plain).max()))
    if lam[1] >= 0:
        assert gaps == ()  # both eigenvalues ≥ 0: the skew-norm is convex


def test_largest_saving_of_the_issue():
    """Eigenvalues (5, −1): a zig-zag saves up to 0.55 per metre (the issue's figure)."""
    gaps = strong_gaps(2.0, 3.0)
    targets = np.linspace(0, 2 * np.pi, 3601)
    saving = strong_cost(2.0, 3.0, targets) - envelope_cost(
        "strong", tensor("strong", (5, -1), 90.0), np.stack([np.cos(targets), np.sin(targets)], -1),
        gaps)
    assert 0.54 < saving.max() < 0.56
    worst = targets[[np.argmax(saving)]]
    brute = brute_envelope(lambda t: strong_cost(2.0, 3.0, t), worst)
    assert strong_cost(2.0, 3.0, worst)[0] - brute[0] == pytest.approx(saving.max(), abs=1e-3)


def test_rotation_commutes():
    """F** of a rotated unit is the rotated F**."""
    lam = (5.0, -3.0)
    theta = np.linspace(0, 2 * np.pi, 181)
    u = np.stack([np.cos(theta), np.sin(theta)], -1)
    base = envelope_cost("strong", tensor("strong", lam, 90.0), u)  # along = east
    for azimuth in (0.0, 37.0, 200.0):
        turn = np.radians(90.0 - azimuth)
        v = np.stack([np.cos(theta + turn), np.sin(theta + turn)], -1)
        np.testing.assert_allclose(envelope_cost("strong", tensor("strong", lam, azimuth), v),
                                   base, atol=1e-9)


@settings(max_examples=25, deadline=None)
@given(st.floats(0.2, 20), st.floats(-1.0, 1.0), st.floats(-3, 3), st.floats(-3, 3))
def test_linear_potential_bounds_f_iff_it_bounds_the_envelope(hi, ratio, l1, l2):
    lam = (hi, hi * ratio)
    a = tensor("strong", lam, 30.0)
    theta = np.linspace(0, 2 * np.pi, 4001)
    u = np.stack([np.cos(theta), np.sin(theta)], -1)
    gaps = unit_gaps("strong", a)
    if gaps is None:
        assert unit_admits_negative_loop("strong", lam) is not None
        return
    f = cost_per_length("strong", a, u)
    env = envelope_cost("strong", a, u, gaps)
    ell = np.array([l1, l2])
    margin_f, margin_env = (f - u @ ell).min(), (env - u @ ell).min()
    # sampled: both verdicts agree but for rounding at the sampling step
    assert (margin_f >= 1e-6) <= (margin_env >= -1e-6)
    assert (margin_env >= 1e-6) <= (margin_f >= 1e-6)


@settings(max_examples=30, deadline=None)
@given(st.floats(0.1, 50), st.floats(-1.2, 1.0))
def test_no_envelope_exactly_when_the_unit_loops(hi, ratio):
    """A unit without a finite envelope is one that admits gaining loops on its own."""
    if abs(ratio - STRONG_RATIO_LIMIT) < 1e-3 or abs(ratio + 1.0) < 1e-3:
        return  # at the limit the margin is 0 up to rounding
    lam = (hi, hi * ratio)
    loops = unit_admits_negative_loop("strong", lam) is not None
    assert (unit_gaps("strong", tensor("strong", lam, 0.0)) is None) == loops


def test_relaxed_arc_tables_are_the_envelope():
    legend = parse_legend("""
units:
  - {value: 1, name: road, anisotropy: strong, eigenvalues: [5, -3], azimuth: 45}
  - {value: 2, name: field, anisotropy: weak, eigenvalues: [1, 9], azimuth: 20}
""")
    field = compile_field(np.array([[1, 2]]), legend)
    plain = build_arc_tables(field, 32)
    relaxed = build_arc_tables(field, 32, relax=True)
    d = relaxed.directions[0]
    length = np.linalg.norm(relaxed.ground[0], axis=-1)
    np.testing.assert_allclose(relaxed.cost[0, 0], length * envelope_cost(
        "strong", field.matrices[0], d), rtol=1e-12)
    assert (relaxed.cost[0, 0] < plain.cost[0, 0] - 1e-6).any()
    np.testing.assert_allclose(relaxed.cost[0, 1], plain.cost[0, 1], rtol=1e-12)  # weak: convex
    assert relaxed.unrelaxed == ()


def _gap_key(gaps):
    return None if gaps is None else sorted(
        (g.first % (2 * np.pi), g.second - g.first, g.costs, g.saving) for g in gaps)


@settings(max_examples=30, deadline=None)
@given(st.floats(0.1, 60.0), st.floats(-1.2, 1.0), st.booleans())
def test_gaps_match_brute_force_over_random_units(along, share, near_zero):
    """Over random eigenvalue pairs (near-zero opposite ones included): no envelope exactly
    where the unit loops, and otherwise the envelope of the gaps equals the brute force's."""
    opposite = along * (share * 0.05 if near_zero else share)
    if abs(opposite / along - STRONG_RATIO_LIMIT) < 1e-3 or abs(opposite / along + 1.0) < 1e-3:
        return  # at the limit the margin is 0 up to rounding
    c, r = 0.5 * (along + opposite), 0.5 * (along - opposite)
    gaps = strong_gaps(c, r)
    assert (gaps is None) == (unit_admits_negative_loop("strong", (along, opposite)) is not None)
    if gaps is None:
        return
    targets = np.linspace(0, 2 * np.pi, 9)[:-1] + 0.0377
    ours = envelope_cost("strong", tensor("strong", (along, opposite), 90.0), np.stack(
        [np.cos(targets), np.sin(targets)], axis=-1), gaps)
    brute = brute_envelope(lambda t: strong_cost(c, r, t), targets)
    scale = max(1.0, np.abs(strong_cost(c, r, targets)).max())
    assert np.all(ours <= brute + 1e-9 * scale)  # no zig-zag of the brute force is cheaper
    # and ours is driven: F itself, or legs of non-negative lengths at F's own contact values
    # (so never below the true envelope, which the brute force's grid cannot resolve at cusps)
    realised = strong_cost(c, r, targets)
    for gap in gaps:
        assert gap.costs == pytest.approx(tuple(strong_cost(c, r, np.array([gap.first, gap.second]))),
                                          rel=1e-12, abs=1e-14)
        rel = (targets - gap.first) % (2 * np.pi)
        inside = (rel > 0) & (rel < gap.second - gap.first)
        a, b = leg_lengths(gap.first, gap.second, gap.first + rel)
        assert np.all(a[inside] >= 0) and np.all(b[inside] >= 0)
        realised = np.where(inside, np.minimum(realised, a * gap.costs[0] + b * gap.costs[1]),
                            realised)
    np.testing.assert_allclose(ours, realised, rtol=1e-12, atol=1e-14)
