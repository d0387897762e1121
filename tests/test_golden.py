"""Golden outputs: every sample query, rendered again, must match what ``tests/golden`` holds.

Each case runs ``anisonav plan <map> --pixel --start … --goal … -o … --png …`` through click's
CliRunner (``tests/golden/regenerate.py`` does the same to write the goldens) and checks

* the overlay's **pixels**, decoded with imageio, exactly: anisonav draws them itself, so they
  are the same on every platform and with every supported matplotlib, Pillow and numpy
  (``make test-overlay-versions`` runs this in two venvs); then its **bytes** (a separate test,
  so that a failure says which of the two differs: identical pixels with different bytes means
  only zlib changed);
* for a query that plans: the exit code 0 and the GeoJSON (every key, string and integer
  exactly, every float — coordinates, cost, lengths, per-unit shares — to 1e-9 relative);
* for a query that refuses (the zig-zag maps: a negative-cost loop): the exit code 4, the
  ``Error:`` message, and the loop's cells, units and cost (to 1e-9 relative);
* that the goldens cover every query of every sample map, and that the README gallery is built
  from the current goldens.

A deliberate change of what anisonav draws or computes: ``make golden``, then review the diff
(``tests/golden/README.md``). On a pixel mismatch the fresh PNG and an old | new | diff image are
written to pytest's temporary directory and their paths printed.
"""
from __future__ import annotations

import importlib.util
import json
import os
import sys
from pathlib import Path

import numpy as np
import pytest

HERE = Path(__file__).resolve().parent
_spec = importlib.util.spec_from_file_location("golden_regenerate", HERE / "golden" / "regenerate.py")
golden = importlib.util.module_from_spec(_spec)
sys.modules[_spec.name] = golden  # dataclasses look their module up
_spec.loader.exec_module(golden)

MANIFEST = golden.read_manifest()
CASES = golden.manifest_cases(MANIFEST)
PLANS = [c for c in CASES if not c.golden(".loop.json").is_file()]
LOOPS = [c for c in CASES if c.golden(".loop.json").is_file()]
HOW_TO_FIX = ("if the change is intended, run `make golden` and review the diff "
              "(tests/golden/README.md)")


def _ids(cases):
    return [c.id for c in cases]


@pytest.fixture(scope="module")
def rendered():
    """Run each case once per test module: {case id: Outcome}."""
    cache = {}

    def get(case):
        if case.id not in cache:
            cache[case.id] = golden.run_case(case)
        return cache[case.id]

    return get


def _environment_note() -> str:
    recorded = MANIFEST.get("environment", {})
    now = golden.environment()
    changed = {k: (recorded.get(k), v) for k, v in now.items() if recorded.get(k) != v}
    if not changed:
        return "same library versions as when the goldens were made"
    return "library versions differ from the goldens': " + ", ".join(
        f"{k} {a} → {b}" for k, (a, b) in changed.items())


def test_goldens_cover_every_sample_query():
    assert CASES, "tests/golden/manifest.json lists no case: run `make golden`"
    expected = {c.id: c for c in golden.sample_cases()}
    have = {c.id: c for c in CASES}
    missing = sorted(set(expected) - set(have))
    stale = sorted(set(have) - set(expected))
    moved = sorted(k for k in set(expected) & set(have) if expected[k] != have[k])
    assert not (missing or stale or moved), (
        f"goldens out of step with sample_maps/*/queries.yaml: missing {missing}, stale {stale}, "
        f"start/goal changed {moved}; run `make golden`")
    for case in CASES:
        assert case.golden(".png").is_file(), case.id
        assert case.golden(".geojson").is_file() != case.golden(".loop.json").is_file(), case.id


@pytest.mark.parametrize("case", CASES, ids=_ids(CASES))
def test_overlay_pixels(case, rendered, tmp_path_factory):
    out = rendered(case)
    assert out.png is not None, f"{case.command}: no PNG written"
    old_bytes = case.golden(".png").read_bytes()
    old, new = golden.decode_png(old_bytes), golden.decode_png(out.png)
    if old.shape == new.shape and np.array_equal(old, new):
        return
    where = tmp_path_factory.mktemp("golden-" + case.map)
    (where / f"{case.query}.png").write_bytes(out.png)
    (where / f"{case.query}.diff.png").write_bytes(golden.encode_png(golden.diff_image(old_bytes, out.png)))
    problems = [p for p in golden.compare_png(old_bytes, out.png) if not p.startswith("bytes")]
    pytest.fail(f"{case.id}: the overlay's pixels changed: {'; '.join(problems)}.\n"
                f"  command: {case.command}\n  new PNG and old | new | diff: {where}\n"
                f"  {_environment_note()}\n  {HOW_TO_FIX}")


@pytest.mark.parametrize("case", CASES, ids=_ids(CASES))
def test_overlay_pixels_from_the_golden_paths(case):
    """The renderer alone: the golden path (or loop) drawn again gives the golden pixels.

    ``test_overlay_pixels`` also depends on the search finding the same path; this one holds
    even where a dependency's last-bit arithmetic breaks a tie between equal-cost paths
    differently (``make test-overlay-versions`` runs it with the oldest and newest versions).
    """
    old = golden.decode_png(case.golden(".png").read_bytes())
    new = golden.decode_png(golden.render_from_golden(case))
    if old.shape == new.shape and np.array_equal(old, new):
        return
    problems = golden.compare_png(case.golden(".png").read_bytes(), golden.render_from_golden(case))
    pytest.fail(f"{case.id}: the golden path drawn again gives other pixels: "
                f"{'; '.join(p for p in problems if not p.startswith('bytes'))}.\n"
                f"  {_environment_note()}\n  {HOW_TO_FIX}")


@pytest.mark.parametrize("case", CASES, ids=_ids(CASES))
def test_overlay_bytes(case, rendered):
    out = rendered(case)
    old_bytes = case.golden(".png").read_bytes()
    if out.png == old_bytes:
        return
    same_pixels = np.array_equal(golden.decode_png(old_bytes), golden.decode_png(out.png)) \
        if out.png else False
    what = ("the pixels are identical: only the PNG encoding differs (zlib)" if same_pixels
            else "the pixels differ too (see test_overlay_pixels)")
    pytest.fail(f"{case.id}: the PNG bytes changed ({len(old_bytes)} → "
                f"{len(out.png or b'')} bytes); {what}.\n  {_environment_note()}\n  {HOW_TO_FIX}")


@pytest.mark.parametrize("case", PLANS, ids=_ids(PLANS))
def test_geojson(case, rendered):
    out = rendered(case)
    assert out.exit_code == 0, f"{case.command}: exit {out.exit_code}: {out.message}"
    old = json.loads(case.golden(".geojson").read_text(encoding="utf-8"))
    new = json.loads(out.geojson)
    problems = golden.compare_json(old, new)
    assert not problems, (f"{case.id}: the GeoJSON changed ({len(problems)} difference(s)):\n  "
                          + "\n  ".join(problems[:12]) + f"\n  {HOW_TO_FIX}")
    # The cost of a path is what its per-unit shares add up to, with the clamped gain, the
    # elevation term of a terrain descent gain and an arc-slope model's own terms.
    for feature in new["features"]:
        props = feature["properties"]
        shares = (sum(u["cost"] for u in props["units"].values()) + props["clamped_gain"]
                  + props["elevation_cost"] + props.get("slope_cost", 0.0))
        assert props["cost"] == pytest.approx(shares, rel=1e-9, abs=1e-9)
        assert props["length"] == pytest.approx(sum(u["length"] for u in props["units"].values()),
                                                rel=1e-9)


@pytest.mark.parametrize("case", LOOPS, ids=_ids(LOOPS))
def test_negative_loop_report(case, rendered):
    out = rendered(case)
    expected = json.loads(case.golden(".loop.json").read_text(encoding="utf-8"))
    assert out.exit_code == expected["exit_code"] == 4, f"{case.command}: {out.message}"
    assert out.geojson is None, "no GeoJSON may be written when the command fails"
    assert out.message == expected["message"], f"{case.id}: the Error: message changed; {HOW_TO_FIX}"
    assert out.loop["cells"] == expected["loop"]["cells"]
    assert out.loop["units"] == expected["loop"]["units"]
    assert out.loop["cost"] == pytest.approx(expected["loop"]["cost"], rel=golden.REL_TOL)
    assert out.loop["cost"] < 0
    assert f"{out.loop['cost']:.6g}" in out.message


def _drifted(value, rel):
    if isinstance(value, float):
        return value * (1 + rel)
    if isinstance(value, dict):
        return {k: _drifted(v, rel) for k, v in value.items()}
    if isinstance(value, list):
        return [_drifted(v, rel) for v in value]
    return value


def test_goldens_hold_with_the_last_digits_of_another_cpu():
    """Another CPU (other SIMD code paths) moved every float of the jacksboro goldens by up to
    3.4e-9 relative: the comparison's tolerance (anisonav.testing.GEOJSON_REL) absorbs it, and
    a change of 1e-6 still fails."""
    for case in PLANS:
        old = json.loads(case.golden(".geojson").read_text(encoding="utf-8"))
        assert golden.compare_json(old, _drifted(old, 3.4e-9)) == [], case.id
        assert golden.compare_json(old, _drifted(old, 1e-6)), case.id
    loop = json.loads(LOOPS[0].golden(".loop.json").read_text(encoding="utf-8"))["loop"]["cost"]
    assert loop * (1 + 3.4e-9) == pytest.approx(loop, rel=golden.REL_TOL)


def test_numpy_takes_the_code_paths_asked_for():
    """``make test-cpu-features`` runs this file with numpy's SIMD extensions that this CPU has
    disabled (``NPY_DISABLE_CPU_FEATURES``, from ``tools/cpu_features.py``): they are off."""
    asked = [f for f in os.environ.get("NPY_DISABLE_CPU_FEATURES", "").replace(" ", ",")
             .split(",") if f]
    if not asked:
        pytest.skip("NPY_DISABLE_CPU_FEATURES is not set (make test-cpu-features sets it)")
    try:
        from numpy._core import _multiarray_umath as umath
    except ImportError:  # numpy 1.x
        from numpy.core import _multiarray_umath as umath
    assert not [f for f in asked if umath.__cpu_features__.get(f)], umath.__cpu_features__


def test_gallery_is_built_from_the_goldens():
    for name, rgb in golden.gallery().items():
        path = golden.GALLERY / name
        assert path.is_file(), f"docs/gallery/{name} missing: run `make golden`"
        assert np.array_equal(golden.decode_png(path.read_bytes()), rgb), \
            f"docs/gallery/{name} is not the composite of the current goldens: run `make golden`"


def test_readme_gallery_shows_the_images_and_the_loop_message():
    readme = (golden.ROOT / "README.md").read_text(encoding="utf-8")
    assert "## Gallery" in readme
    for name in golden.gallery():
        assert f"docs/gallery/{name}" in readme, f"README.md's gallery does not show {name}"
    message = json.loads((golden.GOLDEN / "zigzag" / "a.loop.json").read_text(encoding="utf-8"))["message"]
    assert message in readme, ("README.md's gallery quotes an outdated zig-zag loop message; "
                               "copy it from tests/golden/zigzag/a.loop.json")
