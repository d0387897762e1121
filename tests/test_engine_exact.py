"""The compiled exact searches reproduce the recorded corpus (tests/corpus/exact_cases.py).

The corpus was recorded with the reference engine (numba, before the C++ port) on maps that
take every arc-cost variant, queue and option of the exact searches.  Floats agree to 1e-12
relative; parents, settled counts, loops and allocations exactly.
"""
from __future__ import annotations

import sys
from pathlib import Path

import pytest

CORPUS = Path(__file__).parent / "corpus"
sys.path.insert(0, str(CORPUS))

from exact_cases import CASES, run_case  # noqa: E402
from store import assert_arrays_match, load_corpus, stored_case  # noqa: E402

RTOL = 1e-12


@pytest.fixture(scope="module")
def corpus():
    return load_corpus("exact")


@pytest.mark.parametrize("index", range(len(CASES)), ids=[c[0] for c in CASES])
def test_exact_searches_match_the_corpus(corpus, index):
    inputs, expected = stored_case(corpus, index)
    assert expected, "the corpus has no results for this case"
    got = run_case(index, inputs)
    assert sorted(got) == sorted(expected)
    for key, want in expected.items():
        assert_arrays_match(key, got[key], want, RTOL)


def test_the_corpus_covers_every_variant_and_queue(corpus):
    """Every (rule, pricing, slope model) the searches take, and every queue, is in the corpus."""
    kinds = {(c[1], c[5]) for c in CASES}
    assert {("labels", "segment"), ("labels", "origin"), ("terrain", "segment"),
            ("terrain", "origin"), ("friction", "segment"), ("friction", "origin"), ("slope", "segment"), ("slope", "origin")} <= kinds
    keys = {k.partition("/")[2] for k in corpus}
    assert {"heap-astar-dist", "buckets-astar-dist", "heap-capped-dist", "buckets-multi-dist",
            "lc-dist", "account-shares", "allocation"} <= keys
    loops = [int(corpus[f"{i}/lc-loop"][0]) for i in range(len(CASES))]
    assert any(u >= 0 for u in loops) and any(u < 0 for u in loops)
