"""The application layer: a :class:`~anisonav.query.Query` run to an outcome, and written.

``anisonav plan``, ``check``, ``compile`` and every batch unit go through these steps, which is
what makes a batch job's outputs the same bytes as ``anisonav plan``'s for the same query:

* :mod:`.inputs` — the legend, the raster and the field of a query; its points located and
  checked (:func:`load_inputs`, :func:`compile_raster`, :func:`locate_points`);
* :mod:`.run` — :func:`plan`: a query to an :class:`Outcome` (paths, or the negative loop that
  prevents them, and the cost-to-go field when an output needs it);
* :mod:`.outputs` — an outcome's outputs as bytes or arrays (:func:`outputs`), written all or
  none (:func:`write`);
* :mod:`.messages` — the user-facing words for a negative loop.

Examples
--------
>>> from anisonav.query import Points, Query
>>> query = Query("sample_maps/hillside/hillside.tif", "sample_maps/hillside/legend.yaml",
...               Points("10,70", ("70,10",), coords="pixel"))
>>> outcome = plan(query)                                         # doctest: +SKIP
>>> write(outputs(outcome), outcome.raster)                       # doctest: +SKIP
"""
from __future__ import annotations

from .inputs import check_passable, compile_raster, load_inputs, locate_points
from .messages import loop_message, summary
from .outputs import (
    Output,
    direction_bands,
    geojson_text,
    loop_png,
    outputs,
    overlay_png,
    overlay_tif,
    write,
)
from .run import Outcome, Prepared, locate, locate_all, plan, prepare, search, tensor_field

__all__ = [
    "load_inputs", "compile_raster", "locate_points", "check_passable", "loop_message", "summary",
    "Output", "outputs", "write", "geojson_text", "overlay_png", "loop_png", "overlay_tif",
    "direction_bands",
    "Outcome", "Prepared", "plan", "prepare", "locate", "locate_all", "search", "tensor_field",
]
