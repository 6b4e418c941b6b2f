"""A progress bar for the terminal: ``progress(done, total)`` callbacks of the sweep engine.

On a terminal it redraws one line (bar, runs done, elapsed, time left) when a task ends and once a
second in between, so the clock moves while the first task (and numba's compilation) runs; the
time left is estimated from the runs computed so far, and the last line, drawn on ``close``, is
what was done and how long it took. In a log (stderr not a terminal) it writes a line per tenth of
the work.
"""

from __future__ import annotations

import sys
import threading
import time


class ProgressBar:
    def __init__(self, label: str, enabled: bool = True, stream=None, width: int = 30,
                 unit: str = "runs", tick: float = 1.0):
        self.label, self.enabled, self.width, self.unit = label, enabled, width, unit
        self.stream = stream or sys.stderr
        self.started = time.perf_counter()
        self.first_done = None
        self.done = self.total = 0
        self.tenth = -1
        self.drawn = False
        self.lock = threading.Lock()
        self.stop = threading.Event()
        self.ticker = None
        if enabled and self.stream.isatty():
            self.ticker = threading.Thread(target=self._tick, args=(tick,), daemon=True)
            self.ticker.start()

    def _tick(self, every: float) -> None:
        while not self.stop.wait(every):
            with self.lock:
                if self.total and not self.stop.is_set():
                    self._draw()

    def line(self, final: bool = False) -> str:
        """The line the bar shows now (``final``: without the time left)."""
        done, total = self.done, self.total
        elapsed = time.perf_counter() - self.started
        filled = self.width * done // total if total else 0
        bar = "#" * filled + "." * (self.width - filled)
        computed = done - (self.first_done or 0)
        if final or done >= total:
            eta = ""
        elif computed:
            eta = f", ~{elapsed / computed * (total - done):.0f} s left"
        else:
            eta = ", time left known after the first task"
        return f"{self.label} [{bar}] {done}/{total} {self.unit}, {elapsed:.0f} s{eta}"

    def _draw(self, final: bool = False) -> None:
        self.stream.write(f"\r{self.line(final)}\033[K")
        self.stream.flush()
        self.drawn = True

    def __call__(self, done: int, total: int) -> None:
        if not self.enabled or total <= 0:
            return
        with self.lock:
            if self.first_done is None:
                self.first_done = done  # runs already in the store when the sweep started
            self.done, self.total = done, total
            if self.stream.isatty():
                self._draw()
            elif done > self.first_done and done * 10 // total > self.tenth:
                self.tenth = done * 10 // total
                elapsed = time.perf_counter() - self.started
                self.stream.write(f"{self.label}: {done}/{total} {self.unit}, {elapsed:.0f} s\n")
                self.stream.flush()

    def close(self) -> None:
        self.stop.set()
        if self.ticker is not None:
            self.ticker.join(timeout=2)
        with self.lock:
            if self.drawn:
                self._draw(final=True)  # no stale time left on the last line
                self.stream.write("\n")
                self.stream.flush()
                self.drawn = False
