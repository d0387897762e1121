"""The names of the legend format: its keywords and the keys allowed at each level."""
from __future__ import annotations

from ..tensors import ISOTROPIC, STRONG, WEAK

IMPASSABLE = "impassable"
MIXED = "mixed"
ANISOTROPIES = (ISOTROPIC, WEAK, STRONG, MIXED)
#: Azimuths derived from the DEM: the gradient's direction and its opposite.
UPHILL, DOWNHILL = "uphill", "downhill"
#: Slope functions known to ``eigenvalues: {function: NAME}``.
SLOPE_FUNCTIONS = ("tobler",)

# One shared NaN object: tuples compare items by identity first, so two impassable units parsed
# from the same text compare (and hash) equal.
NAN = float("nan")
TOP_KEYS = ("units", "nodata", "rasters", "terrain", "slope_model", "classify", "$schema")
UNIT_KEYS = (
    "value", "name", "colour", "anisotropy", "eigenvalues", "eigenvalue", "costs", "cost",
    "azimuth", "impassable", "description", "max_slope", "weak", "strong",
)
ALIASES = {"color": "colour"}
# The keys that describe a cost model, which an impassable unit must not have.
MODEL_KEYS = ("anisotropy", "eigenvalues", "eigenvalue", "costs", "cost", "azimuth",
               "max_slope", "weak", "strong")
COMPONENT_KEYS = ("eigenvalues", "costs", "azimuth")  # of a mixed unit's weak:/strong: blocks
TERRAIN_KEYS = ("dem", "gain_per_metre_of_descent")
#: Arc-slope cost models of ``slope_model: {model: NAME}`` and the keys of that block.
ARC_SLOPE_MODELS = ("r.walk", "tobler", "vertical_factor")
SLOPE_MODEL_KEYS = ("model", "walk_coeff", "slope_factor", "lambda", "table", "surface_distance")
TABLE_KEYS = ("slope_table",)
FUNCTION_KEYS = ("function", "flat_cost")
