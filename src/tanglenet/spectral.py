r"""Spectral density of large networks: kernel polynomial method with the motif peaks counted exactly.

The adjacency spectrum of a network of :math:`N = 10^5-10^6` nodes cannot be diagonalised densely
(:math:`O(s^3)` time, :math:`O(s^2)` memory for a cluster of :math:`s` nodes).  This module estimates
its histogram :math:`P(\lambda)` on the same bins as :func:`tanglenet.observables.spectral_density`:

1. **small clusters exactly.**  :math:`A` is block-diagonal over clusters; every cluster of at most
   ``small_max`` nodes (isolated nodes included) is diagonalised exactly (stacked dense ``eigvalsh``).
2. **symmetric motifs exactly.**  In the remaining (large) clusters, a class of :math:`m` twins
   (:func:`tanglenet.observables.symmetric_motifs`: equal open or closed neighbourhoods) spans an
   :math:`(m-1)`-dimensional eigenspace of :math:`A` with eigenvalue 0 (open twins) or -1 (closed
   twins): the vectors supported on the class with zero sum.  These eigenvalues are counted exactly
   and added as delta weights; the random vectors are *deflated* (projected on the orthogonal
   complement, :math:`z \to Qz`, which replaces :math:`z` on each class by its class mean), so the
   smooth estimate below contains none of that mass.  Since these eigenspaces are invariant,
   :math:`\mathrm{tr}\, f(A) = n_0 f(0) + n_{-1} f(-1) + \mathrm{tr}\, f(A) Q`.
3. **the rest by the kernel polynomial method** (Weiße, Wellein, Alvermann & Fehske 2006,
   doi:10.1103/RevModPhys.78.275).  With :math:`H = (A - b)/a` scaled into :math:`[-1, 1]`
   (:math:`b \pm a` bracket the spectrum: the extreme eigenvalues from Lanczos, widened by a margin),
   the Chebyshev moments :math:`\mu_n = \mathrm{tr}\, T_n(H) Q` are estimated by Hutchinson's
   stochastic trace with :math:`R` Rademacher vectors,
   :math:`\mu_n \approx R^{-1}\sum_r z_r^\top Q\, T_n(H)\, Q z_r`, from the recurrence
   :math:`v_{n+1} = 2Hv_n - v_{n-1}` (two moments per product:
   :math:`\mu_{2n} = 2\langle v_n, v_n\rangle - \mu_0`, :math:`\mu_{2n+1} = 2\langle v_{n+1}, v_n\rangle - \mu_1`).
   The Jackson kernel :math:`g_n` damps the truncated series into a positive density of resolution
   :math:`\sigma_\lambda \approx \pi a / M` for :math:`M` moments, and the count in a bin
   :math:`[x_1, x_2] = [\cos\theta_1, \cos\theta_2]` is integrated in closed form,

   .. math:: n_b = \frac{g_0\mu_0(\theta_1-\theta_2)}{\pi}
             + \frac{2}{\pi}\sum_{n=1}^{M-1} g_n\mu_n \frac{\sin n\theta_1 - \sin n\theta_2}{n}.

   Each vector's estimate is normalised to the exact count :math:`\mathrm{tr}\, Q` of the deflated part.

Cost: :math:`O(R\, M\, \mathrm{nnz}(A)/2)` time and :math:`O(R\,N)` memory for the moments;
``num_moments`` defaults to :math:`\lceil \pi a / \sigma\rceil` with :math:`\sigma` = ``resolution``
(bin width / 10), ``num_vectors`` to about :math:`2\times 10^5 / N` (at least 4).  The statistical
error of a bin's mass fraction :math:`p_b` is at most :math:`\sqrt{2 p_b/(N R)}` (Rademacher
vectors); ``stderr`` estimates it from the spread over the vectors.  The bias is the Jackson
smoothing across the bin edges: an eigenvalue within :math:`\sim 2\sigma` of an edge is shared
between two bins.  Measured errors against the exact spectrum: ``docs/observables.md``.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numba
import numpy as np

from .observables import (Graph, SpectralDensity, _as_graph, _centred_bins, _subgraph, _twin_classes,
                          adjacency_eigenvalues, largest_cluster)
from .progress import progress as _progress
from .random import make_rng, resolve_entropy
from .resources import require_memory

__all__ = ["KPMSpectralDensity", "kpm_spectral_density", "jackson_kernel", "chebyshev_bin_counts",
           "spectral_bounds", "zero_multiplicity_bound", "dense_spectrum_memory", "kpm_memory"]


# ----------------------------------------------------------------------------------------------
# memory estimates
# ----------------------------------------------------------------------------------------------

def dense_spectrum_memory(cluster_size: int) -> int:
    """Bytes the exact dense spectrum of one cluster of ``cluster_size`` nodes needs: the matrix and
    LAPACK's copy of it, :math:`16 s^2` (eigenvalues only)."""
    s = int(cluster_size)
    return 16 * s * s + 64 * s


def kpm_memory(num_nodes: int, num_edges: int, num_vectors: int) -> int:
    """Bytes the KPM moments of a graph need: three blocks of ``num_vectors`` vectors and a CSR copy."""
    return 8 * 3 * int(num_nodes) * int(num_vectors) + 8 * (2 * int(num_edges) + int(num_nodes))


# ----------------------------------------------------------------------------------------------
# compiled kernels
# ----------------------------------------------------------------------------------------------

@numba.njit(cache=True, parallel=True)
def _chebyshev_steps(indptr, indices, inv_a, shift, prev, cur, steps, first, even, odd, nblocks):
    """``steps`` Chebyshev recurrence steps on a block of vectors (rows = nodes, columns = vectors).

    On entry ``prev, cur`` = :math:`v_{n-1}, v_n` (``first``: ``cur`` = :math:`v_0`, ``prev`` unused);
    each step writes :math:`v_{n+1} = 2Hv_n - v_{n-1}` (first step: :math:`Hv_0`) over ``prev`` and
    swaps.  ``even[s, r]`` = :math:`\\langle v_{n+1}, v_{n+1}\\rangle`, ``odd[s, r]`` =
    :math:`\\langle v_{n+1}, v_n\\rangle` of step s.  Returns the final ``(prev, cur)``."""
    n = cur.shape[0]
    nv = cur.shape[1]
    part_e = np.zeros((nblocks, nv))
    part_o = np.zeros((nblocks, nv))
    bs = (n + nblocks - 1) // nblocks
    for s in range(steps):
        c = inv_a if (first and s == 0) else 2.0 * inv_a
        d = 0.0 if (first and s == 0) else 1.0
        part_e[:, :] = 0.0
        part_o[:, :] = 0.0
        for b in numba.prange(nblocks):
            acc = np.empty(nv)
            lo = b * bs
            hi = min(n, lo + bs)
            for i in range(lo, hi):
                for r in range(nv):
                    acc[r] = -shift * cur[i, r]
                for p in range(indptr[i], indptr[i + 1]):
                    j = indices[p]
                    for r in range(nv):
                        acc[r] += cur[j, r]
                for r in range(nv):
                    x = c * acc[r] - d * prev[i, r]
                    part_o[b, r] += x * cur[i, r]
                    prev[i, r] = x
                    part_e[b, r] += x * x
        for r in range(nv):
            se = 0.0
            so = 0.0
            for b in range(nblocks):
                se += part_e[b, r]
                so += part_o[b, r]
            even[s, r] = se
            odd[s, r] = so
        tmp = prev
        prev = cur
        cur = tmp
    return prev, cur


# small work runs on one thread: on the oversubscribed 2-core machine a parallel region waits for
# a descheduled thread (measured: 62 ms per sparse product of a 1218-node graph, 7.6 s of the
# 8.4 s KPM spectrum at N = 4000, load 10)
PARALLEL_MIN_WORK = 2_000_000
"""Vector entries times neighbours per step above which the moments use threads."""


@numba.njit(cache=True)
def _deflate(z, class_ptr, class_nodes):
    """Replace ``z`` on each twin class by its class mean (projection on the complement of the twin eigenspaces)."""
    nv = z.shape[1]
    for c in range(class_ptr.shape[0] - 1):
        lo = class_ptr[c]
        hi = class_ptr[c + 1]
        for r in range(nv):
            s = 0.0
            for p in range(lo, hi):
                s += z[class_nodes[p], r]
            s /= hi - lo
            for p in range(lo, hi):
                z[class_nodes[p], r] = s


@numba.njit(cache=True)
def _leaf_removal(indptr, indices):
    """Karp-Sipser leaf removal: repeatedly delete a degree-1 node and its neighbour.

    Returns (number of nodes left isolated by the deletions, mask of the core that remains).
    For a pendant node v with neighbour u the nullity obeys eta(G) = eta(G - u - v)
    (Cvetkovic, Doob & Sachs), and an isolated node adds 1, so eta(G) = isolated + eta(core)."""
    n = indptr.shape[0] - 1
    deg = (indptr[1:] - indptr[:-1]).copy()
    alive = np.ones(n, dtype=np.bool_)
    stack = np.empty(n, dtype=np.int64)
    top = 0
    for v in range(n):
        if deg[v] == 1:
            stack[top] = v
            top += 1
    isolated = 0
    while top > 0:
        top -= 1
        v = stack[top]
        if not alive[v] or deg[v] != 1:
            continue
        u = -1
        for p in range(indptr[v], indptr[v + 1]):
            if alive[indices[p]]:
                u = indices[p]
                break
        alive[v] = False
        alive[u] = False
        for p in range(indptr[u], indptr[u + 1]):
            w = indices[p]
            if alive[w]:
                deg[w] -= 1
                if deg[w] == 1:
                    stack[top] = w
                    top += 1
                elif deg[w] == 0:
                    alive[w] = False
                    isolated += 1
    return isolated, alive


def zero_multiplicity_bound(graph, edges=None) -> int:
    r"""A lower bound on the multiplicity of the eigenvalue 0 of :math:`A`, counted exactly.

    The larger of two bounds: the isolated nodes plus :math:`\sum (m-1)` over the open twin
    classes (:func:`tanglenet.observables.symmetric_motifs`), and the nodes left isolated by leaf
    removal plus the same twin count of the core that remains (the nullity is unchanged by deleting
    a pendant node and its neighbour).  Cost O(N + M) plus the twin search.
    """
    g = _as_graph(graph, edges)
    iso0 = int(np.sum(g.degrees == 0))
    twins = iso0 + int(sum(len(c) - 1 for c in _twin_classes(g, closed=False)))
    if g.num_edges == 0:
        return twins
    isolated, alive = _leaf_removal(g.indptr.astype(np.int64), g.indices)
    core_nodes = np.flatnonzero(alive)
    core_twins = 0
    if core_nodes.size:
        core = _subgraph(g, core_nodes)
        core_twins = int(np.sum(core.degrees == 0)) + int(sum(len(c) - 1 for c in _twin_classes(core, closed=False)))
    return max(twins, int(isolated) + core_twins)   # the nodes isolated from the start are in the core


# ----------------------------------------------------------------------------------------------
# kernel and bin integrals
# ----------------------------------------------------------------------------------------------

def jackson_kernel(num_moments: int) -> np.ndarray:
    r"""Jackson damping factors :math:`g_n`, n = 0..M-1 (Weiße et al. 2006, Eq. 71).

    .. math:: g_n = \frac{(M-n+1)\cos\frac{\pi n}{M+1} + \sin\frac{\pi n}{M+1}\cot\frac{\pi}{M+1}}{M+1}
    """
    m = int(num_moments)
    n = np.arange(m, dtype=np.float64)
    q = math.pi / (m + 1)
    return ((m - n + 1) * np.cos(q * n) + np.sin(q * n) / math.tan(q)) / (m + 1)


def chebyshev_bin_counts(moments, edges_x) -> np.ndarray:
    r"""Integral of the Jackson-damped Chebyshev series over bins whose edges are ``edges_x`` (in [-1, 1]).

    ``moments`` ``(..., M)`` are :math:`\mu_n` (already damped or not: pass :math:`g_n\mu_n`);
    returns ``(..., len(edges_x) - 1)``, the mass of each bin; the masses sum to :math:`\mu_0` when
    the edges span [-1, 1].
    """
    mu = np.asarray(moments, dtype=np.float64)
    x = np.clip(np.asarray(edges_x, dtype=np.float64), -1.0, 1.0)
    theta = np.arccos(x)                                   # decreasing in x
    m = mu.shape[-1]
    n = np.arange(1, m)
    # F(theta) = mu_0 (pi - theta)/pi + (2/pi) sum mu_n sin(n (pi - ...)): use the antiderivative
    # of rho(x) dx from -1, G(x) = [mu_0 (pi - theta) - 2 sum_n mu_n sin(n theta)/n] / pi
    basis = np.sin(np.outer(theta, n)) / n                 # (E, M-1)
    cum = (mu[..., :1] * (math.pi - theta) - 2.0 * mu[..., 1:] @ basis.T) / math.pi
    return np.diff(cum, axis=-1)


# ----------------------------------------------------------------------------------------------
# bounds of the spectrum
# ----------------------------------------------------------------------------------------------

@numba.njit(cache=True, parallel=True)
def _matvec(indptr, indices, x, out):
    for i in numba.prange(indptr.shape[0] - 1):
        acc = 0.0
        for p in range(indptr[i], indptr[i + 1]):
            acc += x[indices[p]]
        out[i] = acc


class _threads:
    """Run numba's parallel regions on one thread when the work per region is small."""

    def __init__(self, work: int):
        self.n = numba.get_num_threads() if work >= PARALLEL_MIN_WORK else 1

    def __enter__(self):
        self.before = numba.get_num_threads()
        numba.set_num_threads(self.n)
        return self.n

    def __exit__(self, *exc):
        numba.set_num_threads(self.before)


def _bounds_csr(indptr, indices, gen, *, power_steps: int = 60, lanczos_steps: int = 60) -> tuple[float, float]:
    with _threads(indices.size + indptr.size):
        return _bounds_csr_impl(indptr, indices, gen, power_steps, lanczos_steps)


def _bounds_csr_impl(indptr, indices, gen, power_steps, lanczos_steps):
    from scipy.linalg import eigvalsh_tridiagonal

    n = indptr.shape[0] - 1
    y = np.empty(n)
    # Collatz-Wielandt: for a nonnegative A and any x > 0, lambda_max <= max_i (A x)_i / x_i.  x from
    # power iteration of A + I (positive, no oscillation on bipartite parts); rigorous at every step.
    x = np.ones(n)
    for _ in range(power_steps):
        _matvec(indptr, indices, x, y)
        y += x
        x = y / np.max(y)
    _matvec(indptr, indices, x, y)
    hi = float(np.max(y / x))
    # lambda_min: the smallest Ritz value of a plain Lanczos run (inside the spectrum, so the caller
    # adds a margin and checks the Chebyshev vectors stay bounded); never below -lambda_max
    v = gen.random(n) - 0.5
    v /= np.linalg.norm(v)
    v_old = np.zeros(n)
    alpha, beta = [], []
    b = 0.0
    for _ in range(min(lanczos_steps, n)):
        _matvec(indptr, indices, v, y)
        y -= b * v_old
        a_k = float(v @ y)
        y -= a_k * v
        b = float(np.linalg.norm(y))
        alpha.append(a_k)
        beta.append(b)
        if b < 1e-10:
            break
        v_old, v = v, y / b
    ritz = eigvalsh_tridiagonal(np.array(alpha), np.array(beta[:-1])) if len(alpha) > 1 else np.array(alpha)
    lo = max(float(ritz[0]), -hi)
    return lo, hi


def spectral_bounds(adjacency, *, rng=None) -> tuple[float, float]:
    r"""Bounds of the spectrum of a sparse 0/1 adjacency matrix: :math:`(\ell, u)` with :math:`\lambda_{max} \le u`.

    :math:`u` is the Collatz-Wielandt bound :math:`\max_i (Ax)_i/x_i` (rigorous for any positive
    :math:`x`; :math:`x` from 60 power iterations of :math:`A + I`; measured within 1e-12 of the
    Perron root on CP graphs of :math:`10^5-10^6` nodes); :math:`\ell` is the smallest Ritz value of
    60 Lanczos steps (an estimate from inside, :math:`\ge \lambda_{min}`), at least :math:`-u`.
    """
    import scipy.sparse as sp

    a = sp.csr_matrix(adjacency)
    return _bounds_csr(a.indptr.astype(np.int64), a.indices, make_rng(rng))


# ----------------------------------------------------------------------------------------------
# the estimate
# ----------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class KPMSpectralDensity(SpectralDensity):
    r"""Estimated unit-area histogram :math:`P(\lambda)` (same bins and meaning as :class:`SpectralDensity`).

    ``method`` is ``"kpm"``; ``stderr`` the statistical standard error of each bin's density (from
    the spread over the random vectors; 0 where every eigenvalue was computed exactly);
    ``peak_weights`` the fractions of all eigenvalues counted *exactly* at :math:`\lambda = 0` and
    :math:`-1` (small clusters' eigenvalues within 1e-8, isolated nodes, the twin eigenspaces of
    the large clusters, and for 0 the larger count of :func:`zero_multiplicity_bound`): lower
    bounds on the true peak weights (the zeros leaf removal finds beyond the twins are not
    deflated: they stay in the smooth part, inside the bin at 0); ``num_exact`` the eigenvalues known
    exactly (small clusters and twins), ``num_deflated`` the twin eigenvalues among them;
    ``num_moments``, ``num_vectors`` and ``bounds`` (the interval :math:`b \pm a` mapped onto [-1, 1]) of
    the KPM part, whose node count is ``num_kpm_nodes``; ``entropy`` the root entropy of the random
    vectors (when ``rng`` was an integer or None), ``seconds`` the wall time.
    """

    method: str = "kpm"
    stderr: np.ndarray = field(default_factory=lambda: np.zeros(0))
    peak_weights: dict = field(default_factory=dict)
    num_exact: int = 0
    num_deflated: int = 0
    num_kpm_nodes: int = 0
    num_moments: int = 0
    num_vectors: int = 0
    bounds: tuple = (0.0, 0.0)
    entropy: int | None = None
    seconds: float = 0.0

    def as_dict(self) -> dict:
        d = super().as_dict()
        d.update(method=self.method, stderr=self.stderr.tolist(), peak_weights=dict(self.peak_weights),
                 num_exact=self.num_exact, num_deflated=self.num_deflated, num_kpm_nodes=self.num_kpm_nodes,
                 num_moments=self.num_moments, num_vectors=self.num_vectors, bounds=list(self.bounds),
                 entropy=self.entropy)
        return d


def _class_arrays(classes) -> tuple[np.ndarray, np.ndarray]:
    ptr = np.zeros(len(classes) + 1, dtype=np.int64)
    if classes:
        ptr[1:] = np.cumsum([len(c) for c in classes])
        nodes = np.concatenate([np.asarray(c, dtype=np.int64) for c in classes])
    else:
        nodes = np.zeros(0, dtype=np.int64)
    return ptr, nodes


def kpm_spectral_density(graph, edges=None, *, part: str = "all", bin_width: float = 0.2, bins=None,
                         num_moments: int | None = None, resolution: float | None = None,
                         num_vectors: int | None = None, small_max: int = 64, deflate: bool = True,
                         max_moments: int = 16384, rng=None, progress: bool = False) -> KPMSpectralDensity:
    r"""Histogram of the adjacency spectrum by the kernel polynomial method, the motif peaks exact.

    ``part`` is ``"all"`` (all N eigenvalues) or ``"largest"`` (the largest cluster's).  Clusters of
    at most ``small_max`` nodes are diagonalised exactly; twin eigenvalues (0 and -1) of the others
    are counted exactly and deflated (``deflate=False`` leaves them to the smooth estimate); the rest
    is estimated from ``num_moments`` Chebyshev moments (default :math:`\lceil\pi a/\sigma\rceil`,
    :math:`\sigma` = ``resolution``, default ``bin_width/10``; at most ``max_moments``) with
    ``num_vectors`` Rademacher vectors drawn from ``rng`` (keyword-only).  ``bins`` (edges)
    overrides the default grid (centred on multiples of ``bin_width``, as for the exact histogram).
    ``progress`` shows a progress bar on stderr.  See the module docstring for the method, its cost
    and its error; the result says which parts were exact.
    """
    import scipy.sparse as sp

    t_start = time.perf_counter()
    if part not in ("all", "largest"):
        raise ValueError(f"part must be 'all' or 'largest', got {part!r}")
    if not (np.isfinite(bin_width) and bin_width > 0):
        raise ValueError(f"bin_width must be > 0, got {bin_width}")
    if num_vectors is not None and int(num_vectors) < 2:
        raise ValueError(f"num_vectors must be >= 2 (the spread gives the error), got {num_vectors}")
    if num_moments is not None and int(num_moments) < 2:
        raise ValueError(f"num_moments must be >= 2, got {num_moments}")
    g = _as_graph(graph, edges)
    if part == "largest":
        g, _ = largest_cluster(g)
    n = g.n
    entropy = None
    if rng is None or isinstance(rng, (int, np.integer)):
        entropy = resolve_entropy(None if rng is None else int(rng))
        rng = entropy
    gen = make_rng(rng)

    # 1. small clusters exactly
    node_size = g.sizes[g.labels]
    small_nodes = np.flatnonzero(node_size <= small_max)
    big_nodes = np.flatnonzero(node_size > small_max)
    if small_nodes.size:
        ev_small = adjacency_eigenvalues(_subgraph(g, small_nodes), max_cluster_size=small_max)
    else:
        ev_small = np.zeros(0)
    lmax = float(np.max(np.abs(ev_small))) if ev_small.size else 0.0

    # 2. twins of the large clusters
    n0 = n1 = zero_big = 0
    lo_b = hi_b = 0.0
    kpm_counts = None
    kpm_var = None
    m_used = r_used = 0
    if big_nodes.size:
        gb = _subgraph(g, big_nodes)
        classes = []
        if deflate:
            open_c = _twin_classes(gb, closed=False)
            closed_c = _twin_classes(gb, closed=True)
            n0 = int(sum(len(c) - 1 for c in open_c))
            n1 = int(sum(len(c) - 1 for c in closed_c))
            classes = open_c + closed_c
        nb = gb.n
        trace_q = nb - n0 - n1
        zero_big = zero_multiplicity_bound(gb) if deflate else 0   # >= n0: leaf removal finds more zeros

        # 3. KPM on the deflated rest.  Nodes renumbered by reverse Cuthill-McKee: neighbours get
        # nearby indices, so the products read memory in order (measured 8x faster at N = 1e6).
        from scipy.sparse.csgraph import reverse_cuthill_mckee

        a_csr = sp.csr_matrix((np.ones(gb.indices.size), gb.indices, gb.indptr), shape=(nb, nb))
        perm = reverse_cuthill_mckee(a_csr, symmetric_mode=True)
        a_csr = a_csr[perm][:, perm].tocsr()
        a_csr.sort_indices()
        new_index = np.empty(nb, dtype=np.int64)
        new_index[perm] = np.arange(nb)
        cptr, cnodes = _class_arrays(classes)
        cnodes = new_index[cnodes]
        del gb
        indptr = a_csr.indptr.astype(np.int64)
        indices = a_csr.indices
        lam_lo, lam_hi = _bounds_csr(indptr, indices, gen)
        lmax = max(lmax, abs(lam_lo), abs(lam_hi))
        if bins is None:
            bins = _centred_bins(lmax, bin_width)
        bins_arr = np.asarray(bins, dtype=np.float64)
        res = float(resolution) if resolution is not None else bin_width / 10.0
        r_used = int(num_vectors) if num_vectors is not None else int(min(64, max(4, math.ceil(2e5 / nb))))
        require_memory(kpm_memory(nb, a_csr.nnz // 2, r_used), f"the KPM spectrum of {nb} nodes with {r_used} vectors",
                       "pass fewer num_vectors")
        del a_csr
        for attempt in range(2):
            margin = 0.01 * (lam_hi - lam_lo) + 1e-3
            lo_b, hi_b = lam_lo - margin, lam_hi + margin
            a_half = 0.5 * (hi_b - lo_b)
            b_mid = 0.5 * (hi_b + lo_b)
            m_used = int(num_moments) if num_moments is not None else int(math.ceil(math.pi * a_half / res))
            m_used = max(2, min(int(max_moments), m_used + (m_used % 2)))
            nsteps = m_used // 2
            z = gen.choice(np.array([-1.0, 1.0]), size=(nb, r_used))
            if cnodes.size:
                _deflate(z, cptr, cnodes)
            mu = np.empty((r_used, m_used))
            mu[:, 0] = np.einsum("ij,ij->j", z, z)
            prev = np.zeros_like(z)
            cur = z
            even = np.empty((nsteps, r_used))
            odd = np.empty((nsteps, r_used))
            work = r_used * (indices.size + nb)
            chunk = max(1, min(nsteps, int(2e8 // max(1, work))))
            blown = False
            with _threads(work) as threads:
                nblocks = 8 * threads
                with _progress(nsteps, "spectrum (KPM moments)", enabled=progress) as bar:
                    done = 0
                    while done < nsteps:
                        k = min(chunk, nsteps - done)
                        prev, cur = _chebyshev_steps(indptr, indices, 1.0 / a_half, b_mid, prev, cur, k,
                                                     done == 0, even[done:done + k], odd[done:done + k], nblocks)
                        done += k
                        bar.update(k)
                        # |T_n(H) z| <= |z| while the spectrum is inside [-1, 1]; growth: the bounds are wrong
                        if np.any(even[done - 1] > mu[:, 0] * (1.0 + 1e-6) + 1e-9):
                            blown = True
                            break
            if not blown:
                break
            # the Lanczos estimate of lambda_min was too high: use -lambda_max (Perron) and start again
            lam_lo = -lam_hi
        else:  # pragma: no cover - [-u, u] contains the spectrum
            raise RuntimeError("the Chebyshev recurrence diverged even with the degree bound")
        mu1 = odd[0]
        mu[:, 1] = mu1
        for s in range(1, nsteps):
            mu[:, 2 * s] = 2.0 * even[s - 1] - mu[:, 0]
            mu[:, 2 * s + 1] = 2.0 * odd[s] - mu1
        damped = mu * jackson_kernel(m_used)[None, :]
        x_edges = (bins_arr - b_mid) / a_half
        per_vec = chebyshev_bin_counts(damped, x_edges)          # (R, B)
        # when the grid covers the spectrum, the Jackson tails past its outermost edges belong to the
        # end bins (a narrower grid of the caller's leaves out what lies beyond, as np.histogram does)
        if bins_arr[0] <= lam_lo and bins_arr[-1] >= lam_hi:
            per_vec[:, 0] += chebyshev_bin_counts(damped, np.array([-1.0, x_edges[0]]))[:, 0]
            per_vec[:, -1] += chebyshev_bin_counts(damped, np.array([x_edges[-1], 1.0]))[:, 0]
        per_vec *= (trace_q / mu[:, 0])[:, None]                 # each vector normalised to tr Q exactly
        kpm_counts = per_vec.mean(axis=0)
        kpm_var = per_vec.var(axis=0, ddof=1) / r_used if r_used > 1 else np.zeros(per_vec.shape[1])
    else:
        if bins is None:
            bins = _centred_bins(lmax, bin_width)
        bins_arr = np.asarray(bins, dtype=np.float64)

    widths = np.diff(bins_arr)
    counts = np.histogram(ev_small, bins=bins_arr)[0].astype(np.float64)
    for value, mult in ((0.0, n0), (-1.0, n1)):
        if mult:
            b = int(np.searchsorted(bins_arr, value, side="right") - 1)
            if 0 <= b < counts.size:
                counts[b] += mult
    var = np.zeros(counts.size)
    if kpm_counts is not None:
        counts += kpm_counts
        var += kpm_var
    density = counts / (n * widths)
    stderr = np.sqrt(var) / (n * widths)
    exact_zero = int(np.sum(np.abs(ev_small) < 1e-8)) + max(n0, zero_big)
    exact_m1 = int(np.sum(np.abs(ev_small + 1.0) < 1e-8)) + n1
    return KPMSpectralDensity(
        bins=bins_arr, density=density, num_eigenvalues=int(n), num_samples=1, method="kpm", stderr=stderr,
        peak_weights={"0": exact_zero / n, "-1": exact_m1 / n}, num_exact=int(ev_small.size + n0 + n1),
        num_deflated=int(n0 + n1), num_kpm_nodes=int(big_nodes.size), num_moments=int(m_used),
        num_vectors=int(r_used), bounds=(float(lo_b), float(hi_b)), entropy=entropy,
        seconds=time.perf_counter() - t_start)
