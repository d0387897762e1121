"""``anisonav.testing.assert_geojson_matches``: golden GeoJSON checks that hold on every CPU.

The same query gives floats that differ in their last digits from one CPU to another (numpy's
and the kernels' SIMD code paths): the goldens' floats are compared to a stated relative
tolerance, everything else exactly (issue 25).
"""
from __future__ import annotations

import json
import math

import numpy as np
import pytest
from click.testing import CliRunner
from conftest import write_raster

from anisonav.cli.main import cli
from anisonav.testing import GEOJSON_REL, assert_geojson_matches, geojson_differences

LEGEND = """\
units:
  - {value: 1, name: open ground, anisotropy: isotropic, eigenvalue: 1}
  - {value: 2, name: road, anisotropy: weak, eigenvalues: [1, 4], azimuth: 30}
"""


def drifted(value, rel):
    """Every float of a JSON value multiplied by ``1 + rel`` (integers and the rest kept)."""
    if isinstance(value, float):
        return value * (1 + rel)
    if isinstance(value, dict):
        return {k: drifted(v, rel) for k, v in value.items()}
    if isinstance(value, list):
        return [drifted(v, rel) for v in value]
    return value


@pytest.fixture()
def planned(tmp_path):
    labels = np.ones((20, 30), np.uint8)
    labels[5:15, 8:20] = 2
    raster = write_raster(tmp_path / "map.tif", labels)
    (tmp_path / "legend.yaml").write_text(LEGEND)
    out = tmp_path / "p.geojson"
    r = CliRunner().invoke(cli, ["plan", raster, "-l", str(tmp_path / "legend.yaml"), "--pixel",
                                 "--start", "1,1", "--goal", "28,18", "-o", str(out)])
    assert r.exit_code == 0, r.output
    return out


def test_the_drift_seen_between_cpus_matches(planned, tmp_path):
    # 9944.11147208167 → 9944.111506334471 on another CPU: 3.4e-9 relative.
    assert_geojson_matches({"length": 9944.11147208167}, {"length": 9944.111506334471})
    new = tmp_path / "new.geojson"
    new.write_text(json.dumps(drifted(json.loads(planned.read_text()), 3.4e-9)))
    assert_geojson_matches(planned, new)
    assert_geojson_matches(planned, new.read_text())
    assert_geojson_matches(planned, new.read_bytes())
    assert_geojson_matches(json.loads(planned.read_text()), json.loads(new.read_text()))


def test_a_real_change_fails_naming_where(planned):
    doc = json.loads(planned.read_text())
    changed = json.loads(planned.read_text())
    cost = changed["features"][0]["properties"]["cost"]
    changed["features"][0]["properties"]["cost"] = cost * (1 + 10 * GEOJSON_REL)
    with pytest.raises(AssertionError) as info:
        assert_geojson_matches(planned, changed)
    message = str(info.value)
    assert "$.features[0].properties.cost" in message and "1 difference(s)" in message
    assert str(planned) in message
    assert_geojson_matches(planned, changed, rel=1e-5)  # a looser tolerance on request
    # integers, strings, list lengths and keys are exact
    for edit in (lambda d: d["features"][0]["properties"].update(neighbourhood=16),
                 lambda d: d["features"][0]["properties"].update(edge_cost="origin"),
                 lambda d: d["features"][0]["geometry"]["coordinates"].pop(),
                 lambda d: d["features"][0]["properties"].pop("cost")):
        other = json.loads(json.dumps(doc))
        edit(other)
        with pytest.raises(AssertionError):
            assert_geojson_matches(doc, other)


def test_exact_types_zero_nan_and_ignored_keys():
    assert geojson_differences({"a": 1}, {"a": 1.0}) == []  # a number is a number
    assert geojson_differences({"a": True}, {"a": 1}) == ["$.a: True → 1"]
    assert geojson_differences({"a": None}, {"a": 0}) == ["$.a: None → 0"]
    assert geojson_differences({"a": 0.0}, {"a": 1e-15}) == []  # the absolute floor
    assert geojson_differences({"a": math.nan}, {"a": math.nan}) == []
    assert geojson_differences({"a": 1, "t": {"x": 1.0}}, {"a": 1, "t": {"x": 9.0}},
                               ignore=("t",)) == []
    assert geojson_differences({"a": 1, "b": 2}, {"b": 2, "a": 1}) == []  # key order is free


def test_missing_golden_and_update_on_purpose(planned, tmp_path, monkeypatch):
    golden = tmp_path / "golden.geojson"
    with pytest.raises(AssertionError, match="no golden GeoJSON"):
        assert_geojson_matches(golden, planned)
    monkeypatch.setenv("ANISONAV_UPDATE_GOLDEN", "1")
    assert_geojson_matches(golden, planned)
    monkeypatch.delenv("ANISONAV_UPDATE_GOLDEN")
    assert_geojson_matches(golden, planned)
    assert json.loads(golden.read_text()) == json.loads(planned.read_text())
