r"""The particle shapes of the continuum models, in one registry.

A :class:`Shape` knows everything the samplers, sweeps, spanning and the excluded-volume Monte
Carlo need of it:

* its excluded volume :math:`v_{\rm ex}(D)` (orientation-averaged, two identical objects of
  diameter :math:`D`), which sets the box :math:`L^3 = N v_{\rm ex}/\eta`;
* its link range (all linked pairs have centre distance below ``cutoff_factor`` :math:`\times D`);
* its pair test: a compiled kernel of :mod:`tanglenet.neighbors` (``kernel``, one of the
  ``KIND_*`` codes) for the fused cell-list pass, and a vectorised test ``pair_test(r, n_i, n_j,
  D)`` on displacements :math:`\mathbf r = \mathbf r_j - \mathbf r_i` (the brute-force check and
  the Monte Carlo of :math:`v_{\rm ex}`); a shape without a kernel links by candidate pairs within
  the link range (:func:`tanglenet.neighbors.candidate_pairs`) filtered by its pair test;
* whether it has an orientation (a unit normal, uniform on the sphere) and its half-extent along
  each axis (which walls it touches, :mod:`tanglenet.spanning`);
* the default largest density of a single-pass sweep (about 1.4 :math:`\eta_c`).

Registered: ``ring`` (thin circles, Hopf link, Eq. 5), ``sphere`` (centre distance < D) and
``disk`` (thin solid disks).  A new shape is one module that calls :func:`register`; every model
name of the package is looked up here (``er``, the Erdős–Rényi graph, is no shape).

Examples
--------
>>> from tanglenet.shapes import get_shape
>>> ring = get_shape("ring")
>>> round(ring.excluded_volume(1.0), 6), ring.oriented, ring.cutoff(1.0)
(1.047198, True, 1.0)
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from .geometry import Box, are_disks_intersecting, is_hopf_linked, random_unit_vectors
from .neighbors import KIND_DISK, KIND_RING, KIND_SPHERE, candidate_pairs, find_links

__all__ = ["Shape", "register", "register_family", "get_shape", "shape_names", "SHAPES"]


@dataclass(frozen=True)
class Shape:
    """One particle shape (see the module docstring).

    ``volume_of_cube`` maps :math:`D^3` to :math:`v_{\\rm ex}` (a function, so that each shape
    keeps its own floating-point expression); ``pair_test(r, ni, nj, diameter)`` returns a boolean
    array over pairs; ``kernel`` is a compiled pair test of :mod:`tanglenet.neighbors` or None.
    """

    name: str
    volume_of_cube: Callable[[float], float]
    pair_test: Callable[..., np.ndarray]
    oriented: bool
    max_density: float
    kernel: int | None = None
    cutoff_factor: float = 1.0
    description: str = ""

    def excluded_volume(self, diameter: float = 1.0) -> float:
        r"""Orientation-averaged excluded volume :math:`v_{\rm ex}` of two objects of diameter D.

        Parameters
        ----------
        diameter : float
            The objects' diameter D.

        Returns
        -------
        float
            :math:`v_{\rm ex}(D)`; the box of N objects at density :math:`\eta` has
            :math:`L^3 = N v_{\rm ex}/\eta`.

        References
        ----------
        Kim, Wu & Han, Nat. Commun. (2025), doi:10.1038/s41467-025-66228-3, Methods (rings:
        :math:`v_{\rm ex} = \pi D^3/3`).

        Examples
        --------
        >>> round(get_shape("sphere").excluded_volume(0.5), 6)   # 4 pi D^3 / 3
        0.523599
        """
        return self.volume_of_cube(float(diameter) ** 3)

    def cutoff(self, diameter: float = 1.0) -> float:
        """The link range: every linked pair has centre distance below it.

        Parameters
        ----------
        diameter : float
            D; the range is ``cutoff_factor`` times it.

        Returns
        -------
        float
            The range, in the units of D (candidate pairs are searched within it).

        Examples
        --------
        >>> get_shape("ring").cutoff(2.0)
        2.0
        """
        return self.cutoff_factor * float(diameter)

    def sample_orientations(self, n: int, *, rng: np.random.Generator) -> np.ndarray | None:
        """``n`` unit normals uniform on the sphere (None for a shape without orientation).

        Parameters
        ----------
        n : int
            Number of objects.
        rng : numpy.random.Generator
            The draw's generator (:func:`tanglenet.geometry.random_unit_vectors`).

        Returns
        -------
        (n, 3) array or None

        Examples
        --------
        >>> import numpy as np
        >>> u = get_shape("disk").sample_orientations(4, rng=np.random.default_rng(0))
        >>> u.shape, bool(np.allclose(np.linalg.norm(u, axis=1), 1.0))
        ((4, 3), True)
        >>> get_shape("sphere").sample_orientations(4, rng=np.random.default_rng(0)) is None
        True
        """
        return random_unit_vectors(int(n), rng=rng) if self.oriented else None

    @property
    def unit_normal_draw(self) -> bool:
        """Whether :meth:`sample_orientations` is :func:`tanglenet.geometry.random_unit_vectors` itself
        (an oriented shape that does not override it): the cell-ordered draw then makes the normals in
        its placement pass (``tanglenet.parallel_random.cell_configuration(unit_normals=True)``: the same bits).

        Examples
        --------
        >>> get_shape("ring").unit_normal_draw, get_shape("sphere").unit_normal_draw
        (True, False)
        """
        return bool(self.oriented) and type(self).sample_orientations is Shape.sample_orientations

    def half_extents(self, normals, n: int, diameter: float = 1.0) -> np.ndarray:
        """``(n, 3)`` half-extents along x, y, z: D/2 for a sphere; :math:`(D/2)\\sqrt{1 - n_a^2}` for a
        thin circle or disk with unit normal n.

        Parameters
        ----------
        normals : (n, 3) array or None
            Unit normals (ignored for a shape without orientation).
        n : int
            Number of objects.
        diameter : float
            The objects' diameter D.

        Returns
        -------
        (n, 3) array
            How far each object reaches from its centre along each axis (which walls it touches,
            :mod:`tanglenet.spanning`).

        Examples
        --------
        >>> get_shape("ring").half_extents([[0.0, 0.0, 1.0]], 1).tolist()   # a ring in the xy plane
        [[0.5, 0.5, 0.0]]
        >>> get_shape("sphere").half_extents(None, 1, 2.0).tolist()
        [[1.0, 1.0, 1.0]]
        """
        r = 0.5 * float(diameter)
        if not self.oriented:
            return np.full((int(n), 3), r)
        nrm = np.asarray(normals, dtype=np.float64)
        return r * np.sqrt(np.clip(1.0 - nrm * nrm, 0.0, None))

    def links(self, positions, normals, *, box: Box, diameter: float = 1.0,
              expected_links: int | None = None, cell_order: bool = False, cell_start=None):
        """Edges ``(M, 2)``, i < j, of a configuration of this shape (the compiled kernel if it has one).

        Parameters
        ----------
        positions : (n, 3) array
            Object centres in ``box``.
        normals : (n, 3) array or None
            Unit normals (None for a shape without orientation).
        box : tanglenet.geometry.Box
            The box (periodic or walls).
        diameter : float
            The objects' diameter D.
        expected_links : int, optional
            A guess of the number of links, to size the compiled kernel's output.
        cell_order : bool
            A shape with a compiled kernel then returns the cell pass's
            :class:`tanglenet.neighbors.CellLinks` (for the parallel labelling); the others their edges.
        cell_start : array, optional
            The objects are in the compiled kernel's cell order (``find_links(..., cell_start=)``);
            ignored by a shape without a compiled kernel.

        Returns
        -------
        (M, 2) int array
            Linked pairs, i < j (or a ``CellLinks``, see ``cell_order``).

        Examples
        --------
        Two spheres of diameter 1 at distance 0.9 overlap; the third is far away:

        >>> from tanglenet.geometry import Box
        >>> e = get_shape("sphere").links([[1, 1, 1], [1.9, 1, 1], [4, 4, 4]], None, box=Box.cube(5.0))
        >>> e.tolist()
        [[0, 1]]
        """
        if self.kernel is not None:
            return find_links(positions, normals, box=box, kind=self.kernel, radius=diameter / 2.0, validate=False,
                              expected_links=expected_links, cell_order=cell_order, cell_start=cell_start)
        pos = np.asarray(positions, dtype=np.float64)
        pairs = candidate_pairs(pos, box=box, cutoff=self.cutoff(diameter))
        if len(pairs) == 0:
            return pairs
        i, j = pairs[:, 0], pairs[:, 1]
        r = box.minimum_image(pos[j] - pos[i])
        nrm = np.asarray(normals, dtype=np.float64) if self.oriented else None
        ok = self.pair_test(r, None if nrm is None else nrm[i], None if nrm is None else nrm[j], float(diameter))
        return pairs[np.asarray(ok, dtype=bool)]


SHAPES: dict[str, Shape] = {}


def register(shape: Shape, *, replace: bool = False) -> Shape:
    """Add ``shape`` to the registry under ``shape.name``: every model name of the package then knows it.

    Parameters
    ----------
    shape : Shape
        The shape; its ``name`` becomes a model name (``tanglenet sample --model NAME``, sweeps,
        spanning, the excluded-volume Monte Carlo).
    replace : bool
        Overwrite a shape registered under the same name (else refused).

    Returns
    -------
    Shape
        ``shape`` itself.

    Raises
    ------
    TypeError
        For anything but a :class:`Shape`.
    ValueError
        For a name registered already (without ``replace``), or ``er`` (the Erdős–Rényi graph model).

    Examples
    --------
    Spheres of twice the link range, as a new model (removed again afterwards):

    >>> import numpy as np
    >>> sphere = get_shape("sphere")
    >>> big = register(Shape("test_wide_sphere", lambda d3: 4.0 * np.pi * 8.0 * d3 / 3.0,
    ...                      lambda r, ni, nj, d: np.einsum("ij,ij->i", r, r) < 4 * d * d, oriented=False,
    ...                      max_density=3.8, cutoff_factor=2.0))
    >>> get_shape("test_wide_sphere") is big, "test_wide_sphere" in shape_names()
    (True, True)
    >>> register(sphere)
    Traceback (most recent call last):
    ...
    ValueError: a shape named 'sphere' is registered already
    >>> del SHAPES["test_wide_sphere"]
    """
    if not isinstance(shape, Shape):
        raise TypeError(f"register() takes a Shape, got {type(shape).__name__}")
    if shape.name in SHAPES and not replace:
        raise ValueError(f"a shape named {shape.name!r} is registered already")
    if shape.name == "er":
        raise ValueError("'er' names the Erdős–Rényi graph model, not a shape")
    SHAPES[shape.name] = shape
    return shape


#: families of parametrised shapes: name prefix -> builder of a shape from its full name
FAMILIES: dict[str, Callable[[str], Shape]] = {}


def register_family(prefix: str, build: Callable[[str], Shape]) -> None:
    """Shapes named ``prefix-...`` are built (and registered) on first use by ``build(name)``: a
    parametrised shape (e.g. ``carc-a-72``, open C-particles of opening 72 deg) is then known by name
    in every process that imported the module defining it.

    Parameters
    ----------
    prefix : str
        The family's name; :func:`get_shape` hands every unknown name ``prefix-...`` to ``build``.
    build : callable
        ``build(name) -> Shape``: parses the parameters out of the full name, registers the
        shape (:func:`register`) and returns it; raises ``ValueError`` for bad parameters.

    Returns
    -------
    None

    Examples
    --------
    Spheres of any diameter, named ``test_ball-<D>`` (removed again afterwards):

    >>> import numpy as np
    >>> def ball(name):
    ...     d = float(name.split("-", 1)[1])
    ...     return register(Shape(name, lambda d3: 4.0 * np.pi * d**3 * d3 / 3.0,
    ...                           lambda r, ni, nj, x: np.einsum("ij,ij->i", r, r) < (d * x) ** 2,
    ...                           oriented=False, max_density=3.8, cutoff_factor=d))
    >>> register_family("test_ball", ball)
    >>> get_shape("test_ball-2").cutoff(), "test_ball-2" in shape_names()
    (2.0, True)
    >>> del SHAPES["test_ball-2"], FAMILIES["test_ball"]
    """
    FAMILIES[str(prefix)] = build


def get_shape(name) -> Shape:
    """The registered shape ``name`` (a Shape passes through).

    Parameters
    ----------
    name : str or Shape
        A registered name (``ring``, ``sphere``, ``disk``, ...), a name of a registered family
        (:func:`register_family`, e.g. ``carc-a-72`` once :mod:`tanglenet.carc` is imported), or a
        Shape (returned as it is).

    Returns
    -------
    Shape

    Raises
    ------
    ValueError
        For an unknown name, naming the registered ones (a family's own error for bad parameters).

    Examples
    --------
    >>> get_shape("ring").oriented, get_shape(get_shape("disk")).name
    (True, 'disk')
    >>> get_shape("cube")
    Traceback (most recent call last):
    ...
    ValueError: unknown continuum model 'cube'; choose one of ring, sphere, disk...
    """
    if isinstance(name, Shape):
        return name
    try:
        return SHAPES[name]
    except (KeyError, TypeError):
        for prefix, build in FAMILIES.items():
            if isinstance(name, str) and name.startswith(prefix + "-"):
                return build(name)  # registers it; its own error if the parameters are bad
        raise ValueError(f"unknown continuum model {name!r}; choose one of {', '.join(SHAPES)}") from None


def shape_names() -> tuple[str, ...]:
    """Names of the registered shapes, in registration order (no parameters).

    Returns
    -------
    tuple of str
        The built-in ``ring``, ``sphere``, ``disk`` first, then every shape registered since
        (members of a family once they have been used).

    Examples
    --------
    >>> shape_names()[:3]
    ('ring', 'sphere', 'disk')
    """
    return tuple(SHAPES)


def _ring_test(r, ni, nj, diameter):
    return is_hopf_linked(np.zeros(np.shape(r)), ni, r, nj, radius=diameter / 2)


def _sphere_test(r, ni, nj, diameter):
    r = np.asarray(r)
    return np.einsum("ij,ij->i", r, r) < diameter * diameter


def _disk_test(r, ni, nj, diameter):
    return are_disks_intersecting(np.zeros(np.shape(r)), ni, r, nj, radius_i=diameter / 2, radius_j=diameter / 2)


register(Shape("ring", lambda d3: np.pi * d3 / 3.0, _ring_test, oriented=True, max_density=3.0, kernel=KIND_RING,
               description="thin circles of diameter D, linked when they form a Hopf link (paper Eq. 5); "
                           "v_ex = pi D^3/3 (paper, Methods)"))
register(Shape("sphere", lambda d3: 4.0 * np.pi * d3 / 3.0, _sphere_test, oriented=False, max_density=3.8,
               kernel=KIND_SPHERE, description="spheres of diameter D, linked when they overlap; v_ex = 4 pi D^3/3"))
register(Shape("disk", lambda d3: np.pi**2 * d3 / 8.0, _disk_test, oriented=True, max_density=3.2, kernel=KIND_DISK,
               description="thin solid disks of diameter D, linked when they intersect; v_ex = pi^2 D^3/8 "
                           "(Onsager 1949)"))
