"""Choices the command line makes for its own process before any kernel is loaded.

The library never changes them: they concern what the ``anisonav`` process alone runs.
"""
from __future__ import annotations

#: True in the ``anisonav`` command's process.  numba then loads without probing scipy's BLAS
#: (see :mod:`anisonav._jit`): none of anisonav's kernels uses BLAS, and the probe imports
#: ``scipy.linalg``, 0.15 s of a plan's start-up where scipy is installed.
COMMAND_LINE = False
