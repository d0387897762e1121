"""Acceptance tests of the tensor model (issue 2, "Tests"): the paper's worked numbers, the
quadrants of the covering projection, hypothesis properties, and ground geometry.

Frames (docs/model.md §1): vectors are ``(east, north)``; paper angles are counter-clockwise from east;
legend azimuths are degrees clockwise from north.
"""
from __future__ import annotations

import math
from fractions import Fraction

import affine
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from rasterio.crs import CRS

from anisonav.io.ground import is_uniform, metres_per_degree, row_jacobians
from anisonav.model.tensors import (
    ISOTROPIC,
    STRONG,
    WEAK,
    azimuth_to_angle,
    cost_per_length,
    displacement_cost,
    eigenvalue_from_cost,
    half_angle_vector,
    quadratic_form,
    rotation,
    signed_sqrt,
    skew_form,
    skew_norm,
    strong_coefficients,
    tensor,
    weak_norm,
)

SQRT2 = math.sqrt(2.0)
SQRT5 = math.sqrt(5.0)
EXACT = 1e-12

PROPERTY = settings(max_examples=200, deadline=None)

# ----------------------------------------------------------------------------- strategies
finite = dict(allow_nan=False, allow_infinity=False)
azimuths = st.floats(0.0, 360.0, **finite)
positive = st.floats(0.05, 100.0, **finite)
signed = st.floats(-100.0, 100.0, **finite)
components = st.floats(-50.0, 50.0, **finite)
vectors = st.tuples(components, components).filter(lambda v: math.hypot(*v) > 1e-3)
scales = st.floats(1e-3, 1e3, **finite)


def _close(a, b, scale=1.0, tol=1e-9):
    return abs(a - b) <= tol * max(1.0, abs(scale))


def _signed_square(x):
    """Invert the skew-norm's root: compare ``f`` rather than ``sign(f)·sqrt|f|`` near f = 0."""
    return np.sign(x) * np.square(x)


# ============================================================================ paper's numbers
class TestPaperWorkedNumbers:
    def test_furrow_matrix_to_printed_precision(self):
        # Paper §4.1: furrows about 18° from N-S; E = [[0.95, -0.3], [0.3, 0.95]]; resistance 10
        # across the furrows, 5 along.  The rows of E are A's eigenvectors: (0.95, -0.3) for 10
        # (across), (0.3, 0.95) for 5 (along), i.e. the furrows run at azimuth atan2(0.3, 0.95)
        # ≈ 17.5° clockwise from north.
        azimuth = math.degrees(math.atan2(0.3, 0.95))
        a = tensor(WEAK, (5.0, 10.0), azimuth)
        printed = np.array([[9.5, -1.4], [-1.4, 5.4]])
        # Tolerance: one unit in the last printed digit (0.1).  The paper's E is not orthonormal
        # (0.95² + 0.3² = 0.9925, a rotation shrunk by 0.4%, its entries rounded to 2 digits), so
        # the exact rotation by 17.5° gives [[9.545, -1.4375], [-1.4375, 5.4545]]: 5.4545 prints as
        # 5.5, not 5.4.  Half a unit (0.05) is therefore unattainable with an exact rotation, but
        # every entry is within one unit of the printed value.
        assert np.all(np.abs(a - printed) < 0.1)
        assert np.allclose(a, a.T, rtol=0, atol=1e-15)
        # Eigen-structure: along (0.3, 0.95)/|.| costs 5, across (0.95, -0.3)/|.| costs 10.
        along = np.array([0.3, 0.95]) / math.hypot(0.3, 0.95)
        across = np.array([0.95, -0.3]) / math.hypot(0.3, 0.95)
        assert np.allclose(a @ along, 5.0 * along, atol=EXACT)
        assert np.allclose(a @ across, 10.0 * across, atol=EXACT)
        assert math.isclose(weak_norm(a, along), SQRT5, abs_tol=EXACT)
        assert math.isclose(weak_norm(a, across), math.sqrt(10.0), abs_tol=EXACT)

    def test_furrow_literal_product_rounds_to_the_printed_values(self):
        # The paper's literal product Eᵀ·D·E, computed exactly, rounds to the printed matrix
        # (each entry within half a unit of the last printed digit).
        e = [[Fraction("0.95"), Fraction("-0.3")], [Fraction("0.3"), Fraction("0.95")]]
        d = [[Fraction(10), Fraction(0)], [Fraction(0), Fraction(5)]]
        et = [[e[j][i] for j in range(2)] for i in range(2)]

        def mul(x, y):
            return [[sum(x[i][k] * y[k][j] for k in range(2)) for j in range(2)] for i in range(2)]

        product = mul(mul(et, d), e)
        assert product == [
            [Fraction("9.475"), Fraction("-1.425")],
            [Fraction("-1.425"), Fraction("5.4125")],
        ]
        printed = [[Fraction("9.5"), Fraction("-1.4")], [Fraction("-1.4"), Fraction("5.4")]]
        for i in range(2):
            for j in range(2):
                assert abs(product[i][j] - printed[i][j]) < Fraction("0.05")

    def test_road_matrix(self):
        # Paper §4.2, Fig. 3: eigenvalues 5 uphill, -3 downhill, the road climbing towards NE.
        a = tensor(STRONG, (5.0, -3.0), 45.0)
        expected = np.array([[2 * SQRT2 + 1, 2 * SQRT2], [2 * SQRT2, 1 - 2 * SQRT2]])
        assert np.allclose(a, expected, atol=EXACT, rtol=0)
        # and the paper's own factorisation, E = rotation by π/8 (half of 45°)
        c8 = math.sqrt(SQRT2 + 2) / 2
        s8 = math.sqrt(2 - SQRT2) / 2
        e = np.array([[c8, s8], [-s8, c8]])
        assert np.allclose(e.T @ np.diag([5.0, -3.0]) @ e, expected, atol=EXACT, rtol=0)
        # Uphill along the road costs sqrt 5, downhill gains sqrt 3.
        ne = np.array([1.0, 1.0]) / SQRT2
        assert math.isclose(float(cost_per_length(STRONG, a, ne)), SQRT5, abs_tol=EXACT)
        assert math.isclose(float(cost_per_length(STRONG, a, -ne)), -math.sqrt(3.0), abs_tol=EXACT)

    @pytest.mark.parametrize(
        "eigenvalues, expected",
        [((50.0, 3.0), [[53 / 2, 47 / 2], [47 / 2, 53 / 2]]), ((50.0, -1.0), [[49 / 2, 51 / 2], [51 / 2, 49 / 2]])],
        ids=["fig3-meadow", "fig4-meadow"],
    )
    def test_meadow_matrices(self, eigenvalues, expected):
        # Uphill is north (azimuth 0): the half angle of 90° is 45°.
        a = tensor(STRONG, eigenvalues, 0.0)
        assert np.allclose(a, expected, atol=EXACT, rtol=0)
        h = SQRT2 / 2
        e = np.array([[h, -h], [h, h]])
        assert np.allclose(e @ np.diag(eigenvalues) @ e.T, expected, atol=EXACT, rtol=0)
        north, south = np.array([0.0, 1.0]), np.array([0.0, -1.0])
        lo = eigenvalues[1]
        assert math.isclose(float(cost_per_length(STRONG, a, north)), math.sqrt(50.0), abs_tol=EXACT)
        assert math.isclose(
            float(cost_per_length(STRONG, a, south)), math.copysign(math.sqrt(abs(lo)), lo), abs_tol=EXACT
        )

    @given(st.lists(st.floats(-10, 10, **finite), min_size=3, max_size=3))
    @PROPERTY
    def test_formula_4_strong_vector_1_2(self, g):
        # Paper (4): f(1, 2) = (5+√5)/2 g11 + 2√5 g12 + (5−√5)/2 g22, for any symmetric (g_ij).
        g11, g12, g22 = g
        a = np.array([[g11, g12], [g12, g22]])
        expected = (5 + SQRT5) / 2 * g11 + 2 * SQRT5 * g12 + (5 - SQRT5) / 2 * g22
        assert math.isclose(float(skew_form(a, (1.0, 2.0))), expected, abs_tol=EXACT * 100)
        # the intermediate half-angle vector of (4)
        hv = half_angle_vector((1.0, 2.0))
        exact_hv = SQRT5 * np.array(
            [math.sqrt((SQRT5 + 1) / (2 * SQRT5)), math.sqrt((SQRT5 - 1) / (2 * SQRT5))]
        )
        assert np.allclose(hv, exact_hv, atol=EXACT, rtol=0)
        # and the skew-norm is its signed root (formula 3)
        sn = float(skew_norm(a, (1.0, 2.0)))
        assert math.isclose(sn, math.copysign(math.sqrt(abs(expected)), expected), abs_tol=1e-6)
        assert math.isclose(_signed_square(sn), expected, abs_tol=EXACT * 100)

    def test_formula_4_random_instances(self):
        rng = np.random.default_rng(4)
        for g11, g12, g22 in rng.normal(scale=5.0, size=(100, 3)):
            a = np.array([[g11, g12], [g12, g22]])
            expected = (5 + SQRT5) / 2 * g11 + 2 * SQRT5 * g12 + (5 - SQRT5) / 2 * g22
            assert abs(float(skew_form(a, (1.0, 2.0))) - expected) < EXACT * 10

    def test_weak_norm_of_1_2_section_3_1(self):
        # Paper §3.1: ‖(1, 2)‖ = sqrt(g11 + 2 g12 + 2 g21 + 4 g22), g21 = g12.
        rng = np.random.default_rng(31)
        for _ in range(100):
            m = rng.normal(size=(2, 2))
            a = m @ m.T + 0.1 * np.eye(2)  # positive definite
            g11, g12, g22 = a[0, 0], a[0, 1], a[1, 1]
            expected = math.sqrt(g11 + 4 * g12 + 4 * g22)
            assert abs(float(weak_norm(a, (1.0, 2.0))) - expected) < EXACT
            assert abs(float(displacement_cost(WEAK, a, (1.0, 2.0))) - expected) < EXACT


# ============================================================================ conventions
class TestConventions:
    @pytest.mark.parametrize("azimuth, angle", [(0, 90), (90, 0), (180, 270), (270, 180), (45, 45), (360, 90)])
    def test_azimuth_to_angle(self, azimuth, angle):
        assert math.isclose(azimuth_to_angle(azimuth), math.radians(angle), abs_tol=EXACT)

    def test_rotation_is_counter_clockwise(self):
        assert np.allclose(rotation(math.pi / 2) @ [1.0, 0.0], [0.0, 1.0], atol=EXACT)

    def test_signed_sqrt_and_costs(self):
        assert signed_sqrt(-9.0) == -3.0 and signed_sqrt(4.0) == 2.0 and signed_sqrt(0.0) == 0.0
        assert eigenvalue_from_cost(-3.0) == -9.0 and eigenvalue_from_cost(2.0) == 4.0

    def test_isotropic_tensor(self):
        assert np.array_equal(tensor(ISOTROPIC, 7.0), 7.0 * np.eye(2))
        assert np.array_equal(tensor(ISOTROPIC, [7.0], 33.0), 7.0 * np.eye(2))

    def test_unknown_anisotropy(self):
        with pytest.raises(ValueError):
            tensor("sideways", (1.0, 2.0), 0.0)

    def test_weak_along_is_the_azimuth(self):
        a = tensor(WEAK, (2.0, 8.0), 90.0)  # along = east
        assert math.isclose(float(cost_per_length(WEAK, a, (1.0, 0.0))), SQRT2, abs_tol=EXACT)
        assert math.isclose(float(cost_per_length(WEAK, a, (0.0, -1.0))), math.sqrt(8.0), abs_tol=EXACT)

    def test_strong_along_is_oriented(self):
        a = tensor(STRONG, (4.0, -1.0), 180.0)  # along = south (e.g. downhill... with cost 4)
        assert math.isclose(float(cost_per_length(STRONG, a, (0.0, -1.0))), 2.0, abs_tol=EXACT)
        assert math.isclose(float(cost_per_length(STRONG, a, (0.0, 1.0))), -1.0, abs_tol=EXACT)

    def test_vectorised_shapes(self):
        a = tensor(STRONG, (5.0, -3.0), 45.0)
        v = np.ones((3, 4, 2))
        assert skew_norm(a, v).shape == (3, 4)
        assert cost_per_length(STRONG, a, v).shape == (3, 4)
        assert displacement_cost(WEAK, np.eye(2), v).shape == (3, 4)


# ============================================================================ quadrants
COMPASS = [(math.cos(k * math.pi / 4), math.sin(k * math.pi / 4)) for k in range(8)]  # E, NE, N, ...


def _closed_form(a, u):
    """docs/model.md §1's closed form, computed here from the matrix entries, independently of the code."""
    c = (a[0][0] + a[1][1]) / 2.0
    b1, b2 = (a[0][0] - a[1][1]) / 2.0, a[0][1]
    x = c + b1 * u[0] + b2 * u[1]
    return math.copysign(math.sqrt(abs(x)), x) if x else 0.0


def _paper_atan_skew_form(a, v):
    """The paper's pseudo-code (§3.2), verbatim: theta = atan(b / a) loses the quadrant."""
    x, y = v
    ro = math.sqrt(x * x + y * y)
    theta = math.atan(y / x)
    ap, bp = ro * math.cos(theta / 2), ro * math.sin(theta / 2)
    return ap * ap * a[0][0] + 2 * ap * bp * a[0][1] + bp * bp * a[1][1]


STRONG_UNITS = [
    ((5.0, -3.0), 45.0),  # the paper's road
    ((50.0, 3.0), 0.0),  # meadow, Fig. 3
    ((50.0, -1.0), 0.0),  # meadow, Fig. 4
    ((2.0, 7.0), 123.0),
    ((-1.0, 4.0), 300.0),
    ((9.0, -0.5), 200.0),
]


class TestQuadrants:
    @pytest.mark.parametrize("eigenvalues, azimuth", STRONG_UNITS)
    def test_eight_compass_directions_closed_form(self, eigenvalues, azimuth):
        a = tensor(STRONG, eigenvalues, azimuth)
        for u in COMPASS:
            expected = _closed_form(a.tolist(), u)
            assert math.isclose(float(cost_per_length(STRONG, a, u)), expected, abs_tol=EXACT)
            # the literal covering projection (formula 2–3) agrees
            assert math.isclose(float(skew_norm(a, u)), expected, abs_tol=1e-7)
            assert math.isclose(float(skew_form(a, u)), _signed_square(expected), abs_tol=EXACT * 100)
            # a displacement of length 3 costs three times as much
            assert math.isclose(float(displacement_cost(STRONG, a, 3.0 * np.array(u))), 3 * expected, abs_tol=1e-6)

    def test_road_compass_costs(self):
        # The road: c = 1, b = 4 (cos 45°, sin 45°) = (2√2, 2√2); costs s(1 + 2√2 (ux + uy)).
        a = tensor(STRONG, (5.0, -3.0), 45.0)
        got = cost_per_length(STRONG, a, np.array(COMPASS))
        s = lambda x: math.copysign(math.sqrt(abs(x)), x)  # noqa: E731
        r = 2 * SQRT2  # ⟨b, u⟩ on the axes
        expected = [s(1 + r), s(5), s(1 + r), s(1), s(1 - r), s(-3), s(1 - r), s(1)]
        assert np.allclose(got, expected, atol=EXACT, rtol=0)

    @given(signed, signed, azimuths, st.floats(0, 2 * math.pi, **finite), scales)
    @PROPERTY
    def test_literal_projection_equals_closed_form(self, l1, l2, azimuth, theta, rho):
        a = tensor(STRONG, (l1, l2), azimuth)
        v = rho * np.array([math.cos(theta), math.sin(theta)])
        u = v / np.linalg.norm(v)
        f_literal = float(skew_form(a, v))
        c, b1, b2 = strong_coefficients(a)
        f_closed = rho * rho * (c + b1 * u[0] + b2 * u[1])
        assert _close(f_literal, f_closed, scale=100.0 * rho * rho, tol=1e-10)
        cpl = float(cost_per_length(STRONG, a, u))
        assert _close(_signed_square(cpl) * rho * rho, f_literal, scale=100.0 * rho * rho, tol=1e-10)
        assert _close(_signed_square(float(skew_norm(a, v))), f_literal, scale=100.0 * rho * rho, tol=1e-10)

    @pytest.mark.parametrize("eigenvalues, azimuth", STRONG_UNITS)
    def test_opposite_vectors_cost_differently(self, eigenvalues, azimuth):
        a = tensor(STRONG, eigenvalues, azimuth)
        phi = azimuth_to_angle(azimuth)
        along = np.array([math.cos(phi), math.sin(phi)])
        lam_along, lam_opp = eigenvalues
        assert math.isclose(float(skew_norm(a, along)), float(signed_sqrt(lam_along)), abs_tol=1e-7)
        assert math.isclose(float(skew_norm(a, -along)), float(signed_sqrt(lam_opp)), abs_tol=1e-7)
        assert float(skew_norm(a, along)) != pytest.approx(float(skew_norm(a, -along)))
        # The weak norm of the same matrix cannot tell them apart.
        pd = tensor(WEAK, (abs(lam_along) + 1, abs(lam_opp) + 2), azimuth)
        assert float(weak_norm(pd, along)) == pytest.approx(float(weak_norm(pd, -along)), abs=EXACT)

    @pytest.mark.parametrize("eigenvalues, azimuth", STRONG_UNITS)
    def test_cut_at_theta_zero_is_continuous(self, eigenvalues, azimuth):
        a = tensor(STRONG, eigenvalues, azimuth)
        at_zero = float(skew_form(a, (1.0, 0.0)))
        for eps in (1e-3, 1e-6, 1e-9, 1e-12):
            above = np.array([math.cos(eps), math.sin(eps)])  # θ → 0⁺
            below = np.array([math.cos(eps), -math.sin(eps)])  # θ → 2π⁻
            # The half-angle section jumps (θ/2 → 0 versus θ/2 → π: opposite vectors) ...
            ha, hb = half_angle_vector(above), half_angle_vector(below)
            assert np.allclose(ha, -hb, atol=2 * eps)
            # ... but the quadratic form, hence the skew-norm, does not.
            fa, fb = float(skew_form(a, above)), float(skew_form(a, below))
            bound = 200.0 * eps + 1e-12
            assert abs(fa - at_zero) < bound and abs(fb - at_zero) < bound
            assert abs(fa - fb) < bound
        # exactly on the cut, including the negative zero
        assert math.isclose(float(skew_form(a, (1.0, -0.0))), at_zero, abs_tol=EXACT)
        assert math.isclose(float(skew_form(a, (1.0, -1e-300))), at_zero, abs_tol=EXACT)

    @given(signed, signed, azimuths, st.floats(-1e-6, 1e-6, **finite))
    @PROPERTY
    def test_cut_continuity_property(self, l1, l2, azimuth, eps):
        a = tensor(STRONG, (l1, l2), azimuth)
        f0 = float(skew_form(a, (1.0, 0.0)))
        f = float(skew_form(a, (math.cos(eps), math.sin(eps))))
        assert abs(f - f0) <= 300.0 * abs(eps) + 1e-10

    def test_paper_atan_version_is_wrong_in_quadrants_two_and_three(self):
        # Why the code uses the full angle: atan(b/a) ∈ (−π/2, π/2) is off by π in quadrants II
        # and III, so the half angle is off by π/2 (an orthogonal vector): a different cost.  In
        # quadrant IV it is off by 2π, the half angle by π (the opposite vector), and the
        # quadratic form cannot tell: there the bug is invisible.  On the y axis it divides by 0.
        a = tensor(STRONG, (5.0, -3.0), 45.0)
        rng = np.random.default_rng(2)
        for quadrant, (sx, sy) in enumerate([(1, 1), (-1, 1), (-1, -1), (1, -1)], start=1):
            for _ in range(50):
                v = (sx * rng.uniform(0.1, 3.0), sy * rng.uniform(0.1, 3.0))
                right = float(skew_form(a, v))
                buggy = _paper_atan_skew_form(a.tolist(), v)
                if quadrant in (1, 4):
                    assert math.isclose(buggy, right, abs_tol=1e-9)
                else:
                    assert abs(buggy - right) > 1e-3
        # A concrete quadrant-II case: going west-north-west on the road.
        v = (-1.0, 0.5)
        assert _paper_atan_skew_form(a.tolist(), v) != pytest.approx(float(skew_form(a, v)))
        # Opposite directions get equal costs from the buggy formula: orientation is lost.
        assert _paper_atan_skew_form(a.tolist(), (1.0, 1.0)) == pytest.approx(
            _paper_atan_skew_form(a.tolist(), (-1.0, -1.0))
        )
        with pytest.raises(ZeroDivisionError):
            _paper_atan_skew_form(a.tolist(), (0.0, 1.0))
        # The code handles the axes.
        assert math.isclose(float(skew_form(a, (0.0, 1.0))), 1 + 2 * SQRT2, abs_tol=EXACT)
        assert math.isclose(float(skew_form(a, (0.0, -1.0))), 1 - 2 * SQRT2, abs_tol=EXACT)


# ============================================================================ properties
class TestProperties:
    @given(positive, positive, azimuths, vectors, scales, st.sampled_from([-1.0, 1.0]))
    @PROPERTY
    def test_weak_norm_symmetric_and_homogeneous(self, l1, l2, azimuth, v, t, sign):
        t = sign * t
        a = tensor(WEAK, (l1, l2), azimuth)
        v = np.array(v)
        n = float(weak_norm(a, v))
        assert n > 0
        assert math.isclose(float(weak_norm(a, -v)), n, rel_tol=1e-12)
        assert math.isclose(float(weak_norm(a, t * v)), abs(t) * n, rel_tol=1e-12)
        assert math.isclose(float(displacement_cost(WEAK, a, -v)), n, rel_tol=1e-12)

    @given(positive, positive, azimuths, vectors, vectors)
    @PROPERTY
    def test_weak_norm_triangle_inequality(self, l1, l2, azimuth, v, w):
        a = tensor(WEAK, (l1, l2), azimuth)
        v, w = np.array(v), np.array(w)
        assert float(weak_norm(a, v + w)) <= float(weak_norm(a, v)) + float(weak_norm(a, w)) + 1e-9

    @given(signed, signed, azimuths, vectors, scales)
    @PROPERTY
    def test_skew_norm_positively_homogeneous(self, l1, l2, azimuth, v, t):
        a = tensor(STRONG, (l1, l2), azimuth)
        v = np.array(v)
        f = float(skew_form(a, v))
        ft = float(skew_form(a, t * v))
        assert _close(ft, t * t * f, scale=t * t * 100.0 * float(v @ v), tol=1e-11)
        # on the skew-norm itself (away from f = 0, where the root is not Lipschitz)
        n, nt = float(skew_norm(a, v)), float(skew_norm(a, t * v))
        if abs(f) > 1e-6 * 100.0 * float(v @ v):
            assert math.isclose(nt, t * n, rel_tol=1e-9)
        assert math.isclose(float(displacement_cost(STRONG, a, t * v)), nt, rel_tol=1e-12)

    @given(positive, vectors)
    @PROPERTY
    def test_isotropic_cost_is_sqrt_lambda_times_length(self, lam, v):
        a = tensor(ISOTROPIC, lam)
        v = np.array(v)
        expected = math.sqrt(lam) * math.hypot(*v)
        assert math.isclose(float(displacement_cost(ISOTROPIC, a, v)), expected, rel_tol=1e-12)
        u = v / np.linalg.norm(v)
        assert math.isclose(float(cost_per_length(ISOTROPIC, a, u)), math.sqrt(lam), rel_tol=1e-12)
        # weak with equal eigenvalues and strong with A = λI (paper §2.2) are isotropic too
        assert math.isclose(float(displacement_cost(WEAK, tensor(WEAK, (lam, lam), 77.0), v)), expected, rel_tol=1e-12)
        assert math.isclose(
            float(displacement_cost(STRONG, tensor(STRONG, (lam, lam), 77.0), v)), expected, rel_tol=1e-9
        )
        assert math.isclose(
            float(displacement_cost(STRONG, tensor(STRONG, (-lam, -lam), 10.0), v)), -expected, rel_tol=1e-9
        )

    @given(st.sampled_from([WEAK, STRONG]), positive, signed, azimuths, vectors, st.floats(-720, 720, **finite))
    @PROPERTY
    def test_rotating_azimuth_and_vector_together_keeps_the_cost(self, kind, l1, l2, azimuth, v, delta):
        # Azimuths are clockwise from north: turning the vector counter-clockwise by δ matches
        # turning the unit's azimuth by −δ degrees.
        if kind == WEAK:
            l2 = abs(l2) + 0.05
        v = np.array(v)
        turned = rotation(math.radians(delta)) @ v
        a0 = tensor(kind, (l1, l2), azimuth)
        a1 = tensor(kind, (l1, l2), azimuth - delta)
        scale = 100.0 * float(v @ v)
        if kind == STRONG:
            f0, f1 = float(skew_form(a0, v)), float(skew_form(a1, turned))
        else:
            f0, f1 = float(quadratic_form(a0, v)), float(quadratic_form(a1, turned))
        assert _close(f0, f1, scale=scale, tol=1e-10)
        c0 = float(cost_per_length(kind, a0, v / np.linalg.norm(v)))
        c1 = float(cost_per_length(kind, a1, turned / np.linalg.norm(turned)))
        assert _close(_signed_square(c0), _signed_square(c1), scale=100.0, tol=1e-10)

    @given(st.sampled_from([WEAK, STRONG]), positive, signed, azimuths)
    @PROPERTY
    def test_azimuth_is_periodic(self, kind, l1, l2, azimuth):
        if kind == WEAK:
            l2 = abs(l2) + 0.05
        a = tensor(kind, (l1, l2), azimuth)
        assert np.allclose(a, tensor(kind, (l1, l2), azimuth + 360.0), atol=1e-9 * 100)
        if kind == WEAK:  # a weak unit has no orientation: 180° is the same field
            assert np.allclose(a, tensor(kind, (l1, l2), azimuth + 180.0), atol=1e-9 * 100)


# ============================================================================ ground geometry
UTM32 = CRS.from_epsg(32632)
PIXEL_OFFSETS = [(1, 0), (0, 1), (1, 1), (-2, 3), (3, -1), (-4, -3)]


def _ground_by_points(transform, offset, col=7.0, row=5.0):
    """Ground vector of a pixel offset, from two points mapped by the affine transform."""
    x0, y0 = transform @ (col, row)
    x1, y1 = transform @ (col + offset[0], row + offset[1])
    return np.array([x1 - x0, y1 - y0])


class TestGround:
    @given(scales, scales, st.floats(-1e6, 1e6, **finite), st.floats(-1e7, 1e7, **finite))
    @PROPERTY
    def test_non_square_pixels(self, sx, sy, x0, y0):
        transform = affine.Affine(sx, 0.0, x0, 0.0, -sy, y0)
        jac, rows = row_jacobians(transform, UTM32, 10, 12)
        assert jac.shape == (1, 2, 2) and rows.shape == (10,) and not rows.any() and is_uniform(jac)
        for dc, dr in PIXEL_OFFSETS:
            ground = jac[0] @ (dc, dr)
            # east = sx·dcol; north = −sy·drow (rows grow southwards)
            assert np.allclose(ground, (sx * dc, -sy * dr), rtol=1e-12, atol=0)
            assert np.allclose(ground, _ground_by_points(transform, (dc, dr)), rtol=1e-9, atol=1e-9 * (abs(x0) + abs(y0)))
            length = math.hypot(sx * dc, sy * dr)
            u = ground / np.linalg.norm(ground)
            # an isotropic unit: cost = sqrt(λ) × ground length
            cost = length * float(cost_per_length(ISOTROPIC, tensor(ISOTROPIC, 4.0), u))
            assert math.isclose(cost, 2.0 * length, rel_tol=1e-12)
            # a weak unit: cost = sqrt(gᵀ A g) of the ground vector, not of the pixel offset
            a = tensor(WEAK, (1.0, 9.0), 0.0)  # along north: 1, across (east): 9
            cost = length * float(cost_per_length(WEAK, a, u))
            assert math.isclose(cost, math.sqrt(9 * (sx * dc) ** 2 + (sy * dr) ** 2), rel_tol=1e-9)

    @given(st.floats(-180, 180, **finite), scales, scales)
    @PROPERTY
    def test_rotated_pixels(self, alpha, sx, sy):
        transform = affine.Affine.translation(500000.0, 5e6) @ affine.Affine.rotation(alpha) @ affine.Affine.scale(sx, -sy)
        jac = row_jacobians(transform, UTM32, 4, 4)[0][0]
        for offset in PIXEL_OFFSETS:
            assert np.allclose(jac @ offset, _ground_by_points(transform, offset), rtol=1e-9, atol=1e-6)
        # columns and rows stay orthogonal, with lengths sx and sy
        east_step, south_step = jac @ (1, 0), jac @ (0, 1)
        assert math.isclose(np.linalg.norm(east_step), sx, rel_tol=1e-12)
        assert math.isclose(np.linalg.norm(south_step), sy, rel_tol=1e-12)
        assert abs(east_step @ south_step) <= 1e-12 * sx * sy
        # the column axis points at alpha degrees counter-clockwise from east
        assert np.allclose(east_step / sx, (math.cos(math.radians(alpha)), math.sin(math.radians(alpha))), atol=1e-12)

    def test_rotated_pixels_rotate_costs(self):
        # A strong unit along north, on a grid turned 30° counter-clockwise: the pixel offset
        # (0, -1) ("up" the raster) points at azimuth −30°, so it matches a unit at azimuth −30°
        # on a north-up grid.
        transform = affine.Affine.rotation(30.0) @ affine.Affine.scale(2.0, -2.0)
        jac = row_jacobians(transform, UTM32, 3, 3)[0][0]
        up = jac @ (0, -1)
        assert np.allclose(up / 2.0, (-math.sin(math.radians(30)), math.cos(math.radians(30))), atol=EXACT)
        a = tensor(STRONG, (5.0, -3.0), -30.0)
        assert math.isclose(2.0 * float(cost_per_length(STRONG, a, up / 2.0)), 2.0 * SQRT5, abs_tol=EXACT)
        assert math.isclose(2.0 * float(cost_per_length(STRONG, a, -up / 2.0)), -2.0 * math.sqrt(3), abs_tol=EXACT)

    def test_projected_crs_in_feet_is_turned_into_metres(self):
        crs = CRS.from_epsg(2263)  # NAD83 / New York Long Island (ftUS)
        factor = crs.linear_units_factor[1]
        assert math.isclose(factor, 1200 / 3937, rel_tol=1e-12)
        jac = row_jacobians(affine.Affine(10.0, 0, 0, 0, -10.0, 0), crs, 2, 2)[0][0]
        assert np.allclose(jac, [[10 * factor, 0], [0, -10 * factor]], rtol=1e-12)

    def test_ungeoreferenced(self):
        jac, rows = row_jacobians(None, None, 5, 6)
        assert np.array_equal(jac, [[[1.0, 0.0], [0.0, -1.0]]]) and rows.tolist() == [0] * 5
        jac, _ = row_jacobians(affine.Affine(3.0, 0, 0, 0, -2.0, 0), None, 5, 6)
        assert np.array_equal(jac[0], [[3.0, 0.0], [0.0, -2.0]])

    @pytest.mark.parametrize(
        "latitude, per_lon, per_lat",
        [
            (0.0, 111319.49, 110574.28),  # equator
            (45.0, 78846.81, 111131.75),
            (90.0, 0.0, 111693.98),  # pole
            (-45.0, 78846.81, 111131.75),
        ],
    )
    def test_metres_per_degree_known_values(self, latitude, per_lon, per_lat):
        lon, lat = metres_per_degree(latitude)
        assert abs(float(lon) - per_lon) < 1.0 and abs(float(lat) - per_lat) < 1.0

    def test_metres_per_degree_rounded_values(self):
        # 1° of latitude ≈ 110574 m at the equator, ≈ 111694 m at the pole; 1° of longitude
        # ≈ 111320 m at the equator, ≈ 78847 m at 45°.
        assert round(float(metres_per_degree(0.0)[1])) == 110574
        assert round(float(metres_per_degree(90.0)[1])) == 111694
        assert abs(float(metres_per_degree(0.0)[0]) - 111320) < 1
        assert round(float(metres_per_degree(45.0)[0])) == 78847

    @given(st.floats(-89.0, 89.0, **finite))
    @PROPERTY
    def test_metres_per_degree_against_the_ellipsoid(self, latitude):
        # Independent check: chord lengths between nearby points of the WGS84 ellipsoid (ECEF).
        a, f = 6378137.0, 1 / 298.257223563
        e2 = f * (2 - f)

        def ecef(lon_deg, lat_deg):
            lon, lat = math.radians(lon_deg), math.radians(lat_deg)
            n = a / math.sqrt(1 - e2 * math.sin(lat) ** 2)
            return np.array([n * math.cos(lat) * math.cos(lon), n * math.cos(lat) * math.sin(lon), n * (1 - e2) * math.sin(lat)])

        h = 1e-4
        per_lon_ref = np.linalg.norm(ecef(h / 2, latitude) - ecef(-h / 2, latitude)) / h
        per_lat_ref = np.linalg.norm(ecef(0, latitude + h / 2) - ecef(0, latitude - h / 2)) / h
        per_lon, per_lat = metres_per_degree(latitude)
        assert math.isclose(float(per_lon), per_lon_ref, rel_tol=1e-6)
        assert math.isclose(float(per_lat), per_lat_ref, rel_tol=1e-6)

    def test_geographic_rows(self):
        wgs84 = CRS.from_epsg(4326)
        transform = affine.Affine(0.01, 0.0, 10.0, 0.0, -0.02, 46.0)
        height, width = 50, 30
        jac, rows = row_jacobians(transform, wgs84, height, width)
        assert jac.shape == (height, 2, 2) and rows.tolist() == list(range(height))
        assert not is_uniform(jac)
        for r in (0, 17, height - 1):
            lat = 46.0 - 0.02 * (r + 0.5)  # latitude of the row's centre
            per_lon, per_lat = metres_per_degree(lat)
            j = jac[rows[r]]
            assert np.allclose(j, [[0.01 * per_lon, 0.0], [0.0, -0.02 * per_lat]], rtol=1e-12, atol=0)
        # rows further south (nearer the equator) have longer east steps
        assert np.all(np.diff(jac[:, 0, 0]) > 0)
        # near 45°N, 0.01° of longitude ≈ 788 m, 0.02° of latitude ≈ 2223 m
        assert abs(jac[-1, 0, 0] - 0.01 * 78847) < 0.01 * 78847 * 0.02
        assert abs(-jac[-1, 1, 1] - 0.02 * 111132) < 2
