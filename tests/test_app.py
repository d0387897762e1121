"""The application layer: a query to an outcome; one search for a plan and its cost rasters."""
from __future__ import annotations

import numpy as np
import pytest
from conftest import SAMPLES

from anisonav import app
from anisonav.errors import NegativeLoopError
from anisonav.query import OutputOptions, Points, Query, SearchOptions
from anisonav.search import api


def sample_query(name, start, goals, tmp_path, **search):
    return Query(str(SAMPLES / name / f"{name}.tif"), str(SAMPLES / name / "legend.yaml"),
                 Points(start, goals, coords="pixel"), SearchOptions(**search),
                 output=OutputOptions(cost_raster=str(tmp_path / "cost.tif")))


def count_searches(monkeypatch):
    calls = []
    search = api.Planner.search

    def counting(self, start, goals):
        calls.append(list(goals))
        return search(self, start, goals)

    monkeypatch.setattr(api.Planner, "search", counting)
    return calls


@pytest.mark.parametrize("name, search, heuristic", [
    ("zigzag-hairpins", {}, False),              # label-correcting: the whole field anyway
    ("hillside", {"neighbourhood": 8}, True),    # A*: its paths could differ, so two searches
])
def test_one_search_serves_a_plan_and_its_cost_raster_when_the_method_allows(
        name, search, heuristic, tmp_path, monkeypatch):
    query = sample_query(name, "10,90", ("90,10", "50,50"), tmp_path, **search)
    calls = count_searches(monkeypatch)
    outcome = app.plan(query)
    planner = app.prepare(query, base=(outcome.legend, outcome.raster, outcome.field)).planner
    assert planner.uses_heuristic == heuristic == outcome.result.heuristic
    assert calls == ([[g.cell for g in outcome.goals], []] if heuristic else [[]])
    monkeypatch.undo()
    # the same paths as a plan alone, the same field as a cost-to-go alone
    alone = planner.plan(outcome.start.cell, [g.cell for g in outcome.goals])
    ctg = planner.cost_to_go(outcome.start.cell)
    for shared, own in zip(outcome.result.paths, alone.paths):
        assert np.array_equal(shared.cells, own.cells) and shared.cost == own.cost
    assert np.array_equal(outcome.cost_to_go.cost, ctg.cost)
    assert np.array_equal(outcome.cost_to_go.direction, ctg.direction)
    items = app.outputs(outcome)
    assert [i.kind for i in items] == ["geotiff"]


def test_a_negative_loop_is_an_outcome_carrying_the_loop(tmp_path):
    query = Query(str(SAMPLES / "zigzag" / "zigzag.tif"), str(SAMPLES / "zigzag" / "legend.yaml"),
                  Points("50,95", ("50,4",), coords="pixel"),
                  output=OutputOptions(png=str(tmp_path / "loop.png"),
                                       geojson=str(tmp_path / "p.geojson")))
    outcome = app.plan(query)
    assert outcome.result is None and outcome.loop.cost < 0
    err = outcome.error
    assert isinstance(err, NegativeLoopError) and err.loop is outcome.loop
    assert err.cost == outcome.loop.cost and err.cells[0] == tuple(outcome.loop.cells[0])
    assert "--gains clamp" in str(err)
    # the search layer's own message has no command-line wording
    with pytest.raises(NegativeLoopError) as info:
        outcome_planner = api.Planner(outcome.field)
        outcome_planner.plan(outcome.start.cell, [g.cell for g in outcome.goals])
    assert "--gains" not in str(info.value) and info.value.loop.cost == pytest.approx(err.cost)
    items = app.outputs(outcome)  # only the overlay, which shows the loop
    assert [(i.kind, i.path) for i in items] == [("bytes", query.output.png)]
    app.write(items, outcome.raster)
    assert (tmp_path / "loop.png").exists() and not (tmp_path / "p.geojson").exists()
