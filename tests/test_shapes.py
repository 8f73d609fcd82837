"""The shape registry: the three built-in shapes, and a new shape registered by one module and
then sampled, linked, swept and spanned end to end by the unchanged samplers."""

import numpy as np
import pytest

from tanglenet import shapes
from tanglenet.fss import excluded_volume_mc
from tanglenet.geometry import Box, are_disks_intersecting
from tanglenet.models import excluded_volume, model_names, sample
from tanglenet.neighbors import candidate_pairs, find_links_brute_force
from tanglenet.spanning import spanning_sweep
from tanglenet.sweep import sample_sweep


def test_builtin_shapes_know_their_excluded_volume_and_orientation():
    assert shapes.shape_names()[:3] == ("ring", "sphere", "disk")
    assert excluded_volume("ring") == pytest.approx(np.pi / 3)
    assert excluded_volume("sphere", 2.0) == pytest.approx(4 * np.pi * 8 / 3)
    assert excluded_volume("disk") == pytest.approx(np.pi**2 / 8)
    assert [shapes.get_shape(s).oriented for s in ("ring", "sphere", "disk")] == [True, False, True]
    with pytest.raises(ValueError, match="unknown continuum model 'cube'"):
        shapes.get_shape("cube")
    with pytest.raises(ValueError, match="registered already"):
        shapes.register(shapes.get_shape("ring"))


def test_candidate_pairs_are_every_pair_closer_than_the_cutoff():
    rng = np.random.default_rng(3)
    box = Box.cube(6.0, periodic=True)
    pos = rng.random((400, 3)) * 6.0
    pairs = candidate_pairs(pos, box=box, cutoff=1.3)
    i, j = np.triu_indices(400, k=1)
    d = box.minimum_image(pos[j] - pos[i])
    want = {(a, b) for a, b, ok in zip(i, j, np.einsum("ij,ij->i", d, d) < 1.69) if ok}
    assert set(map(tuple, pairs.tolist())) == want


@pytest.fixture
def slow_disk():
    """Thin disks again, but without a compiled kernel: candidate pairs filtered by a numpy test."""
    def test(r, ni, nj, diameter):
        return are_disks_intersecting(np.zeros(np.shape(r)), ni, r, nj, radius_i=diameter / 2, radius_j=diameter / 2)

    shape = shapes.register(shapes.Shape("test_slow_disk", lambda d3: np.pi**2 * d3 / 8.0, test, oriented=True,
                                         max_density=3.2, kernel=None))
    yield shape
    del shapes.SHAPES[shape.name]


def test_a_registered_shape_is_sampled_linked_swept_and_spanned_like_the_builtin_one(slow_disk):
    assert "test_slow_disk" in model_names()
    seed = np.random.SeedSequence(11)
    new, ref = (sample(m, 1500, 2.3, periodic=True, rng=seed) for m in ("test_slow_disk", "disk"))
    assert np.array_equal(new.positions, ref.positions) and np.array_equal(new.normals, ref.normals)
    key = lambda e: set(map(tuple, e.tolist()))  # noqa: E731
    assert key(new.edges) == key(ref.edges) and len(ref.edges) > 500
    brute = find_links_brute_force(new.positions, new.normals, box=new.box, kind="disk", radius=0.5)
    assert key(new.edges) == key(brute)
    assert new.summary == ref.summary
    a, b = (sample_sweep(m, 3000, periodic=True, rng=5) for m in ("test_slow_disk", "disk"))
    assert np.array_equal(a.largest, b.largest) and np.array_equal(a.second, b.second)
    assert a.first_wrap == b.first_wrap
    assert spanning_sweep("test_slow_disk", 2000, max_density=3.0, rng=4) == spanning_sweep("disk", 2000,
                                                                                            max_density=3.0, rng=4)
    mc = excluded_volume_mc("test_slow_disk", samples=200_000, rng=1)
    assert abs(mc["excluded_volume"] - np.pi**2 / 8) < 4 * mc["error"]
