"""The lifted-network tables (tanglenet.dem.results) and figures (tanglenet.study.lift_figures) on
hand-built DEM run folders.

Each run folder holds what ``tanglenet dem run`` and ``tanglenet dem lift`` write that the figures
read: manifest.json, observables.csv, networks/t<s>.parquet and lift_t<s>/ (clusters.csv,
members.parquet, edges.parquet, summary.json).  The networks are small and hand-made, so every
plotted number is known exactly.
"""

import json

import numpy as np
import pandas as pd
import pytest

pytest.importorskip("matplotlib")

from tanglenet.dem.run import snapshot_name  # noqa: E402
from tanglenet.experiment.evolution import log_growth  # noqa: E402
from tanglenet.observables import cluster_summary  # noqa: E402
from tanglenet.dem import results as dr  # noqa: E402
from tanglenet.study import lift_figures as pl  # noqa: E402

N = 12
RING_D = 8.8
# lifted clusters (particles, links among them, hooked particle); the rest come out one by one
CLUSTERS = [([0, 1, 2, 3, 4], [(0, 1), (1, 2), (2, 3), (3, 4)], 0),   # a chain: hook at one end, e = 4
            ([5, 6, 7], [(5, 6), (6, 7), (5, 7)], 6)]                  # a triangle, e = 1
IN_CONTAINER = [(0, 1), (1, 2), (2, 3), (3, 4), (4, 5), (5, 6), (6, 7), (5, 7), (8, 9), (9, 10), (1, 8)]
K_LAW = (2.0, 0.5, 0.05)  # in-container <k>(t) follows Eq. 2 exactly: k0, alpha, t0 (s)


def _lifted_clusters(drop: int):
    """Lift order: the two clusters above, then singles; ``drop`` links of the chain break when lifted."""
    out = [(m, e[:len(e) - drop] if k == 0 else e, h) for k, (m, e, h) in enumerate(CLUSTERS)]
    rest = [p for p in range(N) if p not in {q for m, _, _ in CLUSTERS for q in m}]
    return out + [([p], [], p) for p in rest]


def _write_run(folder, *, theta: float, times, lift_times, replica: int = 0):
    folder.mkdir(parents=True)
    (folder / "manifest.json").write_text(json.dumps({"params": {"theta": theta, "n": N, "ring_diameter": RING_D,
                                                                 "num_spheres": None}}))
    rows = []
    for t in times:
        k = float(log_growth(t, *K_LAW)) + 0.02 * replica
        ic = IN_CONTAINER
        s = cluster_summary([8, 3, 1], N, len(ic))
        rows.append({"t": t, "n": N, **{q: getattr(s, q) for q in ("S1", "S2", "chi", "num_links", "num_clusters")},
                     "mean_degree": k, "eta_alpha": 20.0 + t, "packing_fraction": 0.4 + 0.1 * t})
        (folder / "networks").mkdir(exist_ok=True)
        pd.DataFrame(ic, columns=["i", "j"]).to_parquet(folder / "networks" / f"{snapshot_name(t)}.parquet")
    pd.DataFrame(rows).to_csv(folder / "observables.csv", index=False)
    for a, t in enumerate(lift_times):
        lf = folder / f"lift_{snapshot_name(t)}"
        lf.mkdir()
        crow, mem, edg = [], [], []
        clusters = _lifted_clusters(drop=(a + replica) % 2)
        for c, (m, e, hook) in enumerate(clusters):
            z = -np.arange(len(m)) * 6.0 + 50.0
            crow.append({"cluster": c, "size": len(m), "hook_mol": hook + 1, "hook_particle": hook, "num_links": len(e),
                         "L_z": 9.0 * (len(m) + c), "W": 10.0, "L_z_over_D": 9.0 * (len(m) + c) / RING_D,
                         "hook_eccentricity": {0: 4 - (a + replica) % 2, 1: 1}.get(c, 0), "steps": 10,
                         "wall_s": 0.1})
            for p, zz in zip(m, z):
                nrm = np.array([np.cos(p), np.sin(p), 0.5])
                nrm /= np.linalg.norm(nrm)
                mem.append({"cluster": c, "particle": p, "mol": p + 1, "x": 3.0 * p, "y": 0.0, "z": zz,
                            "nx": nrm[0], "ny": nrm[1], "nz": nrm[2]})
            edg += [{"cluster": c, "i": i, "j": j} for i, j in e]
        pd.DataFrame(crow).to_csv(lf / "clusters.csv", index=False)
        pd.DataFrame(mem).to_parquet(lf / "members.parquet")
        pd.DataFrame(edg, columns=["cluster", "i", "j"]).astype("int64").to_parquet(lf / "edges.parquet")
        sizes = [len(m) for m, _, _ in clusters]
        links = sum(len(e) for _, e, _ in clusters)
        s = cluster_summary(sizes, N, links)
        o = rows[list(times).index(t)]
        (lf / "summary.json").write_text(json.dumps({
            "t": t, "n": N, "cluster_sizes": sizes, "S1": s.S1, "S2": s.S2, "chi": s.chi, "mean_degree": s.mean_degree,
            "num_links": links, "num_clusters": len(sizes),
            "in_container": {q: o[q] for q in ("S1", "chi", "mean_degree")}}))
    return folder


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """θ = 20°: two replicas, lifts at three times; θ = 112°: one replica, one lift."""
    root = tmp_path_factory.mktemp("dem")
    times = (0.0, 0.1, 0.2, 0.4)
    r20 = [_write_run(root / f"theta20_r{r}", theta=20.0, times=times, lift_times=(0.0, 0.2, 0.4), replica=r)
           for r in (0, 1)]
    r112 = _write_run(root / "theta112_r0", theta=112.0, times=times, lift_times=(0.4,))
    return root, {"θ = 20°": r20, "θ = 112°": [r112]}


def _written(path):
    return path.with_suffix(".png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and path.with_suffix(".pdf").exists()


def test_loading_and_grouping_by_angle(runs):
    root, groups = runs
    assert dr.runs_by_angle(root) == groups
    lf = dr.load_lifts(groups["θ = 20°"][0])
    assert [x.t for x in lf] == [0.0, 0.2, 0.4]
    assert lf[0].ring_radius == pytest.approx(RING_D / 2) and lf[0].in_container_edges.shape == (len(IN_CONTAINER), 2)


def test_lift_table_lifted_degree_is_twice_the_links_over_n(runs):
    _, groups = runs
    tab = dr.lift_table(groups)
    assert len(tab) == 2 * 3 + 1
    for r in tab.itertuples():
        edges = pd.read_parquet(f"{r.run}/lift_{snapshot_name(r.t)}/edges.parquet")
        assert r.mean_degree == pytest.approx(2 * len(edges) / N) and r.num_links == len(edges)
        assert r.largest_size == 5 and r.ic_mean_degree == pytest.approx(log_growth(r.t, *K_LAW), abs=0.021)


def test_degree_distributions_sum_to_one_and_have_the_mean_degree(runs):
    _, groups = runs
    dists = dr.degree_distributions(groups)
    assert {(d["label"], d["state"]) for d in dists} >= {("θ = 20°", "lifted"), ("θ = 112°", "in-container")}
    for d in dists:
        pk = np.asarray(d["P_k"])
        assert pk.sum() == pytest.approx(1.0)
        assert (np.arange(pk.size) * pk).sum() == pytest.approx(d["mean_degree"])  # <k> = sum k P(k)
    ic = next(d for d in dists if d["state"] == "in-container")
    assert ic["mean_degree"] == pytest.approx(2 * len(IN_CONTAINER) / N)
    # two replicas of θ = 20° at t = 0.2: one lost a chain link, one did not
    two = next(d for d in dists if d["label"] == "θ = 20°" and d["t"] == 0.2 and d["state"] == "lifted")
    assert two["replicas"] == 2 and two["mean_degree"] == pytest.approx((2 * 6 + 2 * 7) / N / 2)
    assert np.isfinite(two["P_k_err"]).all()


def test_lifted_time_panel_draws_the_replica_means(runs, tmp_path):
    _, groups = runs
    fig = pl.lifted_time_panel(groups, path=tmp_path / "lifted_time")
    assert _written(tmp_path / "lifted_time")
    ax = fig.axes[1]  # chi
    tab = dr.lift_table(groups)
    want = tab[tab["label"] == "θ = 20°"].groupby("t")["chi"].mean()
    line = next(ln for ln in ax.lines if ln.get_label() == "θ = 20°, lifted: 2 seeds")  # the label counts the lifted seeds
    assert np.allclose(line.get_xdata(), want.index) and np.allclose(line.get_ydata(), want.to_numpy())


def test_mean_degree_fits_recover_eq2_and_say_why_not(runs, tmp_path):
    _, groups = runs
    fits = dr.mean_degree_fits(groups)
    f = fits["θ = 20°"]["in-container"]
    # the two replicas are the law + 0 and + 0.02: the means are the law + 0.01, with s.e. 0.01
    assert f.alpha == pytest.approx(K_LAW[1], rel=1e-3) and f.t0 == pytest.approx(K_LAW[2], rel=1e-3)
    assert f.k0 == pytest.approx(K_LAW[0] + 0.01, abs=1e-6)
    # three lift times, but the two replicas drop the chain's link alternately: the lifted means are
    # equal at every time, no growth, so t0 is not determined and no curve may be drawn as a fit
    assert fits["θ = 20°"]["lifted"].startswith("not determined: singular covariance")
    assert "needs 3" in fits["θ = 112°"]["lifted"]                # one lift time
    ax = pl.mean_degree_evolution(groups, fits=fits, path=tmp_path / "k_t")
    assert _written(tmp_path / "k_t")
    assert any("no fit" in t.get_text() for t in ax.texts)


def test_degree_distribution_panel_markers_sum_to_one(runs, tmp_path):
    _, groups = runs
    fig = pl.degree_distribution_panel(groups, path=tmp_path / "pk")
    assert _written(tmp_path / "pk")
    for ax in fig.axes[:2]:
        marks = [ln for ln in ax.lines if ln.get_linestyle() == "None"]
        assert marks and all(np.sum(ln.get_ydata()) == pytest.approx(1.0) for ln in marks)


def test_percolation_vs_degree_points_and_ring_curve(runs, tmp_path):
    _, groups = runs
    ring = pd.DataFrame({"n": 4000, "mean_degree": [1.0, 2.0, 3.0], "S1": [0.01, 0.4, 0.9], "S1_sem": 0.01,
                         "chi": [2.0, 50.0, 1.0], "chi_sem": 1.0})
    ax = pl.percolation_vs_degree(groups, "S1", ring=ring, path=tmp_path / "s1_k")
    assert _written(tmp_path / "s1_k")
    curve = next(ln for ln in ax.lines if ln.get_label().startswith("ring CP"))
    assert np.allclose(curve.get_xdata(), ring["mean_degree"]) and np.allclose(curve.get_ydata(), ring["S1"])
    tab = dr.lift_table(groups)
    lifted112 = ax.containers[[c.get_label() for c in ax.containers].index("θ = 112°, lifted")]
    x, y = lifted112.lines[0].get_data()
    row = tab[tab["label"] == "θ = 112°"].iloc[0]
    assert x[0] == pytest.approx(row["mean_degree"]) and y[0] == pytest.approx(row["S1"])
    assert len(pl.percolation_panel(groups, ring=ring).axes) == 2


def test_vertical_length_points_are_the_clusters_csv_column(runs, tmp_path):
    _, groups = runs
    fig = pl.vertical_length_panel(groups, ring=pd.DataFrame({"n": 4000, "mean_degree": [1.0, 2.0],
                                                              "eccentricity_mean": [5.0, 9.0]}),
                                   path=tmp_path / "lz")
    assert _written(tmp_path / "lz")
    ax = fig.axes[0]
    pts = np.concatenate([ln.get_ydata() for ln in ax.lines if ln.get_linestyle() == "None"])
    want = dr.cluster_table(groups)["L_z_over_D"].to_numpy()
    assert np.allclose(np.sort(pts), np.sort(want))
    # the paper's x axis: the cluster's node-averaged eccentricity (chain of 5: (4+3+2+3+4)/5; triangle: 1)
    tab = dr.cluster_table(groups, mean_eccentricity=True)
    chain = tab[(tab["cluster"] == 0) & (tab["num_links"] == 4)]
    assert np.allclose(chain["mean_eccentricity"], 3.2)
    assert np.allclose(tab.loc[tab["cluster"] == 1, "mean_eccentricity"], 1.0)
    assert (tab.loc[tab["cluster"] == 0, "rank"] == 1).all()


def test_effective_density_collapse_uses_the_fit(runs, tmp_path):
    _, groups = runs
    fits = {N: {"p1": 1.0, "p2": 0.0, "p3": 1.0, "k_range": [0.0, 2.4]}}  # eta_eff = <k> for <k> <= 2.4
    pts = dr.effective_density_points(groups, fits)
    assert np.allclose(pts["eta_eff"], pts["mean_degree"]) and (pts["fit_n"] == N).all()
    assert (pts["k_extrapolated"] == (pts["mean_degree"] > 2.4)).all()
    fig = pl.effective_density_collapse(groups, fits, eta_c=2.0, path=tmp_path / "fss")
    assert _written(tmp_path / "fss")
    scaled = fig.axes[3]  # chi N^(-gamma/nu) against (eta_eff - eta_c) N^(1/nu)
    xs = np.concatenate([ln.get_xdata() for ln in scaled.lines if ln.get_linestyle() == "None"])
    kept = pts[~pts["k_extrapolated"]]
    want = (kept.groupby(["label", "state", "t"])["eta_eff"].mean() - 2.0) * N ** (1 / pl.PAPER_FSS["nu_bar"])
    assert np.allclose(np.sort(xs), np.sort(want.to_numpy()))
    assert "left out" in fig.get_suptitle()


def test_lifted_clusters_3d_draws_rings_of_the_template_radius(runs, tmp_path):
    _, groups = runs
    lf = dr.load_lifts(groups["θ = 20°"][0])[-1]
    ax = pl.lifted_clusters_3d(lf, clusters=2, arrange="in_place", points=24, path=tmp_path / "3d")
    assert _written(tmp_path / "3d") and hasattr(ax, "zaxis")
    segs = ax.collections[0]._segments3d
    assert len(segs) == 5 * 24  # the first cluster: 5 rings
    first = np.asarray(segs[:24])[:, 0, :]
    centre = lf.members.iloc[0][["x", "y", "z"]].to_numpy(float)
    assert np.allclose(np.linalg.norm(first - centre, axis=1), RING_D / 2)
    with pytest.raises(ValueError, match="3D"):
        pl.lifted_clusters_3d(lf, ax=pl.new_axes())


def test_reproduce_dem_figures_join_the_report(runs, tmp_path, monkeypatch):
    """The DEM stage's figures (tanglenet.study.dem._figures) inside a reproduce folder: the
    ring-model results come from its data/ and stages/, a figure without data is skipped with its
    reason, and the report lists it.  Rendering is stubbed out (the other tests render)."""
    import shutil

    from tanglenet.plotting import dem as plotting_dem
    from tanglenet.study import dem as dem_stage
    from tanglenet.study.dem import _figures
    from tanglenet.study.report import write_report
    from tanglenet.study.reproduce import SCALES

    saved = []

    def fake_save(fig, path, **kwargs):
        saved.append(path.name)
        return [path.with_suffix(".png")]

    for module in (plotting_dem, dem_stage, pl):
        monkeypatch.setattr(module, "save_figure", fake_save)
    root = tmp_path / "run"
    (root / "data").mkdir(parents=True)
    (root / "stages").mkdir()
    (root / "manifest.json").write_text(json.dumps({"kind": "tanglenet.reproduce"}))
    pd.DataFrame({"n": 4000, "mean_degree": [1.0, 2.0, 3.0], "S1": [0.01, 0.4, 0.9], "chi": [2.0, 50.0, 1.0],
                  "eccentricity_mean": [5.0, 20.0, 9.0]}).to_csv(root / "data" / "ring_broad_summary.csv")
    (root / "stages" / "ring_fss.json").write_text(json.dumps({"fits": {"500": {"p1": 1.1, "p2": 0.0, "p3": 1.0,
                                                                                 "k_range": [1.0, 2.5]}}}))
    (root / "stages" / "collapse.json").write_text(json.dumps({"eta_c_used": 2.1}))
    _, groups = runs
    one = shutil.copytree(groups["θ = 112°"][0], root / "dem" / "theta112_r0")  # one lift time
    tables = {"θ = 112°": pd.read_csv(one / "observables.csv")}
    lifts = {"θ = 112°": [json.loads((one / "lift_t0.400000" / "summary.json").read_text())]}
    skipped = {}
    figs = _figures(root / "dem", tables, lifts, folders={"θ = 112°": one}, skipped=skipped)
    assert set(figs) == {"dem_time", "dem_packing", "dem_lifted", "dem_degree_time", "dem_degree_distribution",
                         "dem_percolation", "dem_vertical_length", "dem_fss", "dem_lifted_3d"}
    assert set(saved) == set(figs) and all(ref == f"figures/{s}.png" for s, ref in figs.items())
    assert list(skipped) == ["dem_lifted_time"] and "one snapshot time" in skipped["dem_lifted_time"]
    # without the ring_fss stage the eta_eff figure is skipped, with the reason
    (root / "stages" / "ring_fss.json").unlink()
    skipped = {}
    figs = _figures(root / "dem", tables, lifts, folders={"θ = 112°": one}, skipped=skipped)
    assert "dem_fss" not in figs and "ring_fss stage" in skipped["dem_fss"]
    dem = {"available": True, "n": N, "thetas": [112.0], "runs": [],
           "figures": {k: f"dem/{v}" for k, v in figs.items()}, "figures_skipped": skipped}
    shutil.rmtree(root / "data")  # the report's ring-model rows need more than this stub
    write_report(root, {"dem": dem}, scale=SCALES["tiny"], root=1)
    md = (root / "report.md").read_text()
    assert "### DEM figures not drawn" in md and f"- dem_fss: {skipped['dem_fss']}" in md
    assert "![dem_lifted_3d](dem/figures/dem_lifted_3d.png)" in md


def test_packing_panel_draws_the_replica_means_of_eta_against_k():
    """Extended Data Fig. 8e: each point is (mean <k>, mean eta_alpha) over the replicas at one t."""
    from tanglenet.plotting.dem import packing_panel

    times = [0.0, 0.5, 1.0]
    tabs = []
    for r in range(3):
        tabs.append(pd.DataFrame({"t": times, "mean_degree": [2.0 + 0.1 * r + t for t in times],
                                  "eta_alpha": [7.0 + 0.2 * r - t for t in times],
                                  "packing_fraction": [0.14] * 3}))
    fig = packing_panel({"theta 20, N 500": tabs})
    line = fig.axes[2].lines[0]
    np.testing.assert_allclose(line.get_xdata(), [2.1 + t for t in times])
    np.testing.assert_allclose(line.get_ydata(), [7.2 - t for t in times])
    np.testing.assert_allclose(fig.axes[0].lines[0].get_ydata(), [7.2 - t for t in times])


def test_alpha_shape_3d_colours_the_surface_centres():
    """Extended Data Fig. 8a: a 4 x 4 x 4 grid (spacing 1, alpha 2) has its 56 outer points on the
    surface (cyan) and the 8 inner ones inside (grey); the title gives the shape's volume, 27."""
    from tanglenet.plotting.dem import alpha_shape_3d

    g = np.arange(4.0)
    pts = np.array(np.meshgrid(g, g, g, indexing="ij")).reshape(3, -1).T
    pts = pts + 1e-6 * np.random.default_rng(0).standard_normal(pts.shape)  # no degenerate Delaunay ties
    ax = alpha_shape_3d(pts, diameter=2.0)
    inside, surface = ax.collections[-2], ax.collections[-1]
    assert len(inside.get_offsets()) == 8 and len(surface.get_offsets()) == 56
    assert "V = 27 d" in ax.get_title(loc="right") and "56 on the surface" in ax.get_title(loc="right")


def test_lifted_theta_panel_points_are_the_lift_means(runs, tmp_path):
    """Extended Data Fig. 1f,g: at t = 0.4 both angles are lifted (theta 20: two replicas), each with
    the largest lifted cluster of 5 of 12 particles (S1 = 5/12) against 8/12 in the container; no
    lifted S1 reaches 1/2, so no angle has a bracketed k_1/2 to rescale by (panels e, f, b say so)."""
    fig = pl.lifted_theta_panel(runs[1], path=tmp_path / "theta")
    assert _written(tmp_path / "theta")
    ax = fig.axes[0]
    lifted = [ln for ln in ax.lines if ln.get_linestyle() == "-"]
    dotted = [ln for ln in ax.lines if ln.get_linestyle() == ":"]
    assert len(lifted) == 3 and len(dotted) == 3  # t = 0, 0.2 (theta 20 only) and 0.4
    np.testing.assert_allclose(lifted[-1].get_xdata(), [20.0, 112.0])
    np.testing.assert_allclose(lifted[-1].get_ydata(), [5 / 12, 5 / 12])
    np.testing.assert_allclose(dotted[-1].get_ydata(), [8 / 12, 8 / 12])
    for ax in fig.axes[1:4]:
        assert any("no angle with a bracketed" in t.get_text() for t in ax.texts)
    # Fig. 3b inset: the largest lifted chi of each angle's lifts
    tab = dr.lift_table(runs[1])
    peak = fig.axes[4].lines[0]
    np.testing.assert_allclose(peak.get_xdata(), [20.0, 112.0])
    np.testing.assert_allclose(peak.get_ydata(), tab.groupby("theta")["chi"].max().to_numpy())


def test_lifted_cluster_size_panel_draws_each_lifts_n_s_and_cluster_number(runs, tmp_path):
    """Extended Data Fig. 6e-h, j: each lifted network's n_s is its components' sizes over N.  The
    lowest-<k> lift of the fixture lost one link of the chain on the way up: components 4, 3 and
    five singletons of 12 (n_1 = 5/12, n_3 = n_4 = 1/12); panel j has N_c/N of every lift's network
    (7/12 with the broken chain, 6/12 without; the lift table counts 6 lifted clusters in both)."""
    fig = pl.lifted_cluster_size_panel(runs[1], log_bins=False, path=tmp_path / "ns")
    assert _written(tmp_path / "ns")
    first = fig.axes[0].lines[0]
    np.testing.assert_allclose(first.get_xdata(), [1, 3, 4])
    np.testing.assert_allclose(first.get_ydata(), [5 / 12, 1 / 12, 1 / 12])
    ys = np.sort(np.concatenate([ln.get_ydata() for ln in fig.axes[-1].lines]))
    tab = dr.lift_table(runs[1])
    assert len(ys) == len(tab) and set(tab["num_clusters"]) == {6} and set(np.round(ys * 12)) == {6, 7}


def test_in_container_cluster_size_panel_draws_the_snapshot_networks(runs, tmp_path):
    """Extended Data Fig. 6a-d: the in-container network of the fixture (IN_CONTAINER: particles 0-10
    joined, 11 alone) at each drawn snapshot: n_1 = n_11 = 1/12."""
    run = runs[1]["θ = 20°"][0]
    fig = pl.in_container_cluster_size_panel(run, log_bins=False, path=tmp_path / "ic")
    assert _written(tmp_path / "ic") and len(fig.axes) == 4
    for ax in fig.axes:
        np.testing.assert_allclose(ax.lines[0].get_xdata(), [1, 11])
        np.testing.assert_allclose(ax.lines[0].get_ydata(), [1 / 12] * 2)
