"""The public API (``import tanglenet as tn``): the same numbers as the command line, conversions
checked against networkx's and igraph's own metrics, files that round-trip and that ASE reads,
errors that name the bad value."""

import importlib
import json

import numpy as np
import pandas as pd
import pytest

import tanglenet as tn
from tanglenet.cli.main import main
from tanglenet.geometry import Box
from tanglenet.neighbors import find_links_brute_force
from tanglenet.view import ring_polylines


def cli_json(args, capsys):
    code = main(args + ["--json"])
    out = capsys.readouterr()
    assert code == 0, out.err
    return json.loads(out.out)


def _drop(d, *keys):
    return {k: v for k, v in d.items() if k not in keys}


@pytest.fixture(scope="module")
def ring_net():
    """A ring sample just above eta_c with a few hundred links: clusters of every size."""
    return tn.sample("ring", n=600, eta=2.3, seed=11)


# ---------------------------------------------------------------------------------------
# the same numbers as the command line
# ---------------------------------------------------------------------------------------

def test_sample_observables_equal_the_command_line(ring_net, capsys):
    d = cli_json(["sample", "--model", "ring", "--n", "600", "--eta", "2.3", "--seed", "11", "--observables", "all",
                  "--no-progress"], capsys)
    obs = ring_net.observables("all")
    c = ring_net.clusters().summary
    assert (c.S1, c.S2, c.chi, c.mean_degree, c.num_links, c.num_clusters) == \
        (d["S1"], d["S2"], d["chi"], d["mean_degree"], d["num_links"], d["num_clusters"])
    api = json.loads(json.dumps(obs))  # the CLI's JSON types
    assert api == {k: d[k] for k in api}  # every key the API returns, with the CLI's value
    assert set(api) >= {"P_k", "n_s", "spectrum", "eccentricity_mean", "clustering", "observables_seed"}


def test_analyze_equals_the_command_line(ring_net, tmp_path, capsys):
    path = tmp_path / "edges.csv"
    e = np.vstack([ring_net.edges, ring_net.edges[:3, ::-1]])  # three reversed duplicates
    pd.DataFrame({"i": e[:, 0], "j": e[:, 1]}).to_csv(path, index=False)
    d = cli_json(["analyze", str(path), "--n", "600", "--seed", "5", "--no-progress", "--details"], capsys)
    out = tn.analyze(path, n=600, seed=5, details=True)
    assert json.loads(json.dumps(out)) == d
    assert out["num_duplicate_edges"] == 3 and out["num_links"] == ring_net.num_links
    with pytest.raises(ValueError, match="duplicate"):
        tn.analyze(e, n=600, duplicates="error")


def test_links_equals_the_command_line_and_brute_force(rng, tmp_path, capsys):
    n, length = 300, 4.0
    pos = rng.random((n, 3)) * length
    nrm = rng.normal(size=(n, 3))
    cfg = tmp_path / "config.csv"
    pd.DataFrame(np.hstack([pos, nrm]), columns=["x", "y", "z", "nx", "ny", "nz"]).to_csv(cfg, index=False)
    for periodic in (False, True):
        args = ["links", str(cfg), "--out", str(tmp_path / "e.csv"), "--box", str(length), "--force"]
        cli_json(args + (["--periodic"] if periodic else []), capsys)
        cli_edges = pd.read_csv(tmp_path / "e.csv")[["i", "j"]].to_numpy()
        net = tn.links(cfg, box=length, periodic=periodic)
        assert np.array_equal(net.edges, cli_edges)
        brute = find_links_brute_force(pos, nrm / np.linalg.norm(nrm, axis=1, keepdims=True),
                                       box=Box.cube(length, periodic=periodic), kind="ring", radius=0.5)
        assert {tuple(sorted(p)) for p in brute.tolist()} == {tuple(p) for p in net.edges.tolist()}
        assert np.array_equal(tn.links(pos, nrm, box=Box.cube(length), periodic=periodic).edges, net.edges)
    # default box: the bounding region of the centres, as the command does
    cli_json(["links", str(cfg), "--out", str(tmp_path / "e.csv"), "--force"], capsys)
    assert np.array_equal(tn.links(pos, nrm).edges, pd.read_csv(tmp_path / "e.csv")[["i", "j"]].to_numpy())


def test_summarize_and_threshold_equal_the_command_line(tmp_path, capsys):
    """tn.summarize reads single-pass folders too (the table `tanglenet summarize` writes), and
    tn.threshold (of a grid sweep) is what `tanglenet threshold --json` prints."""
    from tanglenet.ensembles import NZSpec, run_nz
    from tanglenet.io import to_json

    folder = tmp_path / "nz"
    run_nz(NZSpec(model="ring", ns=(200, 400), samples=(3, 2), periodic=True, densities=(1.5, 2.0, 2.5)), folder,
           seed=2, progress=False)
    d = cli_json(["summarize", str(folder)], capsys)
    table = tn.summarize(folder)
    assert len(table) == 2 * 2 * 3 and list(table["samples"].unique()) == [3, 2]
    assert json.loads(to_json(table.to_dict(orient="records"), strict=True)) == d["rows"]
    sweep = tmp_path / "sweep"
    tn.sweep("er", n=[100, 400], eta="0.6:1.4:0.2", trials=4, out=sweep, workers=1, seed=3)
    rep = cli_json(["threshold", str(sweep), "--bootstrap", "20", "--no-collapse-fit", "--window", "0.5:1.5"], capsys)
    api = tn.threshold(sweep, bootstrap=20, collapse_fit=False, window="0.5:1.5")
    assert json.loads(to_json(api, strict=True)) == rep and "S2_S1_crossing" in rep["methods"]


def test_experiment_summarize_equals_the_command_line(capsys):
    from tanglenet.experiment.simulated import example_path

    path = example_path()
    meta = json.loads(example_path("meta").read_text())
    masses = {float(k): v for k, v in meta["particle_mass_g"].items()}
    d = cli_json(["experiment", "summarize", str(path), "--n-particles", "300", "--particle-mass",
                  ",".join(f"{k!r}:{v!r}" for k, v in masses.items())], capsys)
    res = tn.experiment.summarize(path, particle_mass=masses, n_particles=300)
    assert len(res.conditions) == 10
    assert json.loads(json.dumps(res.records(), allow_nan=True)) == d


# ---------------------------------------------------------------------------------------
# conversions against networkx's and igraph's own metrics
# ---------------------------------------------------------------------------------------

def test_networkx_metrics_agree(ring_net):
    nx = pytest.importorskip("networkx")
    G = ring_net.to_networkx()
    obs = ring_net.observables(["S1", "S2", "mean_degree", "clustering", "clustering_k2", "num_clusters", "P_k",
                                "n_s", "eccentricity_mean"])
    comps = sorted((len(c) for c in nx.connected_components(G)), reverse=True)
    assert G.number_of_nodes() == 600 and G.number_of_edges() == ring_net.num_links
    assert obs["num_clusters"] == len(comps)
    assert obs["S1"] == comps[0] / 600 and obs["S2"] == comps[1] / 600
    assert obs["mean_degree"] == pytest.approx(2 * G.number_of_edges() / 600, abs=1e-15)
    # the paper's C: mean over all N with C_i = 0 for k < 2 is networkx's default (count_zeros=True)
    assert obs["clustering"] == pytest.approx(nx.average_clustering(G), abs=1e-12)
    k2 = [v for v, k in G.degree() if k >= 2]
    assert obs["clustering_k2"] == pytest.approx(np.mean(list(nx.clustering(G, k2).values())), abs=1e-12)
    hist = nx.degree_histogram(G)
    assert np.allclose(obs["P_k"], np.array(hist) / 600)
    ns = dict(zip(obs["n_s"]["s"], obs["n_s"]["n_s"]))
    assert sum(ns[s] * s for s in ns) * 600 == pytest.approx(600)  # n_s per node, sizes weighted
    largest = G.subgraph(max(nx.connected_components(G), key=len))
    assert obs["eccentricity_mean"] == pytest.approx(np.mean(list(nx.eccentricity(largest).values())), abs=1e-12)
    labels = ring_net.clusters().labels
    assert all(G.nodes[v]["cluster"] == labels[v] for v in G)
    assert np.allclose(G.nodes[0]["pos"], ring_net.positions[0]) and G.graph["seed"] == 11


def test_igraph_metrics_agree(ring_net):
    ig = pytest.importorskip("igraph")
    g = ring_net.to_igraph()
    obs = ring_net.observables(["S1", "clustering", "num_clusters", "eccentricity_mean", "P_k"])
    sizes = sorted(g.connected_components().sizes(), reverse=True)
    assert g.vcount() == 600 and g.ecount() == ring_net.num_links and not g.is_directed()
    assert sizes == ring_net.clusters().sizes.tolist() and obs["num_clusters"] == len(sizes)
    assert obs["clustering"] == pytest.approx(np.mean(g.transitivity_local_undirected(mode="zero")), abs=1e-12)
    assert np.allclose(obs["P_k"], np.bincount(g.degree()) / 600)
    big = g.connected_components().giant()
    assert obs["eccentricity_mean"] == pytest.approx(np.mean(big.eccentricity()), abs=1e-12)
    assert np.allclose(g.vs["x"], ring_net.positions[:, 0]) and isinstance(g, ig.Graph)


def test_to_pandas_and_clusters_are_consistent(ring_net):
    nodes, edges = ring_net.to_pandas()
    c = ring_net.clusters()
    assert list(nodes.columns) == ["x", "y", "z", "nx", "ny", "nz", "r", "degree", "cluster"]
    assert (nodes["degree"].sum(), len(edges)) == (2 * ring_net.num_links, ring_net.num_links)
    assert np.array_equal(np.bincount(c.labels), c.sizes) and np.all(np.diff(c.sizes) <= 0)
    # both ends of every edge in the same cluster
    assert (c.labels[edges["i"]] == c.labels[edges["j"]]).all()


# ---------------------------------------------------------------------------------------
# files
# ---------------------------------------------------------------------------------------

@pytest.mark.parametrize("fmt", ["csv", "parquet"])
def test_write_read_round_trip(ring_net, tmp_path, fmt):
    back = tn.read(ring_net.write(tmp_path / "net", format=fmt))
    assert np.array_equal(back.edges, ring_net.edges) and back.box == ring_net.box
    assert np.allclose(back.positions, ring_net.positions, rtol=0, atol=1e-12)
    assert np.allclose(back.normals, ring_net.normals, rtol=0, atol=1e-12)
    assert back.provenance == ring_net.provenance
    assert back.observables(["S1", "chi"]) == ring_net.observables(["S1", "chi"])  # same seed stream
    # the files are the command line's formats
    assert np.array_equal(tn.links(tmp_path / "net" / f"configuration.{fmt}", box=ring_net.box).edges,
                          ring_net.edges)


def test_read_refuses_other_folders(tmp_path):
    (tmp_path / "manifest.json").write_text(json.dumps({"kind": "tanglenet.sweep", "params": {}}))
    with pytest.raises(ValueError, match="tanglenet.sweep"):
        tn.read(tmp_path)
    with pytest.raises(ValueError, match="no manifest"):
        tn.read(tmp_path / "nothing")


def test_extended_xyz_reads_back_with_ase(tmp_path):
    ase_io = pytest.importorskip("ase.io")
    net = tn.sample("ring", n=200, eta=2.0, seed=3, periodic=True)
    atoms = ase_io.read(net.write_xyz(tmp_path / "rings.xyz"), format="extxyz")
    assert len(atoms) == 200 and atoms.pbc.all()
    assert np.allclose(atoms.cell.lengths(), net.box.lengths) and np.allclose(atoms.cell.angles(), 90)
    assert np.allclose(atoms.positions, net.positions, atol=1e-8)
    assert np.allclose(atoms.arrays["normal"], net.normals, atol=1e-8)
    assert np.array_equal(atoms.arrays["cluster"], net.clusters().labels)
    assert np.allclose(atoms.arrays["radius"], 0.5) and atoms.info["model"] == "ring"
    spheres = tn.sample("sphere", n=20, eta=1.0, seed=1)
    atoms = ase_io.read(spheres.write_xyz(tmp_path / "s.xyz"), format="extxyz")
    assert "normal" not in atoms.arrays and not atoms.pbc.any()
    with pytest.raises(ValueError, match="no positions"):
        tn.sample("er", n=20, eta=1.0, seed=1).write_xyz(tmp_path / "er.xyz")


# ---------------------------------------------------------------------------------------
# the 3D view
# ---------------------------------------------------------------------------------------

def test_ring_polylines_lie_on_the_rings(rng):
    pos, nrm, r = rng.random((5, 3)), rng.normal(size=(5, 3)), rng.random(5) + 0.1
    pts = ring_polylines(pos, nrm, r, segments=12).reshape(5, 14, 3)
    unit = nrm / np.linalg.norm(nrm, axis=1, keepdims=True)
    d = pts[:, :13] - pos[:, None]
    assert np.allclose(np.linalg.norm(d, axis=2), r[:, None])
    assert np.allclose(np.einsum("ijk,ik->ij", d, unit), 0)
    assert np.allclose(pts[:, 0], pts[:, 12]) and np.isnan(pts[:, 13]).all()
    with pytest.raises(ValueError, match="segments"):
        ring_polylines(pos, nrm, r, segments=2)


def test_view_colours_the_largest_clusters(ring_net):
    pytest.importorskip("plotly")
    fig = ring_net.view(num_coloured=3, segments=8)
    c = ring_net.clusters()
    names = [t.name for t in fig.data]
    assert names[:3] == [f"cluster {k} ({c.sizes[k]} rings)" for k in range(3)] and names[-1] == "box"
    assert names[3] == f"other clusters ({600 - c.sizes[:3].sum()} rings)"
    for k in range(3):  # 8 segments + closing point + gap per ring
        assert len(fig.data[k].x) == 10 * c.sizes[k]
    with pytest.raises(ValueError, match="no normals"):
        tn.sample("sphere", n=10, eta=1.0, seed=1).view()


# ---------------------------------------------------------------------------------------
# sweeps, thresholds, seeds, errors
# ---------------------------------------------------------------------------------------

def test_sweep_is_the_store_and_reproducible(tmp_path):
    a = tn.sweep("ring", n="60,120", eta=[1.5, 2.5], trials=2, out=tmp_path / "a", workers=1, seed=9)
    b = tn.sweep("ring", n=[60, 120], eta="1.5:2.5:1.0", trials=2, out=tmp_path / "b", workers=1, seed=9)
    pd.testing.assert_frame_equal(a, b)
    assert len(a) == 8 and json.loads((tmp_path / "a" / "manifest.json").read_text())["entropy"] == 9
    s = tn.summarize(tmp_path / "a")
    assert s["trials"].tolist() == [2] * 4
    assert np.allclose(s["S1"], a.groupby(["n", "eta"])["S1"].mean().to_numpy())


def test_a_fresh_seed_is_recorded_and_repeats_the_draw():
    net = tn.sample("disk", n=300, eta=1.5)
    again = tn.sample("disk", n=300, eta=1.5, seed=net.provenance["seed"])
    assert np.array_equal(net.edges, again.edges) and np.array_equal(net.positions, again.positions)
    out = tn.analyze(net.edges, n=300, observables="eccentricity_mean")
    assert out["seed"] >= 0


@pytest.mark.parametrize("call, needle", [
    (lambda: tn.sample("ring", n=0, eta=2.0), "N must be"),
    (lambda: tn.sample("torus", n=10, eta=2.0), "torus"),
    (lambda: tn.sample("ring", n=10, eta=2.0, seed=-3), "-3"),
    (lambda: tn.links([[0, 0, 0]], [[0, 0, 0]]), "zero-length normal"),
    (lambda: tn.links([[0, 0, 0]], [[0, 0, 1]], periodic=True), "needs box"),
    (lambda: tn.links([[0, 0, 0]], [[0, 0, 1]], radius=-1.0), "-1.0"),
    (lambda: tn.links([[0, 0, 0]]), "normals"),
    (lambda: tn.analyze([[0, 7]], n=3), "7"),
    (lambda: tn.analyze([[0, 1]], n=3, spectrum_method="fast"), "'fast'"),
    (lambda: tn.sweep(n=[10], eta=[1.0], out="/nonexistent/x", workers=0), "workers must be >= 1, got 0"),
    (lambda: tn.sweep(n="10,ten", eta=[1.0], out="/nonexistent/x"), "'ten'"),
    (lambda: tn.threshold(".", bootstrap=5), "bootstrap must be an integer between 10 and 100000, got 5"),
    (lambda: tn.threshold(".", window="2:1"), "'2:1'"),
    (lambda: tn.Network.from_edges(3, [[0, 1]]).write("/tmp/x", format="hdf5"), "'hdf5'"),
])
def test_bad_input_names_the_value(call, needle):
    with pytest.raises(ValueError, match=needle.replace("(", r"\(").replace("'", "'")):
        call()


# ---------------------------------------------------------------------------------------
# the names
# ---------------------------------------------------------------------------------------

def test_the_public_names():
    assert {"sample", "links", "analyze", "read", "sweep", "summarize", "threshold", "Network", "dem",
            "experiment"} <= set(tn.__all__)
    assert callable(tn.sweep) and tn.sweep is importlib.import_module("tanglenet.api").sweep
    # the single-pass module is still there, imported by name
    assert hasattr(importlib.import_module("tanglenet.sweep"), "sample_sweep")
    assert callable(tn.dem.run) and callable(tn.dem.lift) and callable(tn.experiment.summarize)
    assert hasattr(importlib.import_module("tanglenet.dem.run"), "DemRun")
    assert hasattr(importlib.import_module("tanglenet.dem.lift"), "LiftConfig")
    with pytest.raises(AttributeError, match="nothing_here"):
        tn.nothing_here  # noqa: B018
