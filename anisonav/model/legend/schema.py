"""The JSON Schema of the legend format (``anisonav/model/legend.schema.json``)."""
from __future__ import annotations

import json
from functools import lru_cache
from importlib import resources


@lru_cache(maxsize=None)
def _schema_text() -> str:
    # The file stays in anisonav/model/ (package-data ``model/*.json``), beside this package.
    model = __package__.rpartition(".")[0]
    return resources.files(model).joinpath("legend.schema.json").read_text("utf-8")


def legend_schema() -> dict:
    """The JSON Schema (draft 2020-12) of the legend format, for editors and other tools.

    The schema checks the shape of a legend; :func:`parse_legend` is the authority (it also checks
    colour names, duplicates, ``nodata`` and negative loops).
    """
    return json.loads(_schema_text())
