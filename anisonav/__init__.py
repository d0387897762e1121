"""anisonav: least-cost paths over terrain with direction-dependent (weak and strong) costs.

The Python API the command line is built on::

    from anisonav import load_legend, compile_field, plan, cost_to_go
"""
from __future__ import annotations

__version__ = "0.1.0"

from ._mplconfig import ensure_mpl_config  # noqa: E402

ensure_mpl_config()  # before anything imports matplotlib

from .errors import (  # noqa: E402
    AnisonavError, InputError, LegendError, NegativeLoopError, UnreachableError,
)
from .field import Field, compile_field  # noqa: E402
from .model.legend import Legend, Unit, load_legend, parse_legend  # noqa: E402
from .search.api import Planner, cost_to_go, find_negative_loop, plan  # noqa: E402
from . import batch  # noqa: E402 - a callable package: anisonav.batch(jobs, ...)

__all__ = [
    "AnisonavError", "InputError", "LegendError", "NegativeLoopError", "UnreachableError",
    "Field", "compile_field", "Legend", "Unit", "load_legend", "parse_legend",
    "Planner", "cost_to_go", "find_negative_loop", "plan", "batch", "__version__",
]
