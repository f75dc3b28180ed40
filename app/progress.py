"""Progress for long jobs: a bar redrawn in place on a terminal, plain newline-terminated lines otherwise.

``Progress(stage)(k, n)`` reports k of n done. On a TTY the line is redrawn (``\\r``); in a log (not a TTY) a
line is printed at every tenth of the work, at the end and whenever :data:`prctl._runtime.cache.HEARTBEAT_S` (8 s) has
passed since the last one, each ending in a newline, so logs stay readable and never silent for long.

:func:`notices` prints the library's notices of long first-time jobs (:func:`prctl._runtime.cache.notice`: a compile, a
BEM solve, said before they start and every few seconds while they run; never for a result from the cache) on
the same stream, each line with the seconds since the command started.
"""

from __future__ import annotations

import sys
import time

from prctl._runtime.cache import HEARTBEAT_S


class Progress:
    def __init__(self, stage: str, *, stream=None, unit: str = ""):
        self.stage = stage
        self.stream = stream if stream is not None else sys.stderr
        self.unit = unit
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self.t0 = self._last_line = time.monotonic()
        self._last_tenth = -1

    def __call__(self, k: int, n: int) -> None:
        n = max(int(n), 1)
        el = time.monotonic() - self.t0
        unit = f" {self.unit}" if self.unit else ""
        if self.tty:
            w = 30
            f = int(w * k / n)
            bar = "#" * f + "." * (w - f)
            end = "\n" if k >= n else ""
            print(f"\r[{self.stage}] [{bar}] {k}/{n}{unit} {el:6.0f} s", end=end, file=self.stream, flush=True)
            return
        tenth = int(10 * k / n)
        # at every tenth, at the end, and whenever a heartbeat has passed since the last line (no long silence)
        if tenth != self._last_tenth or k >= n or time.monotonic() - self._last_line >= HEARTBEAT_S:
            self._last_tenth = tenth
            self._last_line = time.monotonic()
            print(f"[{self.stage}] {k}/{n}{unit} ({el:.0f} s)", file=self.stream, flush=True)


def notices(stream=None):
    """A sink for :func:`prctl._runtime.cache.set_notices`: each notice one line ``[+12 s] text`` on ``stream``
    (stderr)."""
    stream = stream if stream is not None else sys.stderr
    t0 = time.monotonic()

    def say(text: str) -> None:
        print(f"[+{time.monotonic() - t0:.0f} s] {text}", file=stream, flush=True)

    return say
