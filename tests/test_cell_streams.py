"""``streams="cells"`` (issue 21, part 4: objects drawn directly in the link pass's cell order): the
same networks as the cell pass on any input (exact, against brute force), the same draw for any
number of threads, every group traced to the recorded entropy, and the same distribution as the
other streams (uniform centres and normals; <k>, S1 of the ring CP; fixed seeds, tolerances stated).

Group size and the serial/threaded thresholds are lowered so that small samples run many groups and
the threaded kernels."""

import numba
import numpy as np
import pytest
from scipy import stats

from tanglenet import clusters, models, neighbors, parallel_random
from tanglenet.geometry import Box, random_unit_vectors
from tanglenet.models import draw_configuration, sample
from tanglenet.neighbors import cell_layout, find_arc_links_brute_force, find_links, find_links_brute_force, sort_edges
from tanglenet.parallel_random import cell_configuration

ETA = 2.11


@pytest.fixture
def small_groups(monkeypatch):
    monkeypatch.setattr(models, "CELL_GROUP", 37)
    monkeypatch.setattr(neighbors, "PARALLEL_MIN_N", 1000)
    monkeypatch.setattr(clusters, "PARALLEL_MIN_N", 1000)
    before = numba.get_num_threads()
    yield
    numba.set_num_threads(before)


@pytest.mark.parametrize("model,periodic,eta", [("ring", False, ETA), ("ring", True, 3.0), ("sphere", False, 0.8),
                                                ("disk", True, 1.5)])
def test_edges_are_the_brute_force_ones(small_groups, model, periodic, eta):
    s = sample(model, 3000, eta, periodic=periodic, rng=12, streams="cells")
    bf = find_links_brute_force(s.positions, s.normals, box=s.box, kind=model)
    assert s.streams == "cells" and len(s.edges) > 500
    assert np.array_equal(sort_edges(s.edges), sort_edges(bf))
    # the same edges (rows and order) as the cell pass that sorts its input itself
    again = find_links(s.positions, s.normals, box=s.box, kind=model, expected_links=len(bf))
    assert np.array_equal(s.edges, again)
    labels, sizes = clusters.label_clusters(3000, bf)
    assert np.array_equal(np.sort(s.sizes), np.sort(sizes))


def test_carc_shapes_draw_in_cell_order_too(small_groups):
    s = sample("carc-a-72", 2000, 2.0, rng=3, streams="cells")
    shape = models.get_shape("carc-a-72")
    rows = neighbors.arc_orientations(s.normals[:, :3], s.normals[:, 3:6], shape.gap_cos)
    bf = find_arc_links_brute_force(s.positions, rows, box=s.box)
    assert len(bf) > 100 and np.array_equal(sort_edges(s.edges), sort_edges(bf))


@pytest.mark.skipif(numba.config.NUMBA_NUM_THREADS < 2, reason="numba has one thread")
@pytest.mark.parametrize("periodic", [False, True])
def test_same_network_for_any_thread_count(small_groups, periodic):
    out = []
    for threads in (1, 2):
        numba.set_num_threads(threads)
        out.append(sample("ring", 20_000, ETA, periodic=periodic, rng=20261217, streams="cells"))
    a, b = out
    assert np.array_equal(a.positions, b.positions) and np.array_equal(a.normals, b.normals)
    assert np.array_equal(a.edges, b.edges) and np.array_equal(a.labels, b.labels)
    box = models.box_for("ring", 20_000, ETA)
    cells = cell_layout(box, 1.0, 20_000)
    for threads in (1, 3):
        pos, nrm, _ = cell_configuration(20_000, box.lengths, cells, random_unit_vectors, entropy=5, spawn_key=(2,),
                                         group_cells=37, threads=threads)
        ref = draw_configuration("ring", 20_000, box, rng=5, streams="cells")
        assert np.array_equal(pos, ref[0]) and np.array_equal(nrm, ref[1])


def test_objects_lie_in_their_cells_in_the_pass_order():
    """Recomputing each centre's cell (the pass's own keys) gives the cells of ``start``, in order."""
    box = Box.cube(7.3)
    cells = cell_layout(box, 1.0, 4000)
    pos, nrm, start = cell_configuration(4000, box.lengths, cells, random_unit_vectors, entropy=9, group_cells=10)
    m = cells[0]
    row_of = np.empty((m[1], m[2]), dtype=np.int64)
    row_of[cells[1], cells[2]] = np.arange(m[1] * m[2])
    idx = np.minimum(np.floor(pos / np.asarray(box.lengths) * m).astype(np.int64), m - 1)
    key = row_of[idx[:, 1], idx[:, 2]] * m[0] + idx[:, 0]
    assert np.array_equal(key, np.repeat(np.arange(int(np.prod(m))), np.diff(start)))
    assert ((pos >= 0) & (pos < 7.3)).all() and np.allclose(np.linalg.norm(nrm, axis=1), 1.0)
    p0, n0, s0 = cell_configuration(0, box.lengths, cells, random_unit_vectors, entropy=9)
    assert p0.shape == (0, 3) and n0.shape == (0, 3) and s0[-1] == 0 and not s0.any()
    p0, n0, _ = cell_configuration(5, box.lengths, cells, lambda k, rng: None, entropy=9)
    assert p0.shape == (5, 3) and n0 is None


def test_every_group_traces_to_the_recorded_entropy():
    """Generator 0 of key (2,) gives the groups' counts; generator g + 1 group g (cell, place, normals)."""
    box = models.box_for("ring", 3000, ETA)
    cells = cell_layout(box, 1.0, 3000)
    pos, nrm, start = cell_configuration(3000, box.lengths, cells, random_unit_vectors, entropy=11, spawn_key=(2,),
                                         group_cells=50)
    ncell = int(np.prod(cells[0]))
    size = np.minimum(np.arange(0, ncell, 50) + 50, ncell) - np.arange(0, ncell, 50)
    g0 = np.random.Generator(np.random.PCG64(np.random.SeedSequence(11, spawn_key=(2, 0))))
    counts = g0.multinomial(3000, size / ncell)
    assert np.array_equal(np.add.reduceat(np.diff(start), np.arange(0, ncell, 50)), counts)
    g = 3  # group 3: its objects, its normals in the generator's order, then sorted by cell
    gen = np.random.Generator(np.random.PCG64(np.random.SeedSequence(11, spawn_key=(2, g + 1))))
    u = gen.random((counts[g], 4))
    n_ref = random_unit_vectors(int(counts[g]), rng=gen)
    lo = counts[:g].sum()
    order = np.argsort(np.minimum((u[:, 0] * 50).astype(np.int64), 49), kind="stable")
    assert np.array_equal(nrm[lo:lo + counts[g]], n_ref[order])


def test_same_distribution_as_the_other_streams():
    """Centres uniform (KS per axis, p > 1e-3), cell counts Poisson-like (dispersion within 5 sigma),
    normals uniform (|<n>| within 5 sigma); and ring CP <k>, S1 over 12 seeds at N = 20 000 equal to
    the block streams' within 4 combined standard errors (fixed seeds)."""
    box = models.box_for("ring", 200_000, ETA)
    cells = cell_layout(box, 1.0, 200_000)
    pos, nrm, start = cell_configuration(200_000, box.lengths, cells, random_unit_vectors, entropy=3)
    for d in range(3):
        assert stats.kstest(pos[:, d] / box.lengths[d], "uniform").pvalue > 1e-3
    c = np.diff(start)
    ncell = len(c)
    disp = c.var() / c.mean()
    assert abs(disp - 1.0) < 5 * np.sqrt(2.0 / ncell)
    assert abs(nrm.mean(axis=0)).max() < 5 * np.sqrt(1 / 3 / 200_000)
    k = {"cells": [], "blocks": []}
    s1 = {"cells": [], "blocks": []}
    for st in k:
        for seed in range(12):
            s = sample("ring", 20_000, ETA, rng=100 + seed, streams=st)
            k[st].append(s.summary.mean_degree)
            s1[st].append(s.summary.S1)
    for vals in (k, s1):
        a, b = np.array(vals["cells"]), np.array(vals["blocks"])
        se = np.sqrt(a.var(ddof=1) / len(a) + b.var(ddof=1) / len(b))
        assert abs(a.mean() - b.mean()) < 4 * se


def test_bad_cell_input():
    box = Box.cube(5.0)
    pos = np.random.default_rng(1).random((100, 3)) * 5.0
    nrm = random_unit_vectors(100, rng=np.random.default_rng(2))
    with pytest.raises(ValueError, match="cell_start must have 126 entries"):
        find_links(pos, nrm, box=box, cell_start=np.zeros(10, dtype=np.int64))
    with pytest.raises(ValueError, match="origin at 0"):
        find_links(pos + 1.0, nrm, box=Box((5.0, 5.0, 5.0), origin=(1.0, 1.0, 1.0)),
                   cell_start=np.r_[np.zeros(125, dtype=np.int64), 100])
    with pytest.raises(ValueError, match="must not decrease"):
        find_links(pos, nrm, box=box, cell_start=np.r_[0, 50, 10, np.full(122, 60), 100])
    with pytest.raises(ValueError, match="origin at 0"):
        draw_configuration("ring", 10, Box((5.0, 5.0, 5.0), origin=(1.0, 0.0, 0.0)), rng=1, streams="cells")
    with pytest.raises(ValueError, match="model 'er'"):
        sample("er", 100, 3.0, rng=1, streams="cells")
    with pytest.raises(ValueError, match="Generator"):
        sample("ring", 100, ETA, rng=np.random.default_rng(1), streams="cells")
    with pytest.raises(ValueError, match="group_cells must be >= 1, got 0"):
        cell_configuration(10, [2.0] * 3, cell_layout(Box.cube(2.0), 1.0, 10), random_unit_vectors, entropy=1,
                           group_cells=0)
    with pytest.raises(ValueError, match="the row order has 3 rows"):
        cell_configuration(10, [2.0] * 3, (np.array([2, 2, 2]), np.arange(3), np.arange(3)), random_unit_vectors,
                           entropy=1)
    assert parallel_random.CELL_GROUP == 16384


def test_cells_recorded_in_provenance():
    import tanglenet as tn
    net = tn.sample("ring", n=2000, eta=ETA, seed=4, streams="cells")
    assert net.provenance["streams"] == "cells" and net.provenance["group_cells"] == 16384


def test_sample_configuration_draws_in_the_grid_of_its_diameter():
    """sample_configuration passes its diameter on: the cells of a D = 2 sample are the pass's cells."""
    box, pos, nrm = models.sample_configuration("ring", 5000, ETA, rng=3, streams="cells", diameter=2.0)
    ref = draw_configuration("ring", 5000, box, rng=3, streams="cells", diameter=2.0)
    assert np.array_equal(pos, ref[0]) and np.array_equal(nrm, ref[1])
    assert not np.array_equal(pos, draw_configuration("ring", 5000, box, rng=3, streams="cells")[0])


@pytest.mark.parametrize("n,group_cells", [(3000, 50), (3000, 1 << 14), (7, 3), (0, 5)])
def test_normals_made_in_the_placement_pass_are_the_callable_ones(n, group_cells):
    """``unit_normals=True`` (rings, disks: ``Shape.unit_normal_draw``) gives bit for bit the centres,
    normals and cell starts of drawing the normals with ``random_unit_vectors`` per group, on one and two
    threads, empty groups included; shapes that draw their own orientations (C-arcs) keep the callable."""
    box = models.box_for("ring", max(n, 7), ETA)
    cells = cell_layout(box, 1.0, max(n, 7))
    ref = cell_configuration(n, box.lengths, cells, random_unit_vectors, entropy=17, spawn_key=(2,),
                             group_cells=group_cells)
    for threads in (1, 2):
        got = cell_configuration(n, box.lengths, cells, random_unit_vectors, entropy=17, spawn_key=(2,),
                                 group_cells=group_cells, threads=threads, unit_normals=True)
        assert all(np.array_equal(a, b) for a, b in zip(ref, got))
    from tanglenet.shapes import get_shape
    assert get_shape("ring").unit_normal_draw and get_shape("disk").unit_normal_draw
    assert not get_shape("sphere").unit_normal_draw
    assert not models.get_shape("carc-a-72").unit_normal_draw
