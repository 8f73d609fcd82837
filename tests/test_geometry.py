"""The Hopf-link test (Eq. 5) on hand-built cases, its invariances, and independent criteria."""

import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from tanglenet.geometry import (Box, are_disks_intersecting, are_rings_linked, circle_through_points,
                                fit_circle, is_hopf_linked, random_unit_vectors)
from tanglenet.parallel_random import unit_vectors_from_uniforms

R = 0.5
Z = np.array([0.0, 0.0, 1.0])
X = np.array([1.0, 0.0, 0.0])
Y = np.array([0.0, 1.0, 0.0])
O = np.zeros(3)


def linked(ci, ni, cj, nj, radius=R, box=None):
    return bool(is_hopf_linked(ci, ni, cj, nj, radius=radius, box=box)[0])


def test_textbook_hopf_link():
    # ring j lies in the xz-plane, centred on ring i's circle: it passes through i's centre.
    assert linked(O, Z, np.array([R, 0, 0]), Y)
    assert linked(np.array([R, 0, 0]), Y, O, Z)


def test_far_apart_and_side_by_side_are_unlinked():
    assert not linked(O, Z, np.array([3.0, 0, 0]), Y)
    # perpendicular but beside each other (j crosses plane i twice outside disk i)
    assert not linked(O, Z, np.array([1.2 * 2 * R, 0, 0]), Y)


def test_parallel_normals_never_link_and_raise_no_warning():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert not linked(O, Z, np.array([0.1, 0.2, 0.0]), Z)   # coplanar, overlapping
        assert not linked(O, Z, O, Z)                            # concentric coplanar
        assert not linked(O, Z, np.array([0.1, 0.0, 0.3]), -Z)   # parallel planes, antiparallel normals
        assert not are_rings_linked(O, Z, np.array([0.1, 0.0, 0.3]), Z)[0]
        assert not are_disks_intersecting(O, Z, np.array([0.1, 0.0, 0.0]), Z)[0]


def test_concentric_small_ring_inside_big_disk_is_not_linked():
    # a small ring tilted through the middle of a big one pierces its disk twice -> unlinked
    assert not are_rings_linked(O, Z, O, X, radius_i=1.0, radius_j=0.3)[0]
    # the same pair of disks intersect
    assert are_disks_intersecting(O, Z, O, X, radius_i=1.0, radius_j=0.3)[0]


@pytest.mark.parametrize("eps, expected", [(-1e-6, True), (1e-6, False)])
def test_rings_that_just_touch(eps, expected):
    # ring j (xz-plane) centred at x = 2R + eps crosses the plane of i at x = R + eps and x = 3R + eps:
    # x = R is exactly on circle i (touching).  Just inside: linked; just outside: not.
    cj = np.array([2 * R + eps, 0.0, 0.0])
    assert linked(O, Z, cj, Y) is expected
    assert bool(are_rings_linked(O, Z, cj, Y)[0]) is expected


def test_touching_exactly_is_not_linked():
    assert not linked(O, Z, np.array([2 * R, 0.0, 0.0]), Y)


def test_linked_rings_have_centre_distance_below_diameter(rng):
    n = 200_000
    ci = np.zeros((n, 3))
    cj = rng.uniform(-1, 1, (n, 3))
    ni = random_unit_vectors(n, rng=rng)
    nj = random_unit_vectors(n, rng=rng)
    ok = is_hopf_linked(ci, ni, cj, nj, radius=R)
    assert ok.sum() > 1000
    assert np.linalg.norm(cj[ok], axis=1).max() < 2 * R


def test_eq5_agrees_with_chord_interleaving(rng):
    n = 200_000
    ci = rng.uniform(0, 1, (n, 3))
    cj = ci + rng.uniform(-1, 1, (n, 3))
    ni = random_unit_vectors(n, rng=rng)
    nj = random_unit_vectors(n, rng=rng)
    a = is_hopf_linked(ci, ni, cj, nj, radius=R)
    b = are_rings_linked(ci, ni, cj, nj, radius_i=R, radius_j=R)
    assert a.sum() > 5000
    assert np.array_equal(a, b)


def _gauss_linking_number(ci, ni, cj, nj, radius, m=400):
    """Gauss linking integral of two circles discretised as m-gons (midpoint rule)."""
    def polygon(c, n):
        a = np.cross(n, [1.0, 0, 0]) if abs(n[0]) < 0.9 else np.cross(n, [0, 1.0, 0])
        a /= np.linalg.norm(a)
        b = np.cross(n, a)
        t = 2 * np.pi * (np.arange(m) + 0.5) / m
        p = c + radius * (np.cos(t)[:, None] * a + np.sin(t)[:, None] * b)
        dp = radius * (2 * np.pi / m) * (-np.sin(t)[:, None] * a + np.cos(t)[:, None] * b)
        return p, dp

    p1, d1 = polygon(ci, ni)
    p2, d2 = polygon(cj, nj)
    r = p1[:, None, :] - p2[None, :, :]
    cr = np.cross(d1[:, None, :], d2[None, :, :])
    dist = np.linalg.norm(r, axis=2)
    return np.sum(np.einsum("ijk,ijk->ij", r, cr) / dist**3) / (4 * np.pi), dist.min()


def test_eq5_agrees_with_gauss_linking_integral(rng):
    n = 150
    ci = np.zeros((n, 3))
    cj = rng.uniform(-0.8, 0.8, (n, 3))
    ni = random_unit_vectors(n, rng=rng)
    nj = random_unit_vectors(n, rng=rng)
    eq5 = is_hopf_linked(ci, ni, cj, nj, radius=R)
    checked = 0
    for k in range(n):
        lk, closest = _gauss_linking_number(ci[k], ni[k], cj[k], nj[k], R)
        # skip nearly touching pairs, where the discretised integral is unreliable
        if closest < 0.03:
            continue
        assert abs(abs(lk) - round(abs(lk))) < 0.05, lk
        assert (abs(lk) > 0.5) == bool(eq5[k]), (k, lk)
        checked += 1
    assert checked > 120 and eq5.sum() > 10


unit = st.tuples(*[st.floats(-1, 1) for _ in range(3)]).filter(lambda v: np.linalg.norm(v) > 1e-3)
point = st.tuples(*[st.floats(-0.8, 0.8) for _ in range(3)])


def _robust(ci, ni, cj, nj):
    """Exclude near-degenerate pairs (touching, nearly parallel), where rounding may flip the answer."""
    ni = np.asarray(ni) / np.linalg.norm(ni)
    nj = np.asarray(nj) / np.linalg.norm(nj)
    k = np.cross(ni, nj)
    k2 = k @ k
    r = np.asarray(cj, float) - np.asarray(ci, float)
    if k2 < 1e-6:  # (nearly) parallel planes: unlinked unless (nearly) coplanar, which is degenerate
        return abs(ni @ r) > 1e-6
    hi2 = R * R - (nj @ r) ** 2 / k2
    hj2 = R * R - (ni @ r) ** 2 / k2
    if min(abs(hi2), abs(hj2)) < 1e-6:
        return False
    if hi2 < 0 or hj2 < 0:
        return True
    dt = abs(r @ k) / np.sqrt(k2)
    hi, hj = np.sqrt(hi2), np.sqrt(hj2)
    return min(abs(dt - abs(hi - hj)), abs(dt - hi - hj)) > 1e-6


@settings(max_examples=300, deadline=None)
@given(point, unit, point, unit, st.floats(0, 2 * np.pi), unit, point, st.booleans(), st.booleans())
def test_link_test_invariances(ci, ni, cj, nj, angle, axis, shift, flip_i, flip_j):
    if not _robust(ci, ni, cj, nj):
        return
    ci, ni, cj, nj = map(lambda v: np.asarray(v, float), (ci, ni, cj, nj))
    base = linked(ci, ni, cj, nj)
    # symmetric in i and j
    assert linked(cj, nj, ci, ni) == base
    # flipping a normal does not change a circle
    assert linked(ci, -ni if flip_i else ni, cj, -nj if flip_j else nj) == base
    # rotation and translation
    rot = Rotation.from_rotvec(angle * np.asarray(axis) / np.linalg.norm(axis))
    s = np.asarray(shift)
    assert linked(rot.apply(ci) + s, rot.apply(ni), rot.apply(cj) + s, rot.apply(nj)) == base
    # independent criterion
    assert bool(are_rings_linked(ci, ni, cj, nj)[0]) == base


@settings(max_examples=200, deadline=None)
@given(point, unit, point, unit, st.tuples(*[st.integers(-2, 2) for _ in range(3)]))
def test_periodic_image_shift(ci, ni, cj, nj, image):
    if not _robust(ci, ni, cj, nj):
        return
    box = Box.cube(3.0, periodic=True)
    ci, ni, cj, nj = map(lambda v: np.asarray(v, float), (ci, ni, cj, nj))
    base = linked(ci, ni, cj, nj)
    shifted = cj + 3.0 * np.asarray(image)
    assert linked(ci, ni, shifted, nj, box=box) == base


def test_excluded_volume_monte_carlo():
    """v_ex of rings (pi D^3/3, paper Eq. for v_ex), disks (pi^2 D^3/8, Onsager 1949) and spheres (4 pi D^3/3).

    Ring 2's centre is uniform in the cube [-D, D]^3 (all linked/overlapping positions lie inside);
    v_ex = 8 D^3 * (fraction linked).  Tolerance: 4 standard errors.
    """
    rng = np.random.default_rng(np.random.SeedSequence(7))
    n = 400_000
    cj = rng.uniform(-1, 1, (n, 3))
    ni = random_unit_vectors(n, rng=rng)
    nj = random_unit_vectors(n, rng=rng)
    ci = np.zeros((n, 3))
    for hits, expected in [
        (is_hopf_linked(ci, ni, cj, nj, radius=0.5), np.pi / 3),
        (are_disks_intersecting(ci, ni, cj, nj), np.pi**2 / 8),
        (np.linalg.norm(cj, axis=1) < 1.0, 4 * np.pi / 3),
    ]:
        p = hits.mean()
        v, se = 8 * p, 8 * np.sqrt(p * (1 - p) / n)
        assert abs(v - expected) < 4 * se, (v, se, expected)


def test_random_unit_vectors_isotropic(rng):
    v = random_unit_vectors(200_000, rng=rng)
    assert np.allclose(np.linalg.norm(v, axis=1), 1.0)
    # <n> = 0 and <n_a n_b> = delta_ab / 3 within ~5 sigma (sigma ~ 1/sqrt(n))
    assert np.all(np.abs(v.mean(axis=0)) < 5 / np.sqrt(len(v)))
    assert np.allclose(v.T @ v / len(v), np.eye(3) / 3, atol=0.01)
    # not on a single spiral: azimuth and cos(polar) uncorrelated
    phi = np.arctan2(v[:, 1], v[:, 0])
    assert abs(np.corrcoef(phi, v[:, 2])[0, 1]) < 0.01


def test_circle_through_points_and_fit(rng):
    c = np.array([1.0, -2.0, 0.5])
    n = np.array([1.0, 2.0, 2.0]) / 3
    a = np.cross(n, X)
    a /= np.linalg.norm(a)
    b = np.cross(n, a)
    t = np.linspace(0.3, 5.5, 20)
    pts = c + 4.4 * (np.cos(t)[:, None] * a + np.sin(t)[:, None] * b)
    centre, normal, radius = circle_through_points(pts[0], pts[10], pts[-1])
    assert np.allclose(centre, c) and np.isclose(radius, 4.4) and np.isclose(abs(normal @ n), 1.0)
    centre, normal, radius = fit_circle(pts + rng.normal(0, 1e-9, pts.shape))
    assert np.allclose(centre, c, atol=1e-6) and np.isclose(radius, 4.4) and np.isclose(abs(normal @ n), 1.0)
    with pytest.raises(ValueError, match="collinear"):
        circle_through_points(O, X, 2 * X)


def test_box_validation():
    with pytest.raises(ValueError, match="lengths"):
        Box.cube(0.0)
    with pytest.raises(ValueError, match="lengths"):
        Box.cube(float("nan"))
    b = Box.cube(2.0, periodic=True)
    assert np.allclose(b.minimum_image(np.array([1.5, -1.5, 0.2])), [-0.5, 0.5, 0.2])


def test_compiled_unit_vectors_are_the_numpy_formula():
    """The compiled draw computes cos(theta) = 2u - 1, phi = 2 pi v with the numpy expressions'
    arithmetic, calling the C library's cos and sin: bit-identical where numpy's cos and sin are the
    C library's (this machine; tests/test_draws_reproducible.py pins the seeded normals), within
    1e-15 anywhere; unit length; uniform moments <n> = 0 and <n n> = I/3 within 5 standard errors
    (fixed seed, 2 x 10^5 draws)."""
    u = np.random.default_rng(20261218).random((200_000, 2))
    cos_t = 2.0 * u[:, 0] - 1.0
    phi = 2.0 * np.pi * u[:, 1]
    sin_t = np.sqrt(np.maximum(0.0, 1.0 - cos_t * cos_t))
    ref = np.column_stack([sin_t * np.cos(phi), sin_t * np.sin(phi), cos_t])
    got = unit_vectors_from_uniforms(u)
    np.testing.assert_allclose(got, ref, rtol=0, atol=1e-15)
    assert np.array_equal(got[:, 2], cos_t)
    np.testing.assert_allclose(np.linalg.norm(got, axis=1), 1.0, atol=1e-15)
    se = 1.0 / np.sqrt(3 * len(got))
    assert np.all(np.abs(got.mean(axis=0)) < 5 * se)
    second = got.T @ got / len(got)
    assert np.all(np.abs(second - np.eye(3) / 3) < 5 * np.sqrt(4 / 45 / len(got)))
    with pytest.raises(ValueError, match=r"\(n, 2\).*\(5, 3\)"):
        unit_vectors_from_uniforms(np.zeros((5, 3)))
    assert random_unit_vectors(0, rng=np.random.default_rng(1)).shape == (0, 3)


def test_eq5_without_division_equals_the_written_form_and_the_chord_test():
    """hopf_eq5 computes Eq. 5 multiplied through by |n_i x n_j|^2 (no division): on 4 x 10^5 random
    pairs of unit rings closer than D (fixed seed) it equals the form with the division, written
    out here as numpy, and the independent chord-interleaving test with R_i = R_j, except for
    pairs within 1e-9 of the boundary of either (none expected at this count; at most 2 allowed)."""
    from tanglenet.geometry import hopf_chords, hopf_eq5

    rng = np.random.default_rng(20261218)
    n = 400_000
    r = rng.normal(size=(n, 3))
    r *= (rng.random(n) ** (1 / 3) / np.linalg.norm(r, axis=1))[:, None]
    ni = random_unit_vectors(n, rng=rng)
    nj = random_unit_vectors(n, rng=rng)
    k = np.cross(ni, nj)
    k2 = np.einsum("ij,ij->i", k, k)
    c = np.einsum("ij,ij->i", ni, nj)
    s_ = np.einsum("ij,ij->i", nj, r) / k2
    b = s_[:, None] * (c[:, None] * ni - nj)
    lhs = (0.25 - np.einsum("ij,ij->i", b, b)) * np.einsum("ij,ij->i", k, r) ** 2
    t = 0.5 * np.einsum("ij,ij->i", r, r) + np.einsum("ij,ij->i", b, r)
    written = lhs > k2 * t * t
    margin = np.abs(lhs - k2 * t * t) / np.maximum(np.abs(lhs), 1e-300)
    now = np.array([hopf_eq5(*r[p], *ni[p], *nj[p], 0.5) for p in range(n)])
    chords = np.array([hopf_chords(*r[p], *ni[p], *nj[p], 0.5, 0.5) for p in range(n)])
    assert 0.2 < written.mean() < 0.35  # links among pairs closer than D: ~1/4
    near = margin < 1e-9
    assert near.sum() <= 2
    assert np.array_equal(now[~near], written[~near])
    assert np.sum(now != chords) <= 2
