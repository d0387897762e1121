"""Refinement where the optimum curves: costs that vary within a unit (per-cell coefficients).

The oracle is the closed-form least travel time through an isotropic speed growing linearly with
height, ``v = v0 + k·y``: ``(1/k)·arccosh(1 + k²d²/(2 v1 v2))`` (its rays are circular arcs).
The refined polyline halves its segments and relaxes again while that gains, so its cost
converges to the continuum's at second order in the cell size.
"""
from __future__ import annotations

import numpy as np
import pytest
from test_eikonal_order2 import linear_speed_field, linear_speed_time

from anisonav import Planner

K = 1.5


def refined_error(n):
    field, h, speed = linear_speed_field(n, k=K)
    start, goal = (n // 5, n // 5), (n - 1 - n // 10, n - 1 - n // 3)
    path = Planner(field).plan(start, [goal]).paths[0]
    exact = linear_speed_time(n, start, h, speed, K)[0][goal]
    assert path.cost >= exact * (1 - 1e-12)  # a polyline never beats the continuum
    return (path.cost - exact) / exact, path


def test_refined_cost_converges_on_a_smooth_field():
    errors = {n: refined_error(n)[0] for n in (100, 200, 400)}
    assert errors[400] <= 2e-5, errors
    assert errors[100] / errors[200] >= 3.0 and errors[200] / errors[400] >= 3.0, errors


def test_the_graph_path_alone_does_not_converge():
    """What the halving adds: the graph path's error stays, the refined one falls below it."""
    error, path = refined_error(200)
    field, h, speed = linear_speed_field(200, k=K)
    exact = linear_speed_time(200, path.start, h, speed, K)[0][path.goal]
    assert (path.graph_cost - exact) / exact > 100 * error


@pytest.mark.parametrize("goal", [(39, 39), (5, 39), (39, 12)])
def test_straight_optima_keep_their_ends(goal):
    """A uniform per-cell field: the optimum is straight and keeps 2 vertices, halving or not."""
    field, _, _ = linear_speed_field(40, k=0.0)
    path = Planner(field).plan((0, 0), [goal]).paths[0]
    assert len(path.xy) <= 3
    h = 1.0 / 40
    assert path.cost == pytest.approx(h * np.hypot(*goal), rel=1e-9)
