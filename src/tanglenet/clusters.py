r"""Union-find and cluster labels: every union-find of the package.

A weighted union-find (union by size, path halving) merges the two ends of every edge;
cost O(M alpha(N)).  Variants for the single-pass sweeps: :func:`find_sized` (a root holds -size
in the parent array), :func:`find_offset` (each node keeps its image offset to its parent, for
wrapping), :func:`find_record` (parent and offset packed in one record, the periodic sweep's
layout), and :func:`csr_by_later` (links grouped by their later end, the order objects arrive).  Cluster labels are numbered 0, 1, ... in the order of the first node of
each cluster, so the labelling depends only on the graph, not on the edge order.

:func:`label_cell_links` is the parallel labelling of a sample (issue 21): the links of the cell
pass, still in the cell-sorted numbering and grouped by chunks of cells, are merged chunk by chunk
in parallel (a chunk's union-find touches only its own nodes), the few links between chunks
serially, and the labels are numbered by first node in parallel passes: the same labels as
:func:`label_clusters`, for any number of threads.
"""

from __future__ import annotations

import time

import numba
import numpy as np

from .compiled import builds

__all__ = ["find_root", "union", "label_clusters", "cluster_sizes", "validate_edges", "find_sized", "find_offset",
           "find_record", "pack_offset", "unpack_offset", "fits_packed", "csr_by_later", "label_cell_links",
           "PARALLEL_MIN_N"]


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


# ---------------------------------------------------------------------------------------
# The parallel labelling of the cell pass (tanglenet.neighbors.CellLinks)
# ---------------------------------------------------------------------------------------

#: Below this many nodes the serial builds run (thread start-up costs more than the work), as in
#: :mod:`tanglenet.neighbors`.  Same results either way.
PARALLEL_MIN_N = 50_000


@numba.njit(cache=True, inline="always")
def _link_first(parent, order, a, b):
    """Merge the sets of sorted positions a and b; the root is the one with the smaller original row,
    so every root is its cluster's first node (linking by index, path halving)."""
    ra = find_root(parent, a)
    rb = find_root(parent, b)
    if ra == rb:
        return
    if order[rb] < order[ra]:
        ra, rb = rb, ra
    parent[rb] = ra


def _chunk_unions_py(parent, order, edges, bounds, offsets, cross):
    """Per chunk (in parallel): merge its links with both ends in the chunk; count the others."""
    nchunk = bounds.shape[0] - 1
    for ch in numba.prange(nchunk):
        lo = bounds[ch]
        hi = bounds[ch + 1]
        for q in range(lo, hi):
            parent[q] = q
        x = 0
        for k in range(offsets[ch], offsets[ch + 1]):
            b = edges[k, 1]
            if lo <= b < hi:
                _link_first(parent, order, edges[k, 0], b)
            else:
                x += 1
        cross[ch] = x


def _split_py(order, edges, bounds, offsets, xoff, xbuf):
    """Per chunk (in parallel): copy its links to other chunks into ``xbuf``; rewrite every link as its
    original rows ``(min, max)``."""
    nchunk = bounds.shape[0] - 1
    for ch in numba.prange(nchunk):
        lo = bounds[ch]
        hi = bounds[ch + 1]
        w = xoff[ch]
        for k in range(offsets[ch], offsets[ch + 1]):
            a = edges[k, 0]
            b = edges[k, 1]
            if not (lo <= b < hi):
                xbuf[w, 0] = a
                xbuf[w, 1] = b
                w += 1
            i = order[a]
            j = order[b]
            if i < j:
                edges[k, 0] = i
                edges[k, 1] = j
            else:
                edges[k, 0] = j
                edges[k, 1] = i


@numba.njit(cache=True)
def _cross_unions(parent, order, xbuf):
    for k in range(xbuf.shape[0]):
        _link_first(parent, order, xbuf[k, 0], xbuf[k, 1])


@numba.njit(cache=True)
def _walk_root(parent, q):
    """The root of q without changing the array (safe beside other readers).

    ``r`` is an int64 from the start: a ``prange`` index is unsigned, and numba types the union of
    uint64 and int32 as float64 - the walk written inline in the ``prange`` body never ended."""
    r = np.int64(q)
    while parent[r] != r:
        r = parent[r]
    return r


def _first_nodes_py(parent, order, first, nblock):
    """first[order[q]] = order[root of q]: each node's cluster as its first node (read-only walks), and
    the number of roots (first nodes) in each of ``nblock`` ranges of original rows."""
    n = parent.shape[0]
    for q in numba.prange(n):
        first[order[q]] = order[_walk_root(parent, q)]
    counts = np.zeros(nblock, dtype=np.int64)
    for tt in numba.prange(nblock):
        t = np.int64(tt)
        v0 = t * n // nblock
        v1 = (t + 1) * n // nblock
        c = 0
        for v in range(v0, v1):
            if first[v] == v:
                c += 1
        counts[t] = c
    return counts


def _number_py(first, base):
    """Labels 0, 1, ... by first node: roots get -(label + 1) block by block, the others then read their
    root's, and the roots' signs are restored (each pass in parallel; ``base``: labels before each block)."""
    n = first.shape[0]
    nblock = base.shape[0]
    for tt in numba.prange(nblock):
        t = np.int64(tt)
        v0 = t * n // nblock
        v1 = (t + 1) * n // nblock
        c = base[t]
        for v in range(v0, v1):
            if first[v] == v:
                first[v] = -(c + 1)
                c += 1
    for v in numba.prange(n):
        r = first[v]
        if r >= 0:
            first[v] = -first[r] - 1
    for v in numba.prange(n):
        if first[v] < 0:
            first[v] = -first[v] - 1


@numba.njit(cache=True)
def _sizes(labels, nc):
    sizes = np.zeros(nc, dtype=np.int64)
    for v in range(labels.shape[0]):
        sizes[labels[v]] += 1
    return sizes


_chunk_unions_par, _chunk_unions_ser = builds(_chunk_unions_py)
_split_par, _split_ser = builds(_split_py)
_first_nodes_par, _first_nodes_ser = builds(_first_nodes_py)
_number_par, _number_ser = builds(_number_py)


def label_cell_links(n: int, links, *, seconds: dict | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    r"""Edges, cluster labels and sizes from the cell pass's links (:class:`tanglenet.neighbors.CellLinks`).

    1. Per chunk of cells, in parallel: a union-find over the chunk's own nodes merges the links
       with both ends in the chunk (linking by index: every root is its cluster's first node, in
       the original numbering), and counts the links to other chunks.
    2. Per chunk, in parallel: those links are copied aside and every link is rewritten in place
       as its original rows ``(i, j)``, ``i < j`` (the edges of ``find_links``, in the same order).
    3. Serially: the links between chunks are merged (a few per cent of all).
    4. In parallel: every node's first node (read-only root walks), then labels 0, 1, ... in the
       order of the first nodes (a prefix count over blocks of rows); sizes by one serial count.

    No step depends on the number of threads, so neither does the result: the labels are exactly
    those of :func:`label_clusters` (numbered by first node).

    Parameters
    ----------
    n : int
        Number of nodes.
    links : tanglenet.neighbors.CellLinks
        ``find_links(..., cell_order=True)``; its ``edges`` are rewritten in place.
    seconds : dict, optional
        Filled with the seconds of each step (``local``, ``split``, ``cross``, ``label``) and the
        number of links between chunks (``cross_links``).

    Returns
    -------
    edges : (m, 2) int array
        ``links.edges``, now original rows ``i < j``.
    labels : (n,) int array
        Cluster of each node, numbered by first node.
    sizes : (n_clusters,) int64 array
        Nodes per cluster.

    Examples
    --------
    >>> import numpy as np
    >>> from tanglenet.geometry import Box
    >>> from tanglenet.neighbors import find_links
    >>> pos = np.array([[1.0, 1.0, 1.0], [1.5, 1.0, 1.0], [3.0, 3.0, 3.0], [2.9, 3.0, 3.3]])
    >>> cl = find_links(pos, None, box=Box.cube(4.0), kind="sphere", cell_order=True)
    >>> e, labels, sizes = label_cell_links(4, cl)
    >>> sorted(map(tuple, e.tolist())), labels.tolist(), sizes.tolist()
    ([(0, 1), (2, 3)], [0, 0, 1, 1], [2, 2])
    """
    edges, order, bounds, offsets = links.edges, links.order, links.bounds, links.offsets
    n = int(n)
    if order.shape[0] != n or bounds[-1] != n or offsets[-1] != edges.shape[0]:
        raise ValueError(f"cell links of {order.shape[0]} nodes and {edges.shape[0]} links do not match n = {n}")
    par = n >= PARALLEL_MIN_N
    t0 = time.perf_counter()
    parent = np.empty(n, dtype=order.dtype)
    cross = np.zeros(len(bounds) - 1, dtype=np.int64)
    (_chunk_unions_par if par else _chunk_unions_ser)(parent, order, edges, bounds, offsets, cross)
    t1 = time.perf_counter()
    xoff = np.zeros(len(cross) + 1, dtype=np.int64)
    np.cumsum(cross, out=xoff[1:])
    xbuf = np.empty((int(xoff[-1]), 2), dtype=edges.dtype)
    (_split_par if par else _split_ser)(order, edges, bounds, offsets, xoff, xbuf)
    t2 = time.perf_counter()
    _cross_unions(parent, order, xbuf)
    t3 = time.perf_counter()
    del xbuf
    first = np.empty(n, dtype=order.dtype)
    nblock = max(1, min(n, 4 * numba.get_num_threads())) if par else 1
    counts = (_first_nodes_par if par else _first_nodes_ser)(parent, order, first, nblock)
    del parent
    base = np.zeros(nblock, dtype=np.int64)
    np.cumsum(counts[:-1], out=base[1:])
    (_number_par if par else _number_ser)(first, base)
    sizes = _sizes(first, int(counts.sum()))
    if seconds is not None:
        seconds.update(local=t1 - t0, split=t2 - t1, cross=t3 - t2, label=time.perf_counter() - t3,
                       cross_links=int(xoff[-1]))
    return edges, first, sizes
