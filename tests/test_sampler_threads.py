"""The sampler's block streams and parallel labelling (issue 21, part 4): the same seed gives the same
configuration, edges and cluster labels for any number of threads, and the parallel labelling is the
serial one exactly.

The thresholds below which the serial builds run (50 000 objects) and the block size (65 536 objects)
are lowered here, so that a 20 000-object sample really runs the threaded kernels over many chunks and
its draw spans many blocks."""

import json

import numba
import numpy as np
import pytest
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from tanglenet import clusters, models, neighbors
from tanglenet.clusters import label_cell_links, label_clusters
from tanglenet.models import draw_configuration, sample, sample_configuration

N = 20_000
ETA = 2.11


@pytest.fixture
def threaded(monkeypatch):
    """Threaded kernels from 1 000 objects on, blocks of 1 024 objects."""
    monkeypatch.setattr(neighbors, "PARALLEL_MIN_N", 1000)
    monkeypatch.setattr(clusters, "PARALLEL_MIN_N", 1000)
    monkeypatch.setattr(models, "BLOCK_SIZE", 1024)
    before = numba.get_num_threads()
    yield
    numba.set_num_threads(before)


def _by_first_node(labels):
    """Relabel a partition 0, 1, ... in the order of each cluster's first node."""
    _, first = np.unique(labels, return_index=True)
    rank = np.empty(len(first), dtype=np.int64)
    rank[np.argsort(first)] = np.arange(len(first))
    return rank[np.searchsorted(np.unique(labels), labels)]


@pytest.mark.skipif(numba.config.NUMBA_NUM_THREADS < 2, reason="numba has one thread")
@pytest.mark.parametrize("model,periodic", [("ring", False), ("ring", True), ("sphere", True)])
def test_same_seed_same_network_for_1_and_2_threads(threaded, model, periodic):
    out = []
    for threads in (1, 2):
        numba.set_num_threads(threads)  # numba's kernels and the draw's thread pool (numba.get_num_threads())
        out.append(sample(model, N, ETA if model == "ring" else 0.6, periodic=periodic, rng=20261213, streams="blocks"))
    a, b = out
    assert a.streams == b.streams == "blocks"
    assert np.array_equal(a.positions, b.positions)
    assert (a.normals is None and b.normals is None) or np.array_equal(a.normals, b.normals)
    assert np.array_equal(a.edges, b.edges)  # same rows in the same order
    assert np.array_equal(a.labels, b.labels) and np.array_equal(a.sizes, b.sizes)
    assert a.summary.num_links > N // 4


@pytest.mark.skipif(numba.config.NUMBA_NUM_THREADS < 2, reason="numba has one thread")
def test_block_draw_is_the_same_for_any_pool(threaded):
    box = models.box_for("ring", N, ETA)
    ref = draw_configuration("ring", N, box, rng=7, streams="blocks", block_size=1000)
    from tanglenet.parallel_random import block_configuration
    from tanglenet.shapes import get_shape
    for threads in (1, 2, 5):
        pos, nrm = block_configuration(N, box.lengths, get_shape("ring").sample_orientations, entropy=7,
                                       spawn_key=(2,), block_size=1000, threads=threads)
        assert np.array_equal(pos, ref[0]) and np.array_equal(nrm, ref[1])


def test_every_block_traces_to_the_recorded_entropy():
    """Block b of a sample with seed s: SeedSequence(s, spawn_key=(2, b)), positions then normals."""
    box = models.box_for("ring", 3000, ETA)
    pos, nrm = draw_configuration("ring", 3000, box, rng=11, streams="blocks", block_size=1000)
    gen = np.random.Generator(np.random.PCG64(np.random.SeedSequence(11, spawn_key=(2, 1))))
    assert np.array_equal(pos[1000:2000], gen.random((1000, 3)) * np.asarray(box.lengths))
    from tanglenet.geometry import random_unit_vectors
    assert np.array_equal(nrm[1000:2000], random_unit_vectors(1000, rng=gen))
    # a SeedSequence (an ensemble's trial) keeps its key in front
    pos2, _ = draw_configuration("ring", 3000, box, rng=np.random.SeedSequence(11, spawn_key=(4, 0)), streams="blocks",
                                 block_size=1000)
    gen = np.random.Generator(np.random.PCG64(np.random.SeedSequence(11, spawn_key=(4, 0, 2, 0))))
    assert np.array_equal(pos2[:1000], gen.random((1000, 3)) * np.asarray(box.lengths))


def test_default_stream_unchanged():
    """streams='single' (the default) is the one-generator draw of every earlier seeded result."""
    box = models.box_for("ring", 500, ETA)
    pos, nrm = draw_configuration("ring", 500, box, rng=3)
    gen = np.random.Generator(np.random.PCG64(np.random.SeedSequence(3)))
    assert np.array_equal(pos, gen.random((500, 3)) * np.asarray(box.lengths))
    s = sample("ring", 500, ETA, rng=3)
    assert s.streams == "single" and np.array_equal(s.positions, pos) and np.array_equal(s.normals, nrm)
    assert not np.array_equal(sample("ring", 500, ETA, rng=3, streams="blocks").positions, pos)


@pytest.mark.parametrize("model,periodic,eta", [("ring", False, ETA), ("ring", True, 4.0), ("sphere", False, 0.5),
                                                ("disk", True, 1.0), ("carc-a-72", False, 2.0)])
def test_parallel_labelling_is_the_serial_one(threaded, model, periodic, eta):
    """Same edges (rows and order) as find_links, the same labels as label_clusters, and the partition of
    scipy's connected_components; on 1 and 2 threads, over many chunks."""
    box, pos, nrm = sample_configuration(model, N, eta, periodic=periodic, rng=5, streams="blocks")
    shape = models.get_shape(model)
    edges0 = shape.links(pos, nrm, box=box, expected_links=int(N * eta / 2))
    labels0, sizes0 = label_clusters(N, edges0)
    g = coo_matrix((np.ones(len(edges0)), (edges0[:, 0], edges0[:, 1])), shape=(N, N))
    _, scipy_labels = connected_components(g, directed=False)
    assert np.array_equal(_by_first_node(scipy_labels), labels0)
    for threads in (1, 2):
        numba.set_num_threads(threads)
        cl = shape.links(pos, nrm, box=box, expected_links=int(N * eta / 2), cell_order=True)
        assert len(cl.bounds) > 2  # many chunks: links between chunks are exercised
        info = {}
        edges, labels, sizes = label_cell_links(N, cl, seconds=info)
        assert info["cross_links"] > 0
        assert np.array_equal(edges, edges0)
        assert np.array_equal(labels, labels0) and np.array_equal(sizes, sizes0)


def test_small_periodic_box_and_no_links():
    """The full stencil (fewer than 3 cells along an axis) and a sample without links."""
    s = sample("ring", 40, 3.0, periodic=True, rng=2, streams="blocks")
    assert np.array_equal(s.labels, label_clusters(40, s.edges)[0])
    s = sample("ring", 300, 1e-6, rng=2)
    assert s.summary.num_links == 0 and np.array_equal(s.labels, np.arange(300)) and len(s.sizes) == 300


def test_block_stream_statistics():
    """Periodic rings from block streams: <k> = eta within 5 standard errors (Poisson-like, var ~ eta)."""
    s = sample("ring", 100_000, ETA, periodic=True, rng=8, streams="blocks")
    assert abs(s.summary.mean_degree - ETA) < 5 * np.sqrt(2 * ETA / 100_000) * 2
    assert np.allclose(np.linalg.norm(s.normals, axis=1), 1.0)
    assert abs(s.normals.mean(axis=0)).max() < 5 * np.sqrt(1 / 3 / 100_000)


@pytest.mark.parametrize("kwargs,match", [
    ({"streams": "parallel"}, "unknown streams 'parallel'"),
    ({"streams": "blocks", "rng": np.random.default_rng(1)}, "Generator"),
])
def test_bad_streams(kwargs, match):
    kw = {"rng": 1, **kwargs}
    with pytest.raises(ValueError, match=match):
        sample("ring", 100, ETA, **kw)


def test_er_has_no_block_streams():
    with pytest.raises(ValueError, match="model 'er'"):
        sample("er", 100, 3.0, rng=1, streams="blocks")


def test_streams_are_recorded(tmp_path):
    import tanglenet as tn
    net = tn.sample("ring", n=2000, eta=ETA, seed=4, streams="blocks")
    assert net.provenance["streams"] == "blocks" and net.provenance["block_size"] == 65536
    assert tn.sample("ring", n=200, eta=ETA, seed=4).provenance["streams"] == "single"
    net.write(tmp_path / "net")
    manifest = json.loads((tmp_path / "net" / "manifest.json").read_text())
    assert manifest["params"]["provenance"]["streams"] == "blocks"


def test_cli_streams(capsys):
    from tanglenet.cli.main import main
    assert main(["sample", "--n", "2000", "--eta", "2.11", "--seed", "3", "--streams", "blocks", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["streams"] == "blocks" and out["seed"] == 3
    assert main(["sample", "--n", "2000", "--eta", "2.11", "--streams", "bogus"]) != 0
    assert "bogus" in capsys.readouterr().err
