r"""The public Python API: ``import tanglenet as tn``.

A small, stable surface for notebooks, with the names and argument names of the command line
(``tanglenet sample --model ring --n 4000 --eta 2.11 --seed 1`` is
``tn.sample("ring", n=4000, eta=2.11, seed=1)``).  Each function is a thin layer over the library
function that the command calls; nothing here computes physics of its own.

==========================  ===============================================  =========================
call                        returns                                          command
==========================  ===============================================  =========================
:func:`sample`              a :class:`Network` of a model at (N, eta)        ``tanglenet sample``
:func:`links`               a :class:`Network` of your rings (Hopf links)    ``tanglenet links``
:func:`analyze`             observables of an edge list (dict)               ``tanglenet analyze``
:func:`read`                a :class:`Network` written by :meth:`Network.write`
:func:`sweep`               per-trial table of a grid sweep (resumable)      ``tanglenet sweep``
:func:`summarize`           means and s.e.m. per grid point                  ``tanglenet summarize``
:func:`threshold`           threshold estimates of a result folder (dict)    ``tanglenet threshold``
``tn.dem.run``              a DEM run (:func:`tanglenet.dem.api.run`)        ``tanglenet dem run``
``tn.dem.lift``             the lifted clusters (:func:`tanglenet.dem.api.lift`)  ``tanglenet dem lift``
``tn.experiment.summarize`` S1, chi of weighed clusters                      ``tanglenet experiment summarize``
==========================  ===============================================  =========================

Randomness: every function that draws takes ``seed=`` (a root ``SeedSequence`` entropy; None draws
fresh entropy, which is returned in the result's provenance so the run can be repeated).

Everything not listed here (and in :data:`__all__` of :mod:`tanglenet`) is internal and may change.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Sequence

import numpy as np
import pandas as pd

from ._version import __version__
from .clusters import label_clusters
from .ensembles import (NZ_KIND, SweepSpec, dask_client, load_nz, load_trials, parse_range, run_sweep,
                        summarize as summarize_trials, summarize_nz)
from .geometry import (ARC_CRITERIA, PAPER_THICKNESS_RATIO, Box, gap_cosines, gap_half_angle,
                       validate_configuration)
from .io import (atomic_write_text, read_configuration, read_edges, read_manifest, read_table, write_manifest,
                 write_table)
from .models import sample as sample_model
from .neighbors import arc_orientations, find_arc_links, find_links, sort_edges
from .observables import ClusterSummary, _parse_names, build_graph, cluster_summary, compute_observables
from .parallel_random import BLOCK_SIZE, CELL_GROUP
from .random import resolve_entropy, seed_sequence
from .resources import require_memory
from .view import rings_figure
from .thresholds import threshold_report

__all__ = ["Network", "Clusters", "sample", "links", "analyze", "read", "sweep", "summarize", "threshold"]

NETWORK_KIND = "tanglenet.network"
#: the spawn key of the observables' own random stream of a sampled network (as ``tanglenet sample``)
OBSERVABLES_SPAWN_KEY = (2,)
#: more bootstrap resamplings than this do not change a quoted error (its own error is 1/sqrt(2 B))
MAX_BOOTSTRAP = 100_000
#: memory per node of a graph and its observables (CSR, labels, BFS arrays), for the up-front check of :func:`analyze`
BYTES_PER_NODE = 200


def _observable_options(spectrum_method: str, ecc_budget: float | None, ecc_sources: int) -> dict:
    """The command line's estimator options -> :func:`tanglenet.observables.compute_observables` keywords."""
    if spectrum_method not in ("auto", "exact", "kpm"):
        raise ValueError(f"spectrum_method must be auto, exact or kpm, got {spectrum_method!r}")
    if isinstance(ecc_sources, bool) or int(ecc_sources) != ecc_sources or ecc_sources < 1:
        raise ValueError(f"ecc_sources must be a positive integer, got {ecc_sources!r}")
    return {"spectrum_method": spectrum_method, "num_sources": int(ecc_sources),
            "max_cluster_size": None if spectrum_method == "exact" else 20_000,
            "eccentricity_budget": None if ecc_budget is None or ecc_budget < 0 else float(ecc_budget)}


@dataclass(frozen=True)
class Clusters:
    """Clusters of a network, numbered by size: cluster 0 is the largest.

    ``labels`` ``(N,)``: the cluster of each node (ties in size keep the order of their first
    node); ``sizes``: nodes per cluster, largest first (``sizes[labels]`` is each node's cluster
    size); ``summary``: S1, S2, chi, <k> and counts (:class:`tanglenet.observables.ClusterSummary`).
    """

    labels: np.ndarray = field(repr=False)
    sizes: np.ndarray = field(repr=False)
    summary: ClusterSummary


@dataclass(frozen=True, eq=False)
class Network:
    """A configuration (optional) and its network: N nodes, undirected edges, the box, provenance.

    Made by :func:`sample`, :func:`links`, :func:`read` or ``Network.from_edges``; do not build
    one by hand.  ``edges`` ``(M, 2)`` int64, distinct, ``i < j``, sorted; ``positions`` and
    ``normals`` ``(N, 3)`` (None for an ER graph; ``normals`` None for spheres); ``radii``
    ``(N,)`` ring radii R = D/2 (None: all ``provenance["radius"]``); ``box``: the
    :class:`tanglenet.geometry.Box` (None for an ER graph); ``provenance``: how it was made
    (model, eta, seed, version, ...), JSON-ready.

    Examples
    --------
    >>> import tanglenet as tn
    >>> net = tn.sample("ring", n=300, eta=2.0, seed=1)
    >>> net.n, net.edges.shape[1], net.provenance["seed"]
    (300, 2, 1)
    >>> c = net.clusters()
    >>> int(c.sizes[0]) == int((c.labels == 0).sum()) == round(c.summary.S1 * net.n)
    True
    """

    n: int
    edges: np.ndarray = field(repr=False)
    positions: np.ndarray | None = field(default=None, repr=False)
    normals: np.ndarray | None = field(default=None, repr=False)
    radii: np.ndarray | None = field(default=None, repr=False)
    box: Box | None = None
    provenance: dict = field(default_factory=dict)

    # ------------------------------------------------------------------ construction
    @classmethod
    def from_edges(cls, n: int, edges, *, duplicates: str = "merge", **attributes) -> "Network":
        """A network of ``n`` nodes from an edge list (validated, de-duplicated, sorted).

        ``duplicates`` as in :func:`tanglenet.observables.build_graph` (``merge``: repeated or
        reversed pairs are counted in ``provenance["num_duplicate_edges"]`` and dropped; ``error``).
        ``attributes``: ``positions``, ``normals``, ``radii``, ``box``, ``provenance``.

        Examples
        --------
        >>> net = Network.from_edges(4, [[0, 1], [1, 0], [2, 3]])
        >>> net.edges.tolist(), net.provenance["num_duplicate_edges"]
        ([[0, 1], [2, 3]], 1)
        """
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)  # the count is kept in the provenance instead
            g = build_graph(n, np.asarray(edges, dtype=np.int64).reshape(-1, 2), duplicates=duplicates)
        prov = {"num_duplicate_edges": g.num_duplicates, **attributes.pop("provenance", {})}
        return cls(n=g.n, edges=np.ascontiguousarray(g.edges, dtype=np.int64), provenance=prov, **attributes)

    def __repr__(self) -> str:
        p = self.provenance
        what = ", ".join(f"{k}={p[k]!r}" for k in ("model", "eta", "periodic", "seed", "source") if k in p)
        return f"Network(n={self.n}, num_links={len(self.edges)}" + (f", {what})" if what else ")")

    @property
    def num_links(self) -> int:
        """Number of distinct edges M."""
        return int(len(self.edges))

    def ring_radii(self) -> np.ndarray | None:
        """``(N,)`` radius of every object (R = D/2), or None for a graph without geometry."""
        if self.positions is None:
            return None
        if self.radii is not None:
            return self.radii
        return np.full(self.n, float(self.provenance.get("radius", 0.5)))

    # ------------------------------------------------------------------ observables
    def clusters(self) -> Clusters:
        """Connected clusters, numbered by size (:func:`tanglenet.clusters.label_clusters`).

        Examples
        --------
        >>> net = Network.from_edges(5, [[0, 1], [3, 4], [1, 2]])
        >>> c = net.clusters()
        >>> c.labels.tolist(), c.sizes.tolist(), c.summary.S1
        ([0, 0, 0, 1, 1], [3, 2], 0.6)
        """
        labels, sizes = label_clusters(self.n, self.edges)
        order = np.argsort(-sizes, kind="stable")
        rank = np.empty_like(order)
        rank[order] = np.arange(order.size)
        return Clusters(labels=rank[labels], sizes=sizes[order], summary=cluster_summary(sizes, self.n, self.num_links))

    def observables(self, observables="all", *, seed: int | None = None, spectrum_method: str = "auto",
                    ecc_budget: float | None = 60.0, ecc_sources: int = 1000, bin_width: float = 0.2,
                    node: int | None = None, s_min: int = 1, s_max: int | None = None, details: bool = False,
                    progress: bool = False) -> dict:
        """Network observables (S1, S2, chi, <k>, P(k), n_s, clustering, eccentricity, spectrum), JSON-ready.

        The keys and options of ``tanglenet analyze`` (and ``tanglenet sample --observables``):
        :func:`tanglenet.observables.compute_observables` computes them.  ``observables``: ``"all"``,
        a comma string or a list of names.  The estimators' random draws (sampled eccentricity
        sources, KPM vectors) come from ``seed``; without one, a sampled network uses its own
        entropy with spawn key (2,), exactly as ``tanglenet sample --observables`` does (recorded as
        ``observables_seed``), any other network fresh entropy (recorded as ``seed``).

        Examples
        --------
        >>> net = Network.from_edges(4, [[0, 1], [1, 2], [2, 0]])
        >>> obs = net.observables(["S1", "mean_degree", "clustering"], seed=0)
        >>> obs["S1"], obs["mean_degree"], obs["clustering"]
        (0.75, 1.5, 0.75)
        """
        opts = _observable_options(spectrum_method, ecc_budget, ecc_sources)
        names = _parse_names(observables)
        out: dict = {}
        if seed is None and self.provenance.get("source") == "sample":
            entropy = int(self.provenance["seed"])
            rng = seed_sequence(entropy, OBSERVABLES_SPAWN_KEY)
            out["observables_seed"] = {"entropy": entropy, "spawn_key": list(OBSERVABLES_SPAWN_KEY)}
        else:
            rng = out["seed"] = resolve_entropy(seed)
        out.update(compute_observables(build_graph(self.n, self.edges), observables=names, details=details,
                                       bin_width=bin_width, node=node, s_min=s_min, s_max=s_max, rng=rng,
                                       methods=True, progress=progress, **opts))
        if "num_duplicate_edges" in out:  # details: the count of the edge list this network was made from
            out["num_duplicate_edges"] = int(self.provenance.get("num_duplicate_edges", 0))
        return out

    # ------------------------------------------------------------------ conversions
    def to_pandas(self) -> tuple[pd.DataFrame, pd.DataFrame]:
        """Two tables: nodes (x, y, z, nx, ny, nz, r where present; degree; cluster, 0 = largest) and edges (i, j).

        Examples
        --------
        >>> nodes, edges = Network.from_edges(3, [[0, 1]]).to_pandas()
        >>> nodes.to_dict("list"), edges.to_dict("list")
        ({'degree': [1, 1, 0], 'cluster': [0, 0, 1]}, {'i': [0], 'j': [1]})
        """
        cols: dict = {}
        if self.positions is not None:
            cols.update(x=self.positions[:, 0], y=self.positions[:, 1], z=self.positions[:, 2])
            if self.normals is not None:
                cols.update(nx=self.normals[:, 0], ny=self.normals[:, 1], nz=self.normals[:, 2])
            cols["r"] = self.ring_radii()
        cols["degree"] = np.bincount(self.edges.ravel(), minlength=self.n).astype(np.int64)
        cols["cluster"] = self.clusters().labels
        nodes = pd.DataFrame(cols)
        nodes.index.name = "node"
        return nodes, pd.DataFrame({"i": self.edges[:, 0], "j": self.edges[:, 1]})

    def to_networkx(self):
        """A ``networkx.Graph``: nodes 0..N-1 with attributes (``pos``, ``normal``, ``radius``, ``cluster``), the provenance in ``G.graph``.

        Needs networkx (the ``plot`` or ``test`` extra).

        Examples
        --------
        >>> import networkx as nx
        >>> G = Network.from_edges(4, [[0, 1], [1, 2], [2, 0]]).to_networkx()
        >>> G.number_of_nodes(), G.number_of_edges(), nx.number_connected_components(G)
        (4, 3, 2)
        """
        try:
            import networkx as nx
        except ImportError as exc:  # pragma: no cover - the test extra has it
            raise ImportError("to_networkx needs networkx: pip install 'tanglenet[plot]'") from exc
        nodes, _ = self.to_pandas()
        g = nx.Graph(**{k: v for k, v in self.provenance.items()})
        attrs = {}
        for v, row in enumerate(nodes.itertuples(index=False)):
            a = {"cluster": int(row.cluster)}
            if self.positions is not None:
                a["pos"] = (float(row.x), float(row.y), float(row.z))
                a["radius"] = float(row.r)
                if self.normals is not None:
                    a["normal"] = (float(row.nx), float(row.ny), float(row.nz))
            attrs[v] = a
        g.add_nodes_from(attrs.items())
        g.add_edges_from(map(tuple, self.edges.tolist()))
        return g

    def to_igraph(self):
        """An ``igraph.Graph`` with vertex attributes ``cluster`` (and ``x``, ``y``, ``z``, ``nx``, ``ny``, ``nz``, ``r``).

        Needs python-igraph (the ``test`` extra).

        Examples
        --------
        >>> g = Network.from_edges(4, [[0, 1], [1, 2], [2, 0]]).to_igraph()
        >>> g.vcount(), g.ecount(), len(g.connected_components())
        (4, 3, 2)
        """
        try:
            import igraph as ig
        except ImportError as exc:  # pragma: no cover - the test extra has it
            raise ImportError("to_igraph needs python-igraph: pip install igraph") from exc
        nodes, _ = self.to_pandas()
        g = ig.Graph(n=self.n, edges=self.edges.tolist(), directed=False)
        for col in nodes.columns:
            if col != "degree":
                g.vs[col] = nodes[col].tolist()
        return g

    # ------------------------------------------------------------------ files
    def write(self, folder, *, format: str = "csv") -> Path:
        """Write ``configuration.<fmt>`` (x, y, z, nx, ny, nz, r: the table ``tanglenet links`` reads),
        ``edges.<fmt>`` (i, j: the table ``tanglenet analyze`` reads) and ``manifest.json``; :func:`read` reads it back.

        Examples
        --------
        >>> import tempfile, tanglenet as tn
        >>> net = tn.sample("sphere", n=50, eta=1.0, seed=3)
        >>> with tempfile.TemporaryDirectory() as d:
        ...     back = tn.read(net.write(d))
        >>> bool((back.edges == net.edges).all()), back.provenance["model"], back.box == net.box
        (True, 'sphere', True)
        """
        if format not in ("csv", "parquet"):
            raise ValueError(f"format must be csv or parquet, got {format!r}")
        folder = Path(folder)
        folder.mkdir(parents=True, exist_ok=True)
        files = [write_table(folder / f"edges.{format}", pd.DataFrame({"i": self.edges[:, 0], "j": self.edges[:, 1]})).name]
        if self.positions is not None:
            nodes, _ = self.to_pandas()
            files.append(write_table(folder / f"configuration.{format}",
                                     nodes.drop(columns=["degree", "cluster"])).name)
        box = None if self.box is None else {"lengths": list(self.box.lengths), "origin": list(self.box.origin),
                                              "periodic": bool(self.box.periodic)}
        write_manifest(folder, {"n": self.n, "num_links": self.num_links, "box": box, "format": format,
                                "provenance": self.provenance},
                       entropy=self.provenance.get("seed"), kind=NETWORK_KIND, files=files)
        return folder

    def write_xyz(self, path) -> Path:
        """An extended-XYZ file for OVITO (and ASE): one frame, one row per ring.

        Columns ``species`` (``X``, a placeholder ASE also reads), ``pos`` (centre), ``normal`` (unit normal; not for
        spheres), ``radius`` (R = D/2) and ``cluster`` (0 = largest); the box as ``Lattice`` and
        ``Origin``, ``pbc`` from its boundary, the model as ``model``.  In OVITO, show ``normal`` as vectors or colour by
        ``cluster``.

        Examples
        --------
        >>> import tempfile, pathlib, tanglenet as tn
        >>> with tempfile.TemporaryDirectory() as d:
        ...     text = tn.sample("ring", n=3, eta=1.0, seed=2).write_xyz(pathlib.Path(d) / "a.xyz").read_text()
        >>> lines = text.splitlines()
        >>> lines[0], len(lines), lines[1].split()[-1], lines[2].split()[0]
        ('3', 5, 'model=ring', 'X')
        """
        if self.positions is None:
            raise ValueError("this network has no positions (an ER graph?): nothing to write as XYZ")
        if self.box is None:
            raise ValueError("an XYZ export needs the box of the configuration")
        model = str(self.provenance.get("model", "ring"))
        if any(c.isspace() or c == '"' for c in model):
            raise ValueError(f"the model name {model!r} cannot be written into an XYZ comment line")
        lx, ly, lz = self.box.lengths
        props = "species:S:1:pos:R:3" + (":normal:R:3" if self.normals is not None else "") + ":radius:R:1:cluster:I:1"
        flag = "T" if self.box.periodic else "F"
        header = (f'Lattice="{lx!r} 0.0 0.0 0.0 {ly!r} 0.0 0.0 0.0 {lz!r}" '
                  f'Origin="{" ".join(repr(float(o)) for o in self.box.origin)}" Properties={props} '
                  f'pbc="{flag} {flag} {flag}" model={model}')
        labels = self.clusters().labels
        cols = [self.positions] + ([self.normals] if self.normals is not None else []) + [self.ring_radii()[:, None]]
        values = np.hstack(cols)
        rows = ["X " + " ".join(f"{v:.10g}" for v in row) + f" {int(c)}" for row, c in zip(values, labels)]
        return atomic_write_text(path, f"{self.n}\n{header}\n" + "\n".join(rows) + "\n")

    def view(self, *, num_coloured: int = 10, segments: int = 24, title: str | None = None):
        """An interactive 3D figure (plotly) of the rings, the largest clusters in colour (:func:`tanglenet.view.rings_figure`).

        Examples
        --------
        >>> import tanglenet as tn
        >>> fig = tn.sample("ring", n=40, eta=2.0, seed=1).view()
        >>> fig.data[0].name.startswith("cluster 0"), fig.data[-1].name
        (True, 'box')
        """
        if self.positions is None or self.normals is None:
            raise ValueError("the 3D view draws rings or disks: this network has no normals "
                             f"(model {self.provenance.get('model')!r})")
        return rings_figure(self.positions, self.normals, self.ring_radii(), self.clusters().labels, box=self.box,
                            num_coloured=num_coloured, segments=segments, title=title)


# ---------------------------------------------------------------------------------------
# functions
# ---------------------------------------------------------------------------------------

def sample(model: str = "ring", *, n: int, eta: float, periodic: bool = False, seed: int | None = None,
           diameter: float = 1.0, streams: str = "single") -> Network:
    r"""Sample one network of a continuum-percolation model (or an ER graph): ``tanglenet sample``.

    Parameters
    ----------
    model : str
        ``ring`` (thin rings, Hopf links, Eq. 5), ``sphere``, ``disk`` or ``er`` (Erdős–Rényi).
    n : int
        Number of objects N.
    eta : float
        Reduced density :math:`\eta = n v_{\rm ex}` with n = N/V (for ``er`` the mean degree <k>).
    periodic : bool
        Periodic cube (minimum image) instead of the paper's non-periodic cube.
    seed : int, optional
        Root ``SeedSequence`` entropy; fresh (and recorded in ``provenance["seed"]``) if omitted.
    diameter : float
        Object diameter D (the unit of length).
    streams : {"single", "blocks", "cells"}
        The random streams of the configuration (:data:`tanglenet.models.STREAMS`): ``single``
        (default; one generator, the draws of every earlier seeded result), ``blocks``
        (block-spawned streams drawn in parallel: the same network for any number of threads, and
        faster at large N) or ``cells`` (the same, drawn directly in cell order: the fastest at large
        N; nodes numbered by cell).  Recorded in ``provenance["streams"]`` (and the block size or the
        cells per group in ``provenance["block_size"]`` / ``["group_cells"]``), so in the manifest of
        ``Network.write``.

    Returns
    -------
    Network
        With ``provenance``: model, n, eta, periodic, seed, streams, diameter, radius, seconds, version.

    Examples
    --------
    >>> import tanglenet as tn
    >>> net = tn.sample("ring", n=2000, eta=2.11, seed=1)
    >>> net
    Network(n=2000, num_links=1917, model='ring', eta=2.11, periodic=False, seed=1, source='sample')
    >>> net.observables(["S1"])["S1"]
    0.069
    """
    entropy = resolve_entropy(seed)
    s = sample_model(model, n, eta, periodic=periodic, rng=entropy, diameter=diameter, streams=streams)
    prov = {"source": "sample", "model": model, "n": int(n), "eta": float(eta), "periodic": bool(periodic),
            "seed": entropy, "streams": s.streams, "diameter": float(diameter), "radius": float(diameter) / 2.0,
            "seconds": float(s.seconds), "tanglenet_version": __version__}
    if s.streams == "blocks":
        prov["block_size"] = BLOCK_SIZE
    elif s.streams == "cells":
        prov["group_cells"] = CELL_GROUP
    return Network(n=int(n), edges=sort_edges(s.edges).astype(np.int64), positions=s.positions, normals=s.normals,
                   box=s.box, provenance=prov)


def links(config, normals=None, *, radius: float | None = None, radii=None, box: float | Box | None = None,
          periodic: bool = False, criterion: str = "hopf", theta=None, openings=None,
          thickness: float = PAPER_THICKNESS_RATIO) -> Network:
    """Hopf links (or arc-aware links) between real ring-like particles (e.g. fitted C-particle circles):
    ``tanglenet links``.

    Parameters
    ----------
    config : path or (n, 3) array
        A configuration table (CSV or Parquet; columns x, y, z, nx, ny, nz and optional r; for
        the arc criteria also ux, uy, uz and optional theta), or the ring centres (then
        ``normals`` too).
    normals : (n, 3) array, optional
        Ring normals (normalised here); with a table, its columns.
    radius : float, optional
        Common ring radius R = D/2 (overrides ``radii`` and column r); default: ``radii``/column r, else 0.5.
    radii : float or (n,) array, optional
        Radius of each ring.
    box : float or Box, optional
        Cube edge L of the box [0, L)^3, or a Box; default: the bounding region of the centres (walls).
    periodic : bool
        Periodic box (needs ``box``).
    criterion : str
        ``hopf`` (full circles, Eq. 5), ``a`` (Hopf and each circle pierces the other's disk on its
        material) or ``b`` (``a``, with the gap narrowed by the thickness): open C-particles, which
        need their opening directions (``openings`` or columns ux, uy, uz; projected onto each ring
        plane and renormalised), their opening angle ``theta`` and a common radius.
    theta : float or (n,) array, optional
        Opening angle(s) in degrees, [0, 180) (criteria a, b); overrides a theta column.
    openings : (n, 3) array, optional
        Opening directions (criteria a, b) with array input; with a table, its columns.
    thickness : float
        d/D, thickness over centreline diameter (criterion b); default 1/8.8, the paper's DEM particles.

    Returns
    -------
    Network
        The rings and their links (``provenance["source"] == "links"``).

    Raises
    ------
    ValueError
        For a bad configuration (naming the row), two identical rows, a periodic box without
        ``box`` or with centres outside it, a radius <= 0, an unknown criterion, or arc criteria
        without openings, theta or a common radius.

    Examples
    --------
    Two rings threaded through each other, and one far away:

    >>> import tanglenet as tn
    >>> net = tn.links([[0, 0, 0], [0.5, 0, 0], [5, 5, 5]], [[0, 0, 1], [0, 1, 0], [0, 0, 1]])
    >>> net.edges.tolist(), net.clusters().sizes.tolist()
    ([[0, 1]], [2, 1])

    The same pair as open C-particles of opening 72 degrees whose gaps face away from each other:

    >>> tn.links([[0, 0, 0], [0.5, 0, 0]], [[0, 0, 1], [0, 1, 0]], criterion="a", theta=72,
    ...          openings=[[-1, 0, 0], [1, 0, 0]]).edges.tolist()
    [[0, 1]]
    """
    if criterion not in ARC_CRITERIA:
        raise ValueError(f"criterion must be one of {', '.join(ARC_CRITERIA)}, got {criterion!r}")
    source = table = None
    if isinstance(config, (str, Path)):
        if normals is not None:
            raise ValueError("give normals either in the table or as an argument, not both")
        source = name = str(config)
        pos, nrm, rad = read_configuration(config)
        if criterion != "hopf":
            table = read_table(config)
    else:
        if normals is None:
            raise ValueError("links of rings need their normals (an (n, 3) array)")
        name = "the configuration"
        pos, nrm, rad = config, normals, radii
    if criterion != "hopf":
        return _arc_links(pos, nrm, rad, table, name, source, radius=radius, box=box, periodic=periodic,
                          criterion=criterion, theta=theta, openings=openings, thickness=thickness)
    _refuse_duplicate_rows(pos, nrm, rad, name)
    if radius is not None:
        if not (np.isfinite(radius) and radius > 0):
            raise ValueError(f"radius must be > 0, got {radius}")
        rad = None
    pos, nrm, rad = validate_configuration(pos, nrm, rad)
    geom = _links_box(pos, box, periodic)
    if geom.periodic:
        lo, hi = np.asarray(geom.origin), np.asarray(geom.origin) + np.asarray(geom.lengths)
        out = (pos < lo).any(axis=1) | (pos >= hi).any(axis=1)
        if out.any():
            i = int(np.argmax(out))
            where = (f"[0, {geom.lengths[0]:g})^3" if not lo.any() and len(set(geom.lengths)) == 1
                     else f"from {lo.tolist()} to {hi.tolist()}")
            raise ValueError(f"{name}: row {i} at {pos[i].tolist()} lies outside the periodic box {where}; "
                             "wrap the positions into the box (or give the right box)")
    if rad is not None and np.ptp(rad) > 0:
        edges = find_links(pos, nrm, box=geom, kind="ring_radii", radii=rad)
        common = None
    else:
        common = radius if radius is not None else (float(rad[0]) if rad is not None else 0.5)
        edges = find_links(pos, nrm, box=geom, kind="ring", radius=common)
        rad = None
    prov = {"source": "links", "model": "ring", "n": int(len(pos)), "periodic": bool(geom.periodic),
            "config": source, "tanglenet_version": __version__}
    if common is not None:
        prov["radius"] = float(common)
    return Network(n=int(len(pos)), edges=sort_edges(edges).astype(np.int64), positions=pos, normals=nrm, radii=rad,
                   box=geom, provenance=prov)


def _refuse_duplicate_rows(pos, nrm, rad, name) -> None:
    """Two identical rows are one ring counted twice: refused, naming the first pair (input with a
    malformed shape is left to :func:`tanglenet.geometry.validate_configuration` to name)."""
    try:
        cols = [np.asarray(pos, dtype=np.float64), np.asarray(nrm, dtype=np.float64)]
        if rad is not None and np.ndim(rad) == 1:
            cols.append(np.asarray(rad, dtype=np.float64))
        values = np.column_stack(cols)
    except (TypeError, ValueError):
        return
    dup = pd.DataFrame(values).duplicated(keep=False).to_numpy()
    if dup.any():
        rows = np.flatnonzero(dup)
        first = rows[0]
        twin = next(int(j) for j in rows[1:] if np.array_equal(values[j], values[first]))
        raise ValueError(f"{name}: rows {int(first)} and {twin} are the same ring ({int(dup.sum())} duplicated rows "
                         "in all); remove the duplicates")


def _links_box(pos, box, periodic: bool) -> Box:
    """The box of :func:`links`: the one given (a Box, or a cube edge), else the centres' bounding region."""
    if periodic and box is None:
        raise ValueError("periodic=True needs box=L (--periodic needs --box L)")
    if isinstance(box, Box):
        return Box(box.lengths, periodic=True, origin=box.origin) if periodic else box
    if box is not None:
        return Box.cube(float(box), periodic=periodic)
    lo, hi = pos.min(axis=0), pos.max(axis=0)
    return Box(tuple(np.maximum(hi - lo, 1e-9) * (1 + 1e-12) + 1e-12), periodic=False, origin=tuple(lo))


def _arc_links(pos, nrm, rad, table, name, source, *, radius, box, periodic, criterion, theta, openings,
               thickness) -> Network:
    """:func:`links` with ``criterion`` a or b: the arc-aware links of open C-particles (common radius)."""
    n = len(pos)
    if table is not None:
        missing = [c for c in ("ux", "uy", "uz") if c not in table.columns]
        if missing:
            raise ValueError(f"criterion {criterion} needs the opening-direction columns ux, uy, uz; "
                             f"{name} lacks {', '.join(missing)}")
        if theta is None and "theta" not in table.columns:
            raise ValueError(f"criterion {criterion} needs --theta DEG (Python: theta=) or a theta column in {name}")
        try:
            opening = table[["ux", "uy", "uz"]].to_numpy(dtype=np.float64)
            angles = np.full(len(table), float(theta)) if theta is not None else table["theta"].to_numpy(
                dtype=np.float64)
        except (ValueError, TypeError) as exc:
            raise ValueError(f"{name}: non-numeric opening columns ({exc})") from exc
    else:
        if openings is None or theta is None:
            raise ValueError(f"criterion {criterion} needs openings (an (n, 3) array of opening directions) "
                             "and theta (degrees)")
        opening = np.asarray(openings, dtype=np.float64)
        angles = np.broadcast_to(np.asarray(theta, dtype=np.float64), (n,)).copy() if np.ndim(theta) == 0 \
            else np.asarray(theta, dtype=np.float64)
    pos, nrm, rad = validate_configuration(pos, nrm, rad)
    if radius is None and rad is not None and np.ptp(rad) > 0:
        raise ValueError("the arc criteria need a common ring radius: give radius (--radius; column r varies)")
    r = radius if radius is not None else (float(rad[0]) if rad is not None else 0.5)
    if not (np.isfinite(r) and r > 0):
        raise ValueError(f"radius must be > 0, got {r}")
    cos_alpha = gap_cosines(gap_half_angle(angles, criterion, thickness_ratio=thickness))
    rows = arc_orientations(nrm, opening, cos_alpha)
    geom = _links_box(pos, box, periodic)
    edges = sort_edges(find_arc_links(pos, rows, box=geom, radius=r))
    prov = {"source": "links", "model": "carc", "criterion": criterion, "n": int(len(pos)),
            "periodic": bool(geom.periodic), "config": source, "radius": float(r), "tanglenet_version": __version__}
    if criterion == "b":
        prov["thickness"] = float(thickness)
    return Network(n=int(len(pos)), edges=edges.astype(np.int64), positions=pos, normals=nrm, box=geom,
                   provenance=prov)


def analyze(edges, n: int, observables="all", *, duplicates: str = "merge", seed: int | None = None,
            spectrum_method: str = "auto", ecc_budget: float | None = 60.0, ecc_sources: int = 1000,
            bin_width: float = 0.2, node: int | None = None, s_min: int = 1, s_max: int | None = None,
            details: bool = False, progress: bool = False) -> dict:
    """Network observables of an edge list: ``tanglenet analyze`` (the same keys as its ``--json``).

    Parameters
    ----------
    edges : path or (m, 2) int array
        An edge table (CSV or Parquet, integer columns i, j, 0-based), or the pairs.
    n : int
        Number of nodes N (nodes without edges are isolated clusters).
    observables : str or list
        ``"all"``, a comma list or a list of names (:func:`tanglenet.observables.compute_observables`).
    duplicates : str
        ``merge`` (count and drop repeated or reversed pairs) or ``error``.
    seed : int, optional
        Entropy of the estimators' random draws; fresh (and returned as ``seed``) if omitted.
    spectrum_method, ecc_budget, ecc_sources, bin_width, node, s_min, s_max, details, progress
        As the command's options (``ecc_budget`` -1 or None: no time limit below 1e5 nodes).

    Returns
    -------
    dict
        ``n``, ``num_links``, ``num_duplicate_edges``, ``seed`` and the observables.

    Examples
    --------
    >>> import tanglenet as tn
    >>> out = tn.analyze([[0, 1], [1, 2], [3, 4]], n=6, observables="S1,S2,chi,num_clusters", seed=0)
    >>> out["S1"], out["S2"], out["chi"], out["num_clusters"], out["num_links"]
    (0.5, 0.3333333333333333, 0.8333333333333334, 3, 3)
    """
    names = _parse_names(observables)
    if isinstance(n, bool) or int(n) != n or n < 1:
        raise ValueError(f"n must be >= 1, got {n!r}")
    require_memory(float(n) * BYTES_PER_NODE, f"a graph of N = {n} nodes", "check n (--n)")
    header = {}
    if isinstance(edges, (str, Path)):
        header["edges"] = str(edges)
        edges = read_edges(edges)
    net = Network.from_edges(n, edges, duplicates=duplicates)
    out = header | {"n": net.n, "num_links": net.num_links,
                    "num_duplicate_edges": net.provenance["num_duplicate_edges"]}
    out.update(net.observables(names, seed=resolve_entropy(seed), spectrum_method=spectrum_method,
                               ecc_budget=ecc_budget, ecc_sources=ecc_sources, bin_width=bin_width, node=node,
                               s_min=s_min, s_max=s_max, details=details, progress=progress))
    for dup in ("num_nodes", "num_edges"):  # with details: the same as n and num_links
        out.pop(dup, None)
    return out


def read(folder) -> Network:
    """A network written by :meth:`Network.write` (its manifest, edges and configuration).

    Examples
    --------
    >>> import tempfile, tanglenet as tn
    >>> net = tn.sample("er", n=100, eta=3.0, seed=5)
    >>> with tempfile.TemporaryDirectory() as d:
    ...     back = tn.read(net.write(d, format="parquet"))
    >>> back.num_links, back.positions is None, back.provenance["seed"]
    (150, True, 5)
    """
    folder = Path(folder)
    man = read_manifest(folder)
    if man.get("kind") != NETWORK_KIND:
        raise ValueError(f"{folder} is not a network folder written by Network.write (kind {man.get('kind')!r})")
    params = man["params"]
    fmt = params.get("format", "csv")
    box = params.get("box")
    geom = None if box is None else Box(tuple(box["lengths"]), periodic=bool(box["periodic"]),
                                        origin=tuple(box["origin"]))
    pos = nrm = rad = None
    config = folder / f"configuration.{fmt}"
    if config.exists():
        table = pd.read_parquet(config) if fmt == "parquet" else pd.read_csv(config)
        pos = table[["x", "y", "z"]].to_numpy(dtype=np.float64)
        if {"nx", "ny", "nz"} <= set(table.columns):
            pos, nrm, _ = validate_configuration(pos, table[["nx", "ny", "nz"]].to_numpy(dtype=np.float64))
        rad = table["r"].to_numpy(dtype=np.float64)
    edges = read_edges(folder / f"edges.{fmt}")
    prov = dict(params.get("provenance", {}))
    if rad is not None and np.ptp(rad) == 0:
        prov.setdefault("radius", float(rad[0]))
        rad = None
    net = Network.from_edges(int(params["n"]), edges, duplicates="error", positions=pos, normals=nrm, radii=rad,
                             box=geom)
    net = replace(net, provenance=prov)  # as written (no duplicate count: the file has none)
    if net.num_links != params.get("num_links", net.num_links):
        raise ValueError(f"{folder}: {net.num_links} edges read, the manifest says {params['num_links']}")
    return net


def _int_list(value, what: str) -> tuple[int, ...]:
    items = value.split(",") if isinstance(value, str) else (list(value) if isinstance(value, Sequence)
                                                             or isinstance(value, np.ndarray) else [value])
    out = []
    for v in items:
        try:
            f = float(v)
        except (TypeError, ValueError):
            raise ValueError(f"{what}: {v!r} is not an integer") from None
        if not f.is_integer() or f <= 0:
            raise ValueError(f"{what}: {v!r} must be a positive integer")
        out.append(int(f))
    if not out:
        raise ValueError(f"{what}: empty list")
    return tuple(out)


def sweep(model="ring", *, n, eta, trials: int = 100, out, periodic: bool = False, both_boundaries: bool = False,
          workers: int | None = None, dask_scheduler: str | None = None, executor=None, seed: int | None = None,
          observables=None, progress: bool = False) -> pd.DataFrame:
    """Sweep a grid of (model, N, eta, boundary), ``trials`` per point, into a resumable folder: ``tanglenet sweep``.

    Parameters
    ----------
    model : str or list of str
        ``ring``, ``sphere``, ``disk``, ``er`` or several (a list or a comma string).
    n : int, list of int or comma string
        System sizes N.
    eta : float, list of float or str
        Densities: a list, or ``"start:stop:step"`` (stop included) / a comma string as on the command line.
    trials : int
        Trials per grid point (raise it on a rerun to add trials; the old ones are kept).
    out : path
        Result folder (created; an existing one of the same sweep is resumed).
    periodic, both_boundaries : bool
        Periodic cubes; or both walls and periodic.
    workers : int, optional
        Local worker processes (default all cores; 1: in this process).
    dask_scheduler : str, optional
        Address ``tcp://host:port`` of a Dask scheduler.
    executor : optional
        Anything with ``submit`` (a ``dask.distributed.Client``, a ``concurrent.futures`` pool),
        used as given (keyword-only).
    seed : int, optional
        Root entropy (default fresh, recorded; the folder's own on a rerun).
    observables : str or list, optional
        Extra observables per trial (:func:`tanglenet.observables.compute_observables` names).
    progress : bool

    Returns
    -------
    pandas.DataFrame
        One row per trial (point, trial, model, n, eta, periodic, S1, S2, chi, mean_degree, ...).

    Examples
    --------
    >>> import tempfile, tanglenet as tn
    >>> with tempfile.TemporaryDirectory() as d:
    ...     table = tn.sweep("ring", n=[100, 200], eta="1.5:2.5:0.5", trials=2, out=d, workers=1, seed=4)
    >>> len(table), sorted(table["n"].unique().tolist()), table["eta"].unique().tolist()
    (12, [100, 200], [1.5, 2.0, 2.5])
    """
    models = tuple(m.strip() for m in model.split(",") if m.strip()) if isinstance(model, str) else tuple(model)
    ns = _int_list(n, "n")
    if isinstance(eta, str):
        dens = parse_range(eta, "eta")
    else:
        dens = [float(x) for x in (np.atleast_1d(np.asarray(eta, dtype=np.float64)))]
    if workers is not None and (isinstance(workers, bool) or int(workers) != workers or workers < 1):
        raise ValueError(f"workers must be >= 1, got {workers!r}")
    if executor is not None and dask_scheduler is not None:
        raise ValueError("give executor or dask_scheduler, not both")
    obs = ()
    if observables:
        obs = tuple(o.strip() for o in observables.split(",") if o.strip()) if isinstance(observables, str) \
            else tuple(observables)
    spec = SweepSpec(models=models, ns=ns, densities=tuple(dens), trials=trials,
                     boundaries=(False, True) if both_boundaries else (bool(periodic),), observables=obs)
    own = dask_client(dask_scheduler) if dask_scheduler else None
    try:
        return run_sweep(spec, out, seed=seed, workers=workers, executor=executor if own is None else own,
                         progress=progress)
    finally:
        if own is not None:
            own.close()


def summarize(folder) -> pd.DataFrame:
    """Mean and standard error of every scalar per grid point of a sweep folder (or per-trial table).

    The table ``tanglenet summarize`` prints: for a ``tanglenet sweep`` folder per grid point
    (:func:`tanglenet.ensembles.summarize`), for a single-pass ``tanglenet nz`` folder per (n,
    ensemble, eta) over its sweeps (:func:`tanglenet.ensembles.summarize_nz`).

    Examples
    --------
    >>> import pandas as pd, tanglenet as tn
    >>> t = pd.DataFrame({"model": "ring", "periodic": False, "n": 10, "eta": 2.0, "point": 0, "trial": [0, 1],
    ...                   "S1": [0.2, 0.4]})
    >>> row = tn.summarize(t).iloc[0]
    >>> int(row.trials), round(float(row.S1), 3), round(float(row.S1_sem), 3)
    (2, 0.3, 0.1)
    """
    if isinstance(folder, pd.DataFrame):
        return summarize_trials(folder)
    man = read_manifest(folder)
    if man.get("kind") == NZ_KIND:
        return summarize_nz(load_nz(folder))
    trials = load_trials(folder)
    if len(trials) == 0:
        raise ValueError(f"{folder} has no finished trials yet")
    return summarize_trials(trials)


def threshold(folder, *, bootstrap: int = 400, seed: int = 0, collapse_fit: bool = True, window=None) -> dict:
    """Percolation thresholds of a result folder, every method: ``tanglenet threshold`` (its ``--json``).

    The estimators and error bars are those of the ``tanglenet reproduce`` report (the same
    function, :func:`tanglenet.thresholds.fitted_crossing`): S2/S1 crossings of consecutive N as
    roots of cubic fits over a density window, their Birge-scaled inverse-variance mean as the
    headline; periodic single-pass folders head with the extrapolated mean wrapping density.

    Parameters
    ----------
    folder : path
        A ``tanglenet sweep`` folder (at least two N) or a ``tanglenet nz`` folder.
    bootstrap : int
        Bootstrap resamplings for the uncertainties (10 to :data:`MAX_BOOTSTRAP`).
    seed : int
        Seed of the bootstrap.
    collapse_fit : bool
        Also fit data collapses (sweeps).
    window : (lo, hi) or "lo:hi", optional
        Densities of the crossing fits (default: the model's threshold +- 0.2, see
        :data:`tanglenet.thresholds.WINDOW_CENTRES`; all densities when fewer than 4 lie in it).

    Returns
    -------
    dict
        ``headline`` (``method``, ``eta_c``, ``eta_c_err``), ``methods`` (per method ``eta_c``,
        ``eta_c_err`` and the fit; crossings also ``mean_of_pairs`` and ``pairs``), ``groups``
        (each with its ``window`` and ``window_source``), ``literature``
        (:func:`tanglenet.thresholds.threshold_report`).

    Examples
    --------
    >>> import tempfile, tanglenet as tn
    >>> with tempfile.TemporaryDirectory() as d:
    ...     _ = tn.sweep("er", n=[200, 800], eta="0.6:1.4:0.2", trials=20, out=d, workers=1, seed=1)
    ...     rep = tn.threshold(d, bootstrap=20, collapse_fit=False)
    >>> sorted(rep["methods"])
    ['S2_S1_crossing', 'degree_fit']
    >>> rep["headline"]["method"], rep["groups"][0]["window"]   # 3 grid points in 1 +- 0.2: all densities
    ('S2_S1_crossing.mean_of_pairs', None)
    >>> round(rep["headline"]["eta_c"], 2), round(rep["headline"]["eta_c_err"], 2)   # <k>_c = 1
    (1.01, 0.05)
    """
    if isinstance(bootstrap, bool) or int(bootstrap) != bootstrap or not 10 <= bootstrap <= MAX_BOOTSTRAP:
        raise ValueError(f"bootstrap must be an integer between 10 and {MAX_BOOTSTRAP}, got {bootstrap!r}")
    win = None
    if window is not None:
        try:
            lo, hi = (float(x) for x in (window.split(":") if isinstance(window, str) else window))
        except (TypeError, ValueError):
            raise ValueError(f"window: expected (lo, hi) or 'lo:hi', got {window!r}") from None
        if not hi > lo:
            raise ValueError(f"window: hi must exceed lo, got {window!r}")
        win = (lo, hi)
    return threshold_report(folder, n_boot=int(bootstrap), seed=seed, collapse_fit=collapse_fit, window=win)
