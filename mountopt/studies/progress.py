"""A one-line progress bar on stderr, quiet when stderr is not a terminal."""

from __future__ import annotations

import sys
import time
from typing import TextIO

__all__ = ["Progress"]


class Progress:
    """``[#####.....] 12/25 points, 1 not successful, 3.2 s`` redrawn in place."""

    def __init__(
        self, total: int, *, enabled: bool | None = None, stream: TextIO | None = None
    ) -> None:
        self.stream = stream or sys.stderr
        self.enabled = self.stream.isatty() if enabled is None else enabled
        self.total = total
        self.done = 0
        self.failed = 0
        self.t0 = time.perf_counter()

    def update(self, success: bool) -> None:
        self.done += 1
        self.failed += 0 if success else 1
        if self.enabled:
            width = 30
            filled = int(width * self.done / max(self.total, 1))
            bar = "#" * filled + "." * (width - filled)
            elapsed = time.perf_counter() - self.t0
            self.stream.write(
                f"\r[{bar}] {self.done}/{self.total} points, "
                f"{self.failed} not successful, {elapsed:.1f} s"
            )
            self.stream.flush()

    def close(self) -> None:
        if self.enabled and self.done:
            self.stream.write("\n")
            self.stream.flush()
