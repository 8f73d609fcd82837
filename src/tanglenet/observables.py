r"""Network observables of entanglement networks.

Every function takes a graph as its first argument(s), in one of three forms:

* ``n, edges`` - the number of nodes :math:`N` and an ``(M, 2)`` integer edge list (any orientation
  and order; nodes are ``0..N-1``);
* a :class:`Graph` from :func:`build_graph` (build it once when several observables are wanted);
* a ``scipy.sparse`` adjacency matrix (symmetric, zero diagonal; any non-zero entry is an edge).

Conventions (Kim, Wu & Han): cluster sizes :math:`s_1 \ge s_2 \ge \dots`;
:math:`S_1 = s_1/N`, :math:`S_2 = s_2/N`; the susceptibility excludes the largest cluster,

.. math:: \chi = \frac{1}{N}\sum_{i \ne 1} s_i^2 ;

the mean clustering coefficient averages over all :math:`N` nodes with :math:`C_i = 0` for
:math:`k_i < 2` (paper, Methods "Mean clustering coefficient").

Bad input.  Nodes outside ``0..N-1`` and self-loops raise ``ValueError``.  Duplicate edges
(repeated rows, or both ``(i, j)`` and ``(j, i)``) are **reported and merged**: a
``UserWarning`` names how many were dropped, the count is kept in
:attr:`Graph.num_duplicates`, and every observable is computed on the simple graph (an
entanglement is a yes/no relation, so a repeated row carries no information).  Pass
``duplicates="error"`` to :func:`build_graph` to refuse them instead.  A graph without edges
is valid (every node is its own cluster).

Compiled kernels (numba) do the per-node work: CSR construction with de-duplication
(O(N + M log k_max)), triangle counts by the degree-ordered forward algorithm (O(M^{3/2}) at
worst), breadth-first searches for eccentricities (bounding method for the exact values,
parallel over sources for the sampled estimate).  Spectra use LAPACK, cluster by cluster.  Cluster labels come from
:func:`tanglenet.clusters.label_clusters` (union-find, O(M alpha(N))).
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass
from functools import cached_property

import numba
import numpy as np

from .clusters import label_clusters, validate_edges
from .random import make_rng, resolve_entropy

__all__ = [
    "ClusterSummary", "cluster_summary",
    "Graph", "build_graph", "graph_from_adjacency", "adjacency_matrix",
    "largest_cluster_fraction", "second_cluster_fraction", "susceptibility",
    "cluster_size_distribution", "total_cluster_number", "num_clusters", "largest_cluster",
    "degrees", "mean_degree", "degree_distribution", "PoissonComparison", "poisson_distance",
    "triangles", "local_clustering", "mean_clustering", "mean_clustering_k2",
    "EccentricityResult", "eccentricities", "mean_eccentricity", "node_eccentricity",
    "adjacency_eigenvalues", "SpectralDensity", "spectral_density", "average_spectral_density",
    "adjacency_spectrum", "SymmetricMotifs", "symmetric_motifs",
    "TauFit", "fit_cluster_exponent", "pooled_cluster_sizes",
    "OBSERVABLES", "EXTRA_OBSERVABLES", "compute_observables",
]


# ----------------------------------------------------------------------------------------------
# cluster summary from sizes (used by models.sample)
# ----------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class ClusterSummary:
    """S1, S2, chi, mean degree and counts of one graph."""

    n: int
    num_links: int
    num_clusters: int
    S1: float
    S2: float
    chi: float
    mean_degree: float

    def as_dict(self) -> dict:
        return {k: getattr(self, k) for k in self.__dataclass_fields__}


def cluster_summary(sizes, n: int, num_links: int) -> ClusterSummary:
    r"""S1, S2, chi and :math:`\langle k\rangle = 2M/N` from cluster sizes (any order).

    ``sizes`` must sum to ``n``; isolated nodes count as clusters of size 1.  Cost O(n_c log n_c).

    Parameters
    ----------
    sizes : array of int
        Cluster sizes, summing to ``n``.
    n : int
    num_links : int

    Returns
    -------
    ClusterSummary

    Raises
    ------
    ValueError
        When the sizes do not sum to n.

    References
    ----------
    Kim, Wu & Han, Nat. Commun. (2025), doi:10.1038/s41467-025-66228-3, Figs. 1h, 3a, b and 4.

    Examples
    --------
    >>> s = cluster_summary([3, 2, 1], 6, 4)
    >>> s.S1, s.num_clusters, round(s.chi, 6)
    (0.5, 3, 0.833333)
    """
    s = np.sort(np.asarray(sizes, dtype=np.int64))[::-1]
    if s.sum() != n:
        raise ValueError(f"cluster sizes sum to {int(s.sum())}, not to n = {n}")
    s1 = int(s[0]) if s.size else 0
    s2 = int(s[1]) if s.size > 1 else 0
    chi = float(np.sum(s[1:].astype(np.float64) ** 2) / n)
    return ClusterSummary(n=int(n), num_links=int(num_links), num_clusters=int(s.size), S1=s1 / n, S2=s2 / n,
                          chi=chi, mean_degree=2.0 * num_links / n)


# ----------------------------------------------------------------------------------------------
# the graph: simple, undirected, CSR with sorted rows
# ----------------------------------------------------------------------------------------------

@numba.njit(cache=True)
def _insertion_sort(a, lo, hi):
    for i in range(lo + 1, hi):
        x = a[i]
        j = i - 1
        while j >= lo and a[j] > x:
            a[j + 1] = a[j]
            j -= 1
        a[j + 1] = x


@numba.njit(cache=True)
def _build_csr(n, edges, index_zero):
    """Symmetric CSR with sorted, de-duplicated rows.  Returns (indptr, indices, num_dropped_entries)."""
    m = edges.shape[0]
    deg = np.zeros(n + 1, dtype=np.int64)
    for e in range(m):
        deg[edges[e, 0] + 1] += 1
        deg[edges[e, 1] + 1] += 1
    for v in range(n):
        deg[v + 1] += deg[v]
    indptr = deg
    pos = indptr[:-1].copy()
    indices = np.empty(2 * m, dtype=index_zero.dtype)
    for e in range(m):
        a = edges[e, 0]
        b = edges[e, 1]
        indices[pos[a]] = b
        pos[a] += 1
        indices[pos[b]] = a
        pos[b] += 1
    # sort each row, then drop repeats (compacting in place)
    out = 0
    new_ptr = np.empty(n + 1, dtype=np.int64)
    new_ptr[0] = 0
    for v in range(n):
        lo = indptr[v]
        hi = indptr[v + 1]
        if hi - lo <= 32:
            _insertion_sort(indices, lo, hi)
        else:
            indices[lo:hi] = np.sort(indices[lo:hi])
        prev = -1
        for p in range(lo, hi):
            x = indices[p]
            if x != prev:
                indices[out] = x
                out += 1
                prev = x
        new_ptr[v + 1] = out
    return new_ptr, indices[:out].copy(), 2 * m - out


@numba.njit(cache=True)
def _upper_edges(indptr, indices):
    n = indptr.shape[0] - 1
    m = indices.shape[0] // 2
    out = np.empty((m, 2), dtype=np.int64)
    c = 0
    for u in range(n):
        for p in range(indptr[u], indptr[u + 1]):
            v = indices[p]
            if v > u:
                out[c, 0] = u
                out[c, 1] = v
                c += 1
    return out


@dataclass(frozen=True, eq=False)
class Graph:
    """A simple undirected graph: ``n`` nodes, unique edges ``(M, 2)`` with i < j sorted, and CSR rows.

    ``indptr`` ``(N+1,)`` and ``indices`` ``(2M,)`` hold the sorted neighbour lists
    (``indices[indptr[i]:indptr[i+1]]``); ``num_duplicates`` counts the edges merged on input.
    Cluster labels, sizes and degrees are computed on first use and cached.
    """

    n: int
    edges: np.ndarray
    indptr: np.ndarray
    indices: np.ndarray
    num_duplicates: int = 0

    @property
    def num_edges(self) -> int:
        return int(self.edges.shape[0])

    @cached_property
    def degrees(self) -> np.ndarray:
        return np.diff(self.indptr)

    @cached_property
    def _clusters(self):
        return label_clusters(self.n, self.edges)

    @property
    def labels(self) -> np.ndarray:
        """Cluster label of each node (0, 1, ... by first node)."""
        return self._clusters[0]

    @property
    def sizes(self) -> np.ndarray:
        """Cluster sizes indexed by label (not sorted)."""
        return self._clusters[1]

    @cached_property
    def sorted_sizes(self) -> np.ndarray:
        """Cluster sizes, largest first: s_1 >= s_2 >= ..."""
        return np.sort(self.sizes)[::-1]

    @cached_property
    def largest_label(self) -> int:
        """Label of the largest cluster (ties: the one whose first node is lowest)."""
        return int(np.argmax(self.sizes))

    @cached_property
    def triangle_counts(self) -> np.ndarray:
        """Triangles through each node (see :func:`triangles`), computed once."""
        if self.num_edges == 0:
            return np.zeros(self.n, dtype=np.int64)
        return _triangles(self.indptr, self.indices)

    def neighbors(self, v: int) -> np.ndarray:
        """Sorted neighbour list of node ``v`` (a view)."""
        return self.indices[self.indptr[v]:self.indptr[v + 1]]


def build_graph(n: int, edges, *, duplicates: str = "merge") -> Graph:
    r"""Validate an edge list and build the simple graph (CSR with sorted rows).

    ``duplicates="merge"`` (default) drops repeated edges - a row given twice, or both
    ``(i, j)`` and ``(j, i)`` - with a ``UserWarning`` naming how many; ``"error"`` raises
    ``ValueError`` instead.  Out-of-range nodes and self-loops always raise ``ValueError``.
    Cost O(N + M log k_max); memory 2M + N + 1 integers.

    Parameters
    ----------
    n : int
        Number of nodes N (> 0); nodes are ``0..N-1``, isolated ones included.
    edges : (M, 2) int array_like
        Edge list, any orientation and order; an empty list is a graph without edges.  Float
        arrays are accepted when every entry is an integer value.
    duplicates : {"merge", "error"}, optional
        Keyword-only.  What to do with repeated edges (default ``"merge"``).

    Returns
    -------
    Graph
        ``edges`` unique with i < j, sorted; ``indptr`` ``(N+1,)`` and ``indices`` ``(2M,)`` the
        sorted neighbour lists; ``num_duplicates`` the number of edges merged.

    Raises
    ------
    ValueError
        For ``duplicates`` not ``"merge"``/``"error"``, N not a positive integer, ``edges`` not of
        shape (M, 2) or with non-integer entries, a node outside ``0..N-1``, a self-loop, or (with
        ``duplicates="error"``) a duplicate edge.

    References
    ----------
    Kim, Wu & Han, Nat. Commun. (2025), doi:10.1038/s41467-025-66228-3, Fig. 2a (nodes are particles, edges their topological links).

    Examples
    --------
    >>> g = build_graph(4, [(1, 0), (1, 2), (2, 0), (2, 3)])
    >>> g.n, g.num_edges, g.edges.tolist()
    (4, 4, [[0, 1], [0, 2], [1, 2], [2, 3]])
    >>> g.neighbors(2).tolist(), g.num_duplicates
    ([0, 1, 3], 0)
    >>> build_graph(3, [(0, 1), (1, 0)], duplicates="error")
    Traceback (most recent call last):
        ...
    ValueError: the edge list has 1 duplicate edge(s) (repeated rows or reversed pairs)
    """
    if duplicates not in ("merge", "error"):
        raise ValueError(f"duplicates must be 'merge' or 'error', got {duplicates!r}")
    e = validate_edges(n, edges)
    n = int(n)
    e = np.ascontiguousarray(e, dtype=np.int64)
    index_zero = np.zeros(1, dtype=np.int32 if n < 2**31 - 1 else np.int64)
    indptr, indices, dropped = _build_csr(n, e, index_zero)
    ndup = int(dropped // 2)
    if ndup:
        if duplicates == "error":
            raise ValueError(f"the edge list has {ndup} duplicate edge(s) (repeated rows or reversed pairs)")
        warnings.warn(f"{ndup} duplicate edge(s) (repeated rows or reversed pairs) were merged; "
                      f"{e.shape[0] - ndup} distinct edges remain", UserWarning, stacklevel=3)
    uniq = _upper_edges(indptr, indices) if indices.size else np.zeros((0, 2), dtype=np.int64)
    return Graph(n=n, edges=uniq, indptr=indptr, indices=indices, num_duplicates=ndup)


def graph_from_adjacency(adjacency) -> Graph:
    r"""A :class:`Graph` from a symmetric ``scipy.sparse`` (or dense) adjacency matrix.

    Any non-zero off-diagonal entry is an edge (weights are ignored); a non-zero diagonal entry
    (self-loop) or an asymmetric pattern raises ``ValueError``.  Explicitly stored zeros are no
    edges.  Cost O(N + nnz).

    Parameters
    ----------
    adjacency : (N, N) scipy.sparse matrix or array_like
        Symmetric pattern, zero diagonal.

    Returns
    -------
    Graph
        The simple graph on N nodes (see :func:`build_graph`).

    Raises
    ------
    ValueError
        For a matrix that is not square, has a non-zero diagonal entry, or whose pattern is not
        symmetric; for N = 0 (via :func:`build_graph`).

    References
    ----------
    R. Albert & A.-L. Barabási, Rev. Mod. Phys. 74, 47 (2002), doi:10.1103/RevModPhys.74.47.

    Examples
    --------
    >>> import numpy as np
    >>> graph_from_adjacency(np.array([[0, 2, 0], [2, 0, 0], [0, 0, 0]])).edges.tolist()
    [[0, 1]]
    >>> graph_from_adjacency(np.array([[0, 1], [0, 0]]))
    Traceback (most recent call last):
        ...
    ValueError: the adjacency matrix is not symmetric (the graph must be undirected)
    """
    import scipy.sparse as sp

    a = sp.csr_matrix(adjacency)
    if a.ndim != 2 or a.shape[0] != a.shape[1]:
        raise ValueError(f"an adjacency matrix must be square, got shape {a.shape}")
    a.eliminate_zeros()
    if a.diagonal().any():
        i = int(np.flatnonzero(a.diagonal())[0])
        raise ValueError(f"the adjacency matrix has a self-loop at node {i}")
    pattern = (a != 0).astype(np.int8)
    if (pattern != pattern.T).nnz:
        raise ValueError("the adjacency matrix is not symmetric (the graph must be undirected)")
    coo = sp.triu(pattern, k=1).tocoo()
    return build_graph(int(a.shape[0]), np.column_stack([coo.row, coo.col]).astype(np.int64))


def _as_graph(graph, edges=None) -> Graph:
    if isinstance(graph, Graph):
        if edges is not None:
            raise ValueError("pass either a Graph or (n, edges), not both")
        return graph
    try:
        import scipy.sparse as sp

        if sp.issparse(graph):
            return graph_from_adjacency(graph)
    except ImportError:  # pragma: no cover
        pass
    if edges is None:
        raise ValueError("pass (n, edges), a Graph from build_graph, or a sparse adjacency matrix")
    return build_graph(graph, edges)


def adjacency_matrix(graph, edges=None):
    r"""The symmetric 0/1 adjacency matrix :math:`A_{ij}` as ``scipy.sparse.csr_matrix`` ``(N, N)``.

    :math:`A_{ij} = 1` when nodes i and j are linked (duplicates merged), 0 otherwise; the
    diagonal is zero.  Entries are float64.  Cost O(N + M).

    Parameters
    ----------
    graph : int, Graph or scipy.sparse matrix
        The number of nodes N (then ``edges`` is required), a :class:`Graph` from
        :func:`build_graph`, or a symmetric ``scipy.sparse`` adjacency matrix (then no ``edges``).
    edges : (M, 2) int array_like, optional
        The edge list when ``graph`` is N: nodes ``0..N-1``, any orientation and order; duplicate
        edges are merged with a ``UserWarning``.

    Returns
    -------
    scipy.sparse.csr_matrix
        Shape ``(N, N)``, 2M stored ones, rows sorted.

    Raises
    ------
    ValueError
        For a bad graph: N not a positive integer, ``edges`` not of shape (M, 2) or not
        integers, a node outside ``0..N-1``, a self-loop, a non-square, asymmetric or
        self-looped adjacency matrix, a Graph passed together with ``edges``, or N without ``edges``.

    References
    ----------
    Kim, Wu & Han, Nat. Commun. (2025), doi:10.1038/s41467-025-66228-3, Fig. 3f and Extended Data Fig. 9 (spectra of A).

    Examples
    --------
    >>> adjacency_matrix(3, [(0, 1), (2, 1)]).toarray().astype(int).tolist()
    [[0, 1, 0], [1, 0, 1], [0, 1, 0]]
    """
    import scipy.sparse as sp

    g = _as_graph(graph, edges)
    data = np.ones(g.indices.size, dtype=np.float64)
    return sp.csr_matrix((data, g.indices, g.indptr), shape=(g.n, g.n))


# ----------------------------------------------------------------------------------------------
# clusters
# ----------------------------------------------------------------------------------------------

def largest_cluster_fraction(graph, edges=None) -> float:
    r"""Order parameter :math:`S_1 = s_1/N`, with :math:`s_1` the number of nodes of the largest cluster.

    Clusters are connected components; an isolated node is a cluster of size 1.  Exact for the
    graph given; as an estimate of the infinite-system order parameter it carries finite-size
    corrections, :math:`S_1 \sim N^{-\beta/\bar\nu}` at the threshold.  Cost O(M alpha(N)).

    Parameters
    ----------
    graph : int, Graph or scipy.sparse matrix
        The number of nodes N (then ``edges`` is required), a :class:`Graph` from
        :func:`build_graph`, or a symmetric ``scipy.sparse`` adjacency matrix (then no ``edges``).
    edges : (M, 2) int array_like, optional
        The edge list when ``graph`` is N: nodes ``0..N-1``, any orientation and order; duplicate
        edges are merged with a ``UserWarning``.

    Returns
    -------
    float in [1/N, 1]

    Raises
    ------
    ValueError
        For a bad graph: N not a positive integer, ``edges`` not of shape (M, 2) or not
        integers, a node outside ``0..N-1``, a self-loop, a non-square, asymmetric or
        self-looped adjacency matrix, a Graph passed together with ``edges``, or N without ``edges``.

    References
    ----------
    Kim, Wu & Han, Nat. Commun. (2025), doi:10.1038/s41467-025-66228-3, Figs. 1h, 3a, 4 and Extended Data Fig. 7a (:math:`S_1 \equiv s_1/N`); D. Stauffer & A. Aharony, Introduction to Percolation Theory (Taylor & Francis, 1994), doi:10.1201/9781315274386.

    Examples
    --------
    >>> largest_cluster_fraction(6, [(0, 1), (1, 2), (3, 4)])
    0.5
    """
    g = _as_graph(graph, edges)
    return float(g.sorted_sizes[0]) / g.n


def second_cluster_fraction(graph, edges=None) -> float:
    r""":math:`S_2 = s_2/N`, the relative size of the second-largest cluster (0 if there is one cluster).

    :math:`s_2` is the number of nodes of the second-largest cluster, :math:`N` the number of
    nodes; ties with the largest count (two clusters of size :math:`s_1` give :math:`S_2 = S_1`).
    It peaks near the threshold of a finite system (paper, Fig. 4b, Extended Data Fig. 7b).
    Exact; cost O(M alpha(N)).

    Parameters
    ----------
    graph : int, Graph or scipy.sparse matrix
        The number of nodes N (then ``edges`` is required), a :class:`Graph` from
        :func:`build_graph`, or a symmetric ``scipy.sparse`` adjacency matrix (then no ``edges``).
    edges : (M, 2) int array_like, optional
        The edge list when ``graph`` is N: nodes ``0..N-1``, any orientation and order; duplicate
        edges are merged with a ``UserWarning``.

    Returns
    -------
    float in [0, 1/2]

    Raises
    ------
    ValueError
        For a bad graph: N not a positive integer, ``edges`` not of shape (M, 2) or not
        integers, a node outside ``0..N-1``, a self-loop, a non-square, asymmetric or
        self-looped adjacency matrix, a Graph passed together with ``edges``, or N without ``edges``.

    References
    ----------
    Kim, Wu & Han, Nat. Commun. (2025), doi:10.1038/s41467-025-66228-3, Fig. 4b (S2/S1 crossings); J. Almeira et al., Phys. Rev. E 101, 012306 (2020), doi:10.1103/PhysRevE.101.012306.

    Examples
    --------
    >>> round(second_cluster_fraction(5, [(0, 1), (2, 3), (3, 4)]), 6)
    0.4
    >>> second_cluster_fraction(2, [(0, 1)])
    0.0
    """
    g = _as_graph(graph, edges)
    s = g.sorted_sizes
    return float(s[1]) / g.n if s.size > 1 else 0.0


def susceptibility(graph, edges=None) -> float:
    r"""Susceptibility :math:`\chi = N^{-1} \sum_{i \ne 1} s_i^2`, the largest cluster excluded.

    :math:`s_i` is the size of the i-th largest cluster and :math:`N` the number of nodes; ties for
    the largest cluster remove one of them only.  Exact; cost O(M alpha(N)).  Near the threshold
    :math:`\chi \propto |\eta-\eta_c|^{-\gamma}`.

    Parameters
    ----------
    graph : int, Graph or scipy.sparse matrix
        The number of nodes N (then ``edges`` is required), a :class:`Graph` from
        :func:`build_graph`, or a symmetric ``scipy.sparse`` adjacency matrix (then no ``edges``).
    edges : (M, 2) int array_like, optional
        The edge list when ``graph`` is N: nodes ``0..N-1``, any orientation and order; duplicate
        edges are merged with a ``UserWarning``.

    Returns
    -------
    float >= 0
        0 for a single cluster.

    Raises
    ------
    ValueError
        For a bad graph: N not a positive integer, ``edges`` not of shape (M, 2) or not
        integers, a node outside ``0..N-1``, a self-loop, a non-square, asymmetric or
        self-looped adjacency matrix, a Graph passed together with ``edges``, or N without ``edges``.

    References
    ----------
    Kim, Wu & Han, Nat. Commun. (2025), doi:10.1038/s41467-025-66228-3, Figs. 1i, 3b and Extended Data Fig. 7c (:math:`\chi \equiv \sum_{i\ne1} s_i^2/N`).

    Examples
    --------
    >>> susceptibility(4, [(0, 1), (1, 2)])  # the lone node is all that is left: 1/4
    0.25
    """
    g = _as_graph(graph, edges)
    s = g.sorted_sizes[1:].astype(np.float64)
    return float(np.sum(s * s) / g.n)


def num_clusters(graph, edges=None) -> int:
    r"""Number of clusters :math:`N_c` (connected components, isolated nodes included); exact, O(M alpha(N)).

    Parameters
    ----------
    graph : int, Graph or scipy.sparse matrix
        The number of nodes N (then ``edges`` is required), a :class:`Graph` from
        :func:`build_graph`, or a symmetric ``scipy.sparse`` adjacency matrix (then no ``edges``).
    edges : (M, 2) int array_like, optional
        The edge list when ``graph`` is N: nodes ``0..N-1``, any orientation and order; duplicate
        edges are merged with a ``UserWarning``.

    Returns
    -------
    int in [1, N]

    Raises
    ------
    ValueError
        For a bad graph: N not a positive integer, ``edges`` not of shape (M, 2) or not
        integers, a node outside ``0..N-1``, a self-loop, a non-square, asymmetric or
        self-looped adjacency matrix, a Graph passed together with ``edges``, or N without ``edges``.

    References
    ----------
    Kim, Wu & Han, Nat. Commun. (2025), doi:10.1038/s41467-025-66228-3, Extended Data Fig. 6i, j (total cluster number).

    Examples
    --------
    >>> num_clusters(7, [(0, 6), (2, 3)])
    5
    """
    return int(_as_graph(graph, edges).sizes.size)


def cluster_size_distribution(graph, edges=None) -> tuple[np.ndarray, np.ndarray]:
    r"""Cluster size distribution :math:`n_s = N_s / N`.

    :math:`N_s` is the number of clusters with exactly :math:`s` nodes and :math:`N` the number of
    nodes, so :math:`\sum_s s\, n_s = 1` and :math:`\sum_s n_s` is the total cluster number per
    node.  All clusters are counted, the largest included (exclude it yourself for a
    power-law plot above the threshold).  Cost O(N).

    Parameters
    ----------
    graph : int, Graph or scipy.sparse matrix
        The number of nodes N (then ``edges`` is required), a :class:`Graph` from
        :func:`build_graph`, or a symmetric ``scipy.sparse`` adjacency matrix (then no ``edges``).
    edges : (M, 2) int array_like, optional
        The edge list when ``graph`` is N: nodes ``0..N-1``, any orientation and order; duplicate
        edges are merged with a ``UserWarning``.

    Returns
    -------
    s : (K,) int64 array
        The cluster sizes present, ascending.
    n_s : (K,) float64 array
        :math:`n_s` for each of them.

    Raises
    ------
    ValueError
        For a bad graph: N not a positive integer, ``edges`` not of shape (M, 2) or not
        integers, a node outside ``0..N-1``, a self-loop, a non-square, asymmetric or
        self-looped adjacency matrix, a Graph passed together with ``edges``, or N without ``edges``.

    References
    ----------
    Kim, Wu & Han, Nat. Commun. (2025), doi:10.1038/s41467-025-66228-3, Fig. 3g and Extended Data Fig. 6 (:math:`n_s \equiv N_s/N`, :math:`n_s \sim s^{-\tau}`).

    Examples
    --------
    >>> s, ns = cluster_size_distribution(6, [(0, 1), (1, 2), (3, 4)])
    >>> s.tolist(), ns.round(6).tolist()
    ([1, 2, 3], [0.166667, 0.166667, 0.166667])
    """
    g = _as_graph(graph, edges)
    s, counts = np.unique(g.sizes, return_counts=True)
    return s.astype(np.int64), counts / g.n


def total_cluster_number(graph, edges=None) -> float:
    r"""Normalised total cluster number :math:`\sum_s n_s = N_c / N`, :math:`N_c` clusters, :math:`N` nodes.

    Exact; cost O(M alpha(N)).

    Parameters
    ----------
    graph : int, Graph or scipy.sparse matrix
        The number of nodes N (then ``edges`` is required), a :class:`Graph` from
        :func:`build_graph`, or a symmetric ``scipy.sparse`` adjacency matrix (then no ``edges``).
    edges : (M, 2) int array_like, optional
        The edge list when ``graph`` is N: nodes ``0..N-1``, any orientation and order; duplicate
        edges are merged with a ``UserWarning``.

    Returns
    -------
    float in (0, 1]

    Raises
    ------
    ValueError
        For a bad graph: N not a positive integer, ``edges`` not of shape (M, 2) or not
        integers, a node outside ``0..N-1``, a self-loop, a non-square, asymmetric or
        self-looped adjacency matrix, a Graph passed together with ``edges``, or N without ``edges``.

    References
    ----------
    Kim, Wu & Han, Nat. Commun. (2025), doi:10.1038/s41467-025-66228-3, Extended Data Fig. 6i, j.

    Examples
    --------
    >>> total_cluster_number(6, [(0, 1), (1, 2), (3, 4)])
    0.5
    """
    g = _as_graph(graph, edges)
    return g.sizes.size / g.n


def largest_cluster(graph, edges=None) -> tuple[Graph, np.ndarray]:
    r"""The largest cluster as its own :class:`Graph` and the original index of each of its nodes.

    Ties: the cluster whose lowest node index is smallest.  The subgraph's nodes are numbered
    0..s_1-1 in ascending order of their original index.  Cost O(N + M).

    Parameters
    ----------
    graph : int, Graph or scipy.sparse matrix
        The number of nodes N (then ``edges`` is required), a :class:`Graph` from
        :func:`build_graph`, or a symmetric ``scipy.sparse`` adjacency matrix (then no ``edges``).
    edges : (M, 2) int array_like, optional
        The edge list when ``graph`` is N: nodes ``0..N-1``, any orientation and order; duplicate
        edges are merged with a ``UserWarning``.

    Returns
    -------
    sub : Graph
        The induced subgraph on the :math:`s_1` nodes of the largest cluster.
    nodes : (s_1,) int array
        Original index of each of its nodes, ascending.

    Raises
    ------
    ValueError
        For a bad graph: N not a positive integer, ``edges`` not of shape (M, 2) or not
        integers, a node outside ``0..N-1``, a self-loop, a non-square, asymmetric or
        self-looped adjacency matrix, a Graph passed together with ``edges``, or N without ``edges``.

    References
    ----------
    Kim, Wu & Han, Nat. Commun. (2025), doi:10.1038/s41467-025-66228-3, Fig. 3c, d (eccentricities of the largest cluster).

    Examples
    --------
    >>> sub, nodes = largest_cluster(6, [(0, 1), (3, 4), (4, 5)])
    >>> sub.n, sub.edges.tolist(), nodes.tolist()
    (3, [[0, 1], [1, 2]], [3, 4, 5])
    """
    g = _as_graph(graph, edges)
    nodes = np.flatnonzero(g.labels == g.largest_label)
    return _subgraph(g, nodes), nodes


def _subgraph(g: Graph, nodes: np.ndarray) -> Graph:
    """Induced subgraph on ``nodes`` (ascending), relabelled 0..len(nodes)-1."""
    local = np.full(g.n, -1, dtype=np.int64)
    local[nodes] = np.arange(nodes.size)
    e = g.edges
    keep = (local[e[:, 0]] >= 0) & (local[e[:, 1]] >= 0)
    sub = local[e[keep]]
    return build_graph(int(nodes.size), sub)


# ----------------------------------------------------------------------------------------------
# degrees
# ----------------------------------------------------------------------------------------------

def degrees(graph, edges=None) -> np.ndarray:
    r"""Degree :math:`k_i = \sum_j A_{ij}` (number of distinct neighbours) of every node, ``int64 (N,)``; O(N).

    Parameters
    ----------
    graph : int, Graph or scipy.sparse matrix
        The number of nodes N (then ``edges`` is required), a :class:`Graph` from
        :func:`build_graph`, or a symmetric ``scipy.sparse`` adjacency matrix (then no ``edges``).
    edges : (M, 2) int array_like, optional
        The edge list when ``graph`` is N: nodes ``0..N-1``, any orientation and order; duplicate
        edges are merged with a ``UserWarning``.

    Returns
    -------
    (N,) int64 array

    Raises
    ------
    ValueError
        For a bad graph: N not a positive integer, ``edges`` not of shape (M, 2) or not
        integers, a node outside ``0..N-1``, a self-loop, a non-square, asymmetric or
        self-looped adjacency matrix, a Graph passed together with ``edges``, or N without ``edges``.

    References
    ----------
    Kim, Wu & Han, Nat. Commun. (2025), doi:10.1038/s41467-025-66228-3, Fig. 2 (node degree k, the number of links of a particle).

    Examples
    --------
    >>> degrees(4, [(0, 1), (0, 2)]).tolist()
    [2, 1, 1, 0]
    """
    return _as_graph(graph, edges).degrees.astype(np.int64)


def mean_degree(graph, edges=None) -> float:
    r"""Mean degree :math:`\langle k\rangle = 2M/N` (M distinct edges, N nodes); exact, O(1) once built.

    For the continuum models :math:`\langle k\rangle \to \eta` in a periodic box; walls lower it
    (paper, Methods "Calculation of the excluded volume of rings").

    Parameters
    ----------
    graph : int, Graph or scipy.sparse matrix
        The number of nodes N (then ``edges`` is required), a :class:`Graph` from
        :func:`build_graph`, or a symmetric ``scipy.sparse`` adjacency matrix (then no ``edges``).
    edges : (M, 2) int array_like, optional
        The edge list when ``graph`` is N: nodes ``0..N-1``, any orientation and order; duplicate
        edges are merged with a ``UserWarning``.

    Returns
    -------
    float >= 0

    Raises
    ------
    ValueError
        For a bad graph: N not a positive integer, ``edges`` not of shape (M, 2) or not
        integers, a node outside ``0..N-1``, a self-loop, a non-square, asymmetric or
        self-looped adjacency matrix, a Graph passed together with ``edges``, or N without ``edges``.

    References
    ----------
    Kim, Wu & Han, Nat. Commun. (2025), doi:10.1038/s41467-025-66228-3, Figs. 2d and 4a (:math:`\langle k\rangle` approaches :math:`\eta` as N grows).

    Examples
    --------
    >>> mean_degree(3, [(0, 1), (1, 2), (2, 0)])
    2.0
    """
    g = _as_graph(graph, edges)
    return 2.0 * g.num_edges / g.n


def degree_distribution(graph, edges=None) -> np.ndarray:
    r"""Degree distribution :math:`P(k) = N_k / N` for :math:`k = 0 .. k_{max}`, ``float64 (k_max+1,)``.

    :math:`N_k` is the number of nodes with degree :math:`k`; the array sums to 1.  Cost O(N).
    Compare with the Poisson law of Eq. 1 by :func:`poisson_distance`.

    Parameters
    ----------
    graph : int, Graph or scipy.sparse matrix
        The number of nodes N (then ``edges`` is required), a :class:`Graph` from
        :func:`build_graph`, or a symmetric ``scipy.sparse`` adjacency matrix (then no ``edges``).
    edges : (M, 2) int array_like, optional
        The edge list when ``graph`` is N: nodes ``0..N-1``, any orientation and order; duplicate
        edges are merged with a ``UserWarning``.

    Returns
    -------
    (k_max + 1,) float array, summing to 1

    Raises
    ------
    ValueError
        For a bad graph: N not a positive integer, ``edges`` not of shape (M, 2) or not
        integers, a node outside ``0..N-1``, a self-loop, a non-square, asymmetric or
        self-looped adjacency matrix, a Graph passed together with ``edges``, or N without ``edges``.

    References
    ----------
    Kim, Wu & Han, Nat. Commun. (2025), doi:10.1038/s41467-025-66228-3, Fig. 2b, c and Eq. 1.

    Examples
    --------
    >>> degree_distribution(4, [(0, 1), (0, 2)]).tolist()
    [0.25, 0.5, 0.25]
    """
    g = _as_graph(graph, edges)
    return np.bincount(g.degrees, minlength=1) / g.n


@dataclass(frozen=True)
class PoissonComparison:
    r"""Total-variation distance between :math:`P(k)` and the Poisson law of the same mean.

    ``distance`` is :math:`D = \tfrac12 \sum_{k \ge 0} |P(k) - \pi_k|`, with
    :math:`\pi_k = e^{-\langle k\rangle}\langle k\rangle^k/k!` (paper Eq. 1); it lies in [0, 1]
    and is the largest difference in probability the two laws give to any set of degrees.
    ``expected`` is :math:`E[D]` for :math:`N` independent Poisson draws with that mean, the
    size of the distance that sampling noise alone produces at this :math:`N`; ``ratio`` is
    ``distance / expected`` (about 1 for a Poisson degree sequence; >> 1 means a real deviation).
    """

    distance: float
    expected: float
    ratio: float
    mean_degree: float
    n: int


def _binomial_mean_abs_dev(n: int, p: np.ndarray) -> np.ndarray:
    r""":math:`E|X - np|` for :math:`X \sim \mathrm{Bin}(n, p)`: :math:`2 v (1-p) \binom{n}{v} p^v (1-p)^{n-v}`,
    :math:`v = \lfloor np \rfloor + 1` (de Moivre; Diaconis & Zabell 1991, doi:10.1214/ss/1177011699)."""
    from scipy.stats import binom

    p = np.asarray(p, dtype=np.float64)
    v = np.floor(n * p) + 1
    out = 2.0 * v * (1.0 - p) * binom.pmf(v, n, p)
    return np.where((p <= 0) | (p >= 1), 0.0, out)


def poisson_distance(graph, edges=None) -> PoissonComparison:
    r"""How far the degree distribution is from Poisson (paper Eq. 1) with the same :math:`\langle k\rangle`.

    .. math:: D = \frac12 \sum_{k=0}^{\infty} \left| P(k) - e^{-\langle k\rangle}\frac{\langle k\rangle^k}{k!} \right|

    :math:`P(k)` is the measured degree distribution (:func:`degree_distribution`) and
    :math:`\langle k\rangle = 2M/N`; the sum includes the Poisson tail beyond the largest degree.
    The expectation under the null hypothesis, :math:`E[D] = \frac{1}{2N}\sum_k E|X_k - N\pi_k|`
    with :math:`X_k \sim \mathrm{Bin}(N, \pi_k)`, is exact for :math:`N` independent draws of known
    mean and scales as :math:`N^{-1/2}`.  Fitting the mean to the same data lowers the distance
    slightly: measured ``ratio`` = 0.94-0.96 on average for N iid Poisson draws with the plug-in
    mean and 0.96-0.97 for ER G(N, M) graphs (N = 1000-4000, <k> = 3-6), with a scatter of
    about +-0.25 from graph to graph - so a ratio above ~2 is a real deviation.  Cost O(N + k_max).

    Parameters
    ----------
    graph : int, Graph or scipy.sparse matrix
        The number of nodes N (then ``edges`` is required), a :class:`Graph` from
        :func:`build_graph`, or a symmetric ``scipy.sparse`` adjacency matrix (then no ``edges``).
    edges : (M, 2) int array_like, optional
        The edge list when ``graph`` is N: nodes ``0..N-1``, any orientation and order; duplicate
        edges are merged with a ``UserWarning``.

    Returns
    -------
    PoissonComparison
        ``distance`` D in [0, 1], ``expected`` E[D], ``ratio`` D/E[D] (0 when both are 0, inf when
        only E[D] is), ``mean_degree`` and ``n``.

    Raises
    ------
    ValueError
        For a bad graph: N not a positive integer, ``edges`` not of shape (M, 2) or not
        integers, a node outside ``0..N-1``, a self-loop, a non-square, asymmetric or
        self-looped adjacency matrix, a Graph passed together with ``edges``, or N without ``edges``.

    References
    ----------
    Kim, Wu & Han, Nat. Commun. (2025), doi:10.1038/s41467-025-66228-3, Eq. 1, Fig. 2b, c; P. Diaconis & S. Zabell, Stat. Sci. 6, 284 (1991), doi:10.1214/ss/1177011699 (mean absolute deviation of the binomial).

    Examples
    --------
    >>> pc = poisson_distance(4, [(0, 1), (2, 3)])  # every k = 1: far from Poisson(1)
    >>> round(pc.distance, 6), pc.mean_degree, pc.n
    (0.632121, 1.0, 4)
    """
    from scipy.stats import poisson

    g = _as_graph(graph, edges)
    pk = degree_distribution(g)
    mu = mean_degree(g)
    kmax = max(pk.size - 1, int(math.ceil(mu + 12.0 * math.sqrt(mu) + 20.0)))  # Poisson mass beyond: < 1e-20
    k = np.arange(kmax + 1)
    pi = poisson.pmf(k, mu) if mu > 0 else (k == 0).astype(np.float64)
    p_obs = np.zeros(kmax + 1)
    p_obs[:pk.size] = pk
    tail = max(0.0, float(poisson.sf(kmax, mu))) if mu > 0 else 0.0
    dist = 0.5 * (float(np.abs(p_obs - pi).sum()) + tail)
    expected = 0.5 * float(_binomial_mean_abs_dev(g.n, pi).sum()) / g.n
    ratio = dist / expected if expected > 0 else (0.0 if dist == 0 else math.inf)
    return PoissonComparison(distance=dist, expected=expected, ratio=ratio, mean_degree=mu, n=g.n)


# ----------------------------------------------------------------------------------------------
# clustering
# ----------------------------------------------------------------------------------------------

@numba.njit(cache=True)
def _triangles(indptr, indices):
    """Triangles per node by the degree-ordered forward algorithm (Schank & Wagner 2005).

    Orient every edge from lower to higher rank (degree, then index); a triangle u < v < w (in
    rank) is found once, from u, as w in out(u) and out(v).  Cost O(M^{3/2}) worst case,
    O(M <k_out>) for homogeneous degrees; memory 2M + 2N integers."""
    n = indptr.shape[0] - 1
    deg = indptr[1:] - indptr[:-1]
    optr = np.zeros(n + 1, dtype=np.int64)
    for u in range(n):
        c = 0
        for p in range(indptr[u], indptr[u + 1]):
            v = indices[p]
            if deg[v] > deg[u] or (deg[v] == deg[u] and v > u):
                c += 1
        optr[u + 1] = optr[u] + c
    out = np.empty(optr[n], dtype=indices.dtype)
    for u in range(n):
        q = optr[u]
        for p in range(indptr[u], indptr[u + 1]):
            v = indices[p]
            if deg[v] > deg[u] or (deg[v] == deg[u] and v > u):
                out[q] = v
                q += 1
    t = np.zeros(n, dtype=np.int64)
    stamp = np.full(n, -1, dtype=np.int64)
    for u in range(n):
        lo = optr[u]
        hi = optr[u + 1]
        if hi - lo < 2:
            continue
        for p in range(lo, hi):
            stamp[out[p]] = u
        for p in range(lo, hi):
            v = out[p]
            for r in range(optr[v], optr[v + 1]):
                w = out[r]
                if stamp[w] == u:
                    t[u] += 1
                    t[v] += 1
                    t[w] += 1
    return t


def triangles(graph, edges=None) -> np.ndarray:
    r"""Number of triangles :math:`t_i` through each node, ``int64 (N,)``.

    :math:`t_i = \tfrac12 \sum_{j,l} A_{ij}A_{jl}A_{li}`, with :math:`A` the adjacency matrix.
    Computed by the degree-ordered forward algorithm (each triangle found once; Schank &
    Wagner 2005, doi:10.1007/11427186_54): cost :math:`O(M^{3/2})` at worst, about
    :math:`O(M\langle k\rangle/2)` for the homogeneous degrees of CP and ER graphs.

    Parameters
    ----------
    graph : int, Graph or scipy.sparse matrix
        The number of nodes N (then ``edges`` is required), a :class:`Graph` from
        :func:`build_graph`, or a symmetric ``scipy.sparse`` adjacency matrix (then no ``edges``).
    edges : (M, 2) int array_like, optional
        The edge list when ``graph`` is N: nodes ``0..N-1``, any orientation and order; duplicate
        edges are merged with a ``UserWarning``.

    Returns
    -------
    (N,) int64 array
        A copy (the graph's cached counts are not exposed).

    Raises
    ------
    ValueError
        For a bad graph: N not a positive integer, ``edges`` not of shape (M, 2) or not
        integers, a node outside ``0..N-1``, a self-loop, a non-square, asymmetric or
        self-looped adjacency matrix, a Graph passed together with ``edges``, or N without ``edges``.

    References
    ----------
    Kim, Wu & Han, Nat. Commun. (2025), doi:10.1038/s41467-025-66228-3, Methods "Mean clustering coefficient" (:math:`t_i`); T. Schank & D. Wagner, WEA 2005, LNCS 3503, 606, doi:10.1007/11427186_54.

    Examples
    --------
    >>> triangles(4, [(0, 1), (1, 2), (0, 2), (2, 3)]).tolist()
    [1, 1, 1, 0]
    """
    return _as_graph(graph, edges).triangle_counts.copy()


def local_clustering(graph, edges=None) -> np.ndarray:
    r"""Local clustering coefficient :math:`C_i = 2 t_i / (k_i^2 - k_i)`, and :math:`C_i = 0` for :math:`k_i < 2`.

    :math:`t_i` is the number of triangles through node i and :math:`k_i` its degree.
    ``float64 (N,)``, values in [0, 1].  Cost as :func:`triangles`.

    Parameters
    ----------
    graph : int, Graph or scipy.sparse matrix
        The number of nodes N (then ``edges`` is required), a :class:`Graph` from
        :func:`build_graph`, or a symmetric ``scipy.sparse`` adjacency matrix (then no ``edges``).
    edges : (M, 2) int array_like, optional
        The edge list when ``graph`` is N: nodes ``0..N-1``, any orientation and order; duplicate
        edges are merged with a ``UserWarning``.

    Returns
    -------
    (N,) float64 array

    Raises
    ------
    ValueError
        For a bad graph: N not a positive integer, ``edges`` not of shape (M, 2) or not
        integers, a node outside ``0..N-1``, a self-loop, a non-square, asymmetric or
        self-looped adjacency matrix, a Graph passed together with ``edges``, or N without ``edges``.

    References
    ----------
    Kim, Wu & Han, Nat. Commun. (2025), doi:10.1038/s41467-025-66228-3, Methods "Mean clustering coefficient"; R. Albert & A.-L. Barabási, Rev. Mod. Phys. 74, 47 (2002), doi:10.1103/RevModPhys.74.47.

    Examples
    --------
    >>> local_clustering(4, [(0, 1), (1, 2), (0, 2), (2, 3)]).round(6).tolist()
    [1.0, 1.0, 0.333333, 0.0]
    """
    g = _as_graph(graph, edges)
    t = g.triangle_counts.astype(np.float64)
    k = g.degrees.astype(np.float64)
    c = np.zeros(g.n)
    ok = k >= 2
    c[ok] = 2.0 * t[ok] / (k[ok] * (k[ok] - 1.0))
    return c


def mean_clustering(graph, edges=None) -> float:
    r"""Mean clustering coefficient :math:`C = N^{-1}\sum_{i=1}^{N} C_i` - the paper's convention.

    :math:`C_i = 2t_i/(k_i^2-k_i)` with :math:`C_i = 0` for isolated and leaf nodes
    (:math:`k_i < 2`), averaged over **all** :math:`N` nodes (paper, Methods, Fig. 3e).  For an ER
    graph :math:`C \to (1 - e^{-\langle k\rangle}(1+\langle k\rangle))\,\langle k\rangle/(N-1)`.
    Exact; cost as :func:`triangles`.

    Parameters
    ----------
    graph : int, Graph or scipy.sparse matrix
        The number of nodes N (then ``edges`` is required), a :class:`Graph` from
        :func:`build_graph`, or a symmetric ``scipy.sparse`` adjacency matrix (then no ``edges``).
    edges : (M, 2) int array_like, optional
        The edge list when ``graph`` is N: nodes ``0..N-1``, any orientation and order; duplicate
        edges are merged with a ``UserWarning``.

    Returns
    -------
    float in [0, 1]

    Raises
    ------
    ValueError
        For a bad graph: N not a positive integer, ``edges`` not of shape (M, 2) or not
        integers, a node outside ``0..N-1``, a self-loop, a non-square, asymmetric or
        self-looped adjacency matrix, a Graph passed together with ``edges``, or N without ``edges``.

    References
    ----------
    Kim, Wu & Han, Nat. Commun. (2025), doi:10.1038/s41467-025-66228-3, Methods, Fig. 3e; R. Albert & A.-L. Barabási, Rev. Mod. Phys. 74, 47 (2002), doi:10.1103/RevModPhys.74.47.

    Examples
    --------
    >>> round(mean_clustering(4, [(0, 1), (1, 2), (0, 2), (2, 3)]), 6)  # C_i = 1, 1, 1/3, 0
    0.583333
    """
    return float(np.mean(local_clustering(graph, edges)))


def mean_clustering_k2(graph, edges=None) -> float:
    r"""Mean of :math:`C_i` over the nodes with :math:`k_i \ge 2` only (NaN if there are none).

    The convention of most of the literature (e.g. Dall & Christensen 2002,
    doi:10.1103/PhysRevE.66.016121, whose 3D random-geometric-graph value is
    :math:`C = 15/32` at high density).  :math:`C = C_{k\ge2}\, P(k \ge 2)`.

    Parameters
    ----------
    graph : int, Graph or scipy.sparse matrix
        The number of nodes N (then ``edges`` is required), a :class:`Graph` from
        :func:`build_graph`, or a symmetric ``scipy.sparse`` adjacency matrix (then no ``edges``).
    edges : (M, 2) int array_like, optional
        The edge list when ``graph`` is N: nodes ``0..N-1``, any orientation and order; duplicate
        edges are merged with a ``UserWarning``.

    Returns
    -------
    float in [0, 1], or NaN
        NaN when no node has two or more neighbours.

    Raises
    ------
    ValueError
        For a bad graph: N not a positive integer, ``edges`` not of shape (M, 2) or not
        integers, a node outside ``0..N-1``, a self-loop, a non-square, asymmetric or
        self-looped adjacency matrix, a Graph passed together with ``edges``, or N without ``edges``.

    References
    ----------
    J. Dall & M. Christensen, Phys. Rev. E 66, 016121 (2002), doi:10.1103/PhysRevE.66.016121 (15/32 for 3D random geometric graphs).

    Examples
    --------
    >>> round(mean_clustering_k2(4, [(0, 1), (1, 2), (0, 2), (2, 3)]), 6)  # node 3 has k = 1
    0.777778
    """
    g = _as_graph(graph, edges)
    ok = g.degrees >= 2
    if not ok.any():
        return math.nan
    return float(np.mean(local_clustering(g)[ok]))


# ----------------------------------------------------------------------------------------------
# eccentricity
# ----------------------------------------------------------------------------------------------

@numba.njit(cache=True)
def _bfs(indptr, indices, source, dist, queue):
    """Distances from ``source`` into ``dist`` (must be -1 on entry for reachable nodes); returns
    (eccentricity, number of nodes reached); the visited nodes are queue[:reached]."""
    dist[source] = 0
    queue[0] = source
    head = 0
    tail = 1
    ecc = 0
    while head < tail:
        u = queue[head]
        head += 1
        du = dist[u] + 1
        for p in range(indptr[u], indptr[u + 1]):
            v = indices[p]
            if dist[v] < 0:
                dist[v] = du
                queue[tail] = v
                tail += 1
                if du > ecc:
                    ecc = du
    return ecc, tail


@numba.njit(cache=True, parallel=True)
def _ecc_of_sources(indptr, indices, sources, nblocks):
    """Eccentricity of each source, BFS in parallel over ``nblocks`` blocks of sources."""
    n = indptr.shape[0] - 1
    m = sources.shape[0]
    out = np.empty(m, dtype=np.int64)
    nblocks = max(1, min(m, nblocks))
    for b in numba.prange(nblocks):
        dist = np.full(n, -1, dtype=np.int64)
        queue = np.empty(n, dtype=np.int64)
        for q in range(b, m, nblocks):
            ecc, reached = _bfs(indptr, indices, sources[q], dist, queue)
            out[q] = ecc
            for r in range(reached):
                dist[queue[r]] = -1
    return out


@numba.njit(cache=True)
def _ecc_bounding(indptr, indices):
    """Exact eccentricities of a connected graph by the bounding method (Takes & Kosters 2011).

    After a BFS from v: ecc(w) >= max(ecc(v) - d(v,w), d(v,w)) and ecc(w) <= ecc(v) + d(v,w);
    nodes whose bounds meet are done.  Sources alternate between the candidate with the largest
    upper bound and the one with the smallest lower bound.  Returns (ecc, number of BFS)."""
    n = indptr.shape[0] - 1
    lower = np.zeros(n, dtype=np.int64)
    upper = np.full(n, n, dtype=np.int64)
    ecc = np.zeros(n, dtype=np.int64)
    dist = np.full(n, -1, dtype=np.int64)
    queue = np.empty(n, dtype=np.int64)
    cand = np.arange(n)  # nodes whose bounds have not met, compacted after every BFS
    left = n
    nbfs = 0
    pick_upper = True
    # start from a node of largest degree (a central node in a geometric graph)
    v = 0
    for u in range(n):
        if indptr[u + 1] - indptr[u] > indptr[v + 1] - indptr[v]:
            v = u
    while left > 0:
        e, reached = _bfs(indptr, indices, v, dist, queue)
        nbfs += 1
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
            if lower[w] == upper[w]:   # the source itself always ends here (d = 0)
                ecc[w] = lower[w]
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
        for r in range(reached):
            dist[queue[r]] = -1
        v = best
        pick_upper = not pick_upper
    return ecc, nbfs


@dataclass(frozen=True)
class EccentricityResult:
    r"""Node-averaged eccentricity of the largest cluster, exact or estimated.

    ``mean`` is :math:`\bar e = s_1^{-1}\sum_{i \in \mathcal{C}_1} e_i`; ``stderr`` its standard
    error (0 when exact); ``method`` is ``"exact"`` (all eccentricities, bounding BFS) or
    ``"sampled"`` (BFS from ``num_sources`` nodes drawn without replacement);
    ``cluster_size`` is :math:`s_1`; ``num_bfs`` the breadth-first searches run; ``values`` the
    eccentricities found (all :math:`s_1` when exact, the sampled ones otherwise), indexed like
    ``nodes`` (original node indices); ``entropy`` the root entropy of the sampled sources when
    ``rng`` was an integer or None (fresh entropy, recorded here), else None.
    """

    mean: float
    stderr: float
    method: str
    cluster_size: int
    num_sources: int
    num_bfs: int
    values: np.ndarray
    nodes: np.ndarray
    entropy: int | None = None


def eccentricities(graph, edges=None, *, exact_max: int = 100_000, num_sources: int = 1000,
                   rng=None, time_budget: float | None = None, max_bfs: int | None = None,
                   progress: bool = False) -> EccentricityResult:
    r"""Eccentricities :math:`e_i = \max_j d(i, j)` of the nodes of the largest cluster.

    :math:`d(i,j)` is the shortest-path distance (number of edges) within the cluster
    :math:`\mathcal{C}_1`.  When :math:`s_1 \le` ``exact_max`` every :math:`e_i` is computed exactly
    with the bounding method of Takes & Kosters 2011 (doi:10.3390/a4030231): BFS sources are
    chosen so that the bounds :math:`\max(e_v - d(v,w), d(v,w)) \le e_w \le e_v + d(v,w)` close,
    typically after far fewer than :math:`s_1` searches (worst case :math:`s_1` searches,
    :math:`O(s_1 M_1)`; measured: 13-900 searches for N = 4000 CP and ER graphs, about 1.1e4
    for :math:`s_1 \approx 7\times10^4-10^5`, about a minute on a shared 2-core machine).  Beyond, ``num_sources`` nodes are drawn uniformly without replacement
    (``rng``, keyword-only) and the mean is estimated from their exact eccentricities, unbiased,
    with standard error :math:`\sigma_e\sqrt{(1 - m/s_1)/m}` (finite-population correction);
    ``method`` says which was done.

    With ``time_budget`` (seconds) or ``max_bfs`` set, ``exact_max`` is not used: the bounding runs
    on a cluster of any size until it closes or the budget is spent, then ``num_sources`` of the
    unresolved nodes are sampled (:func:`tanglenet.eccentricity.budgeted_eccentricities`;
    ``method`` ``"exact"`` or ``"bounding+sampled"``, with a certain bracket ``mean_lower``,
    ``mean_upper``).  ``progress`` shows a progress bar on stderr for the long searches.

    Parameters
    ----------
    graph : int, Graph or scipy.sparse matrix
        The number of nodes N (then ``edges`` is required), a :class:`Graph` from
        :func:`build_graph`, or a symmetric ``scipy.sparse`` adjacency matrix (then no ``edges``).
    edges : (M, 2) int array_like, optional
        The edge list when ``graph`` is N: nodes ``0..N-1``, any orientation and order; duplicate
        edges are merged with a ``UserWarning``.
    exact_max : int, optional
        Keyword-only.  Largest :math:`s_1` computed exactly (default 100 000).
    num_sources : int, optional
        Keyword-only.  Sources drawn for the sampled estimate (default 1000; at least 2 when sampling).
    rng : Generator, SeedSequence, int or None, optional
        Keyword-only.  Draws the sampled sources; an int or None (fresh entropy) is recorded in
        ``entropy`` of the result.
    time_budget : float or None, optional
        Keyword-only.  Seconds for the bounding search (>= 0), then sampling.
    max_bfs : int or None, optional
        Keyword-only.  Largest number of bounding searches (>= 0), then sampling.
    progress : bool, optional
        Keyword-only.  Progress bar on stderr (default False).

    Returns
    -------
    EccentricityResult
        ``mean``, ``stderr`` (0 when exact), ``method``, ``cluster_size`` :math:`s_1`,
        ``num_sources``, ``num_bfs``, ``values`` (indexed like ``nodes``, original indices) and
        ``entropy``.

    Raises
    ------
    ValueError
        For a bad graph: N not a positive integer, ``edges`` not of shape (M, 2) or not
        integers, a node outside ``0..N-1``, a self-loop, a non-square, asymmetric or
        self-looped adjacency matrix, a Graph passed together with ``edges``, or N without ``edges``.
    ValueError
        Also for ``num_sources`` < 2 when the mean is sampled, and for a negative
        ``time_budget`` or ``max_bfs``.

    References
    ----------
    Kim, Wu & Han, Nat. Commun. (2025), doi:10.1038/s41467-025-66228-3, Fig. 3c, d; F. W. Takes & W. A. Kosters, Algorithms 4, 100 (2011), doi:10.3390/a4030231; P. Hage & F. Harary, Soc. Networks 17, 57 (1995), doi:10.1016/0378-8733(94)00248-9.

    Examples
    --------
    >>> r = eccentricities(6, [(0, 1), (1, 2), (2, 3), (3, 4)])  # a path of 5 and a lone node
    >>> r.values.tolist(), r.mean, r.method, r.cluster_size
    ([4, 3, 2, 3, 4], 3.2, 'exact', 5)
    """
    g = _as_graph(graph, edges)
    sub, nodes = largest_cluster(g)
    s = sub.n
    if time_budget is not None or max_bfs is not None:
        from .eccentricity import budgeted_eccentricities  # the budgeted path lives in its own module

        return budgeted_eccentricities(sub, nodes, time_budget=time_budget, max_bfs=max_bfs,
                                       num_sources=num_sources, rng=rng, progress=progress)
    if s == 1:
        return EccentricityResult(0.0, 0.0, "exact", 1, 1, 0, np.zeros(1, dtype=np.int64), nodes)
    if s <= exact_max:
        ecc, nbfs = _ecc_bounding(sub.indptr, sub.indices)
        return EccentricityResult(float(ecc.mean()), 0.0, "exact", s, s, int(nbfs), ecc, nodes)
    m = int(min(num_sources, s))
    if m < 2:
        raise ValueError(f"num_sources must be >= 2 for a sampled estimate, got {num_sources}")
    entropy = None
    if rng is None or isinstance(rng, (int, np.integer)):
        entropy = resolve_entropy(None if rng is None else int(rng))
        rng = entropy
    pick = np.sort(make_rng(rng).choice(s, size=m, replace=False))
    ecc = _ecc_of_sources(sub.indptr, sub.indices, pick.astype(np.int64), 4 * numba.get_num_threads())
    mean = float(ecc.mean())
    stderr = float(ecc.std(ddof=1) * math.sqrt((1.0 - m / s) / m))
    return EccentricityResult(mean, stderr, "sampled", s, m, m, ecc, nodes[pick], entropy)


def mean_eccentricity(graph, edges=None, **options) -> float:
    r"""Node-averaged eccentricity of the largest cluster (see :func:`eccentricities` for options).

    :math:`\bar e = s_1^{-1}\sum_{i \in \mathcal{C}_1} e_i`, exact up to ``exact_max`` nodes,
    else an unbiased sampled estimate (its standard error is in :func:`eccentricities`' result).

    Parameters
    ----------
    graph : int, Graph or scipy.sparse matrix
        The number of nodes N (then ``edges`` is required), a :class:`Graph` from
        :func:`build_graph`, or a symmetric ``scipy.sparse`` adjacency matrix (then no ``edges``).
    edges : (M, 2) int array_like, optional
        The edge list when ``graph`` is N: nodes ``0..N-1``, any orientation and order; duplicate
        edges are merged with a ``UserWarning``.
    **options
        Keyword options of :func:`eccentricities` (``exact_max``, ``num_sources``, ``rng``,
        ``time_budget``, ``max_bfs``, ``progress``).

    Returns
    -------
    float

    Raises
    ------
    ValueError
        For a bad graph: N not a positive integer, ``edges`` not of shape (M, 2) or not
        integers, a node outside ``0..N-1``, a self-loop, a non-square, asymmetric or
        self-looped adjacency matrix, a Graph passed together with ``edges``, or N without ``edges``.
    TypeError
        For an option :func:`eccentricities` does not take.

    References
    ----------
    Kim, Wu & Han, Nat. Commun. (2025), doi:10.1038/s41467-025-66228-3, Fig. 3d.

    Examples
    --------
    >>> mean_eccentricity(5, [(0, 1), (1, 2), (2, 3), (3, 4)])
    3.2
    """
    return eccentricities(graph, edges, **options).mean


def node_eccentricity(graph, edges=None, *, node: int) -> int:
    r"""Eccentricity :math:`e_v = \max_j d(v, j)` of one node within its own cluster (exact, one BFS).

    The paper compares it with the vertical length :math:`L_z` of a lifted cluster whose top
    particle is ``node`` (Fig. 3c).  An isolated node has :math:`e_v = 0`.  Cost O(N + M).

    Parameters
    ----------
    graph : int, Graph or scipy.sparse matrix
        The number of nodes N (then ``edges`` is required), a :class:`Graph` from
        :func:`build_graph`, or a symmetric ``scipy.sparse`` adjacency matrix (then no ``edges``).
    edges : (M, 2) int array_like, optional
        The edge list when ``graph`` is N: nodes ``0..N-1``, any orientation and order; duplicate
        edges are merged with a ``UserWarning``.
    node : int
        Keyword-only.  The node, in ``0..N-1``.

    Returns
    -------
    int >= 0

    Raises
    ------
    ValueError
        For a bad graph: N not a positive integer, ``edges`` not of shape (M, 2) or not
        integers, a node outside ``0..N-1``, a self-loop, a non-square, asymmetric or
        self-looped adjacency matrix, a Graph passed together with ``edges``, or N without ``edges``.
    ValueError
        Also for ``node`` not an integer in ``0..N-1``.

    References
    ----------
    Kim, Wu & Han, Nat. Commun. (2025), doi:10.1038/s41467-025-66228-3, Fig. 3c and Extended Data Fig. 5.

    Examples
    --------
    >>> node_eccentricity(5, [(0, 1), (1, 2), (2, 3)], node=0), node_eccentricity(5, [(0, 1)], node=4)
    (3, 0)
    """
    g = _as_graph(graph, edges)
    if not isinstance(node, (int, np.integer)) or not 0 <= node < g.n:
        raise ValueError(f"node must be an integer in 0..{g.n - 1}, got {node!r}")
    ecc = _ecc_of_sources(g.indptr, g.indices, np.array([node], dtype=np.int64), 1)
    return int(ecc[0])


# ----------------------------------------------------------------------------------------------
# adjacency spectrum
# ----------------------------------------------------------------------------------------------

def adjacency_eigenvalues(graph, edges=None, *, part: str = "all",
                          max_cluster_size: int | None = 20_000) -> np.ndarray:
    r"""All eigenvalues :math:`\lambda` of the adjacency matrix :math:`A` (``part="all"``, N of them)
    or of the largest cluster's (``part="largest"``, :math:`s_1` of them), ascending.

    :math:`A` is block-diagonal over clusters, so its spectrum is the union of the clusters'
    spectra: isolated nodes give :math:`\lambda = 0`, clusters of equal size are diagonalised as
    one stacked dense ``eigvalsh`` call.  Exact to LAPACK precision (~1e-12); cost
    :math:`O(\sum_c s_c^3)` time and :math:`16 s_1^2` bytes.  For large clusters use
    :func:`tanglenet.spectral.kpm_spectral_density`.

    Parameters
    ----------
    graph : int, Graph or scipy.sparse matrix
        The number of nodes N (then ``edges`` is required), a :class:`Graph` from
        :func:`build_graph`, or a symmetric ``scipy.sparse`` adjacency matrix (then no ``edges``).
    edges : (M, 2) int array_like, optional
        The edge list when ``graph`` is N: nodes ``0..N-1``, any orientation and order; duplicate
        edges are merged with a ``UserWarning``.
    part : {"all", "largest"}, optional
        Keyword-only.  The whole network (default) or its largest cluster.
    max_cluster_size : int or None, optional
        Keyword-only.  Largest cluster diagonalised (default 20 000; None: no limit).

    Returns
    -------
    (N,) or (s_1,) float64 array, ascending

    Raises
    ------
    ValueError
        For a bad graph: N not a positive integer, ``edges`` not of shape (M, 2) or not
        integers, a node outside ``0..N-1``, a self-loop, a non-square, asymmetric or
        self-looped adjacency matrix, a Graph passed together with ``edges``, or N without ``edges``.
    ValueError
        Also for ``part`` not ``"all"``/``"largest"``, or a cluster larger than ``max_cluster_size``.
    tanglenet.resources.InsufficientMemoryError
        (a ``ValueError`` and ``MemoryError``), before allocating, when the largest cluster's dense
        matrix would not fit in the available memory.

    References
    ----------
    Kim, Wu & Han, Nat. Commun. (2025), doi:10.1038/s41467-025-66228-3, Fig. 3f and Extended Data Fig. 9.

    Examples
    --------
    >>> adjacency_eigenvalues(3, [(0, 1), (1, 2)]).round(6).tolist()  # a path: 0, +-sqrt 2
    [-1.414214, -0.0, 1.414214]
    >>> adjacency_eigenvalues(4, [(0, 1)], part="largest").tolist()
    [-1.0, 1.0]
    """
    if part not in ("all", "largest"):
        raise ValueError(f"part must be 'all' or 'largest', got {part!r}")
    g = _as_graph(graph, edges)
    if part == "largest":
        g, _ = largest_cluster(g)
    smax = int(g.sizes.max())
    if max_cluster_size is not None and smax > max_cluster_size:
        raise ValueError(f"a cluster of {smax} nodes is larger than max_cluster_size = {max_cluster_size}: its "
                         f"dense diagonalisation needs {16 * smax**2 / 2**30:.1f} GiB and O(s^3) time; use the "
                         "kernel polynomial method (method='kpm', CLI --spectrum-method kpm), raise "
                         "max_cluster_size or leave out the spectrum")
    from .resources import require_memory

    require_memory(16 * smax**2 + 64 * smax, f"the exact dense spectrum of a cluster of {smax} nodes",
                   "use the kernel polynomial method (method='kpm', CLI --spectrum-method kpm)")
    labels, sizes = g.labels, g.sizes
    out = [np.zeros(int(np.sum(sizes == 1)))]
    order = np.argsort(labels, kind="stable")          # nodes grouped by cluster, ascending inside
    starts = np.concatenate([[0], np.cumsum(sizes)])
    local = np.empty(g.n, dtype=np.int64)
    local[order] = np.arange(g.n) - starts[labels[order]]
    e = g.edges
    elab = labels[e[:, 0]]
    esize = sizes[elab]
    for s in np.unique(sizes[sizes > 1]):
        s = int(s)
        clus = np.flatnonzero(sizes == s)
        slot = np.full(sizes.size, -1, dtype=np.int64)
        slot[clus] = np.arange(clus.size)
        sel = esize == s
        es, el = e[sel], slot[elab[sel]]
        chunk = max(1, int(2e7 // (s * s)))
        for c0 in range(0, clus.size, chunk):
            c1 = min(clus.size, c0 + chunk)
            a = np.zeros((c1 - c0, s, s))
            m = (el >= c0) & (el < c1)
            i, j, c = local[es[m, 0]], local[es[m, 1]], el[m] - c0
            a[c, i, j] = 1.0
            a[c, j, i] = 1.0
            out.append(np.linalg.eigvalsh(a).ravel())
    return np.sort(np.concatenate(out))


@dataclass(frozen=True)
class SpectralDensity:
    r"""Histogram of eigenvalues normalised to unit area: ``density[b]`` on ``[bins[b], bins[b+1])``.

    Bins have width :math:`\Delta\lambda` and are centred on multiples of it, so the peaks at
    :math:`\lambda = 0` and :math:`-1` sit in the middle of a bin.  ``num_eigenvalues`` counts the
    eigenvalues that went in, ``num_samples`` the samples averaged.
    """

    bins: np.ndarray
    density: np.ndarray
    num_eigenvalues: int
    num_samples: int

    def as_dict(self) -> dict:
        return {"bins": self.bins.tolist(), "density": self.density.tolist(),
                "num_eigenvalues": self.num_eigenvalues, "num_samples": self.num_samples}


def _centred_bins(lmax: float, bin_width: float) -> np.ndarray:
    if not (np.isfinite(bin_width) and bin_width > 0):
        raise ValueError(f"bin_width must be > 0, got {bin_width}")
    # centres j*w for |j| <= k; k jumps only where lmax sits ~1e-6 bins below a bin edge, so that
    # round-off in eigenvalues on a bin centre (integers, +-sqrt 2, ...) never changes the grid
    kf = math.floor(lmax / bin_width + 0.5 + 1e-6) + 1
    if 2 * kf + 2 > MAX_BINS:
        raise ValueError(f"bin width {bin_width:g} gives {2 * kf + 2:.3g} histogram bins for eigenvalues up to "
                         f"{lmax:.3g}, more than {MAX_BINS}; use a larger --bin-width")
    k = int(kf)
    return bin_width * (np.arange(-k, k + 2) - 0.5)


#: The most bins an eigenvalue histogram may have (a finer one is a typo: 1e-12 would ask for terabytes).
MAX_BINS = 1_000_000


def spectral_density(eigenvalues, *, bin_width: float = 0.2, bins=None) -> SpectralDensity:
    r"""Unit-area histogram :math:`P(\lambda)` of one set of eigenvalues (Extended Data Fig. 9).

    :math:`P(\lambda_b) = n_b / (n\,\Delta\lambda)`, :math:`n_b` eigenvalues in bin b of width
    :math:`\Delta\lambda` (``bin_width``, default 0.2 as in the paper), :math:`n` in all, so
    :math:`\sum_b P\,\Delta\lambda = 1`.  ``bins`` (edges) overrides the default symmetric grid
    centred on multiples of :math:`\Delta\lambda`.  Eigenvalues outside given ``bins`` are not
    counted (the area is then below 1).

    Parameters
    ----------
    eigenvalues : array_like
        Any shape (flattened); at least one value.
    bin_width : float, optional
        Keyword-only.  :math:`\Delta\lambda` > 0 of the default grid (default 0.2).
    bins : array_like, optional
        Keyword-only.  Bin edges, ascending (then ``bin_width`` is not used).

    Returns
    -------
    SpectralDensity
        ``bins`` (edges), ``density``, ``num_eigenvalues``, ``num_samples`` (1).

    Raises
    ------
    ValueError
        For no eigenvalues, or (default grid) a ``bin_width`` that is not finite and > 0.

    References
    ----------
    Kim, Wu & Han, Nat. Commun. (2025), doi:10.1038/s41467-025-66228-3, Fig. 3f and Extended Data Fig. 9.

    Examples
    --------
    >>> sd = spectral_density([-1.0, 0.0, 0.0, 1.0], bin_width=0.5)
    >>> sd.bins.tolist()
    [-1.75, -1.25, -0.75, -0.25, 0.25, 0.75, 1.25, 1.75]
    >>> sd.density.tolist()
    [0.0, 0.5, 0.0, 1.0, 0.0, 0.5, 0.0]
    """
    return average_spectral_density([eigenvalues], bin_width=bin_width, bins=bins)


def average_spectral_density(samples, *, bin_width: float = 0.2, bins=None) -> SpectralDensity:
    r"""Sample average of unit-area eigenvalue histograms on a common grid.

    .. math:: \bar P(\lambda_b) = \frac{1}{R}\sum_{r=1}^{R} \frac{n_{b}^{(r)}}{n^{(r)}\,\Delta\lambda}

    over :math:`R` samples (each an eigenvalue array, e.g. from :func:`adjacency_eigenvalues`),
    every sample weighted equally whatever its number of eigenvalues :math:`n^{(r)}` (for the
    whole network all :math:`n^{(r)} = N`, and this equals the histogram of the pooled
    eigenvalues).  The paper averages 300 samples (Methods).  The default grid covers the
    largest :math:`|\lambda|` of all samples.

    Parameters
    ----------
    samples : iterable of array_like
        One eigenvalue array per sample (each flattened, none empty).
    bin_width : float, optional
        Keyword-only.  :math:`\Delta\lambda` > 0 of the default grid (default 0.2).
    bins : array_like, optional
        Keyword-only.  Bin edges, ascending (then ``bin_width`` is not used).

    Returns
    -------
    SpectralDensity
        ``num_eigenvalues`` sums over the samples, ``num_samples`` is R.

    Raises
    ------
    ValueError
        For no samples, a sample without eigenvalues, or (default grid) a ``bin_width`` that is
        not finite and > 0.

    References
    ----------
    Kim, Wu & Han, Nat. Commun. (2025), doi:10.1038/s41467-025-66228-3, Methods ("Monte Carlo (MC) simulation", 300 trials), Fig. 3f, Extended Data Fig. 9.

    Examples
    --------
    >>> sd = average_spectral_density([[0.0, 0.0], [0.0, 1.0]], bin_width=0.5)
    >>> sd.density.tolist(), sd.num_samples
    ([0.0, 0.0, 0.0, 1.5, 0.0, 0.5, 0.0], 2)
    """
    samples = [np.asarray(s, dtype=np.float64).ravel() for s in samples]
    if not samples:
        raise ValueError("no samples to average")
    if any(s.size == 0 for s in samples):
        raise ValueError("a sample has no eigenvalues")
    if bins is None:
        lmax = max(float(np.max(np.abs(s))) for s in samples)
        bins = _centred_bins(lmax, bin_width)
    bins = np.asarray(bins, dtype=np.float64)
    widths = np.diff(bins)
    dens = np.zeros(bins.size - 1)
    for s in samples:
        counts, _ = np.histogram(s, bins=bins)
        dens += counts / (s.size * widths)
    return SpectralDensity(bins=bins, density=dens / len(samples),
                           num_eigenvalues=int(sum(s.size for s in samples)), num_samples=len(samples))


SPECTRUM_EXACT_MAX = 4096
"""Largest cluster size for which ``method="auto"`` diagonalises exactly (the paper's N = 4000 stays exact)."""


def adjacency_spectrum(graph, edges=None, *, part: str = "all", bin_width: float = 0.2,
                       max_cluster_size: int | None = 20_000, method: str = "auto",
                       exact_max: int = SPECTRUM_EXACT_MAX, rng=None, progress: bool = False,
                       **kpm_options) -> SpectralDensity:
    r""":math:`P(\lambda)` of one graph, exact or by the kernel polynomial method.

    ``method="exact"``: :func:`adjacency_eigenvalues` then :func:`spectral_density`;
    ``"kpm"``: :func:`tanglenet.spectral.kpm_spectral_density` (small clusters and the motif peaks
    at 0 and -1 exact, the rest estimated; ``rng``, ``progress`` and ``kpm_options`` go to it);
    ``"auto"`` (default): exact when the largest cluster of the whole graph has at most
    ``exact_max`` nodes, else KPM.  The result's ``method`` attribute (a
    :class:`~tanglenet.spectral.KPMSpectralDensity`) tells an estimate from the exact histogram.

    Parameters
    ----------
    graph : int, Graph or scipy.sparse matrix
        The number of nodes N (then ``edges`` is required), a :class:`Graph` from
        :func:`build_graph`, or a symmetric ``scipy.sparse`` adjacency matrix (then no ``edges``).
    edges : (M, 2) int array_like, optional
        The edge list when ``graph`` is N: nodes ``0..N-1``, any orientation and order; duplicate
        edges are merged with a ``UserWarning``.
    part : {"all", "largest"}, optional
        Keyword-only.  The whole network (default) or its largest cluster.
    bin_width : float, optional
        Keyword-only.  :math:`\Delta\lambda` > 0 (default 0.2, as in the paper).
    max_cluster_size : int or None, optional
        Keyword-only.  Exact method only: largest cluster diagonalised (default 20 000).
    method : {"auto", "exact", "kpm"}, optional
        Keyword-only.
    exact_max : int, optional
        Keyword-only.  Threshold of ``"auto"`` (default :data:`SPECTRUM_EXACT_MAX` = 4096).
    rng : Generator, SeedSequence, int or None, optional
        Keyword-only.  Random vectors of KPM (unused when exact).
    progress : bool, optional
        Keyword-only.  KPM progress bar on stderr.
    **kpm_options
        Further keywords of :func:`tanglenet.spectral.kpm_spectral_density` (used only by KPM).

    Returns
    -------
    SpectralDensity or tanglenet.spectral.KPMSpectralDensity

    Raises
    ------
    ValueError
        For a bad graph: N not a positive integer, ``edges`` not of shape (M, 2) or not
        integers, a node outside ``0..N-1``, a self-loop, a non-square, asymmetric or
        self-looped adjacency matrix, a Graph passed together with ``edges``, or N without ``edges``.
    ValueError
        Also for an unknown ``method`` or ``part``, a bad ``bin_width``, or (exact) a cluster
        larger than ``max_cluster_size``; ``InsufficientMemoryError`` as in :func:`adjacency_eigenvalues`.

    References
    ----------
    Kim, Wu & Han, Nat. Commun. (2025), doi:10.1038/s41467-025-66228-3, Fig. 3f and Extended Data Fig. 9; A. Weiße, G. Wellein, A. Alvermann & H. Fehske, Rev. Mod. Phys. 78, 275 (2006), doi:10.1103/RevModPhys.78.275 (KPM).

    Examples
    --------
    >>> sd = adjacency_spectrum(2, [(0, 1)], bin_width=0.5)  # one link: eigenvalues -1, 1
    >>> type(sd).__name__, sd.density.tolist()
    ('SpectralDensity', [0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0])
    """
    if method not in ("auto", "exact", "kpm"):
        raise ValueError(f"method must be 'auto', 'exact' or 'kpm', got {method!r}")
    if method == "auto":
        g = _as_graph(graph, edges)
        graph, edges = g, None
        method = "exact" if int(g.sizes.max()) <= exact_max else "kpm"
    if method == "kpm":
        from .spectral import kpm_spectral_density  # imports this module: kept out of the top level

        return kpm_spectral_density(graph, edges, part=part, bin_width=bin_width, rng=rng, progress=progress,
                                    **kpm_options)
    ev = adjacency_eigenvalues(graph, edges, part=part, max_cluster_size=max_cluster_size)
    return spectral_density(ev, bin_width=bin_width)


@dataclass(frozen=True)
class SymmetricMotifs:
    r"""Node pairs with identical neighbour sets and the eigenvalues they force.

    An *open* twin class is a set of :math:`m \ge 2` mutually unlinked nodes with the same
    neighbour set :math:`N(u) = N(v) \ne \emptyset`; a *closed* twin class a set of mutually
    linked nodes with :math:`N(u)\setminus\{v\} = N(v)\setminus\{u\}`.  For twins u, v the vector
    :math:`e_u - e_v` is an eigenvector of :math:`A` with eigenvalue 0 (open) or -1 (closed), so a
    class of :math:`m` nodes gives :math:`m - 1` independent eigenvectors.  ``num_open_pairs`` /
    ``num_closed_pairs`` count twin pairs, :math:`\sum \binom{m}{2}`; ``predicted_zero`` =
    isolated nodes + :math:`\sum_{open}(m-1)` and ``predicted_minus_one`` =
    :math:`\sum_{closed}(m-1)` are lower bounds on the multiplicities of 0 and -1 (other
    structures, e.g. Extended Data Fig. 9o, add more).  ``open_classes`` / ``closed_classes``
    list the classes (node indices).
    """

    num_open_pairs: int
    num_closed_pairs: int
    num_isolated: int
    predicted_zero: int
    predicted_minus_one: int
    open_classes: list
    closed_classes: list


def _twin_classes(g: Graph, closed: bool) -> list:
    """Classes (sorted node lists, size >= 2) of nodes with equal open (or closed) neighbourhoods."""
    deg = g.degrees.astype(np.int64)
    rng = np.random.Generator(np.random.PCG64(0x5EED))  # fixed hash keys; groups are verified exactly
    keys = rng.integers(1, 2**62, size=(2, g.n), dtype=np.int64).astype(np.uint64)
    src = np.repeat(np.arange(g.n), deg)
    h = []
    for r in keys:
        hv = np.zeros(g.n, dtype=np.uint64)
        if g.indices.size:
            np.add.at(hv, src, r[g.indices])
        if closed:
            hv = hv + r
        h.append(hv)
    cand = np.flatnonzero(deg >= 1)
    order = np.lexsort((h[1][cand], h[0][cand], deg[cand]))
    cand = cand[order]
    k0, k1, k2 = deg[cand], h[0][cand], h[1][cand]
    change = np.ones(cand.size, dtype=bool)
    change[1:] = (k0[1:] != k0[:-1]) | (k1[1:] != k1[:-1]) | (k2[1:] != k2[:-1])
    starts = np.flatnonzero(change)
    ends = np.append(starts[1:], cand.size)
    classes = []
    for a, b in zip(starts[ends - starts >= 2], ends[ends - starts >= 2]):
        groups: dict = {}
        for v in cand[a:b].tolist():
            nb = g.neighbors(v).tolist()
            key = tuple(sorted(nb + [v])) if closed else tuple(nb)
            groups.setdefault(key, []).append(v)
        classes.extend(sorted(grp) for grp in groups.values() if len(grp) >= 2)
    return sorted(classes)


def symmetric_motifs(graph, edges=None) -> SymmetricMotifs:
    r"""Symmetric motifs: node pairs with the same neighbours, unlinked (:math:`\lambda=0`) or linked (:math:`\lambda=-1`).

    Twins are found by hashing neighbour sets (two random 64-bit sums per node, fixed keys) and
    verified exactly within each hash group, so the result is exact.  Cost O(N log N + M).

    Parameters
    ----------
    graph : int, Graph or scipy.sparse matrix
        The number of nodes N (then ``edges`` is required), a :class:`Graph` from
        :func:`build_graph`, or a symmetric ``scipy.sparse`` adjacency matrix (then no ``edges``).
    edges : (M, 2) int array_like, optional
        The edge list when ``graph`` is N: nodes ``0..N-1``, any orientation and order; duplicate
        edges are merged with a ``UserWarning``.

    Returns
    -------
    SymmetricMotifs
        Pair counts, ``num_isolated``, the lower bounds ``predicted_zero`` and
        ``predicted_minus_one`` on the multiplicities of 0 and -1, and the twin classes.

    Raises
    ------
    ValueError
        For a bad graph: N not a positive integer, ``edges`` not of shape (M, 2) or not
        integers, a node outside ``0..N-1``, a self-loop, a non-square, asymmetric or
        self-looped adjacency matrix, a Graph passed together with ``edges``, or N without ``edges``.

    References
    ----------
    Kim, Wu & Han, Nat. Commun. (2025), doi:10.1038/s41467-025-66228-3, Extended Data Fig. 9m-o; C. P. Dettmann, O. Georgiou & G. Knight, EPL 118, 18003 (2017), doi:10.1209/0295-5075/118/18003; A. Rai, A. Menon & S. Jalan (2018).

    Examples
    --------
    >>> m = symmetric_motifs(4, [(0, 2), (1, 2), (2, 3)])  # a star: leaves 0, 1, 3 are open twins
    >>> m.open_classes, m.num_open_pairs, m.predicted_zero
    ([[0, 1, 3]], 3, 2)
    >>> symmetric_motifs(3, [(0, 1), (1, 2), (0, 2)]).predicted_minus_one  # a triangle
    2
    """
    g = _as_graph(graph, edges)
    open_c = _twin_classes(g, closed=False)
    closed_c = _twin_classes(g, closed=True)
    iso = int(np.sum(g.degrees == 0))
    return SymmetricMotifs(
        num_open_pairs=int(sum(len(c) * (len(c) - 1) // 2 for c in open_c)),
        num_closed_pairs=int(sum(len(c) * (len(c) - 1) // 2 for c in closed_c)),
        num_isolated=iso,
        predicted_zero=iso + int(sum(len(c) - 1 for c in open_c)),
        predicted_minus_one=int(sum(len(c) - 1 for c in closed_c)),
        open_classes=open_c, closed_classes=closed_c)


# ----------------------------------------------------------------------------------------------
# power-law exponent of n_s
# ----------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class TauFit:
    r"""Fitted exponent of :math:`n_s \propto s^{-\tau}` on :math:`s_{min} \le s \le s_{max}`.

    ``tau`` maximises the likelihood, ``stderr`` is :math:`1/\sqrt{\mathcal I}` (observed Fisher
    information), ``num_clusters`` the clusters in the window, ``num_sizes`` the distinct sizes.
    """

    tau: float
    stderr: float
    s_min: int
    s_max: int
    num_clusters: int
    num_sizes: int


def pooled_cluster_sizes(sizes, *, s_min: int = 1, exclude_largest: bool = True) -> np.ndarray:
    """Cluster sizes of one sample, or of a list of samples pooled, as one int64 array (each
    sample's largest cluster left out with ``exclude_largest``: near and above the threshold it is
    the giant, not a member of n_s).

    Parameters
    ----------
    sizes : array_like or list of array_like
        Cluster sizes of one sample, or one array per sample.
    s_min : int
        The smallest size of the fit window (checked here: >= 1).
    exclude_largest : bool
        Leave each sample's largest cluster out.

    Returns
    -------
    ndarray
        The pooled sizes (each sample's sorted, concatenated).

    Raises
    ------
    ValueError
        If ``s_min < 1``.

    Examples
    --------
    >>> pooled_cluster_sizes([[3, 1, 2], [5, 1]]).tolist()
    [1, 2, 1]
    """
    if isinstance(sizes, (list, tuple)) and len(sizes) and np.ndim(sizes[0]) >= 1:
        arrays = list(sizes)          # one array per sample
    else:
        arrays = [sizes]              # one sample
    pooled = []
    for a in arrays:
        a = np.sort(np.asarray(a, dtype=np.int64))
        if exclude_largest and a.size:
            a = a[:-1]
        pooled.append(a)
    if s_min < 1:
        raise ValueError(f"s_min must be >= 1, got {s_min}")
    return np.concatenate(pooled) if pooled else np.zeros(0, dtype=np.int64)


def fit_cluster_exponent(sizes, *, s_min: int = 1, s_max: int | None = None,
                         exclude_largest: bool = True) -> TauFit:
    r"""Exponent :math:`\tau` of :math:`n_s \sim s^{-\tau}` by maximum likelihood over a size window.

    ``sizes`` are cluster sizes (e.g. ``Sample.sizes``, or :attr:`Graph.sizes`), or a list of
    such arrays, one per sample, pooled.  Each cluster with :math:`s_{min} \le s \le s_{max}`
    is a draw from the truncated discrete power law

    .. math:: p(s) = s^{-\tau} / Z(\tau), \qquad Z(\tau) = \sum_{s=s_{min}}^{s_{max}} s^{-\tau},

    since the number of clusters of size s is :math:`N n_s`.  :math:`\hat\tau` solves
    :math:`\langle \ln s\rangle_{\tau} = \overline{\ln s}` and its standard error is
    :math:`[K\,\mathrm{Var}_{\hat\tau}(\ln s)]^{-1/2}` for :math:`K` clusters (Clauset, Shalizi &
    Newman 2009, doi:10.1137/070710111).  The estimator is asymptotically unbiased; the bias that
    remains comes from corrections to scaling below ``s_min`` and from the finite-size cut-off
    near ``s_max`` - choose the window there (the paper: :math:`\tau = 2.19` of 3D percolation,
    Fig. 3g).

    Parameters
    ----------
    sizes : array_like of int, or list of such arrays
        Cluster sizes of one sample, or one array per sample (pooled).
    s_min : int, optional
        Keyword-only.  Smallest size in the window (>= 1, default 1).
    s_max : int or None, optional
        Keyword-only.  Largest size in the window; None (default): the largest size left after
        ``exclude_largest``.
    exclude_largest : bool, optional
        Keyword-only.  Drop each sample's largest cluster (the giant one above threshold; default True).

    Returns
    -------
    TauFit
        ``tau``, ``stderr``, ``s_min``, ``s_max``, ``num_clusters`` (K) and ``num_sizes``.

    Raises
    ------
    ValueError
        For ``s_min`` < 1, a window with ``s_max`` <= ``s_min``, fewer than two distinct sizes in
        the window, or a likelihood without a maximum for :math:`\tau` in [-10, 20].

    References
    ----------
    Kim, Wu & Han, Nat. Commun. (2025), doi:10.1038/s41467-025-66228-3, Fig. 3g (:math:`n_s \sim s^{-\tau}`, :math:`\tau = 2.19`); A. Clauset, C. R. Shalizi & M. E. J. Newman, SIAM Rev. 51, 661 (2009), doi:10.1137/070710111.

    Examples
    --------
    >>> fit = fit_cluster_exponent([1, 1, 1, 1, 2, 2, 3, 10], s_max=3)  # the 10 (largest) is dropped
    >>> round(fit.tau, 4), fit.num_clusters, fit.s_max
    (1.1729, 7, 3)
    """
    from scipy.optimize import brentq

    s = pooled_cluster_sizes(sizes, s_min=s_min, exclude_largest=exclude_largest)
    hi = int(s.max()) if s_max is None and s.size else (int(s_max) if s_max is not None else s_min)
    if hi <= s_min:
        raise ValueError(f"the window needs s_max > s_min, got s_min = {s_min}, s_max = {hi}")
    w = s[(s >= s_min) & (s <= hi)]
    if np.unique(w).size < 2:
        raise ValueError(f"fewer than two distinct cluster sizes in [{s_min}, {hi}] ({w.size} clusters): "
                         "cannot fit an exponent")
    grid = np.arange(s_min, hi + 1, dtype=np.float64)
    lg = np.log(grid)
    target = float(np.mean(np.log(w)))

    def moments(tau):
        x = -tau * lg
        x -= x.max()
        p = np.exp(x)
        p /= p.sum()
        m1 = float(p @ lg)
        return m1, float(p @ (lg * lg)) - m1 * m1

    lo_t, hi_t = -10.0, 20.0
    f = lambda t: moments(t)[0] - target  # noqa: E731
    if f(lo_t) < 0 or f(hi_t) > 0:
        raise ValueError("the likelihood has no maximum for tau in [-10, 20]")
    tau = brentq(f, lo_t, hi_t, xtol=1e-12)
    var = moments(tau)[1]
    return TauFit(tau=float(tau), stderr=float(1.0 / math.sqrt(w.size * var)), s_min=int(s_min), s_max=hi,
                  num_clusters=int(w.size), num_sizes=int(np.unique(w).size))


# ----------------------------------------------------------------------------------------------
# many at once
# ----------------------------------------------------------------------------------------------

OBSERVABLES = ("S1", "S2", "chi", "mean_degree", "clustering", "clustering_k2", "eccentricity_mean",
               "num_clusters", "poisson_distance", "P_k", "n_s", "spectrum")
"""The names that ``observables="all"`` computes; each is a key of the returned dict."""

EXTRA_OBSERVABLES = ("spectrum_largest", "motifs", "tau", "eccentricity_node")
"""Further names that may be asked for explicitly (not part of ``"all"``)."""


def _parse_names(observables) -> list[str]:
    if observables is None or (isinstance(observables, str) and observables.strip() == "all"):
        return list(OBSERVABLES)
    if isinstance(observables, str):
        names = [p.strip() for p in observables.split(",") if p.strip()]
    else:
        names = [str(p).strip() for p in observables]
    out = []
    for nm in names:
        if nm == "all":
            out.extend(x for x in OBSERVABLES if x not in out)
        elif nm not in OBSERVABLES + EXTRA_OBSERVABLES:
            raise ValueError(f"unknown observable {nm!r}; choose from {', '.join(OBSERVABLES + EXTRA_OBSERVABLES)} "
                             "or 'all'")
        elif nm not in out:
            out.append(nm)
    if not out:
        raise ValueError("no observables named")
    return out


def _finite_or_none(x: float):
    return None if x is None or not math.isfinite(x) else float(x)


def compute_observables(graph, edges=None, observables="all", *, details: bool = False, bin_width: float = 0.2,
                        exact_max: int = 100_000, num_sources: int = 1000, rng=None, node: int | None = None,
                        s_min: int = 1, s_max: int | None = None, max_cluster_size: int | None = 20_000,
                        spectrum_method: str = "auto", spectrum_exact_max: int = SPECTRUM_EXACT_MAX,
                        eccentricity_budget: float | None = None, eccentricity_max_bfs: int | None = None,
                        methods: bool = False, progress: bool = False) -> dict:
    r"""Compute a chosen set of observables of one graph; JSON-ready dict keyed by name.

    ``observables`` is ``"all"`` (the 12 names of :data:`OBSERVABLES`), a comma string or a list,
    which may also name :data:`EXTRA_OBSERVABLES`.  Values (all plain Python: float, int, list,
    dict, or None for an undefined value such as ``clustering_k2`` without any k >= 2 node):

    ==================  ===========================================================================
    S1, S2, chi         :func:`largest_cluster_fraction`, :func:`second_cluster_fraction`, :func:`susceptibility`
    mean_degree         :math:`2M/N` (distinct edges)
    clustering          :func:`mean_clustering` (paper: mean over all N, C_i = 0 for k < 2)
    clustering_k2       :func:`mean_clustering_k2` (mean over k >= 2 nodes)
    eccentricity_mean   :func:`mean_eccentricity` of the largest cluster; if it was *sampled*
                        (s_1 > ``exact_max``) the keys ``eccentricity_stderr``,
                        ``eccentricity_method`` (and ``eccentricity_entropy``, the seed of the
                        sampled sources) are added so an estimate is never mistaken for exact
    num_clusters        number of clusters N_c (total cluster number per node: N_c / N)
    poisson_distance    total-variation distance of P(k) from Poisson (:func:`poisson_distance`)
    P_k                 list, P_k[k] for k = 0..k_max
    n_s                 ``{"s": [...], "n_s": [...]}``, sizes present (largest cluster included)
    spectrum            ``{"bins": edges, "density": [...]}``, whole network, bin width ``bin_width``
    spectrum_largest    the same for the largest cluster
    motifs              counts of :func:`symmetric_motifs` (without the class lists)
    tau                 ``{"tau", "stderr", "s_min", "s_max", "num_clusters"}`` (:func:`fit_cluster_exponent`)
    eccentricity_node   eccentricity of ``node`` (:func:`node_eccentricity`)
    ==================  ===========================================================================

    ``details=True`` adds ``num_nodes``, ``num_edges``, ``num_duplicate_edges``,
    ``total_cluster_number``, ``poisson_distance_expected``, ``eccentricity_method``,
    ``eccentricity_stderr``, ``eccentricity_num_bfs`` and ``largest_cluster_size`` where relevant.

    Large networks.  ``spectrum_method`` (``"auto"``, ``"exact"``, ``"kpm"``; see
    :func:`adjacency_spectrum`, ``spectrum_exact_max``) chooses the spectrum's method; a KPM
    spectrum's dict adds ``method``, ``stderr``, ``peak_weights`` (counted exactly), ``num_moments``,
    ``num_vectors``, ``num_exact`` and the seed of its random vectors.  ``eccentricity_budget``
    (seconds) / ``eccentricity_max_bfs`` bound the exact eccentricity search, then sample
    (:func:`eccentricities`; adds ``eccentricity_bounds``, a certain bracket of the mean).
    ``methods=True`` (also implied by ``details``) adds ``methods``: the method each observable
    used (``"exact"``, ``"sampled"``, ``"bounding+sampled"``, ``"kpm"``, ``"maximum likelihood"``).
    ``progress`` shows progress bars on stderr for the long parts.

    Parameters
    ----------
    graph : int, Graph or scipy.sparse matrix
        The number of nodes N (then ``edges`` is required), a :class:`Graph` from
        :func:`build_graph`, or a symmetric ``scipy.sparse`` adjacency matrix (then no ``edges``).
    edges : (M, 2) int array_like, optional
        The edge list when ``graph`` is N: nodes ``0..N-1``, any orientation and order; duplicate
        edges are merged with a ``UserWarning``.
    observables : str or list of str, optional
        ``"all"`` (default; None too), a comma-separated string or a list of names; keys come
        out in the order named.
    details, methods, progress : bool, optional
        Keyword-only (default False); see above.
    bin_width : float, optional
        Keyword-only.  Spectrum bin width (default 0.2).
    exact_max, num_sources, eccentricity_budget, eccentricity_max_bfs : optional
        Keyword-only.  Passed to :func:`eccentricities` (``exact_max``, ``num_sources``,
        ``time_budget``, ``max_bfs``).
    rng : Generator, SeedSequence, int or None, optional
        Keyword-only.  Sampled eccentricity sources; the spectrum's KPM vectors use spawn key
        ``(..., 1)`` of an int or SeedSequence, so the two streams differ.
    node : int, optional
        Keyword-only.  The node of ``eccentricity_node`` (required for it).
    s_min, s_max : int, optional
        Keyword-only.  The window of ``tau`` (:func:`fit_cluster_exponent`).
    max_cluster_size, spectrum_method, spectrum_exact_max : optional
        Keyword-only.  Passed to :func:`adjacency_spectrum` (``max_cluster_size``, ``method``,
        ``exact_max``).

    Returns
    -------
    dict
        One key per name (and the extra keys above); plain Python values.

    Raises
    ------
    ValueError
        For a bad graph: N not a positive integer, ``edges`` not of shape (M, 2) or not
        integers, a node outside ``0..N-1``, a self-loop, a non-square, asymmetric or
        self-looped adjacency matrix, a Graph passed together with ``edges``, or N without ``edges``.
    ValueError
        Also for an unknown observable name, an empty list of names, ``eccentricity_node``
        without ``node``, and the errors of the functions called (e.g. a ``tau`` window without
        two distinct sizes, a cluster too large for the exact spectrum).

    References
    ----------
    Kim, Wu & Han, Nat. Commun. (2025), doi:10.1038/s41467-025-66228-3, Figs. 1-4, Methods and Extended Data Figs. 6, 9 (the observables and their conventions).

    Examples
    --------
    >>> compute_observables(4, [(0, 1), (1, 2)], "S1,chi,num_clusters")
    {'S1': 0.75, 'chi': 0.25, 'num_clusters': 2}
    >>> compute_observables(4, [(0, 1), (1, 2)], ["n_s", "P_k"])
    {'n_s': {'s': [1, 3], 'n_s': [0.25, 0.25]}, 'P_k': [0.25, 0.5, 0.25]}
    """
    names = _parse_names(observables)
    g = _as_graph(graph, edges)
    out: dict = {}
    used: dict = {}
    if details:
        out.update(num_nodes=g.n, num_edges=g.num_edges, num_duplicate_edges=g.num_duplicates)
    for nm in names:
        if nm == "S1":
            out["S1"] = largest_cluster_fraction(g)
        elif nm == "S2":
            out["S2"] = second_cluster_fraction(g)
        elif nm == "chi":
            out["chi"] = susceptibility(g)
        elif nm == "mean_degree":
            out["mean_degree"] = mean_degree(g)
        elif nm == "clustering":
            out["clustering"] = mean_clustering(g)
        elif nm == "clustering_k2":
            out["clustering_k2"] = _finite_or_none(mean_clustering_k2(g))
        elif nm == "eccentricity_mean":
            r = eccentricities(g, exact_max=exact_max, num_sources=num_sources, rng=rng,
                               time_budget=eccentricity_budget, max_bfs=eccentricity_max_bfs, progress=progress)
            out["eccentricity_mean"] = r.mean
            used[nm] = r.method
            if details or r.method != "exact":
                out.update(eccentricity_method=r.method, eccentricity_stderr=r.stderr)
            if r.method != "exact" and r.entropy is not None:
                out["eccentricity_entropy"] = r.entropy
            if r.method == "bounding+sampled":
                out["eccentricity_bounds"] = [r.mean_lower, r.mean_upper]
            if details:
                out.update(eccentricity_num_bfs=r.num_bfs, largest_cluster_size=r.cluster_size)
        elif nm == "num_clusters":
            out["num_clusters"] = num_clusters(g)
            if details:
                out["total_cluster_number"] = total_cluster_number(g)
        elif nm == "poisson_distance":
            pc = poisson_distance(g)
            out["poisson_distance"] = pc.distance
            if details:
                out["poisson_distance_expected"] = pc.expected
        elif nm == "P_k":
            out["P_k"] = degree_distribution(g).tolist()
        elif nm == "n_s":
            s, ns = cluster_size_distribution(g)
            out["n_s"] = {"s": s.tolist(), "n_s": ns.tolist()}
        elif nm in ("spectrum", "spectrum_largest"):
            spec_rng, seed_info = rng, {}
            if isinstance(rng, (int, np.integer)):   # its own stream, apart from the eccentricity sources
                from .random import seed_sequence

                spec_rng, seed_info = seed_sequence(int(rng), (1,)), {"entropy": int(rng), "spawn_key": [1]}
            elif isinstance(rng, np.random.SeedSequence):
                key = [int(k) for k in rng.spawn_key] + [1]
                spec_rng = np.random.SeedSequence(rng.entropy, spawn_key=tuple(key))
                seed_info = {"entropy": int(rng.entropy), "spawn_key": key}
            sd = adjacency_spectrum(g, part="all" if nm == "spectrum" else "largest", bin_width=bin_width,
                                    max_cluster_size=max_cluster_size, method=spectrum_method,
                                    exact_max=spectrum_exact_max, rng=spec_rng, progress=progress)
            out[nm] = {"bins": sd.bins.tolist(), "density": sd.density.tolist()}
            used[nm] = getattr(sd, "method", "exact")
            if used[nm] != "exact":
                out[nm].update(method=sd.method, stderr=sd.stderr.tolist(), peak_weights=dict(sd.peak_weights),
                               num_moments=sd.num_moments, num_vectors=sd.num_vectors, num_exact=sd.num_exact,
                               entropy=sd.entropy if sd.entropy is not None else seed_info.get("entropy"))
                if seed_info:
                    out[nm]["spawn_key"] = seed_info["spawn_key"]
        elif nm == "motifs":
            mo = symmetric_motifs(g)
            out["motifs"] = {k: getattr(mo, k) for k in ("num_open_pairs", "num_closed_pairs", "num_isolated",
                                                          "predicted_zero", "predicted_minus_one")}
        elif nm == "tau":
            tf = fit_cluster_exponent(g.sizes, s_min=s_min, s_max=s_max)
            out["tau"] = {"tau": tf.tau, "stderr": tf.stderr, "s_min": tf.s_min, "s_max": tf.s_max,
                          "num_clusters": tf.num_clusters}
        elif nm == "eccentricity_node":
            if node is None:
                raise ValueError("eccentricity_node needs a node (option node=...)")
            out["eccentricity_node"] = node_eccentricity(g, node=node)
    if methods or details:
        out["methods"] = {nm: used.get(nm, "maximum likelihood" if nm == "tau" else "exact") for nm in names}
    return out
