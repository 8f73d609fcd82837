r"""Single-pass (Newman–Ziff) density sweeps of the continuum models.

Theory
------
Put :math:`N` objects (rings, spheres or disks) uniformly at random in a fixed box of volume
:math:`V`, with i.i.d. uniform orientations.  Their first :math:`m` are themselves a uniform
sample of :math:`m` objects, i.e. the model at reduced density

.. math:: \eta_m = m\,v_{\rm ex}/V, \qquad m = 0, 1, \dots, N .

So a union-find that is updated as object :math:`m` arrives, with its links to the earlier
objects :math:`0..m-1` (the link list sorted by the *later* end), gives every observable of
the :math:`m`-object network for all :math:`m` in one pass (Newman & Ziff, PRE 64, 016706
(2001), doi:10.1103/PhysRevE.64.016706; applied to continuum objects by Mertens & Moore,
PRE 86, 061109 (2012), doi:10.1103/PhysRevE.86.061109).  Per step we keep

* :math:`s_1(m)` - the largest cluster (monotone),
* :math:`s_2(m)` - the second largest, from a histogram ``count[s]`` of cluster sizes
  (after a merge the candidate is the largest of the old :math:`s_2`, the merged size and the
  old :math:`s_1`; a downward scan to the first non-empty size finishes it),
* :math:`\sum_c s_c^2` (a merge of sizes :math:`a, b` adds :math:`2ab`), hence
  :math:`\chi(m) = (\sum_c s_c^2 - s_1^2)/m`,
* the number of links, hence :math:`\langle k\rangle(m) = 2 M(m)/m`,

so :math:`S_1=s_1/m`, :math:`S_2=s_2/m` at fixed :math:`m` are exactly the paper's ensemble
of :math:`m` objects at density :math:`\eta_m` ("canonical", fixed-:math:`m` curve).

**Wrapping** (periodic box).  Each node stores the integer image offset to its parent,
:math:`o(x) = I(x) - I(\mathrm{parent}(x))`, where the unwrapped position is
:math:`\mathbf u(x) = \mathbf r(x) + L\,I(x)`; ``find`` compresses paths and sums offsets.
A link :math:`a \to b` whose minimum-image displacement crosses the boundary by the image
vector :math:`\mathbf s` requires :math:`I(b) = I(a) + \mathbf s`.  Between two clusters it
sets the offset of the absorbed root; inside one cluster the winding
:math:`\mathbf w = O_a + \mathbf s - O_b` (offsets to the root) is non-zero exactly when the
new loop winds around the torus, and the cluster wraps in every direction :math:`d` with
:math:`w_d \ne 0` (Machta et al., PRE 54, 1332 (1996); Newman & Ziff 2001, Sec. IV).
Wrapping is monotone in :math:`m`, so one integer per event suffices: the number of objects
at which a cluster first wraps in any direction, in each direction, and in all three.

Implementation (periodic pass): one 8-byte record per object, the parent and the offset to it
packed 10 bits per axis, a root holding ``(-size, wrap bits)``; path halving re-points a node
at its grandparent and adds the parent's offset to its own (not where the sum would leave
-512..511).  Should a link join two roots more than 511 images apart (a tree path winding that
often around the torus) the pass is repeated with 16-byte records, 21 bits per axis.  Every
link of step :math:`m` has object :math:`m` as one end, so its root and offset are carried
along instead of searched for, and only its cluster can change its wrap bits.  Most image
shifts need no coordinates of the earlier end: each object keeps the eighth of the box its
coordinates lie in, and bins at most 2 apart along an axis give :math:`|\Delta r| < L/2`
(:math:`s = 0`), at least 6 apart :math:`L/2 < |\Delta r| < L` (:math:`s = \mp 1`); other pairs,
and objects outside the box, use :math:`s = -\mathrm{rint}(\Delta r / L)` itself, so the shifts
are those of the formula bit for bit.

**Fixed density** (Newman–Ziff convolution).  A Poisson process of intensity :math:`n` in the
box is :math:`m \sim \mathrm{Poisson}(\lambda)`, :math:`\lambda = nV = \eta V/v_{\rm ex}`, uniform
objects; hence for any observable :math:`Q`

.. math:: Q(\eta) = \sum_{m \ge 0} \frac{\lambda^m e^{-\lambda}}{m!}\, Q_m ,

(Mertens & Moore 2012, Eq. 3).  Thinning the :math:`N` objects with probability
:math:`p = \eta/\eta_{\max}` instead gives binomial weights
:math:`\binom{N}{m} p^m (1-p)^{N-m}` (Newman & Ziff 2001, Eq. 2).  For wrapping indicators
:math:`Q_m = [m \ge m_w]` the sums are closed forms: :math:`P(m \ge m_w)` = the regularised
lower incomplete gamma :math:`P(m_w, \lambda)` (Poisson) or :math:`I_p(m_w, N - m_w + 1)`
(binomial).  Poisson weights are used only where their mass beyond :math:`N` is below
``tail``; elsewhere the value is NaN.

Cost: one link search of all :math:`N` objects (the same as one sample at
:math:`\eta_{\max}`), a counting sort of the links by later end, and
:math:`O(M\,\alpha(N))` union-find work; memory about 80 bytes per object beyond the sample
(the four per-m arrays are 32 of them).  The fixed-density conversion runs the densities in
parallel threads.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numba
import numpy as np
from scipy import special

from .clusters import (csr_by_later as _csr_by_later, find_offset as _find_offset, find_record as _find_record,
                       find_sized as _find_sized, fits_packed as _fits_packed, pack_offset as _pack_offset,
                       unpack_offset as _unpack_offset)  # noqa: F401 (the record layout, for tests)
from .geometry import Box
from .models import box_for, draw_configuration, excluded_volume, links_of
from .shapes import get_shape, shape_names

__all__ = ["NZSweep", "sweep_configuration", "sample_sweep", "wrapping_of", "box_for_sweep",
           "convolve_fixed_density", "wrapping_probability", "DEFAULT_MAX_DENSITY"]

#: Default largest density of a sweep, per shape as registered at import (eta = n v_ex; ~1.4 eta_c):
#: :attr:`tanglenet.shapes.Shape.max_density`.
DEFAULT_MAX_DENSITY = {name: get_shape(name).max_density for name in shape_names()}

_BINS_UNKNOWN = 1 << 9  # bin code of an object outside the box (its image shifts come from the formula)


# ---------------------------------------------------------------------------------------
# Compiled kernels
# ---------------------------------------------------------------------------------------

@numba.njit(cache=True, inline="always")
def _count_add(c0, c1, c2, c3, s, delta):
    """Add ``delta`` clusters of size s to the 4-level size histogram (blocks of 64, 4096, 262144)."""
    c0[s] += delta
    c1[s >> 6] += delta
    c2[s >> 12] += delta
    c3[s >> 18] += delta


@numba.njit(cache=True)
def _largest_size_upto(c0, c1, c2, c3, x):
    """Largest s <= x with c0[s] > 0 (0 if none): at most 3 x 64 steps plus N / 2^18 at the top."""
    if x <= 0:
        return 0
    lo = (x >> 6) << 6
    for s in range(x, lo - 1, -1):
        if c0[s] > 0:
            return s
    b1 = (x >> 6) - 1
    lo1 = ((x >> 12) << 6)
    for b in range(b1, lo1 - 1, -1):
        if c1[b] > 0:
            for s in range((b << 6) + 63, (b << 6) - 1, -1):
                if c0[s] > 0:
                    return s
    b2 = (x >> 12) - 1
    lo2 = ((x >> 18) << 6)
    for bb in range(b2, lo2 - 1, -1):
        if c2[bb] > 0:
            for b in range((bb << 6) + 63, (bb << 6) - 1, -1):
                if c1[b] > 0:
                    for s in range((b << 6) + 63, (b << 6) - 1, -1):
                        if c0[s] > 0:
                            return s
    for b3 in range((x >> 18) - 1, -1, -1):
        if c3[b3] > 0:
            for bb in range((b3 << 6) + 63, (b3 << 6) - 1, -1):
                if c2[bb] > 0:
                    for b in range((bb << 6) + 63, (bb << 6) - 1, -1):
                        if c1[b] > 0:
                            for s in range((b << 6) + 63, (b << 6) - 1, -1):
                                if c0[s] > 0:
                                    return s
    return 0


@numba.njit(cache=True, inline="always")
def _size_histogram(n):
    top = (n >> 18) + 1
    return (np.zeros((top << 18) + 1, dtype=np.int64), np.zeros((top << 12) + 1, dtype=np.int64),
            np.zeros((top << 6) + 1, dtype=np.int64), np.zeros(top + 1, dtype=np.int64))


@numba.njit(cache=True, inline="always")
def _per_m_arrays(n):
    """largest, second, sum of squares and links for m = 0..n objects (zero at m = 0)."""
    out = (np.empty(n + 1, dtype=np.int64), np.empty(n + 1, dtype=np.int64), np.empty(n + 1, dtype=np.int64),
           np.empty(n + 1, dtype=np.int64))
    for a in out:
        a[0] = 0
    return out


@numba.njit(cache=True, inline="always")
def _add_singleton(c0, c1, c2, c3, s1, s2):
    """A new object (a cluster of size 1) arrives: the updated (s1, s2)."""
    _count_add(c0, c1, c2, c3, 1, 1)
    if s1 < 1:
        s1 = 1
    if c0[s1] >= 2:
        s2 = s1
    elif 1 < s1 and s2 < 1:
        s2 = 1
    return s1, s2


@numba.njit(cache=True, inline="always")
def _merge_sizes(c0, c1, c2, c3, sa, sb, s1, s2):
    """Clusters of sizes sa, sb merge: the updated (s1, s2) (module docstring)."""
    t = sa + sb
    _count_add(c0, c1, c2, c3, sa, -1)
    _count_add(c0, c1, c2, c3, sb, -1)
    _count_add(c0, c1, c2, c3, t, 1)
    prev1 = s1
    if t > s1:
        s1 = t
    if c0[s1] >= 2:
        s2 = s1
    else:
        if t < s1 and t > s2:
            s2 = t
        if prev1 < s1 and prev1 > s2:
            s2 = prev1
        if s2 >= s1:
            s2 = s1 - 1
        if c0[s2] == 0:
            s2 = _largest_size_upto(c0, c1, c2, c3, s2)
    return s1, s2


@numba.njit(cache=True)
def _sweep_walled(n, start, earlier):
    """One object at a time, no wrapping: per-m arrays (index m = number of objects)."""
    parent = np.empty(n, dtype=np.int32)  # parent, or -size at a root
    c0, c1, c2, c3 = _size_histogram(n)
    largest, second, sumsq, links = _per_m_arrays(n)
    s1 = 0
    s2 = 0
    ssq = 0
    nl = 0
    for a in range(n):
        parent[a] = -1
        s1, s2 = _add_singleton(c0, c1, c2, c3, s1, s2)
        ssq += 1
        ra = a  # the root of a, kept up to date: every link of this step has a as one end
        for k in range(start[a], start[a + 1]):
            nl += 1
            rb = _find_sized(parent, earlier[k])
            if ra == rb:
                continue
            sa = np.int64(-parent[ra])
            sb = np.int64(-parent[rb])
            if sa < sb or (sa == sb and rb < ra):
                parent[ra] = rb
                parent[rb] = -(sa + sb)
                ra = rb
            else:
                parent[rb] = ra
                parent[ra] = -(sa + sb)
            ssq += 2 * sa * sb
            s1, s2 = _merge_sizes(c0, c1, c2, c3, sa, sb, s1, s2)
        largest[a + 1] = s1
        second[a + 1] = s2
        sumsq[a + 1] = ssq
        links[a + 1] = nl
    return largest, second, sumsq, links


@numba.njit(cache=True, inline="always")
def _face_bins(pos, a, origin, lengths):
    """Eighth of the box (3 bits per axis) each coordinate of object a lies in; UNKNOWN outside it."""
    c = 0
    for d in range(3):
        x = pos[a, d] - origin[d]
        if x >= 0.0 and x < lengths[d]:
            q = int(x * 8.0 / lengths[d])
            c |= (q if q < 7 else 7) << (3 * d)
        else:
            c |= _BINS_UNKNOWN
    return c


@numba.njit(cache=True, inline="always")
def _image_shift(dq, pos, a, b, d, lengths):
    """Image shift s_d = -rint((r_b - r_a)_d / L_d) of link a -> b, from the bins' difference dq.

    Bins at most 2 eighths apart: |dr| < 3L/8, s = 0; at least 6 apart: 5L/8 < |dr| < L, s = -+1
    (the margins dwarf any rounding of the bins); otherwise the formula itself, the same
    floating-point expression as without bins.
    """
    if -2 <= dq <= 2:
        return 0
    if dq >= 6:
        return -1
    if dq <= -6:
        return 1
    return -int(np.rint((pos[b, d] - pos[a, d]) / lengths[d]))


@numba.njit(cache=True)
def _sweep_periodic(n, start, earlier, pos, origin, lengths, use_bins, rec):
    """One object at a time in a periodic box: per-m arrays, the first wrapping events, and
    False where an offset between two roots does not fit the records' fields (the rest is then void).

    ``rec`` (n, 2): room for the node records (``_find_record``): int32 (10-bit offset fields) or
    int64 (21 bits).  The image vector of link a -> b is s = -rint((r_b - r_a) / L); ``use_bins`` lets the
    eighth-of-box bins decide it without reading r_b (exact: see ``_image_shift``).
    """
    bins = np.empty(n, dtype=np.int16)  # _face_bins codes (10 bits)
    width = 10 if rec.itemsize == 4 else 21  # a compile-time constant
    c0, c1, c2, c3 = _size_histogram(n)
    largest, second, sumsq, links = _per_m_arrays(n)
    wrap = np.full(5, -1, dtype=np.int64)  # any, x, y, z, all (number of objects at first event)
    s1 = 0
    s2 = 0
    ssq = 0
    nl = 0
    any_mask = 0
    for a in range(n):
        rec[a, 0] = -1
        rec[a, 1] = 0
        ca = _face_bins(pos, a, origin, lengths) if use_bins else _BINS_UNKNOWN
        bins[a] = ca
        s1, s2 = _add_singleton(c0, c1, c2, c3, s1, s2)
        ssq += 1
        # root of a and I(a) - I(root), kept up to date: every link of this step has a as one end
        ra = a
        oax = 0
        oay = 0
        oaz = 0
        for k in range(start[a], start[a + 1]):
            b = earlier[k]
            nl += 1
            cb = bins[b]
            if (ca | cb) & _BINS_UNKNOWN:
                shx = -int(np.rint((pos[b, 0] - pos[a, 0]) / lengths[0]))
                shy = -int(np.rint((pos[b, 1] - pos[a, 1]) / lengths[1]))
                shz = -int(np.rint((pos[b, 2] - pos[a, 2]) / lengths[2]))
            else:
                shx = _image_shift((cb & 7) - (ca & 7), pos, a, b, 0, lengths)
                shy = _image_shift(((cb >> 3) & 7) - ((ca >> 3) & 7), pos, a, b, 1, lengths)
                shz = _image_shift(((cb >> 6) & 7) - ((ca >> 6) & 7), pos, a, b, 2, lengths)
            rb, obx, oby, obz = _find_record(rec, b, width)
            wx = oax + shx - obx
            wy = oay + shy - oby
            wz = oaz + shz - obz
            if ra == rb:
                bits = rec[ra, 1]
                if wx != 0:
                    bits |= 1
                if wy != 0:
                    bits |= 2
                if wz != 0:
                    bits |= 4
                rec[ra, 1] = bits
                continue
            if not _fits_packed(wx, wy, wz, width):
                return largest, second, sumsq, links, wrap, False
            sa = np.int64(-rec[ra, 0])
            sb = np.int64(-rec[rb, 0])
            bits = rec[ra, 1] | rec[rb, 1]
            if sa < sb or (sa == sb and rb < ra):
                # attach ra under rb: off(ra) = I(ra) - I(rb) = -(Oa + s - Ob)
                rec[ra, 0] = rb
                rec[ra, 1] = _pack_offset(-wx, -wy, -wz, width)
                rec[rb, 0] = -(sa + sb)
                rec[rb, 1] = bits
                oax -= wx
                oay -= wy
                oaz -= wz
                ra = rb
            else:
                rec[rb, 0] = ra
                rec[rb, 1] = _pack_offset(wx, wy, wz, width)
                rec[ra, 0] = -(sa + sb)
                rec[ra, 1] = bits
            ssq += 2 * sa * sb
            s1, s2 = _merge_sizes(c0, c1, c2, c3, sa, sb, s1, s2)
        # only the cluster of a changed at this step
        mask = rec[ra, 1]
        if mask != 0:
            m = a + 1
            any_mask |= mask
            if wrap[0] < 0:
                wrap[0] = m
            for d in range(3):
                if (any_mask >> d) & 1 and wrap[1 + d] < 0:
                    wrap[1 + d] = m
            if mask == 7 and wrap[4] < 0:
                wrap[4] = m
        largest[a + 1] = s1
        second[a + 1] = s2
        sumsq[a + 1] = ssq
        links[a + 1] = nl
    return largest, second, sumsq, links, wrap, True


@numba.njit(cache=True)
def _wrap_flags(n, edges, shift):
    """Wrapping directions of the clusters of one periodic configuration: bit mask per node's root."""
    parent = np.arange(n)
    size = np.ones(n, dtype=np.int64)
    off = np.zeros((n, 3), dtype=np.int32)
    mask = np.zeros(n, dtype=np.int8)
    for e in range(edges.shape[0]):
        a = edges[e, 0]
        b = edges[e, 1]
        ra, oax, oay, oaz = _find_offset(parent, off, a)
        rb, obx, oby, obz = _find_offset(parent, off, b)
        wx = oax + shift[e, 0] - obx
        wy = oay + shift[e, 1] - oby
        wz = oaz + shift[e, 2] - obz
        if ra == rb:
            if wx != 0:
                mask[ra] |= 1
            if wy != 0:
                mask[ra] |= 2
            if wz != 0:
                mask[ra] |= 4
            continue
        if size[ra] < size[rb]:
            parent[ra] = rb
            size[rb] += size[ra]
            off[ra, 0] = -wx
            off[ra, 1] = -wy
            off[ra, 2] = -wz
            mask[rb] |= mask[ra]
        else:
            parent[rb] = ra
            size[ra] += size[rb]
            off[rb, 0] = wx
            off[rb, 1] = wy
            off[rb, 2] = wz
            mask[ra] |= mask[rb]
    union_mask = 0
    has_all = False
    has_any = False
    for v in range(n):
        if parent[v] == v:
            union_mask |= mask[v]
            if mask[v] != 0:
                has_any = True
            if mask[v] == 7:
                has_all = True
    return has_any, union_mask, has_all


@numba.njit(cache=True, parallel=True)
def _convolve(values, lam, n, binomial, tail):
    """sum_m w(m; lam) values[:, m] for each lam; NaN where the weight beyond n exceeds tail.

    The densities are independent: threads share them, each sum runs in one thread in the
    same order whatever the number of threads.
    """
    nq = values.shape[0]
    out = np.full((lam.shape[0], nq), np.nan)
    for g in numba.prange(lam.shape[0]):
        la = lam[g]
        if la <= 0.0:
            for q in range(nq):
                out[g, q] = values[q, 0]
            continue
        if binomial:
            p = la / n
            if p >= 1.0:
                for q in range(nq):
                    out[g, q] = values[q, n]
                continue
            m0 = int(math.floor((n + 1) * p))
            if m0 > n:
                m0 = n
            logp0 = (math.lgamma(n + 1.0) - math.lgamma(m0 + 1.0) - math.lgamma(n - m0 + 1.0)
                     + m0 * math.log(p) + (n - m0) * math.log1p(-p))
            ratio = p / (1.0 - p)
        else:
            m0 = int(math.floor(la))
            logp0 = m0 * math.log(la) - la - math.lgamma(m0 + 1.0)
            ratio = 0.0
        acc = np.zeros(nq)
        mass = 0.0
        if m0 <= n:
            w0 = math.exp(logp0)
            mass += w0
            for q in range(nq):
                acc[q] += w0 * values[q, m0]
        # upwards
        w = math.exp(logp0)
        m = m0
        while True:
            if binomial:
                if m >= n:
                    break
                w *= (n - m) / (m + 1.0) * ratio
            else:
                w *= la / (m + 1.0)
            m += 1
            if w < 1e-17 * (mass + 1e-300) and m > la:
                break
            if m > n:
                break
            mass += w
            for q in range(nq):
                acc[q] += w * values[q, m]
        # downwards
        w = math.exp(logp0)
        m = m0
        while m > 0:
            if binomial:
                w *= m / ((n - m + 1.0) * ratio)
            else:
                w *= m / la
            m -= 1
            if m <= n:
                mass += w
                for q in range(nq):
                    acc[q] += w * values[q, m]
            if w < 1e-17 * (mass + 1e-300) and m < la:
                break
        if binomial:
            missing = 0.0
        elif m0 > n:
            missing = 1.0
        else:
            # Poisson mass above n
            missing = 1.0 - mass
        if missing <= tail and mass > 0:
            for q in range(nq):
                out[g, q] = acc[q] / mass
    return out


# ---------------------------------------------------------------------------------------
# Python layer
# ---------------------------------------------------------------------------------------

def _image_shifts(positions, edges, box: Box, later_first: bool) -> np.ndarray:
    """Integer image vector s of each link a -> b (u(b) = u(a) + s L): s = -round((r_b - r_a)/L).

    With ``later_first`` the link runs from the later object (max index) to the earlier one.
    """
    e = np.asarray(edges)
    if later_first:
        a = np.maximum(e[:, 0], e[:, 1])
        b = np.minimum(e[:, 0], e[:, 1])
    else:
        a, b = e[:, 0], e[:, 1]
    lengths = np.asarray(box.lengths)
    d = (positions[b] - positions[a]) / lengths
    return (-np.rint(d)).astype(np.int32)


@dataclass(frozen=True)
class NZSweep:
    r"""One single-pass sweep: observables of the first :math:`m` objects for every m = 0..N.

    Arrays have length N + 1 and are indexed by the number of objects m (m = 0: empty box).
    ``largest``/``second`` are :math:`s_1, s_2`; ``sum_squares`` is :math:`\sum_c s_c^2`;
    ``num_links`` is the number of links among the first m objects.  ``first_wrap`` holds the
    number of objects at which a cluster first wraps (keys ``any``, ``x``, ``y``, ``z``, ``all``;
    ``-1``: never; all ``-1`` in a non-periodic box).

    References
    ----------
    M. E. J. Newman & R. M. Ziff, Phys. Rev. E 64, 016706 (2001), doi:10.1103/PhysRevE.64.016706; S. Mertens & C. Moore, Phys. Rev. E 86, 061109 (2012), doi:10.1103/PhysRevE.86.061109; Kim, Wu & Han, Nat. Commun. (2025), doi:10.1038/s41467-025-66228-3, Fig. 4b (S2/S1).

    Examples
    --------
    >>> sw = sample_sweep("sphere", 400, rng=3)
    >>> len(sw.largest) == sw.n + 1, int(sw.largest[1]), bool((sw.largest[1:] >= sw.second[1:]).all())
    (True, 1, True)
    """

    model: str
    n: int
    box: Box
    largest: np.ndarray
    second: np.ndarray
    sum_squares: np.ndarray
    num_links: np.ndarray
    first_wrap: dict = field(default_factory=dict)
    diameter: float = 1.0

    @property
    def excluded_volume(self) -> float:
        return excluded_volume(self.model, self.diameter)

    @property
    def max_density(self) -> float:
        return self.n * self.excluded_volume / self.box.volume

    @property
    def densities(self) -> np.ndarray:
        r""":math:`\eta_m = m v_{\rm ex}/V`, shape (N + 1,)."""
        return np.arange(self.n + 1) * self.excluded_volume / self.box.volume

    def at_numbers(self, m) -> dict[str, np.ndarray]:
        """The fixed-m curve at given numbers of objects m (1 <= m <= N)."""
        m = np.asarray(m, dtype=np.int64)
        if np.any(m < 1) or np.any(m > self.n):
            raise ValueError(f"numbers of objects must be in 1..{self.n}")
        mf = m.astype(np.float64)
        s1 = self.largest[m].astype(np.float64)
        out = {"m": m, "density": m * self.excluded_volume / self.box.volume, "S1": s1 / mf,
               "S2": self.second[m] / mf, "chi": (self.sum_squares[m] - s1 * s1) / mf,
               "mean_degree": 2.0 * self.num_links[m] / mf}
        if self.box.periodic:
            for key in ("any", "x", "y", "z", "all"):
                mw = self.first_wrap[key]
                out[f"wrap_{key}"] = ((mw > 0) & (m >= mw)).astype(np.float64)
            out["wrap_one"] = (out["wrap_x"] + out["wrap_y"] + out["wrap_z"]) / 3.0
        return out

    def fixed_density(self, densities, *, weights: str = "poisson", tail: float = 1e-9) -> dict[str, np.ndarray]:
        r"""The fixed-density curve :math:`Q(\eta) = \sum_m w(m;\eta) Q_m` (module docstring).

        ``weights``: ``"poisson"`` (grand canonical in the box, Mertens & Moore) or
        ``"binomial"`` (each of the N objects kept with p = eta/eta_max).  Values where the
        Poisson mass beyond N exceeds ``tail`` are NaN.  For m = 0, S1 = S2 = chi = <k> = 0.
        Returns ``density`` and ``S1``, ``S2``, ``chi``, ``mean_degree`` (and ``wrap_*`` in a
        periodic box), each of shape ``densities.shape``.
        """
        if weights not in ("poisson", "binomial"):
            raise ValueError(f"weights must be 'poisson' or 'binomial', got {weights!r}")
        eta = np.atleast_1d(np.asarray(densities, dtype=np.float64))
        if np.any(eta < 0) or not np.all(np.isfinite(eta)):
            raise ValueError("densities must be finite and >= 0")
        lam = eta * self.box.volume / self.excluded_volume
        m = np.arange(self.n + 1, dtype=np.float64)
        m[0] = 1.0
        s1 = self.largest.astype(np.float64)
        values = np.vstack([s1 / m, self.second / m, (self.sum_squares - s1 * s1) / m,
                            2.0 * self.num_links / m])
        values[:, 0] = 0.0
        conv = _convolve(values, lam, self.n, weights == "binomial", float(tail))
        out = {"density": eta, "S1": conv[:, 0], "S2": conv[:, 1], "chi": conv[:, 2], "mean_degree": conv[:, 3]}
        if self.box.periodic:
            ok = np.isfinite(conv[:, 0])
            for key in ("any", "x", "y", "z", "all"):
                r = wrapping_probability(self.first_wrap[key], lam, self.n, weights=weights)
                out[f"wrap_{key}"] = np.where(ok, r, np.nan)
            out["wrap_one"] = (out["wrap_x"] + out["wrap_y"] + out["wrap_z"]) / 3.0
        return out


def wrapping_probability(first_wrap, lam, n: int, *, weights: str = "poisson") -> np.ndarray:
    r"""P(m >= m_w) for m ~ Poisson(lam) or Binomial(n, lam/n): the fixed-density wrapping indicator.

    ``first_wrap`` (scalar or array, broadcast against ``lam``): the number of objects
    :math:`m_w` at which the sample first wraps; ``-1`` (never within N) gives 0 for binomial
    weights and :math:`P(m > N)` lower bound 0 for Poisson (NaN-free; the caller masks the tail).

    Parameters
    ----------
    first_wrap : int or array
        Number of objects at the first wrapping event (-1 or 0: never).
    lam : float or array
        Mean number of objects :math:`\lambda = \eta V / v_{\rm ex}`.
    n : int
        Objects in the sweep (binomial weights).
    weights : {"poisson", "binomial"}

    Returns
    -------
    array
        :math:`P(m \ge m_w)`: the regularised lower incomplete gamma :math:`P(m_w, \lambda)` (Poisson)
        or :math:`I_p(m_w, N - m_w + 1)` (binomial, :math:`p = \lambda/N`).

    References
    ----------
    M. E. J. Newman & R. M. Ziff, Phys. Rev. E 64, 016706 (2001), doi:10.1103/PhysRevE.64.016706, Eq. 2; S. Mertens & C. Moore, Phys. Rev. E 86, 061109 (2012), doi:10.1103/PhysRevE.86.061109, Eq. 3.

    Examples
    --------
    >>> float(wrapping_probability(5, 5.0, 10).round(4)), float(wrapping_probability(-1, 5.0, 10))
    (0.5595, 0.0)
    """
    mw = np.asarray(first_wrap, dtype=np.float64)
    lam = np.asarray(lam, dtype=np.float64)
    mw, lam = np.broadcast_arrays(mw, lam)
    out = np.zeros(lam.shape)
    ok = mw > 0
    if weights == "poisson":
        out[ok] = special.gammainc(mw[ok], lam[ok])
    else:
        p = np.clip(lam / n, 0.0, 1.0)
        out[ok] = special.betainc(mw[ok], n - mw[ok] + 1.0, p[ok])
    return out


def convolve_fixed_density(values, densities, *, n: int, volume: float, excluded_volume: float,
                           weights: str = "poisson", tail: float = 1e-9) -> np.ndarray:
    r"""Newman–Ziff convolution of any per-m array(s) ``values`` ``(..., N + 1)`` to fixed densities.

    Returns ``(len(densities), ...)`` (NaN where the Poisson tail beyond N exceeds ``tail``).

    Parameters
    ----------
    values : (..., N + 1) array
        A per-m observable :math:`Q_m`, m = 0..N.
    densities : array
        Densities :math:`\eta` at which to evaluate :math:`Q(\eta)`.
    n, volume, excluded_volume : int, float, float
        N, the box volume V and :math:`v_{\rm ex}` (so :math:`\lambda = \eta V/v_{\rm ex}`).
    weights : {"poisson", "binomial"}
    tail : float
        Largest Poisson mass beyond N accepted; NaN where it is exceeded.

    Returns
    -------
    array
        Shape ``(len(densities), ...)``.

    Raises
    ------
    ValueError
        When the last axis of ``values`` is not N + 1 long.

    References
    ----------
    S. Mertens & C. Moore, Phys. Rev. E 86, 061109 (2012), doi:10.1103/PhysRevE.86.061109, Eq. 3; M. E. J. Newman & R. M. Ziff, Phys. Rev. E 64, 016706 (2001), doi:10.1103/PhysRevE.64.016706, Eq. 2.

    Examples
    --------
    >>> import numpy as np
    >>> q = np.arange(11.0)  # Q_m = m: the binomial mean number of objects, lambda
    >>> convolve_fixed_density(q, [2.0], n=10, volume=1.0, excluded_volume=1.0, weights="binomial").round(6).tolist()
    [2.0]
    """
    v = np.asarray(values, dtype=np.float64)
    flat = v.reshape(-1, v.shape[-1])
    if flat.shape[1] != n + 1:
        raise ValueError(f"values must have N + 1 = {n + 1} entries along the last axis, got {flat.shape[1]}")
    lam = np.atleast_1d(np.asarray(densities, dtype=np.float64)) * volume / excluded_volume
    out = _convolve(np.ascontiguousarray(flat), lam, int(n), weights == "binomial", float(tail))
    return out.reshape((lam.shape[0],) + v.shape[:-1])


def box_for_sweep(model: str, n: int, max_density: float, *, periodic: bool, diameter: float = 1.0) -> Box:
    """The fixed box of a sweep: N objects reach ``max_density`` (:func:`tanglenet.models.box_for` there).

    Parameters
    ----------
    model : str
    n : int
    max_density : float
        The density the N objects reach (> 0).
    periodic : bool
    diameter : float

    Returns
    -------
    Box

    Raises
    ------
    ValueError
        For a largest density that is not finite and > 0.

    Examples
    --------
    >>> round(box_for_sweep("ring", 3000, 1.0, periodic=True).lengths[0], 6)
    14.645919
    """
    if not (np.isfinite(max_density) and max_density > 0):
        raise ValueError(f"the largest density of a sweep must be > 0, got {max_density}")
    return box_for(model, n, max_density, periodic=periodic, diameter=diameter)


def sweep_configuration(model: str, positions, normals, *, box: Box, diameter: float = 1.0,
                        edges=None) -> NZSweep:
    """Sweep a given configuration, adding objects in row order (lower tier).

    ``edges`` (optional) are the links of the full configuration; found with the model's
    own test when omitted.

    Parameters
    ----------
    model : str
    positions, normals : (N, 3) arrays (normals None for spheres)
    box : Box
        Keyword-only.  In a periodic box the first wrapping events are recorded too.
    diameter : float
    edges : (M, 2) int array, optional

    Returns
    -------
    NZSweep

    Raises
    ------
    ValueError
        For more than 2**31 - 2 objects, or image offsets beyond 2**20 box lengths.

    References
    ----------
    M. E. J. Newman & R. M. Ziff, Phys. Rev. E 64, 016706 (2001), doi:10.1103/PhysRevE.64.016706, Secs. II and IV (wrapping); J. Machta et al., Phys. Rev. E 54, 1332 (1996).

    Examples
    --------
    >>> import numpy as np
    >>> from tanglenet.geometry import Box
    >>> pos = np.array([[0.5, 0.5, 0.5], [1.0, 0.5, 0.5], [3.0, 3.0, 3.0]])
    >>> sw = sweep_configuration("sphere", pos, None, box=Box.cube(4.0))
    >>> sw.largest.tolist(), sw.num_links.tolist()
    ([0, 1, 2, 2], [0, 0, 1, 1])
    """
    pos = np.ascontiguousarray(positions, dtype=np.float64)
    n = pos.shape[0]
    if edges is None:
        edges = links_of(model, pos, normals, box=box, diameter=diameter)
    if n >= 2**31 - 1:
        raise ValueError(f"a sweep holds at most 2**31 - 2 objects, got {n}")
    edges = np.asarray(edges)
    if edges.dtype not in (np.int32, np.int64):
        edges = edges.astype(np.int64)
    edges = np.ascontiguousarray(edges).reshape(-1, 2)
    start, earlier = _csr_by_later(n, edges)
    if box.periodic:
        origin, lengths = box.as_arrays()
        # the bins decide image shifts exactly while r - origin is exact to far better than L/8
        use_bins = bool(np.max(np.abs(origin)) <= 1e6 * np.min(lengths))
        args = (n, start, earlier, pos, origin, lengths, use_bins)
        *out, fits = _sweep_periodic(*args, np.empty((n, 2), dtype=np.int32))
        if not fits:  # a cluster's tree winds more than 511 times: 21-bit fields
            *out, fits = _sweep_periodic(*args, np.empty((n, 2), dtype=np.int64))
            if not fits:
                raise ValueError("image offsets beyond 2**20 box lengths: are the positions far outside the box?")
        largest, second, sumsq, links, wrap = out
    else:
        largest, second, sumsq, links = _sweep_walled(n, start, earlier)
        wrap = (-1,) * 5
    first = dict(zip(("any", "x", "y", "z", "all"), (int(w) for w in wrap)))
    return NZSweep(model=model, n=n, box=box, largest=largest, second=second, sum_squares=sumsq,
                   num_links=links, first_wrap=first, diameter=float(diameter))


def sample_sweep(model: str, n: int, *, max_density: float | None = None, periodic: bool = False, rng=None,
                 diameter: float = 1.0) -> NZSweep:
    r"""Sample N objects in the box where they reach ``max_density`` and sweep them one at a time.

    ``rng``: Generator, SeedSequence or integer entropy (keyword-only).  The objects are those of
    :func:`tanglenet.models.draw_configuration` (positions, then normals of oriented shapes).
    ``max_density`` defaults to the shape's (:attr:`tanglenet.shapes.Shape.max_density`).

    Parameters
    ----------
    model : str
    n : int
    max_density : float, optional
    periodic : bool
    rng : Generator, SeedSequence or int
    diameter : float

    Returns
    -------
    NZSweep
        The per-m arrays of the N objects (and their first wrapping events in a periodic box);
        ``ValueError`` for an unknown model or N <= 0.

    References
    ----------
    M. E. J. Newman & R. M. Ziff, Phys. Rev. E 64, 016706 (2001), doi:10.1103/PhysRevE.64.016706; S. Mertens & C. Moore, Phys. Rev. E 86, 061109 (2012), doi:10.1103/PhysRevE.86.061109.

    Examples
    --------
    >>> sw = sample_sweep("ring", 500, max_density=3.0, periodic=True, rng=1)
    >>> sw.n, round(sw.max_density, 12), sorted(sw.first_wrap)
    (500, 3.0, ['all', 'any', 'x', 'y', 'z'])
    """
    shape = get_shape(model)
    if not isinstance(n, (int, np.integer)) or isinstance(n, bool) or n <= 0:
        raise ValueError(f"N must be a positive integer, got {n!r}")
    eta_max = shape.max_density if max_density is None else float(max_density)
    box = box_for_sweep(shape.name, int(n), eta_max, periodic=periodic, diameter=diameter)
    positions, normals = draw_configuration(shape, int(n), box, rng=rng)
    return sweep_configuration(shape.name, positions, normals, box=box, diameter=diameter)


def wrapping_of(positions, edges, *, box: Box) -> dict:
    """Which directions the clusters of one periodic configuration wrap around.

    Returns ``wrap_any`` (some cluster winds around the torus), ``wrap_x/y/z`` (some cluster
    wraps in that direction), ``wrap_all`` (one cluster wraps in all three), ``wrap_one``
    (mean of the three directions).  All False for a non-periodic box.

    Parameters
    ----------
    positions : (n, 3) array
    edges : (m, 2) int array
    box : Box

    Returns
    -------
    dict
        ``wrap_any``, ``wrap_x``, ``wrap_y``, ``wrap_z``, ``wrap_all`` (bool) and ``wrap_one`` (float).

    References
    ----------
    M. E. J. Newman & R. M. Ziff, Phys. Rev. E 64, 016706 (2001), doi:10.1103/PhysRevE.64.016706, Sec. IV; J. Machta et al., Phys. Rev. E 54, 1332 (1996).

    Examples
    --------
    >>> import numpy as np
    >>> from tanglenet.geometry import Box
    >>> pos = np.array([[0.25, 1.0, 1.0], [0.9, 1.0, 1.0], [1.55, 1.0, 1.0]])
    >>> ring = np.array([[0, 1], [1, 2], [0, 2]])  # the link 0-2 goes through the boundary: a loop around x
    >>> w = wrapping_of(pos, ring, box=Box.cube(2.0, periodic=True))
    >>> w["wrap_x"], w["wrap_y"], w["wrap_all"]
    (True, False, False)
    """
    if not box.periodic:
        return {"wrap_any": False, "wrap_x": False, "wrap_y": False, "wrap_z": False, "wrap_all": False,
                "wrap_one": 0.0}
    pos = np.ascontiguousarray(positions, dtype=np.float64)
    e = np.asarray(edges, dtype=np.int64).reshape(-1, 2)
    shift = _image_shifts(pos, e, box, later_first=False) if len(e) else np.zeros((0, 3), np.int32)
    has_any, umask, has_all = _wrap_flags(pos.shape[0], e, shift)
    bits = [bool((int(umask) >> d) & 1) for d in range(3)]
    return {"wrap_any": bool(has_any), "wrap_x": bits[0], "wrap_y": bits[1], "wrap_z": bits[2],
            "wrap_all": bool(has_all), "wrap_one": sum(bits) / 3.0}
