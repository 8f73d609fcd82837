r"""Volume, number density, reduced density and packing fraction of a packing of C-particles.

Theory
------
*Alpha shape* (Edelsbrunner & Mücke, ACM Trans. Graph. 13, 43 (1994), doi:10.1145/174462.156635).
For points :math:`\{\mathbf r_i\}` and a radius :math:`\alpha`, the alpha complex contains the
tetrahedra of the Delaunay tessellation whose circumsphere (empty by construction) has a
radius :math:`R_T < \alpha`; the alpha shape is their union, so its volume is

.. math:: V_\alpha = \sum_{T \in \mathrm{Del},\ R_T < \alpha} |T| ,
          \qquad |T| = |\mathbf u\cdot(\mathbf v\times\mathbf w)|/6 ,

with :math:`\mathbf u, \mathbf v, \mathbf w` the edges from one vertex.  :math:`\alpha \to \infty`
gives the convex hull; a small :math:`\alpha` carves out concavities and voids wider than
:math:`\alpha`.  The paper (Extended Data Fig. 8a) uses the particle diameter :math:`D` as the alpha
radius.  Here ``alpha`` is a *radius* (a length in the unit of the positions), not the squared
radius some libraries use.  The shape is built on particle *centres*, so it leaves out the outer
half-particle layer; for points filling a body of volume :math:`V` at spacing :math:`a` the deficit
is of order (surface area) :math:`\times\, a` and vanishes as the points get denser (tests).

Densities (Extended Data Fig. 8b,d): number density :math:`n = N/V`, reduced density
:math:`\eta = n v_{\rm ex}^{\rm ring} = n\pi D^3/3`, packing fraction :math:`\phi = n v_p`.

*C-particle volume.*  A torus segment of centreline diameter :math:`D` (radius :math:`R = D/2`),
thickness :math:`d` (tube radius :math:`r = d/2 < R`) and opening angle :math:`\theta` sweeps a disk
of area :math:`\pi r^2` along a centreline arc of length :math:`\pi D (1-\theta/360^\circ)`; by
Pappus's second theorem

.. math:: v_p = \pi (d/2)^2 \cdot \pi D\,(1 - \theta/360^\circ)

(flat ends).  Rounded ends add two hemispheres, :math:`\tfrac43\pi (d/2)^3` in total, provided
the caps do not meet across the gap, :math:`D\sin(\theta/2) \ge d` (checked).

*DEM particles* are chains of spheres (templates: :func:`tanglenet.dem.particles.build_c_particle`,
whose neighbouring spheres touch, so their union is :math:`m\pi d^3/6` up to tiny lenses).  The union volume of spheres follows from
inclusion–exclusion, :math:`V = \sum_i V_i - \sum_{i<j} V_{ij} + \dots`; it is exact with the pair
terms alone when no three spheres overlap pairwise (no point lies in three spheres), which
:func:`sphere_union_volume` checks.  The lens of two spheres of radii :math:`r_1, r_2` at distance
:math:`\ell < r_1 + r_2` has

.. math:: V_{12} = \frac{\pi (r_1+r_2-\ell)^2 (\ell^2 + 2\ell r_1 - 3r_1^2 + 2\ell r_2 + 6 r_1 r_2 - 3 r_2^2)}{12\,\ell},

and the smaller sphere's volume if one contains the other.  Otherwise a Monte Carlo estimate with
its standard error is returned.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..models import excluded_volume
from ..random import make_rng

__all__ = ["AlphaShape", "alpha_shape", "alpha_shape_volume", "tetrahedron_circumradii", "Packing", "packing",
           "torus_segment_volume", "sphere_union_volume", "lens_volume", "packing_table"]


def tetrahedron_circumradii(vertices: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    r"""Circumradii and volumes of tetrahedra, ``vertices`` of shape (m, 4, 3).

    A degenerate (flat) tetrahedron, :math:`|\det| \le 10^{-12}|\mathbf u||\mathbf v||\mathbf w|`, has
    volume 0 and circumradius inf.
    """
    v = np.asarray(vertices, dtype=np.float64)
    a = v[:, 0]
    u, w1, w2 = v[:, 1] - a, v[:, 2] - a, v[:, 3] - a
    cross_vw = np.cross(w1, w2)
    det = np.einsum("ij,ij->i", u, cross_vw)
    num = (np.einsum("ij,ij->i", u, u)[:, None] * cross_vw
           + np.einsum("ij,ij->i", w1, w1)[:, None] * np.cross(w2, u)
           + np.einsum("ij,ij->i", w2, w2)[:, None] * np.cross(u, w1))
    scale = np.sqrt(np.einsum("ij,ij->i", u, u) * np.einsum("ij,ij->i", w1, w1) * np.einsum("ij,ij->i", w2, w2))
    flat = np.abs(det) <= 1e-12 * np.maximum(scale, np.finfo(float).tiny)
    with np.errstate(divide="ignore", invalid="ignore"):
        radius = np.where(flat, np.inf, np.linalg.norm(num, axis=1) / (2.0 * np.abs(det)))
    return radius, np.where(flat, 0.0, np.abs(det) / 6.0)


@dataclass(frozen=True)
class AlphaShape:
    """An alpha shape of points.

    ``volume`` and ``surface_area`` in the units of the positions (cubed, squared); ``kept``
    (num_tetrahedra,) marks the Delaunay tetrahedra in the shape; ``surface`` (N,) marks the
    points on its boundary (cyan particles of Extended Data Fig. 8a); ``boundary_faces`` (F, 3)
    point indices of the boundary triangles.
    """

    alpha: float
    volume: float
    surface_area: float
    num_tetrahedra: int
    kept: np.ndarray
    surface: np.ndarray
    boundary_faces: np.ndarray

    @property
    def num_surface(self) -> int:
        return int(self.surface.sum())


def _check_points(points) -> np.ndarray:
    p = np.asarray(points, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] != 3:
        raise ValueError(f"positions must have shape (N, 3), got {p.shape}")
    if p.shape[0] < 4:
        raise ValueError(f"an alpha shape in 3D needs at least 4 points, got {p.shape[0]}")
    if not np.all(np.isfinite(p)):
        raise ValueError(f"position row {int(np.flatnonzero(~np.isfinite(p).all(axis=1))[0]) + 1} is not finite")
    return p


def alpha_shape(points, alpha: float) -> AlphaShape:
    r"""Alpha shape of 3D points: Delaunay tetrahedra with circumradius < ``alpha`` (module docstring).

    ``alpha`` is a radius (length), ``np.inf`` for the convex hull.  Duplicate points are merged
    by Qhull.  Cost: the Delaunay tessellation, O(N log N) for well-spread points.
    """
    from scipy.spatial import Delaunay

    p = _check_points(points)
    alpha = float(alpha)
    if not alpha > 0:
        raise ValueError(f"alpha (a radius) must be > 0, got {alpha}")
    try:
        tri = Delaunay(p)
    except Exception as exc:  # qhull raises QhullError for flat or degenerate input
        raise ValueError(f"no 3D Delaunay tessellation of these points (all coplanar?): {exc}") from exc
    simp = tri.simplices
    radius, vol = tetrahedron_circumradii(p[simp])
    kept = (radius < alpha) & (vol > 0)
    nb = tri.neighbors  # neighbors[i, j]: tetrahedron across the face opposite vertex j, -1 on the hull
    other_kept = np.where(nb >= 0, kept[np.maximum(nb, 0)], False)
    boundary = kept[:, None] & ~other_kept
    ti, vj = np.nonzero(boundary)
    opposite = np.array([[1, 2, 3], [0, 2, 3], [0, 1, 3], [0, 1, 2]])  # the face opposite vertex j
    faces = simp[ti[:, None], opposite[vj]] if ti.size else np.zeros((0, 3), dtype=np.int64)
    if faces.size:
        a, b, c = p[faces[:, 0]], p[faces[:, 1]], p[faces[:, 2]]
        area = float(0.5 * np.linalg.norm(np.cross(b - a, c - a), axis=1).sum())
    else:
        area = 0.0
    surface = np.zeros(p.shape[0], dtype=bool)
    surface[faces.ravel()] = True
    return AlphaShape(alpha=alpha, volume=float(vol[kept].sum()), surface_area=area, num_tetrahedra=int(simp.shape[0]),
                      kept=kept, surface=surface, boundary_faces=faces.astype(np.int64))


def alpha_shape_volume(points, alpha: float) -> float:
    """Volume of the alpha shape of ``points`` with alpha radius ``alpha`` (:func:`alpha_shape`)."""
    return alpha_shape(points, alpha).volume


def torus_segment_volume(diameter: float, thickness: float, opening_deg: float, *, end_caps: bool = False) -> float:
    r"""Volume of a C-particle: :math:`\pi (d/2)^2\,\pi D (1-\theta/360^\circ)` (+ :math:`\tfrac43\pi(d/2)^3` caps).

    ``diameter`` D (centreline), ``thickness`` d < D, ``opening_deg`` theta in [0, 360).  With
    ``end_caps`` the two ends are hemispheres of radius d/2; they must not meet across the gap,
    :math:`D\sin(\theta/2) \ge d`.  Units: the cube of the length unit (D = 9 mm, d = 1 mm,
    theta = 25 deg give 20.66 mm^3, flat ends).
    """
    D, d, th = float(diameter), float(thickness), float(opening_deg)
    if not (np.isfinite(D) and D > 0 and np.isfinite(d) and 0 < d < D):
        raise ValueError(f"need 0 < thickness < diameter (a torus without self-overlap), got d = {d}, D = {D}")
    if not (np.isfinite(th) and 0 <= th < 360):
        raise ValueError(f"opening angle must be in [0, 360) degrees, got {th}")
    v = np.pi * (d / 2) ** 2 * np.pi * D * (1.0 - th / 360.0)
    if end_caps:
        if th == 0:
            raise ValueError("a closed torus (opening 0) has no ends to cap")
        if D * np.sin(np.radians(th) / 2) < d:
            raise ValueError(f"rounded end caps would overlap across the gap: D sin(theta/2) = "
                             f"{D * np.sin(np.radians(th) / 2):.4g} < d = {d}")
        v += 4.0 / 3.0 * np.pi * (d / 2) ** 3
    return float(v)


def lens_volume(r1: float, r2: float, distance: float) -> float:
    """Volume of the intersection of two balls of radii r1, r2 whose centres are ``distance`` apart."""
    r1, r2, ell = float(r1), float(r2), float(distance)
    if ell >= r1 + r2:
        return 0.0
    if ell <= abs(r1 - r2):
        return 4.0 / 3.0 * np.pi * min(r1, r2) ** 3
    return float(np.pi * (r1 + r2 - ell) ** 2
                 * (ell**2 + 2 * ell * r1 - 3 * r1**2 + 2 * ell * r2 + 6 * r1 * r2 - 3 * r2**2) / (12.0 * ell))


def sphere_union_volume(centres, diameters, *, rng=None, num_samples: int = 2_000_000) -> tuple[float, float]:
    r"""Volume of a union of balls and its standard error: ``(volume, error)``.

    Exact (error 0) by inclusion–exclusion of pair lenses when no three balls overlap pairwise;
    otherwise a Monte Carlo estimate from ``num_samples`` uniform points in the bounding box,
    :math:`V = V_{\rm box}\,p` with error :math:`V_{\rm box}\sqrt{p(1-p)/M}`, which needs ``rng``
    (a Generator, SeedSequence or integer entropy).  ``diameters`` is a scalar or one per ball.
    """
    c = np.asarray(centres, dtype=np.float64).reshape(-1, 3)
    r = np.broadcast_to(np.asarray(diameters, dtype=np.float64) / 2.0, (c.shape[0],)).copy()
    if c.shape[0] == 0:
        return 0.0, 0.0
    if not (np.all(np.isfinite(c)) and np.all(np.isfinite(r)) and np.all(r > 0)):
        raise ValueError("sphere centres must be finite and diameters > 0")
    dist = np.linalg.norm(c[:, None, :] - c[None, :, :], axis=-1)
    overlap = (dist < r[:, None] + r[None, :]) & ~np.eye(c.shape[0], dtype=bool)
    triple = bool(np.any((overlap.astype(np.int64) @ overlap.astype(np.int64))[overlap] > 0))
    if not triple:
        total = float(np.sum(4.0 / 3.0 * np.pi * r**3))
        for i, j in zip(*np.nonzero(np.triu(overlap))):
            total -= lens_volume(r[i], r[j], dist[i, j])
        return total, 0.0
    if rng is None:
        raise ValueError("three or more spheres overlap pairwise, so the union needs the Monte Carlo estimate: "
                         "pass rng= (a seed) to make it reproducible")
    gen = make_rng(rng)
    lo, hi = (c - r[:, None]).min(axis=0), (c + r[:, None]).max(axis=0)
    box = float(np.prod(hi - lo))
    inside, done, chunk = 0, 0, 200_000
    while done < num_samples:
        m = min(chunk, num_samples - done)
        x = lo + gen.random((m, 3)) * (hi - lo)
        d2 = ((x[:, None, :] - c[None, :, :]) ** 2).sum(axis=-1)
        inside += int(np.any(d2 < r[None, :] ** 2, axis=1).sum())
        done += m
    p = inside / num_samples
    return box * p, box * float(np.sqrt(p * (1 - p) / num_samples))


@dataclass(frozen=True)
class Packing:
    r"""Volume and densities of a packing (Extended Data Fig. 8).

    ``volume`` :math:`V` (alpha shape), ``number_density`` :math:`n = N/V`, ``density``
    :math:`\eta = n\pi D^3/3`, ``packing_fraction`` :math:`\phi = n v_p` (NaN without a particle
    volume), ``num_surface`` particles on the boundary of the alpha shape.
    """

    n_particles: int
    diameter: float
    alpha: float
    volume: float
    number_density: float
    density: float
    particle_volume: float
    packing_fraction: float
    num_surface: int
    surface_area: float

    def as_dict(self) -> dict:
        return {k: getattr(self, k) for k in self.__dataclass_fields__}


def packing(positions, *, diameter: float, alpha: float | None = None,
            particle_volume: float | None = None) -> Packing:
    r"""Alpha-shape volume, :math:`n = N/V`, :math:`\eta = n\pi D^3/3` and :math:`\phi = n v_p` of particle centres.

    ``diameter`` D is the C-particle centreline diameter (the paper's alpha radius, the default of
    ``alpha``); ``particle_volume`` :math:`v_p` e.g. from :func:`torus_segment_volume` or
    :func:`sphere_union_volume`.  Lengths in one unit throughout.
    """
    D = float(diameter)
    if not (np.isfinite(D) and D > 0):
        raise ValueError(f"diameter must be > 0, got {diameter}")
    a = D if alpha is None else float(alpha)
    shape = alpha_shape(positions, a)
    n_part = int(np.asarray(positions).shape[0])
    if shape.volume <= 0:
        raise ValueError(f"the alpha shape with alpha = {a:g} is empty (no Delaunay tetrahedron has a circumradius "
                         f"below alpha); the particles are sparser than alpha - check the units of the positions and "
                         f"of --diameter")
    n = n_part / shape.volume
    if particle_volume is not None and not (np.isfinite(particle_volume) and particle_volume > 0):
        raise ValueError(f"particle volume must be > 0, got {particle_volume}")
    vp = float("nan") if particle_volume is None else float(particle_volume)
    return Packing(n_particles=n_part, diameter=D, alpha=a, volume=shape.volume, number_density=n,
                   density=n * excluded_volume("ring", D), particle_volume=vp, packing_fraction=n * vp,
                   num_surface=shape.num_surface, surface_area=shape.surface_area)


def packing_table(table, *, diameter: float, by=("t_s", "trial"), alpha: float | None = None,
                  particle_volume: float | None = None):
    """:func:`packing` of every configuration in a long table of particle centres.

    ``table`` has columns x, y, z and the grouping columns ``by`` (e.g. one snapshot per vibration
    time and trial, for Extended Data Fig. 8b-d); returns a DataFrame with one row per group: the
    group values and the :class:`Packing` fields.  Average and fit it like any observable series
    (:func:`tanglenet.experiment.evolution.fit_log_growth_table` with ``value="density"``).
    """
    import pandas as pd

    by = [by] if isinstance(by, str) else list(by)
    missing = [c for c in ["x", "y", "z", *by] if c not in table.columns]
    if missing:
        raise ValueError(f"missing column(s) {', '.join(missing)}; found {', '.join(map(str, table.columns))}")
    pos_all = table[["x", "y", "z"]].apply(lambda c: pd.to_numeric(c, errors="coerce")).to_numpy(np.float64)
    bad = ~np.isfinite(pos_all).all(axis=1)
    if bad.any():
        raise ValueError(f"row {int(np.flatnonzero(bad)[0]) + 1}: x, y, z must be finite numbers")
    dup = table[["x", "y", "z", *by]].duplicated(keep=False).to_numpy()
    if dup.any():  # one particle counted twice would raise n = N / V
        rows_dup = np.flatnonzero(dup)
        raise ValueError(f"{int(dup.sum())} rows repeat a particle centre of their configuration (the first is row "
                         f"{int(rows_dup[0]) + 1}); remove the duplicates")
    groups = [((), np.arange(len(table)))] if not by else list(table.groupby(by, sort=True).indices.items())
    rows = []
    for key, idx in groups:
        key = key if isinstance(key, tuple) else (key,)
        try:
            res = packing(pos_all[idx], diameter=diameter, alpha=alpha, particle_volume=particle_volume)
        except ValueError as exc:
            where = ", ".join(f"{c} = {v}" for c, v in zip(by, key)) or "table"
            raise ValueError(f"configuration {where}: {exc}") from exc
        rows.append({**dict(zip(by, key)), **res.as_dict()})
    return pd.DataFrame(rows)
