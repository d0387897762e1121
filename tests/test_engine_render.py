"""The C++ rasteriser (anisonav._engine's render_* kernels) against the recorded corpus.

``tests/corpus/render.npz`` holds what the numba kernels drew before the port
(``tests/corpus/record_render.py``): coverage masks (float64, compared to 1e-12 relative, found
equal to the last bit), canvases, masks and presence (compared exactly).
"""
from __future__ import annotations

import os
import sys

import numpy as np
import pytest

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "corpus"))

import record_render as corpus  # noqa: E402

from anisonav import _engine  # noqa: E402


@pytest.fixture(scope="module")
def recorded():
    with np.load(corpus.CORPUS) as data:
        return {key: data[key] for key in data.files}


def inputs_of(recorded, name, template):
    """The stored inputs of case ``name``, shaped like the generator's ``template``."""
    out = {}
    for key, value in template.items():
        if isinstance(value, list) and value and isinstance(value[0], tuple):
            out[key] = [(recorded[f"{name}/in/{key}/{i}/x"], recorded[f"{name}/in/{key}/{i}/y"])
                        for i in range(len(value))]
        else:
            stored = recorded[f"{name}/in/{key}"]
            out[key] = stored.item() if stored.ndim == 0 else stored
    return out


def assert_same(name, got, recorded):
    for key, value in got.items():
        expected = recorded[f"{name}/out/{key}"]
        value = np.asarray(value)
        assert value.shape == expected.shape, (name, key)
        if value.dtype.kind == "f":
            np.testing.assert_allclose(value, expected, rtol=1e-12, atol=0, err_msg=f"{name} {key}")
        else:
            assert value.dtype == expected.dtype, (name, key)
            mismatch = np.argwhere(value != expected)
            assert not len(mismatch), f"{name} {key}: {len(mismatch)} differ, first {mismatch[:3]}"


@pytest.mark.parametrize("name, template, draw", corpus.cases(), ids=lambda v: v if isinstance(v, str) else "")
def test_primitives_draw_the_recorded_pixels(recorded, name, template, draw):
    assert_same(name, draw(inputs_of(recorded, name, template)), recorded)


@pytest.mark.parametrize("k, view", list(enumerate(corpus.SAMPLE_VIEWS)))
def test_sample_maps_paint_the_recorded_scenes(recorded, k, view):
    name, max_size, rotation = view
    assert_same(f"sample/{k}", corpus.draw_sample(name, max_size, rotation, k), recorded)


@pytest.mark.parametrize("k, view", list(enumerate(corpus.LABEL_VIEWS)))
def test_label_rasters_paint_the_recorded_scenes(recorded, k, view):
    assert_same(f"labels/{k}", corpus.draw_labels(*view, k), recorded)


@pytest.mark.parametrize("k, name", list(enumerate(("hillside-gain", "zigzag-gain", "countryside"))))
def test_whole_overlays_are_the_recorded_pictures(recorded, k, name):
    assert_same(f"overlay/{k}", corpus.draw_overlay(name, 100 + k), recorded)


def test_coverage_masks_are_equal_to_the_last_bit(recorded):
    """The port keeps numba's operations in order: not merely close, equal."""
    for name, template, draw in corpus.cases():
        if name.startswith(("stroke", "polygon")):
            got = draw(inputs_of(recorded, name, template))
            for key, value in got.items():
                assert np.array_equal(value, recorded[f"{name}/out/{key}"]), (name, key)


def test_wrong_dtypes_are_type_errors_naming_the_argument():
    cov = np.zeros((4, 4))
    xs = np.array([0.0, 3.0])
    with pytest.raises(TypeError, match="cov"):
        _engine.render_stroke(cov.astype(np.float32), xs, xs, 1.0)
    with pytest.raises(TypeError, match="ys"):
        _engine.render_polygon(cov, xs, xs.astype(np.int64), 2)
    with pytest.raises(TypeError, match="canvas"):
        _engine.render_blend(np.zeros((4, 4, 3), np.int16), cov, np.zeros(3, np.int64), 255.0)
    with pytest.raises(TypeError, match="index"):
        _engine.render_present(np.zeros((2, 2), np.float64), np.zeros(3, np.bool_))


def test_out_of_range_classes_are_an_index_error():
    with pytest.raises(IndexError):
        _engine.render_present(np.array([[0, 5]], np.uint8), np.zeros(3, np.bool_))


def test_read_only_and_broadcast_inputs_are_read_in_place():
    """The cell painter takes numpy's broadcast views (read-only, zero strides) as they are."""
    index = np.array([[0, 1], [1, 0]], dtype=np.uint8)
    index.flags.writeable = False
    seen = np.zeros(3, np.bool_)
    _engine.render_present(index, seen)
    assert seen.tolist() == [True, True, False]
    rows = np.broadcast_to(np.array([0, 0, 1, 1])[:, None], (4, 4))
    cols = np.broadcast_to(np.array([0, 0, 1, 1])[None, :], (4, 4))
    inside = np.broadcast_to(np.True_, (4, 4))
    palette = np.array([[10, 20, 30], [200, 100, 50], [0, 0, 0]], dtype=np.int64)
    flags = np.zeros(3, np.bool_)
    out, mask = np.zeros((4, 4, 3), np.uint8), np.zeros((4, 4), np.bool_)
    _engine.render_paint_cells(out, mask, index, rows, cols, inside, palette, flags, flags,
                               np.zeros(3, np.int64), False, None, 1)
    assert mask.all()
    assert np.array_equal(out, palette[index[rows, cols]].astype(np.uint8))
