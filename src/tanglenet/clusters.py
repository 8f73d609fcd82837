r"""Union-find and cluster labels: every union-find of the package.

A weighted union-find (union by size, path halving) merges the two ends of every edge;
cost O(M alpha(N)).  Variants for the single-pass sweeps: :func:`find_sized` (a root holds -size
in the parent array), :func:`find_offset` (each node keeps its image offset to its parent, for
wrapping), :func:`find_record` (parent and offset packed in one record, the periodic sweep's
layout), and :func:`csr_by_later` (links grouped by their later end, the order objects arrive).  Cluster labels are numbered 0, 1, ... in the order of the first node of
each cluster, so the labelling depends only on the graph, not on the edge order.
"""

from __future__ import annotations

import numba
import numpy as np

__all__ = ["find_root", "union", "label_clusters", "cluster_sizes", "validate_edges", "find_sized", "find_offset",
           "find_record", "pack_offset", "unpack_offset", "fits_packed", "csr_by_later"]


@numba.njit(cache=True, inline="always")
def find_root(parent, a):
    while parent[a] != a:
        parent[a] = parent[parent[a]]
        a = parent[a]
    return a


@numba.njit(cache=True, inline="always")
def union(parent, size, a, b):
    """Merge the sets of a and b; return the new root (or -1 if already together)."""
    ra = find_root(parent, a)
    rb = find_root(parent, b)
    if ra == rb:
        return -1
    if size[ra] < size[rb] or (size[ra] == size[rb] and rb < ra):
        ra, rb = rb, ra
    parent[rb] = ra
    size[ra] += size[rb]
    return ra


@numba.njit(cache=True)
def _label(n, edges):
    parent = np.empty(n, dtype=edges.dtype)
    for v in range(n):
        parent[v] = v
    size = np.ones(n, dtype=edges.dtype)
    for e in range(edges.shape[0]):
        union(parent, size, edges[e, 0], edges[e, 1])
    # reuse `size` as the root -> label map
    for v in range(n):
        size[v] = -1
    labels = np.empty(n, dtype=edges.dtype)
    nc = 0
    for v in range(n):
        r = find_root(parent, v)
        if size[r] < 0:
            size[r] = nc
            nc += 1
        labels[v] = size[r]
    sizes = np.zeros(nc, dtype=np.int64)
    for v in range(n):
        sizes[labels[v]] += 1
    return labels, sizes


def validate_edges(n: int, edges, *, allow_duplicates: bool = True) -> np.ndarray:
    """Return edges as a contiguous (m, 2) integer array; raise ``ValueError`` on bad input.

    Rejects non-integer or out-of-range node indices (naming the first bad row) and
    self-loops.  Duplicate edges are accepted (they do not change clusters).
    """
    if not isinstance(n, (int, np.integer)) or n <= 0:
        raise ValueError(f"the number of nodes must be a positive integer, got {n!r}")
    e = np.asarray(edges)
    if e.size == 0:
        return np.zeros((0, 2), dtype=np.int64)
    if e.ndim != 2 or e.shape[1] != 2:
        raise ValueError(f"edges must have shape (m, 2), got {e.shape}")
    if not np.issubdtype(e.dtype, np.integer):
        if not np.all(np.isfinite(e)) or np.any(e != np.round(e)):
            raise ValueError("edge endpoints must be integers")
        e = e.astype(np.int64)
    bad = (e < 0) | (e >= n)
    if bad.any():
        row = int(np.argmax(bad.any(axis=1)))
        raise ValueError(f"edge {row} = {e[row].tolist()} names a node outside 0..{n - 1}")
    loops = e[:, 0] == e[:, 1]
    if loops.any():
        row = int(np.argmax(loops))
        raise ValueError(f"edge {row} = {e[row].tolist()} is a self-loop")
    return np.ascontiguousarray(e)


def label_clusters(n: int, edges) -> tuple[np.ndarray, np.ndarray]:
    """Connected components of the graph (n nodes, edge list).

    Returns ``(labels, sizes)``: ``labels[v]`` in 0..n_clusters-1, numbered by first node, and
    ``sizes[c]`` the number of nodes in cluster c.
    """
    e = validate_edges(n, edges)
    if e.shape[0] == 0:
        return np.arange(n, dtype=np.int64), np.ones(n, dtype=np.int64)
    if n < 2**31 - 1 and e.dtype != np.int32:
        e = e.astype(np.int32)
    elif n >= 2**31 - 1 and e.dtype != np.int64:
        e = e.astype(np.int64)
    return _label(int(n), e)


def cluster_sizes(n: int, edges) -> np.ndarray:
    """Cluster sizes, largest first."""
    _, sizes = label_clusters(n, edges)
    return np.sort(sizes)[::-1]


# ---------------------------------------------------------------------------------------
# The variants of the single-pass sweeps (tanglenet.sweep, tanglenet.spanning)
# ---------------------------------------------------------------------------------------

@numba.njit(cache=True)
def csr_by_later(n, edges):
    """Edges (i, j) regrouped by max(i, j): start (n+1,) and the earlier ends (M,), edges' dtype.

    A counting sort: one pass counts links per later end, one writes the earlier ends in edge order.
    """
    m = edges.shape[0]
    start = np.zeros(n + 1, dtype=np.int64)
    for e in range(m):
        a = edges[e, 0]
        b = edges[e, 1]
        hi = a if a > b else b
        start[hi + 1] += 1
    for v in range(n):
        start[v + 1] += start[v]
    fill = start[:-1].copy()
    earlier = np.empty(m, dtype=edges.dtype)
    for e in range(m):
        a = edges[e, 0]
        b = edges[e, 1]
        hi = a if a > b else b
        lo = b if a > b else a
        k = fill[hi]
        earlier[k] = lo
        fill[hi] = k + 1
    return start, earlier


@numba.njit(cache=True, inline="always")
def find_offset(parent, off, a):
    """Root of a and the image offset I(a) - I(root), with path halving (offsets kept exact)."""
    ox = 0
    oy = 0
    oz = 0
    x = a
    while parent[x] != x:
        p = parent[x]
        g = parent[p]
        if g != p:
            # point x at its grandparent: its offset becomes relative to g
            off[x, 0] += off[p, 0]
            off[x, 1] += off[p, 1]
            off[x, 2] += off[p, 2]
            parent[x] = g
        ox += off[x, 0]
        oy += off[x, 1]
        oz += off[x, 2]
        x = parent[x]
    return x, ox, oy, oz


@numba.njit(cache=True, inline="always")
def fits_packed(ox, oy, oz, width):
    """Whether all three offsets lie in -2^(width-1)..2^(width-1) - 1 (one field each)."""
    half = 1 << (width - 1)
    return ((ox + half) | (oy + half) | (oz + half)) >> width == 0


@numba.njit(cache=True, inline="always")
def pack_offset(ox, oy, oz, width):
    return ox + (oy << width) + (oz << (2 * width))


@numba.njit(cache=True, inline="always")
def unpack_offset(v, width):
    """The three fields of a packed offset (inverse of ``pack_offset`` for offsets that fit)."""
    half = 1 << (width - 1)
    mask = (1 << width) - 1
    ox = ((v + half) & mask) - half
    r = (v - ox) >> width
    oy = ((r + half) & mask) - half
    return ox, oy, (r - oy) >> width


@numba.njit(cache=True, inline="always")
def find_record(rec, a, width):
    """Root of a and I(a) - I(root) in the node records of the periodic sweep, with path halving.

    ``rec[x] = (parent, offset to the parent)`` for a non-root x, the offset packed ``width``
    bits per axis; a root holds ``(-size, wrap bits)``.  Pointing x at its grandparent adds the
    parent's offset to x's (skipped where the sum would not fit).
    """
    ox = 0
    oy = 0
    oz = 0
    x = a
    while True:
        p = rec[x, 0]
        if p < 0:
            return x, ox, oy, oz
        vx, vy, vz = unpack_offset(np.int64(rec[x, 1]), width)
        g = rec[p, 0]
        if g >= 0:
            ux, uy, uz = unpack_offset(np.int64(rec[p, 1]), width)
            if fits_packed(vx + ux, vy + uy, vz + uz, width):
                vx += ux
                vy += uy
                vz += uz
                rec[x, 0] = g
                rec[x, 1] = pack_offset(vx, vy, vz, width)
                p = g
        ox += vx
        oy += vy
        oz += vz
        x = p


@numba.njit(cache=True, inline="always")
def find_sized(parent, a):
    """Root of a with path halving; a root holds -size in ``parent``."""
    x = a
    while True:
        p = parent[x]
        if p < 0:
            return x
        g = parent[p]
        if g < 0:
            return p
        parent[x] = g
        x = g
