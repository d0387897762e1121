"""The progress bar on stderr."""
from __future__ import annotations

import sys
import time


class Progress:
    """``[#####.....] 37/100 jobs, 2 failed, 0:12`` on stderr, redrawn at most ten times a second."""

    def __init__(self, total, enabled, stream=None):
        self.total = total
        self.enabled = enabled and total > 0
        self.stream = stream or sys.stderr
        self.done = self.failed = 0
        self.t0 = time.monotonic()
        self._drawn = 0.0
        self._shown = False

    def start(self):
        if self.enabled:
            self._draw(time.monotonic())

    def update(self, record):
        self.done += 1
        self.failed += not record.ok
        now = time.monotonic()
        if self.enabled and (now - self._drawn >= 0.1 or self.done == self.total):
            self._draw(now)

    def _draw(self, now):
        width = 30
        filled = int(width * self.done / self.total)
        seconds = int(now - self.t0)
        failed = f", {self.failed} failed" if self.failed else ""
        self.stream.write(f"\ranisonav: [{'#' * filled}{'.' * (width - filled)}] {self.done}/"
                          f"{self.total} jobs{failed}, {seconds // 60}:{seconds % 60:02d}\x1b[K")
        self.stream.flush()
        self._drawn = now
        self._shown = True

    def clear(self):
        if self._shown:
            self.stream.write("\r\x1b[K")
            self.stream.flush()
            self._drawn = 0.0

    def close(self):
        if self._shown:
            self._draw(time.monotonic())
            self.stream.write("\n")
            self.stream.flush()
            self._shown = False
