"""Record the exact searches' corpus: ``python tests/corpus/record_exact.py``.

Run at the commit whose engine is the reference (the numba kernels, before the C++ port); it
writes ``exact.npz`` beside this file: each case's inputs and results (``exact_cases.py``).
"""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

from exact_cases import CASES, case_inputs, run_case  # noqa: E402


def main() -> None:
    stored = {}
    for index, case in enumerate(CASES):
        inputs = case_inputs(index)
        for key, value in inputs.items():
            stored[f"{index}/input/{key}"] = value
        for key, value in run_case(index, inputs).items():
            stored[f"{index}/{key}"] = value
        print(case[0], "done")
    np.savez_compressed(HERE / "exact.npz", **stored)


if __name__ == "__main__":
    main()
