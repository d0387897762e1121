"""YAML composed to nodes (each knowing its line), and the problems found, collected by line."""
from __future__ import annotations

import difflib

import yaml

from ...errors import LegendError

_MERGE = "tag:yaml.org,2002:merge"

#: libyaml's parser where PyYAML was built with it (10–20× faster on large legends); nodes keep
#: their line numbers.  Its error messages differ from the pure-Python parser's, so a document
#: that fails is parsed again by the latter for the message (errors are the rare, small case).
_FAST_LOADER = getattr(yaml, "CSafeLoader", yaml.SafeLoader)


class Problems:
    """The problems found so far, kept with their line so that they are reported in file order."""

    def __init__(self, source: str):
        self.source = source
        self.items: list[tuple[int, str]] = []

    def add(self, where, who: str, what: str) -> None:
        line = where if isinstance(where, int) else line_of(where)
        self.items.append((line, f"{self.source}:{line}: {who}: {what}"))

    def raise_if_any(self) -> None:
        if self.items:
            raise LegendError([text for _, text in sorted(self.items, key=lambda item: item[0])])


class Invalid(Exception):
    """A value that a converter refuses; ``node`` (if any) locates it better than its key."""

    def __init__(self, message: str, node=None):
        super().__init__(message)
        self.node = node


def line_of(node) -> int:
    return node.start_mark.line + 1


def suggest(word, candidates) -> str:
    close = difflib.get_close_matches(str(word), list(candidates), n=1, cutoff=0.6)
    return f" (did you mean {close[0]!r}?)" if close else ""


def describe(value) -> str:
    if value is None:
        return "nothing (null)"
    if isinstance(value, bool):
        return f"{str(value).lower()} (a boolean)"
    if isinstance(value, str):
        return f"the text {value!r}"
    if isinstance(value, list):
        return "a list"
    if isinstance(value, dict):
        return "a mapping"
    return repr(value)


def compose(text, problems: Problems):
    """The YAML node tree of ``text``, or None with the reason recorded."""
    if not isinstance(text, str) or "\x00" in text:
        problems.add(1, "legend", "not a text file (it holds binary data); a legend is YAML text")
        return None
    try:
        return yaml.compose(text, Loader=_FAST_LOADER)
    except yaml.YAMLError:
        pass
    try:  # the pure-Python parser's message names the offending character, libyaml's does not
        return yaml.compose(text, Loader=yaml.SafeLoader)
    except yaml.YAMLError as err:
        problems.add(*_yaml_problem(err, text))
        return None


def _yaml_problem(err: yaml.YAMLError, text: str) -> tuple[int, str, str]:
    mark = getattr(err, "problem_mark", None)
    if mark is None:  # a ReaderError: a character that YAML refuses
        line = text.count("\n", 0, getattr(err, "position", 0)) + 1
        return line, "legend", f"not a YAML text file: {getattr(err, 'reason', err)}"
    what = f"invalid YAML: {err.problem}"
    context_mark = getattr(err, "context_mark", None)
    if err.context and context_mark is not None:
        what += f" ({err.context} at line {context_mark.line + 1})"
    if "'\\t'" in str(err.problem):  # PyYAML's "found character '\t' that cannot start any token"
        what += "; indent with spaces, not tabs"
    return mark.line + 1, "legend", what


def construct(node, loader):
    """The Python value of a node; a value that YAML cannot build is refused."""
    try:
        return loader.construct_object(node, deep=True)
    except (yaml.YAMLError, TypeError) as err:
        raise Invalid(f"cannot be read: {getattr(err, 'problem', None) or err}") from None


def node_pairs(node, bad: list, _inside=()) -> list:
    """The (key node, value node) pairs of a mapping, with ``<<: *anchor`` merges resolved.

    As in YAML, the mapping's own keys win over merged ones, and earlier merged mappings over
    later ones.  The tree is not modified: anchors are shared between the mappings using them.
    The ``<<`` key nodes of merges that are not of mappings are appended to ``bad``.
    """
    own, merged = [], []
    for key_node, value_node in node.value:
        if key_node.tag != _MERGE:
            own.append((key_node, value_node))
            continue
        sources = value_node.value if isinstance(value_node, yaml.SequenceNode) else [value_node]
        for source in sources:
            if not isinstance(source, yaml.MappingNode) or source in _inside:
                bad.append(key_node)
            else:
                merged += node_pairs(source, bad, (*_inside, node))
    taken = {key.value for key, _ in own}
    for key_node, value_node in merged:
        if key_node.value not in taken:
            taken.add(key_node.value)
            own.append((key_node, value_node))
    return own


def node_fields(pairs, bad_merges, allowed, who, problems, aliases=None) -> dict:
    """``{key: (key_node, value_node)}`` of mapping pairs; unknown and repeated keys reported.

    ``aliases`` maps other spellings to their key (``color`` → ``colour``).
    """
    for key_node in bad_merges:
        problems.add(key_node, who, "'<<' must merge mappings ('*anchor's of mappings)")
    aliases = aliases or {}
    fields = {}
    for key_node, value_node in pairs:
        key = key_node.value if isinstance(key_node, yaml.ScalarNode) else "<non-text key>"
        canonical = aliases.get(key, key)
        if canonical not in allowed:
            problems.add(key_node, who, f"unknown key {key!r}{suggest(key, [*allowed, *aliases])}")
        elif canonical in fields:
            first = fields[canonical][0]
            same = "given twice" if first.value == key else f"the same field as {first.value!r}"
            problems.add(key_node, who, f"{key!r} is {same} (line {line_of(first)}); give it once")
        else:
            fields[canonical] = (key_node, value_node)
    return fields


def key_text(key_node) -> str:
    return key_node.value if isinstance(key_node, yaml.ScalarNode) else "<non-text key>"


def mapping_keys(node) -> dict:
    """``{key: (key node, value node)}`` of a small mapping (the first of repeated keys wins)."""
    keys = {}
    for key_node, value_node in node_pairs(node, []):
        keys.setdefault(key_text(key_node), (key_node, value_node))
    return keys


def unknown_key(keys, allowed) -> str | None:
    extra = [key for key in keys if key not in allowed]
    return f"unknown key {extra[0]!r}{suggest(extra[0], allowed)}" if extra else None


def safe_construct(node, loader):
    try:
        return construct(node, loader)
    except Invalid:
        return "<unreadable>"
