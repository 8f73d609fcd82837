r"""Random numbers generated in parallel, the same for any number of threads (issue 21, part 4).

The rows ``0..n-1`` are cut into blocks of ``block_size`` rows (fixed, independent of the thread
count); block ``b`` is filled by its own generator, ``PCG64(SeedSequence(entropy,
spawn_key=spawn_key + (b,)))``, so the output depends only on ``(entropy, spawn_key, n,
block_size)``, never on how many threads filled it or in which order.  numpy releases the GIL
while it fills an array, so a thread pool runs the blocks in parallel.

Measured (N = 10^6 rows of 5 doubles, 2 cores, load ~0.9 with a benchmark alongside): 0.027 s
on 2 threads, 0.041 s on 1, against 0.029 s for one ``Generator.random`` call - filling memory
is most of the cost.

:func:`block_configuration` is the configuration draw of ``tanglenet.models.sample(...,
streams="blocks")``: block ``b`` of objects takes its positions and then its orientations from one
generator of its own.  The default ``streams="single"`` keeps the one generator of the whole
configuration (every seeded result of the package before issue 21 depends on it).
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor

import numba
import numpy as np

from .random import resolve_entropy

__all__ = ["BLOCK_SIZE", "CELL_GROUP", "CONFIGURATION_KEY", "block_random", "block_unit_vectors", "block_configuration",
           "block_generator", "cell_configuration",
           "sincos_2pi", "unit_vectors_from_uniforms"]

BLOCK_SIZE = 1 << 16
"""Rows per block: 65536 rows of 3 doubles (1.5 MiB) - large enough that a block's fill dwarfs the
thread hand-off, small enough to balance two to sixteen threads at N = 10^6."""


#: The spawn-key entry of a configuration's block streams: block ``b`` of the configuration drawn from
#: entropy ``e`` with spawn key ``k`` uses ``SeedSequence(e, spawn_key=k + (CONFIGURATION_KEY, b))``
#: (``k + (1,)`` is the observables' stream of a sample, :func:`tanglenet.observables.compute_observables`).
CONFIGURATION_KEY = 2


def block_generator(entropy: int, spawn_key: tuple[int, ...], b: int) -> np.random.Generator:
    """The generator of block ``b``: ``PCG64(SeedSequence(entropy, spawn_key=spawn_key + (b,)))``."""
    return np.random.Generator(np.random.PCG64(np.random.SeedSequence(int(entropy),
                                                                      spawn_key=tuple(spawn_key) + (int(b),))))


def _fill(out, entropy, spawn_key, b, block_size):
    lo = b * block_size
    hi = min(out.shape[0], lo + block_size)
    block_generator(entropy, spawn_key, b).random(out=out[lo:hi])


def block_random(n: int, columns: int = 1, *, entropy: int | None, spawn_key: tuple[int, ...] = (),
                 block_size: int = BLOCK_SIZE, threads: int | None = None) -> np.ndarray:
    r"""``(n, columns)`` uniform doubles in [0, 1), block ``b`` of rows from spawn key ``spawn_key + (b,)``.

    ``threads`` (default: ``os.cpu_count()``) changes the speed, never the values.  ``entropy``
    None draws fresh entropy (not recorded here: pass an integer to reproduce).
    """
    n = int(n)
    if n < 0 or int(columns) < 1:
        raise ValueError(f"need n >= 0 and columns >= 1, got n = {n}, columns = {columns}")
    if int(block_size) < 1:
        raise ValueError(f"block_size must be >= 1, got {block_size}")
    entropy = resolve_entropy(entropy)
    key = tuple(int(k) for k in spawn_key)
    out = np.empty((n, int(columns)), dtype=np.float64)
    nblocks = -(-n // int(block_size))
    threads = max(1, min(nblocks, int(threads or os.cpu_count() or 1)))
    _each(lambda b: _fill(out, entropy, key, b, int(block_size)), range(nblocks), threads)
    return out


#: Taylor coefficients of sin r / r and cos r in z = r^2 on |r| <= pi/4 (to r^17 and r^16: the first
#: term left out is below 1e-18 there, far under half an ulp of the result).
_S1, _S2, _S3, _S4, _S5, _S6, _S7, _S8 = ((-1.0) ** k / float(math.factorial(2 * k + 1)) for k in range(1, 9))
_C1, _C2, _C3, _C4, _C5, _C6, _C7, _C8 = ((-1.0) ** k / float(math.factorial(2 * k)) for k in range(1, 9))
_HALF_PI = 1.5707963267948966


@numba.njit(cache=True, inline="always")
def sincos_2pi(v):
    r"""``(cos 2 pi v, sin 2 pi v)`` for ``v`` in ``[0, 1]`` by IEEE arithmetic alone (no C library).

    The turn is cut into quarters exactly: ``t = 4 v`` and ``q = round(t)`` are exact, so is
    ``t - q`` in ``[-1/2, 1/2]``; ``r = (t - q) pi / 2`` (one rounding) lies in ``[-pi/4, pi/4]``,
    where the Taylor polynomials of sin and cos (to r^17 and r^16) are exact to well under an ulp,
    and the quarter ``q mod 4`` swaps and signs them.  Error against the exact value: at most a few
    1e-16 (``tests/test_parallel_random.py``), smaller than ``cos(2 * pi * v)`` by the C library,
    which first rounds the angle 2 pi v (up to 4.4e-16 of error near 2 pi).  Only additions,
    multiplications and one floor, none fused: the same bits on every platform, which the C
    library's cos and sin do not promise (issue 21; :func:`unit_vectors_from_uniforms` on 10^6 rows
    0.015 s against 0.028 s with the C library, one thread, best of 9).

    Examples
    --------
    >>> import math
    >>> c, s = sincos_2pi(0.125)
    >>> abs(c - math.sqrt(0.5)) < 2e-16 and abs(s - math.sqrt(0.5)) < 2e-16
    True
    >>> sincos_2pi(0.5)
    (-1.0, -0.0)
    """
    t = 4.0 * v
    q = np.floor(t + 0.5)
    r = (t - q) * _HALF_PI
    z = r * r
    sn = r + r * z * (_S1 + z * (_S2 + z * (_S3 + z * (_S4 + z * (_S5 + z * (_S6 + z * (_S7 + z * _S8)))))))
    cs = 1.0 + z * (_C1 + z * (_C2 + z * (_C3 + z * (_C4 + z * (_C5 + z * (_C6 + z * (_C7 + z * _C8)))))))
    quarter = np.int64(q) & 3
    odd = (quarter & 1) == 1
    c = sn if odd else cs
    s = cs if odd else sn
    c = -c if (quarter == 1 or quarter == 2) else c
    s = -s if quarter >= 2 else s
    return c, s


@numba.njit(cache=True, inline="always")
def unit_vector(u0, u1):
    r"""The unit vector of the uniforms ``(u0, u1)``: :math:`\cos\theta = 2u_0 - 1`, :math:`\phi = 2\pi u_1`."""
    cos_t = 2.0 * u0 - 1.0
    sin_t = np.sqrt(max(0.0, 1.0 - cos_t * cos_t))
    c, s = sincos_2pi(u1)
    return sin_t * c, sin_t * s, cos_t


@numba.njit(cache=True, nogil=True)
def _unit_vectors_kernel(u, out):
    for p in range(u.shape[0]):
        out[p, 0], out[p, 1], out[p, 2] = unit_vector(u[p, 0], u[p, 1])


def unit_vectors_from_uniforms(u: np.ndarray) -> np.ndarray:
    r"""Unit vectors ``(n, 3)`` from uniforms ``u`` of shape ``(n, 2)``: :math:`\cos\theta = 2u_0 - 1`,
    :math:`\phi = 2\pi u_1` (:func:`tanglenet.geometry.random_unit_vectors`).

    One compiled pass without the GIL and without temporary arrays, cos and sin of :math:`\phi` by
    :func:`sincos_2pi` (IEEE arithmetic only: the same bits on every platform).  Until session 13 the
    C library's cos and sin of the rounded angle; the normals of a seed differ from those in the last
    bit or two (``tests/test_draws_reproducible.py`` pins both the new normals and the unchanged links).
    Measured on 10^6 draws on this project's 2-core machine: 0.015 s, against 0.028 s with the C
    library and 0.056 s for the numpy expressions (issue 21)."""
    u = np.ascontiguousarray(u, dtype=np.float64)
    if u.ndim != 2 or u.shape[1] != 2:
        raise ValueError(f"need uniforms of shape (n, 2), got {u.shape}")
    out = np.empty((u.shape[0], 3), dtype=np.float64)
    _unit_vectors_kernel(u, out)
    return out


def block_unit_vectors(n: int, *, entropy: int | None, spawn_key: tuple[int, ...] = (),
                       block_size: int = BLOCK_SIZE, threads: int | None = None) -> np.ndarray:
    r"""``(n, 3)`` unit vectors uniform on the sphere from :func:`block_random` (``cos theta = 2x - 1``,
    ``phi = 2 pi y``, as :func:`tanglenet.geometry.random_unit_vectors`)."""
    return unit_vectors_from_uniforms(block_random(n, 2, entropy=entropy, spawn_key=spawn_key,
                                                   block_size=block_size, threads=threads))


def _threads(threads, nblocks):
    if threads is None:  # the numba thread count drives both pools: numba.set_num_threads(1) is serial
        threads = numba.get_num_threads()
    if isinstance(threads, bool) or int(threads) != threads or int(threads) < 1:
        raise ValueError(f"threads must be a positive integer, got {threads!r}")
    return max(1, min(nblocks, int(threads)))


def _each(fn, indices, threads: int) -> None:
    """``fn(i)`` for every ``i`` of ``indices``: in order on one thread, or on a pool of ``threads``."""
    if threads == 1:
        for i in indices:
            fn(i)
    else:
        with ThreadPoolExecutor(max_workers=threads) as pool:
            list(pool.map(fn, indices))


def block_configuration(n: int, lengths, orientations: Callable[..., np.ndarray | None], *, entropy: int,
                        spawn_key: tuple[int, ...] = (), block_size: int = BLOCK_SIZE,
                        threads: int | None = None) -> tuple[np.ndarray, np.ndarray | None]:
    r"""``n`` centres uniform in ``[0, L_x) x [0, L_y) x [0, L_z)`` and their orientations, by blocks.

    Block ``b`` holds objects ``b * block_size`` to ``(b + 1) * block_size - 1``; its generator
    (:func:`block_generator` with ``spawn_key``) first fills the block's ``(rows, 3)`` positions
    (uniforms times the box lengths, as the single stream), then draws the block's orientations
    with ``orientations(rows, rng=generator)`` (a shape's ``sample_orientations``; None for
    spheres).  The blocks are drawn by a thread pool (numpy releases the GIL while it fills and
    transforms an array): the result depends on ``(entropy, spawn_key, n, block_size)`` only, never on
    ``threads`` or on the order in which the blocks ran.

    Parameters
    ----------
    n : int
        Number of objects (>= 0).
    lengths : (3,) array_like
        Box edge lengths (the box origin is 0).
    orientations : callable
        ``orientations(rows, rng=generator)`` -> ``(rows, k)`` array or None.
    entropy : int
        Root ``SeedSequence`` entropy (recorded by the caller).
    spawn_key : tuple of int
        The configuration's spawn key; ``tanglenet.models.sample`` passes ``key + (CONFIGURATION_KEY,)``.
    block_size : int
        Objects per block (fixed: part of what the draw depends on).
    threads : int, optional
        Threads of the pool (default ``numba.get_num_threads()``): the speed, never the values.

    Returns
    -------
    positions : (n, 3) float array
    orientations : (n, k) float array or None

    Raises
    ------
    ValueError
        For ``n < 0``, ``block_size < 1``, ``threads < 1`` or an orientation draw of the wrong length.

    Examples
    --------
    >>> from tanglenet.geometry import random_unit_vectors
    >>> pos, nrm = block_configuration(10, [2.0, 2.0, 2.0], random_unit_vectors, entropy=3, block_size=4)
    >>> pos.shape, nrm.shape, bool((pos < 2.0).all())
    ((10, 3), (10, 3), True)
    >>> p1, n1 = block_configuration(10, [2.0, 2.0, 2.0], random_unit_vectors, entropy=3, block_size=4, threads=1)
    >>> bool((p1 == pos).all() and (n1 == nrm).all())
    True
    """
    n = int(n)
    if n < 0:
        raise ValueError(f"need n >= 0 objects, got {n}")
    if isinstance(block_size, bool) or int(block_size) < 1:
        raise ValueError(f"block_size must be >= 1, got {block_size}")
    bs = int(block_size)
    entropy = int(entropy)
    key = tuple(int(k) for k in spawn_key)
    lengths = np.asarray(lengths, dtype=np.float64).reshape(3)
    positions = np.empty((n, 3), dtype=np.float64)
    nblocks = -(-n // bs)
    threads = _threads(threads, max(nblocks, 1))
    if n == 0:
        return positions, orientations(0, rng=block_generator(entropy, key, 0))

    def draw(b):
        lo, hi = b * bs, min(n, (b + 1) * bs)
        gen = block_generator(entropy, key, b)
        p = positions[lo:hi]
        gen.random(out=p)
        p *= lengths
        o = orientations(hi - lo, rng=gen)
        if o is not None and len(o) != hi - lo:
            raise ValueError(f"the orientation draw gave {len(o)} rows for a block of {hi - lo}")
        return o

    def rest(fn):
        """``fn`` on blocks 1 .. nblocks - 1, serially or on ``threads`` threads."""
        _each(fn, range(1, nblocks), threads)

    first = draw(0)
    if first is None:  # a shape without orientation (spheres): positions only
        rest(draw)
        return positions, None
    out = np.empty((n,) + first.shape[1:], dtype=first.dtype)
    out[:len(first)] = first

    def draw_into(b):
        o = draw(b)
        out[b * bs:b * bs + len(o)] = o

    rest(draw_into)
    return positions, out


CELL_GROUP = 1 << 14
"""Cells per group of :func:`cell_configuration`: 16384 cells (about 28 000 rings at the ring
threshold, ~1.3 MiB of positions and normals: the group's local sort stays in cache; measured at
N = 10^6 on 2 cores: 0.050 s against 0.058 s for 4096 cells and 0.054 s for 65536)."""


@numba.njit(cache=True, nogil=True)
def _place_group(u, k, make_normals, first_cell, group_cells, mx, row_y, row_z, widths, lengths, src, out_pos,
                 out_src, start, lo):
    """Sort the group's ``k`` objects into their cells and write them at ``out_pos[lo:]``, cell by cell,
    with their orientations alongside; ``start[first_cell + j]`` becomes the row of cell j's first.

    ``u`` is flat: first the ``(k, 4)`` uniforms of the objects (``u[4p]`` picks one of the group's cells,
    uniformly, ``u[4p + 1 : 4p + 4]`` the place inside it); with ``make_normals`` then the ``(k, 2)``
    uniforms of their unit normals (:func:`unit_vector`; ``random(6 k)`` gives the numbers of
    ``random((k, 4))`` and then ``random((k, 2))``, so the normals are bit for bit those of
    ``random_unit_vectors`` drawn after the places, without a temporary array); otherwise the rows of
    ``src`` are copied."""
    w = 4 * k
    cnt = np.zeros(group_cells + 1, dtype=np.int64)
    cell = np.empty(k, dtype=np.int64)
    for p in range(k):
        j = np.int64(u[4 * p] * group_cells)
        if j >= group_cells:
            j = group_cells - 1
        cell[p] = j
        cnt[j + 1] += 1
    for j in range(group_cells):
        cnt[j + 1] += cnt[j]
    for j in range(group_cells):
        start[first_cell + j] = lo + cnt[j]
    for p in range(k):
        j = cell[p]
        q = lo + cnt[j]
        cnt[j] += 1
        c = first_cell + j
        r = c // mx
        cc0 = c - r * mx
        cc1 = row_y[r]
        cc2 = row_z[r]
        for d in range(3):
            ci = cc0 if d == 0 else (cc1 if d == 1 else cc2)
            x = (ci + u[4 * p + d + 1]) * widths[d]
            if x >= lengths[d]:  # (m - 1 + u) * w rounded up to L: keep the centre inside the box
                x = lengths[d] * (1.0 - 2.0 ** -52)
            out_pos[q, d] = x
        if make_normals:
            out_src[q, 0], out_src[q, 1], out_src[q, 2] = unit_vector(u[w + 2 * p], u[w + 2 * p + 1])
        else:
            for d in range(src.shape[1]):
                out_src[q, d] = src[p, d]


def cell_configuration(n: int, lengths, cells: tuple[np.ndarray, np.ndarray, np.ndarray],
                       orientations: Callable[..., np.ndarray | None], *, entropy: int,
                       spawn_key: tuple[int, ...] = (), group_cells: int = CELL_GROUP,
                       threads: int | None = None, unit_normals: bool = False,
                       ) -> tuple[np.ndarray, np.ndarray | None, np.ndarray]:
    r"""``n`` centres uniform in ``[0, L_x) x [0, L_y) x [0, L_z)``, drawn directly in cell order, and
    their orientations (``streams="cells"`` of :func:`tanglenet.models.sample`).

    The box is cut into the cell grid ``cells = (m, row_y, row_z)`` (cells per axis, and the ``(y, z)``
    of each row of cells in storage order: :func:`tanglenet.neighbors.cell_layout`); cell ``c`` is
    the x-cell ``c % m_x`` of row ``c // m_x``.  The cells are taken in groups of ``group_cells``
    consecutive cells: generator 0 (:func:`block_generator` with ``spawn_key``) draws how many objects
    each group holds (a multinomial with the groups' volumes), generator ``g + 1`` draws group
    ``g``'s objects: for each, a cell of the group (uniform), its place inside the cell (uniform),
    then all its orientations with ``orientations(rows, rng=generator)``.  Each object is thus
    uniform in the box, independently of the others - the distribution of ``streams="single"`` and
    ``"blocks"`` - and the objects come out sorted by cell, so that the cell pass of
    :func:`tanglenet.neighbors.find_links` reads them in order (no scattered gather: issue 21).
    The result depends on ``(entropy, spawn_key, n, cells, group_cells)`` only, never on
    ``threads``.

    Parameters
    ----------
    n : int
        Number of objects (>= 0).
    lengths : (3,) array_like
        Box edge lengths (the box origin is 0).
    cells : (m, row_y, row_z)
        The cell grid and its row order.
    orientations : callable
        ``orientations(rows, rng=generator)`` -> ``(rows, k)`` array or None.
    entropy : int
        Root ``SeedSequence`` entropy (recorded by the caller).
    spawn_key : tuple of int
        The configuration's spawn key.
    group_cells : int
        Cells per group (fixed: part of what the draw depends on).
    threads : int, optional
        Threads of the pool (default ``numba.get_num_threads()``): the speed, never the values.
    unit_normals : bool
        ``orientations`` is :func:`tanglenet.geometry.random_unit_vectors` (a shape's
        ``Shape.unit_normal_draw``): each group's normals are then made in its placement pass, from the
        same numbers and with the same bits (``tests/test_cell_streams.py``), without calling it.

    Returns
    -------
    positions : (n, 3) float array
        In cell order.
    orientations : (n, k) float array or None
    start : (ncell + 1,) int64 array
        ``start[c]`` is the row of cell ``c``'s first object (``start[-1] == n``).

    Raises
    ------
    ValueError
        For ``n < 0``, ``group_cells < 1``, ``threads < 1``, a grid that does not match its row order,
        or an orientation draw of the wrong length.

    Examples
    --------
    >>> import numpy as np
    >>> from tanglenet.geometry import random_unit_vectors
    >>> m = np.array([2, 2, 2]); ry, rz = np.array([0, 1, 0, 1]), np.array([0, 0, 1, 1])
    >>> pos, nrm, start = cell_configuration(50, [2.0, 2.0, 2.0], (m, ry, rz), random_unit_vectors,
    ...                                      entropy=3, group_cells=3)
    >>> pos.shape, nrm.shape, int(start[-1]), bool((np.diff(start) >= 0).all())
    ((50, 3), (50, 3), 50, True)
    >>> p1, n1, _ = cell_configuration(50, [2.0, 2.0, 2.0], (m, ry, rz), random_unit_vectors,
    ...                                entropy=3, group_cells=3, threads=1)
    >>> bool((p1 == pos).all() and (n1 == nrm).all())
    True
    """
    n = int(n)
    if n < 0:
        raise ValueError(f"need n >= 0 objects, got {n}")
    if isinstance(group_cells, bool) or int(group_cells) < 1:
        raise ValueError(f"group_cells must be >= 1, got {group_cells}")
    m, row_y, row_z = (np.asarray(a, dtype=np.int64) for a in cells)
    m = m.reshape(3)
    if len(row_y) != m[1] * m[2] or len(row_z) != m[1] * m[2]:
        raise ValueError(f"the row order has {len(row_y)} rows, the grid {m.tolist()} has {int(m[1] * m[2])}")
    lengths = np.asarray(lengths, dtype=np.float64).reshape(3)
    widths = lengths / m
    entropy = int(entropy)
    key = tuple(int(k) for k in spawn_key)
    ncell = int(np.prod(m))
    gc = int(group_cells)
    ngroups = -(-ncell // gc)
    threads = _threads(threads, ngroups)
    first = np.arange(ngroups, dtype=np.int64) * gc
    size = np.minimum(first + gc, ncell) - first
    counts = block_generator(entropy, key, 0).multinomial(n, size / ncell)
    lo = np.concatenate([[0], np.cumsum(counts)]).astype(np.int64)
    positions = np.empty((n, 3), dtype=np.float64)
    start = np.empty(ncell + 1, dtype=np.int64)
    start[-1] = n
    if unit_normals:
        out = np.empty((n, 3), dtype=np.float64)

        def work(g):
            k = int(counts[g])
            u = block_generator(entropy, key, g + 1).random(6 * k)
            _place_group(u, k, True, int(first[g]), int(size[g]), int(m[0]), row_y, row_z, widths, lengths,
                         np.zeros((0, 0)), positions, out, start, int(lo[g]))
    else:
        probe = orientations(0, rng=block_generator(entropy, key, 0))
        out = None if probe is None else np.empty((n, int(np.prod(np.shape(probe)[1:]))), dtype=np.float64)

        def work(g):
            gen = block_generator(entropy, key, g + 1)
            k = int(counts[g])
            u = gen.random(4 * k)
            o = orientations(k, rng=gen)
            if o is not None and len(o) != k:
                raise ValueError(f"the orientation draw gave {len(o)} rows for a group of {k}")
            src = np.zeros((k, 0)) if o is None else np.ascontiguousarray(o, dtype=np.float64).reshape(k, out.shape[1])
            dst = out if out is not None else np.zeros((0, 0))
            _place_group(u, k, False, int(first[g]), int(size[g]), int(m[0]), row_y, row_z, widths, lengths, src,
                         positions, dst, start, int(lo[g]))

    _each(work, range(ngroups), threads)
    return positions, out, start
