"""Progress reports for the long parts (KPM moments, breadth-first searches).

On a terminal a ``tqdm`` bar; otherwise (a log file, a pipe, a batch job) plain lines, one every
``interval`` seconds and one at the end, so a log has no carriage-return clutter.  Nothing is shown
for a part that finishes within ``delay`` seconds.  Reports go to stderr, never to stdout (which may
carry JSON).
"""

from __future__ import annotations

import sys
import time

__all__ = ["progress"]


class _Silent:
    def update(self, k: int = 1) -> None:
        pass

    def close(self) -> None:
        pass

    def __enter__(self):
        return self

    def __exit__(self, *exc) -> None:
        self.close()


class _Lines(_Silent):
    """Newline-terminated progress lines for a stream that is not a terminal."""

    def __init__(self, total: int, desc: str, stream, delay: float, interval: float):
        self.total, self.desc, self.stream = int(total), desc, stream
        self.delay, self.interval = float(delay), float(interval)
        self.done = 0
        self.t0 = time.perf_counter()
        self.last = None  # time of the last line written

    def _line(self, now: float) -> None:
        pct = 100.0 * self.done / self.total if self.total else 100.0
        self.stream.write(f"{self.desc}: {pct:3.0f}% {self.done}/{self.total} [{now - self.t0:.0f} s]\n")
        self.stream.flush()
        self.last = now

    def update(self, k: int = 1) -> None:
        self.done += int(k)
        now = time.perf_counter()
        if now - self.t0 >= self.delay and (self.last is None or now - self.last >= self.interval):
            self._line(now)

    def close(self) -> None:
        if self.last is not None:  # a part that showed progress also shows its end
            self._line(time.perf_counter())
        self.last = None


def progress(total: int, desc: str, *, enabled: bool = True, stream=None, delay: float = 2.0,
             interval: float = 10.0):
    """A progress reporter with ``update(k)`` and ``close()`` (also a context manager).

    ``enabled=False`` gives a silent one.  ``stream`` defaults to ``sys.stderr``; a tqdm bar is used
    when it is a terminal, plain lines (every ``interval`` seconds after ``delay``) otherwise.
    """
    if not enabled:
        return _Silent()
    stream = sys.stderr if stream is None else stream
    isatty = getattr(stream, "isatty", None)
    if isatty is not None and isatty():
        from tqdm import tqdm

        return tqdm(total=total, desc=desc, file=stream, delay=delay, leave=False, dynamic_ncols=True)
    return _Lines(total, desc, stream, delay, interval)
