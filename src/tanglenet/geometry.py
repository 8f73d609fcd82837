r"""Rings, disks, boxes and the Hopf-link test.

Theory
------
A thin ring *i* is a circle of radius :math:`R_i` with centre :math:`\mathbf r_i` and unit
normal :math:`\hat{\mathbf n}_i`.  Two rings of a common radius :math:`R` form a Hopf link
iff (Kim, Wu & Han, Eq. 5; Hoell & Löwen 2016)

.. math::

    (R^2-|\mathbf b|^2)(\mathbf k\cdot\mathbf r_{ij})^2
        > |\mathbf k|^2\left(\tfrac12|\mathbf r_{ij}|^2+\mathbf b\cdot\mathbf r_{ij}\right)^2,

with :math:`\mathbf k=\hat{\mathbf n}_i\times\hat{\mathbf n}_j`,
:math:`\mathbf r_{ij}=\mathbf r_j-\mathbf r_i` and
:math:`\mathbf b=(\hat{\mathbf n}_j\cdot\mathbf r_{ij}/|\mathbf k|^2)\,[(\hat{\mathbf n}_i\cdot
\hat{\mathbf n}_j)\hat{\mathbf n}_i-\hat{\mathbf n}_j]`.  For parallel normals
(:math:`\mathbf k=0`) the two planes do not cross and the rings never link; the compiled
kernels test this case explicitly instead of dividing by zero.

An independent criterion, valid for different radii, uses the line
:math:`L` in which the two planes meet (direction :math:`\hat{\mathbf k}`).  Disk *i*
meets :math:`L` in a chord whose midpoint sits at :math:`t_i=\mathbf r_i\cdot\hat{\mathbf k}`
along :math:`L` with half-length :math:`h_i=\sqrt{R_i^2-(\hat{\mathbf n}_j\cdot\mathbf r_{ij})^2
/|\mathbf k|^2}` (no chord if the root is imaginary); likewise
:math:`h_j=\sqrt{R_j^2-(\hat{\mathbf n}_i\cdot\mathbf r_{ij})^2/|\mathbf k|^2}`.  The chord
ends of disk *j* are the two points where circle *j* pierces the plane of *i*, so

* the circles form a Hopf link iff exactly one chord end of *j* lies inside chord *i*:
  the chords *interleave*, :math:`|h_i-h_j| < |t_i-t_j| < h_i+h_j`;
* the (solid, infinitely thin) disks intersect iff the chords *overlap*,
  :math:`|t_i-t_j| < h_i+h_j`.

Linked rings always have :math:`|\mathbf r_{ij}| < R_i+R_j` (circle *j* passes through disk
*i*), which bounds the neighbour search.

Boxes are axis-aligned; a periodic box uses the minimum-image convention.
"""

from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np

from .parallel_random import unit_vectors_from_uniforms

__all__ = [
    "Box",
    "random_unit_vectors",
    "is_hopf_linked",
    "are_rings_linked",
    "are_disks_intersecting",
    "circle_through_points",
    "fit_circle",
    "validate_configuration",
    "ARC_CRITERIA",
    "OpenCParticle",
    "check_opening_angle",
    "gap_half_angle",
    "gap_cosines",
    "in_plane_basis",
    "random_openings",
    "project_openings",
    "are_arcs_linked",
    "are_arcs_linked_reference",
]


@dataclass(frozen=True)
class Box:
    """An axis-aligned box ``[origin, origin + lengths)``.

    Parameters
    ----------
    lengths : tuple of 3 floats
        Edge lengths (same unit as the particle diameter).
    periodic : bool
        Periodic in all three directions (minimum image) if True; hard walls otherwise
        (particles near a wall simply have fewer neighbours, as in the paper).
    origin : tuple of 3 floats
        Lower corner.
    """

    lengths: tuple[float, float, float]
    periodic: bool = False
    origin: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def __post_init__(self):
        lengths = tuple(float(x) for x in self.lengths)
        origin = tuple(float(x) for x in self.origin)
        if len(lengths) != 3 or len(origin) != 3:
            raise ValueError(f"a box needs 3 lengths and 3 origin coordinates, got {self.lengths!r}, {self.origin!r}")
        for x in lengths:
            if not np.isfinite(x) or x <= 0:
                raise ValueError(f"box lengths must be finite and > 0, got {lengths!r}")
        if not all(np.isfinite(origin)):
            raise ValueError(f"box origin must be finite, got {origin!r}")
        object.__setattr__(self, "lengths", lengths)
        object.__setattr__(self, "origin", origin)

    @classmethod
    def cube(cls, length: float, periodic: bool = False) -> "Box":
        """A cube of edge ``length`` with its lower corner at the origin."""
        return cls((length, length, length), periodic=periodic)

    @property
    def volume(self) -> float:
        lx, ly, lz = self.lengths
        return lx * ly * lz

    def as_arrays(self) -> tuple[np.ndarray, np.ndarray]:
        return np.asarray(self.origin, dtype=np.float64), np.asarray(self.lengths, dtype=np.float64)

    def minimum_image(self, displacement: np.ndarray) -> np.ndarray:
        """Displacement vectors ``(..., 3)`` mapped to their minimum image (identity if not periodic)."""
        d = np.asarray(displacement, dtype=np.float64)
        if not self.periodic:
            return d
        lengths = np.asarray(self.lengths)
        return d - lengths * np.round(d / lengths)


def random_unit_vectors(n: int, *, rng: np.random.Generator) -> np.ndarray:
    r"""``n`` unit vectors uniform on the sphere, shape ``(n, 3)``.

    The paper (Methods, "Monte Carlo simulation") writes the polar and azimuthal angles as
    :math:`\theta_i=\cos^{-1}(2x_i-1)`, :math:`\phi_i=2\pi x_i` with a single :math:`x_i`; read
    literally, every normal would lie on one spiral.  We read it as two *independent* uniform
    draws, :math:`\cos\theta = 2x-1`, :math:`\phi = 2\pi y`, which is the uniform (isotropic)
    distribution the text intends.
    """
    return unit_vectors_from_uniforms(rng.random((n, 2)))


# ---------------------------------------------------------------------------------------
# Scalar compiled kernels (inlined into the cell-list passes in ``neighbors``)
# ---------------------------------------------------------------------------------------

#: |k|^2 below this is treated as parallel normals (planes do not cross): never linked.
PARALLEL_EPS = 1e-300


@numba.njit(cache=True, inline="always")
def hopf_eq5(rx, ry, rz, nix, niy, niz, njx, njy, njz, radius):
    r"""Eq. 5 of the paper for displacement r = r_j - r_i and unit normals n_i, n_j.

    Eq. 5 with :math:`k = n_i \times n_j`, :math:`c = n_i \cdot n_j`, :math:`s = (n_j \cdot r)/k^2`,
    :math:`b = s (c n_i - n_j)`: linked iff :math:`(R^2 - b^2)(k \cdot r)^2 > k^2 (r^2/2 + b \cdot r)^2`.
    For unit normals :math:`|c n_i - n_j|^2 = 1 - c^2 = k^2`, so with :math:`d_i = n_i \cdot r`,
    :math:`d_j = n_j \cdot r`: :math:`b^2 = d_j^2/k^2` and :math:`b \cdot r = d_j (c d_i - d_j)/k^2`;
    multiplied by :math:`k^2 > 0` the test reads

    .. math:: (R^2 k^2 - d_j^2)(k \cdot r)^2 > \left(\tfrac12 r^2 k^2 + d_j (c d_i - d_j)\right)^2,

    the form computed here: no division (issue 21: -9 % of the ring link pass), the same result
    but for pairs within rounding of the boundary (``tests/test_geometry.py`` checks it against the
    form with the division and against the chord-interleaving test :func:`hopf_chords`)."""
    kx = niy * njz - niz * njy
    ky = niz * njx - nix * njz
    kz = nix * njy - niy * njx
    k2 = kx * kx + ky * ky + kz * kz
    if not (k2 > PARALLEL_EPS):
        return False
    c = nix * njx + niy * njy + niz * njz
    di = nix * rx + niy * ry + niz * rz
    dj = njx * rx + njy * ry + njz * rz
    kr = kx * rx + ky * ry + kz * rz
    r2 = rx * rx + ry * ry + rz * rz
    t = 0.5 * r2 * k2 + dj * (c * di - dj)
    return (radius * radius * k2 - dj * dj) * kr * kr > t * t


@numba.njit(cache=True, inline="always")
def _chords(rx, ry, rz, nix, niy, niz, njx, njy, njz, ri, rj):
    """Chord half-lengths (squared) of disks i, j on the common line, and the midpoint offset.

    Returns (ok, hi2, hj2, dt) with dt = (r_j - r_i).k_hat; ok is False for parallel normals.
    """
    kx = niy * njz - niz * njy
    ky = niz * njx - nix * njz
    kz = nix * njy - niy * njx
    k2 = kx * kx + ky * ky + kz * kz
    if not (k2 > PARALLEL_EPS):
        return False, 0.0, 0.0, 0.0
    di = nix * rx + niy * ry + niz * rz  # signed distance of centre j from plane i
    dj = njx * rx + njy * ry + njz * rz  # signed distance of centre i from plane j (sign flipped)
    hi2 = ri * ri - dj * dj / k2
    hj2 = rj * rj - di * di / k2
    dt = (kx * rx + ky * ry + kz * rz) / np.sqrt(k2)
    return True, hi2, hj2, dt


@numba.njit(cache=True, inline="always")
def hopf_chords(rx, ry, rz, nix, niy, niz, njx, njy, njz, ri, rj):
    """Hopf link of circles of radii ri, rj by the chord-interleaving criterion."""
    ok, hi2, hj2, dt = _chords(rx, ry, rz, nix, niy, niz, njx, njy, njz, ri, rj)
    if not ok or hi2 <= 0.0 or hj2 <= 0.0:
        return False
    hi = np.sqrt(hi2)
    hj = np.sqrt(hj2)
    adt = abs(dt)
    return abs(hi - hj) < adt and adt < hi + hj


@numba.njit(cache=True, inline="always")
def disks_intersect(rx, ry, rz, nix, niy, niz, njx, njy, njz, ri, rj):
    """Intersection of two infinitely thin solid disks of radii ri, rj."""
    ok, hi2, hj2, dt = _chords(rx, ry, rz, nix, niy, niz, njx, njy, njz, ri, rj)
    if not ok or hi2 <= 0.0 or hj2 <= 0.0:
        return False
    return abs(dt) < np.sqrt(hi2) + np.sqrt(hj2)


@numba.njit(cache=True)
def _pairwise_kernel(r, ni, nj, ri, rj, kind, out):
    for p in range(r.shape[0]):
        if kind == 0:
            out[p] = hopf_eq5(r[p, 0], r[p, 1], r[p, 2], ni[p, 0], ni[p, 1], ni[p, 2],
                              nj[p, 0], nj[p, 1], nj[p, 2], ri[p])
        elif kind == 1:
            out[p] = hopf_chords(r[p, 0], r[p, 1], r[p, 2], ni[p, 0], ni[p, 1], ni[p, 2],
                                 nj[p, 0], nj[p, 1], nj[p, 2], ri[p], rj[p])
        else:
            out[p] = disks_intersect(r[p, 0], r[p, 1], r[p, 2], ni[p, 0], ni[p, 1], ni[p, 2],
                                     nj[p, 0], nj[p, 1], nj[p, 2], ri[p], rj[p])


def _pairwise(kind, ci, ni, cj, nj, ri, rj, box):
    ci = np.atleast_2d(np.asarray(ci, dtype=np.float64))
    cj = np.atleast_2d(np.asarray(cj, dtype=np.float64))
    ni = _unit(np.atleast_2d(np.asarray(ni, dtype=np.float64)))
    nj = _unit(np.atleast_2d(np.asarray(nj, dtype=np.float64)))
    ci, cj, ni, nj = np.broadcast_arrays(ci, cj, ni, nj)
    r = cj - ci
    if box is not None:
        r = box.minimum_image(r)
    n = r.shape[0]
    ri = np.broadcast_to(np.asarray(ri, dtype=np.float64), (n,)).copy()
    rj = np.broadcast_to(np.asarray(rj, dtype=np.float64), (n,)).copy()
    out = np.empty(n, dtype=np.bool_)
    _pairwise_kernel(np.ascontiguousarray(r), np.ascontiguousarray(ni), np.ascontiguousarray(nj), ri, rj, kind, out)
    return out


def _unit(n: np.ndarray) -> np.ndarray:
    norm = np.linalg.norm(n, axis=-1, keepdims=True)
    if np.any(norm == 0) or not np.all(np.isfinite(norm)):
        raise ValueError("normals must be finite and non-zero")
    return n / norm


def is_hopf_linked(ci, ni, cj, nj, *, radius: float = 0.5, box: Box | None = None) -> np.ndarray:
    """Eq. 5 of the paper, vectorised over pairs: do rings (ci, ni) and (cj, nj) form a Hopf link?

    Centres ``(..., 3)``, normals ``(..., 3)`` (normalised here), common ``radius`` = D/2.
    With a periodic ``box`` the minimum image of r_j - r_i is used.  Returns a bool array.
    """
    return _pairwise(0, ci, ni, cj, nj, radius, radius, box)


def are_rings_linked(ci, ni, cj, nj, *, radius_i=0.5, radius_j=0.5, box: Box | None = None) -> np.ndarray:
    """Hopf link by the chord-interleaving criterion (module docstring); radii may differ."""
    return _pairwise(1, ci, ni, cj, nj, radius_i, radius_j, box)


def are_disks_intersecting(ci, ni, cj, nj, *, radius_i=0.5, radius_j=0.5, box: Box | None = None) -> np.ndarray:
    """Do two infinitely thin solid disks intersect?  Radii may differ."""
    return _pairwise(2, ci, ni, cj, nj, radius_i, radius_j, box)


# ---------------------------------------------------------------------------------------
# Circles through points: ring centre and normal of a C-particle
# ---------------------------------------------------------------------------------------

def circle_through_points(p1, p2, p3) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Circle through three points (vectorised over leading axes).

    Returns ``(centre, unit_normal, radius)``.  For a rigid C-particle the first, middle and
    last sphere of its chain lie exactly on the centreline circle.  Collinear points raise.
    """
    p1, p2, p3 = (np.asarray(p, dtype=np.float64) for p in (p1, p2, p3))
    a = p1 - p3
    b = p2 - p3
    axb = np.cross(a, b)
    den = 2.0 * np.sum(axb * axb, axis=-1)
    if np.any(den <= 1e-300):
        raise ValueError("circle_through_points: the three points are collinear")
    a2 = np.sum(a * a, axis=-1)[..., None]
    b2 = np.sum(b * b, axis=-1)[..., None]
    centre = p3 + np.cross(a2 * b - b2 * a, axb) / den[..., None]
    normal = axb / np.linalg.norm(axb, axis=-1, keepdims=True)
    radius = np.linalg.norm(p1 - centre, axis=-1)
    return centre, normal, radius


def fit_circle(points) -> tuple[np.ndarray, np.ndarray, float]:
    """Least-squares circle through ``points`` ``(m, 3)``, m >= 3 (e.g. a C-particle centreline).

    The plane comes from the smallest principal axis of the centred points, the circle from
    the algebraic (Kåsa) fit in that plane.  Returns ``(centre, unit_normal, radius)``.
    """
    pts = np.asarray(points, dtype=np.float64)
    if pts.ndim != 2 or pts.shape[1] != 3 or pts.shape[0] < 3:
        raise ValueError(f"fit_circle needs an (m >= 3, 3) array, got shape {pts.shape}")
    mean = pts.mean(axis=0)
    q = pts - mean
    _, _, vt = np.linalg.svd(q, full_matrices=False)
    e1, e2, normal = vt[0], vt[1], vt[2]
    u, v = q @ e1, q @ e2
    a = np.column_stack([u, v, np.ones_like(u)])
    rhs = u * u + v * v
    sol, *_ = np.linalg.lstsq(a, rhs, rcond=None)
    cu, cv = sol[0] / 2.0, sol[1] / 2.0
    radius = float(np.sqrt(sol[2] + cu * cu + cv * cv))
    centre = mean + cu * e1 + cv * e2
    return centre, normal / np.linalg.norm(normal), radius


def validate_configuration(positions, normals=None, radii=None) -> tuple[np.ndarray, np.ndarray | None, np.ndarray | None]:
    """Check and normalise a configuration; raise ``ValueError`` naming the first bad row.

    Normals that are not unit length are normalised (documented behaviour); zero-length,
    NaN or infinite entries are errors, as are non-positive radii.
    """
    pos = np.ascontiguousarray(positions, dtype=np.float64)
    if pos.ndim != 2 or pos.shape[1] != 3:
        raise ValueError(f"positions must have shape (n, 3), got {pos.shape}")
    if pos.shape[0] == 0:
        raise ValueError("the configuration is empty (no particles)")
    bad = ~np.isfinite(pos).all(axis=1)
    if bad.any():
        raise ValueError(f"non-finite coordinate in row {int(np.argmax(bad))}: {pos[np.argmax(bad)].tolist()}")
    nrm = None
    if normals is not None:
        nrm = np.array(normals, dtype=np.float64, copy=True)
        if nrm.shape != pos.shape:
            raise ValueError(f"normals must have shape {pos.shape}, got {nrm.shape}")
        bad = ~np.isfinite(nrm).all(axis=1)
        if bad.any():
            raise ValueError(f"non-finite normal in row {int(np.argmax(bad))}")
        norm = np.linalg.norm(nrm, axis=1)
        bad = norm == 0
        if bad.any():
            raise ValueError(f"zero-length normal in row {int(np.argmax(bad))}")
        nrm /= norm[:, None]
    rad = None
    if radii is not None:
        rad = np.ascontiguousarray(np.broadcast_to(np.asarray(radii, dtype=np.float64), (pos.shape[0],)))
        bad = ~(np.isfinite(rad) & (rad > 0))
        if bad.any():
            raise ValueError(f"radius must be finite and > 0, row {int(np.argmax(bad))} has {rad[np.argmax(bad)]}")
    return pos, nrm, rad


# ---------------------------------------------------------------------------------------
# Open C-particles (arcs): geometry and the arc-aware link criteria
# ---------------------------------------------------------------------------------------
#
# An open C-particle *i* is its centreline circle (centre r_i, unit normal n_i, radius R = D/2)
# with a gap: the arc leaves free the points of the circle at angle |phi| < theta/2 from the
# opening direction u_i (a unit vector in the ring plane, u_i . n_i = 0, pointing from the ring
# centre to the middle of the gap).  theta is the DEM templates' opening angle (dem/particles.py):
# the angle between the surfaces of the two end spheres along the centreline, so along the
# centreline the material occupies theta/2 <= |phi| <= pi.
#
# Criterion (a), "thin arcs": the circles form a Hopf link (Eq. 5) AND the point p where circle i
# pierces disk j lies on the material of i AND the point q where circle j pierces disk i lies on
# the material of j.  On the common line L of the two planes (direction k = n_i x n_j, origin at
# the foot x_0 = (n_j . r / |k|^2)(n_j - (n_i . n_j) n_i) relative to r_i) the chord of disk i is
# [-h_i, h_i] and that of disk j is [t - h_j, t + h_j], t = r . k_hat; for a Hopf link exactly one
# end of each chord lies inside the other chord: p = x_0 + s h_i k_hat and q = x_0 + (t - s h_j)
# k_hat with s = sign(t).  p is on the material of i iff cos phi_p = p . u_i / R <= cos(alpha_i).
#
# Criterion (b), "arcs of thickness d": as (a), but a point of the gap counts as open only where
# a wire of thickness d centred on the centreline passes without overlapping the end spheres:
# the end spheres' centres sit at theta/2 + asin(d/D) from u (touching spheres, pitch
# 2 asin(d/D)), so the open half-angle is alpha = theta/2 - asin(d/D), and a gap narrower than
# the wire (theta <= 2 asin(d/D)) closes: (b) is then the Hopf link.  Both criteria take the
# half-angle alpha per particle as cos(alpha); cos(alpha) >= 1 (alpha = 0) skips the gap test,
# so theta = 0 gives exactly the links of Eq. 5.

#: the criteria of :func:`gap_half_angle`: Hopf link of the full circles, thin arcs, thick arcs.
ARC_CRITERIA = ("hopf", "a", "b")

#: d/D of the paper's C-particles (D = 8.8 d in the DEM, 9 mm / 1 mm in the experiment is 9).
PAPER_THICKNESS_RATIO = 1.0 / 8.8


def check_opening_angle(theta) -> float:
    """The opening angle ``theta`` in degrees as a float, refused outside [0, 180)."""
    try:
        t = float(theta)
    except (TypeError, ValueError):
        raise ValueError(f"opening angle theta must be a number of degrees in [0, 180), got {theta!r}") from None
    if not (np.isfinite(t) and 0.0 <= t < 180.0):
        raise ValueError(f"opening angle theta must be in [0, 180) degrees, got {theta!r}")
    return t


def gap_half_angle(theta, criterion: str = "a", *, thickness_ratio: float = PAPER_THICKNESS_RATIO) -> np.ndarray:
    r"""Half-angle :math:`\alpha` (radians) of the part of the gap a linked circle may not pierce.

    Parameters
    ----------
    theta : float or array
        Opening angle in degrees, :math:`0 \le \theta < 180` (the DEM templates' convention).
    criterion : {"hopf", "a", "b"}
        ``hopf``: :math:`\alpha = 0` (closed rings, Eq. 5); ``a``: :math:`\alpha = \theta/2`;
        ``b``: :math:`\alpha = \max(0, \theta/2 - \arcsin(d/D))`.
    thickness_ratio : float
        d/D for criterion ``b`` (default 1/8.8, the paper's DEM particles), in [0, 1).

    Returns
    -------
    ndarray
        :math:`\alpha` in radians, the shape of ``theta``.

    Examples
    --------
    >>> float(np.degrees(gap_half_angle(20.0, "a"))), round(float(np.degrees(gap_half_angle(20.0, "b"))), 3)
    (10.0, 3.475)
    """
    if criterion not in ARC_CRITERIA:
        raise ValueError(f"unknown arc criterion {criterion!r}; choose one of {', '.join(ARC_CRITERIA)}")
    t = np.asarray(theta, dtype=np.float64)
    bad = ~(np.isfinite(t) & (t >= 0.0) & (t < 180.0))
    if bad.any():
        where = f" in row {int(np.argmax(bad.ravel()))}" if t.ndim else ""
        raise ValueError(f"opening angle theta must be in [0, 180) degrees, got {float(t[bad].ravel()[0])!r}{where}")
    ratio = float(thickness_ratio)
    if not (np.isfinite(ratio) and 0.0 <= ratio < 1.0):
        raise ValueError(f"thickness ratio d/D must be in [0, 1), got {thickness_ratio!r}")
    if criterion == "hopf":
        return np.zeros_like(t)
    half = np.radians(t) / 2.0
    if criterion == "a":
        return half
    return np.maximum(0.0, half - np.arcsin(ratio))


def gap_cosines(alpha) -> np.ndarray:
    """cos(alpha), with exactly 1.0 where alpha == 0 (no gap: the kernels then skip the gap test)."""
    a = np.asarray(alpha, dtype=np.float64)
    return np.where(a > 0.0, np.cos(a), 1.0)


def in_plane_basis(normals) -> tuple[np.ndarray, np.ndarray]:
    """Two unit vectors ``e1, e2`` (each ``(n, 3)``) spanning the plane of each unit normal, right-handed
    (e1 x e2 = n): e1 is n x a normalised, with a the coordinate axis least aligned with n."""
    n = np.atleast_2d(np.asarray(normals, dtype=np.float64))
    axis = np.zeros_like(n)
    axis[np.arange(len(n)), np.argmin(np.abs(n), axis=1)] = 1.0
    e1 = np.cross(n, axis)
    e1 /= np.linalg.norm(e1, axis=1, keepdims=True)
    e2 = np.cross(n, e1)
    return e1, e2


def random_openings(normals, *, rng: np.random.Generator) -> np.ndarray:
    """Opening directions uniform on the circle of directions in each ring plane, ``(n, 3)``:
    :math:`\\hat{\\mathbf u} = \\cos\\psi\\,\\mathbf e_1 + \\sin\\psi\\,\\mathbf e_2`, :math:`\\psi = 2\\pi x`
    (one uniform draw per particle, taken after the normals)."""
    e1, e2 = in_plane_basis(normals)
    psi = 2.0 * np.pi * rng.random(len(e1))
    return np.cos(psi)[:, None] * e1 + np.sin(psi)[:, None] * e2


#: an opening direction whose component in the ring plane is shorter than this (relative) is refused.
OPENING_PARALLEL_TOL = 1e-6


def project_openings(normals, openings) -> tuple[np.ndarray, int]:
    """Opening directions projected onto each ring plane and normalised.

    ``normals`` must be unit (see :func:`validate_configuration`).  Returns the unit opening
    directions and the number of rows that were not already in the plane (|u . n| > 1e-9 |u|).
    Raises ``ValueError`` naming the first row that is not finite, zero, or parallel to its
    normal (in-plane part below 1e-6 of its length).
    """
    n = np.atleast_2d(np.asarray(normals, dtype=np.float64))
    u = np.array(np.atleast_2d(openings), dtype=np.float64, copy=True)
    if u.shape != n.shape:
        raise ValueError(f"opening directions must have shape {n.shape}, got {u.shape}")
    bad = ~np.isfinite(u).all(axis=1)
    if bad.any():
        raise ValueError(f"non-finite opening direction in row {int(np.argmax(bad))}: {u[np.argmax(bad)].tolist()}")
    norm = np.linalg.norm(u, axis=1)
    along = np.einsum("ij,ij->i", u, n)
    u -= along[:, None] * n
    inplane = np.linalg.norm(u, axis=1)
    bad = ~(inplane > OPENING_PARALLEL_TOL * norm)
    if bad.any():
        r = int(np.argmax(bad))
        what = "zero" if norm[r] == 0 else "parallel to its ring normal"
        raise ValueError(f"opening direction in row {r} is {what}: {np.asarray(openings, dtype=float)[r].tolist()}")
    moved = int(np.count_nonzero(np.abs(along) > 1e-9 * norm))
    return u / inplane[:, None], moved


@dataclass(frozen=True)
class OpenCParticle:
    """An open C-particle as the arc-aware criteria see it.

    Attributes
    ----------
    centre : (3,) array
        Centre of the centreline circle (the ring centre).
    normal : (3,) array
        Unit normal of the ring plane.
    opening : (3,) array
        Unit vector in the ring plane from the centre to the middle of the gap.
    diameter : float
        Centreline diameter D (radius D/2).
    theta : float
        Opening angle in degrees: the gap between the end spheres' surfaces along the centreline.
    thickness : float
        Wire thickness d (the DEM's sphere diameter).
    """

    centre: np.ndarray
    normal: np.ndarray
    opening: np.ndarray
    diameter: float = 1.0
    theta: float = 0.0
    thickness: float = 0.0

    def __post_init__(self):
        c = np.asarray(self.centre, dtype=np.float64).reshape(3)
        n = np.asarray(self.normal, dtype=np.float64).reshape(3)
        if not (np.isfinite(c).all() and np.isfinite(n).all() and np.linalg.norm(n) > 0):
            raise ValueError(f"a C-particle needs a finite centre and a non-zero normal, got {c.tolist()}, {n.tolist()}")
        n = n / np.linalg.norm(n)
        u, _ = project_openings(n[None], np.asarray(self.opening, dtype=np.float64).reshape(1, 3))
        if not (np.isfinite(self.diameter) and self.diameter > 0):
            raise ValueError(f"centreline diameter D must be > 0, got {self.diameter!r}")
        if not (np.isfinite(self.thickness) and 0 <= self.thickness < self.diameter):
            raise ValueError(f"thickness d must be in [0, D), got {self.thickness!r}")
        object.__setattr__(self, "centre", c)
        object.__setattr__(self, "normal", n)
        object.__setattr__(self, "opening", u[0])
        object.__setattr__(self, "theta", check_opening_angle(self.theta))
        object.__setattr__(self, "diameter", float(self.diameter))
        object.__setattr__(self, "thickness", float(self.thickness))

    @property
    def radius(self) -> float:
        """R = D/2."""
        return 0.5 * self.diameter

    def centreline(self, num: int = 200, *, material_only: bool = True) -> np.ndarray:
        """``(num, 3)`` points of the centreline, from one gap edge round to the other (or the full circle)."""
        a = np.radians(self.theta) / 2.0 if material_only else 0.0
        phi = np.linspace(a, 2.0 * np.pi - a, int(num))
        v = np.cross(self.normal, self.opening)
        return self.centre + self.radius * (np.cos(phi)[:, None] * self.opening + np.sin(phi)[:, None] * v)

    def is_on_material(self, point, criterion: str = "a") -> bool:
        """Is ``point`` (projected on the ring plane) at an angle from the opening direction outside
        the criterion's open half-angle (:func:`gap_half_angle`)?"""
        ratio = self.thickness / self.diameter
        c_alpha = float(gap_cosines(gap_half_angle(self.theta, criterion, thickness_ratio=ratio)))
        p = np.asarray(point, dtype=np.float64) - self.centre
        p = p - np.dot(p, self.normal) * self.normal
        cos_phi = np.dot(p, self.opening) / np.linalg.norm(p)
        return bool(c_alpha >= 1.0 or cos_phi <= c_alpha)


@numba.njit(cache=True, inline="always")
def arc_link(rx, ry, rz, nix, niy, niz, njx, njy, njz, uix, uiy, uiz, ujx, ujy, ujz, radius, ca_i, ca_j):
    """Arc-aware link of two open C-particles of a common radius (module section "Open C-particles").

    r = r_j - r_i; n unit normals; u unit opening directions (in the ring planes); ca = cos(alpha)
    of each particle's open half-angle, >= 1 for none.  Eq. 5 first, so with no gaps the result
    is exactly :func:`hopf_eq5`'s."""
    if not hopf_eq5(rx, ry, rz, nix, niy, niz, njx, njy, njz, radius):
        return False
    if ca_i >= 1.0 and ca_j >= 1.0:
        return True
    kx = niy * njz - niz * njy
    ky = niz * njx - nix * njz
    kz = nix * njy - niy * njx
    k2 = kx * kx + ky * ky + kz * kz
    kn = np.sqrt(k2)
    khx = kx / kn
    khy = ky / kn
    khz = kz / kn
    c = nix * njx + niy * njy + niz * njz
    di = nix * rx + niy * ry + niz * rz
    dj = njx * rx + njy * ry + njz * rz
    f = dj / k2
    x0x = f * (njx - c * nix)
    x0y = f * (njy - c * niy)
    x0z = f * (njz - c * niz)
    r2 = radius * radius
    hi2 = r2 - dj * dj / k2
    hj2 = r2 - di * di / k2
    hi = np.sqrt(hi2) if hi2 > 0.0 else 0.0
    hj = np.sqrt(hj2) if hj2 > 0.0 else 0.0
    t = khx * rx + khy * ry + khz * rz
    s = 1.0 if t >= 0.0 else -1.0
    if ca_i < 1.0:
        tp = s * hi  # p = x0 + tp k_hat, on circle i, inside disk j
        cos_i = (x0x * uix + x0y * uiy + x0z * uiz + tp * (khx * uix + khy * uiy + khz * uiz)) / radius
        if cos_i > ca_i:
            return False
    if ca_j < 1.0:
        tq = t - s * hj  # q = x0 + tq k_hat, on circle j, inside disk i
        cos_j = ((x0x - rx) * ujx + (x0y - ry) * ujy + (x0z - rz) * ujz
                 + tq * (khx * ujx + khy * ujy + khz * ujz)) / radius
        if cos_j > ca_j:
            return False
    return True


@numba.njit(cache=True)
def _arc_pairwise_kernel(r, ni, nj, ui, uj, radius, cai, caj, out):
    for p in range(r.shape[0]):
        out[p] = arc_link(r[p, 0], r[p, 1], r[p, 2], ni[p, 0], ni[p, 1], ni[p, 2], nj[p, 0], nj[p, 1], nj[p, 2],
                          ui[p, 0], ui[p, 1], ui[p, 2], uj[p, 0], uj[p, 1], uj[p, 2], radius, cai[p], caj[p])


def are_arcs_linked(ci, ni, ui, cj, nj, uj, *, gap_cos_i, gap_cos_j=None, radius: float = 0.5,
                    box: Box | None = None) -> np.ndarray:
    """The compiled arc-aware link test, vectorised over pairs (``(..., 3)`` arrays, broadcast).

    ``gap_cos_i``, ``gap_cos_j``: cos(alpha) of each particle's open half-angle (:func:`gap_cosines`
    of :func:`gap_half_angle`; j defaults to i's).  Normals are normalised here; opening
    directions must be unit and in their planes (:func:`project_openings`).
    """
    ci = np.atleast_2d(np.asarray(ci, dtype=np.float64))
    cj = np.atleast_2d(np.asarray(cj, dtype=np.float64))
    ni = _unit(np.atleast_2d(np.asarray(ni, dtype=np.float64)))
    nj = _unit(np.atleast_2d(np.asarray(nj, dtype=np.float64)))
    ui = np.atleast_2d(np.asarray(ui, dtype=np.float64))
    uj = np.atleast_2d(np.asarray(uj, dtype=np.float64))
    ci, cj, ni, nj, ui, uj = np.broadcast_arrays(ci, cj, ni, nj, ui, uj)
    r = cj - ci
    if box is not None:
        r = box.minimum_image(r)
    m = r.shape[0]
    cai = np.broadcast_to(np.asarray(gap_cos_i, dtype=np.float64), (m,)).copy()
    caj = cai if gap_cos_j is None else np.broadcast_to(np.asarray(gap_cos_j, dtype=np.float64), (m,)).copy()
    out = np.empty(m, dtype=np.bool_)
    _arc_pairwise_kernel(*(np.ascontiguousarray(a) for a in (r, ni, nj, ui, uj)), float(radius), cai, caj, out)
    return out


def _piercing_angles(ci, ni, ui, cj, nj, radius):
    """Circle i against disk j, in plain numpy: the number of points where circle i pierces disk j,
    and cos(phi) (angle from u_i) of the first such point (nan if none)."""
    vi = np.cross(ni, ui)
    a = np.einsum("ij,ij->i", nj, ui)
    b = np.einsum("ij,ij->i", nj, vi)
    d = np.einsum("ij,ij->i", nj, cj - ci) / radius
    rho = np.hypot(a, b)
    with np.errstate(invalid="ignore", divide="ignore"):
        half = np.arccos(np.clip(d / rho, -1.0, 1.0))
    meets = rho > np.abs(d)  # circle i crosses plane j at two points
    base = np.arctan2(b, a)
    count = np.zeros(len(ci), dtype=np.int64)
    first = np.full(len(ci), np.nan)
    for sign in (1.0, -1.0):
        phi = base + sign * half
        x = ci + radius * (np.cos(phi)[:, None] * ui + np.sin(phi)[:, None] * vi)
        inside = meets & (np.einsum("ij,ij->i", x - cj, x - cj) < radius * radius)
        first = np.where(inside & np.isnan(first), np.cos(phi), first)
        count += inside
    return count, first


def are_arcs_linked_reference(ci, ni, ui, cj, nj, uj, *, gap_cos_i, gap_cos_j=None, radius: float = 0.5,
                              box: Box | None = None) -> np.ndarray:
    """Independent pure-numpy reference of :func:`are_arcs_linked` (for tests; ``(m, 3)`` arrays).

    Circle i is parametrised from its opening direction, :math:`\\mathbf x(\\phi) = \\mathbf r_i +
    R(\\cos\\phi\\,\\hat{\\mathbf u}_i + \\sin\\phi\\,\\hat{\\mathbf n}_i\\times\\hat{\\mathbf u}_i)`; its
    two crossings of plane j are solved for :math:`\\phi` in closed form and kept if inside disk j.
    Linked iff circle i pierces disk j exactly once and circle j disk i exactly once (the Hopf
    link), and each piercing angle satisfies :math:`\\cos\\phi \\le \\cos\\alpha` (or has no gap).
    """
    ci, ni, ui, cj, nj, uj = (np.atleast_2d(np.asarray(x, dtype=np.float64)) for x in (ci, ni, ui, cj, nj, uj))
    ni = _unit(ni)
    nj = _unit(nj)
    ci, cj, ni, nj, ui, uj = np.broadcast_arrays(ci, cj, ni, nj, ui, uj)
    r = cj - ci
    if box is not None:
        r = box.minimum_image(r)
    zero = np.zeros_like(r)
    m = len(r)
    cai = np.broadcast_to(np.asarray(gap_cos_i, dtype=np.float64), (m,))
    caj = cai if gap_cos_j is None else np.broadcast_to(np.asarray(gap_cos_j, dtype=np.float64), (m,))
    count_i, cos_i = _piercing_angles(zero, ni, ui, r, nj, radius)
    count_j, cos_j = _piercing_angles(r, nj, uj, zero, ni, radius)
    hopf = (count_i == 1) & (count_j == 1)
    with np.errstate(invalid="ignore"):
        ok_i = (cai >= 1.0) | (cos_i <= cai)
        ok_j = (caj >= 1.0) | (cos_j <= caj)
    return hopf & ok_i & ok_j
