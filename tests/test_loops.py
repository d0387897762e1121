"""Acceptance tests of the negative-loop analysis (docs/model.md §3, issue 2 item 5),
checked against brute-force linear programming with scipy."""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import linprog

from anisonav.model.loops import (
    STRONG_RATIO_LIMIT,
    max_margin_potential,
    stencil_loop_margin,
    unit_admits_negative_loop,
)
from anisonav.model.stencils import stencil
from anisonav.model.tensors import ISOTROPIC, STRONG, WEAK, cost_per_length, skew_norm, tensor

THRESHOLD = 5.0 - 4.0 * math.sqrt(2.0)  # −(4√2 − 5) ≈ −0.657
N_DIRECTIONS = 3600
THETA = np.arange(N_DIRECTIONS) * (2 * np.pi / N_DIRECTIONS)
CIRCLE = np.column_stack([np.cos(THETA), np.sin(THETA)])


def _lp_margin(directions, costs):
    """max m s.t. ⟨ℓ, u_j⟩ + m ≤ F(u_j): scipy's HiGHS, variables (ℓ1, ℓ2, m)."""
    d = np.asarray(directions, dtype=float)
    res = linprog(
        c=[0.0, 0.0, -1.0],
        A_ub=np.column_stack([d, np.ones(len(d))]),
        b_ub=np.asarray(costs, dtype=float),
        bounds=[(None, None)] * 3,
        method="highs",
        options={"primal_feasibility_tolerance": 1e-10, "dual_feasibility_tolerance": 1e-10},
    )
    assert res.status == 0, res.message
    return res.x[:2], -res.fun


def _continuum_margin(eigenvalues, azimuth):
    # F by the literal covering projection (formula 2–3), on 3600 directions of the circle.
    a = tensor(STRONG, eigenvalues, azimuth)
    return _lp_margin(CIRCLE, skew_norm(a, CIRCLE))[1]


def _ground_directions(size):
    o = stencil(size).astype(float)
    g = np.column_stack([o[:, 0], -o[:, 1]])  # north-up, unit pixels
    return g / np.linalg.norm(g, axis=1, keepdims=True)


def test_threshold_constant():
    assert math.isclose(STRONG_RATIO_LIMIT, THRESHOLD, abs_tol=1e-15)
    assert math.isclose(THRESHOLD, -0.6568542494923802, abs_tol=1e-15)


RATIOS = [r for r in np.round(np.arange(-0.80, -0.50 + 1e-9, 0.004), 6) if abs(r - THRESHOLD) > 0.002]
RATIOS += [THRESHOLD - 0.0021, THRESHOLD + 0.0021, -0.9, -0.99, -0.3, -0.1, -1e-3]


@pytest.mark.parametrize("ratio", RATIOS)
def test_strong_verdict_against_brute_force_lp(ratio):
    # Vary the scale, the azimuth and which of the two eigenvalues is the positive one: the
    # verdict depends only on λ_min/λ_max.
    k = RATIOS.index(ratio)
    scale = [1.0, 0.3, 7.0, 50.0][k % 4]
    azimuth = (37.0 * k) % 360.0
    eigenvalues = (scale, scale * ratio) if k % 2 == 0 else (scale * ratio, scale)
    margin = _continuum_margin(eigenvalues, azimuth)
    verdict = unit_admits_negative_loop(STRONG, eigenvalues)
    assert (margin < 0) == (verdict is not None), (ratio, margin, verdict)
    assert (margin < 0) == (ratio < THRESHOLD)
    if verdict is not None:
        assert "λ_min/λ_max" in verdict and "0.657" in verdict


def test_lp_threshold_by_bisection():
    # The brute-force LP puts the sign change at −(4√2 − 5), to the resolution of 3600 directions.
    lo, hi = -0.8, -0.5
    assert _continuum_margin((1.0, lo), 20.0) < 0 < _continuum_margin((1.0, hi), 20.0)
    for _ in range(20):
        mid = 0.5 * (lo + hi)
        if _continuum_margin((1.0, mid), 20.0) < 0:
            lo = mid
        else:
            hi = mid
    assert abs(0.5 * (lo + hi) - THRESHOLD) < 1e-4


@pytest.mark.parametrize("eigenvalues", [(1.0, 0.0), (0.0, 4.0), (3.0, 2.0), (0.0, 0.0), (5.0, -3.0), (50.0, -1.0)])
def test_strong_without_loops(eigenvalues):
    assert unit_admits_negative_loop(STRONG, eigenvalues) is None
    assert _continuum_margin(eigenvalues, 45.0) >= -1e-9


@pytest.mark.parametrize("eigenvalues", [(1.0, -1.0), (2.0, -3.0), (0.0, -1.0), (-1.0, -2.0), (-1.0, 0.5), (-4.0, 4.0)])
def test_trace_not_positive_is_rejected(eigenvalues):
    reason = unit_admits_negative_loop(STRONG, eigenvalues)
    assert reason is not None and "trace" in reason
    # there and back: F(along) + F(opposite) ≤ 0
    a = tensor(STRONG, eigenvalues, 0.0)
    there_and_back = float(skew_norm(a, (0.0, 1.0)) + skew_norm(a, (0.0, -1.0)))
    assert there_and_back <= 1e-12
    if sum(eigenvalues) < 0:
        assert there_and_back < 0
    assert _continuum_margin(eigenvalues, 0.0) < 0


@pytest.mark.parametrize(
    "anisotropy, eigenvalues",
    [(WEAK, (1.0, -1.0)), (WEAK, (-2.0, 3.0)), (WEAK, (-1.0, -1.0)), (ISOTROPIC, (-2.0,)), (ISOTROPIC, -0.5)],
)
def test_weak_or_isotropic_with_a_negative_eigenvalue_is_rejected(anisotropy, eigenvalues):
    reason = unit_admits_negative_loop(anisotropy, eigenvalues)
    assert reason is not None and "negative eigenvalue" in reason


@pytest.mark.parametrize(
    "anisotropy, eigenvalues", [(WEAK, (1.0, 2.0)), (WEAK, (0.0, 2.0)), (ISOTROPIC, (3.0,)), (ISOTROPIC, 0.0)]
)
def test_weak_or_isotropic_norms_are_accepted(anisotropy, eigenvalues):
    assert unit_admits_negative_loop(anisotropy, eigenvalues) is None


def test_docstring_messages():
    assert unit_admits_negative_loop(STRONG, (1, -0.9)) == (
        "λ_min/λ_max = -0.9 < -(4√2-5) ≈ -0.657: a loop mixing along and opposite moves gains"
    )


# ============================================================================ the potential LP
def _random_instance(rng):
    """Random directions not all in one half-plane (largest angular gap < π), random costs."""
    while True:
        k = int(rng.integers(3, 49))
        theta = np.sort(rng.uniform(0, 2 * np.pi, k))
        gaps = np.diff(np.concatenate([theta, [theta[0] + 2 * np.pi]]))
        if gaps.max() < np.pi - 1e-3:
            break
    d = np.column_stack([np.cos(theta), np.sin(theta)])
    costs = rng.normal(scale=3.0, size=k) + rng.uniform(-1, 2)
    return d, costs


@pytest.mark.parametrize("seed", range(40))
def test_max_margin_potential_against_linprog(seed):
    rng = np.random.default_rng(seed)
    d, costs = _random_instance(rng)
    ell, margin = max_margin_potential(d, costs)
    _, lp_margin = _lp_margin(d, costs)
    assert abs(margin - lp_margin) < 1e-9
    # ℓ attains the margin it reports
    assert np.min(costs - d @ ell) >= margin - 1e-12
    assert abs(np.min(costs - d @ ell) - margin) < 1e-12


@pytest.mark.parametrize("size", [4, 8, 16, 32, 48])
def test_max_margin_potential_on_stencils_against_linprog(size):
    # Cheapest cost per length over several units on the stencil directions (what the planner
    # feeds it), including strong units with gains.
    d = _ground_directions(size)
    rng = np.random.default_rng(size)
    for _ in range(10):
        units = [
            (STRONG, tensor(STRONG, (rng.uniform(1, 10), rng.uniform(-0.6, 1.0)), rng.uniform(0, 360))),
            (WEAK, tensor(WEAK, (rng.uniform(0.5, 5), rng.uniform(0.5, 5)), rng.uniform(0, 360))),
        ]
        least = np.min([cost_per_length(kind, a, d) for kind, a in units], axis=0)
        ell, margin = max_margin_potential(d, least)
        assert abs(margin - _lp_margin(d, least)[1]) < 1e-9
        assert np.min(least - d @ ell) >= margin - 1e-12


def test_max_margin_potential_docstring():
    d = np.array([[1, 0], [0, 1], [-1, 0], [0, -1]], float)
    ell, m = max_margin_potential(d, np.array([1.0, 2.0, 3.0, 2.0]))
    assert np.allclose(ell, [-1.0, 0.0], atol=1e-12) and math.isclose(m, 2.0, abs_tol=1e-12)


# ============================================================================ on a stencil
@pytest.mark.parametrize("size", [16, 32, 48])
@pytest.mark.parametrize("azimuth", [0.0, 10.0, 22.5, 45.0, 60.0, 137.0, 270.0])
def test_stencil_loop_margin_negative_for_1_minus_0_7(size, azimuth):
    a = tensor(STRONG, (1.0, -0.7), azimuth)
    d = _ground_directions(size)
    margin = stencil_loop_margin(STRONG, a, d)
    assert margin < 0
    # the stencil's moves are a subset of the continuum's: its margin can only be larger
    assert margin >= _continuum_margin((1.0, -0.7), azimuth) - 1e-6
    assert unit_admits_negative_loop(STRONG, (1.0, -0.7)) is not None


@pytest.mark.parametrize("size", [4, 8, 16, 32, 48])
@pytest.mark.parametrize("azimuth", [0.0, 10.0, 22.5, 45.0, 60.0, 137.0, 270.0])
def test_stencil_loop_margin_positive_for_the_road(size, azimuth):
    a = tensor(STRONG, (5.0, -3.0), azimuth)
    d = _ground_directions(size)
    assert stencil_loop_margin(STRONG, a, d) > 0
    assert unit_admits_negative_loop(STRONG, (5.0, -3.0)) is None


def test_stencil_loop_margin_is_the_lp_margin():
    a = tensor(STRONG, (1.0, -0.7), 45.0)
    d = _ground_directions(32)
    assert abs(stencil_loop_margin(STRONG, a, d) - _lp_margin(d, skew_norm(a, d))[1]) < 1e-9


def test_negative_margin_exhibits_a_gaining_loop():
    # LP duality, made concrete: a negative margin means a non-negative combination of the
    # stencil's moves that closes (sums to zero) at a negative total cost.
    a = tensor(STRONG, (1.0, -0.7), 0.0)
    o = stencil(32).astype(float)
    g = np.column_stack([o[:, 0], -o[:, 1]])
    arc_cost = skew_norm(a, g)  # cost of each integer move
    # min Σ x_j w_j  s.t.  Σ x_j g_j = 0, Σ x_j |g_j| = 1, x ≥ 0
    res = linprog(
        c=arc_cost,
        A_eq=np.vstack([g.T, np.linalg.norm(g, axis=1)]),
        b_eq=[0.0, 0.0, 1.0],
        bounds=[(0, None)] * len(g),
        method="highs",
    )
    assert res.status == 0 and res.fun < 0
    assert np.allclose(res.x @ g, 0.0, atol=1e-9)
