"""Tensors of the ground units and the costs they give to displacements (paper §2; docs/model.md §1).

Frames: vectors are ``(east, north)`` ground components; paper angles are counter-clockwise from
east; legend azimuths are degrees clockwise from grid north.  ``math_angle = 90° − azimuth``.

* weak (and isotropic): ``‖v‖ = sqrt(vᵀ A v)``, ``A = R(φ) diag(λ_along, λ_across) R(φ)ᵀ``.
* strong: the covering projection halves the polar angle θ ∈ [0, 2π) of ``v`` before the
  quadratic form, ``A = R(φ/2) diag(λ_along, λ_opposite) R(φ/2)ᵀ``, and the skew-norm is
  ``sign(f)·sqrt|f|``.  Expanding the half angle gives the closed form used by the kernels: the
  cost per unit length in unit direction ``u`` is ``s(c + ⟨b, u⟩)`` with ``c = tr A / 2``,
  ``b = ((a11 − a22)/2, a12)`` and ``s(x) = sign(x)·sqrt|x|``.
"""
from __future__ import annotations

import math

import numpy as np

from . import libm

ISOTROPIC, WEAK, STRONG, MIXED = "isotropic", "weak", "strong", "mixed"
#: Codes of compiled fields; a mixed unit (a weak and a strong part) is given by its six
#: coefficients (:func:`unit_six_coefficients`).
ANISOTROPY_CODES = {ISOTROPIC: 0, WEAK: 1, STRONG: 2, MIXED: 3}


def azimuth_to_angle(azimuth_deg: float) -> float:
    """Paper angle (radians, counter-clockwise from east) of a legend azimuth (clockwise from north)."""
    return np.deg2rad(90.0 - azimuth_deg) % (2 * np.pi)


def rotation(angle: float) -> np.ndarray:
    """The 2×2 rotation by ``angle`` radians (counter-clockwise)."""
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, -s], [s, c]])


def signed_sqrt(x):
    """``sign(x)·sqrt(|x|)``, the skew-norm's root (formula 3)."""
    return np.sign(x) * np.sqrt(np.abs(x))


def eigenvalue_from_cost(cost: float) -> float:
    """Eigenvalue of a per-length cost: ``sign(c)·c²`` (docs/legend.md, ``costs:``)."""
    cost = float(cost)
    return math.copysign(cost * cost, cost) if cost else 0.0  # beyond 1e154: inf, no warning


def tensor(anisotropy: str, eigenvalues, azimuth_deg: float = 0.0) -> np.ndarray:
    """The symmetric matrix ``A`` of a ground unit.

    Parameters
    ----------
    anisotropy : {'isotropic', 'weak', 'strong'}
    eigenvalues : float or (float, float)
        ``λ`` for isotropic; ``(λ_along, λ_across)`` for weak; ``(λ_along, λ_opposite)`` for
        strong, ``along`` being the oriented direction of the azimuth (e.g. uphill).
    azimuth_deg : float
        Direction of ``along``, degrees clockwise from grid north.

    Examples
    --------
    The paper's road (Fig. 3): eigenvalues 5 uphill and −3 downhill, climbing towards NE.

    >>> np.round(tensor('strong', (5, -3), 45), 6).tolist()
    [[3.828427, 2.828427], [2.828427, -1.828427]]
    """
    lam = np.atleast_1d(np.asarray(eigenvalues, dtype=float))
    if anisotropy == ISOTROPIC:
        return float(lam[0]) * np.eye(2)
    phi = azimuth_to_angle(azimuth_deg)
    if anisotropy == WEAK:
        r = rotation(phi)
    elif anisotropy == STRONG:
        r = rotation(phi / 2.0)
    else:
        raise ValueError(f"unknown anisotropy {anisotropy!r}")
    return r @ np.diag(lam[:2]) @ r.T


def quadratic_form(a: np.ndarray, v: np.ndarray) -> np.ndarray:
    """``vᵀ A v`` for one matrix and an (..., 2) array of vectors."""
    v = np.asarray(v, dtype=float)
    x, y = v[..., 0], v[..., 1]
    return a[0, 0] * x * x + 2.0 * a[0, 1] * x * y + a[1, 1] * y * y


def weak_norm(a: np.ndarray, v) -> np.ndarray:
    """The weak (Riemannian) norm ``sqrt(vᵀ A v)`` of formula (1)."""
    return np.sqrt(quadratic_form(a, v))


def half_angle_vector(v) -> np.ndarray:
    """The covering projection's cross-section: ``ρ(cos θ, sin θ) ↦ ρ(cos θ/2, sin θ/2)``, θ ∈ [0, 2π).

    The full angle (``atan2``), not the paper's ``atan(b/a)``, which loses the quadrant.
    """
    v = np.asarray(v, dtype=float)
    rho = np.hypot(v[..., 0], v[..., 1])
    theta = libm.arctan2(v[..., 1], v[..., 0]) % (2 * np.pi)
    return np.stack([rho * np.cos(theta / 2), rho * np.sin(theta / 2)], axis=-1)


def skew_form(a: np.ndarray, v) -> np.ndarray:
    """``f(v)`` of formula (2): the quadratic form on the half-angle vector."""
    return quadratic_form(a, half_angle_vector(v))


def skew_norm(a: np.ndarray, v) -> np.ndarray:
    """The skew-norm ``sign(f)·sqrt|f|`` of formula (3), by the literal covering projection."""
    return signed_sqrt(skew_form(a, v))


def strong_coefficients(a: np.ndarray) -> tuple[float, float, float]:
    """``(c, b1, b2)`` of the closed form ``f(ρu) = ρ²(c + ⟨b, u⟩)``."""
    return (
        0.5 * (a[0, 0] + a[1, 1]),
        0.5 * (a[0, 0] - a[1, 1]),
        float(a[0, 1]),
    )


def cost_per_length(anisotropy: str, a: np.ndarray, directions) -> np.ndarray:
    """Cost per unit of ground length along unit vectors ``directions`` (shape (..., 2)).

    Uses the closed form for strong units (no angle cut, no division), the norm otherwise;
    ``a`` of a mixed unit is its six coefficients (:func:`coefficient_cost_per_length`).
    """
    u = np.asarray(directions, dtype=float)
    if anisotropy == MIXED:
        return coefficient_cost_per_length(a, u)
    if anisotropy == STRONG:
        c, b1, b2 = strong_coefficients(a)
        return signed_sqrt(c + b1 * u[..., 0] + b2 * u[..., 1])
    return weak_norm(a, u)


def displacement_cost(anisotropy: str, a: np.ndarray, v) -> np.ndarray:
    """Cost of ground displacements ``v`` (shape (..., 2)) in a uniform unit: norm or skew-norm."""
    v = np.asarray(v, dtype=float)
    if anisotropy == STRONG:
        return skew_norm(a, v)
    return weak_norm(a, v)


def six_coefficients(coefficients) -> np.ndarray:
    """Per-cell coefficients as six, ``[w11, w12, w22, c, b1, b2]``: those of one value per
    cell (isotropic costs per metre ``f``, as cost surfaces hold them) become ``W = f²·I``."""
    coefficients = np.asarray(coefficients, dtype=float)
    if coefficients.shape[-1] == 6:
        return coefficients
    out = np.zeros(coefficients.shape[:-1] + (6,))
    squared = coefficients[..., 0] * coefficients[..., 0]
    out[..., 0] = squared
    out[..., 2] = squared
    return out


def coefficient_cost_per_length(coefficients, directions) -> np.ndarray:
    """``sqrt(uᵀWu) + s(c + ⟨b, u⟩)`` of six coefficients ``[w11, w12, w22, c, b1, b2]`` along
    unit vectors ``directions`` (shape (..., 2)), in the arithmetic of the engine's
    ``tensor_cost_per_length`` (engine/costs/pricing.hpp)."""
    w11, w12, w22, c, b1, b2 = (float(x) for x in np.asarray(coefficients, dtype=float)[:6])
    u = np.asarray(directions, dtype=float)
    ux, uy = u[..., 0], u[..., 1]
    q = w11 * ux * ux + 2.0 * w12 * ux * uy + w22 * uy * uy
    f = c + b1 * ux + b2 * uy
    weak = np.sqrt(np.maximum(q, 0.0))
    return weak + np.sign(f) * np.sqrt(np.abs(f))


def unit_six_coefficients(code: int, matrix, strong_matrix=None) -> np.ndarray:
    """``[w11, w12, w22, c, b1, b2]`` of a compiled unit (:data:`ANISOTROPY_CODES`; zeros for
    other codes): weak and isotropic ``W = A``; strong ``(c, b) = (tr A/2, ((a11 − a22)/2,
    a12))``; mixed ``W`` the weak part ``matrix``, ``(c, b)`` of ``strong_matrix``."""
    out = np.zeros(6)
    a = np.asarray(matrix, dtype=float)
    if code in (ANISOTROPY_CODES[ISOTROPIC], ANISOTROPY_CODES[WEAK], ANISOTROPY_CODES[MIXED]):
        out[:3] = a[0, 0], a[0, 1], a[1, 1]
    if code == ANISOTROPY_CODES[STRONG]:
        out[3:] = strong_coefficients(a)
    elif code == ANISOTROPY_CODES[MIXED]:
        out[3:] = strong_coefficients(np.asarray(strong_matrix, dtype=float))
    return out
