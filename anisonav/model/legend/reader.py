"""Reading the fields of one unit mapping, each problem recorded under the unit's label."""
from __future__ import annotations

from typing import NamedTuple

import yaml

from .fields import to_text
from .keys import ALIASES, UNIT_KEYS
from .yamlnodes import Invalid, Problems, node_fields, node_pairs


def _unit_label(pairs, index: int, loader) -> str:
    """The unit's name if it has a usable one (so that every message names it), else 'unit #i'."""
    for key_node, value_node in pairs:
        if key_node.value == "name" and isinstance(value_node, yaml.ScalarNode):
            try:
                return to_text(value_node, loader)
            except Invalid:
                break
    return f"unit #{index}"


class UnitReader:
    """Reads the fields of one unit mapping, recording each problem under the unit's label."""

    def __init__(self, node, index: int, problems: Problems, loader, env=None, *,
                 allowed=UNIT_KEYS, who: str | None = None):
        self.node = node
        self.problems = problems
        self.loader = loader
        self.env = env if env is not None else Env()
        self.start = len(problems.items)
        bad_merges = []
        pairs = node_pairs(node, bad_merges)
        self.who = who or _unit_label(pairs, index, loader)
        aliases = ALIASES if allowed is UNIT_KEYS else None
        self.fields = node_fields(pairs, bad_merges, allowed, self.who, problems, aliases)

    def __contains__(self, key) -> bool:
        return key in self.fields

    @property
    def ok(self) -> bool:
        return len(self.problems.items) == self.start

    def problem(self, key, what: str) -> None:
        """Record a problem at ``key``'s line (the unit's line if the key is absent)."""
        where = self.fields[key][0] if key in self.fields else self.node
        self.problems.add(where, self.who, what)

    def get(self, key, convert, default=None):
        """The converted value of ``key``, ``default`` if absent, None if refused."""
        if key not in self.fields:
            return default
        key_node, value_node = self.fields[key]
        try:
            return convert(value_node, self.loader)
        except Invalid as err:
            label = self.fields[key][0].value
            self.problems.add(err.node or key_node, self.who, f"{label} {err}")
            return None

    def require(self, key, convert, hint: str = ""):
        if key not in self.fields:
            self.problem(key, f"missing {key!r}{hint}")
            return None
        return self.get(key, convert)

    def one_of(self, options: dict, hint: str):
        """``(key, value)`` of the one key of ``options`` given; neither or both is a problem."""
        given = [key for key in options if key in self.fields]
        choices = " or ".join(map(repr, options))
        if not given:
            self.problem(None, f"missing {choices}{hint}")
        elif len(given) > 1:
            self.problem(given[-1], f"give either {choices}, not both")
        else:
            return given[0], self.get(given[0], options[given[0]])
        return None, None

    def refuse(self, keys, why: str) -> None:
        for key in keys:
            if key in self.fields:
                self.problem(key, f"{self.fields[key][0].value!r} {why}")


class Env(NamedTuple):
    """What units may refer to: declared raster names (``{name: line}``) and whether a DEM is.

    None means unknown (that block of the legend has problems): nothing is checked against it.
    """

    rasters: dict | None = None
    dem: bool | None = None
