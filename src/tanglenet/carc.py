r"""The C-arc continuum-percolation model: open C-particles linked by an arc-aware criterion.

Objects: open C-particles (:class:`tanglenet.geometry.OpenCParticle`) of centreline diameter
:math:`D`, opening angle :math:`\theta` (the DEM templates' convention: the gap between the end
spheres' surfaces along the centreline) and thickness :math:`d`; centres uniform in the box,
normals uniform on the sphere, opening directions uniform on the circle of directions in each
ring plane.  Two of them link when (module :mod:`tanglenet.geometry`, "Open C-particles")

* ``hopf``: their full centreline circles form a Hopf link (Eq. 5, the paper's criterion);
* ``a``: they form a Hopf link and each circle pierces the other's disk on its material, outside
  the open half-angle :math:`\alpha = \theta/2` about its opening direction;
* ``b``: as ``a`` with the gap narrowed by the wire: :math:`\alpha = \max(0, \theta/2 - \arcsin(d/D))`.

Excluded volume.  Given the two centres and normals, the point where circle *i* pierces disk *j*
is fixed, and its angle from :math:`\hat{\mathbf u}_i` is uniform on the circle (the opening
direction is uniform and independent of everything else); it falls outside the open arc with
probability :math:`1-\alpha/\pi`, independently for *j*.  Hence, exactly,

.. math:: v_{\rm ex}(\theta) = \left(1 - \frac{\alpha}{\pi}\right)^2 \frac{\pi D^3}{3},

which :func:`tanglenet.fss.excluded_volume_mc` checks by Monte Carlo (``tests/test_carc.py``).
The reduced density is :math:`\eta = n\,v_{\rm ex}(\theta)` (the mean arc degree in a periodic
box); the mean *Hopf* degree at the same configuration is :math:`\eta/(1-\alpha/\pi)^2`.

Shapes of this family are named ``carc-<criterion>-<theta>`` (``carc-a-72``) or, for criterion
``b`` with a thickness other than the paper's :math:`d/D = 1/8.8`, ``carc-b-<theta>-d<d/D>``.
They are built on first use by name (:func:`tanglenet.shapes.get_shape`) or by
:func:`carc_shape`.  Their configurations carry, per object, the unit normal and the unit opening
direction: ``(N, 6)`` orientations (columns nx, ny, nz, ux, uy, uz).  Drawn from the same seed, the
positions and normals are the ring model's, so at :math:`\theta = 0` a sample has exactly the ring
model's links.  Half-extents (the walls a particle touches, :mod:`tanglenet.spanning`) are the
full circle's, an upper bound for an open arc.

Examples
--------
>>> s = carc_shape(72)
>>> s.name, round(s.excluded_volume() / (np.pi / 3), 4)
('carc-a-72', 0.64)
>>> from tanglenet.shapes import get_shape
>>> carc_shape(0).excluded_volume() == get_shape("ring").excluded_volume()
True
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .geometry import (ARC_CRITERIA, PAPER_THICKNESS_RATIO, Box, are_arcs_linked, check_opening_angle, gap_cosines,
                       gap_half_angle, random_openings, random_unit_vectors)
from .neighbors import KIND_ARC, arc_orientations, find_arc_links
from .shapes import SHAPES, Shape, register, register_family

__all__ = ["ArcShape", "carc_shape", "carc_name", "parse_carc_name", "CARC_PREFIX", "SHIPPED_TABLES", "shipped_tables"]

CARC_PREFIX = "carc"

#: default largest density of a single-pass sweep (eta = n v_ex(theta)); about 1.4-1.9 eta_c (measured,
#: docs/carc.md).
CARC_MAX_DENSITY = 4.0


def _number(x: float) -> str:
    return np.format_float_positional(float(x), trim="-")


def carc_name(theta: float, criterion: str = "a", *, thickness_ratio: float = PAPER_THICKNESS_RATIO) -> str:
    """The registry name of the C-arc shape with these parameters (``carc-a-72``)."""
    theta = check_opening_angle(theta)
    if criterion not in ARC_CRITERIA:
        raise ValueError(f"unknown arc criterion {criterion!r}; choose one of {', '.join(ARC_CRITERIA)}")
    name = f"{CARC_PREFIX}-{criterion}-{_number(theta)}"
    if criterion == "b" and float(thickness_ratio) != PAPER_THICKNESS_RATIO:
        name += f"-d{_number(thickness_ratio)}"
    return name


def parse_carc_name(name: str) -> dict:
    """``carc-<criterion>-<theta>[-d<ratio>]`` -> ``{"theta", "criterion", "thickness_ratio"}``."""
    parts = str(name).split("-")
    if len(parts) not in (3, 4) or parts[0] != CARC_PREFIX or (len(parts) == 4 and not parts[3].startswith("d")):
        raise ValueError(f"a C-arc model is named carc-<criterion>-<theta deg>[-d<d/D>], got {name!r}")
    try:
        theta = float(parts[2])
        ratio = float(parts[3][1:]) if len(parts) == 4 else PAPER_THICKNESS_RATIO
    except ValueError:
        raise ValueError(f"a C-arc model is named carc-<criterion>-<theta deg>[-d<d/D>], got {name!r}") from None
    return {"theta": check_opening_angle(theta), "criterion": parts[1], "thickness_ratio": ratio}


@dataclass(frozen=True)
class ArcShape(Shape):
    """A C-arc shape (module docstring): a :class:`~tanglenet.shapes.Shape` whose orientations are
    ``(N, 6)`` rows (normal, opening direction) and whose links are the arc-aware criterion's."""

    theta: float = 0.0
    criterion: str = "a"
    thickness_ratio: float = PAPER_THICKNESS_RATIO

    @property
    def half_angle(self) -> float:
        """The open half-angle alpha (radians) of :func:`tanglenet.geometry.gap_half_angle`."""
        return float(gap_half_angle(self.theta, self.criterion, thickness_ratio=self.thickness_ratio))

    @property
    def gap_cos(self) -> float:
        """cos(alpha) (exactly 1 for no gap)."""
        return float(gap_cosines(self.half_angle))

    @property
    def survival(self) -> float:
        """Probability that a Hopf link of two random openings is an arc link: (1 - alpha/pi)^2."""
        return (1.0 - self.half_angle / np.pi) ** 2

    def sample_orientations(self, n: int, *, rng: np.random.Generator) -> np.ndarray:
        """``(n, 6)``: unit normals uniform on the sphere, then opening directions uniform in each plane."""
        nrm = random_unit_vectors(int(n), rng=rng)
        return np.column_stack([nrm, random_openings(nrm, rng=rng)])

    def half_extents(self, normals, n: int, diameter: float = 1.0) -> np.ndarray:
        """The full circle's half-extents (an upper bound for the open arc)."""
        return super().half_extents(np.asarray(normals)[:, :3], n, diameter)

    def links(self, positions, normals, *, box: Box, diameter: float = 1.0,
              expected_links: int | None = None, cell_order: bool = False, cell_start=None):
        """Edges ``(M, 2)``, i < j, by the fused cell-list pass with the arc kernel (a
        :class:`tanglenet.neighbors.CellLinks` with ``cell_order``; ``cell_start`` is not used: the
        pass sorts the arc rows it builds here)."""
        ori = np.asarray(normals, dtype=np.float64)
        if ori.ndim != 2 or ori.shape[1] != 6:
            raise ValueError(f"a C-arc configuration needs (N, 6) orientations (normal, opening), got {ori.shape}")
        rows = arc_orientations(ori[:, :3], ori[:, 3:6], self.gap_cos)
        return find_arc_links(positions, rows, box=box, radius=diameter / 2.0, expected_links=expected_links,
                              cell_order=cell_order)


def _build(theta: float, criterion: str, thickness_ratio: float) -> ArcShape:
    alpha = float(gap_half_angle(theta, criterion, thickness_ratio=thickness_ratio))
    cos_alpha = float(gap_cosines(alpha))
    survival = (1.0 - alpha / np.pi) ** 2

    def pair_test(r, ni, nj, diameter):
        ni = np.asarray(ni)
        nj = np.asarray(nj)
        return are_arcs_linked(np.zeros(np.shape(r)), ni[:, :3], ni[:, 3:6], r, nj[:, :3], nj[:, 3:6],
                               gap_cos_i=cos_alpha, radius=diameter / 2.0)

    return ArcShape(carc_name(theta, criterion, thickness_ratio=thickness_ratio),
                    lambda d3: survival * np.pi * d3 / 3.0, pair_test, oriented=True, max_density=CARC_MAX_DENSITY,
                    kernel=KIND_ARC, description=f"open C-particles of opening {_number(theta)} deg, criterion "
                    f"{criterion}: v_ex = (1 - alpha/pi)^2 pi D^3/3", theta=float(theta), criterion=criterion,
                    thickness_ratio=float(thickness_ratio))


def carc_shape(theta: float, criterion: str = "a", *, thickness_ratio: float = PAPER_THICKNESS_RATIO) -> ArcShape:
    """The registered C-arc shape of opening ``theta`` (degrees, [0, 180)) and ``criterion``
    (``hopf``, ``a``, ``b``), registering it on first use."""
    name = carc_name(theta, criterion, thickness_ratio=thickness_ratio)
    if name in SHAPES:
        return SHAPES[name]
    return register(_build(check_opening_angle(theta), criterion, float(thickness_ratio)))


def _from_name(name: str) -> Shape:
    p = parse_carc_name(name)
    shape = carc_shape(p["theta"], p["criterion"], thickness_ratio=p["thickness_ratio"])
    if shape.name != name:  # e.g. 'carc-a-72.0': known under its canonical name only
        raise ValueError(f"C-arc model {name!r} is spelled {shape.name!r}")
    return shape


register_family(CARC_PREFIX, _from_name)


# ---------------------------------------------------------------------------------------
# The measured tables shipped with the package (tanglenet/data/carc, docs/carc.md)
# ---------------------------------------------------------------------------------------

#: The shipped tables of the C-arc model (``tanglenet/data/carc``): name -> file.
SHIPPED_TABLES = {"thresholds_a": "thresholds_a.csv", "thresholds_b": "thresholds_b.csv",
                  "k_half_a": "k_half_a.csv", "excluded_volume": "excluded_volume.csv"}


def shipped_tables() -> dict:
    """The C-arc model's measured tables shipped with the package (``tanglenet/data/carc``, made by
    the scripts of ``docs/carc/`` and described in docs/carc.md): ``{name: DataFrame}`` for the
    names of :data:`SHIPPED_TABLES` (eta_c(theta) for criteria a and b, k_1/2(theta) for a, v_ex)."""
    from importlib import resources

    import pandas as pd

    root = resources.files("tanglenet") / "data" / "carc"
    out = {}
    for name, fname in SHIPPED_TABLES.items():
        with resources.as_file(root / fname) as path:
            out[name] = pd.read_csv(path)
    return out
