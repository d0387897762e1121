"""Mirebeau's HFM (the ``agd`` package driving the FileHFM executables) as a peer of the eikonal
benches, where it is built: set ``ANISONAV_HFM_BIN`` to the directory holding
``FileHFM_Isotropic2`` and ``FileHFM_Riemann2`` (built from github.com/Mirebeau/
HamiltonFastMarching, ``Interfaces/FileHFM``, with ``-DTestCompilation=TRUE``) and ``pip
install agd``.  Absent either, :func:`available` is False and the benches leave HFM out.

Grids as anisonav's: ``arrayOrdering: RowMajor`` (axis 0 the rows, growing southwards; axis 1
the columns), cell centres on integers, the seed at the start cell's centre.  Two settings: the
second-order scheme as it comes (``order: 2``) and with source factoring over the whole domain
(``factoringRadius: -1``), HFM's most accurate.
"""
from __future__ import annotations

import os

import numpy as np

ENV = "ANISONAV_HFM_BIN"
SETTINGS = {"HFM order 2": {"order": 2},
            "HFM order 2, factored": {"order": 2, "factoringRadius": -1,
                                      "factoringPointChoice": "Key"}}


def _binaries():
    path = os.environ.get(ENV)
    if not path or not all(os.path.isfile(os.path.join(path, f"FileHFM_{m}"))
                           for m in ("Isotropic2", "Riemann2")):
        return None
    return path


def available() -> bool:
    if _binaries() is None:
        return False
    try:
        import agd  # noqa: F401
    except ImportError:
        return False
    return True


def _run(shape, start, setting, **model) -> np.ndarray:
    from agd import Eikonal
    from agd.Eikonal import LibraryCall

    LibraryCall.binary_dir["FileHFM"] = _binaries()
    params = {"arrayOrdering": "RowMajor", "seeds": [list(map(float, start))],
              "exportValues": 1, "verbosity": 0, **SETTINGS[setting], **model}
    hfm = Eikonal.dictIn(params)
    hfm.SetRect(sides=[[-0.5, shape[0] - 0.5], [-0.5, shape[1] - 0.5]], dims=list(shape))
    return np.asarray(hfm.Run()["values"], dtype=float)


def isotropic(cost, start, setting) -> np.ndarray:
    """Travel times of a per-cell isotropic cost (an array or a number with ``shape``)."""
    cost = np.asarray(cost, dtype=float)
    return _run(cost.shape, start, setting, model="Isotropic2", cost=cost)


def riemann(matrix_en, shape, start, setting) -> np.ndarray:
    """Travel times of a uniform Riemannian cost ``sqrt(gᵀ A g)``, ``A`` (2, 2) in ground
    (east, north) coordinates, on a grid of unit cells."""
    from agd import Metrics

    p = np.array([[0.0, 1.0], [-1.0, 0.0]])  # (row, col) step → (east, north)
    m = p.T @ np.asarray(matrix_en, dtype=float) @ p
    metric = Metrics.Riemann(m[:, :, None, None] * np.ones((1, 1, *shape)))
    return _run(shape, start, setting, model="Riemann2", metric=metric)
