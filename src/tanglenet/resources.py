"""Memory a request needs, checked up front: refuse with the estimate instead of an out-of-memory kill.

:func:`require_memory` raises :class:`InsufficientMemoryError` (a ``ValueError``, so the CLI prints
one line and exits with status 2) when an estimate exceeds the memory the machine has available.
"""

from __future__ import annotations

import os

__all__ = ["InsufficientMemoryError", "available_memory", "require_memory", "format_bytes"]


class InsufficientMemoryError(ValueError, MemoryError):
    """A request would need more memory than the machine has available (raised before allocating)."""


def available_memory() -> int:
    """Bytes available for new allocations: ``MemAvailable`` of ``/proc/meminfo`` (Linux), else total RAM."""
    try:
        with open("/proc/meminfo") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except OSError:  # pragma: no cover - not Linux
        pass
    try:  # pragma: no cover
        return int(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES"))
    except (ValueError, OSError, AttributeError):  # pragma: no cover
        return 1 << 62


def format_bytes(nbytes: float) -> str:
    """'149.0 GiB', '3.2 MiB', '7.3 TiB'."""
    for unit, scale in (("TiB", 2**40), ("GiB", 2**30), ("MiB", 2**20), ("KiB", 2**10)):
        if nbytes >= scale:
            return f"{nbytes / scale:.1f} {unit}"
    return f"{int(nbytes)} B"


def require_memory(nbytes: float, what: str, remedy: str, *, available: int | None = None,
                   fraction: float = 0.8) -> None:
    """Raise :class:`InsufficientMemoryError` if ``nbytes`` exceeds ``fraction`` of the available memory.

    The message is one line: what was asked, the estimate, what is available, and ``remedy`` (the
    option that avoids the allocation).  ``available`` overrides :func:`available_memory` (tests).
    """
    avail = available_memory() if available is None else int(available)
    if nbytes > fraction * avail:
        raise InsufficientMemoryError(f"{what} needs about {format_bytes(nbytes)} of memory, more than the "
                                      f"{format_bytes(avail)} available; {remedy}")
