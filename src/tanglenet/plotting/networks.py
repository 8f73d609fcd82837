r"""Network figures: degree distributions against the Poisson law (paper Fig. 2b, c) and a drawing of
one network with a force-directed layout (Fig. 2a).

Every function is ``f(result, ax=None, **options) -> Axes``.
"""

from __future__ import annotations

import numpy as np

from .style import LABELS, MARKERS, color, new_axes

__all__ = ["degree_distribution", "network_drawing"]


def degree_distribution(result, ax=None, *, log: bool = False):
    r"""Fig. 2b, c: :math:`P(k)` (markers) and the Poisson law of the same :math:`\langle k\rangle` (curves, Eq. 1).

    ``result`` is a list of dicts ``{"label", "P_k", "mean_degree"}`` (optional ``"P_k_err"``),
    ``P_k[k]`` for k = 0..k_max, e.g. averaged over samples.
    """
    from scipy.stats import poisson

    ax = new_axes(ax)
    if isinstance(result, dict):
        result = [result]
    for i, d in enumerate(result):
        pk = np.asarray(d["P_k"], dtype=float)
        k = np.arange(pk.size)
        c = color(i)
        err = d.get("P_k_err")
        ax.errorbar(k, pk, yerr=None if err is None else np.asarray(err, dtype=float), ls="none",
                    marker=MARKERS[i % len(MARKERS)], ms=4, color=c, mfc="white",
                    label=d.get("label", rf"$\langle k\rangle = {d['mean_degree']:.2f}$"))
        kk = np.arange(0, max(pk.size, int(d["mean_degree"] * 2.5) + 4))
        ax.plot(kk, poisson.pmf(kk, d["mean_degree"]), color=c, lw=1.2)
    ax.set_xlabel(LABELS["k"])
    ax.set_ylabel(LABELS["P_k"])
    if log:
        ax.set_yscale("log")
    ax.legend(frameon=False, fontsize="small", title="markers: sample; curves: Poisson", title_fontsize="x-small")
    return ax


def _component_layout(g, seed: int, iterations: int) -> dict:
    """Node positions: each connected component laid out on its own (force-directed, scaled so its
    area grows with its size) and the components packed in rows, largest first, as the paper's
    Fig. 2a shows the giant cluster beside the small ones and isolated particles as a field of dots."""
    import networkx as nx

    comps = sorted((sorted(c) for c in nx.connected_components(g)), key=lambda c: (-len(c), c[0]))
    if not comps:
        return {}
    total = sum(len(c) for c in comps)
    width = max(np.sqrt(total) * 1.15, 2.0 * np.sqrt(len(comps[0])))  # row width, in units of one node spacing
    pos, x, y, row_h = {}, 0.0, 0.0, 0.0
    for c in comps:
        size = len(c)
        if size == 1:
            local = {c[0]: np.zeros(2)}
        elif size == 2:
            local = {c[0]: np.array([-0.35, 0.0]), c[1]: np.array([0.35, 0.0])}
        else:
            sub = g.subgraph(c)
            local = nx.spring_layout(sub, seed=int(seed), iterations=int(iterations), k=1.0 / np.sqrt(size))
        xy = np.array([local[v] for v in c], dtype=float)
        xy -= xy.mean(axis=0)
        span = max(float(np.abs(xy).max()), 1e-9)
        radius = 0.5 * np.sqrt(size) if size > 2 else 0.4  # area ~ size
        xy *= radius / span if size > 2 else 1.0
        box = 2 * radius + 0.6
        if x + box > width and x > 0:  # next row
            x, y, row_h = 0.0, y - row_h, 0.0
        centre = np.array([x + box / 2, y - box / 2])
        for v, p in zip(c, xy):
            pos[v] = p + centre
        x += box
        row_h = max(row_h, box)
    return pos


def network_drawing(result, ax=None, *, seed: int = 0, iterations: int = 100, max_colour_degree: int | None = None):
    r"""Fig. 2a: the network drawn with a force-directed (Fruchterman–Reingold) layout.

    ``result`` is ``(n, edges)`` or an object with ``.n`` and ``.edges`` (a :class:`tanglenet.models.Sample`).
    Node size and colour show the degree k; isolated nodes are small dots.  Each connected component
    is laid out on its own (:func:`networkx.spring_layout`, seeded) and the components are packed
    in rows from the largest, so small clusters do not pile up in one blob; positions do not reflect
    the spatial coordinates.
    """
    import networkx as nx
    from matplotlib import colors

    n, edges = (result.n, result.edges) if hasattr(result, "edges") else result
    edges = np.asarray(edges, dtype=np.int64).reshape(-1, 2)
    ax = new_axes(ax, width=5, height=5)
    g = nx.Graph()
    g.add_nodes_from(range(int(n)))
    g.add_edges_from(map(tuple, edges))
    pos = _component_layout(g, seed, iterations)
    xy = np.array([pos[i] for i in range(int(n))])
    deg = np.bincount(edges.ravel(), minlength=int(n)) if edges.size else np.zeros(int(n), dtype=int)
    if edges.size:
        from matplotlib.collections import LineCollection

        segs = np.stack([xy[edges[:, 0]], xy[edges[:, 1]]], axis=1)
        ax.add_collection(LineCollection(segs, colors="0.55", linewidths=0.3, zorder=1))
    kmax = max_colour_degree or max(int(deg.max()) if deg.size else 1, 1)
    norm = colors.Normalize(vmin=0, vmax=kmax)
    sc = ax.scatter(xy[:, 0], xy[:, 1], s=1.5 + 3 * deg, c=deg, cmap="viridis", norm=norm, linewidths=0, zorder=2)
    ax.figure.colorbar(sc, ax=ax, shrink=0.6, label=r"degree $k$")
    ax.set_aspect("equal")
    ax.set_axis_off()
    return ax
