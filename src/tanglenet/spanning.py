r"""Spanning clusters in boxes with walls, one object at a time (Newman–Ziff order).

The classical way thresholds of plates and disks were measured (e.g. Yi & Tawerghi, PRE 79,
041134 (2009)): objects with centres uniform in a cube of side L with hard walls; a cluster
*spans* direction a when it touches both faces normal to a.  An object touches the face
:math:`x_a = 0` when its extent along a reaches it: the half-extent of a sphere of diameter D
is D/2, that of a thin disk or circle of diameter D with unit normal n is
:math:`(D/2)\sqrt{1 - n_a^2}`.

As in :mod:`tanglenet.sweep`, the first m objects of a configuration drawn at the largest
density are a uniform sample at density :math:`m v_{\rm ex}/V`, so one pass of a union-find
that also ORs six face bits per cluster gives, for each sample, the number of objects at which
a spanning cluster first appears: in x (one fixed direction), in any direction, and in all
three directions by one cluster.  These are drop-in replacements for the wrapping indices of a
periodic sweep, so :func:`tanglenet.fss.spanning_threshold` reuses
:func:`tanglenet.fss.wrapping_threshold` (crossings of the fixed-density spanning
probabilities of consecutive sizes, and the mean spanning density extrapolated as
:math:`\eta_c + a L^{-1/\nu}`).

This is an independent implementation (its own union-find, no image offsets), used to test
boundary-condition effects on thresholds: walls shift finite-size estimates, and the
extrapolation in L removes the shift only up to corrections to scaling.
"""

from __future__ import annotations

import numba
import numpy as np
import pandas as pd

from .clusters import csr_by_later, find_root
from .geometry import Box
from .models import box_for, draw_configuration, excluded_volume, links_of
from .shapes import get_shape

__all__ = ["SPAN_KINDS", "face_bits", "first_spanning", "spanning_sweep", "spanning_samples"]

#: Directions of the first-spanning indices (the same keys as a periodic sweep's first wrapping).
SPAN_KINDS = ("any", "x", "y", "z", "all")


def face_bits(model: str, positions, normals, *, box: Box, diameter: float = 1.0) -> np.ndarray:
    """Six face bits per object: bit 2a = touches the low face normal to axis a, 2a+1 the high one."""
    shape = get_shape(model)
    if box.periodic:
        raise ValueError("spanning needs a box with walls (periodic=False); in a periodic box use wrapping")
    pos = np.asarray(positions, dtype=np.float64)
    ext = shape.half_extents(normals, len(pos), diameter)
    lo = np.asarray(box.origin)
    hi = lo + np.asarray(box.lengths)
    bits = np.zeros(len(pos), dtype=np.int64)
    for a in range(3):
        bits |= (pos[:, a] - ext[:, a] <= lo[a]).astype(np.int64) << (2 * a)
        bits |= (pos[:, a] + ext[:, a] >= hi[a]).astype(np.int64) << (2 * a + 1)
    return bits


@numba.njit(cache=True)
def _first_spanning(n, start, earlier, bits):
    parent = np.arange(n)
    size = np.ones(n, dtype=np.int64)
    flags = bits.copy()
    out = np.zeros(5, dtype=np.int64)  # any, x, y, z, all (0 = never)
    for m in range(n):
        for p in range(start[m], start[m + 1]):
            ra = find_root(parent, m)
            rb = find_root(parent, earlier[p])
            if ra != rb:
                if size[ra] < size[rb]:
                    ra, rb = rb, ra
                parent[rb] = ra
                size[ra] += size[rb]
                flags[ra] |= flags[rb]
        f = flags[find_root(parent, m)]
        spans = 0
        for a in range(3):
            if (f >> (2 * a)) & 3 == 3:
                spans |= 1 << a
        if spans != 0 and out[0] == 0:
            out[0] = m + 1
        for a in range(3):
            if (spans >> a) & 1 and out[1 + a] == 0:
                out[1 + a] = m + 1
        if spans == 7 and out[4] == 0:
            out[4] = m + 1
            break
    return out


def first_spanning(n: int, edges, bits) -> dict:
    """Number of objects (added in row order) at which a spanning cluster first appears.

    Returns ``{"any", "x", "y", "z", "all"}`` -> m (0 if it never happens).  Only the cluster of
    the object just added can change, so checking it after each addition is exact.
    """
    e = np.ascontiguousarray(np.asarray(edges, dtype=np.int64).reshape(-1, 2))
    start, earlier = csr_by_later(int(n), e)
    res = _first_spanning(int(n), start, earlier, np.asarray(bits, dtype=np.int64))
    return dict(zip(SPAN_KINDS, (int(v) for v in res)))


def spanning_sweep(model: str, n: int, *, max_density: float, rng=None, diameter: float = 1.0) -> dict:
    """One sample: N objects in the walled cube where they reach ``max_density``; first spanning
    indices (see :func:`first_spanning`) plus the box volume and excluded volume."""
    if not isinstance(n, (int, np.integer)) or isinstance(n, bool) or n <= 0:
        raise ValueError(f"N must be a positive integer, got {n!r}")
    if not (np.isfinite(max_density) and max_density > 0):
        raise ValueError(f"the largest density must be finite and > 0, got {max_density!r}")
    vex = excluded_volume(model, diameter)
    box = box_for(model, int(n), float(max_density), periodic=False, diameter=diameter)
    pos, nrm = draw_configuration(model, int(n), box, rng=rng)
    bits = face_bits(model, pos, nrm, box=box, diameter=diameter)
    edges = links_of(model, pos, nrm, box=box, diameter=diameter)
    first = first_spanning(int(n), edges, bits)
    return {"n": int(n), "volume": box.volume, "excluded_volume": vex, **{f"first_span_{k}": v for k, v in first.items()}}


def spanning_samples(model: str, sizes, samples, *, max_density: float, seed: int, diameter: float = 1.0,
                     progress: bool = False) -> pd.DataFrame:
    """Single-pass spanning sweeps for several sizes; sample k of size index i uses
    ``SeedSequence(seed, spawn_key=(i, k))``.  One row per sample."""
    sizes = [int(s) for s in sizes]
    counts = [int(samples)] * len(sizes) if np.ndim(samples) == 0 else [int(s) for s in samples]
    if len(counts) != len(sizes):
        raise ValueError(f"give one sample count or one per size ({len(sizes)}), got {samples!r}")
    rows = []
    for i, (n, t) in enumerate(zip(sizes, counts)):
        it = range(t)
        if progress:
            from tqdm.auto import tqdm

            it = tqdm(it, desc=f"N={n}")
        for k in it:
            r = spanning_sweep(model, n, max_density=max_density, rng=np.random.SeedSequence(int(seed), spawn_key=(i, k)),
                               diameter=diameter)
            rows.append({"size": i, "sample": k, **r})
    return pd.DataFrame(rows)
