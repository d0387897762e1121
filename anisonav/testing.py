"""Helpers for users' test suites: golden checks of anisonav's overlays and GeoJSON.

>>> from anisonav.testing import assert_overlay_matches    # doctest: +SKIP
>>> def test_route_overlay(tmp_path):                       # doctest: +SKIP
...     png = tmp_path / "route.png"
...     subprocess.run(["anisonav", "plan", "map.tif", "-l", "legend.yaml", "--pixel",
...                     "--start", "5,90", "--goal", "80,4", "--png", png], check=True)
...     assert_overlay_matches("tests/golden/route.png", png)

The overlay's pixels depend only on anisonav and its inputs (not on matplotlib, Pillow,
FreeType or numpy), so an exact comparison (tolerance 0) holds across platforms and dependency
upgrades; a change of anisonav's drawing is a deliberate one, announced in its changelog.

The GeoJSON's floats (costs, lengths, coordinates) may differ in their last digits from one CPU
to another (numpy and the kernels choose SIMD code paths by CPU), so
:func:`assert_geojson_matches` compares them to a relative tolerance (:data:`GEOJSON_REL`,
1e-7 by default) and everything else (keys, strings, integers, booleans, list lengths)
exactly.
"""
from __future__ import annotations

import json
import math
import os

__all__ = ["assert_overlay_matches", "assert_geojson_matches", "geojson_differences",
           "side_by_side", "GEOJSON_REL", "GEOJSON_ABS"]

#: Default relative tolerance of :func:`assert_geojson_matches` for floats.  The same query gives
#: floats that differ by up to a few 1e-9 relative between CPUs (other SIMD code paths of numpy
#: and of the kernels); 1e-7 leaves a wide margin while any real change of a path (a cell more
#: or less: a relative change of 1e-4 or more on a 100-cell path) is far above it.
GEOJSON_REL = 1e-7
#: Default absolute tolerance: floats that are zero in one file and a rounding residue in the
#: other (a clamped gain of 0.0 against 1e-15).
GEOJSON_ABS = 1e-12


def assert_overlay_matches(golden, new, tolerance: int = 0, diff=None, update=None) -> None:
    """Assert that two images have the same pixels (each channel within ``tolerance``).

    Parameters
    ----------
    golden : str or os.PathLike
        The reviewed image kept in the repository.
    new : str, os.PathLike, bytes or array
        The image just rendered: a file, PNG bytes, or an ``(h, w, 3|4)`` array.
    tolerance : int
        Largest channel difference still counted as equal (0: exact).
    diff : str or os.PathLike, optional
        Where to write ``golden | new | differences`` when they differ; by default next to
        ``new`` as ``<new>.diff.png`` (or nowhere when ``new`` is not a file).
    update : bool, optional
        Write ``new`` over ``golden`` instead of comparing (regenerating goldens on purpose);
        by default true when the environment variable ``ANISONAV_UPDATE_GOLDEN`` is ``1``.

    Raises
    ------
    AssertionError
        The images differ (the message says how many pixels, by how much, where, and where the
        diff image is), differ in size, or the golden is missing.
    """
    import numpy as np

    from .errors import InputError
    from .render.compare import compare_images, diff_image
    from .render.png import encode_png

    if isinstance(new, (bytes, bytearray)):
        import imageio.v3 as iio

        new = np.asarray(iio.imread(bytes(new), extension=".png"))
    if update is None:
        update = os.environ.get("ANISONAV_UPDATE_GOLDEN") == "1"
    if update:
        data = open(new, "rb").read() if not hasattr(new, "shape") else encode_png(new)
        with open(golden, "wb") as f:
            f.write(data)
        return
    if not os.path.isfile(golden):
        raise AssertionError(f"no golden image {golden}: create it on purpose (e.g. with "
                             "ANISONAV_UPDATE_GOLDEN=1) and review it")
    try:
        result = compare_images(golden, new, tolerance, names=(os.fspath(golden), "new"))
    except InputError as err:
        raise AssertionError(str(err)) from None
    if result.equal:
        return
    if diff is None and not hasattr(new, "shape"):
        diff = os.fspath(new) + ".diff.png"
    message = f"overlay differs from {os.fspath(golden)}: {result.describe()}"
    if diff is not None:
        with open(diff, "wb") as f:
            f.write(encode_png(diff_image(golden, new, result)))
        message += f"; golden | new | differences: {os.fspath(diff)}"
    raise AssertionError(message)


def _load_json(value, what: str):
    """A parsed JSON value from a path, JSON text or bytes, or the value itself."""
    if isinstance(value, (dict, list)):
        return value
    if isinstance(value, (bytes, bytearray)):
        return json.loads(bytes(value).decode("utf-8"))
    if isinstance(value, str) and value.lstrip()[:1] in ("{", "["):
        return json.loads(value)
    try:
        with open(value, encoding="utf-8") as fh:
            return json.load(fh)
    except FileNotFoundError:
        raise AssertionError(f"no {what} GeoJSON {os.fspath(value)}") from None
    except ValueError as err:
        raise AssertionError(f"the {what} GeoJSON {os.fspath(value)} is not JSON: {err}") from None


def _is_number(value) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def geojson_differences(golden, new, rel: float = GEOJSON_REL, abs: float = GEOJSON_ABS,
                        ignore=(), path: str = "$") -> list:
    """The differences between two parsed JSON values, one line each (empty: they match).

    Floats (any number that is not an integer on both sides) match when
    ``math.isclose(golden, new, rel_tol=rel, abs_tol=abs)`` (NaN matches NaN); integers,
    strings, booleans and null exactly; mappings must have the same keys (in any order), lists
    the same length.  Keys named in ``ignore`` are skipped at any depth (e.g. ``"timings"``).

    Examples
    --------
    >>> geojson_differences({"cost": 1.0, "n": 3}, {"cost": 1.00000000001, "n": 3})
    []
    >>> geojson_differences({"cost": 1.0, "n": 3}, {"cost": 1.001, "n": 4})
    ['$.cost: 1.0 → 1.001 (relative difference 0.000999 > 1e-07)', '$.n: 3 → 4']
    """
    if _is_number(golden) and _is_number(new):
        if isinstance(golden, int) and isinstance(new, int):
            return [] if golden == new else [f"{path}: {golden} → {new}"]
        a, b = float(golden), float(new)
        if (math.isnan(a) and math.isnan(b)) or math.isclose(a, b, rel_tol=rel, abs_tol=abs):
            return []
        change = math.fabs(b - a) / max(math.fabs(a), math.fabs(b), 1e-300)
        return [f"{path}: {golden!r} → {new!r} (relative difference {change:.3g} > {rel:g})"]
    if isinstance(golden, dict) and isinstance(new, dict):
        problems = []
        missing = [k for k in golden if k not in new and k not in ignore]
        added = [k for k in new if k not in golden and k not in ignore]
        if missing:
            problems.append(f"{path}: keys missing from the new file: {missing}")
        if added:
            problems.append(f"{path}: keys only in the new file: {added}")
        for key in golden:
            if key in new and key not in ignore:
                problems += geojson_differences(golden[key], new[key], rel, abs, ignore,
                                                f"{path}.{key}")
        return problems
    if isinstance(golden, list) and isinstance(new, list):
        if len(golden) != len(new):
            return [f"{path}: {len(golden)} items → {len(new)}"]
        problems = []
        for i, (a, b) in enumerate(zip(golden, new)):
            problems += geojson_differences(a, b, rel, abs, ignore, f"{path}[{i}]")
        return problems
    if type(golden) is type(new) and golden == new:
        return []
    return [f"{path}: {golden!r} → {new!r}"]


def assert_geojson_matches(golden, new, rel: float = GEOJSON_REL, abs: float = GEOJSON_ABS,
                           ignore=(), update=None) -> None:
    """Assert that two GeoJSON documents (anisonav's paths) are the same, floats to ``rel``.

    Parameters
    ----------
    golden : str, os.PathLike or dict
        The reviewed GeoJSON kept in the repository (a file, or the parsed document).
    new : str, os.PathLike, bytes or dict
        The GeoJSON just written: a file, its text or bytes, or the parsed document.
    rel : float
        Relative tolerance of floats (coordinates, costs, lengths, per-unit shares); default
        :data:`GEOJSON_REL` (1e-7).  Everything that is not a float is compared exactly.
    abs : float
        Absolute tolerance of floats, for values that are zero on one side (default 1e-12).
    ignore : iterable of str
        Keys skipped at any depth (e.g. ``("timings",)`` when the query asks for ``--timings``).
    update : bool, optional
        Write ``new`` over ``golden`` instead of comparing (regenerating goldens on purpose);
        by default true when the environment variable ``ANISONAV_UPDATE_GOLDEN`` is ``1``.

    Raises
    ------
    AssertionError
        The documents differ (the message lists the differences by their JSON path, e.g.
        ``$.features[0].properties.cost``), or the golden is missing or not JSON.

    Examples
    --------
    >>> golden = {"type": "FeatureCollection", "features": [{"properties": {"cost": 9944.11147208167}}]}
    >>> assert_geojson_matches(golden, {"type": "FeatureCollection",
    ...                                 "features": [{"properties": {"cost": 9944.111506334471}}]})
    """
    if update is None:
        update = os.environ.get("ANISONAV_UPDATE_GOLDEN") == "1"
    if update:
        if isinstance(golden, (dict, list)):
            raise ValueError("update needs the golden as a file path")
        data = _load_json(new, "new")
        with open(golden, "w", encoding="utf-8") as fh:
            fh.write(json.dumps(data, indent=2, ensure_ascii=False) + "\n")
        return
    old = _load_json(golden, "golden")
    now = _load_json(new, "new")
    problems = geojson_differences(old, now, rel, abs, tuple(ignore))
    if not problems:
        return
    name = os.fspath(golden) if not isinstance(golden, (dict, list)) else "the golden"
    shown = problems[:12]
    more = f"\n  … and {len(problems) - len(shown)} more" if len(problems) > len(shown) else ""
    raise AssertionError(f"GeoJSON differs from {name} ({len(problems)} difference(s), floats to "
                         f"{rel:g} relative):\n  " + "\n  ".join(shown) + more)


def side_by_side(images, gap: int = 8):
    """Images (arrays of RGB or RGBA pixels) in a row, top-aligned on white, ``gap`` white
    pixels apart: one RGB array, for a gallery of goldens or pictures of the docs."""
    import numpy as np

    images = [np.asarray(im)[..., :3] for im in images]
    height = max(im.shape[0] for im in images)
    width = sum(im.shape[1] for im in images) + gap * (len(images) - 1)
    out = np.full((height, width, 3), 255, dtype=np.uint8)
    x = 0
    for im in images:
        out[:im.shape[0], x:x + im.shape[1]] = im
        x += im.shape[1] + gap
    return out
