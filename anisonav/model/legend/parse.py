"""The whole legend: a file or text → :class:`Legend`, or every problem raised at once."""
from __future__ import annotations

import os

import yaml

from ...errors import InputError, LegendError
from .arcslope import read_slope_model
from .classify import read_classify
from .keys import IMPASSABLE, TOP_KEYS
from .reader import Env
from .terrain import read_rasters, read_terrain
from .types import Legend, Unit
from .units import read_unit
from .yamlnodes import (
    Invalid,
    Problems,
    compose,
    construct,
    describe,
    node_fields,
    node_pairs,
    safe_construct,
    suggest,
)

#: The largest legend file read: a legend is a few kilobytes; this bounds what a wrong path
#: (``-l /dev/zero``, a raster, a log) can make anisonav read and hold.
MAX_LEGEND_BYTES = 16 << 20


def load_legend(path) -> Legend:
    """Read and validate a legend file.

    Parameters
    ----------
    path : str or os.PathLike

    Raises
    ------
    InputError
        The file cannot be read.
    LegendError
        The file is not a valid legend; every problem is listed.
    """
    source = os.fspath(path)
    try:
        with open(source, "rb") as handle:
            if os.path.isdir(source):
                raise IsADirectoryError(21, "is a directory")
            chunks, size = [], 0
            while size <= MAX_LEGEND_BYTES:  # in blocks: a signal ends even an endless file
                block = handle.read(1 << 20)
                if not block:
                    break
                chunks.append(block)
                size += len(block)
            data = b"".join(chunks)
    except OSError as err:
        raise InputError(f"{source}: cannot read the legend: {err.strerror or err}") from None
    if len(data) > MAX_LEGEND_BYTES:
        raise InputError(f"{source}: not a legend: more than {MAX_LEGEND_BYTES >> 20} MB (a "
                         "legend is a small YAML text file)")
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as err:
        line = data.count(b"\n", 0, err.start) + 1
        raise LegendError([
            f"{source}:{line}: legend: not a UTF-8 text file (byte 0x{data[err.start]:02x} at "
            f"offset {err.start}); a legend is a YAML text file"
        ]) from None
    return parse_legend(text, source)


def parse_legend(text: str, source: str = "<string>") -> Legend:
    """Validate legend YAML text.

    Parameters
    ----------
    text : str
        The YAML document.
    source : str
        Name used in the messages (a file path).

    Raises
    ------
    LegendError
        Every problem found, each ``source:line: unit: what is wrong``.
    """
    problems = Problems(source)
    deep = _too_deep(text) if isinstance(text, str) else None
    if deep is not None:
        problems.add(deep, "legend", f"nested more than {MAX_DEPTH} levels deep: not a legend "
                     "(a legend's units are a list of mappings)")
        problems.raise_if_any()
    try:
        root = compose(text, problems)
        legend = None if problems.items else _read_legend(root, problems)
    except RecursionError:  # nesting the scan above could not see (aliases)
        problems.add(deep or 1, "legend", "nested too deeply: not a legend")
    problems.raise_if_any()
    return legend


#: Deeper nesting than any legend needs (a few levels): refused before YAML recurses into it.
MAX_DEPTH = 100


def _too_deep(text: str, limit: int = MAX_DEPTH) -> int | None:
    """The line where the YAML's nesting (flow brackets, plus block indentation) first goes
    deeper than ``limit``, or None.  A scan of the text, without recursion; quoted strings and
    comments are skipped."""
    depth = 0
    line = 1
    quote = None
    comment = False
    indent, at_start = 0, True
    for ch in text:
        if ch == "\n":
            if at_start and quote is None and depth == 0 and indent // 2 > limit:
                return line
            line += 1
            comment, at_start, indent = False, True, 0  # quoted scalars may span lines
            continue
        if at_start:
            if ch == " " or ch == "-":
                indent += 1
                continue
            at_start = False
            if depth == 0 and indent // 2 > limit:
                return line
        if comment:
            continue
        if quote is not None:
            if ch == quote:
                quote = None
            continue
        if ch in "'\"":
            quote = ch
        elif ch == "#":
            comment = True
        elif ch in "[{":
            depth += 1
            if depth + indent // 2 > limit:
                return line
        elif ch in "]}":
            depth = max(0, depth - 1)
    return None


def _read_legend(root, problems: Problems) -> Legend | None:
    loader = yaml.SafeLoader("")  # only its constructor is used: nodes → safe Python values
    if root is None:
        problems.add(1, "legend", "the legend is empty; it needs a 'units:' list")
        return None
    if not isinstance(root, yaml.MappingNode):
        problems.add(root, "legend", "must be a mapping with a 'units:' list, got "
                     f"{describe(safe_construct(root, loader))}")
        return None
    bad_merges = []
    fields = node_fields(node_pairs(root, bad_merges), bad_merges, TOP_KEYS, "legend", problems)
    seen = {"value": {}, "name": {}}  # of every unit with a usable value / name, valid or not
    rasters = read_rasters(fields, problems, loader)
    terrain, terrain_ok = read_terrain(fields, problems, loader)
    env = Env(None if rasters is None else {ref.name: ref.line for ref in rasters},
               (terrain is not None and terrain.dem is not None) if terrain_ok else None)
    slope_model, slope_ok = read_slope_model(fields, problems, loader)
    units = _read_units(fields, root, problems, loader, seen, env)
    nodata = _read_nodata(fields, units is not None, seen, problems, loader)
    classify, classify_ok = read_classify(fields, problems, loader, units,
                                          [ref.name for ref in rasters or ()], seen["name"])
    if units is None or nodata is None or rasters is None or not terrain_ok or not slope_ok \
            or not classify_ok:
        return None
    return Legend(tuple(units), nodata, problems.source, rasters, terrain, slope_model,
                  classify)


def _read_units(fields, root, problems: Problems, loader, seen: dict,
                env: Env | None = None) -> list[Unit] | None:
    if "units" not in fields:
        problems.add(root, "legend", "missing 'units' (the list of ground units)")
        return None
    key_node, node = fields["units"]
    if not isinstance(node, yaml.SequenceNode) or not node.value:
        got = "an empty list" if isinstance(node, yaml.SequenceNode) else \
            describe(safe_construct(node, loader))
        problems.add(key_node, "legend", f"'units' must be a non-empty list of units, got {got}")
        return None
    units = [read_unit(item, index, problems, loader, seen, env)
             for index, item in enumerate(node.value, start=1)]
    return [unit for unit in units if unit is not None]


def _read_nodata(fields, have_units: bool, seen: dict, problems: Problems, loader) -> str | None:
    """The ``nodata`` unit name; checked against the names of ``seen`` units (valid or not)."""
    if "nodata" not in fields:
        return IMPASSABLE
    key_node, node = fields["nodata"]
    try:
        value = construct(node, loader)
    except Invalid as err:
        problems.add(key_node, "legend", f"nodata {err}")
        return None
    names = seen["name"]
    if value == IMPASSABLE or (isinstance(value, str) and value in names) or not have_units:
        return value  # without units there is nothing to check the name against
    if type(value) is int and value in seen["value"]:
        hint = f" (did you mean {seen['value'][value][0]!r}, the unit with value {value}?)"
    else:
        hint = suggest(value, list(names) + [IMPASSABLE])
    problems.add(key_node, "legend",
                 f"nodata must be 'impassable' or the name of a unit, got {describe(value)}{hint}")
    return None
