"""A progress bar for the terminal: ``progress(done, total)`` callbacks of the sweep engine.

On a terminal it redraws one line (bar, runs done, elapsed, time left); in a
log (stderr not a terminal) it writes a line per tenth of the work.
"""

from __future__ import annotations

import sys
import time


class ProgressBar:
    def __init__(self, label: str, enabled: bool = True, stream=None, width: int = 30):
        self.label, self.enabled, self.width = label, enabled, width
        self.stream = stream or sys.stderr
        self.started = time.perf_counter()
        self.first_done = None
        self.tenth = -1
        self.drawn = False

    def __call__(self, done: int, total: int) -> None:
        if not self.enabled or total <= 0:
            return
        if self.first_done is None:
            self.first_done = done  # runs already in the store when the sweep started
        elapsed = time.perf_counter() - self.started
        if self.stream.isatty():
            filled = self.width * done // total
            bar = "#" * filled + "." * (self.width - filled)
            computed = done - self.first_done
            left = (elapsed / computed * (total - done)) if computed else float("nan")
            eta = f", ~{left:.0f} s left" if computed and done < total else ""
            self.stream.write(f"\r{self.label} [{bar}] {done}/{total} runs, {elapsed:.0f} s{eta}  ")
            self.stream.flush()
            self.drawn = True
        elif done > self.first_done and done * 10 // total > self.tenth:
            self.tenth = done * 10 // total
            self.stream.write(f"{self.label}: {done}/{total} runs, {elapsed:.0f} s\n")
            self.stream.flush()

    def close(self) -> None:
        if self.drawn:
            self.stream.write("\n")
            self.stream.flush()
            self.drawn = False
