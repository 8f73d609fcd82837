r"""C-particle templates: rigid chains of touching spheres on a circular arc.

A C-particle (Kim, Wu & Han, Methods "Discrete element method (DEM) simulation") is a chain of
``m`` identical spheres of diameter ``d`` whose centres lie on a circle of diameter ``D`` (the
centreline diameter, ``D = 8.8 d`` in the paper), leaving an opening of angle ``theta``.

Convention for the opening angle.  The ``m`` sphere centres sit at the angles

.. math:: \phi_k = \tfrac{1}{2}(\theta + \Delta\phi) + k\,\Delta\phi, \qquad
          \Delta\phi = \frac{2\pi - \theta}{m}, \quad k = 0, \dots, m-1,

so each sphere owns one angular pitch :math:`\Delta\phi` of the circle and the opening is what
the chain leaves free: :math:`\theta = 2\pi - m\,\Delta\phi`, the angle between the surfaces of
the two end spheres measured along the centreline (to the accuracy that the chord of one pitch
equals ``d``).  With this convention the paper's table (Supplementary Table S1)

=========  ==  ==  ==  ==  ==  ==  ===  ===  ===  ===
theta/deg  20  33  46  59  72  98  112  125  138  151
spheres    26  25  24  23  22  20  19   18   17   16
=========  ==  ==  ==  ==  ==  ==  ===  ===  ===  ===

gives neighbouring spheres whose centre distance :math:`D\sin(\Delta\phi/2)` is ``d`` to within
0.4 %: they touch (a gap below 0.004 d; the spheres of one body never interact with each other).

The body frame: the arc lies in the xy plane, the ring centre (the centre of the centreline
circle) at the origin, the opening centred on the +x axis, the ring normal along +z.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..geometry import circle_through_points, project_openings

__all__ = ["PAPER_SPHERE_COUNTS", "CParticle", "build_c_particle", "default_num_spheres",
           "ring_frames", "opening_directions"]

#: opening angle (degrees) -> number of spheres, from the paper's Methods / Table S1.
PAPER_SPHERE_COUNTS: dict[float, int] = {20.0: 26, 33.0: 25, 46.0: 24, 59.0: 23, 72.0: 22,
                                         98.0: 20, 112.0: 19, 125.0: 18, 138.0: 17, 151.0: 16}

#: relative tolerance on the centre distance of neighbouring spheres (touching = d).
TOUCH_TOLERANCE = 0.02


def _touching_pitch(sphere_diameter: float, ring_diameter: float) -> float:
    """Angular pitch (radians) at which neighbouring spheres on the centreline touch."""
    return 2.0 * np.arcsin(sphere_diameter / ring_diameter)


def default_num_spheres(theta: float, *, sphere_diameter: float = 1.0, ring_diameter: float = 8.8) -> int:
    """The paper's sphere count for a tabulated ``theta`` (degrees) at D = 8.8 d, else the count of
    touching spheres that leaves the opening closest to ``theta``."""
    if np.isclose(ring_diameter / sphere_diameter, 8.8):
        for t, m in PAPER_SPHERE_COUNTS.items():
            if abs(theta - t) < 1e-9:
                return m
    pitch = np.degrees(_touching_pitch(sphere_diameter, ring_diameter))
    return max(3, int(round((360.0 - theta) / pitch)))


@dataclass(frozen=True)
class CParticle:
    """One C-particle template (body frame, see module docstring).

    Attributes
    ----------
    theta : float
        Opening angle in degrees, 0 < theta < 180.
    num_spheres : int
        Spheres in the chain, m.
    sphere_diameter : float
        d (the length unit of the DEM; 1 mm in the paper's units).
    ring_diameter : float
        Centreline diameter D (8.8 d in the paper).
    positions : (m, 3) float array
        Sphere centres in the body frame, in chain order.
    """

    theta: float
    num_spheres: int
    sphere_diameter: float
    ring_diameter: float
    positions: np.ndarray

    @property
    def ring_radius(self) -> float:
        """R = D/2, the radius of the centreline circle (the ring of the Hopf-link test)."""
        return 0.5 * self.ring_diameter

    @property
    def pitch(self) -> float:
        """Angular pitch between neighbouring sphere centres (radians)."""
        return (2.0 * np.pi - np.radians(self.theta)) / self.num_spheres

    @property
    def neighbour_distance(self) -> float:
        """Centre distance of neighbouring spheres, D sin(pitch/2) (= d when they touch)."""
        return float(self.ring_diameter * np.sin(0.5 * self.pitch))

    @property
    def centre_of_mass(self) -> np.ndarray:
        """Centre of mass in the body frame (on the -x axis, away from the opening)."""
        return self.positions.mean(axis=0)

    @property
    def sphere_volume(self) -> float:
        """Total solid volume m pi d^3 / 6 (spheres do not overlap)."""
        return float(self.num_spheres * np.pi * self.sphere_diameter ** 3 / 6.0)

    @property
    def bounding_radius(self) -> float:
        """Radius of the smallest sphere about the ring centre that holds the particle, R + d/2."""
        return self.ring_radius + 0.5 * self.sphere_diameter

    @property
    def ring_indices(self) -> tuple[int, int, int]:
        """The first, middle and last sphere: the circle through them is the centreline."""
        m = self.num_spheres
        return 0, m // 2, m - 1


def build_c_particle(theta: float, num_spheres: int | None = None, *, sphere_diameter: float = 1.0,
                     ring_diameter: float = 8.8) -> CParticle:
    """Build the template of a C-particle of opening angle ``theta`` (degrees).

    ``num_spheres`` defaults to the paper's count (see :data:`PAPER_SPHERE_COUNTS`) or, off the
    table, to the touching count closest to ``theta``.  Raises ``ValueError`` if theta is not in
    (0, 180), if the spheres would not touch their neighbours (centre distance more than 2 % off
    ``d``: the count does not close the arc sensibly), or if fewer than 3 spheres result.
    """
    theta = float(theta)
    if not np.isfinite(theta) or not (0.0 < theta < 180.0):
        raise ValueError(f"opening angle theta must be in (0, 180) degrees, got {theta}")
    d, big_d = float(sphere_diameter), float(ring_diameter)
    if not (np.isfinite(d) and d > 0):
        raise ValueError(f"sphere diameter d must be > 0, got {sphere_diameter}")
    if not (np.isfinite(big_d) and big_d > 2 * d):
        raise ValueError(f"ring diameter D must be > 2 d, got D = {ring_diameter}, d = {sphere_diameter}")
    m = default_num_spheres(theta, sphere_diameter=d, ring_diameter=big_d) if num_spheres is None else num_spheres
    if int(m) != m or m < 3:
        raise ValueError(f"a C-particle needs an integer number of spheres >= 3, got {num_spheres}")
    m = int(m)
    pitch = (2.0 * np.pi - np.radians(theta)) / m
    spacing = big_d * np.sin(0.5 * pitch)
    if abs(spacing / d - 1.0) > TOUCH_TOLERANCE:
        best = default_num_spheres(theta, sphere_diameter=d, ring_diameter=big_d)
        raise ValueError(
            f"{m} spheres of diameter {d} do not close an arc of diameter {big_d} with opening {theta} deg: "
            f"neighbouring centres would be {spacing:.3f} apart instead of touching at {d} "
            f"(tolerance {TOUCH_TOLERANCE:.0%}); use {best} spheres")
    phi = 0.5 * (np.radians(theta) + pitch) + pitch * np.arange(m)
    r = 0.5 * big_d
    pos = np.column_stack([r * np.cos(phi), r * np.sin(phi), np.zeros(m)])
    return CParticle(theta=theta, num_spheres=m, sphere_diameter=d, ring_diameter=big_d, positions=pos)


def ring_frames(sphere_positions, template: CParticle) -> tuple[np.ndarray, np.ndarray]:
    """Ring centres and unit normals of many C-particles from their sphere positions.

    Parameters
    ----------
    sphere_positions : (n, m, 3) float array
        Sphere centres of n particles, in template (chain) order.
    template : CParticle

    Returns
    -------
    centres, normals : (n, 3) float arrays
        The circle through the first, middle and last sphere (exact for a rigid arc); the normal
        is oriented like the template's +z (right-handed along the chain).
    """
    x = np.asarray(sphere_positions, dtype=np.float64)
    if x.ndim != 3 or x.shape[1:] != (template.num_spheres, 3):
        raise ValueError(f"sphere positions must have shape (n, {template.num_spheres}, 3), got {x.shape}")
    a, b, c = template.ring_indices
    # circle_through_points orients the normal along (p1 - p3) x (p2 - p3); with p1 = first,
    # p2 = middle, p3 = last that is the body frame's +z.
    centre, normal, _ = circle_through_points(x[:, a], x[:, b], x[:, c])
    return centre, normal


def opening_directions(centres, normals, centres_of_mass) -> np.ndarray:
    """Unit opening directions (ring plane, centre -> middle of the gap) of rigid C-particles.

    The spheres fill the arc except the gap, so the centre of mass is displaced from the ring
    centre away from the gap (template: on the -x axis, gap on +x): the opening direction is the
    in-plane unit vector along ``centre - centre_of_mass`` (exact for a rigid template, whose
    centre of mass lies on the gap's symmetry axis).  ``(n, 3)`` arrays in, ``(n, 3)`` out;
    ``ValueError`` if a centre of mass coincides with its ring centre (no opening to find).
    """
    c = np.atleast_2d(np.asarray(centres, dtype=np.float64))
    com = np.atleast_2d(np.asarray(centres_of_mass, dtype=np.float64))
    u, _ = project_openings(normals, c - com)
    return u
