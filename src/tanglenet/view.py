"""An interactive 3D look at a configuration: rings drawn as circles, coloured by cluster (plotly).

plotly is an optional extra (``pip install 'tanglenet[view]'``), imported when a figure is made.
:meth:`tanglenet.Network.view` calls :func:`rings_figure`; the arrays it draws come from
:func:`ring_polylines` (numpy only, tested without plotly).
"""

from __future__ import annotations

import numpy as np

__all__ = ["ring_polylines", "rings_figure", "cluster_colours"]

#: Colours of the largest clusters, largest first (then the rest in grey).
PALETTE = ("#d62728", "#1f77b4", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b", "#e377c2", "#17becf", "#bcbd22",
           "#7f7f7f")
REST = "#b0b0b0"


def _basis(normals: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Two unit vectors orthogonal to each (unit) normal and to each other."""
    n = normals / np.linalg.norm(normals, axis=1, keepdims=True)
    helper = np.where(np.abs(n[:, :1]) < 0.9, np.array([[1.0, 0.0, 0.0]]), np.array([[0.0, 1.0, 0.0]]))
    e1 = np.cross(n, helper)
    e1 /= np.linalg.norm(e1, axis=1, keepdims=True)
    return e1, np.cross(n, e1)


def ring_polylines(positions, normals, radii, *, segments: int = 24) -> np.ndarray:
    """Points on every ring, one closed polyline per ring, rows of NaN between rings.

    Parameters
    ----------
    positions, normals : (n, 3) arrays
        Ring centres and normals (normalised here).
    radii : float or (n,) array
        Ring radii R = D/2.
    segments : int
        Straight segments per ring (>= 3).

    Returns
    -------
    (n * (segments + 2), 3) float array
        Ring i occupies rows ``i*(segments+2)`` to ``i*(segments+2)+segments`` (the last equal
        to the first, closing it), then one NaN row (a gap for plotting).

    Examples
    --------
    >>> pts = ring_polylines([[0, 0, 0]], [[0, 0, 1]], 0.5, segments=4)
    >>> pts.shape, bool(np.allclose(np.linalg.norm(pts[:5], axis=1), 0.5)), bool(np.isnan(pts[5]).all())
    ((6, 3), True, True)
    """
    if int(segments) < 3:
        raise ValueError(f"segments must be >= 3, got {segments}")
    pos = np.asarray(positions, dtype=np.float64).reshape(-1, 3)
    nrm = np.asarray(normals, dtype=np.float64).reshape(-1, 3)
    if nrm.shape != pos.shape:
        raise ValueError(f"normals must have shape {pos.shape}, got {nrm.shape}")
    r = np.broadcast_to(np.asarray(radii, dtype=np.float64), (len(pos),))
    e1, e2 = _basis(nrm)
    t = np.linspace(0.0, 2.0 * np.pi, int(segments) + 1)
    ring = (pos[:, None, :] + r[:, None, None] * (np.cos(t)[None, :, None] * e1[:, None, :]
                                                  + np.sin(t)[None, :, None] * e2[:, None, :]))
    gap = np.full((len(pos), 1, 3), np.nan)
    return np.concatenate([ring, gap], axis=1).reshape(-1, 3)


def cluster_colours(labels, *, num_coloured: int = len(PALETTE)) -> list[str]:
    """One colour per cluster rank: the ``num_coloured`` largest clusters from :data:`PALETTE`, the rest grey.

    ``labels`` are cluster ranks (0 = largest, as :meth:`tanglenet.Network.clusters` numbers them).

    Examples
    --------
    >>> cluster_colours([0, 1, 1, 12], num_coloured=2)
    ['#d62728', '#1f77b4', '#b0b0b0']
    """
    num = int(np.max(labels)) + 1 if len(labels) else 0
    k = min(int(num_coloured), len(PALETTE))
    return [PALETTE[c] if c < k else REST for c in range(min(num, k))] + ([REST] if num > k else [])


def rings_figure(positions, normals, radii, labels, *, box=None, num_coloured: int = len(PALETTE),
                 segments: int = 24, title: str | None = None):
    """A plotly 3D figure of rings coloured by cluster (the largest ``num_coloured`` in colour, the rest grey).

    Parameters
    ----------
    positions, normals : (n, 3) arrays
    radii : float or (n,) array
    labels : (n,) int array
        Cluster rank of each ring, 0 = largest (:meth:`tanglenet.Network.clusters`).
    box : tanglenet.geometry.Box, optional
        Drawn as a wire frame.
    num_coloured, segments : int
    title : str, optional

    Returns
    -------
    plotly.graph_objects.Figure
        One trace per coloured cluster (named by rank and size), one for the rest, one for the box.
    """
    try:
        import plotly.graph_objects as go
    except ImportError as exc:  # pragma: no cover - the docs extra has it
        raise ImportError("the 3D view needs plotly: pip install 'tanglenet[view]'") from exc
    labels = np.asarray(labels, dtype=np.int64)
    pos = np.asarray(positions, dtype=np.float64).reshape(-1, 3)
    if labels.shape != (len(pos),):
        raise ValueError(f"labels must have shape ({len(pos)},), got {labels.shape}")
    r = np.broadcast_to(np.asarray(radii, dtype=np.float64), (len(pos),))
    colours = cluster_colours(labels, num_coloured=num_coloured)
    k = min(int(num_coloured), len(PALETTE))
    fig = go.Figure()
    groups = [(f"cluster {c} ({int((labels == c).sum())} rings)", labels == c, colours[c], 4) for c in
              range(min(k, len(colours)))]
    if (labels >= k).any():
        groups.append((f"other clusters ({int((labels >= k).sum())} rings)", labels >= k, REST, 2))
    for name, mask, colour, width in groups:
        pts = ring_polylines(pos[mask], np.asarray(normals, dtype=np.float64).reshape(-1, 3)[mask], r[mask],
                             segments=segments)
        fig.add_trace(go.Scatter3d(x=pts[:, 0], y=pts[:, 1], z=pts[:, 2], mode="lines", name=name,
                                   line={"color": colour, "width": width}, connectgaps=False, hoverinfo="name"))
    if box is not None:
        lo = np.asarray(box.origin, dtype=np.float64)
        hi = lo + np.asarray(box.lengths, dtype=np.float64)
        c = np.array([[lo[0], lo[1], lo[2]], [hi[0], lo[1], lo[2]], [hi[0], hi[1], lo[2]], [lo[0], hi[1], lo[2]],
                      [lo[0], lo[1], hi[2]], [hi[0], lo[1], hi[2]], [hi[0], hi[1], hi[2]], [lo[0], hi[1], hi[2]]])
        edges = [(0, 1), (1, 2), (2, 3), (3, 0), (4, 5), (5, 6), (6, 7), (7, 4), (0, 4), (1, 5), (2, 6), (3, 7)]
        seg = np.concatenate([np.vstack([c[a], c[b], [np.nan] * 3]) for a, b in edges])
        fig.add_trace(go.Scatter3d(x=seg[:, 0], y=seg[:, 1], z=seg[:, 2], mode="lines", name="box",
                                   line={"color": "black", "width": 1}, hoverinfo="skip"))
    fig.update_layout(title=title, scene={"aspectmode": "data"}, margin={"l": 0, "r": 0, "t": 40 if title else 0,
                                                                         "b": 0}, legend={"itemsizing": "constant"})
    return fig
