"""The compiled goal-directed A* reproduces the recorded corpus (tests/corpus/astar_cases.py).

The corpus was recorded with the reference engine (numba, before the C++ port): coarse grids,
portal distances on both queues, side tables, every cell's bound, corridor sums, fast-path
masks, prefetched bounds and the bounded A* on the heap (exact and weighted) and on the bucket
ring, with and without a corridor.  Floats agree to 1e-12 relative; parents, settled counts,
masks and block orders exactly.
"""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

CORPUS = Path(__file__).parent / "corpus"
sys.path.insert(0, str(CORPUS))

from astar_cases import CASES, run_astar_case  # noqa: E402
from store import assert_arrays_match, load_corpus, stored_case  # noqa: E402

RTOL = 1e-12


@pytest.fixture(scope="module")
def corpus():
    return load_corpus("astar")


@pytest.mark.parametrize("index", range(len(CASES)), ids=[c[0] for c in CASES])
def test_goal_directed_search_matches_the_corpus(corpus, index):
    inputs, expected = stored_case(corpus, index)
    assert expected, "the corpus has no results for this case"
    got = run_astar_case(index, inputs)
    assert sorted(got) == sorted(expected)
    for key, want in expected.items():
        have = np.asarray(got[key])
        assert have.shape == want.shape, key
        if want.dtype.kind == "f":
            assert np.array_equal(np.isnan(have), np.isnan(want)), key
        assert_arrays_match(key, have, want, RTOL)


def test_the_corpus_covers_both_queues_corridors_and_the_fast_path(corpus):
    cases = range(len(CASES))
    assert any(corpus[f"{i}/queue"][1] > 0 for i in cases)  # the bucket ring
    assert any(corpus[f"{i}/queue"][1] == 0 for i in cases)  # the heap alone
    assert any(corpus[f"{i}/search/corridor/stats"][2] < 1 for i in cases)  # a corridor cut
    assert any(corpus[f"{i}/fast/bits"].any() for i in cases)  # uniform cells
    assert any(f"{i}/run/buckets-fast/cut/dist" in corpus for i in cases)
