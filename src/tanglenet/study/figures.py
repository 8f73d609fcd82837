r"""The paper's multi-panel figures, assembled from a ``tanglenet reproduce`` output folder.

Each ``figure_*`` function takes the output folder and the stage results (``{stage: dict}``, as
:func:`tanglenet.study.reproduce.run_reproduce` returns) and returns a :class:`matplotlib.figure.Figure`
whose panels come from the single-kind functions of :mod:`.networks`, :mod:`.percolation` and
:mod:`.spectra`.  :func:`write_all_figures` writes them all (PNG and PDF) under ``figures/``.
The Monte Carlo stand-ins: the paper's Figs. 2 and 3 compare DEM networks with the ring CP model;
without DEM data these figures show the CP models only, and say so in their titles.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from ..reference import PAPER_ETA_C_EFF, PAPER_ETA_C_RING, PAPER_EXPONENTS, PAPER_TAU

from .dem import shipped_groups, shipped_lifts
from ..dem.results import lifted_k_half
from .run_data import _csv, mean_degree_distributions, pooled_cluster_sizes
from ..experiment.weights import summarize_weights
from ..carc import shipped_tables as carc_tables
from ..plotting import experiment as experiment_plots
from ..plotting.carc import carc_threshold_panels, linear_trend
from ..reference import RING_ETA_C_MEASURED
from ..plotting import networks, percolation, spectra
from ..plotting.style import MODEL_COLORS, new_figure, panel_letter, save_figure

__all__ = ["FIGURES", "write_all_figures", "figure_2", "figure_3", "figure_4", "extended_data_6",
           "extended_data_7", "extended_data_9", "experiment_example", "carc_model", "carc_dem_bounds", "EXAMPLE_MIN_MASS_G", "pooled_cluster_sizes", "mean_degree_distributions"]


def _tag(ax, letter: str) -> None:
    panel_letter(ax, letter)


def figure_2(out, results) -> "Figure":
    """Fig. 2a (network drawing) and 2b,c (P(k) against Poisson) for the ring CP model."""
    fig, axes = new_figure(9.5, 4.2, ncols=2)
    e = _csv(out, "network_edges.csv")
    net = results.get("network", {})
    networks.network_drawing((int(net.get("n", e.to_numpy().max() + 1)), e[["i", "j"]].to_numpy()), axes[0])
    axes[0].set_title(rf"ring CP, N = {net.get('n')}, $\langle k\rangle$ = {net.get('mean_degree', np.nan):.2f}",
                      fontsize="small")
    networks.degree_distribution(mean_degree_distributions(out), axes[1])
    ring = _csv(out, "ring_broad_summary.csv")
    axes[1].set_title(f"ring CP, N = {int(ring['n'].iloc[0])}, standing in for the DEM P(k) before (b) and\n"
                      "after (c) lifting, which dem_degree_distribution draws", fontsize="small")
    _tag(axes[0], "a")
    _tag(axes[1], "b,c")
    return fig


def figure_3(out, results) -> "Figure":
    """Fig. 3a, b, d, e, f, g for the CP models (N = 4000)."""
    fig, axes = new_figure(13, 7.6, nrows=2, ncols=3)
    ax = axes.ravel()
    ring = _csv(out, "ring_broad_summary.csv")
    k_half = results.get("ring_broad", {}).get("k_half")
    black = [MODEL_COLORS["ring"]]
    percolation.order_parameter(ring, ax[0], k_half=k_half, by=None, colors=black)
    percolation.susceptibility(ring, ax[1], by=None, colors=black)
    percolation.eccentricity(_csv(out, "ring_eccentricity_summary.csv"), ax[2], by=None, colors=black,
                             k_half=k_half if k_half is not None and np.isfinite(k_half) else None)
    sph = _csv(out, "sphere_broad_summary.csv")
    er = _csv(out, "er_broad_summary.csv")
    percolation.clustering({"ring CP": ring, "sphere CP": sph[~sph["periodic"]], "ER": er}, ax[3])
    k = max(results.get("spectra", {}).get("ring_5.7", {}).get("target_mean_degree", 5.7), 0)
    sp = {}
    for model, label in (("ring", "ring CP"), ("sphere", "sphere CP"), ("er", "ER")):
        p = Path(out) / "data" / "spectra" / f"{model}_{k:g}.npz"
        if p.exists():
            d = np.load(p)
            sp[f"{label}, " + rf"$\langle k\rangle$={float(d['mean_degree']):.2f}"] = {"bins": d["bins"], "density": d["all"]}
    if sp:
        spectra.spectra_comparison(sp, ax[4])
    cs = results.get("cluster_sizes", {})
    curves = {}
    for key, lab in (("fig3g", "N = {n}, walls"), ("tau", "N = {n}, periodic")):
        if key in cs:
            d = dict(cs[key])
            # beyond N/20 lie the largest clusters of the finite system (a bump): markers, no line
            d["giant"] = 0.1 * int(d["n"])
            curves[lab.format(n=d["n"]) + rf", $\langle k\rangle$={d['mean_degree']:.2f}"] = d
    if curves:
        percolation.cluster_size_distribution(curves, ax[5], tau=PAPER_TAU,
                                              colors=[MODEL_COLORS["ring"], "0.55"][:len(curves)])
    for a, t in zip(ax, "abdefg"):
        _tag(a, t)
    ax[0].set_title("ring CP, N = %d" % int(ring["n"].iloc[0]), fontsize="small")
    ax[4].set_title("adjacency spectra (all clusters)", fontsize="small")
    return fig


def figure_4(out, results) -> "Figure":
    """Fig. 4a-d (ring CP, non-periodic cubes) plus the single-pass S2/S1 and periodic wrapping curves."""
    fig, axes = new_figure(13, 7.6, nrows=2, ncols=3)
    ax = axes.ravel()
    fss = _csv(out, "ring_fss_summary.csv")
    fits = results.get("ring_fss", {}).get("fits", {})
    fits = {int(n): (f["p1"], f["p2"], f["p3"]) for n, f in fits.items()}
    percolation.mean_degree_vs_density(fss, ax[0], fits=fits)
    # the panels print the report's estimates: the mean of the pair crossings (Birge-scaled error)
    thr = results.get("ring_fss", {}).get("threshold", {})
    thr = thr.get("mean_of_pairs", thr)
    ec = thr.get("eta_c", PAPER_ETA_C_RING)
    ec = ec if ec is not None and np.isfinite(ec) else PAPER_ETA_C_RING
    percolation.ratio_crossing(fss, ax[1], eta_c=thr.get("eta_c"), eta_c_err=thr.get("eta_c_err"),
                               zoom=(ec - 0.16, ec + 0.16))
    ax[1].set_title(rf"fixed-$\eta$ grid: $\eta_c$ = {thr.get('eta_c', np.nan):.3f} ± {thr.get('eta_c_err', np.nan):.3f}",
                    fontsize="small")
    nz = _csv(out, "nz_ring_ratio.csv")
    nthr = results.get("nz_ring", {}).get("threshold", {})
    nthr = nthr.get("mean_of_pairs", nthr)
    nzs = nz[(nz["eta"] >= 1.6) & (nz["eta"] <= 2.8)]
    percolation.ratio_crossing(nzs, ax[2], eta_c=nthr.get("eta_c"), eta_c_err=nthr.get("eta_c_err"),
                               zoom=(nthr.get("eta_c", 2.1) - 0.06, nthr.get("eta_c", 2.1) + 0.06))
    for line in ax[2].lines:
        line.set_marker("")
    ax[2].set_title(rf"single pass: $\eta_c$ = {nthr.get('eta_c', np.nan):.4f} ± {nthr.get('eta_c_err', np.nan):.4f}",
                    fontsize="small")
    col = results.get("collapse", {})
    eta_c = col.get("eta_c_used", PAPER_ETA_C_RING)
    win = fss[np.abs(fss["eta"] - eta_c) * fss["n"] ** (1 / PAPER_EXPONENTS["nu_bar"]) <= 8]
    percolation.collapse(win, ax[3], eta_c=eta_c, observable="S1")
    percolation.collapse(win, ax[3], eta_c=eta_c, observable="S2")
    ax[3].set_ylabel(r"$S_i\,N^{\beta/\bar\nu}$")
    ax[3].legend(frameon=False, fontsize="small", title=r"empty: $S_1$, filled: $S_2$", title_fontsize="small")
    exps = "({beta:.2f}, {gamma:.2f}, {nu_bar:.2f})".format(**PAPER_EXPONENTS)
    ax[3].set_title(rf"$\eta_c$ = {eta_c:.4f}, $(\beta, \gamma, \bar\nu)$ = {exps}", fontsize="small")
    percolation.collapse(win, ax[4], eta_c=eta_c, observable="chi")
    for a in (ax[3], ax[4]):
        a.set_xlim(-8, 8)
        a.relim(visible_only=True)
    wr = _csv(out, "nz_periodic_ring.csv")
    percolation.curves(wr.rename(columns={"wrap_any": "wrap"}).assign(wrap_sem=wr["wrap_any_sem"]), "wrap", ax[5],
                       x="eta", by="n", marker=False)
    w = results.get("nz_periodic", {}).get("ring", {})
    w = w.get("mean", w.get("crossing", {}))
    if w and np.isfinite(w.get("eta_c", np.nan)):
        ax[5].axvline(w["eta_c"], color="0.3", ls=":", lw=1)
    ax[5].set_ylabel(r"wrapping probability $R_{\rm any}$")
    ax[5].set_title(rf"periodic: $\eta_c$ = {w.get('eta_c', np.nan):.4f} ± {w.get('eta_c_err', np.nan):.4f}",
                    fontsize="small")
    ax[5].set_xlim(1.8, 2.5)
    for a, t in zip(ax, ["a", "b", "b'", "c", "d", "e'"]):
        _tag(a, t)
    return fig


def extended_data_6(out, results) -> "Figure":
    """ED Fig. 6a-d (n_s of the ring CP model at the four <k> of the paper's panels, the giant
    cluster's size as a red line) and 6i (total cluster number of ring, sphere and ER)."""
    fig, axes = new_figure(13, 7.0, nrows=2, ncols=3)
    ax = axes.ravel()
    pooled = pooled_cluster_sizes(out)
    for a, letter, (label, d) in zip(ax[:4], "abcd", pooled.items()):
        near = abs(d["mean_degree"] - 2.1) < 0.35  # the paper's s^-tau guide at <k> ~ 2.1
        # a giant cluster (S1 >= 1/2, the paper's panels c, d): a lone marker and a red line at its size
        giant = d["giant"] >= 0.5 * d["n"]
        if not giant:  # no giant cluster: as in Fig. 3g, the line stops at N/20 (beyond: the finite system's largest)
            d = dict(d, giant=0.1 * d["n"])
        percolation.cluster_size_distribution({f"ring CP, N = {d['n']}, {label}": d}, a, tau=PAPER_TAU if near else None,
                                              colors=[MODEL_COLORS["ring"]],
                                              giant={label: d["giant"]} if giant else None)
        _tag(a, letter)
    ring = _csv(out, "ring_broad_summary.csv")
    sph = _csv(out, "sphere_broad_summary.csv")
    er = _csv(out, "er_broad_summary.csv")
    percolation.total_cluster_number(ring, ax[4], label="ring CP", color_index=0)
    percolation.total_cluster_number(sph[~sph["periodic"]], ax[4], label="sphere CP", color_index=1)
    percolation.total_cluster_number(er, ax[4], label="ER", color_index=2)
    _tag(ax[4], "i")
    ax[5].set_axis_off()
    ax[5].text(0.0, 0.9, "DEM networks (the DEM section of the report):\nin-container n_s (a-d):"
               " dem_shipped_incontainer_sizes;\nlifted n_s and cluster number (e-h, j):\ndem_shipped_cluster_sizes;"
               " not drawn: the\nin-container DEM cluster number of i", transform=ax[5].transAxes,
               fontsize="small", va="top")
    return fig


def extended_data_7(out, results) -> "Figure":
    """ED Fig. 7a-d: S1, S2, chi against eta per N, and chi against |eta - eta_c^eff| (log-log)."""
    fig, axes = new_figure(9.5, 7.4, nrows=2, ncols=2)
    ax = axes.ravel()
    fss = _csv(out, "ring_fss_summary.csv")
    eta_c = results.get("collapse", {}).get("eta_c_used", PAPER_ETA_C_RING)
    for a, q in zip(ax[:3], ("S1", "S2", "chi")):
        percolation.finite_size_curves(fss, q, a, eta_c=eta_c)
    percolation.susceptibility_distance(fss, ax[3], eta_c_eff=PAPER_ETA_C_EFF, gamma=PAPER_EXPONENTS["gamma"])
    for a, t in zip(ax, "abcd"):
        _tag(a, t)
    return fig


def extended_data_9(out, results) -> "Figure":
    """ED Fig. 9d-l: P(lambda) of ring CP (d-f), sphere CP (g-i), ER (j-l) in the paper's column order
    <k> = 0.70, 0.33, 5.7; all clusters (blue) and the largest (orange), bands: s.e. over samples."""
    ks = [v["target_mean_degree"] for v in results.get("spectra", {}).values() if isinstance(v, dict)
          and v.get("model") == "ring"]
    if not ks:
        raise ValueError("the spectra stage has no results")
    paper_order = {0.70: 0, 0.33: 1, 5.7: 2}
    ks = sorted(ks, key=lambda k: (paper_order.get(round(k, 2), 9), k))
    fig, axes = new_figure(12, 9, nrows=3, ncols=max(len(ks), 1), sharex="col", sharey="col")
    axes = np.atleast_2d(axes)
    letters = "defghijkl"
    for i, (model, label) in enumerate((("ring", "ring CP"), ("sphere", "sphere CP"), ("er", "ER"))):
        for j, k in enumerate(ks):
            p = Path(out) / "data" / "spectra" / f"{model}_{k:g}.npz"
            if not p.exists():
                continue
            d = np.load(p)
            parts = {}
            for key in ("all", "largest"):
                parts[key] = {"bins": d["bins"], "density": d[key]}
                if f"{key}_sem" in d and np.isfinite(d[f"{key}_sem"]).any():
                    parts[key]["error"] = d[f"{key}_sem"]
            spectra.spectrum_pair(parts, axes[i, j],
                                  title=rf"{label}, $\langle k\rangle$ = {float(d['mean_degree']):.2f} "
                                        f"({int(d['samples'])} sample{'s' if int(d['samples']) > 1 else ''})", xlim=None)
            if i < 2:
                axes[i, j].set_xlabel("")
            if len(ks) == 3:
                _tag(axes[i, j], letters[3 * i + j])
            if i == 0 and j == 0:
                axes[i, j].legend(frameon=False, fontsize="x-small")
    for j, k in enumerate(ks):  # one x range per column, wide enough for every model's spectrum
        lo, hi = np.inf, -np.inf
        for model in ("ring", "sphere", "er"):
            p = Path(out) / "data" / "spectra" / f"{model}_{k:g}.npz"
            if p.exists():
                d = np.load(p)
                nz = np.flatnonzero(d["all"] > 0)
                if nz.size:
                    lo, hi = min(lo, d["bins"][nz[0]]), max(hi, d["bins"][nz[-1] + 1])
        if np.isfinite(lo):
            axes[0, j].set_xlim(lo - 0.3, hi + 0.3)
    return fig


#: The example table has N = 300 particles: the paper's 3.5 g cut would be ~21 particles (7 % of N,
#: every early cluster dropped; paper: 0.5 % of N = 4000), so the example is summarised with 0.5 g
#: (3 particles), as its README suggests.
EXAMPLE_MIN_MASS_G = 0.5


def experiment_example(out, results) -> "Figure":
    """Fig. 1e, h, j and Extended Data Fig. 1b-e drawn from the bundled SIMULATED example table
    (``tanglenet/data/SIMULATED_cluster_weights.csv``: ring-model samples, NOT measured data), with
    the renderers ``tanglenet experiment summarize`` uses; every panel says SIMULATED."""
    import json
    from importlib import resources

    data = resources.files("tanglenet") / "data"
    meta = json.loads((data / "SIMULATED_cluster_weights.json").read_text())
    with resources.as_file(data / "SIMULATED_cluster_weights.csv") as table:
        res = summarize_weights(table, particle_mass_g={float(k): v for k, v in meta["particle_mass_g"].items()},
                                n_particles=int(meta["n_particles"]), min_mass_g=EXAMPLE_MIN_MASS_G)
    fig, axes = new_figure(11, 7.4, nrows=2, ncols=2)
    ax = axes.ravel()
    experiment_plots.s1_evolution(res, ax[0])
    experiment_plots.chi_evolution(res, ax[1])
    experiment_plots.s1_heatmap(res, ax[2])
    experiment_plots.s1_trials(res, ax[3])
    for a, letter, what in zip(ax, ("1e", "1h", "1j", "ED1b,c"), ("S1(t)", "chi(t)", "S1(t, theta)", "S1 per trial")):
        panel_letter(a, letter)
        a.set_title(f"SIMULATED EXAMPLE DATA — {what}", fontsize="small", color="#D55E00", fontweight="bold")
    fig.suptitle(f"SIMULATED EXAMPLE DATA (ring CP model, N = {meta['n_particles']}, not measured): "
                 f"clusters under {EXAMPLE_MIN_MASS_G:g} g dropped", fontsize="small", color="#D55E00")
    return fig


def carc_model(out, results) -> "Figure":
    """The C-arc CP model (issue 19, docs/carc.md) from the shipped tables (``tanglenet/data/carc``):
    eta_c(theta) of criteria a and b beside the ring model's measured 2.1072(10), and k_1/2(theta)
    against the ring model's and the bounds the shipped DEM lifts put on the lifted k_1/2 (one
    lift per angle: a bound, not a value).  Nothing is simulated; the report states the counts."""
    t = carc_tables()
    bounds, note = carc_dem_bounds()
    ring = (RING_ETA_C_MEASURED.value, RING_ETA_C_MEASURED.error,
            f"ring (Hopf) CP model, periodic N $\\leq$ 1e7: {RING_ETA_C_MEASURED.value:.4f}")
    return carc_threshold_panels({"a": t["thresholds_a"], "b": t["thresholds_b"]}, t["k_half_a"], ring_eta_c=ring,
                                 dem_bounds=bounds, dem_note=note)


def carc_dem_bounds():
    """(lifted k_1/2 table or None, a sentence): the lifted k_1/2 of each angle from the shipped DEM
    lifts (:func:`tanglenet.dem.results.lifted_k_half`: interpolated where the lifts bracket S1 = 1/2,
    a bound where they do not), how many of them the C-arc model's within-cluster k_1/2 agrees
    with, and the paper's trend."""
    paper = ("Paper (Fig. 3a inset): the lifted k_1/2 rises linearly with theta; its values are not in the text, "
             "so no paper line is drawn.")
    groups = shipped_groups()
    lifts = shipped_lifts(groups)[0] if groups else None
    if lifts is None or not len(lifts):
        return None, "No DEM points: no shipped run holds a lift. " + paper
    b = lifted_k_half(lifts)
    k = carc_tables()["k_half_a"].set_index("theta")["k_half_within"]
    ok = 0
    for r in b.itertuples():
        m = k.get(float(r.theta), np.nan)
        ok += bool((r.kind == "lower" and m > r.k_half) or (r.kind == "upper" and m < r.k_half)
                   or (r.kind in ("interpolated", "crossed") and r.k_lower <= m <= r.k_upper))
    times = ", ".join(sorted({f"{x:g} s" for x in lifts["t"]})) if "t" in lifts else "?"
    ns = ", ".join(sorted({str(int(x)) for x in lifts["n"]})) if "n" in lifts else "?"
    s, _ = linear_trend(k.index.to_numpy(float), k.to_numpy(float))
    inter = b[b["kind"] == "interpolated"]
    trend = ""
    if len(inter) >= 2:
        sd, _ = linear_trend(inter["theta"].to_numpy(float), inter["k_half"].to_numpy(float))
        trend = f" Lifted DEM slope over the {len(inter)} bracketed angles {100 * sd:.2f} per 100 deg."
    note = (f"DEM: {len(lifts)} lifts (N = {ns}, t = {times}); filled: k_1/2 interpolated between the two lifts that "
            f"bracket S1 = 1/2 (bar: the bracket); open with arrow: a bound (every lift of that angle on one side). "
            f"The model's within-cluster k_1/2 (N = 4000) agrees with {ok} of {len(b)} angles. Model slope "
            f"{100 * s:.2f} per 100 deg.{trend} " + paper)
    return b, note


FIGURES = {
    "fig2_network_degree": figure_2,
    "fig3_cp_comparison": figure_3,
    "fig4_finite_size_scaling": figure_4,
    "ed_fig6_cluster_sizes": extended_data_6,
    "ed_fig7_finite_size": extended_data_7,
    "ed_fig9_spectra": extended_data_9,
    "fig1_experiment_SIMULATED": experiment_example,
    "carc_thresholds": carc_model,
}
"""File stem -> figure builder, in report order."""


def write_all_figures(out, results, *, formats=("png", "pdf")) -> dict:
    """Build every figure of :data:`FIGURES` and write ``figures/<stem>.png`` and ``.pdf``.

    Returns ``{stem: "figures/<stem>.png"}`` for the figures written and ``{stem: "error: ..."}``
    for any that could not be built (the report lists those as not available).
    """
    out = Path(out)
    written = {}
    for stem, fn in FIGURES.items():
        try:
            fig = fn(out, results)
            save_figure(fig, out / "figures" / stem, formats=formats)
            written[stem] = f"figures/{stem}.png"
        except Exception as exc:  # a missing input must not hide the other figures
            written[stem] = f"error: {type(exc).__name__}: {exc}"
    return written
