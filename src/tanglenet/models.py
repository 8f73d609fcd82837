r"""Continuum-percolation models and Erdős–Rényi graphs: one sampler each.

Every model is sampled at a number of objects :math:`N` and a reduced density
:math:`\eta = n v_{\rm ex}` with :math:`n = N/V`, in a cube of volume
:math:`V = N v_{\rm ex}/\eta` (non-periodic, as in the paper, or periodic).  Lengths are in
units of the object diameter :math:`D` (``diameter``, default 1).

========  ==========================================  ==============================
model     linked when                                 excluded volume
========  ==========================================  ==============================
ring      Hopf link of thin circles (Eq. 5)           :math:`\pi D^3/3` (paper, Methods)
sphere    centre distance < D                         :math:`4\pi D^3/3`
disk      thin solid disks intersect                  :math:`\pi^2 D^3/8` (Onsager 1949)
er        N<k>/2 distinct random edges                (density = <k>)
========  ==========================================  ==============================

For ER graphs the density parameter *is* the mean degree: ``round(N <k> / 2)`` distinct
edges are drawn uniformly among all :math:`N(N-1)/2` node pairs - no self-loops, no
multi-edges (so <k> is exact up to rounding; the G(N, M) ensemble).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from . import carc  # noqa: F401  (registers the carc-* family of shapes: C-arc models by name)
from .clusters import label_cell_links, label_clusters
from .geometry import Box
from .neighbors import CellLinks, cell_layout
from .observables import ClusterSummary, cluster_summary
from .parallel_random import BLOCK_SIZE, CELL_GROUP, CONFIGURATION_KEY, block_configuration, cell_configuration
from .random import make_rng, resolve_entropy
from .resources import require_memory
from .shapes import Shape, get_shape, shape_names

__all__ = ["MODELS", "STREAMS", "model_names", "excluded_volume", "box_for", "Sample", "sample", "draw_configuration",
           "sample_configuration", "links_of", "links_and_clusters", "expected_links", "configuration_memory",
           "block_stream_key", "sample_memory", "BYTES_PER_OBJECT", "BYTES_PER_LINK", "SAMPLE_BYTES_PER_OBJECT",
           "SAMPLE_BYTES_PER_LINK"]

#: The random streams of a configuration draw (``streams=``):
#:
#: ``single``
#:     one PCG64 generator for the whole configuration: all N positions, then all N orientations
#:     (the package's stream before issue 21; the default, so every seeded result stays as it was).
#: ``blocks``
#:     blocks of :data:`tanglenet.parallel_random.BLOCK_SIZE` objects, block ``b`` from
#:     ``SeedSequence(entropy, spawn_key=key + (2, b))`` (its positions, then its orientations),
#:     drawn by a thread pool: the same configuration for any number of threads, and faster.
#: ``cells``
#:     the objects drawn directly in the cell order of the link pass, by groups of
#:     :data:`tanglenet.parallel_random.CELL_GROUP` cells (:func:`tanglenet.parallel_random.cell_configuration`:
#:     key ``key + (2,)``, generator 0 the groups' counts, generator ``g + 1`` group g): the same
#:     distribution, the same configuration for any number of threads, and the fastest at large N
#:     (no scattered gather of the sorted copies); the objects are numbered in cell order.
STREAMS = ("single", "blocks", "cells")

#: Memory of a sample, per object (centres, normals, their cell-sorted copies, cell keys, labels) and
#: per link (the link buffer with its slack, the sorted edge list, the cluster pass): the estimate
#: :func:`configuration_memory` refuses before anything is allocated.
BYTES_PER_OBJECT = 200
BYTES_PER_LINK = 48
#: The same for one sample of a ring, sphere or disk model (:func:`sample_memory`): measured peaks of
#: ``benchmarks/bench_engine.py`` at eta = 2.11 were 120-130 bytes per ring, links included, at N = 10^6
#: and 10^7; these leave a margin of about 20 % (C-arc shapes carry 7 orientation columns: the general figure).
SAMPLE_BYTES_PER_OBJECT = 130
SAMPLE_BYTES_PER_LINK = 24

#: Every model name: the registered shapes (:mod:`tanglenet.shapes`) and ``er``.  Read it through
#: :func:`model_names` where shapes may be registered later (a tuple taken at import is fixed).
MODELS = shape_names() + ("er",)


def model_names() -> tuple[str, ...]:
    r"""The model names as of now: registered shapes, then ``er``.

    Unlike :data:`MODELS` (fixed at import) it includes shapes registered later.

    Parameters
    ----------
    None

    Returns
    -------
    tuple of str
        :func:`tanglenet.shapes.shape_names` (``ring``, ``sphere``, ``disk``, ...) then ``er``.

    Raises
    ------
    None

    References
    ----------
    Kim, Wu & Han, Nat. Commun. (2025), doi:10.1038/s41467-025-66228-3, Methods ("Monte Carlo (MC) simulation": ring and sphere CP models, ER networks); L. Onsager, Ann. N. Y. Acad. Sci. 51, 627 (1949), doi:10.1111/j.1749-6632.1949.tb27296.x (disks).

    Examples
    --------
    >>> names = model_names()
    >>> names[:3], names[-1]
    (('ring', 'sphere', 'disk'), 'er')
    """
    return shape_names() + ("er",)


def excluded_volume(model: str | Shape, diameter: float = 1.0) -> float:
    r"""Orientation-averaged excluded volume of two identical objects of diameter D (:mod:`tanglenet.shapes`).

    Parameters
    ----------
    model : str or Shape
        A registered shape (``ring``, ``sphere``, ``disk``, ...).
    diameter : float
        The object diameter D.

    Returns
    -------
    float
        :math:`v_{\rm ex}`: ring :math:`\pi D^3/3`, sphere :math:`4\pi D^3/3`, disk :math:`\pi^2 D^3/8`.

    Raises
    ------
    ValueError
        For a name that is not a registered shape (``er`` included).

    References
    ----------
    Kim, Wu & Han, Percolation transition in entangled granular networks, Nat. Commun. (2025), doi:10.1038/s41467-025-66228-3, Methods Eq. 7 (rings); L. Onsager, Ann. N. Y. Acad. Sci. 51, 627 (1949) (disks).

    Examples
    --------
    >>> round(excluded_volume("ring"), 6), round(excluded_volume("sphere", 0.5), 6)
    (1.047198, 0.523599)
    """
    return get_shape(model).excluded_volume(diameter)


def _check(model: str, n, density) -> None:
    if model != "er" and isinstance(model, str) and model.startswith(carc.CARC_PREFIX + "-"):
        get_shape(model)  # a C-arc model is built on first use by name (its own error if it is malformed)
    if model not in model_names():
        raise ValueError(f"unknown model {model!r}; choose one of {', '.join(model_names())}")
    if not isinstance(n, (int, np.integer)) or isinstance(n, bool) or n <= 0:
        raise ValueError(f"N must be a positive integer, got {n!r}")
    if not np.isfinite(density) or density < 0:
        raise ValueError(f"the density (eta, or <k> for er) must be finite and >= 0, got {density!r}")
    if model == "er" and density > n - 1:
        raise ValueError(f"mean degree {density} is impossible for N = {n} (at most N - 1)")


def box_for(model: str | Shape, n: int, density: float, *, periodic: bool = False, diameter: float = 1.0) -> Box:
    r"""The cube holding ``n`` objects at reduced density ``density``: L^3 = N v_ex / eta.

    The one box of the package: a sample at eta, and a sweep's fixed box at its largest density.

    Parameters
    ----------
    model : str or Shape
    n : int
        Number of objects.
    density : float
        Reduced density :math:`\eta = n v_{\rm ex}` (> 0).
    periodic : bool
        Periodic cube (minimum image) instead of walls (the paper's).
    diameter : float

    Returns
    -------
    Box
        The cube of side :math:`(N v_{\rm ex}/\eta)^{1/3}` at the origin.

    Raises
    ------
    ValueError
        For a density that is not finite and > 0, or an unknown model.

    References
    ----------
    Kim, Wu & Han, Percolation transition in entangled granular networks, Nat. Commun. (2025), doi:10.1038/s41467-025-66228-3, Methods ("Monte Carlo simulation").

    Examples
    --------
    >>> round(box_for("ring", 3000, 1.0).lengths[0], 6)
    14.645919
    """
    if not (np.isfinite(density) and density > 0):
        raise ValueError(f"a continuum model needs a finite density > 0 to set its box, got {density}")
    length = (n * excluded_volume(model, diameter) / density) ** (1.0 / 3.0)
    return Box.cube(length, periodic=periodic)


def _check_streams(streams) -> str:
    if not isinstance(streams, str) or streams not in STREAMS:
        raise ValueError(f"unknown streams {streams!r}; choose one of {', '.join(STREAMS)}")
    return streams


def block_stream_key(rng) -> tuple[int, tuple[int, ...]]:
    """The ``(entropy, spawn key)`` of the block streams of ``rng``: an integer entropy (or None: fresh
    entropy) with the key ``(CONFIGURATION_KEY,)``, or a SeedSequence's entropy with its own key plus it.

    Parameters
    ----------
    rng : int, SeedSequence or None
        A Generator is refused: its state is not an entropy that a record could reproduce.

    Returns
    -------
    entropy : int
    spawn_key : tuple of int
        Block ``b`` draws from ``SeedSequence(entropy, spawn_key=spawn_key + (b,))``.

    Raises
    ------
    ValueError
        For a Generator or anything else that is not an entropy.

    Examples
    --------
    >>> import numpy as np
    >>> block_stream_key(7), block_stream_key(np.random.SeedSequence(7, spawn_key=(3, 1)))
    ((7, (2,)), (7, (3, 1, 2)))
    """
    if isinstance(rng, np.random.SeedSequence):
        if not isinstance(rng.entropy, (int, np.integer)):
            raise ValueError("streams='blocks' needs a SeedSequence with one integer entropy")
        return int(rng.entropy), tuple(int(k) for k in rng.spawn_key) + (CONFIGURATION_KEY,)
    if rng is None or (isinstance(rng, (int, np.integer)) and not isinstance(rng, bool)):
        return resolve_entropy(rng), (CONFIGURATION_KEY,)
    raise ValueError(f"streams='blocks' needs an integer entropy or a SeedSequence (a record of the draw), "
                     f"got {type(rng).__name__}")


def _cells_draw(shape: Shape, n: int, box: Box, rng, diameter: float):
    """``streams="cells"``: positions, orientations and the cell starts of the link pass's grid."""
    entropy, key = block_stream_key(rng)
    if np.any(np.asarray(box.origin, dtype=np.float64) != 0.0):
        raise ValueError(f"streams='cells' draws in a box with its origin at 0, got origin {box.origin}")
    cells = cell_layout(box, shape.cutoff(diameter), n)
    return cell_configuration(n, box.lengths, cells, shape.sample_orientations, entropy=entropy, spawn_key=key,
                              group_cells=CELL_GROUP, unit_normals=shape.unit_normal_draw)


def draw_configuration(model: str | Shape, n: int, box: Box, *, rng, streams: str = "single",
                       block_size: int | None = None, diameter: float = 1.0) -> tuple[np.ndarray, np.ndarray | None]:
    """``n`` centres uniform in ``box``, then (oriented shapes) ``n`` normals uniform on the sphere.

    The one random draw of a configuration: samples, single-pass sweeps, spanning sweeps and the
    sweep store all call it, so a seed gives the same objects in each of them.

    Parameters
    ----------
    model : str or Shape
    n : int
    box : Box
    rng : Generator, SeedSequence or int
        Keyword-only; an integer is a root entropy (:func:`tanglenet.random.make_rng`).
    streams : {"single", "blocks", "cells"}
        :data:`STREAMS`: one generator (default), or block-spawned streams drawn in parallel
        (:func:`tanglenet.parallel_random.block_configuration`), or drawn in parallel directly in
        cell order (:func:`tanglenet.parallel_random.cell_configuration`); for both ``rng`` must
        be an integer entropy or a SeedSequence, :func:`block_stream_key`.
    block_size : int, optional
        Objects per block of ``streams="blocks"`` (part of what the draw depends on); default
        :data:`tanglenet.parallel_random.BLOCK_SIZE`, the one ``sample`` records.
    diameter : float
        The objects' diameter: ``streams="cells"`` draws in the cell grid of this link range
        (:func:`tanglenet.neighbors.cell_layout`; part of what that draw depends on).

    Returns
    -------
    positions : (n, 3) float array
    normals : (n, 3) float array or None
        Unit normals for oriented shapes (rings, disks), None for spheres.

    Examples
    --------
    >>> from tanglenet.geometry import Box
    >>> pos, nrm = draw_configuration("ring", 4, Box.cube(2.0), rng=7)
    >>> pos.shape, bool((pos < 2.0).all()), bool(abs((nrm**2).sum(axis=1) - 1).max() < 1e-12)
    ((4, 3), True, True)
    """
    shape = get_shape(model)
    if _check_streams(streams) == "cells":
        positions, normals, _ = _cells_draw(shape, int(n), box, rng, diameter)
        return positions, normals
    if streams == "blocks":
        entropy, key = block_stream_key(rng)
        return block_configuration(int(n), box.lengths, shape.sample_orientations, entropy=entropy,
                                   spawn_key=key, block_size=BLOCK_SIZE if block_size is None else block_size)
    rng = make_rng(rng)
    positions = rng.random((int(n), 3)) * np.asarray(box.lengths)
    return positions, shape.sample_orientations(int(n), rng=rng)


@dataclass(frozen=True)
class Sample:
    """One sampled configuration and its network.

    ``positions`` ``(N, 3)`` and ``normals`` ``(N, 3)`` (None where the model has none),
    ``edges`` ``(M, 2)`` with i < j, ``labels`` ``(N,)`` cluster labels, ``sizes`` cluster
    sizes, ``summary`` S1, S2, chi, <k>, number of links; ``streams`` the random streams of the
    draw (:data:`STREAMS`); ``timings`` the seconds of the draw (``rng``), the link pass
    (``links``) and the labelling (``label``).
    """

    model: str
    n: int
    density: float
    box: Box | None
    positions: np.ndarray | None
    normals: np.ndarray | None
    edges: np.ndarray
    labels: np.ndarray
    sizes: np.ndarray
    summary: ClusterSummary
    seconds: float = field(default=0.0, compare=False)
    streams: str = "single"
    timings: dict = field(default_factory=dict, compare=False, repr=False)


def sample_configuration(model: str, n: int, density: float, *, periodic: bool = False, rng,
                         diameter: float = 1.0, streams: str = "single") -> tuple[Box, np.ndarray, np.ndarray | None]:
    """The box at ``density`` and a configuration drawn in it (:func:`draw_configuration`).

    Parameters
    ----------
    model : str
    n : int
    density : float
    periodic : bool
    rng : Generator, SeedSequence or int
    diameter : float
    streams : {"single", "blocks", "cells"}
        The random streams (:func:`draw_configuration`).

    Returns
    -------
    box : Box
    positions : (n, 3) array
    normals : (n, 3) array or None

    Raises
    ------
    ValueError
        For an unknown model, N <= 0, a density that is not finite and >= 0 or unknown ``streams``.

    Examples
    --------
    >>> box, pos, nrm = sample_configuration("sphere", 10, 1.0, rng=1)
    >>> pos.shape, nrm is None
    ((10, 3), True)
    """
    _check(model, n, density)
    _check_streams(streams)
    box = box_for(model, n, density, periodic=periodic, diameter=diameter)
    positions, normals = draw_configuration(model, n, box, rng=rng, streams=streams, diameter=diameter)
    return box, positions, normals


def links_of(model: str | Shape, positions, normals, *, box: Box, diameter: float = 1.0) -> np.ndarray:
    """Edges of a continuum-model configuration (the shape's own pair test).

    Parameters
    ----------
    model : str or Shape
    positions, normals : (n, 3) arrays (normals None for spheres)
    box : Box
    diameter : float

    Returns
    -------
    edges : (m, 2) int array
        Linked pairs i < j, in cell order (sort with :func:`tanglenet.neighbors.sort_edges`).

    Examples
    --------
    >>> import numpy as np
    >>> from tanglenet.geometry import Box
    >>> pos = np.array([[1.0, 1.0, 1.0], [1.5, 1.0, 1.0], [3.0, 3.0, 3.0]])
    >>> links_of("sphere", pos, None, box=Box.cube(4.0)).tolist()
    [[0, 1]]
    """
    shape = get_shape(model)
    n = len(positions)
    density = n * shape.excluded_volume(diameter) / box.volume
    return shape.links(positions, normals, box=box, diameter=diameter, expected_links=expected_links(n, density) + 16)


def links_and_clusters(model: str | Shape, positions, normals, *, box: Box, diameter: float = 1.0,
                       seconds: dict | None = None, cell_start=None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Edges and clusters of a configuration: the cell pass, then the parallel labelling in its
    numbering (:func:`tanglenet.clusters.label_cell_links`) - shapes without a compiled kernel get
    :func:`links_of` and :func:`tanglenet.clusters.label_clusters`.

    Parameters
    ----------
    model : str or Shape
    positions, normals : (n, 3) arrays (normals None for spheres)
    box : Box
    diameter : float
    seconds : dict, optional
        Filled with the seconds of the link pass (``links``) and of the labelling (``label``).
    cell_start : array, optional
        The objects are in the cell order of the link pass (``streams="cells"``): the pass skips its
        sort (:func:`tanglenet.neighbors.find_links`).

    Returns
    -------
    edges : (m, 2) int array
        As :func:`links_of` (the same rows in the same order).
    labels : (n,) int array
        Clusters numbered by first node (as :func:`tanglenet.clusters.label_clusters`).
    sizes : (n_clusters,) int64 array

    Examples
    --------
    >>> import numpy as np
    >>> from tanglenet.geometry import Box
    >>> pos = np.array([[1.0, 1.0, 1.0], [1.5, 1.0, 1.0], [3.0, 3.0, 3.0]])
    >>> e, labels, sizes = links_and_clusters("sphere", pos, None, box=Box.cube(4.0))
    >>> e.tolist(), labels.tolist(), sizes.tolist()
    ([[0, 1]], [0, 0, 1], [2, 1])
    """
    shape = get_shape(model)
    n = len(positions)
    density = n * shape.excluded_volume(diameter) / box.volume
    t0 = time.perf_counter()
    res = shape.links(positions, normals, box=box, diameter=diameter, expected_links=expected_links(n, density) + 16,
                      cell_order=True, cell_start=cell_start)
    t1 = time.perf_counter()
    if isinstance(res, CellLinks):
        edges, labels, sizes = label_cell_links(n, res)
    else:
        edges = res
        labels, sizes = label_clusters(n, edges)
    if seconds is not None:
        seconds.update(links=t1 - t0, label=time.perf_counter() - t1)
    return edges, labels, sizes


def expected_links(n: int, density: float) -> int:
    """The expected number of links of ``n`` objects at ``density`` (<k> = eta): N eta / 2, but never more
    than the N(N-1)/2 pairs there are.

    Parameters
    ----------
    n : int
        Number of objects N.
    density : float
        Reduced density eta = n v_ex (the mean degree for large N).

    Returns
    -------
    int
        min(N eta / 2, N (N - 1) / 2), rounded down.
    """
    return int(min(float(n) * float(density) / 2.0, float(n) * (float(n) - 1.0) / 2.0))


def configuration_memory(n: int, density: float) -> float:
    """Bytes a sample of ``n`` objects at ``density`` needs (:data:`BYTES_PER_OBJECT`, :data:`BYTES_PER_LINK`).

    Parameters
    ----------
    n : int
        Number of objects N.
    density : float
        Reduced density eta (sets the expected links, :func:`expected_links`).

    Returns
    -------
    float
        N x BYTES_PER_OBJECT + expected links x BYTES_PER_LINK.
    """
    return _bytes(n, density, BYTES_PER_OBJECT, BYTES_PER_LINK)


def _bytes(n: int, density: float, per_object: float, per_link: float) -> float:
    """N x per_object + expected links x per_link."""
    return float(n) * per_object + float(expected_links(n, density)) * per_link


def sample_memory(model: str, n: int, density: float) -> float:
    """Bytes one :func:`sample` of ``model`` needs: :data:`SAMPLE_BYTES_PER_OBJECT` and
    :data:`SAMPLE_BYTES_PER_LINK` for rings, spheres and disks (measured), else :func:`configuration_memory`.

    Parameters
    ----------
    model : str
        A model name.
    n : int
        Number of objects N.
    density : float
        Reduced density eta (sets the expected links, :func:`expected_links`).

    Returns
    -------
    float
        The estimate that :func:`sample` checks against the available memory before it allocates.

    Examples
    --------
    >>> round(sample_memory("ring", 10**8, 2.11) / 2**30, 1)
    14.5
    """
    if model in ("ring", "sphere", "disk"):
        return _bytes(n, density, SAMPLE_BYTES_PER_OBJECT, SAMPLE_BYTES_PER_LINK)
    return configuration_memory(n, density)


def _er_edges(n: int, mean_degree: float, rng: np.random.Generator) -> np.ndarray:
    m = int(round(n * mean_degree / 2.0))
    total = n * (n - 1) // 2
    if m > total:
        raise ValueError(f"mean degree {mean_degree} needs {m} edges, more than the {total} node pairs")
    if m == 0:
        return np.zeros((0, 2), dtype=np.int64)
    if m > total // 4:
        codes = rng.choice(total, size=m, replace=False)
    else:
        codes = np.unique(rng.integers(0, total, size=m))
        while codes.size < m:
            extra = rng.integers(0, total, size=2 * (m - codes.size) + 16)
            codes = np.unique(np.concatenate([codes, extra]))
        codes = rng.permutation(codes)[:m]
    codes = np.sort(codes)
    # decode pair index -> (i, j), i < j, row-major over the upper triangle
    c = codes.astype(np.float64)
    i = np.floor((2 * n - 1 - np.sqrt((2 * n - 1) ** 2 - 8 * c)) / 2).astype(np.int64)
    first = i * (2 * n - i - 1) // 2
    # guard floating-point rounding at row boundaries
    i = np.where(codes < first, i - 1, i)
    first = i * (2 * n - i - 1) // 2
    nxt = (i + 1) * (2 * n - i - 2) // 2
    i = np.where(codes >= nxt, i + 1, i)
    first = i * (2 * n - i - 1) // 2
    j = codes - first + i + 1
    return np.column_stack([i, j])


def sample(model: str, n: int, density: float, *, periodic: bool = False, rng=None,
           diameter: float = 1.0, streams: str = "single") -> Sample:
    r"""Sample one network of ``model`` with ``n`` objects at ``density`` (eta; <k> for er).

    ``rng`` is a Generator, a SeedSequence or an integer entropy (keyword-only).

    Parameters
    ----------
    model : str
        ``ring``, ``sphere``, ``disk`` (or another registered shape), or ``er``.
    n : int
        Number of objects (nodes).
    density : float
        :math:`\eta = n v_{\rm ex}` (continuum models, > 0) or the mean degree <k> (``er``).
    periodic : bool
        Periodic cube; the paper's samples have walls.
    rng : Generator, SeedSequence or int
    diameter : float
    streams : {"single", "blocks", "cells"}
        The random streams of the configuration (:data:`STREAMS`).  ``single`` (default): one
        generator, the draws of every earlier seeded result.  ``blocks``: block-spawned streams
        drawn by a thread pool - the same configuration, edges and labels for any number of threads
        (numba's and the pool's); ``cells``: the same, drawn directly in the link pass's cell order
        (objects numbered by cell), the fastest at large N (docs/engine.md).  For both ``rng``
        must be an integer entropy or a SeedSequence (:func:`block_stream_key`).  Continuum models only.

    Returns
    -------
    Sample
        Configuration, edges, cluster labels and sizes, and the summary S1, S2, chi, <k>.

    Raises
    ------
    ValueError
        For an unknown model, N <= 0, a density < 0 (or 0 for a continuum model), an ER mean
        degree above N - 1, unknown ``streams``, or ``streams="blocks"`` with a Generator or
        for ``er``.

    References
    ----------
    Kim, Wu & Han, Percolation transition in entangled granular networks, Nat. Commun. (2025), doi:10.1038/s41467-025-66228-3, Eqs. 5 (Hopf link), 6, 7 and Methods; P. Erdős & A. Rényi, Publ. Math. Inst. Hung. Acad.
    Sci. 5, 17 (1960) (``er``).

    Examples
    --------
    >>> s = sample("ring", 500, 2.0, rng=1)
    >>> s.n, s.edges.shape[1], 0 < s.summary.S1 <= 1
    (500, 2, True)
    >>> sample("er", 1000, 3.0, rng=2).summary.num_links
    1500
    """
    _check(model, n, density)
    if _check_streams(streams) in ("blocks", "cells"):
        if model == "er":
            raise ValueError(f"streams={streams!r} applies to the continuum models; model 'er' draws its edges "
                             "from one generator (use streams='single')")
        block_stream_key(rng)  # refuses a Generator before any work
    require_memory(sample_memory(model, n, density), f"a sample of N = {n} at density {density:g}", "lower --n")
    t0 = time.perf_counter()
    timings = {}
    if model == "er":
        edges = _er_edges(n, density, make_rng(rng))
        box = positions = normals = None
        t1 = time.perf_counter()
        labels, sizes = label_clusters(n, edges)
        timings.update(rng=t1 - t0, links=0.0, label=time.perf_counter() - t1)
    elif density == 0:
        raise ValueError("a continuum model needs eta > 0")
    else:
        start = None
        if streams == "cells":
            box = box_for(model, n, density, periodic=periodic, diameter=diameter)
            positions, normals, start = _cells_draw(get_shape(model), int(n), box, rng, diameter)
        else:
            box, positions, normals = sample_configuration(model, n, density, periodic=periodic,
                                                           rng=rng if streams == "blocks" else make_rng(rng),
                                                           diameter=diameter, streams=streams)
        timings["rng"] = time.perf_counter() - t0
        edges, labels, sizes = links_and_clusters(model, positions, normals, box=box, diameter=diameter,
                                                  seconds=timings, cell_start=start)
    summary = cluster_summary(sizes, n, len(edges))
    return Sample(model=model, n=n, density=float(density), box=box, positions=positions, normals=normals,
                  edges=edges, labels=labels, sizes=sizes, summary=summary,
                  seconds=time.perf_counter() - t0, streams=streams, timings=timings)
