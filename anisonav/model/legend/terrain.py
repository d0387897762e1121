"""The top-level terrain keys: ``rasters:`` (auxiliary rasters) and ``terrain:`` (DEM, gain)."""
from __future__ import annotations

import yaml

from .fields import to_gain, to_text
from .keys import TERRAIN_KEYS
from .types import RasterRef, Terrain
from .yamlnodes import (
    Invalid,
    Problems,
    describe,
    key_text,
    line_of,
    node_fields,
    node_pairs,
    safe_construct,
)


def read_rasters(fields, problems: Problems, loader) -> tuple[RasterRef, ...] | None:
    """``rasters: {name: path}``; None if the block has problems (all recorded)."""
    if "rasters" not in fields:
        return ()
    key_node, node = fields["rasters"]
    if not isinstance(node, yaml.MappingNode):
        problems.add(key_node, "legend", "'rasters' must be a mapping of raster names to paths "
                     f"(rasters: {{furrows: furrows.tif}}), got "
                     f"{describe(safe_construct(node, loader))}")
        return None
    start = len(problems.items)
    bad_merges = []
    pairs = node_pairs(node, bad_merges)
    for merge in bad_merges:
        problems.add(merge, "rasters", "'<<' must merge mappings ('*anchor's of mappings)")
    refs, lines = [], {}
    for name_node, path_node in pairs:
        name = key_text(name_node)
        if not isinstance(name_node, yaml.ScalarNode) or not name.strip():
            problems.add(name_node, "rasters", "a raster name must be a non-empty string")
        elif name in lines:
            problems.add(name_node, "rasters", f"{name!r} is given twice (line {lines[name]}); "
                         "give it once")
        else:
            lines[name] = line_of(name_node)
            try:
                refs.append(RasterRef(name, to_text(path_node, loader), line_of(name_node)))
            except Invalid as err:
                problems.add(err.node or path_node, "rasters", f"{name!r} path {err}")
    return tuple(refs) if len(problems.items) == start else None


def read_terrain(fields, problems: Problems, loader) -> tuple[Terrain | None, bool]:
    """``terrain: {dem, gain_per_metre_of_descent}`` and whether it is valid (or absent)."""
    if "terrain" not in fields:
        return None, True
    key_node, node = fields["terrain"]
    if not isinstance(node, yaml.MappingNode):
        problems.add(key_node, "legend", "'terrain' must be a mapping (terrain: {dem: PATH, "
                     "gain_per_metre_of_descent: k}), got "
                     f"{describe(safe_construct(node, loader))}")
        return None, False
    start = len(problems.items)
    bad_merges = []
    found = node_fields(node_pairs(node, bad_merges), bad_merges, TERRAIN_KEYS, "terrain", problems)
    values = {}
    for key, convert in (("dem", to_text), ("gain_per_metre_of_descent", to_gain)):
        if key in found:
            try:
                values[key] = convert(found[key][1], loader)
            except Invalid as err:
                problems.add(err.node or found[key][0], "terrain", f"{key} {err}")
    gain = values.get("gain_per_metre_of_descent", 0.0)
    if gain > 0 and "dem" not in found:
        problems.add(found["gain_per_metre_of_descent"][0], "terrain",
                     "gain_per_metre_of_descent needs the DEM: add 'dem: PATH' to 'terrain:'")
    if len(problems.items) != start:
        return None, False
    return Terrain(values.get("dem"), gain, line_of(key_node)), True
