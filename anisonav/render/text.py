"""Text from the bitmap fonts shipped in ``anisonav/render/fonts`` (DejaVu Sans, generated once).

Glyphs are 8-bit coverage bitmaps placed at whole pixels on the baseline, advanced by whole
pixels (no kerning): the text's pixels depend on nothing but the font files.
"""
from __future__ import annotations

import base64
import functools
import json
from dataclasses import dataclass
from importlib import resources

import numpy as np

__all__ = ["Font", "font", "REGULAR", "BOLD"]

REGULAR = "dejavu-sans-12.json"
BOLD = "dejavu-sans-bold-14.json"


@dataclass(frozen=True)
class Glyph:
    advance: int
    left: int
    top: int            # rows from the baseline to the bitmap's top row (negative: above)
    bitmap: np.ndarray  # (h, w) uint8 coverage


@dataclass(frozen=True)
class Font:
    ascent: int
    descent: int
    glyphs: dict

    @property
    def line_height(self) -> int:
        return self.ascent + self.descent

    def glyph(self, ch: str) -> Glyph:
        return self.glyphs.get(ch) or self.glyphs["?"]

    def width(self, text: str) -> int:
        """Advance width of ``text`` in pixels."""
        return sum(self.glyph(ch).advance for ch in text)

    def draw(self, canvas: np.ndarray, x: int, baseline: int, text: str, colour) -> None:
        """Write ``text`` on ``canvas`` (uint8 (h, w, 3)) from pen ``x`` on row ``baseline``."""
        from .draw import blend

        h, w = canvas.shape[:2]
        for ch in text:
            g = self.glyph(ch)
            if g.bitmap.size:
                top, left = baseline + g.top, x + g.left
                gh, gw = g.bitmap.shape
                r0, c0 = max(0, top), max(0, left)
                r1, c1 = min(h, top + gh), min(w, left + gw)
                if r0 < r1 and c0 < c1:
                    cov = g.bitmap[r0 - top:r1 - top, c0 - left:c1 - left] / 255.0
                    blend(canvas[r0:r1, c0:c1], cov, colour)
            x += g.advance


@functools.lru_cache(maxsize=None)
def font(name: str = REGULAR) -> Font:
    """The font stored as ``name`` in ``anisonav/render/fonts``."""
    doc = json.loads(resources.files(__package__).joinpath("fonts", name).read_text("ascii"))
    glyphs = {}
    for code, (advance, left, top, width, height, data) in doc["glyphs"].items():
        bitmap = np.frombuffer(base64.b64decode(data), dtype=np.uint8).reshape(height, width)
        glyphs[chr(int(code))] = Glyph(advance, left, top, bitmap)
    return Font(doc["ascent"], doc["descent"], glyphs)
