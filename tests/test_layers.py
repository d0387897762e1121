"""Each layer of the package imports only the layers below it (docs/architecture.md): the
cost model from nothing, reading and writing from the model, the searches from the model, ...

Imports are read from the source (module level and inside functions alike); doctest examples
are text and may show any use.
"""
from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "anisonav"
SHARED = {"errors", "_engine"}
#: layer → the other layers it may import (besides SHARED)
ALLOWED = {
    "model": set(),
    "io": {"model", "interrupts"},
    "interrupts": {"io"},  # the signal handling of io's atomic writes
    "field": {"model", "io"},
    "terrain": {"model", "io", "field"},
    "search": {"model"},
    "render": {"model", "io", "field", "terrain"},
    "query": {"model", "io", "search"},
}


def _layer(module: str) -> str:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else parts[0]


def _imports(path: Path):
    """``(line, imported module)`` of every import of anisonav in ``path``."""
    package = ".".join(path.relative_to(PACKAGE.parent).with_suffix("").parts)
    if path.name != "__init__.py":
        package = package.rsplit(".", 1)[0]
    else:
        package = package[: -len(".__init__")]
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                parts = package.split(".")
                base = ".".join(parts[: len(parts) - node.level + 1] + ([base] if base else []))
            targets = [base] if node.module else [f"{base}.{a.name}" for a in node.names]
        elif isinstance(node, ast.Import):
            targets = [a.name for a in node.names]
        else:
            continue
        yield from ((node.lineno, t) for t in targets if t.split(".")[0] == "anisonav")


def _modules_of(layer: str):
    single = PACKAGE / f"{layer}.py"
    return [single] if single.exists() else sorted((PACKAGE / layer).rglob("*.py"))


@pytest.mark.parametrize("layer", sorted(ALLOWED))
def test_layer_imports_only_the_layers_below(layer):
    files = _modules_of(layer)
    assert files, f"no module for layer {layer}"
    allowed = ALLOWED[layer] | SHARED | {layer}
    wrong = [f"{f.relative_to(PACKAGE.parent)}:{line} imports {target}"
             for f in files for line, target in _imports(f) if _layer(target) not in allowed]
    assert not wrong, "\n".join(wrong)


def test_the_rule_sees_imports():
    """The reader finds relative, absolute and function-level imports (a check that can fail)."""
    found = {t for _, t in _imports(PACKAGE / "search" / "api.py")}
    assert {"anisonav.errors", "anisonav.search.choices", "anisonav.search.results"} <= found
    assert "anisonav.errors.InputError" not in found  # names of a module are not modules
    assert len(found) > 10  # the imports inside functions too
