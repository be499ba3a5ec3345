"""Progress of a long command on stderr (stdout holds the tables).

On a terminal: one line redrawn in place, ``label [####......] 12/50 episodes, 8.1 s, ~25 s
left``. Elsewhere (a log, CI, a pipe): a plain line at most every :data:`LOG_EVERY_S` seconds, so
a short run prints nothing and a long one shows it is alive.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable
from typing import TextIO

__all__ = ["LOG_EVERY_S", "Progress"]

#: Seconds between two progress lines when stderr is not a terminal.
LOG_EVERY_S = 30.0


class Progress:
    """A ``progress(done, total)`` callback (what :func:`compush.bench.suite.run_suite` calls)."""

    def __init__(
        self,
        label: str,
        *,
        unit: str = "episodes",
        stream: TextIO | None = None,
        interactive: bool | None = None,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        self.label = label
        self.unit = unit
        self.stream = stream if stream is not None else sys.stderr
        self.interactive = self.stream.isatty() if interactive is None else interactive
        self.clock = clock
        self.start = clock()
        self.last_line = self.start

    def text(self, done: int, total: int) -> str:
        elapsed = self.clock() - self.start
        left = f", ~{elapsed / done * (total - done):.0f} s left" if 0 < done < total else ""
        return f"{self.label}: {done}/{total} {self.unit}, {elapsed:.1f} s{left}"

    def __call__(self, done: int, total: int) -> None:
        now = self.clock()
        if self.interactive:
            width = 24
            filled = round(width * done / max(total, 1))
            bar = f"[{'#' * filled}{'.' * (width - filled)}]"
            text = self.text(done, total)
            label, _, rest = text.partition(": ")
            self.stream.write(f"\r{label} {bar} {rest}\033[K")
            if done >= total:
                self.stream.write("\n")
        elif now - self.last_line >= LOG_EVERY_S:
            self.stream.write(self.text(done, total) + "\n")
            self.last_line = now
        else:
            return
        self.stream.flush()
