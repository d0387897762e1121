"""Helpers for users' test suites: golden-image checks of anisonav's overlays.

>>> from anisonav.testing import assert_overlay_matches    # doctest: +SKIP
>>> def test_route_overlay(tmp_path):                       # doctest: +SKIP
...     png = tmp_path / "route.png"
...     subprocess.run(["anisonav", "plan", "map.tif", "-l", "legend.yaml", "--pixel",
...                     "--start", "5,90", "--goal", "80,4", "--png", png], check=True)
...     assert_overlay_matches("tests/golden/route.png", png)

The overlay's pixels depend only on anisonav and its inputs (not on matplotlib, Pillow,
FreeType or numpy), so an exact comparison (tolerance 0) holds across platforms and dependency
upgrades; a change of anisonav's drawing is a deliberate one, announced in its changelog.
"""
from __future__ import annotations

import os

__all__ = ["assert_overlay_matches"]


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
