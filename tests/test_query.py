"""The query objects: options declared once, validated once, and offered everywhere from there."""
from __future__ import annotations

import dataclasses

import pytest
from click.testing import CliRunner

import anisonav
from anisonav.batch.jobs import COLUMNS
from anisonav.cli.main import cli
from anisonav.errors import InputError
from anisonav.query import (
    GroupKey,
    OutputOptions,
    Points,
    Query,
    SearchOptions,
    TerrainInputs,
    options,
)
from anisonav.search.choices import EDGE_COST_RULES, GAINS_POLICIES, NEIGHBOURHOODS


def test_values_are_converted_and_checked_once():
    search = SearchOptions(neighbourhood="16", edge_cost=" origin ", gains="clamp")
    assert (search.neighbourhood, search.edge_cost, search.gains) == (16, "origin", "clamp")
    assert search.planner_kwargs() == {"neighbourhood": 16, "edge_cost": "origin",
                                       "gains": "clamp", "relax": True, "refine": True,
                                       "solver": "graph", "eikonal_order": 2,
                                       "heuristic": "auto", "max_cost": None}
    assert SearchOptions(max_memory="1.5G").max_memory == 1_500_000_000
    with pytest.raises(InputError, match="max_memory 'lots': expected a size"):
        SearchOptions(max_memory="lots")
    with pytest.raises(dataclasses.FrozenInstanceError):
        search.gains = "exact"
    with pytest.raises(InputError, match=r"neighbourhood 7: expected one of 4, 8, 16, 32, 48"):
        SearchOptions(neighbourhood=7)
    with pytest.raises(InputError, match=r"edge_cost 'centre': expected one of segment, origin"):
        SearchOptions(edge_cost="centre")
    out = OutputOptions(projected="yes", precision="3", indent=None)
    assert (out.projected, out.precision, out.indent) == (True, 3, None)
    for bad, words in [({"precision": -2}, "expected a number ≥ -1"),
                       ({"png_size": 10}, "expected a number in 64..20000"),
                       ({"indent": 1.5}, "expected a whole number"),
                       ({"projected": "perhaps"}, "expected true or false")]:
        with pytest.raises(InputError, match=words):
            OutputOptions(**bad)
    with pytest.raises(InputError, match="coords 'grid'"):
        Points("1,2", ["3,4"], coords="grid")
    assert Points("1,2", ["3,4"]).goals == ("3,4",)


def test_choices_come_from_the_layers_that_own_them():
    spec = {name: s for name, (s, _) in options(SearchOptions).items()}
    assert spec["neighbourhood"].choices == tuple(NEIGHBOURHOODS)
    assert spec["edge_cost"].choices == tuple(EDGE_COST_RULES)
    assert spec["gains"].choices == tuple(GAINS_POLICIES)


def test_from_mapping_takes_given_values_then_defaults():
    defaults = SearchOptions(neighbourhood=8, gains="clamp")
    got = SearchOptions.from_mapping({"gains": "exact", "edge_cost": None}, defaults)
    assert got == SearchOptions(neighbourhood=8, edge_cost="segment", gains="exact")
    assert SearchOptions.from_mapping({}) == SearchOptions()


def test_every_declared_option_is_an_option_a_column_and_a_keyword():
    runner = CliRunner()
    helps = {cmd: runner.invoke(cli, [cmd, "--help"]).output for cmd in ("plan", "check", "batch")}
    for cls, commands in [(SearchOptions, ("plan", "check", "batch")),
                          (OutputOptions, ("plan", "batch"))]:
        for name, (spec, _) in options(cls).items():
            if spec.column:
                assert name in COLUMNS
            flag = spec.flags[0].split("/")[0]  # "--relax/--no-relax": click shows "--relax / …"
            for cmd in commands:
                if spec.column or cmd == "plan":
                    assert flag in helps[cmd], (name, cmd)
                else:
                    assert flag not in helps[cmd], (name, cmd)
    assert "coords" in COLUMNS  # Points' option: --pixel/--lonlat on the command line
    with pytest.raises(TypeError, match="unexpected keyword argument 'neighborhood'"):
        anisonav.batch([], neighborhood=8)


def test_group_key_is_named_and_hashable():
    query = Query("a.tif", "l.yaml", search=SearchOptions(neighbourhood=8),
                  terrain=TerrainInputs(dem="dem.tif", rasters={"furrows": "f.tif"}))
    key = query.group_key
    assert isinstance(key, GroupKey) and key[0] == "a.tif" and key.legend == "l.yaml"
    assert key.search.neighbourhood == 8 and key.terrain.raster_paths == {"furrows": "f.tif"}
    assert {key: 1}[Query("a.tif", "l.yaml", search=SearchOptions(neighbourhood="8"),
                          terrain=TerrainInputs("dem.tif", (("furrows", "f.tif"),))).group_key]
    assert key.inputs == ("a.tif", "l.yaml", key.terrain)
