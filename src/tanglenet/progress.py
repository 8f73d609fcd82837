"""Progress reports for the long parts (sweeps, KPM moments, breadth-first searches, DEM runs).

On a terminal a ``tqdm`` bar; otherwise (a log file, a pipe, a batch job) plain lines, one every
``interval`` seconds and one at the end, so a log has no carriage-return clutter.  Nothing is shown
for a part that finishes within ``delay`` seconds.  Reports go to stderr, never to stdout (which may
carry JSON).  :func:`progress` is the small form (a known total); :func:`progress_bar` takes
tqdm's keywords (``unit``, ``initial``, ``unit_scale``, an unknown total, ``set_postfix_str``) and is
what every progress bar of the package uses.
"""

from __future__ import annotations

import sys
import time

__all__ = ["progress", "progress_bar"]


class _Silent:
    def update(self, k: int = 1) -> None:
        pass

    def set_postfix_str(self, s: str = "", refresh: bool = True) -> None:
        pass

    def close(self) -> None:
        pass

    def __enter__(self):
        return self

    def __exit__(self, *exc) -> None:
        self.close()


class _Lines(_Silent):
    """Newline-terminated progress lines for a stream that is not a terminal."""

    def __init__(self, total, desc: str, stream, delay: float, interval: float, *, unit: str = "",
                 initial: float = 0, unit_scale: float = 1.0):
        self.total = None if total is None else float(total)
        self.desc, self.stream = desc, stream
        self.delay, self.interval = float(delay), float(interval)
        self.unit, self.scale = unit, float(unit_scale)
        self.done = float(initial)
        self.postfix = ""
        self.t0 = time.perf_counter()
        self.last = None  # time of the last line written

    def _count(self, x: float) -> str:
        x = x * self.scale
        return f"{x:.0f}" if float(x).is_integer() else f"{x:.3g}"

    def _line(self, now: float) -> None:
        unit = f" {self.unit}" if self.unit else ""
        if self.total:
            pct = f"{100.0 * self.done / self.total:3.0f}% "
            count = f"{self._count(self.done)}/{self._count(self.total)}{unit}"
        else:
            pct, count = ("100% " if self.total == 0 else ""), f"{self._count(self.done)}{unit}"
        post = f", {self.postfix}" if self.postfix else ""
        self.stream.write(f"{self.desc}: {pct}{count} [{now - self.t0:.0f} s{post}]\n")
        self.stream.flush()
        self.last = now

    def set_postfix_str(self, s: str = "", refresh: bool = True) -> None:
        self.postfix = str(s)

    def update(self, k: float = 1) -> None:
        self.done += k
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


def _isatty(stream) -> bool:
    isatty = getattr(stream, "isatty", None)
    try:
        return bool(isatty is not None and isatty())
    except ValueError:  # a closed stream
        return False


def progress_bar(total=None, desc: str = "", *, enabled: bool = True, unit: str = "it", initial: float = 0,
                 unit_scale: float | bool = 1.0, stream=None, delay: float = 2.0, interval: float = 30.0,
                 **tqdm_kwargs):
    """A tqdm bar on a terminal; newline-terminated lines elsewhere (no carriage returns).

    Parameters
    ----------
    total : float or None
        The count at the end (None: unknown; the lines then show the count only).
    desc : str
        The label in front of each line.
    enabled : bool
        Keyword-only.  False gives a silent reporter.
    unit, initial, unit_scale : str, float, float
        Keyword-only.  As tqdm's: the unit shown, the count already done, and a factor applied to
        the counts shown (``True`` counts as 1 here).
    stream : file, optional
        Keyword-only.  Where to write (default ``sys.stderr``); its ``isatty()`` picks the form.
    delay, interval : float
        Keyword-only.  Line mode: the first line after ``delay`` s, then one every ``interval`` s,
        and one at the end of a part that showed any.
    **tqdm_kwargs
        Passed to :class:`tqdm.tqdm` on a terminal (``bar_format``, ``leave``, ``smoothing``...);
        ignored in line mode.

    Returns
    -------
    object
        With ``update(k)``, ``set_postfix_str(s)`` and ``close()``.
    """
    if not enabled:
        return _Silent()
    stream = sys.stderr if stream is None else stream
    scale = 1.0 if isinstance(unit_scale, bool) else float(unit_scale)
    if _isatty(stream):
        from tqdm import tqdm

        tqdm_kwargs.setdefault("dynamic_ncols", True)
        return tqdm(total=total, desc=desc, unit=unit, initial=initial, unit_scale=unit_scale, file=stream,
                    delay=delay, **tqdm_kwargs)
    return _Lines(total, desc, stream, delay, interval, unit=unit, initial=initial, unit_scale=scale)
