"""The DEM runs shipped with the package (tanglenet/data/dem) and the figures/tables drawn from
them (tanglenet.study.dem.shipped_stage): no LAMMPS needed."""

import json

import numpy as np
import pandas as pd
import pytest

from tanglenet.dem.shipped import shipped_root, shipped_runs
from tanglenet.study.dem import shipped_groups, shipped_lifts, shipped_provenance, shipped_stage, shipped_table


def test_every_shipped_run_is_complete_and_traceable():
    runs = shipped_runs()
    assert runs, f"nothing shipped under {shipped_root()}"
    for info in runs:
        folder = shipped_root() / info["folder"].split("/")[-1]
        man = json.loads((folder / "manifest.json").read_text())
        assert man["entropy"] == info["entropy"] and man["params"]["n"] == info["n"]
        assert man.get("git_revision") and man.get("lammps_version")
        obs = pd.read_csv(folder / "observables.csv")
        # every snapshot time has its observables, its particle table and its network
        assert sorted(obs["t"]) == sorted(info["times"])
        for t in info["times"]:
            stem = f"t{t:.6f}"
            snap = pd.read_parquet(folder / "snapshots" / f"{stem}.parquet")
            edges = pd.read_parquet(folder / "networks" / f"{stem}.parquet")
            assert len(snap) == info["n"]
            assert np.allclose(np.linalg.norm(snap[["nx", "ny", "nz"]].to_numpy(), axis=1), 1.0, atol=1e-6)
            # the observables were computed from this network: <k> = 2M/N
            row = obs[np.isclose(obs["t"], t)].iloc[0]
            assert row["mean_degree"] == pytest.approx(2 * len(edges) / info["n"], rel=1e-9)
    # no two shipped runs of the same N share a random stream (entropy, spawn key)
    keys = [(i["entropy"], tuple(json.loads((shipped_root() / i["folder"].split("/")[-1] / "manifest.json")
                                            .read_text())["params"]["spawn_key"]), i["n"]) for i in runs]
    assert len(set(keys)) == len(keys)


def test_the_table_is_the_mean_and_standard_error_over_seeds():
    groups = shipped_groups()
    table = shipped_table(groups)
    label, folders = next(iter(groups.items()))
    obs = pd.concat([pd.read_csv(f / "observables.csv") for f in folders])
    assert obs.groupby("t").size().max() == len(folders) > 1
    for t, g in obs.groupby("t"):
        row = table[(table["label"] == label) & np.isclose(table["t"], t)].iloc[0]
        # the seeds that reached t (a run shaken on to a later t than its replicas counts there alone)
        assert row["seeds"] == len(g) <= len(folders)
        assert row["S1"] == pytest.approx(g["S1"].mean())
        if len(g) > 1:
            assert row["S1_sem"] == pytest.approx(g["S1"].std(ddof=1) / np.sqrt(len(g)))
    assert {p["run"] for p in shipped_provenance(groups)} == {f.name for fs in groups.values() for f in fs}


def test_shipped_stage_draws_from_the_tables(tmp_path, monkeypatch):
    """Every figure of the shipped runs is drawn without failing, inside a reproduce run whose
    ring_fss stage gave eta(<k>; N) fits (here a stub, eta_eff = <k>); among them Fig. 4e,f as the
    paper draws it (dem_shipped_fss_lifted): the lifts of theta = 20 deg only, at N = 500 and 1400
    since session 19, each lift once."""
    from tanglenet.dem.results import effective_density_points
    from tanglenet.study import lift_figures as pl

    root = tmp_path / "run"
    (root / "stages").mkdir(parents=True)
    (root / "manifest.json").write_text(json.dumps({"kind": "tanglenet.reproduce"}))
    fits = {"500": {"p1": 1.0, "p2": 0.0, "p3": 1.0, "k_range": [0.5, 6.0]}}
    (root / "stages" / "ring_fss.json").write_text(json.dumps({"fits": fits}))
    calls = []
    real = pl.effective_density_collapse
    monkeypatch.setattr(pl, "effective_density_collapse",
                        lambda groups, f, **kw: calls.append((groups, kw.get("states"))) or real(groups, f, **kw))
    res = shipped_stage(root / "dem")
    assert res["available"]
    for stem, ref in res["figures"].items():
        assert (root / "dem" / ref).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", stem
    assert not any(why.startswith("failed") for why in res["figures_skipped"].values()), res["figures_skipped"]
    assert {"dem_shipped_fss", "dem_shipped_fss_lifted"} <= set(res["figures"]), res["figures_skipped"]
    groups = next(g for g, st in calls if st == ("lifted",))
    manifests = [json.loads((r / "manifest.json").read_text())["params"] for fs in groups.values() for r in fs]
    assert {m["theta"] for m in manifests} == {20.0} and {500, 1400} <= {m["n"] for m in manifests}
    pts = effective_density_points(groups, fits, states=("lifted",))
    assert len(pts) == sum(1 for fs in groups.values() for r in fs for _ in r.glob("lift_t*/summary.json"))
    assert shipped_stage(tmp_path / "none", root=tmp_path / "empty")["available"] is False


def test_shipped_lifts_are_tabled_beside_their_snapshots_with_bond_prediction():
    groups = shipped_groups()
    lifted = [(r, p) for fs in groups.values() for r in fs for p in sorted(r.glob("lift_t*"))
              if (p / "summary.json").exists()]
    # the package ships lifts (N = 500, t = 1 s, five angles): losing them is a failure, not a skip
    assert len(lifted) >= 5, [str(p) for _, p in lifted]
    lifts, bonds = shipped_lifts(groups)
    assert len(lifts) == len(lifted) and len(bonds) == 3 * len(lifted)
    for run, folder in lifted:
        summary = json.loads((folder / "summary.json").read_text())
        # every particle of the snapshot is in exactly one lifted cluster
        assert sum(summary["cluster_sizes"]) == summary["n"]
        row = lifts[(lifts["run"] == str(run)) & np.isclose(lifts["t"], summary["t"])].iloc[0]
        assert row["S1"] == summary["S1"] and row["mean_degree"] == summary["mean_degree"]
        obs = pd.read_csv(run / "observables.csv")
        assert row["ic_S1"] == pytest.approx(float(obs.loc[np.isclose(obs["t"], summary["t"]), "S1"].iloc[0]))
        b = bonds[(bonds["run"] == run.name) & np.isclose(bonds["t"], summary["t"])].set_index("criterion")
        # Hopf keeps every in-container link, the arc criteria a subset; (b)'s gap is narrower than (a)'s
        assert b.loc["hopf", "kept"] == b.loc["hopf", "hopf_links"] == len(pd.read_parquet(
            run / "networks" / f"t{summary['t']:.6f}.parquet"))
        assert b.loc["a", "kept"] <= b.loc["b", "kept"] <= b.loc["hopf", "kept"]
        assert b.loc["hopf", "recall_co_member"] == 1.0
        assert b.loc["hopf", "precision_co_member"] == b.loc["hopf", "co_member_rate"]


def test_clustering_and_lifted_cluster_sizes_of_the_shipped_networks_match_networkx():
    """Fig. 3e,g tables against an independent implementation (networkx; C_i = 0 for k < 2,
    averaged over all N, as the paper's Methods), and n_s summing to one particle per particle."""
    import networkx as nx

    from tanglenet.dem.results import clustering_table, lifted_cluster_sizes, load_lifts

    groups = shipped_groups()
    tab = clustering_table(groups)
    runs = {r.name: r for fs in groups.values() for r in fs}
    assert set(tab["state"]) == {"in-container", "lifted"}
    # one in-container row per snapshot of every shipped run (computed from the network where the
    # observables predate the column)
    assert (tab["state"] == "in-container").sum() == sum(len(pd.read_csv(r / "observables.csv")) for r in runs.values())
    checked = 0
    for _, row in tab.iterrows():
        run = runs[row["run"]]
        if row["state"] == "lifted":
            e = pd.read_parquet(run / f"lift_t{row['t']:.6f}" / "edges.parquet")[["i", "j"]].to_numpy()
        else:
            e = pd.read_parquet(run / "networks" / f"t{row['t']:.6f}.parquet")[["i", "j"]].to_numpy()
        if checked >= 12 and row["state"] == "in-container":
            continue
        g = nx.Graph()
        g.add_nodes_from(range(int(row["n"])))
        g.add_edges_from(map(tuple, e))
        assert row["clustering"] == pytest.approx(nx.average_clustering(g), abs=1e-12), (row["run"], row["t"])
        assert row["mean_degree"] == pytest.approx(2 * g.number_of_edges() / row["n"], rel=1e-12)
        checked += 1
    sizes = lifted_cluster_sizes(groups, mean_degree=2.1)
    assert len(sizes) == sum(1 for fs in groups.values() if any(load_lifts(r) for r in fs))
    for d in sizes:
        assert float(np.sum(d["s"] * d["n_s"])) == pytest.approx(1.0, abs=1e-12)
        lf = next(x for x in load_lifts(runs[d["run"]]) if np.isclose(x.t, d["t"]))
        g = nx.Graph()
        g.add_nodes_from(range(lf.n))
        g.add_edges_from(map(tuple, lf.edges))
        assert d["giant"] == max(len(c) for c in nx.connected_components(g))


def test_lifted_spectra_are_exact_and_their_references_share_n_and_mean_degree():
    """Fig. 3f: the DEM panel is the exact spectrum of the lifted network (trace A = 0 and
    trace A^2 = 2M: the first two moments), and the ring / ER references are drawn at the same N
    and <k> from the recorded entropy (the same seed gives the same figure)."""
    from tanglenet.dem.results import load_lifts
    from tanglenet.observables import adjacency_eigenvalues
    from tanglenet.study.dem import lifted_spectra

    groups = shipped_groups()
    a = lifted_spectra(groups, entropy=7, samples=3, max_panels=2)
    b = lifted_spectra(groups, entropy=7, samples=3, max_panels=2)
    assert [d["theta"] for d in a] == sorted(d["theta"] for d in a) and len(a) == 2
    lifts = {(lf.theta, lf.t): lf for fs in groups.values() for r in fs for lf in load_lifts(r)}
    for da, db in zip(a, b):
        lf = lifts[(da["theta"], da["t"])]
        ev = adjacency_eigenvalues(lf.n, lf.edges, part="all")
        assert ev.size == lf.n and abs(ev.sum()) < 1e-8 and np.sum(ev ** 2) == pytest.approx(2 * len(lf.edges), rel=1e-9)
        dem = next(v for k, v in da["spectra"].items() if k.startswith("DEM"))
        assert np.sum(dem.density) * np.mean(np.diff(dem.bins)) == pytest.approx(1.0, rel=1e-9)
        for key in da["spectra"]:
            assert np.array_equal(da["spectra"][key].density, db["spectra"][key].density), key


def test_a_broken_or_foreign_shipped_run_is_left_out_with_its_reason(tmp_path):
    """Bad input (issue 18): a shipped folder from another version or with a file missing is named
    with the reason, and the panels are drawn from the rest; none usable: the stage says why."""
    import shutil

    from tanglenet.dem.shipped import check_shipped

    root = tmp_path / "dem"
    for info in shipped_runs()[:3]:
        shutil.copytree(info["folder"], root / info["folder"].split("/")[-1])
    a, b, c = sorted(p.name for p in root.iterdir())
    meta = json.loads((root / a / "shipped.json").read_text())
    (root / a / "shipped.json").write_text(json.dumps(dict(meta, format=99)))
    (root / b / "observables.csv").unlink()
    assert check_shipped(root / c) == (json.loads((root / c / "shipped.json").read_text()), None)
    assert "another version" in check_shipped(root / a)[1] and "format 99" in check_shipped(root / a)[1]
    assert "missing observables.csv" in check_shipped(root / b)[1]
    res = shipped_stage(tmp_path / "out", root=root)
    assert res["available"] and [p["folder"] for p in res["unusable"]] == [a, b]
    assert [r.name for fs in shipped_groups(root).values() for r in fs] == [c]
    (root / c / "networks" / sorted(p.name for p in (root / c / "networks").iterdir())[0]).unlink()
    res = shipped_stage(tmp_path / "out2", root=root)
    assert res["available"] is False and "missing networks/" in res["reason"] and a in res["reason"]


def test_shipped_degree_time_draws_only_determined_fits_and_lays_out_cleanly(tmp_path):
    """Fig. 2d from the shipped runs: no matplotlib warning (the old figure warned "constrained_layout
    not applied"), a curve only for the series whose Eq. 2 fit determines its parameters (N = 500,
    theta = 20 and 112 deg, four seeds each (five at 112 deg since session 20); N = 4000, one seed at four times since session 9; N = 500,
    theta = 98 deg, one seed at five times since session 10, two since session 20; N = 1400, two seeds at four times since
    session 13, one seed gave t0 = 0.85 +- 1.4 s), and "not determined" with the reason for the others
    (one seed at three times; the N = 500 lifted series at 20 deg, t0 = 1e-05 +- 5 s)."""
    import warnings

    from tanglenet.dem.results import mean_degree_fits
    from tanglenet.study.lift_figures import mean_degree_evolution

    groups = shipped_groups()
    fits = mean_degree_fits(groups)
    drawn = {(label, state) for label, d in fits.items() for state, f in d.items() if not isinstance(f, str)}
    assert drawn == {("N = 500, θ = 20° (4 seeds)", "in-container"), ("N = 500, θ = 112° (5 seeds)", "in-container"),
                     ("N = 4000, θ = 20° (1 seed)", "in-container"), ("N = 500, θ = 98° (2 seeds)", "in-container"),
                     ("N = 1400, θ = 20° (2 seeds)", "in-container")}
    for label, state in drawn:
        f = fits[label][state]
        assert f.undetermined is None and 0 < f.alpha < 5 and f.t0_relative_error < 1
    assert fits["N = 500, θ = 20° (4 seeds)"]["lifted"].startswith("not determined: t0")
    assert "one replica" in fits["N = 500, θ = 72° (1 seed)"]["in-container"]
    with warnings.catch_warnings():
        warnings.simplefilter("error", UserWarning)
        ax = mean_degree_evolution(groups, fits=fits, path=tmp_path / "k_t")
        ax.figure.canvas.draw()
    assert (tmp_path / "k_t.png").exists()
    curves = [ln for ln in ax.lines if len(ln.get_xdata()) == 200]
    assert len(curves) == len(drawn)
    text = "\n".join(t.get_text() for t in ax.texts)
    assert text.count("not determined") == sum(isinstance(f, str) for d in fits.values() for f in d.values())
    # the panel keeps a usable size (the old layout collapsed it to a strip)
    fig = ax.figure
    box = ax.get_position()
    assert box.height * fig.get_figheight() > 2.5 and box.width * fig.get_figwidth() > 5.0

