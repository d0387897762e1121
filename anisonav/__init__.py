"""anisonav: least-cost paths over terrain with direction-dependent (weak and strong) costs.

The Python API the command line is built on::

    from anisonav import load_legend, compile_field, plan, cost_to_go

Names are imported when first used (PEP 562), so that ``import anisonav`` and the command
line's start-up load rasterio, matplotlib or the compiled engine only when a command needs them.
"""
from __future__ import annotations

import importlib

from ._mplconfig import ensure_mpl_config  # noqa: E402

ensure_mpl_config()  # before anything imports matplotlib

from .errors import (  # noqa: E402
    AnisonavError,
    InputError,
    LegendError,
    NegativeLoopError,
    UnreachableError,
)

#: Public name → the module that defines it.
_LAZY = {
    "Field": ".field", "compile_field": ".field",
    "Legend": ".model.legend", "Unit": ".model.legend", "load_legend": ".model.legend",
    "parse_legend": ".model.legend",
    "Planner": ".search.api", "cost_to_go": ".search.api", "find_negative_loop": ".search.api",
    "plan": ".search.api",
    "Query": ".query", "Points": ".query", "SearchOptions": ".query", "OutputOptions": ".query",
    "TerrainInputs": ".query",
}

__all__ = [
    "AnisonavError", "InputError", "LegendError", "NegativeLoopError", "UnreachableError",
    *_LAZY, "batch", "app", "__version__",
]


def _version() -> str:
    """The one version source is pyproject.toml, read through the installed metadata."""
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("anisonav")
    except PackageNotFoundError:  # pragma: no cover - a source tree that is not installed
        return "0+unknown"


def __getattr__(name):
    if name == "__version__":
        value = _version()
    elif name in _LAZY:
        value = getattr(importlib.import_module(_LAZY[name], __name__), name)
    elif name in ("batch", "app"):  # anisonav.batch is a callable package: anisonav.batch(...)
        value = importlib.import_module(f".{name}", __name__)
    else:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    globals()[name] = value
    return value


def __dir__():
    return sorted(set(globals()) | set(__all__))
