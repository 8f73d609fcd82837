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
from .progress import progress_bar
from .shapes import get_shape

__all__ = ["SPAN_KINDS", "face_bits", "first_spanning", "spanning_sweep", "spanning_samples"]

#: Directions of the first-spanning indices (the same keys as a periodic sweep's first wrapping).
SPAN_KINDS = ("any", "x", "y", "z", "all")


def face_bits(model: str, positions, normals, *, box: Box, diameter: float = 1.0) -> np.ndarray:
    r"""Six face bits per object: bit 2a = touches the low face normal to axis a, 2a+1 the high one.

    An object touches the face :math:`x_a = x_{a,0}` when :math:`x_a - h_a \le x_{a,0}` (and the high
    face when :math:`x_a + h_a \ge x_{a,0} + L_a`), :math:`h_a` its half-extent along a
    (:meth:`tanglenet.shapes.Shape.half_extents`: D/2 for a sphere,
    :math:`(D/2)\sqrt{1-n_a^2}` for a ring or disk of unit normal n).  Cost O(N).

    Parameters
    ----------
    model : str
        A registered shape (``ring``, ``sphere``, ``disk``, ...).
    positions : (N, 3) array_like
        Centres, in units of the diameter's length.
    normals : (N, 3) array_like or None
        Unit normals of oriented shapes (None for spheres).
    box : Box
        Keyword-only.  A box with walls (``periodic=False``).
    diameter : float, optional
        Keyword-only.  Object diameter D (default 1).

    Returns
    -------
    (N,) int64 array
        Bits 0..5 (x low, x high, y low, y high, z low, z high).

    Raises
    ------
    ValueError
        For a periodic box, or an unknown model.

    References
    ----------
    W. Yi & E. Tawerghi, Phys. Rev. E 79, 041134 (2009), doi:10.1103/PhysRevE.79.041134 (spanning clusters in a walled cube).

    Examples
    --------
    >>> import numpy as np
    >>> from tanglenet.geometry import Box
    >>> pos = np.array([[0.2, 1.0, 1.0], [1.0, 1.0, 1.9]])
    >>> face_bits("sphere", pos, None, box=Box.cube(2.0)).tolist()  # x low; z high
    [1, 32]
    """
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
    r"""Number of objects (added in row order) at which a spanning cluster first appears.

    Returns ``{"any", "x", "y", "z", "all"}`` -> m (0 if it never happens).  Only the cluster of
    the object just added can change, so checking it after each addition is exact.  A cluster
    spans axis a when the OR of its members' face bits has both bits of a.  Cost
    O(N + M alpha(N)).

    Parameters
    ----------
    n : int
        Number of objects N.
    edges : (M, 2) int array_like
        Links among them (any orientation; nodes ``0..N-1``).
    bits : (N,) int array_like
        Face bits of each object (:func:`face_bits`).

    Returns
    -------
    dict
        ``any`` (some cluster spans some axis), ``x``, ``y``, ``z`` (that axis) and ``all`` (one
        cluster spans all three): the number m of objects at the first such event, 0 if never.

    Raises
    ------
    ValueError
        From the CSR construction, for edges that do not reshape to (M, 2).

    References
    ----------
    M. E. J. Newman & R. M. Ziff, Phys. Rev. E 64, 016706 (2001), doi:10.1103/PhysRevE.64.016706 (one-object-at-a-time sweep); W. Yi & E. Tawerghi, Phys. Rev. E 79, 041134 (2009), doi:10.1103/PhysRevE.79.041134.

    Examples
    --------
    >>> first_spanning(3, [(0, 2), (1, 2)], [1, 2, 0])  # 0 touches x low, 1 x high; joined at m = 3
    {'any': 3, 'x': 3, 'y': 0, 'z': 0, 'all': 0}
    """
    e = np.ascontiguousarray(np.asarray(edges, dtype=np.int64).reshape(-1, 2))
    start, earlier = csr_by_later(int(n), e)
    res = _first_spanning(int(n), start, earlier, np.asarray(bits, dtype=np.int64))
    return dict(zip(SPAN_KINDS, (int(v) for v in res)))


def spanning_sweep(model: str, n: int, *, max_density: float, rng=None, diameter: float = 1.0) -> dict:
    r"""One sample: N objects in the walled cube where they reach ``max_density``; first spanning indices.

    The objects are those of :func:`tanglenet.models.draw_configuration` in the box of
    :func:`tanglenet.models.box_for` (walls); the first m of them are the model at density
    :math:`\eta_m = m v_{\rm ex}/V`.

    Parameters
    ----------
    model : str
        A registered shape.
    n : int
        Objects N (> 0).
    max_density : float
        Keyword-only.  Density :math:`\eta = N v_{\rm ex}/V` the N objects reach (finite, > 0).
    rng : Generator, SeedSequence, int or None, optional
        Keyword-only.  The configuration's random draw.
    diameter : float, optional
        Keyword-only.  Object diameter D (default 1).

    Returns
    -------
    dict
        ``n``, ``volume`` (V), ``excluded_volume`` (:math:`v_{\rm ex}`) and
        ``first_span_{any,x,y,z,all}`` (see :func:`first_spanning`).

    Raises
    ------
    ValueError
        For N not a positive integer, a ``max_density`` not finite and > 0, or an unknown model.

    References
    ----------
    Kim, Wu & Han, Nat. Commun. (2025), doi:10.1038/s41467-025-66228-3, Methods ("Monte Carlo (MC) simulation", walled cube); M. E. J. Newman & R. M. Ziff, Phys. Rev. E 64, 016706 (2001), doi:10.1103/PhysRevE.64.016706; W. Yi & E. Tawerghi, Phys. Rev. E 79, 041134 (2009), doi:10.1103/PhysRevE.79.041134.

    Examples
    --------
    >>> r = spanning_sweep("sphere", 200, max_density=4.0, rng=1)
    >>> sorted(r), r["n"]
    (['excluded_volume', 'first_span_all', 'first_span_any', 'first_span_x', 'first_span_y', 'first_span_z', 'n', 'volume'], 200)
    """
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
    r"""Single-pass spanning sweeps for several sizes; one row per sample.

    Sample k of size index i uses ``SeedSequence(seed, spawn_key=(i, k))``, so a row depends only
    on ``seed`` and its position, not on the other sizes or samples.

    Parameters
    ----------
    model : str
        A registered shape.
    sizes : iterable of int
        Object numbers N, one per size index i.
    samples : int or sequence of int
        Samples per size: one count for all, or one per size.
    max_density : float
        Keyword-only.  Density the N objects reach (finite, > 0).
    seed : int
        Keyword-only.  Root entropy (>= 0).
    diameter : float, optional
        Keyword-only.  Object diameter D (default 1).
    progress : bool, optional
        Keyword-only.  A progress bar per size (default False; tqdm on a terminal, plain lines otherwise).

    Returns
    -------
    pandas.DataFrame
        Columns ``size`` (index i), ``sample`` (k) and those of :func:`spanning_sweep`.

    Raises
    ------
    ValueError
        For a list of sample counts that is not one per size, and the errors of :func:`spanning_sweep`.

    References
    ----------
    M. E. J. Newman & R. M. Ziff, Phys. Rev. E 64, 016706 (2001), doi:10.1103/PhysRevE.64.016706; W. Yi & E. Tawerghi, Phys. Rev. E 79, 041134 (2009), doi:10.1103/PhysRevE.79.041134.

    Examples
    --------
    >>> t = spanning_samples("sphere", [50, 100], 2, max_density=4.0, seed=3)
    >>> t[["size", "sample", "n"]].values.tolist()
    [[0, 0, 50], [0, 1, 50], [1, 0, 100], [1, 1, 100]]
    """
    sizes = [int(s) for s in sizes]
    counts = [int(samples)] * len(sizes) if np.ndim(samples) == 0 else [int(s) for s in samples]
    if len(counts) != len(sizes):
        raise ValueError(f"give one sample count or one per size ({len(sizes)}), got {samples!r}")
    rows = []
    for i, (n, t) in enumerate(zip(sizes, counts)):
        bar = progress_bar(total=t, desc=f"N={n}", unit="sweep", enabled=bool(progress))
        for k in range(t):
            r = spanning_sweep(model, n, max_density=max_density, rng=np.random.SeedSequence(int(seed), spawn_key=(i, k)),
                               diameter=diameter)
            rows.append({"size": i, "sample": k, **r})
            bar.update(1)
        bar.close()
    return pd.DataFrame(rows)
