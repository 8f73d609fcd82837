"""Open C-particles: the arc-aware link criteria (a), (b) and the C-arc percolation model.

Hand-built cases first (a pair threaded through the gap), then properties (theta -> 0 is the ring
model exactly; symmetry; rigid motions and periodic shifts), then the compiled kernel in the fused
cell-list pass against the independent numpy reference, and the excluded volume by Monte Carlo
against its closed form (1 - alpha/pi)^2 pi D^3 / 3 (derived in tanglenet.carc).
"""

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from tanglenet.carc import ArcShape, carc_name, carc_shape, parse_carc_name
from tanglenet.dem.particles import build_c_particle, opening_directions, ring_frames
from tanglenet.fss import excluded_volume_mc
from tanglenet.geometry import (Box, OpenCParticle, are_arcs_linked, are_arcs_linked_reference, gap_cosines,
                                gap_half_angle, is_hopf_linked, project_openings, random_openings,
                                random_unit_vectors)
from tanglenet.models import sample
from tanglenet.neighbors import arc_orientations, find_arc_links, find_arc_links_brute_force, sort_edges
from tanglenet.shapes import get_shape

R = 0.5


def _pair(theta_i, theta_j, u_i, u_j, criterion="a"):
    """Ring i in the xy plane at the origin; ring j in the xz plane at (R, 0, 0): a Hopf link.

    Circle j meets the plane z = 0 at x = 0 and x = 2R; the one inside disk i is the origin, at
    angle pi from +x seen from centre j.  Circle i meets the plane y = 0 at x = -R and x = +R; the
    one inside disk j is x = +R, at angle 0 from +x seen from centre i.
    """
    ci, ni = np.zeros(3), np.array([0.0, 0.0, 1.0])
    cj, nj = np.array([R, 0.0, 0.0]), np.array([0.0, 1.0, 0.0])
    cai = gap_cosines(gap_half_angle(theta_i, criterion))
    caj = gap_cosines(gap_half_angle(theta_j, criterion))
    args = (ci, ni, np.asarray(u_i, float), cj, nj, np.asarray(u_j, float))
    kern = bool(are_arcs_linked(*args, gap_cos_i=cai, gap_cos_j=caj, radius=R)[0])
    ref = bool(are_arcs_linked_reference(*args, gap_cos_i=cai, gap_cos_j=caj, radius=R)[0])
    assert kern == ref
    return kern


def test_hand_built_pair_threaded_through_the_gap_is_not_arc_linked():
    assert is_hopf_linked(np.zeros(3), [0, 0, 1], [R, 0, 0], [0, 1, 0], radius=R)[0]
    # gaps facing away from the crossing points: linked as rings and as arcs
    assert _pair(72, 72, [-1, 0, 0], [1, 0, 0])
    # i's gap where circle i pierces disk j (+x from centre i): j hangs in i's gap
    assert not _pair(72, 0, [1, 0, 0], [1, 0, 0])
    # j's gap where circle j pierces disk i (-x from centre j)
    assert not _pair(0, 72, [-1, 0, 0], [-1, 0, 0])
    # the gap just misses the crossing point: 35 deg away, half-opening 36 deg (a) -> open
    tilt = np.radians(35.0)
    u = [np.cos(tilt), np.sin(tilt), 0.0]
    assert not _pair(72, 0, u, [1, 0, 0], "a")
    assert _pair(68, 0, u, [1, 0, 0], "a")
    # (b): the wire of thickness d = D/8.8 narrows the gap by asin(1/8.8) = 6.52 deg on each side
    assert _pair(72, 0, u, [1, 0, 0], "b")
    assert not _pair(72, 0, [np.cos(np.radians(29.0)), np.sin(np.radians(29.0)), 0], [1, 0, 0], "b")
    # a gap too narrow for the wire (theta < 2 asin(d/D) = 13.04 deg) is closed under (b)
    assert _pair(13.0, 0, [1, 0, 0], [1, 0, 0], "b")
    assert not _pair(13.0, 0, [1, 0, 0], [1, 0, 0], "a")


def test_unlinked_rings_are_never_arc_linked():
    # far apart, and coplanar-parallel normals
    for cj, nj in (([3.0, 0, 0], [0, 1, 0]), ([0.3, 0, 0], [0, 0, 1])):
        args = (np.zeros(3), [0, 0, 1.0], [1.0, 0, 0], np.array(cj), np.array(nj, float), [1.0, 0, 0])
        assert not are_arcs_linked(*args, gap_cos_i=1.0, radius=R)[0]
        assert not are_arcs_linked_reference(*args, gap_cos_i=1.0, radius=R)[0]


def test_opening_geometry_follows_the_dem_template():
    """theta is the DEM templates' opening: the material of the centreline ends theta/2 from u."""
    tpl = build_c_particle(72.0)
    part = OpenCParticle([0, 0, 0], [0, 0, 1], [1, 0, 0], diameter=tpl.ring_diameter, theta=72.0,
                         thickness=tpl.sphere_diameter)
    phi = np.degrees(np.arctan2(tpl.positions[:, 1], tpl.positions[:, 0]))
    pitch = np.degrees(tpl.pitch)
    # end spheres' centres half a pitch inside the material: the surfaces at theta/2 along the centreline
    assert np.abs(phi).min() == pytest.approx(36.0 + pitch / 2)
    assert all(part.is_on_material(p) for p in tpl.positions)
    assert not part.is_on_material([tpl.ring_radius, 0.0, 0.0])
    # the centre of mass lies away from the gap: the opening is along centre - com
    com = tpl.centre_of_mass
    assert com[0] < 0 and abs(com[1]) < 1e-12
    # (b)'s margin asin(d/D) is half the template's pitch to 0.4 %
    assert np.degrees(np.arcsin(1 / 8.8)) == pytest.approx(pitch / 2, rel=4e-3)


def test_bad_angles_and_openings_are_refused_with_the_value():
    for bad in (-1.0, 180.0, np.nan, 400):
        with pytest.raises(ValueError, match=r"\[0, 180\) degrees"):
            gap_half_angle(bad)
        with pytest.raises(ValueError, match=r"\[0, 180\)"):
            carc_shape(bad)
    with pytest.raises(ValueError, match="unknown arc criterion 'c'"):
        gap_half_angle(20.0, "c")
    with pytest.raises(ValueError, match="row 1 is parallel to its ring normal"):
        project_openings([[0, 0, 1.0], [0, 0, 1.0]], [[1, 0, 0.0], [0, 0, 2.0]])
    with pytest.raises(ValueError, match="row 0 is zero"):
        project_openings([[0, 0, 1.0]], [[0, 0, 0.0]])
    u, moved = project_openings([[0, 0, 1.0], [0, 0, 1.0]], [[1, 0, 0.0], [1, 1, 5.0]])
    assert moved == 1 and np.allclose(u[1], [2**-0.5, 2**-0.5, 0])
    with pytest.raises(ValueError, match="spelled 'carc-a-72'"):
        get_shape("carc-a-72.0")
    with pytest.raises(ValueError, match="carc-<criterion>"):
        get_shape("carc-a")


def test_names_round_trip():
    assert carc_name(72) == "carc-a-72" and carc_name(12.5, "b") == "carc-b-12.5"
    assert carc_name(20, "b", thickness_ratio=0.1) == "carc-b-20-d0.1"
    assert parse_carc_name("carc-b-20-d0.1") == {"theta": 20.0, "criterion": "b", "thickness_ratio": 0.1}
    s = get_shape("carc-b-20-d0.1")
    assert isinstance(s, ArcShape) and s.thickness_ratio == 0.1 and s is carc_shape(20, "b", thickness_ratio=0.1)


def _random_pairs(m, seed, theta, criterion):
    rng = np.random.default_rng(seed)
    r = (rng.random((m, 3)) * 2 - 1) * 2 * R
    ni, nj = random_unit_vectors(m, rng=rng), random_unit_vectors(m, rng=rng)
    ui, uj = random_openings(ni, rng=rng), random_openings(nj, rng=rng)
    ca = gap_cosines(gap_half_angle(theta, criterion))
    return r, ni, nj, ui, uj, ca


@pytest.mark.parametrize("theta,criterion", [(0, "a"), (20, "a"), (72, "b"), (151, "a"), (151, "b")])
def test_kernel_equals_the_numpy_reference_and_is_symmetric(theta, criterion):
    r, ni, nj, ui, uj, ca = _random_pairs(200_000, 7, theta, criterion)
    z = np.zeros_like(r)
    k = are_arcs_linked(z, ni, ui, r, nj, uj, gap_cos_i=ca, radius=R)
    ref = are_arcs_linked_reference(z, ni, ui, r, nj, uj, gap_cos_i=ca, radius=R)
    swapped = are_arcs_linked(z, nj, uj, -r, ni, ui, gap_cos_i=ca, radius=R)
    hopf = is_hopf_linked(z, ni, r, nj, radius=R)
    assert np.array_equal(k, ref) and np.array_equal(k, swapped)
    assert not np.any(k & ~hopf)
    if theta == 0:
        assert np.array_equal(k, hopf)
    else:
        assert 0 < k.sum() < hopf.sum()


def _rotation(a, b, c):
    def rz(t):
        return np.array([[np.cos(t), -np.sin(t), 0], [np.sin(t), np.cos(t), 0], [0, 0, 1]])

    def rx(t):
        return np.array([[1, 0, 0], [0, np.cos(t), -np.sin(t)], [0, np.sin(t), np.cos(t)]])
    return rz(a) @ rx(b) @ rz(c)


@settings(max_examples=40, deadline=None)
@given(st.floats(0, 2 * np.pi), st.floats(0, np.pi), st.floats(0, 2 * np.pi),
       st.lists(st.floats(-5, 5), min_size=3, max_size=3), st.integers(0, 2**31 - 1))
def test_invariant_under_rigid_motions(a, b, c, shift, seed):
    r, ni, nj, ui, uj, ca = _random_pairs(2000, seed, 72, "a")
    q = _rotation(a, b, c)
    t = np.asarray(shift)
    z = np.zeros_like(r)
    base = are_arcs_linked_reference(z, ni, ui, r, nj, uj, gap_cos_i=ca, radius=R)
    moved = are_arcs_linked_reference(z @ q.T + t, ni @ q.T, ui @ q.T, r @ q.T + t, nj @ q.T, uj @ q.T,
                                      gap_cos_i=ca, radius=R)
    kern = are_arcs_linked(z @ q.T + t, ni @ q.T, ui @ q.T, r @ q.T + t, nj @ q.T, uj @ q.T, gap_cos_i=ca,
                           radius=R)
    # a rotation moves values by rounding: allow disagreement only within 1e-9 of the boundary
    # (none is expected in 2000 random pairs)
    assert np.array_equal(base, moved) and np.array_equal(base, kern)


def test_periodic_image_shifts_change_nothing():
    shape = carc_shape(72)
    rng = np.random.default_rng(3)
    box = Box.cube(7.0, periodic=True)
    pos = rng.random((1500, 3)) * 7.0
    ori = shape.sample_orientations(1500, rng=rng)
    e0 = sort_edges(shape.links(pos, ori, box=box))
    shifts = rng.integers(-3, 4, size=pos.shape) * 7.0
    e1 = sort_edges(shape.links(pos + shifts, ori, box=box))
    assert np.array_equal(e0, e1) and len(e0) > 100


@pytest.mark.parametrize("criterion", ["a", "b"])
@pytest.mark.parametrize("periodic", [True, False])
def test_fused_cell_list_pass_equals_brute_force(criterion, periodic):
    rng = np.random.default_rng(11)
    box = Box.cube(6.0, periodic=periodic)
    n = 1200
    pos = rng.random((n, 3)) * 6.0
    nrm = random_unit_vectors(n, rng=rng)
    u = random_openings(nrm, rng=rng)
    theta = rng.choice([0.0, 20.0, 98.0, 151.0], size=n)  # a theta per particle
    ori = arc_orientations(nrm, u, gap_cosines(gap_half_angle(theta, criterion)))
    fast = sort_edges(find_arc_links(pos, ori, box=box)).astype(np.int64)
    brute = find_arc_links_brute_force(pos, ori, box=box)
    i, j = brute[:, 0], brute[:, 1]
    d = box.minimum_image(pos[j] - pos[i])
    ref = are_arcs_linked_reference(pos[i], nrm[i], u[i], pos[i] + d, nrm[j], u[j], gap_cos_i=ori[i, 6],
                                    gap_cos_j=ori[j, 6], radius=R)
    assert np.array_equal(fast, brute) and ref.all() and len(brute) > 200


def test_theta_zero_is_the_ring_model_exactly():
    for periodic in (True, False):
        ring = sample("ring", 4000, 2.1, periodic=periodic, rng=17)
        for crit in ("a", "b", "hopf"):
            arc = sample(carc_name(0, crit), 4000, 2.1, periodic=periodic, rng=17)
            assert np.array_equal(arc.positions, ring.positions) and np.array_equal(arc.normals[:, :3], ring.normals)
            assert np.array_equal(sort_edges(arc.edges), sort_edges(ring.edges))
    # and any theta under the Hopf criterion
    hopf = sample(carc_name(112, "hopf"), 4000, 2.1, rng=17)
    assert np.array_equal(sort_edges(hopf.edges), sort_edges(sample("ring", 4000, 2.1, rng=17).edges))


def test_arc_links_are_the_hopf_links_with_material_at_both_piercing_points():
    s = sample("carc-a-98", 3000, 2.0, periodic=True, rng=4)
    ring = get_shape("ring").links(s.positions, s.normals[:, :3], box=s.box)
    arcs = set(map(tuple, sort_edges(s.edges).tolist()))
    hopf = set(map(tuple, sort_edges(ring).tolist()))
    assert arcs < hopf
    # about the survival fraction (1 - alpha/pi)^2 of them (binomial, 6 sigma; links are correlated
    # through shared particles, so this is a loose check)
    p = get_shape("carc-a-98").survival
    assert abs(len(arcs) - p * len(hopf)) < 6 * np.sqrt(len(hopf) * p * (1 - p)) * 2


def test_excluded_volume_closed_form_against_monte_carlo():
    """v_ex(theta) = (1 - alpha/pi)^2 pi D^3/3 (tanglenet.carc); MC with 4e5 pairs, 4 sigma."""
    for theta, crit in ((0, "a"), (72, "a"), (151, "b")):
        mc = excluded_volume_mc(carc_name(theta, crit), samples=400_000, rng=theta + 1)
        assert abs(mc["excluded_volume"] - mc["exact"]) < 4 * mc["error"]
    assert carc_shape(0).excluded_volume() == np.pi / 3
    assert carc_shape(180 - 1e-9).survival == pytest.approx(0.25)


@pytest.mark.parametrize("theta", [20.0, 112.0, 151.0])
def test_dem_opening_direction_from_the_centre_of_mass(theta):
    """A rotated, translated template: ring_frames + opening_directions give back R @ (+x) (the gap)."""
    tpl = build_c_particle(theta)
    rng = np.random.default_rng(int(theta))
    q = np.stack([_rotation(*rng.random(3) * [2 * np.pi, np.pi, 2 * np.pi]) for _ in range(50)])
    t = rng.random((50, 3)) * 30
    sph = np.einsum("pab,mb->pma", q, tpl.positions) + t[:, None, :]
    centres, normals = ring_frames(sph, tpl)
    u = opening_directions(centres, normals, sph.mean(axis=1))
    np.testing.assert_allclose(u, q[:, :, 0], atol=1e-9)
    np.testing.assert_allclose(normals, q[:, :, 2], atol=1e-9)
    # every sphere centre is on the material of the open particle built from them
    for k in range(5):
        part = OpenCParticle(centres[k], normals[k], u[k], diameter=tpl.ring_diameter, theta=theta,
                             thickness=tpl.sphere_diameter)
        assert all(part.is_on_material(p) for p in sph[k])
