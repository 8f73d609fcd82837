r"""Eccentricities of a large cluster within a budget: bounding BFS first, then sampled sources.

The exact bounding method (Takes & Kosters 2011, doi:10.3390/a4030231;
:func:`tanglenet.observables.eccentricities`) may need thousands of breadth-first searches on a
cluster of :math:`10^5-10^6` nodes.  :func:`budgeted_eccentricities` runs it for at most
``time_budget`` seconds (or ``max_bfs`` searches, which is reproducible); if every node's bounds
have met, the result is exact.  Otherwise the cluster splits into the nodes already *resolved*
(:math:`\mathcal R`, exact :math:`e_i`) and the rest :math:`\mathcal U`, with bounds
:math:`\ell_i \le e_i \le u_i`.  From :math:`\mathcal U`, up to :math:`m` = ``num_sources`` nodes are
drawn uniformly without replacement and their :math:`e_i` computed (one BFS each, in parallel;
a second budget, ``sample_budget``, may stop this after at least ``min_sources`` searches, and
:math:`m` is then the number searched).  Both stages search a copy of the cluster renumbered by
reverse Cuthill-McKee, which keeps a BFS's memory reads local.
The stratified difference estimator (the lower bounds as a control variate)

.. math:: \hat{\bar e} = \frac{1}{s}\Big(\sum_{i\in\mathcal R} e_i + \sum_{i\in\mathcal U} \ell_i
          + |\mathcal U|\,\bar x_m\Big),
          \qquad \mathrm{se} = \frac{|\mathcal U|}{s}\,\hat\sigma_m\sqrt{\frac{1 - m/|\mathcal U|}{m}}

is unbiased (:math:`x_i = e_i - \ell_i \ge 0` the excess over the lower bound, :math:`\bar x_m`,
:math:`\hat\sigma_m` its mean and standard deviation over the sample, :math:`s` the cluster
size) and never below the lower bracket; the bounds give a bracket that holds with certainty,
:math:`s^{-1}\sum_i \ell_i \le \bar e \le s^{-1}\sum_i u_i` (sampled nodes counted exactly).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numba
import numpy as np

from .observables import EccentricityResult, Graph, _bfs, _ecc_of_sources
from .progress import progress as _progress
from .random import make_rng, resolve_entropy

__all__ = ["BudgetedEccentricityResult", "budgeted_eccentricities"]


@numba.njit(cache=True)
def _bounding_steps(indptr, indices, lower, upper, cand, state, max_steps, dist, queue):
    """Up to ``max_steps`` BFS of the bounding method, resumable.

    ``state`` = [number of unresolved candidates (compacted at the front of ``cand``), next source,
    pick_upper (0/1), BFS done]; ``dist`` must be -1 everywhere on entry and is left so."""
    left = state[0]
    v = state[1]
    pick_upper = state[2] == 1
    steps = 0
    while left > 0 and steps < max_steps:
        e, tail = _bfs(indptr, indices, v, dist, queue)   # BFS from v
        steps += 1
        kept = 0
        best = -1
        for c in range(left):
            w = cand[c]
            d = dist[w]
            lo = e - d
            if d > lo:
                lo = d
            if lo > lower[w]:
                lower[w] = lo
            hi = e + d
            if hi < upper[w]:
                upper[w] = hi
            if lower[w] == upper[w]:
                continue
            cand[kept] = w
            kept += 1
            if best < 0:
                best = w
            elif pick_upper:
                if upper[w] > upper[best] or (upper[w] == upper[best] and lower[w] < lower[best]):
                    best = w
            else:
                if lower[w] < lower[best] or (lower[w] == lower[best] and upper[w] > upper[best]):
                    best = w
        left = kept
        for r in range(tail):
            dist[queue[r]] = -1
        v = best
        pick_upper = not pick_upper
    state[0] = left
    state[1] = v
    state[2] = 1 if pick_upper else 0
    state[3] += steps


@dataclass(frozen=True)
class BudgetedEccentricityResult(EccentricityResult):
    r"""An :class:`~tanglenet.observables.EccentricityResult` with what the budget allowed.

    ``method`` is ``"exact"`` (the bounding closed, or every unresolved node was sampled) or
    ``"bounding+sampled"``; ``mean_lower`` / ``mean_upper`` bracket the true mean with certainty;
    ``num_resolved`` counts the nodes the bounding resolved, ``num_bounding_bfs`` its searches;
    ``stopped_by`` is ``"time"``, ``"max_bfs"`` or None (finished); ``seconds`` the wall time.
    """

    mean_lower: float = math.nan
    mean_upper: float = math.nan
    num_resolved: int = 0
    num_bounding_bfs: int = 0
    stopped_by: str | None = None
    seconds: float = 0.0


def budgeted_eccentricities(cluster: Graph, nodes=None, *, time_budget: float | None = 60.0,
                            max_bfs: int | None = None, num_sources: int = 1000,
                            sample_budget: float | None = None, min_sources: int = 32, rng=None,
                            progress: bool = False) -> BudgetedEccentricityResult:
    r"""Mean eccentricity of one connected graph: bounding BFS within a budget, then sampled sources.

    ``cluster`` must be connected (e.g. the first value of
    :func:`tanglenet.observables.largest_cluster`); ``nodes`` are its nodes' original indices
    (default ``0..s-1``).  The bounding stops after ``time_budget`` seconds or ``max_bfs``
    searches, whichever comes first (None: no limit of that kind); then ``num_sources`` unresolved
    nodes are drawn with ``rng`` (keyword-only) and searched in random order, one BFS of
    :math:`O(s + M)` each, until all are done or ``sample_budget`` seconds (default: ``time_budget``;
    None: no limit) have passed - but at least ``min_sources``.  Stopping on time keeps a uniform
    sample without replacement (a prefix of a random order); ``num_sources`` of the result says how
    many were searched.  See the module docstring for the estimator and its error.
    """
    t0 = time.perf_counter()
    s = cluster.n
    nodes = np.arange(s) if nodes is None else np.asarray(nodes)
    if time_budget is not None and not (time_budget >= 0):
        raise ValueError(f"time_budget must be >= 0 seconds or None, got {time_budget}")
    if max_bfs is not None and int(max_bfs) < 0:
        raise ValueError(f"max_bfs must be >= 0 or None, got {max_bfs}")
    if int(num_sources) < 2:
        raise ValueError(f"num_sources must be >= 2 for a sampled estimate, got {num_sources}")
    if s == 1:
        return BudgetedEccentricityResult(0.0, 0.0, "exact", 1, 1, 0, np.zeros(1, dtype=np.int64), nodes,
                                          None, 0.0, 0.0, 1, 0, None, time.perf_counter() - t0)
    # renumber by reverse Cuthill-McKee: neighbours get nearby indices, so a BFS reads memory in
    # order (a cluster of 1e6 CP nodes in random order is bound by memory latency); work in the new
    # numbering, report in the old one
    import scipy.sparse as sp
    from scipy.sparse.csgraph import reverse_cuthill_mckee

    a = sp.csr_matrix((np.ones(cluster.indices.size, dtype=np.int8), cluster.indices, cluster.indptr), shape=(s, s))
    perm = reverse_cuthill_mckee(a, symmetric_mode=True).astype(np.int64)   # new -> old
    a = a[perm][:, perm].tocsr()
    a.sort_indices()
    indptr = a.indptr.astype(np.int64)
    indices = a.indices
    del a
    old_to_new = np.empty(s, dtype=np.int64)
    old_to_new[perm] = np.arange(s)
    lower = np.zeros(s, dtype=np.int64)
    upper = np.full(s, s, dtype=np.int64)
    cand = np.arange(s, dtype=np.int64)
    dist = np.full(s, -1, dtype=np.int64)
    queue = np.empty(s, dtype=np.int64)
    state = np.array([s, int(old_to_new[np.argmax(cluster.degrees)]), 1, 0], dtype=np.int64)
    chunk = 1
    stopped = None
    with _progress(s, "eccentricity (bounding BFS)", enabled=progress) as bar:
        while state[0] > 0:
            if max_bfs is not None and state[3] >= int(max_bfs):
                stopped = "max_bfs"
                break
            elapsed = time.perf_counter() - t0
            if time_budget is not None and elapsed >= time_budget:
                stopped = "time"
                break
            k = chunk if max_bfs is None else min(chunk, int(max_bfs) - int(state[3]))
            left_before = int(state[0])
            t1 = time.perf_counter()
            _bounding_steps(indptr, indices, lower, upper, cand, state, k, dist, queue)
            dt = time.perf_counter() - t1
            bar.update(left_before - int(state[0]))
            # aim at ~0.5 s per call (and never overshoot the time budget by more than that)
            chunk = int(max(1, min(4 * chunk, 0.5 * k / max(dt, 1e-6))))
    nbfs = int(state[3])
    left = int(state[0])
    # back to the cluster's own numbering
    lower = lower[old_to_new]
    upper = upper[old_to_new]
    cand[:left] = perm[cand[:left]]
    if left == 0:
        ecc = lower
        return BudgetedEccentricityResult(float(ecc.mean()), 0.0, "exact", s, s, nbfs, ecc, nodes, None,
                                          float(ecc.mean()), float(ecc.mean()), s, nbfs, None,
                                          time.perf_counter() - t0)
    unresolved = np.sort(cand[:left])
    resolved_mask = np.ones(s, dtype=bool)
    resolved_mask[unresolved] = False
    entropy = None
    if rng is None or isinstance(rng, (int, np.integer)):
        entropy = resolve_entropy(None if rng is None else int(rng))
        rng = entropy
    m = int(min(int(num_sources), left))
    pick = make_rng(rng).choice(unresolved, size=m, replace=False) if m < left else unresolved
    ecc_pick = np.empty(m, dtype=np.int64)
    nthreads = numba.get_num_threads()
    step = 2 * nthreads
    budget = time_budget if sample_budget is None else sample_budget
    t_sample = time.perf_counter()
    done = 0
    with _progress(m, "eccentricity (sampled BFS)", enabled=progress) as bar:
        while done < m:
            if (budget is not None and done >= min(m, max(2, int(min_sources)))
                    and time.perf_counter() - t_sample >= budget):
                break
            b = min(m, done + step)
            ecc_pick[done:b] = _ecc_of_sources(indptr, indices, old_to_new[pick[done:b]], nthreads)
            bar.update(b - done)
            done = b
    if done < m:           # stopped by the sampling budget: the searched prefix is the sample
        stopped = stopped or "time"
        m, pick, ecc_pick = done, pick[:done], ecc_pick[:done]
    order = np.argsort(pick)
    pick, ecc_pick = pick[order], ecc_pick[order]
    exact_vals = lower.copy()
    exact_vals[pick] = ecc_pick
    known = resolved_mask.copy()
    known[pick] = True
    lo_all = lower.copy()
    hi_all = upper.copy()
    lo_all[pick] = hi_all[pick] = ecc_pick
    sum_resolved = float(lower[resolved_mask].sum())
    if m == left:  # every unresolved node was searched
        ecc = exact_vals
        return BudgetedEccentricityResult(float(ecc.mean()), 0.0, "exact", s, s, nbfs + m, ecc, nodes, None,
                                          float(ecc.mean()), float(ecc.mean()), s - left, nbfs, stopped,
                                          time.perf_counter() - t0)
    # difference estimator: e_i = l_i + (e_i - l_i), the lower bounds known for every node and the
    # excess sampled; unbiased, never below the certain lower bracket, and its variance is that of
    # the excess (at N = 1e6, about a fifth of the plain sample mean's standard error)
    excess = (ecc_pick - lower[pick]).astype(np.float64)
    mean = (sum_resolved + float(lower[unresolved].sum()) + left * float(excess.mean())) / s
    stderr = left / s * float(excess.std(ddof=1)) * math.sqrt((1.0 - m / left) / m)
    idx = np.flatnonzero(known)
    return BudgetedEccentricityResult(mean, stderr, "bounding+sampled", s, m, nbfs + m, exact_vals[idx], nodes[idx],
                                      entropy, float(lo_all.mean()), float(hi_all.mean()), s - left, nbfs, stopped,
                                      time.perf_counter() - t0)
