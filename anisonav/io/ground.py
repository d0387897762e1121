"""Moved to :mod:`anisonav.model.geometry` (ground geometry is not input/output); kept so that
``anisonav.io.ground`` imports keep working."""
from ..model.geometry import is_uniform, metres_per_degree, row_jacobians  # noqa: F401
