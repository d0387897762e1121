"""Record the goal-directed A* corpus: ``python tests/corpus/record_astar.py``.

Run at the commit whose engine is the reference (the numba kernels, before the C++ port); it
writes ``astar.npz`` beside this file: each case's inputs and results (``astar_cases.py``).
"""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

from astar_cases import CASES, astar_inputs, run_astar_case  # noqa: E402


def main() -> None:
    stored = {}
    for index, case in enumerate(CASES):
        inputs = astar_inputs(index)
        for key, value in inputs.items():
            stored[f"{index}/input/{key}"] = value
        for key, value in run_astar_case(index, inputs).items():
            stored[f"{index}/{key}"] = value
        print(case[0], "done")
    np.savez_compressed(HERE / "astar.npz", **stored)


if __name__ == "__main__":
    main()
