"""The compiled eikonal kernels reproduce the corpus recorded with the numba ones.

``tests/corpus/eikonal.npz`` holds, for every case of ``tests/corpus/record_eikonal.py`` (sample
maps, random per-unit and terrain maps covering every variant of the march), what the group's
public functions returned with numba: fields, upwind edges and parameters, counts, directions,
traced paths and their costs, tables.  They are recomputed here through the same functions,
now served by ``anisonav._engine``: floats agree to ``rtol = 1e-12`` (+inf where +inf),
integers, booleans and edge codes exactly.
"""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent / "corpus"))
import record_eikonal  # noqa: E402

RTOL = 1e-12


@pytest.fixture(scope="module")
def corpus():
    with np.load(record_eikonal.CORPUS) as data:
        return {key: data[key] for key in data.files}


@pytest.fixture(scope="module")
def cases():
    return {name: rest for name, *rest in record_eikonal.cases()}


def recorded(corpus, name):
    prefix = f"{name}/"
    return {key[len(prefix):]: value for key, value in corpus.items() if key.startswith(prefix)}


def assert_same(key, got, want):
    got = np.asarray(got)
    assert got.shape == want.shape, key
    if want.dtype.kind == "f":
        assert got.dtype.kind == "f", key
        np.testing.assert_array_equal(np.isinf(got), np.isinf(want), err_msg=key)
        finite = np.isfinite(want)
        np.testing.assert_allclose(got[finite], want[finite], rtol=RTOL, atol=0, err_msg=key)
    else:
        np.testing.assert_array_equal(got, want, err_msg=key)


NAMES = record_eikonal.case_names()


@pytest.mark.parametrize("name", NAMES)
def test_the_engine_reproduces_the_numba_corpus(name, corpus, cases):
    field, options, start, goals = cases[name]
    want = recorded(corpus, name)
    got = record_eikonal.outputs(field, options, start, goals)
    assert set(got) == set(want)
    for key, value in want.items():
        assert_same(key, got[key], value)


def test_the_corpus_covers_every_variant_of_the_march(corpus):
    def flags(key):
        return {name: bool(corpus[f"{name}/{key}"]) for name in NAMES
                if f"{name}/{key}" in corpus}

    ring = {name: int(corpus[f"{name}/ring"]) > 0 for name in flags("reopen")}
    assert any(flags("reopen").values())                     # reopened cells, on the heap
    assert any(ring.values()) and any(f"{n}/heap_dist" in corpus for n in NAMES)
    assert any(int(corpus[f"{n}/half_cells"]) > 0 for n in ring)  # per-cell 16/32 polygons
    assert any(corpus[f"{n}/guess"].shape[-1] > 1 for n in ring if f"{n}/guess" in corpus)
    assert not all(flags("usable").values())                 # a field the solver declines


def test_a_wrong_dtype_is_a_type_error_naming_the_argument():
    from anisonav import _engine

    with pytest.raises(TypeError, match="out"):
        _engine.eikonal_interior_cells(np.zeros((3, 3), np.uint8), np.ones(1, bool), 1,
                                       np.zeros((3, 3), np.int32))
