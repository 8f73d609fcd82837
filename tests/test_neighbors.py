"""The cell-list pass against the O(N^2) reference: identical edge sets."""

import numpy as np
import pytest

from tanglenet.geometry import Box, random_unit_vectors
from tanglenet.neighbors import find_links, find_links_brute_force, sort_edges


def _config(n, length, rng):
    return rng.random((n, 3)) * length, random_unit_vectors(n, rng=rng)


@pytest.mark.parametrize("kind", ["ring", "disk", "sphere"])
@pytest.mark.parametrize("periodic", [False, True])
@pytest.mark.parametrize("n, length", [(600, 4.3), (300, 2.05), (400, 2.9), (50, 7.0), (500, 3.4)])
def test_cell_list_equals_brute_force(kind, periodic, n, length, rng):
    pos, nrm = _config(n, length, rng)
    box = Box.cube(length, periodic=periodic)
    fast = sort_edges(find_links(pos, nrm, box=box, kind=kind, radius=0.5))
    slow = find_links_brute_force(pos, nrm, box=box, kind=kind, radius=0.5)
    assert fast.shape == slow.shape
    assert np.array_equal(fast, slow)
    assert np.all(fast[:, 0] < fast[:, 1])


@pytest.mark.parametrize("kind", ["ring", "disk", "sphere", "ring_radii"])
def test_periodic_row_pass_with_three_cells_and_wraps_on_every_axis(kind, rng):
    """Periodic boxes of 3 x 5 x 4 and 3 x 3 x 3 cells: the x-row pass with its image-shifted runs
    (a wrapped x-cell on both ends of a row, rows wrapped in y and z) equals brute force, on
    configurations dense enough that many links cross every face."""
    for lengths in ((3.3, 5.2, 4.1), (3.05, 3.9, 3.5)):
        n = int(2.5 * np.prod(lengths))
        pos = rng.random((n, 3)) * np.array(lengths)
        nrm = random_unit_vectors(n, rng=rng)
        radii = rng.uniform(0.3, 0.5, n) if kind == "ring_radii" else None
        box = Box(lengths, periodic=True)
        fast = sort_edges(find_links(pos, nrm, box=box, kind=kind, radius=0.5, radii=radii))
        slow = find_links_brute_force(pos, nrm, box=box, kind=kind, radius=0.5, radii=radii)
        crossing = np.any(np.abs(pos[slow[:, 0]] - pos[slow[:, 1]]) > 1.0, axis=1).sum()
        assert crossing > 10
        assert np.array_equal(fast, slow)


def test_rectangular_box_with_origin(rng):
    n = 500
    origin = np.array([-3.0, 10.0, 0.5])
    lengths = np.array([6.0, 2.5, 4.0])
    pos = origin + rng.random((n, 3)) * lengths
    nrm = random_unit_vectors(n, rng=rng)
    for periodic in (False, True):
        box = Box(tuple(lengths), periodic=periodic, origin=tuple(origin))
        fast = sort_edges(find_links(pos, nrm, box=box))
        assert np.array_equal(fast, find_links_brute_force(pos, nrm, box=box))


def test_variable_radii_match_brute_force_and_reduce_to_eq5(rng):
    n = 400
    pos, nrm = _config(n, 5.0, rng)
    radii = rng.uniform(0.2, 0.8, n)
    box = Box.cube(5.0)
    fast = sort_edges(find_links(pos, nrm, box=box, kind="ring_radii", radii=radii))
    assert np.array_equal(fast, find_links_brute_force(pos, nrm, box=box, kind="ring_radii", radii=radii))
    same = sort_edges(find_links(pos, nrm, box=box, kind="ring_radii", radii=np.full(n, 0.5)))
    assert np.array_equal(same, sort_edges(find_links(pos, nrm, box=box, kind="ring", radius=0.5)))


def test_periodic_wraps_positions_outside_the_box(rng):
    pos, nrm = _config(400, 4.0, rng)
    box = Box.cube(4.0, periodic=True)
    base = sort_edges(find_links(pos, nrm, box=box))
    shifted = pos + 4.0 * rng.integers(-3, 4, pos.shape)
    assert np.array_equal(sort_edges(find_links(shifted, nrm, box=box)), base)


@pytest.mark.parametrize("kind,periodic,expected", [("ring", False, None), ("ring", True, 10), ("disk", True, None),
                                                    ("sphere", False, 50)])
def test_parallel_chunked_link_pass_equals_serial_and_brute_force_above_threshold(rng, monkeypatch, kind, periodic,
                                                                                  expected):
    """Above PARALLEL_MIN_N the threaded kernels and the chunked x-row pass run (here the threshold is
    lowered to 1000 so that a small N reaches them): the edge list must equal the serial pass element
    for element, whatever the number of threads, and equal the O(N^2) test as a set.  A too small
    ``expected_links`` forces the rerun of overflowing chunks."""
    import numba

    from tanglenet import neighbors

    n, length = 3000, 9.0
    pos, nrm = _config(n, length, rng)
    box = Box.cube(length, periodic=periodic)
    serial = find_links(pos, nrm, box=box, kind=kind, expected_links=expected)
    assert n < neighbors.PARALLEL_MIN_N
    monkeypatch.setattr(neighbors, "PARALLEL_MIN_N", 1000)
    calls = []
    for name in ("_link_rows_par", "_cell_keys_par"):
        real = getattr(neighbors, name)
        monkeypatch.setattr(neighbors, name, lambda *a, _r=real, _n=name: calls.append(_n) or _r(*a))
    parallel = find_links(pos, nrm, box=box, kind=kind, expected_links=expected)
    assert {"_link_rows_par", "_cell_keys_par"} <= set(calls)  # the threaded, chunked pass ran
    old = numba.get_num_threads()
    try:
        numba.set_num_threads(1)
        one_thread = find_links(pos, nrm, box=box, kind=kind, expected_links=expected)
    finally:
        numba.set_num_threads(old)
    assert np.array_equal(parallel, serial) and np.array_equal(one_thread, serial)
    brute = find_links_brute_force(pos, nrm, box=box, kind=kind)
    assert len(serial) > 100 and np.array_equal(sort_edges(parallel), brute)


def test_bad_input_messages(rng):
    pos, nrm = _config(10, 3.0, rng)
    box = Box.cube(3.0)
    bad = pos.copy()
    bad[3, 1] = np.nan
    with pytest.raises(ValueError, match="row 3"):
        find_links(bad, nrm, box=box)
    zero = nrm.copy()
    zero[5] = 0
    with pytest.raises(ValueError, match="zero-length normal in row 5"):
        find_links(pos, zero, box=box)
    outside = pos.copy()
    outside[2] = [5.0, 0, 0]
    with pytest.raises(ValueError, match="particle 2"):
        find_links(outside, nrm, box=box)
    with pytest.raises(ValueError, match="smaller than twice"):
        find_links(pos, nrm, box=Box.cube(1.5, periodic=True))
    with pytest.raises(ValueError, match="empty"):
        find_links(np.zeros((0, 3)), np.zeros((0, 3)), box=box)


def test_non_unit_normals_are_normalised(rng):
    pos, nrm = _config(300, 3.5, rng)
    box = Box.cube(3.5)
    scaled = nrm * rng.uniform(0.1, 10, (300, 1))
    assert np.array_equal(find_links(pos, nrm, box=box), find_links(pos, scaled, box=box))
