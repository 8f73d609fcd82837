"""`tanglenet analyze` and `tanglenet sample --observables`: JSON keys, values, clear errors."""

import json

import numpy as np
import pandas as pd
import pytest

from tanglenet import observables as ob
from tanglenet.cli.main import main
from tanglenet.models import sample


def run(args, capsys):
    code = main(args)
    out = capsys.readouterr()
    return code, out.out, out.err


def write_edges(path, edges):
    edges = np.asarray(edges, dtype=np.int64).reshape(-1, 2)
    pd.DataFrame({"i": edges[:, 0], "j": edges[:, 1]}).to_csv(path, index=False)
    return str(path)


def test_analyze_all_matches_the_library(tmp_path, capsys):
    s = sample("ring", 600, 2.5, rng=4)
    f = write_edges(tmp_path / "edges.csv", s.edges)
    code, out, err = run(["analyze", f, "--n", "600", "--json"], capsys)
    assert code == 0, err
    d = json.loads(out)
    lib = ob.compute_observables(600, s.edges)
    for k in ob.OBSERVABLES:
        assert d[k] == pytest.approx(lib[k]) if isinstance(lib[k], float) else d[k] == lib[k]
    assert d["n"] == 600 and d["num_links"] == len(s.edges) and d["num_duplicate_edges"] == 0


def test_analyze_links_output_round_trip(tmp_path, capsys):
    """The table `tanglenet links` writes is what `analyze` reads."""
    rng = np.random.default_rng(8)
    pos = rng.random((300, 3)) * 4.0
    v = rng.normal(size=(300, 3))
    v /= np.linalg.norm(v, axis=1)[:, None]
    cfg = pd.DataFrame({"x": pos[:, 0], "y": pos[:, 1], "z": pos[:, 2], "nx": v[:, 0], "ny": v[:, 1], "nz": v[:, 2]})
    cfg.to_csv(tmp_path / "cfg.csv", index=False)
    code, _, err = run(["links", str(tmp_path / "cfg.csv"), "--out", str(tmp_path / "links.csv"), "--box", "4.0"],
                       capsys)
    assert code == 0, err
    code, out, err = run(["analyze", str(tmp_path / "links.csv"), "--n", "300", "--observables", "S1,mean_degree",
                          "--json"], capsys)
    assert code == 0, err
    d = json.loads(out)
    e = pd.read_csv(tmp_path / "links.csv")[["i", "j"]].to_numpy()
    assert d["mean_degree"] == pytest.approx(2 * len(e) / 300)
    assert d["S1"] == ob.largest_cluster_fraction(300, e)


def test_analyze_reports_and_merges_duplicates(tmp_path, capsys):
    f = write_edges(tmp_path / "dup.csv", [(0, 1), (1, 2), (1, 0), (0, 1)])
    code, out, err = run(["analyze", f, "--n", "4", "--observables", "mean_degree,num_clusters", "--json"], capsys)
    assert code == 0, err
    d = json.loads(out)
    assert d["num_duplicate_edges"] == 2 and d["num_links"] == 2
    assert d["mean_degree"] == 1.0 and d["num_clusters"] == 2
    code, _, err = run(["analyze", f, "--n", "4", "--duplicates", "error", "--json"], capsys)
    assert code == 2 and "2 duplicate edge" in err


def test_analyze_extras_and_details(tmp_path, capsys):
    f = write_edges(tmp_path / "p.csv", [(0, 1), (1, 2), (2, 3), (3, 4)])
    code, out, err = run(["analyze", f, "--n", "6", "--observables", "eccentricity_mean,eccentricity_node,motifs,"
                          "poisson_distance", "--node", "0", "--details", "--json"], capsys)
    assert code == 0, err
    d = json.loads(out)
    assert d["eccentricity_mean"] == pytest.approx(3.2) and d["eccentricity_node"] == 4
    assert d["eccentricity_method"] == "exact" and d["largest_cluster_size"] == 5
    assert d["motifs"]["num_isolated"] == 1 and d["poisson_distance_expected"] > 0
    assert "num_nodes" not in d  # the same as n


@pytest.mark.parametrize("rows, args, needle", [
    ([(0, 7)], [], "outside 0..4"),
    ([(2, 2)], [], "self-loop"),
    ([(0, 1)], ["--observables", "S1,foo"], "unknown observable 'foo'"),
    ([(0, 1)], ["--duplicates", "drop"], "duplicates must be"),
])
def test_analyze_errors(tmp_path, capsys, rows, args, needle):
    f = write_edges(tmp_path / "bad.csv", rows)
    code, _, err = run(["analyze", f, "--n", "5", "--json", *args], capsys)
    assert code == 2 and err.startswith("tanglenet: error:") and needle in err


def test_analyze_missing_file_and_empty_edge_table(tmp_path, capsys):
    code, _, err = run(["analyze", str(tmp_path / "none.csv"), "--n", "5", "--json"], capsys)
    assert code == 2 and "not found" in err
    (tmp_path / "empty.csv").write_text("i,j\n")
    code, out, err = run(["analyze", str(tmp_path / "empty.csv"), "--n", "3", "--json"], capsys)
    assert code == 0, err
    d = json.loads(out)
    assert d["num_clusters"] == 3 and d["clustering_k2"] is None and d["P_k"] == [1.0]


def test_sample_with_observables(capsys):
    code, out, err = run(["sample", "--model", "er", "--n", "500", "--eta", "2", "--seed", "9",
                          "--observables", "all", "--json"], capsys)
    assert code == 0, err
    d = json.loads(out)
    assert set(ob.OBSERVABLES) <= set(d)
    s = sample("er", 500, 2.0, rng=9)
    assert d["clustering"] == pytest.approx(ob.mean_clustering(500, s.edges))
    assert d["eccentricity_mean"] == pytest.approx(ob.mean_eccentricity(500, s.edges))


def test_sample_all_reports_the_method_of_each_observable(capsys):
    code, out, err = run(["sample", "--model", "ring", "--n", "3000", "--eta", "4", "--seed", "3",
                          "--observables", "all", "--spectrum-method", "kpm", "--json"], capsys)
    assert code == 0, err
    d = json.loads(out)
    assert set(d["methods"]) == set(ob.OBSERVABLES)
    assert d["methods"]["spectrum"] == "kpm" and d["spectrum"]["method"] == "kpm"
    assert d["methods"]["eccentricity_mean"] == "exact" and d["methods"]["clustering"] == "exact"
    assert d["observables_seed"] == {"entropy": 3, "spawn_key": [2]}


def test_dense_spectrum_that_would_not_fit_is_refused_with_exit_2(tmp_path, capsys, monkeypatch):
    import tanglenet.resources as res

    monkeypatch.setattr(res, "available_memory", lambda: 8 * 2**30)
    n = 100_000
    f = write_edges(tmp_path / "path.csv", np.column_stack([np.arange(n - 1), np.arange(1, n)]))
    code, out, err = run(["analyze", f, "--n", str(n), "--observables", "spectrum", "--spectrum-method", "exact",
                          "--json"], capsys)
    assert code == 2 and out == ""
    assert err.startswith("tanglenet: error:") and err.count("\n") == 1
    assert "100000 nodes needs about 149.0 GiB" in err and "--spectrum-method kpm" in err


def test_progress_lines_when_not_a_terminal():
    import io

    from tanglenet.progress import progress

    buf = io.StringIO()
    with progress(10, "work", stream=buf, delay=0.0, interval=0.0) as bar:
        for _ in range(10):
            bar.update(1)
    text = buf.getvalue()
    assert "\r" not in text and text.endswith("\n") and "work: 100% 10/10" in text.splitlines()[-1]
    quiet = io.StringIO()
    with progress(10, "work", stream=quiet, delay=60.0) as bar:   # a part faster than the delay: silent
        bar.update(10)
    assert quiet.getvalue() == ""
