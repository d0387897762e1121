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
