r"""Cell lists and the fused link-finding pass.

All linked pairs have centre distance below a cutoff (``2R`` for equal rings, disks and
spheres of diameter ``D = 2R``; ``R_i + R_j`` for rings of different radii).  Space is cut
into cells no smaller than the cutoff; particles are counting-sorted by cell (O(N)); each
cell is compared with itself and its 13 "forward" neighbour cells (a half stencil, so every
pair is visited once), and the pair test (Eq. 5, chord test, disk test or sphere distance)
runs inside the same compiled loop.  The pass runs twice in parallel over cells - first to
count links per cell, then to write them at prefix-sum offsets - so the edge list is written
without locks and comes out in the same order whatever the number of threads.

Cost: O(N) time; memory about 60 bytes per particle beyond the configuration itself
(sorted copies, cell keys, per-cell counts) plus 2 integers per link.
"""

from __future__ import annotations

from typing import NamedTuple

import numba
import numpy as np

from .compiled import builds
from .geometry import (Box, are_arcs_linked, are_disks_intersecting, are_rings_linked, arc_link, disks_intersect,
                       hopf_chords, hopf_eq5, is_hopf_linked, project_openings, validate_configuration)

__all__ = ["CellLinks", "KIND_RING", "KIND_RING_RADII", "KIND_DISK", "KIND_SPHERE", "KIND_ARC", "find_links",
           "find_links_brute_force", "find_arc_links", "find_arc_links_brute_force", "arc_orientations",
           "candidate_pairs", "cell_layout", "cutoff_for", "sort_edges"]

KIND_RING = 0        # Eq. 5, common radius
KIND_RING_RADII = 1  # chord-interleaving test, per-particle radii
KIND_DISK = 2        # thin-disk intersection
KIND_SPHERE = 3      # centre distance < D
KIND_ARC = 4         # open C-particles: Eq. 5 and both piercing points on the material (geometry.arc_link)

_KINDS = {"ring": KIND_RING, "ring_radii": KIND_RING_RADII, "disk": KIND_DISK, "sphere": KIND_SPHERE,
          "arc": KIND_ARC}


def cutoff_for(radius: float, radii: np.ndarray | None = None) -> float:
    """The link range of every pair test: 2R (equal objects of radius R) or twice the largest of
    per-particle radii (rings of different radii link only below R_i + R_j)."""
    if radii is not None:
        return 2.0 * float(np.max(radii))
    return 2.0 * float(radius)


@numba.njit(cache=True, inline="always")
def _pair(kind, rx, ry, rz, pos_n, a, b, rad, radius):
    if kind == KIND_SPHERE:
        return True  # the distance check was done by the caller
    nix, niy, niz = pos_n[a, 0], pos_n[a, 1], pos_n[a, 2]
    njx, njy, njz = pos_n[b, 0], pos_n[b, 1], pos_n[b, 2]
    if kind == KIND_RING:
        return hopf_eq5(rx, ry, rz, nix, niy, niz, njx, njy, njz, radius)
    if kind == KIND_RING_RADII:
        return hopf_chords(rx, ry, rz, nix, niy, niz, njx, njy, njz, rad[a], rad[b])
    if kind == KIND_ARC:  # rows of pos_n: normal, opening direction, cos of the open half-angle
        return arc_link(rx, ry, rz, nix, niy, niz, njx, njy, njz, pos_n[a, 3], pos_n[a, 4], pos_n[a, 5],
                        pos_n[b, 3], pos_n[b, 4], pos_n[b, 5], radius, pos_n[a, 6], pos_n[b, 6])
    return disks_intersect(rx, ry, rz, nix, niy, niz, njx, njy, njz, radius, radius)


def _cell_keys_py(pos, origin, lengths, m, periodic, tol, nth, row_of):
    """Cell index of every particle: ``row_of[cy, cz] * mx + cx`` (x fastest within a row).

    Returns (keys, first index outside the box or -1)."""
    n = pos.shape[0]
    key = np.empty(n, dtype=np.int64)
    bad = np.full(nth, n, dtype=np.int64)
    for t in numba.prange(nth):
        p0 = t * n // nth
        p1 = (t + 1) * n // nth
        for p in range(p0, p1):
            c0 = np.int64(0)
            c1 = np.int64(0)
            c2 = np.int64(0)
            for d in range(3):
                x = pos[p, d] - origin[d]
                if periodic:
                    x = x - lengths[d] * np.floor(x / lengths[d])
                elif (x < -tol[d] or x > lengths[d] + tol[d]) and bad[t] == n:
                    bad[t] = p
                ci = np.int64(np.floor(x / lengths[d] * m[d]))
                if ci < 0:
                    ci = 0
                elif ci >= m[d]:
                    ci = m[d] - 1
                if d == 0:
                    c0 = ci
                elif d == 1:
                    c1 = ci
                else:
                    c2 = ci
            key[p] = row_of[c1, c2] * m[0] + c0
    first = bad.min()
    return key, (first if first < n else -1)


ROW_BLOCK = 8


def _row_order(my: int, mz: int, block: int = ROW_BLOCK):
    """Order of the (y, z) rows of cells: blocks of ``block x block`` rows, one after another.

    Neighbouring rows then sit close together in memory (a cache-friendly layout for large
    boxes), while each x-row stays contiguous.  Returns ``row_of[cy, cz]`` and its inverse
    ``(row_y[r], row_z[r])``."""
    cy, cz = np.meshgrid(np.arange(my), np.arange(mz), indexing="ij")
    cy, cz = cy.ravel(), cz.ravel()
    rank = np.lexsort((cy, cz % block, cy // block, cz // block))
    row_of = np.empty((my, mz), dtype=np.int64)
    row_of[cy[rank], cz[rank]] = np.arange(my * mz)
    return row_of, cy[rank].astype(np.int64), cz[rank].astype(np.int64)


@numba.njit(cache=True)
def _counting_sort(key, ncell, index_dtype_sample):
    n = key.shape[0]
    start = np.zeros(ncell + 1, dtype=np.int64)
    for p in range(n):
        start[key[p] + 1] += 1
    for c in range(ncell):
        start[c + 1] += start[c]
    fill = start[:-1].copy()
    order = np.empty(n, dtype=index_dtype_sample.dtype)
    for p in range(n):
        c = key[p]
        order[fill[c]] = p
        fill[c] += 1
    return start, order


def _gather_py(src, order):
    out = np.empty((order.shape[0], src.shape[1]), dtype=src.dtype)
    for q in numba.prange(order.shape[0]):
        p = order[q]
        for d in range(src.shape[1]):
            out[q, d] = src[p, d]
    return out


def _gather_positions_py(pos, order, origin, lengths, periodic):
    """Positions in cell order, relative to the box origin (wrapped into the box if periodic)."""
    out = np.empty((order.shape[0], 3), dtype=np.float64)
    for q in numba.prange(order.shape[0]):
        p = order[q]
        for d in range(3):
            x = pos[p, d] - origin[d]
            if periodic:
                x = x - lengths[d] * np.floor(x / lengths[d])
            out[q, d] = x
    return out


def _gather1_py(src, order):
    out = np.empty(order.shape[0], dtype=src.dtype)
    for q in numba.prange(order.shape[0]):
        out[q] = src[order[q]]
    return out


def _stencil(m: np.ndarray, periodic: bool) -> tuple[np.ndarray, bool]:
    """Neighbour-cell offsets and whether every pair must be filtered by index (full mode)."""
    if not periodic or np.all(m >= 3):
        offs = []
        for dz in (-1, 0, 1):
            for dy in (-1, 0, 1):
                for dx in (-1, 0, 1):
                    if (dz, dy, dx) > (0, 0, 0):
                        offs.append((dx, dy, dz))
        offs.append((0, 0, 0))
        return np.array(offs, dtype=np.int64), False
    # periodic with fewer than 3 cells along some axis: -1 and +1 may be the same cell, so use
    # every distinct neighbour cell once and keep only pairs with a < b.
    per_axis = [(0,) if k == 1 else ((0, 1) if k == 2 else (-1, 0, 1)) for k in m]
    offs = [(dx, dy, dz) for dz in per_axis[2] for dy in per_axis[1] for dx in per_axis[0]]
    return np.array(offs, dtype=np.int64), True


@numba.njit(parallel=True, cache=True)
def _link_pass(spos, snrm, srad, start, m, lengths, periodic, stencil, full, kind, radius, cut2,
               write, offsets, order, out, row_of, row_y, row_z):
    """Count (write=False) or write (write=True) the links whose lower-sorted end is in each cell."""
    mx, my, mz = m[0], m[1], m[2]
    ncell = mx * my * mz
    counts = np.zeros(ncell, dtype=np.int64)
    nst = stencil.shape[0]
    ncell_links = out.shape[0] + 1  # when writing, every count fits (offsets are exact)
    for c in numba.prange(ncell):
        cx = c % mx
        cy = row_y[c // mx]
        cz = row_z[c // mx]
        a0 = start[c]
        a1 = start[c + 1]
        if a0 == a1:
            continue
        cnt = 0
        base = offsets[c] if write else 0
        capacity = ncell_links if write else 0
        for s in range(nst):
            nx_ = cx + stencil[s, 0]
            ny_ = cy + stencil[s, 1]
            nz_ = cz + stencil[s, 2]
            if periodic:
                nx_ = nx_ % mx
                ny_ = ny_ % my
                nz_ = nz_ % mz
            elif nx_ < 0 or nx_ >= mx or ny_ < 0 or ny_ >= my or nz_ < 0 or nz_ >= mz:
                continue
            nc = row_of[ny_, nz_] * mx + nx_
            same = nc == c
            b0 = start[nc]
            b1 = start[nc + 1]
            for a in range(a0, a1):
                bstart = b0
                if (same or full) and a + 1 > bstart:
                    bstart = a + 1
                cnt = _test_range(a, bstart, b1, spos, snrm, srad, lengths, periodic, kind, radius, cut2,
                                  order, out, base, capacity, cnt)
        counts[c] = cnt
    return counts


@numba.njit(cache=True, inline="always")
def _test_range(a, b0, b1, spos, snrm, srad, lengths, periodic, kind, radius, cut2, order, buf, base, cap, cnt,
                raw=False):
    """Test particle a against sorted particles b0..b1-1; append links to buf; return the new count.

    A link is written as the original rows ``(min, max)`` of ``order[a], order[b]``, or (``raw``)
    as the sorted positions ``(a, b)`` themselves (the cluster pass of ``cell_order=True``)."""
    ax = spos[a, 0]
    ay = spos[a, 1]
    az = spos[a, 2]
    for b in range(b0, b1):
        rx = spos[b, 0] - ax
        ry = spos[b, 1] - ay
        rz = spos[b, 2] - az
        if periodic:
            rx -= lengths[0] * np.rint(rx / lengths[0])
            ry -= lengths[1] * np.rint(ry / lengths[1])
            rz -= lengths[2] * np.rint(rz / lengths[2])
        r2 = rx * rx + ry * ry + rz * rz
        if kind == KIND_RING_RADII:
            lim = srad[a] + srad[b]
            if r2 >= lim * lim:
                continue
        elif r2 >= cut2:
            continue
        if _pair(kind, rx, ry, rz, snrm, a, b, srad, radius):
            if cnt < cap and raw:
                buf[base + cnt, 0] = a
                buf[base + cnt, 1] = b
            elif cnt < cap:
                i = order[a]
                j = order[b]
                if i < j:
                    buf[base + cnt, 0] = i
                    buf[base + cnt, 1] = j
                else:
                    buf[base + cnt, 0] = j
                    buf[base + cnt, 1] = i
            cnt += 1
    return cnt


@numba.njit(cache=True, inline="always")
def _xsegments(cx, mx, periodic):
    """Up to two inclusive ranges of x-cells covering the distinct cells {cx-1, cx, cx+1}."""
    lo = cx - 1
    hi = cx + 1
    if not periodic:
        if lo < 0:
            lo = 0
        if hi > mx - 1:
            hi = mx - 1
        return lo, hi, 1, 0
    if lo < 0:
        return 0, hi, mx - 1, mx - 1
    if hi > mx - 1:
        return lo, mx - 1, 0, 0
    return lo, hi, 1, 0


@numba.njit(cache=True, inline="always")
def _pair_tests(a, ax, ay, az, cand, cand_run, k, spos, sx, sy, sz, snrm, srad, kind, radius, order, buf,
                base, capacity, cnt, raw):
    """The pair test of particle a against its ``k`` candidates (``cand``, each in run ``cand_run``
    with that run's image shift); links go to ``buf`` as in ``_test_range``.  Returns the new count."""
    for h in range(k):
        b = cand[h]
        kk = cand_run[h]
        rx = spos[b, 0] + sx[kk] - ax
        ry = spos[b, 1] + sy[kk] - ay
        rz = spos[b, 2] + sz[kk] - az
        if kind == KIND_RING_RADII:
            lim = srad[a] + srad[b]
            if rx * rx + ry * ry + rz * rz >= lim * lim:
                continue
        ok = _pair(kind, rx, ry, rz, snrm, a, b, srad, radius)
        if cnt < capacity:  # written whether linked or not: kept only if linked
            if raw:
                buf[base + cnt, 0] = a
                buf[base + cnt, 1] = b
            else:
                i = order[a]
                j = order[b]
                buf[base + cnt, 0] = min(i, j)
                buf[base + cnt, 1] = max(i, j)
        cnt += ok
    return cnt


def _link_rows_py(spos, snrm, srad, start, m, lengths, periodic, kind, radius, cut2, chunk_cells, cap,
                  order, buf, only, raw, row_of, row_y, row_z):
    """Half-stencil pass in x-rows: cells sorted with x fastest, so the three x-neighbours of a cell
    are one contiguous run of particles.  Chunk ``ch`` covers cells ``chunk_cells[ch]..[ch+1]`` and
    writes at most ``cap[ch]`` links at ``buf[base[ch]:]``; it always returns its exact count, so a
    chunk that overflowed can be rerun with the right capacity.  ``only`` lists the chunks to run;
    ``raw`` writes sorted positions instead of original rows (see ``_test_range``).

    Each cell's neighbours are at most five runs of particles (the rest of its own cell with the
    next one; three x-cells in each of the rows (dy, dz) = (1, 0), (-1, 1), (0, 1), (1, 1)), split
    in two where a periodic x-row wraps, each with the image shift that takes it next to the cell
    (no minimum image per pair).  A particle first collects the candidates closer than the cutoff
    without a branch (``cand``), then runs the pair test on those: the distance test, taken by ~15 %
    of the candidates at the ring threshold, mispredicted as a branch (issue 21: -17 % of the pass).
    The particles of a cell go two at a time (a and a + 1 read each run once: -6 % more)."""
    mx, my, mz = m[0], m[1], m[2]
    nrun = only.shape[0]
    counts = np.zeros(nrun, dtype=np.int64)
    for q in numba.prange(nrun):
        ch = only[q]
        base = cap[ch, 0]
        capacity = cap[ch, 1]
        cnt = 0
        size = 256
        cand = np.empty(size, dtype=np.int64)
        cand_run = np.empty(size, dtype=np.int64)
        cand2 = np.empty(size, dtype=np.int64)
        cand_run2 = np.empty(size, dtype=np.int64)
        r0 = np.empty(10, dtype=np.int64)  # the runs [r0, r1) and their image shifts
        r1 = np.empty(10, dtype=np.int64)
        sx = np.zeros(10)
        sy = np.zeros(10)
        sz = np.zeros(10)
        for c in range(chunk_cells[ch], chunk_cells[ch + 1]):
            a0 = start[c]
            a1 = start[c + 1]
            if a0 == a1:
                continue
            cx = c % mx
            cy = row_y[c // mx]
            cz = row_z[c // mx]
            # run 0: the own cell (from a + 1) and, unless the row wraps there, the next x-cell
            r0[0] = a0
            r1[0] = a1
            sx[0] = 0.0
            sy[0] = 0.0
            sz[0] = 0.0
            nr = 1
            if cx + 1 < mx:
                r1[0] = start[c + 2]
            elif periodic and mx > 1:
                cn = c - cx
                r0[1] = start[cn]
                r1[1] = start[cn + 1]
                sx[1] = lengths[0]
                sy[1] = 0.0
                sz[1] = 0.0
                nr = 2
            lo1, hi1, lo2, hi2 = _xsegments(cx, mx, periodic)
            for r in range(4):
                dy = 1 if r == 0 else r - 2
                dz = 0 if r == 0 else 1
                ny = cy + dy
                nz = cz + dz
                shy = 0.0
                shz = 0.0
                if periodic:
                    if ny >= my:
                        ny -= my
                        shy = lengths[1]
                    elif ny < 0:
                        ny += my
                        shy = -lengths[1]
                    if nz >= mz:
                        nz -= mz
                        shz = lengths[2]
                elif ny < 0 or ny >= my or nz >= mz:
                    continue
                rowbase = row_of[ny, nz] * mx
                r0[nr] = start[rowbase + lo1]
                r1[nr] = start[rowbase + hi1 + 1]
                sx[nr] = 0.0
                sy[nr] = shy
                sz[nr] = shz
                nr += 1
                if lo2 <= hi2:  # the wrapped x-cell: mx - 1 seen from cx = 0 (-L), 0 from cx = mx - 1 (+L)
                    r0[nr] = start[rowbase + lo2]
                    r1[nr] = start[rowbase + hi2 + 1]
                    sx[nr] = -lengths[0] if cx == 0 else lengths[0]
                    sy[nr] = shy
                    sz[nr] = shz
                    nr += 1
            total = 0
            for k in range(nr):
                total += r1[k] - r0[k]
            if total > size:
                size = 2 * total
                cand = np.empty(size, dtype=np.int64)
                cand_run = np.empty(size, dtype=np.int64)
                cand2 = np.empty(size, dtype=np.int64)
                cand_run2 = np.empty(size, dtype=np.int64)
            a = a0
            while a < a1:
                ax = spos[a, 0]
                ay = spos[a, 1]
                az = spos[a, 2]
                k = 0
                if a + 1 < a1:
                    # two particles of the cell at once (each run read once for both): a and e = a + 1;
                    # e is a's first candidate, then both scan the runs from e + 1
                    e = a + 1
                    ex = spos[e, 0]
                    ey = spos[e, 1]
                    ez = spos[e, 2]
                    k2 = 0
                    rx = ex - ax
                    ry = ey - ay
                    rz = ez - az
                    cand[0] = e
                    cand_run[0] = 0
                    k += rx * rx + ry * ry + rz * rz < cut2
                    for kk in range(nr):
                        ox = sx[kk]
                        oy = sy[kk]
                        oz = sz[kk]
                        lo = e + 1 if kk == 0 else r0[kk]
                        for b in range(lo, r1[kk]):
                            px = spos[b, 0] + ox
                            py = spos[b, 1] + oy
                            pz = spos[b, 2] + oz
                            rx = px - ax
                            ry = py - ay
                            rz = pz - az
                            cand[k] = b
                            cand_run[k] = kk
                            k += rx * rx + ry * ry + rz * rz < cut2
                            rx = px - ex
                            ry = py - ey
                            rz = pz - ez
                            cand2[k2] = b
                            cand_run2[k2] = kk
                            k2 += rx * rx + ry * ry + rz * rz < cut2
                    cnt = _pair_tests(a, ax, ay, az, cand, cand_run, k, spos, sx, sy, sz, snrm, srad, kind,
                                      radius, order, buf, base, capacity, cnt, raw)
                    cnt = _pair_tests(e, ex, ey, ez, cand2, cand_run2, k2, spos, sx, sy, sz, snrm, srad, kind,
                                      radius, order, buf, base, capacity, cnt, raw)
                    a += 2
                    continue
                for kk in range(nr):
                    ox = sx[kk]
                    oy = sy[kk]
                    oz = sz[kk]
                    lo = a + 1 if kk == 0 else r0[kk]
                    for b in range(lo, r1[kk]):
                        rx = spos[b, 0] + ox - ax
                        ry = spos[b, 1] + oy - ay
                        rz = spos[b, 2] + oz - az
                        cand[k] = b
                        cand_run[k] = kk
                        k += rx * rx + ry * ry + rz * rz < cut2
                cnt = _pair_tests(a, ax, ay, az, cand, cand_run, k, spos, sx, sy, sz, snrm, srad, kind,
                                  radius, order, buf, base, capacity, cnt, raw)
                a += 1
        counts[q] = cnt
    return counts


# Each kernel compiled twice (tanglenet.compiled.builds): threaded for large inputs, serial for small
# ones (thread start-up costs more than the work below a few tens of thousands of particles).  Same
# results either way.
PARALLEL_MIN_N = 50_000

#: Objects per chunk of the x-row pass (at least 16 chunks per thread): the chunks are also the units
#: of the parallel cluster labelling, whose serial step merges the links between chunks - 15 % of all
#: links with 4096 objects per chunk at N = 10^6, 3 % with 32768 (label 22.5 -> 19.6 ms there, the
#: link pass unchanged; issue 21).
CHUNK_OBJECTS = 1 << 15


_cell_keys_par, _cell_keys_ser = builds(_cell_keys_py)
_gather_par, _gather_ser = builds(_gather_py)
_gather_positions_par, _gather_positions_ser = builds(_gather_positions_py)
_gather1_par, _gather1_ser = builds(_gather1_py)
_link_rows_par, _link_rows_ser = builds(_link_rows_py)


def _pick(par, ser, n):
    return par if n >= PARALLEL_MIN_N else ser


def _rows_links(spos, snrm, srad, start, m, lengths, periodic, kind_code, radius, cut2, order,
                index_dtype, expected_links, rows, raw=False):
    """Run the x-row pass: one pass if ``expected_links`` (a capacity hint) suffices, else two.

    Returns the links (in chunk order), the links per chunk and the chunks' first cells."""
    ncell = int(np.prod(m))
    n = spos.shape[0]
    nchunk = int(min(ncell, max(1, 16 * numba.get_num_threads(), n // CHUNK_OBJECTS))) if n >= PARALLEL_MIN_N else 1
    chunk_cells = np.linspace(0, ncell, nchunk + 1).astype(np.int64)
    # capacity per chunk in proportion to its particles
    parts = np.diff(start[chunk_cells]).astype(np.float64)
    if expected_links:
        expected_links = min(int(expected_links), n * (n - 1) // 2)  # a hint above the number of pairs
        per = np.ceil(parts / max(n, 1) * expected_links * 1.15 + 64).astype(np.int64)
    else:
        per = np.zeros(nchunk, dtype=np.int64)
    cap = np.empty((nchunk, 2), dtype=np.int64)
    cap[:, 1] = per
    cap[:, 0] = np.concatenate([[0], np.cumsum(per)[:-1]])
    buf = np.empty((max(int(per.sum()), 1), 2), dtype=index_dtype)
    everyone = np.arange(nchunk, dtype=np.int64)
    link_rows = _pick(_link_rows_par, _link_rows_ser, n)
    counts = link_rows(spos, snrm, srad, start, m, lengths, periodic, kind_code, radius, cut2,
                        chunk_cells, cap, order, buf, everyone, raw, *rows)
    over = np.flatnonzero(counts > per)
    total = int(counts.sum())
    if over.size == 0:
        # chunks lie in order in buf: compact in place (destinations never pass their sources)
        pos_out = 0
        for ch in range(nchunk):
            k = int(counts[ch])
            b = int(cap[ch, 0])
            if b != pos_out and k:
                buf[pos_out:pos_out + k] = buf[b:b + k]
            pos_out += k
        return buf[:total], counts, chunk_cells
    cap2 = np.zeros((nchunk, 2), dtype=np.int64)
    cap2[over, 1] = counts[over]
    cap2[over, 0] = np.concatenate([[0], np.cumsum(counts[over])[:-1]])
    buf2 = np.empty((max(int(counts[over].sum()), 1), 2), dtype=index_dtype)
    link_rows(spos, snrm, srad, start, m, lengths, periodic, kind_code, radius, cut2,
              chunk_cells, cap2, order, buf2, over.astype(np.int64), raw, *rows)
    out = np.empty((total, 2), dtype=index_dtype)
    pos_out = 0
    over_set = set(over.tolist())
    for ch in range(nchunk):
        k = int(counts[ch])
        src, b = (buf2, int(cap2[ch, 0])) if ch in over_set else (buf, int(cap[ch, 0]))
        out[pos_out:pos_out + k] = src[b:b + k]
        pos_out += k
    return out, counts, chunk_cells


class CellLinks(NamedTuple):
    """The links of ``find_links(..., cell_order=True)`` in the cell-sorted numbering, by chunk.

    ``edges[k] = (a, b)``: sorted positions of the two ends (``order[a]``, ``order[b]`` are the
    original rows); chunk ``ch`` owns the sorted positions ``bounds[ch] .. bounds[ch + 1] - 1`` and
    its links are ``edges[offsets[ch]:offsets[ch + 1]]``, each with its first end ``a`` in the chunk
    (the second may lie anywhere).  :func:`tanglenet.clusters.label_cell_links` turns them into the
    original ``(i, j)`` rows, ``i < j``, in the same order as ``find_links`` returns them, and labels
    the clusters, the chunks in parallel.
    """

    edges: np.ndarray
    order: np.ndarray
    bounds: np.ndarray
    offsets: np.ndarray


def _grid(box: Box, cutoff: float, n: int) -> np.ndarray:
    """Cells per axis, each at least ``cutoff`` wide, at most about 4 n + 64 in all (a dilute or
    elongated box gets coarser cells along its long axes: the same links, bounded memory)."""
    m = np.maximum(1.0, np.floor(np.asarray(box.lengths, dtype=np.float64) / cutoff))
    limit = 4.0 * n + 64.0
    while float(np.prod(m)) > limit:  # float product: 1e12 cells per axis must not overflow
        big = m > 1
        f = (float(np.prod(m)) / limit) ** (1.0 / int(big.sum()))
        m[big] = np.maximum(1.0, np.floor(m[big] / f))
    return m.astype(np.int64)


def cell_layout(box: Box, cutoff: float, n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The cell grid :func:`find_links` uses for ``n`` objects of link range ``cutoff`` in ``box``: cells per
    axis ``m`` and the ``(y, z)`` of each row of cells in storage order (cell ``c`` is the x-cell
    ``c % m[0]`` of row ``c // m[0]``).  Objects drawn in this order
    (:func:`tanglenet.parallel_random.cell_configuration`) are read in order by the cell pass.

    Examples
    --------
    >>> m, ry, rz = cell_layout(Box.cube(3.0), 1.0, 100)
    >>> m.tolist(), len(ry)
    ([3, 3, 3], 9)
    """
    m = _grid(box, float(cutoff), int(n))
    _, row_y, row_z = _row_order(int(m[1]), int(m[2]))
    return m, row_y, row_z


def _presorted_start(cell_start, ncell: int, n: int, origin, validate: bool) -> np.ndarray:
    """``cell_start`` of :func:`find_links`, checked against the grid (and, with ``validate``, ordered)."""
    start = np.ascontiguousarray(cell_start, dtype=np.int64)
    if start.shape != (ncell + 1,) or start[0] != 0 or start[-1] != n:
        raise ValueError(f"cell_start must have {ncell + 1} entries from 0 to n = {n} (the cell grid of this box "
                         f"and cutoff), got shape {start.shape}" + (f" from {start[0]} to {start[-1]}" if start.size else ""))
    if np.any(np.asarray(origin) != 0.0):
        raise ValueError(f"cell_start needs a box with its origin at 0, got origin {np.asarray(origin).tolist()}")
    if validate and np.any(np.diff(start) < 0):
        raise ValueError("cell_start must not decrease")
    return start


def find_links(positions, normals=None, *, box: Box, kind: str | int = "ring", radius: float = 0.5,
               radii=None, validate: bool = True, expected_links: int | None = None,
               cell_order: bool = False, cell_start=None) -> np.ndarray | CellLinks:
    """All linked pairs of a configuration, by one O(N) cell-list pass.

    Parameters
    ----------
    positions : (n, 3) float array
        Centres.  In a non-periodic box they must lie inside it; in a periodic box they are
        wrapped.
    normals : (n, 3) float array or None
        Unit normals (normalised if not unit; required for rings and disks).
    box : Box
        Keyword-only.  Cell grid and boundary conditions.
    kind : {"ring", "ring_radii", "disk", "sphere"}
        The pair test: Eq. 5 for rings of a common ``radius``; the chord-interleaving test for
        rings with per-particle ``radii``; thin-disk intersection; sphere overlap
        (distance < 2 ``radius``).
    radius : float
        Common radius R = D/2.
    expected_links : int, optional
        A capacity hint (e.g. N eta / 2 for a model sample).  With it the links are found in one
        pass; chunks that overflow are rerun.  Without it: two passes (count, then write).
        The result is the same either way.
    cell_order : bool
        Return a :class:`CellLinks` (links in the cell-sorted numbering, by chunk) for the
        parallel cluster pass :func:`tanglenet.clusters.label_cell_links` instead of the edges.
    cell_start : (ncell + 1,) int array, optional
        The objects are already in this pass's cell order (:func:`cell_layout` of ``box``, the
        cutoff and n; e.g. drawn by :func:`tanglenet.parallel_random.cell_configuration`), in a box
        with its origin at 0, and ``cell_start[c]`` is the row of cell ``c``'s first object: the
        cell keys, the sort and the sorted copies are skipped (less memory, no scattered reads).

    Returns
    -------
    edges : (m, 2) int array
        Row indices ``i < j`` of linked pairs (int32 if n < 2**31), in cell order - a
        deterministic order independent of the number of threads.  Sort with
        ``np.lexsort`` if a sorted list is needed.  A :class:`CellLinks` with ``cell_order``.
    """
    kind_code = _KINDS[kind] if isinstance(kind, str) else int(kind)
    if validate:
        positions, normals, radii = validate_configuration(positions, normals, radii)
    pos = np.ascontiguousarray(positions, dtype=np.float64)
    n = pos.shape[0]
    if kind_code != KIND_SPHERE and normals is None:
        raise ValueError("normals are required for rings and disks")
    if kind_code == KIND_RING_RADII and radii is None:
        raise ValueError("kind='ring_radii' needs per-particle radii")
    if not (np.isfinite(radius) and radius > 0):
        raise ValueError(f"radius must be finite and > 0, got {radius}")
    origin, lengths = box.as_arrays()
    cutoff = cutoff_for(radius, radii)
    if box.periodic and np.any(lengths < 2.0 * cutoff):
        raise ValueError(f"periodic box {box.lengths} is smaller than twice the link range {cutoff}: "
                         "the minimum-image convention would miss links; use more particles")
    m = _grid(box, cutoff, n)
    ncell = int(np.prod(m))
    index_dtype = np.int32 if n < 2**31 - 1 else np.int64
    tol = 1e-9 * np.maximum(1.0, lengths)
    rows = _row_order(int(m[1]), int(m[2]))
    if cell_start is not None:
        start = _presorted_start(cell_start, ncell, n, origin, validate)
        order = np.arange(n, dtype=index_dtype)
        spos = pos
        snrm = np.ascontiguousarray(normals, dtype=np.float64) if normals is not None else np.zeros((1, 3))
        srad = np.ascontiguousarray(radii, dtype=np.float64) if radii is not None else np.zeros(1)
    else:
        key, bad = _pick(_cell_keys_par, _cell_keys_ser, n)(pos, origin, lengths, m, box.periodic, tol,
                                                             max(1, numba.get_num_threads()), rows[0])
        if bad >= 0:
            raise ValueError(f"particle {bad} at {pos[bad].tolist()} lies outside the non-periodic box {box}")
        start, order = _counting_sort(key, ncell, np.zeros(1, dtype=index_dtype))
        del key
        spos = _pick(_gather_positions_par, _gather_positions_ser, n)(pos, order, origin, lengths, box.periodic)
        snrm = _pick(_gather_par, _gather_ser, n)(np.ascontiguousarray(normals, dtype=np.float64), order) if normals is not None else np.zeros((1, 3))
        srad = _pick(_gather1_par, _gather1_ser, n)(np.ascontiguousarray(radii, dtype=np.float64), order) if radii is not None else np.zeros(1)
    stencil, full = _stencil(m, box.periodic)
    cut2 = cutoff * cutoff
    if not full:
        edges, counts, chunk_cells = _rows_links(spos, snrm, srad, start, m, lengths, box.periodic, kind_code,
                                                 float(radius), cut2, order, index_dtype, expected_links, rows,
                                                 raw=bool(cell_order))
        if not cell_order:
            return edges
        offsets = np.zeros(len(counts) + 1, dtype=np.int64)
        np.cumsum(counts, out=offsets[1:])
        return CellLinks(edges, order, start[chunk_cells].astype(np.int64), offsets)
    dummy_out = np.zeros((1, 2), dtype=index_dtype)
    dummy_off = np.zeros(1, dtype=np.int64)
    counts = _link_pass(spos, snrm, srad, start, m, lengths, box.periodic, stencil, full, kind_code,
                        float(radius), cut2, False, dummy_off, order, dummy_out, *rows)
    offsets = np.zeros(ncell + 1, dtype=np.int64)
    np.cumsum(counts, out=offsets[1:])
    del counts
    out = np.empty((int(offsets[-1]), 2), dtype=index_dtype)
    _link_pass(spos, snrm, srad, start, m, lengths, box.periodic, stencil, full, kind_code,
               float(radius), cut2, True, offsets, order, out, *rows)
    if cell_order:  # the full stencil (a small periodic box): one chunk in the original numbering
        return CellLinks(out, np.arange(n, dtype=index_dtype), np.array([0, n], dtype=np.int64),
                         np.array([0, len(out)], dtype=np.int64))
    return out


def candidate_pairs(positions, *, box: Box, cutoff: float, expected_links: int | None = None) -> np.ndarray:
    """All pairs with centre distance below ``cutoff`` (minimum image in a periodic box), by the same
    O(N) cell-list pass as :func:`find_links`: the query a pair test of any shape can then filter.

    Returns ``(m, 2)`` rows ``i < j`` in cell order (see :func:`find_links`)."""
    if not (np.isfinite(cutoff) and cutoff > 0):
        raise ValueError(f"cutoff must be finite and > 0, got {cutoff}")
    return find_links(positions, None, box=box, kind=KIND_SPHERE, radius=0.5 * float(cutoff),
                      expected_links=expected_links)


def find_links_brute_force(positions, normals=None, *, box: Box, kind: str | int = "ring", radius: float = 0.5,
                           radii=None) -> np.ndarray:
    """O(N^2) reference: every pair tested; edges sorted lexicographically.  For tests."""
    kind_code = _KINDS[kind] if isinstance(kind, str) else int(kind)
    pos, nrm, rad = validate_configuration(positions, normals, radii)
    n = pos.shape[0]
    i, j = np.triu_indices(n, k=1)
    if kind_code == KIND_SPHERE:
        d = box.minimum_image(pos[j] - pos[i])
        ok = np.sum(d * d, axis=1) < (2 * radius) ** 2
    elif kind_code == KIND_RING:
        ok = is_hopf_linked(pos[i], nrm[i], pos[j], nrm[j], radius=radius, box=box)
    elif kind_code == KIND_RING_RADII:
        ok = are_rings_linked(pos[i], nrm[i], pos[j], nrm[j], radius_i=rad[i], radius_j=rad[j], box=box)
    else:
        ok = are_disks_intersecting(pos[i], nrm[i], pos[j], nrm[j], radius_i=radius, radius_j=radius, box=box)
    return np.column_stack([i[ok], j[ok]]).astype(np.int64)


def arc_orientations(normals, openings, gap_cos) -> np.ndarray:
    """The ``(n, 7)`` rows the arc kernel reads: unit normal, unit opening direction (projected onto
    the ring plane, :func:`tanglenet.geometry.project_openings`), cos of the open half-angle."""
    _, nrm, _ = validate_configuration(np.zeros((len(normals), 3)), normals)
    u, _ = project_openings(nrm, openings)
    ca = np.broadcast_to(np.asarray(gap_cos, dtype=np.float64), (len(nrm),))
    if not np.all(np.isfinite(ca)):
        raise ValueError("cos of the open half-angle must be finite")
    return np.ascontiguousarray(np.column_stack([nrm, u, ca]))


def find_arc_links(positions, orientations, *, box: Box, radius: float = 0.5,
                   expected_links: int | None = None, cell_order: bool = False) -> np.ndarray | CellLinks:
    """Arc-aware links of open C-particles (:func:`tanglenet.geometry.arc_link`) by the fused
    cell-list pass of :func:`find_links` (same cutoff 2R: arc links are Hopf links).

    ``orientations``: ``(n, 7)`` rows of :func:`arc_orientations`.  Returns edges ``i < j`` in cell order
    (a :class:`CellLinks` with ``cell_order``).
    """
    pos, _, _ = validate_configuration(positions)
    ori = np.ascontiguousarray(orientations, dtype=np.float64)
    if ori.shape != (len(pos), 7):
        raise ValueError(f"arc orientations must have shape ({len(pos)}, 7) (normal, opening, cos alpha), "
                         f"got {ori.shape}")
    return find_links(pos, ori, box=box, kind=KIND_ARC, radius=radius, validate=False,
                      expected_links=expected_links, cell_order=cell_order)


def find_arc_links_brute_force(positions, orientations, *, box: Box, radius: float = 0.5) -> np.ndarray:
    """O(N^2) reference of :func:`find_arc_links`: every pair through the pairwise kernel; sorted."""
    pos, _, _ = validate_configuration(positions)
    ori = np.asarray(orientations, dtype=np.float64)
    i, j = np.triu_indices(len(pos), k=1)
    ok = are_arcs_linked(pos[i], ori[i, :3], ori[i, 3:6], pos[j], ori[j, :3], ori[j, 3:6], gap_cos_i=ori[i, 6],
                         gap_cos_j=ori[j, 6], radius=radius, box=box)
    return np.column_stack([i[ok], j[ok]]).astype(np.int64)


def sort_edges(edges: np.ndarray) -> np.ndarray:
    """Edges sorted by (i, j)."""
    if len(edges) == 0:
        return edges
    o = np.lexsort((edges[:, 1], edges[:, 0]))
    return edges[o]
