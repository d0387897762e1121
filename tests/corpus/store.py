"""The stored corpora: ``{index}/input/{name}`` arrays (a case's inputs) and ``{index}/{name}``
arrays (its recorded results) in one ``.npz`` per part of the engine."""
from __future__ import annotations

from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent


def load_corpus(name: str) -> dict:
    """Every array of ``tests/corpus/{name}.npz``, read into memory."""
    with np.load(HERE / f"{name}.npz") as stored:
        return {key: stored[key] for key in stored.files}


def stored_case(corpus: dict, index: int) -> tuple[dict, dict]:
    """``(inputs, results)`` of case ``index``."""
    inputs, results = {}, {}
    for key, value in corpus.items():
        head, _, rest = key.partition("/")
        if int(head) != index:
            continue
        if rest.startswith("input/"):
            inputs[rest[len("input/"):]] = value
        else:
            results[rest] = value
    return inputs, results


def assert_arrays_match(key: str, have, want, rtol: float) -> None:
    """One recorded result reproduced: floats to ``rtol`` (of the largest finite value, at
    least 1, in absolute terms too) with their infinities in place, everything else exactly."""
    have = np.asarray(have)
    if want.dtype.kind == "f":
        assert np.array_equal(np.isinf(have), np.isinf(want)), key
        finite = np.isfinite(want)
        scale = max(1.0, float(np.abs(want[finite]).max())) if finite.any() else 1.0
        np.testing.assert_allclose(have[finite], want[finite], rtol=rtol, atol=rtol * scale,
                                   err_msg=key)
    else:
        np.testing.assert_array_equal(have, want, err_msg=key)
