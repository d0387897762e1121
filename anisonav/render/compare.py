"""Comparing two images pixel by pixel: what ``anisonav compare`` and
:func:`anisonav.testing.assert_overlay_matches` report.

Images are compared as decoded pixels (any PNG encoder, any compression), as RGBA: a grey or
RGB image counts as opaque RGBA, so an RGB golden and an RGBA rendering of the same picture are
equal. A pixel *differs* when one of its channels differs by more than the tolerance.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import InputError

__all__ = ["Comparison", "read_image", "compare_images", "diff_image"]


@dataclass(frozen=True)
class Comparison:
    """The outcome of :func:`compare_images`."""

    width: int
    height: int
    tolerance: int
    differing: int            # pixels with a channel difference above the tolerance
    largest: int              # largest channel difference anywhere
    where: tuple | None       # (x, y) of the first pixel with the largest difference
    box: tuple | None         # (x0, y0, x1, y1) inclusive box of the differing pixels
    mask: np.ndarray          # (height, width) bool: the differing pixels

    @property
    def equal(self) -> bool:
        return self.differing == 0

    def describe(self) -> str:
        """One line: the verdict, the pixel count, the largest difference and where."""
        size = f"{self.width}×{self.height}"
        total = self.width * self.height
        if self.equal:
            what = "identical" if self.largest == 0 else f"equal within tolerance {self.tolerance}"
            line = f"{what}: {size} pixels, largest channel difference {self.largest}"
            if self.where is not None and self.largest:
                line += f" at x={self.where[0]} y={self.where[1]}"
            return line
        x0, y0, x1, y1 = self.box
        return (f"differ: {self.differing:,} of {total:,} pixels "
                f"({size}) differ by more than {self.tolerance}; largest channel difference "
                f"{self.largest} at x={self.where[0]} y={self.where[1]}; differing pixels in "
                f"x {x0}–{x1}, y {y0}–{y1}")


def read_image(path) -> np.ndarray:
    """Decoded pixels of an image file as ``(h, w, 4)`` RGBA int32; :class:`InputError` if it
    cannot be read."""
    import os
    import warnings

    import imageio.v3 as iio

    if not os.path.isfile(path):
        raise InputError(f"{path}: no such file")
    try:
        with warnings.catch_warnings():  # imageio's plugin search warns on files it can't read
            warnings.simplefilter("ignore")
            image = np.asarray(iio.imread(path))
    except Exception as err:  # noqa: BLE001 - any decoder failure is bad input
        detail = str(err).splitlines()[0] if str(err) else type(err).__name__
        raise InputError(f"{path}: not an image that can be read ({detail})") from None
    return as_rgba(image, str(path))


def as_rgba(image, what: str = "image") -> np.ndarray:
    """``(h, w)`` grey, ``(h, w, 2)`` grey + alpha, RGB or RGBA → ``(h, w, 4)`` int32."""
    a = np.asarray(image)
    if a.ndim == 2:
        a = a[..., None]
    if a.ndim != 3 or a.shape[2] not in (1, 2, 3, 4) or a.dtype.kind not in "ub":
        raise InputError(f"{what}: not a grey, RGB or RGBA image of integers (shape "
                         f"{a.shape}, {a.dtype})")
    a = a.astype(np.int32)
    opaque = np.iinfo(np.asarray(image).dtype).max if a.dtype.kind != "b" else 1
    if a.shape[2] in (1, 2):
        grey, alpha = a[..., :1], a[..., 1:] if a.shape[2] == 2 else np.full_like(a[..., :1], opaque)
        a = np.concatenate([grey, grey, grey, alpha], axis=2)
    elif a.shape[2] == 3:
        a = np.concatenate([a, np.full_like(a[..., :1], opaque)], axis=2)
    return a


def compare_images(golden, new, tolerance: int = 0, names=("golden", "new")) -> Comparison:
    """Compare two images' pixels (arrays or file paths).

    Raises
    ------
    InputError
        An unreadable file, or images of different sizes (both sizes named).

    Examples
    --------
    >>> a = np.zeros((2, 3, 3), dtype=np.uint8); b = a.copy(); b[1, 2] = (0, 9, 0)
    >>> compare_images(a, b).describe()
    'differ: 1 of 6 pixels (3×2) differ by more than 0; largest channel difference 9 at x=2 y=1; differing pixels in x 2–2, y 1–1'
    >>> compare_images(a, b, tolerance=9).equal
    True
    """
    tolerance = int(tolerance)
    if tolerance < 0:
        raise InputError(f"tolerance {tolerance}: must be 0 or more")
    a = read_image(golden) if not hasattr(golden, "shape") else as_rgba(golden, names[0])
    b = read_image(new) if not hasattr(new, "shape") else as_rgba(new, names[1])
    if a.shape[:2] != b.shape[:2]:
        na = golden if not hasattr(golden, "shape") else names[0]
        nb = new if not hasattr(new, "shape") else names[1]
        raise InputError(f"the images differ in size: {na} is {a.shape[1]}×{a.shape[0]}, "
                         f"{nb} is {b.shape[1]}×{b.shape[0]} pixels (width×height)")
    diff = np.abs(a - b).max(axis=2)
    mask = diff > tolerance
    largest = int(diff.max()) if diff.size else 0
    where = None
    if largest:
        y, x = np.unravel_index(int(np.argmax(diff)), diff.shape)
        where = (int(x), int(y))
    box = None
    if mask.any():
        ys, xs = np.nonzero(mask)
        box = (int(xs.min()), int(ys.min()), int(xs.max()), int(ys.max()))
    return Comparison(width=int(a.shape[1]), height=int(a.shape[0]), tolerance=tolerance,
                      differing=int(mask.sum()), largest=largest, where=where, box=box, mask=mask)


def diff_image(golden, new, comparison: Comparison | None = None, gap: int = 12) -> np.ndarray:
    """``golden | new | differences``: the third panel is the golden faded to a quarter, the
    differing pixels in magenta (RGB uint8; 8-bit images assumed)."""
    a = as_rgba(golden)[..., :3] if hasattr(golden, "shape") else read_image(golden)[..., :3]
    b = as_rgba(new)[..., :3] if hasattr(new, "shape") else read_image(new)[..., :3]
    if comparison is None:
        comparison = compare_images(a, b)
    faded = 255 - (255 - np.clip(a, 0, 255)) // 4
    faded[comparison.mask] = (255, 0, 255)
    panels = [np.clip(p, 0, 255).astype(np.uint8) for p in (a, b, faded)]
    h, w = panels[0].shape[:2]
    out = np.full((h, 3 * w + 2 * gap, 3), 255, dtype=np.uint8)
    for i, p in enumerate(panels):
        out[:, i * (w + gap):i * (w + gap) + w] = p
    return out
