r"""Figures of the lifted networks: the DEM clusters lifted out one by one, compared with
the in-container network and the ring CP model (Kim, Wu & Han, Figs. 1d,f,g,i, 2b-d, 3a-d, 4e,f;
Extended Data Figs. 2, 4, 5, 7e,f).

Inputs.  ``runs``: run folders of ``tanglenet dem run`` by label, as :mod:`tanglenet.dem.results`
reads them (a dict label -> folder or list of replica folders, a folder, or a list of folders).

Conventions (the paper's): filled markers are in-container networks, empty markers lifted
networks; black curves the ring CP model; bands or bars are standard errors over replicas
(none with one replica).  The lifted network is the union of the networks of all lifted
clusters of one lift, on all N particles: :math:`\langle k\rangle_{\rm lifted} = 2M/N` with M
the lifted links, as in ``summary.json``.

Every figure function takes ``ax`` (or ``axes``) to draw into, or draws a new figure, and writes
it as PNG and PDF through :func:`~tanglenet.plotting.style.save_figure` (atomic) when ``path``
is given.  The numbers drawn are the tables of :mod:`tanglenet.dem.results` (``lift_table``,
``cluster_table``, ``degree_distributions``, ``effective_density_points``).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from ..dem.run import snapshot_name as snapshot_name_of
from ..observables import cluster_size_distribution
from ..dem.results import (Lift, cluster_table, clustering_table, degree_distributions, effective_density_points,
                           lift_table, lifted_cluster_sizes, lifted_k_half, load_lift, load_lifts, mean_degree_fits, run_groups,
                           run_observables, time_series)
from ..io import read_json
from ..plotting import percolation
from ..plotting.style import LABELS, MARKERS, MODEL_COLORS, band, color, new_axes, new_figure, panel_letter, save_figure
from ..reference import PAPER_ETA_C_RING, PAPER_EXPONENTS
from ..stats import mean_sem

__all__ = ["lifted_vs_time", "lifted_time_panel",
           "mean_degree_evolution", "degree_distribution_panel", "percolation_vs_degree", "percolation_panel",
           "vertical_length_vs_eccentricity", "largest_vertical_length", "vertical_length_panel",
           "effective_density_collapse", "lifted_clusters_3d", "clustering_vs_degree", "network_comparison_panel",
           "lifted_theta_panel", "lifted_cluster_size_panel", "in_container_cluster_size_panel",
           "PAPER_FSS"]

#: eta_c and exponents of the paper's collapses (Fig. 4c-f; :mod:`tanglenet.reference`).
PAPER_FSS = {"eta_c": PAPER_ETA_C_RING, **PAPER_EXPONENTS}

_BLACK = MODEL_COLORS["ring"]  # the ring CP model, black in every figure (the paper's)


# ----------------------------------------------------------------------------------------------
# 1. S1(t), chi(t) of the lifted clusters (Figs. 1f,g,i)
# ----------------------------------------------------------------------------------------------

def _locator(n=None, **kwargs):
    from matplotlib.ticker import MaxNLocator

    return MaxNLocator(n, **kwargs) if n is not None else MaxNLocator(**kwargs)


def _save(ax_or_fig, path):
    fig = ax_or_fig if hasattr(ax_or_fig, "savefig") else ax_or_fig.figure
    if path is not None:
        save_figure(fig, path)
    return fig


def _finish(ax, column: str, path, *, fontsize: str):
    """y label (and the [0, 1] range of S1), legend, save."""
    ax.set_ylabel(LABELS.get(column, column))
    if column == "S1":
        ax.set_ylim(-0.02, 1.02)
    ax.legend(frameon=False, fontsize=fontsize)
    _save(ax, path)
    return ax


def lifted_vs_time(runs, column: str = "S1", ax=None, *, in_container: bool = False, path=None):
    r"""Fig. 1f,g (``S1``) or 1i (``chi``): ``column`` of the lifted clusters against the shaking time
    t, mean :math:`\pm` s.e. over replicas per label (empty markers); ``in_container`` adds the
    in-container curve (filled markers, thin).  Returns the Axes."""
    ax = new_axes(ax)
    for i, (label, series) in enumerate(time_series(runs, column).items()):
        if in_container and "in-container" in series:
            t, y, e, _ = series["in-container"]
            band(ax, t, y, e, color=color(i), label=f"{label}, in-container", markersize=2.5, alpha=0.12)
        if "lifted" in series:
            t, y, e, df = series["lifted"]
            k = df["run"].nunique()
            lifted = f"lifted: {k} seed{'s' if k > 1 else ''}"  # the label counts the seeds of the group
            band(ax, t, y, e, color=color(i), label=f"{label}, {lifted}", filled=False,
                 marker=MARKERS[i % len(MARKERS)], markersize=5)
    ax.set_xlabel(r"$t$ (s)")
    ax.xaxis.set_major_locator(_locator(5, steps=[1, 2, 2.5, 5, 10]))
    return _finish(ax, column, path, fontsize="small")


def lifted_time_panel(runs, *, path=None, in_container: bool = False):
    """Figs. 1f,g,i side by side: lifted S1(t) and chi(t).  Returns the Figure."""
    fig, axes = new_figure(7.6, 3.2, ncols=2)
    for ax, col, letter in zip(axes, ("S1", "chi"), ("f,g", "i")):
        lifted_vs_time(runs, col, ax, in_container=in_container)
        ax.set_title(f"lifted clusters: {LABELS[col]}", fontsize="medium")
        panel_letter(ax, letter)
    return _save(fig, path)


# ----------------------------------------------------------------------------------------------
# 2. <k>(t) with Eq. 2 (Fig. 2d)
# ----------------------------------------------------------------------------------------------

def mean_degree_evolution(runs, ax=None, *, fits=True, path=None):
    r"""Fig. 2d: :math:`\langle k\rangle(t)` of the in-container (filled) and lifted (empty) networks,
    mean :math:`\pm` s.e. over replicas, with the Eq. 2 fits :math:`k_0 + \alpha\ln(1+t/t_0)` (curves,
    :func:`mean_degree_fits`, or the dict it returned passed as ``fits``; False: no fits).  Only
    fits that determine their parameters are drawn; a series without one (fewer than 3 times, 3
    times of one replica, a degenerate fit: "not determined", a string in ``fits``) gets no curve
    and the note under the panel says why.  In a figure of its own the legend sits right of the
    panel and the notes in a row below, sized to their lines.  Returns the Axes."""
    import textwrap

    fitted = fits if isinstance(fits, dict) else mean_degree_fits(runs) if fits else {}
    series_all = time_series(runs, "mean_degree")
    notes, curves = [], []
    for i, (label, series) in enumerate(series_all.items()):
        for state, filled in (("in-container", True), ("lifted", False)):
            if state not in series:
                continue
            f = fitted.get(label, {}).get(state)
            if f is None:
                continue
            if isinstance(f, str):
                notes.append(f"{label}, {state}: no fit ({f})")
                continue
            if f.undetermined is not None:   # a fit passed in by hand: never drawn as a result
                notes.append(f"{label}, {state}: no fit (not determined: {f.undetermined})")
                continue
            curves.append((i, filled, series[state][0], f))
            notes.append(rf"{label}, {state}: $k_0$={f.k0:.2f}$\pm${f.k0_err:.2f}, "
                         rf"$\alpha$={f.alpha:.2f}$\pm${f.alpha_err:.2f}, $t_0$={f.t0:.2g}$\pm${f.t0_err:.2g} s"
                         + (" (3 times: through the means, no goodness of fit)" if f.dof == 0 else
                            rf" ($\chi^2$/dof = {f.chi2:.2g}/{f.dof})"))
    # wrapped, so no line runs past the right edge (mathtext counts as its source length: generous)
    lines = [ln for n in notes for ln in textwrap.fill(n, 120, subsequent_indent="    ").splitlines()]
    note_ax = None
    if ax is None:  # a figure of its own: the fit notes get a row of their own, as tall as their lines
        note_h = 0.16 * len(lines) + 0.15 if lines else 0.01
        fig, (ax, note_ax) = new_figure(9.6, 3.6 + note_h, nrows=2,
                                        gridspec_kw={"height_ratios": [3.6, note_h]})
        note_ax.set_axis_off()
        panel_letter(ax, "d")
    for i, (label, series) in enumerate(series_all.items()):
        for state, filled in (("in-container", True), ("lifted", False)):
            if state in series:
                t, y, e, _ = series[state]
                band(ax, t, y, e, color=color(i), filled=filled, line=False, marker=MARKERS[i % len(MARKERS)],
                     markersize=4.5, label=f"{label}, {state}")
    for i, filled, t, f in curves:
        tt = np.linspace(0.0, float(np.max(t)), 200)
        ax.plot(tt, f.predict(tt), color=color(i), lw=1.0, ls="-" if filled else "--")
    ax.set_xlabel(r"$t$ (s)")
    ax.xaxis.set_major_locator(_locator(5, steps=[1, 2, 2.5, 5, 10]))
    ax.set_ylabel(LABELS["mean_degree"])
    if note_ax is not None:
        ax.legend(frameon=False, fontsize="x-small", loc="upper left", bbox_to_anchor=(1.01, 1.0))
    else:
        ax.legend(frameon=False, fontsize="x-small", loc="best")
    if notes:
        ax.set_title("curves: Eq. 2, " + r"$k_0+\alpha\ln(1+t/t_0)$, where the data determine it", fontsize="small")
        text = "\n".join(lines)
        if note_ax is not None:  # an annotation of the panel (in ax.texts), placed in the note row
            ann = ax.annotate(text, xy=(0.0, 1.0), xycoords=note_ax.transAxes, fontsize="x-small", va="top",
                              ha="left", annotation_clip=False)
            ann.set_in_layout(False)   # the note row is sized for it; the layout must not shrink the panel
        else:
            ax.text(0.0, -0.2, text, transform=ax.transAxes, fontsize="x-small", va="top", ha="left")
    _save(ax, path)
    return ax


# ----------------------------------------------------------------------------------------------
# 3. P(k) before and after lifting (Fig. 2b,c, Extended Data Fig. 2)
# ----------------------------------------------------------------------------------------------

def degree_distribution_panel(runs, axes=None, *, log: bool = False, path=None):
    r"""Fig. 2b,c / Extended Data Fig. 2: :math:`P(k)` of the in-container network (left, filled) and
    of the lifted network (right, empty) at each lift time, with the Poisson law
    :math:`e^{-\langle k\rangle}\langle k\rangle^k/k!` of the same :math:`\langle k\rangle` (curves, Eq. 1).
    Data: :func:`degree_distributions`.  Returns the Figure."""
    from scipy.stats import poisson

    if axes is None:
        fig, axes = new_figure(8.4, 3.4, ncols=2, sharey=True)
    fig = axes[0].figure
    dists = degree_distributions(runs)
    keys = sorted({(d["label"], d["t"]) for d in dists}, key=lambda k: (list(run_groups(runs)).index(k[0]), k[1]))
    for ax, state, filled in ((axes[0], "in-container", True), (axes[1], "lifted", False)):
        mine = [d for d in dists if d["state"] == state]
        kmax = max([len(d["P_k"]) for d in mine] + [int(np.ceil(d["mean_degree"] + 4 * np.sqrt(d["mean_degree"]))) + 2
                                                     for d in mine], default=1)
        for d in mine:
            i = keys.index((d["label"], d["t"]))
            c = color(i)
            pk = np.asarray(d["P_k"])
            k = np.arange(pk.size)
            err = np.asarray(d["P_k_err"])
            ax.errorbar(k, pk, yerr=err if np.isfinite(err).any() else None, ls="none",
                        marker=MARKERS[i % len(MARKERS)], ms=4.5, color=c, mfc=c if filled else "white",
                        label=rf"{d['label']}, $t$ = {d['t']:g} s, $\langle k\rangle$ = {d['mean_degree']:.2f}")
            kk = np.arange(0, kmax + 1)
            ax.plot(kk, poisson.pmf(kk, d["mean_degree"]), color=c, lw=1.0)
        ax.set_xlabel(LABELS["k"])
        ax.xaxis.set_major_locator(_locator(integer=True))
        ax.set_title(f"{state} network" + (" (before lifting)" if filled else " (after lifting)"), fontsize="medium")
        panel_letter(ax, "b" if filled else "c")
        ax.legend(frameon=False, fontsize="x-small", title="markers: DEM; curves: Poisson, same ⟨k⟩",
                  title_fontsize="x-small")
        if log:
            ax.set_yscale("log")
    axes[0].set_ylabel(LABELS["P_k"])
    return _save(fig, path)


# ----------------------------------------------------------------------------------------------
# 4. S1 and chi against <k> with the ring CP curve (Fig. 3a,b, Extended Data Fig. 4)
# ----------------------------------------------------------------------------------------------

def _ring_table(ring):
    if ring is None or isinstance(ring, pd.DataFrame):
        return ring
    p = Path(ring)
    if p.is_dir():
        p = p / "data" / "ring_broad_summary.csv"
    return pd.read_csv(p)


def percolation_vs_degree(runs, column: str = "S1", ax=None, *, ring=None, per_run: bool = True, path=None):
    r"""Fig. 3a (``S1``) / 3b (``chi``) and Extended Data Fig. 4: ``column`` against
    :math:`\langle k\rangle` for the in-container networks at every snapshot (filled) and the
    lifted networks (empty), the mean :math:`\pm` s.e. over replicas per (label, t) (``per_run``:
    also every run as a small dot, as Extended Data Fig. 4), against the ring CP model (black
    curve with its s.e. band).  ``ring``: a curve table (:func:`tanglenet.ensembles.summarize`
    rows with mean_degree, ``column``, ``column``_sem, n), a ``tanglenet reproduce`` folder (its
    ``data/ring_broad_summary.csv``) or a CSV path; None draws no curve.  Returns the Axes."""
    ax = new_axes(ax)
    ring = _ring_table(ring)
    if ring is not None and len(ring):
        r = ring.sort_values("mean_degree")
        ns = sorted(set(int(x) for x in r["n"])) if "n" in r else []
        band(ax, r["mean_degree"], r[column], r.get(f"{column}_sem"), color=_BLACK, marker=None, alpha=0.2,
             label="ring CP" + (f", N = {ns[0]}" if len(ns) == 1 else ""), zorder=1)
    lifts = lift_table(runs)
    for i, (label, folders) in enumerate(run_groups(runs).items()):
        ic = pd.concat([run_observables(r)[["t", "mean_degree", column]].assign(run=str(r)) for r in folders],
                       ignore_index=True)
        lt = lifts[lifts["label"] == label][["t", "mean_degree", column, "run"]]
        for state, df, filled in (("in-container", ic, True), ("lifted", lt, False)):
            if not len(df):
                continue
            s = mean_sem(df, ["t"], ["mean_degree", column], count="replicas")
            c = color(i)
            if per_run and s["replicas"].max() > 1:
                ax.plot(df["mean_degree"], df[column], ls="none", marker=".", ms=2.5, color=c, alpha=0.4)
            ax.errorbar(s["mean_degree"], s[column], xerr=s["mean_degree_sem"].where(s["replicas"] > 1),
                        yerr=s[f"{column}_sem"].where(s["replicas"] > 1), ls="none", marker=MARKERS[i % len(MARKERS)],
                        ms=5, color=c, mfc=c if filled else "white", label=f"{label}, {state}", zorder=3)
    ax.set_xlabel(LABELS["mean_degree"])
    return _finish(ax, column, path, fontsize="x-small")


def percolation_panel(runs, *, ring=None, path=None):
    """Fig. 3a,b side by side: S1 and chi against <k> (:func:`percolation_vs_degree`).  Returns the Figure."""
    fig, axes = new_figure(8.4, 3.4, ncols=2)
    for ax, col, letter in zip(axes, ("S1", "chi"), "ab"):
        percolation_vs_degree(runs, col, ax, ring=ring)
        panel_letter(ax, letter)
    return _save(fig, path)


def clustering_vs_degree(runs, ax=None, *, ring=None, sphere=None, path=None):
    r"""Fig. 3e: mean clustering coefficient :math:`C(\langle k\rangle)` of the in-container
    (filled, every snapshot) and lifted (empty, every lift) DEM networks
    (:func:`~tanglenet.dem.results.clustering_table`), mean :math:`\pm` s.e. over replicas per
    (label, t), against the ring CP model (black curve) and the sphere CP model (dotted) when
    their curve tables (rows with mean_degree, clustering[, clustering_sem], n) are given.
    Returns the Axes."""
    ax = new_axes(ax)
    models = {f"{name} CP" + (f", N = {int(t['n'].iloc[0])}" if "n" in t and t["n"].nunique() == 1 else ""): t
              for name, t in (("ring", _ring_table(ring)), ("sphere", sphere)) if t is not None and len(t)}
    if models:
        percolation.clustering(models, ax)
        for line in ax.get_lines():  # the model curves are guides here: no markers
            line.set_marker("")
    tab = clustering_table(runs)
    for i, label in enumerate(run_groups(runs)):
        for state, filled in (("in-container", True), ("lifted", False)):
            df = tab[(tab["label"] == label) & (tab["state"] == state)]
            if not len(df):
                continue
            m = mean_sem(df, ["t"], ["mean_degree", "clustering"], count="replicas")
            c = color(i)
            many = m["replicas"] > 1
            ax.errorbar(m["mean_degree"], m["clustering"], xerr=m["mean_degree_sem"].where(many),
                        yerr=m["clustering_sem"].where(many), ls="none", marker=MARKERS[i % len(MARKERS)], ms=5, color=c,
                        mfc=c if filled else "white", label=f"{label}, {state}", zorder=3)
    ax.set_xlabel(LABELS["mean_degree"])
    ax.set_ylabel(LABELS["clustering"])
    ax.legend(frameon=False, fontsize="xx-small", loc="upper center", bbox_to_anchor=(0.5, -0.16), ncol=2)
    if path is not None:
        _save(ax, path)
    return ax


def network_comparison_panel(runs, *, ring=None, sphere=None, ring_sizes=None, mean_degree: float = 2.1,
                             tolerance: float = 0.5, path=None):
    r"""Fig. 3e,g for the DEM networks: (e) :func:`clustering_vs_degree`; (g) :math:`n_s` of the
    lifted network closest to :math:`\langle k\rangle` = ``mean_degree`` per label
    (:func:`~tanglenet.dem.results.lifted_cluster_sizes`; only those within ``tolerance`` of it,
    as the paper compares at one :math:`\langle k\rangle`), against the ring CP model's
    :math:`n_s` near the same :math:`\langle k\rangle` (``ring_sizes``: one
    ``{"s", "n_s", ...}`` dict, e.g. from :func:`tanglenet.study.run_data.pooled_cluster_sizes`)
    and the :math:`s^{-2.19}` line.  Returns the Figure."""
    fig, axes = new_figure(9.4, 5.2, ncols=2)
    clustering_vs_degree(runs, axes[0], ring=ring, sphere=sphere)
    panel_letter(axes[0], "e")
    curves, colors = {}, []
    for i, d in enumerate(lifted_cluster_sizes(runs, mean_degree=mean_degree)):
        if abs(d["mean_degree"] - mean_degree) > tolerance:
            continue
        curves[rf"{d['label']}, lifted, $t$ = {d['t']:g} s, $\langle k\rangle$ = {d['mean_degree']:.2f}"] = d
        colors.append(color(i))
    if ring_sizes is not None:
        curves[rf"ring CP, N = {ring_sizes.get('n', '?')}, $\langle k\rangle$ = {ring_sizes['mean_degree']:.2f}"] = ring_sizes
        colors.append(MODEL_COLORS["ring"])
    if curves:
        percolation.cluster_size_distribution(curves, axes[1], colors=colors)
    axes[1].set_title(rf"lifted networks with $|\langle k\rangle - {mean_degree:g}| \leq {tolerance:g}$", fontsize="small")
    panel_letter(axes[1], "g")
    return _save(fig, path)


# ----------------------------------------------------------------------------------------------
# 5. L_z/D against eccentricity (Fig. 3c,d, Extended Data Fig. 5)
# ----------------------------------------------------------------------------------------------

def vertical_length_vs_eccentricity(runs, ax=None, *, eccentricity: str = "hook", path=None):
    r"""Fig. 3c: the vertical length :math:`L_z/D` of every lifted cluster of every lift against the
    eccentricity of its hooked (top) particle in the cluster's lifted network (``eccentricity="hook"``,
    the clusters.csv column) or the cluster's node-averaged eccentricity (``"mean"``, the paper's
    x axis), coloured by label; lines: the mean :math:`L_z/D` per eccentricity; the largest cluster
    of each lift is drawn larger with a black edge; dotted: :math:`L_z/D = e`.  Points of one label
    are shifted sideways by a fixed small offset so labels do not hide each other.  Particles that
    spilled over the rim (``spilled`` in clusters.csv) were not hung from a hook and are left out.
    Returns the Axes."""
    ax = new_axes(ax)
    tab = cluster_table(runs, mean_eccentricity=eccentricity == "mean")
    if "spilled" in tab:
        tab = tab[~tab["spilled"].fillna(False).astype(bool)]
    xcol = {"hook": "hook_eccentricity", "mean": "mean_eccentricity"}[eccentricity]
    groups = list(run_groups(runs))
    m = len(groups)
    hi = 0.0
    for i, label in enumerate(groups):
        g = tab[tab["label"] == label] if len(tab) else tab
        if not len(g):
            continue
        c = color(i)
        dx = (i - (m - 1) / 2) * 0.12 if eccentricity == "hook" else 0.0
        x = g[xcol].to_numpy(float) + dx
        y = g["L_z_over_D"].to_numpy(float)
        big = g["rank"].to_numpy() == 1
        ax.plot(x[~big], y[~big], ls="none", marker=MARKERS[i % len(MARKERS)], ms=3.5, color=c, alpha=0.6,
                mec="none", label=f"{label}, other clusters" if (~big).any() else None)
        ax.plot(x[big], y[big], ls="none", marker=MARKERS[i % len(MARKERS)], ms=6, color=c, mec=_BLACK, mew=0.8,
                label=f"{label}, largest of a lift")
        xm = np.round(g[xcol].to_numpy(float)) if eccentricity == "mean" else g[xcol].to_numpy(float)
        mean = pd.Series(y).groupby(xm).mean()
        ax.plot(mean.index.to_numpy() + dx, mean.to_numpy(), color=c, lw=1.2, label=f"{label}, mean per $e$")
        hi = max(hi, float(np.nanmax(x)), float(np.nanmax(y)))
    if hi > 0:
        ax.plot([0, hi], [0, hi], color="0.5", ls=":", lw=1, label=r"$L_z/D = e$")
    if eccentricity == "hook":
        ax.xaxis.set_major_locator(_locator(integer=True))
    ax.set_xlabel("eccentricity of the hooked particle $e$ (links)" if eccentricity == "hook"
                  else r"mean eccentricity $\bar e$ of the cluster (links)")
    ax.set_ylabel(r"$L_z/D$")
    ax.legend(frameon=False, fontsize="x-small")
    _save(ax, path)
    return ax


def largest_vertical_length(runs, ax=None, *, ring=None, k_half: dict | float | None = None, path=None):
    r"""Fig. 3d: :math:`L_z/D` of the largest lifted cluster against the lifted
    :math:`\langle k\rangle` (mean :math:`\pm` s.e. over replicas per label and t), with the ring CP
    model's mean eccentricity of its largest cluster (black, ``ring``: a curve table with
    ``eccentricity_mean``, a reproduce folder, or a CSV path).  With ``k_half`` (a number, or
    label -> number; the ring curve uses the key ``"ring"`` or the number) the x axis is
    :math:`\langle k\rangle/k_{1/2}` as in the paper.  Returns the Axes."""
    ax = new_axes(ax)

    def kh(key):
        if k_half is None:
            return 1.0
        if isinstance(k_half, dict):
            return float(k_half.get(key, np.nan))
        return float(k_half)

    if ring is not None:
        r = ring if isinstance(ring, pd.DataFrame) else pd.read_csv(
            Path(ring) / "data" / "ring_eccentricity_summary.csv" if Path(ring).is_dir() else ring)
        r = r.sort_values("mean_degree")
        ns = sorted(set(int(x) for x in r["n"])) if "n" in r else []
        band(ax, r["mean_degree"] / kh("ring"), r["eccentricity_mean"], r.get("eccentricity_mean_sem"), color=_BLACK,
             marker=None, alpha=0.2, label="ring CP, mean eccentricity" + (f", N = {ns[0]}" if len(ns) == 1 else ""),
             zorder=1)
    lifts = lift_table(runs)
    for i, label in enumerate(run_groups(runs)):
        g = lifts[lifts["label"] == label]
        if not len(g):
            continue
        s = mean_sem(g, ["t"], ["mean_degree", "largest_L_z_over_D"], count="replicas")
        rep = s["replicas"] > 1
        c = color(i)
        ax.errorbar(s["mean_degree"] / kh(label), s["largest_L_z_over_D"],
                    xerr=(s["mean_degree_sem"] / kh(label)).where(rep), yerr=s["largest_L_z_over_D_sem"].where(rep),
                    ls="none", marker=MARKERS[i % len(MARKERS)], ms=5, color=c, mfc="white",
                    label=f"{label}, largest lifted cluster", zorder=3)
    ax.set_xlabel(r"$\langle k\rangle / k_{1/2}$" if k_half is not None else r"lifted $\langle k\rangle$")
    ax.set_ylabel(r"$L_z/D$ (largest cluster), $\bar e$ (ring CP)")
    ax.legend(frameon=False, fontsize="x-small")
    _save(ax, path)
    return ax


def vertical_length_panel(runs, *, ring=None, k_half=None, path=None):
    """Fig. 3c,d side by side (:func:`vertical_length_vs_eccentricity`, :func:`largest_vertical_length`).
    Returns the Figure."""
    fig, axes = new_figure(8.4, 3.6, ncols=2)
    vertical_length_vs_eccentricity(runs, axes[0])
    largest_vertical_length(runs, axes[1], ring=ring, k_half=k_half)
    panel_letter(axes[0], "c")
    panel_letter(axes[1], "d")
    return _save(fig, path)


# ----------------------------------------------------------------------------------------------
# 6. finite-size scaling with eta_eff (Fig. 4e,f, Extended Data Fig. 7e,f)
# ----------------------------------------------------------------------------------------------

def effective_density_collapse(runs, fits, axes=None, *, eta_c: float = PAPER_FSS["eta_c"],
                               beta: float = PAPER_FSS["beta"], gamma: float = PAPER_FSS["gamma"],
                               nu_bar: float = PAPER_FSS["nu_bar"], states=("lifted", "in-container"),
                               extrapolate: bool = False, path=None):
    r"""Extended Data Fig. 7e,f (top: :math:`S_1, S_2` and :math:`\chi` against
    :math:`\eta_{\rm eff}`) and Fig. 4e,f (bottom: the collapse
    :math:`S_i N^{\beta/\bar\nu}` and :math:`\chi N^{-\gamma/\bar\nu}` against
    :math:`(\eta_{\rm eff}-\eta_c)N^{1/\bar\nu}`, paper Eqs. 3, 4).

    :math:`\eta_{\rm eff}(\langle k\rangle; N)` is the ring-model density with the measured
    :math:`\langle k\rangle`, from the fit :math:`\eta = p_1\langle k\rangle + p_2\langle k\rangle^{p_3}`
    of the ring CP model (``fits``, Fig. 4a; :func:`effective_density_points`).  The paper draws
    the lifted networks of θ = 20° for N = 500, 1400, 4000; here every label and N of ``runs``:
    one colour per (label, N), circles for lifted and squares for in-container networks; in the
    S panels S1 empty and S2 filled (Fig. 4e), in the χ panels lifted empty and in-container
    filled.  Mean :math:`\pm` s.e. over replicas at each t (x: the mean of the per-run
    :math:`\eta_{\rm eff}`).  Points whose <k> lies outside the range the fit was made on are left
    out (the empirical fit does not extrapolate; ``extrapolate=True`` draws them faded); the
    title says how many, and which fitted N stood in for a run's N.  Returns the Figure (2 x 2).
    """
    from matplotlib.lines import Line2D

    if axes is None:
        fig, axes = new_figure(8.8, 7.0, nrows=2, ncols=2)
    axes = np.asarray(axes).reshape(2, 2)
    fig = axes[0, 0].figure
    pts = effective_density_points(runs, fits, states=states)
    order = list(run_groups(runs))
    keys = sorted({(r.label, r.n) for r in pts.itertuples()}, key=lambda k: (order.index(k[0]), k[1]))
    shape = {"lifted": "o", "in-container": "s"}
    left_out = 0
    for (label, n), g in pts.groupby(["label", "n"], sort=False):
        c = color(keys.index((label, n)))
        for state, gs in g.groupby("state"):
            s = mean_sem(gs.assign(k_extrapolated=gs["k_extrapolated"].astype(float)), ["t"],
                         ["eta_eff", "S1", "S2", "chi", "k_extrapolated"], count="replicas")
            faded = s["k_extrapolated"].to_numpy() > 0
            if not extrapolate:
                left_out += int(faded.sum())
            rep = (s["replicas"] > 1).to_numpy()
            xs = ((s["eta_eff"] - eta_c) * n ** (1.0 / nu_bar)).to_numpy()
            for q, filled in (("S1", False), ("S2", True), ("chi", state == "in-container")):
                y = s[q].to_numpy()
                e = np.where(rep, s[f"{q}_sem"].to_numpy(), np.nan)
                power = -gamma / nu_bar if q == "chi" else beta / nu_bar
                col = 1 if q == "chi" else 0
                for row, x, scale in ((0, s["eta_eff"].to_numpy(), 1.0), (1, xs, float(n) ** power)):
                    for sel, alpha in ((~faded, 1.0), (faded, 0.3)):
                        if not sel.any() or (alpha < 1 and not extrapolate):
                            continue
                        axes[row, col].errorbar(x[sel], y[sel] * scale,
                                                yerr=e[sel] * scale if np.isfinite(e[sel]).any() else None,
                                                ls="none", marker=shape[state], ms=4.5, color=c,
                                                mfc=c if filled else "white", alpha=alpha)
    for col in (0, 1):
        axes[0, col].axvline(eta_c, color="#D55E00", ls="--", lw=1)
        axes[1, col].axvline(0.0, color="0.5", ls=":", lw=1)
        axes[0, col].set_xlabel(r"$\eta_{\rm eff}(\langle k\rangle; N)$")
        axes[1, col].set_xlabel(r"$(\eta_{\rm eff} - \eta_c)\,N^{1/\bar\nu}$")
    axes[0, 0].set_ylabel(r"$S_1$ (empty), $S_2$ (filled)")
    axes[0, 1].set_ylabel(LABELS["chi"])
    axes[1, 0].set_ylabel(r"$S_1\,N^{\beta/\bar\nu}$ (empty), $S_2\,N^{\beta/\bar\nu}$ (filled)")
    axes[1, 1].set_ylabel(r"$\chi\,N^{-\gamma/\bar\nu}$")
    for a, letter in zip(axes.ravel(), ("ED7e", "ED7f", "4e", "4f")):  # Extended Data Fig. 7e,f; Fig. 4e,f
        panel_letter(a, letter)
    # a compact legend: colour = (label, N), shape = network
    handles = [Line2D([], [], ls="none", marker="o", color=color(i),
                      label=lab if lab.startswith(f"N = {n},") else f"{lab}, N = {n}")   # (shipped labels name N)
               for i, (lab, n) in enumerate(keys)]
    handles += [Line2D([], [], ls="none", marker=shape[st], color="0.3", mfc="white", label=st) for st in states]
    axes[0, 0].legend(handles=handles, frameon=False, fontsize="x-small")
    axes[0, 1].legend(handles=[Line2D([], [], ls="none", marker=shape[st], color="0.3",
                                      mfc="0.3" if st == "in-container" else "white", label=st) for st in states],
                      frameon=False, fontsize="x-small")
    notes = []
    for n in sorted(set(pts["n"])) if len(pts) else []:
        fn = int(pts.loc[pts["n"] == n, "fit_n"].iloc[0])
        kr = pts.loc[pts["n"] == n, "k_range"].iloc[0]
        how = "own fit" if fn == n else "fits interpolated in log N" if fn == -1 else f"fit of N = {fn}"
        notes.append(f"N = {n}: {how}, fitted on <k> in [{kr[0]:.2f}, {kr[1]:.2f}]")
    if left_out:
        notes.append(f"{left_out} point(s) with <k> outside it left out")
    elif extrapolate and len(pts) and pts["k_extrapolated"].any():
        notes.append("faded: <k> outside it (extrapolated)")
    fig.suptitle(rf"$\eta_c$ = {eta_c:.4g}, $\beta$ = {beta:g}, $\gamma$ = {gamma:g}, $\bar\nu$ = {nu_bar:g}"
                 + (f"\n{'; '.join(notes)}" if notes else ""), fontsize="small")
    return _save(fig, path)


# ----------------------------------------------------------------------------------------------
# 7. 3D picture of the lifted clusters (Fig. 1d)
# ----------------------------------------------------------------------------------------------

def _circles(centres, normals, radius: float, points: int = 40) -> np.ndarray:
    """(n, points + 1, 3): closed polylines of the circles of ``radius`` about ``centres`` with unit ``normals``."""
    c = np.asarray(centres, dtype=float).reshape(-1, 3)
    nrm = np.asarray(normals, dtype=float).reshape(-1, 3)
    nrm = nrm / np.linalg.norm(nrm, axis=1, keepdims=True)
    ref = np.where(np.abs(nrm[:, [0]]) < 0.9, np.array([[1.0, 0, 0]]), np.array([[0, 1.0, 0]]))
    u = np.cross(nrm, ref)
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    v = np.cross(nrm, u)
    phi = np.linspace(0.0, 2 * np.pi, points + 1)
    cos, sin = np.cos(phi)[None, :, None], np.sin(phi)[None, :, None]
    return c[:, None, :] + radius * (cos * u[:, None, :] + sin * v[:, None, :])


def lifted_clusters_3d(lift, ax=None, *, clusters: int | list = 6, arrange: str = "row", points: int = 40, path=None):
    r"""Fig. 1d: the first lifted clusters of one lift in 3D, each ring drawn as the circle of the
    particle's centreline (centre and normal at the cluster's completion, radius R = D/2 of the run's
    template; the C's opening is not stored, so full circles), one colour per cluster.

    ``lift``: a :class:`Lift` or a ``lift_t<s>`` folder; ``clusters``: the first k in lift order or
    a list of cluster ids.  ``arrange="row"`` hangs the clusters side by side from their hooked
    particle (grey line: the hook), tops level, in lift order along x; ``"in_place"`` draws them
    where they were completed (they overlap: each was lifted from the same container).  ``ax``
    must be a 3D Axes.  Returns the Axes.
    """
    from matplotlib.figure import Figure
    from mpl_toolkits.mplot3d.art3d import Line3DCollection

    lf = lift if isinstance(lift, Lift) else load_lift(lift)
    new = ax is None
    if new:
        fig = Figure(figsize=(8.0, 4.0))
        ax = fig.add_axes((0.0, 0.04, 0.8, 0.86), projection="3d")
    elif not hasattr(ax, "zaxis"):
        raise ValueError("lifted_clusters_3d needs a 3D Axes (projection='3d')")
    ids = lf.clusters["cluster"].to_numpy()
    ids = list(ids[:int(clusters)]) if isinstance(clusters, (int, np.integer)) else list(clusters)
    rad = lf.ring_radius
    x0 = 0.0
    lo, hi = np.full(3, np.inf), np.full(3, -np.inf)
    sizes, handles = [], []
    for k, cid in enumerate(ids):
        m = lf.members[lf.members["cluster"] == cid]
        row = lf.clusters[lf.clusters["cluster"] == cid].iloc[0]
        rings = _circles(m[["x", "y", "z"]].to_numpy(float), m[["nx", "ny", "nz"]].to_numpy(float), rad, points)
        hook = m["particle"].to_numpy() == int(row["hook_particle"])
        if arrange == "row":  # left end at x0, centred in y, top (of the highest ring) at z = 0
            p = rings.reshape(-1, 3)
            rings = rings + np.array([x0 - p[:, 0].min(), -p[:, 1].mean(), -p[:, 2].max()])
            x0 = rings[..., 0].max() + rad  # one ring radius between clusters
        elif arrange != "in_place":
            raise ValueError(f"arrange must be 'row' or 'in_place', got {arrange!r}")
        segs = np.stack([rings[:, :-1], rings[:, 1:]], axis=2).reshape(-1, 2, 3)
        handles.append(Line3DCollection(segs, colors=color(k), linewidths=0.8, clip_on=False,
                                        label=f"cluster {k + 1}: s = {int(row['size'])}"))
        ax.add_collection3d(handles[-1])
        pts = rings.reshape(-1, 3)
        lo, hi = np.minimum(lo, pts.min(axis=0)), np.maximum(hi, pts.max(axis=0))
        if hook.any():  # the hook: up from the top of the hooked ring
            h = rings[np.flatnonzero(hook)[0]]
            h = h[np.argmax(h[:, 2])]
            ax.plot([h[0], h[0]], [h[1], h[1]], [h[2], h[2] + 1.5 * rad], color="0.45", lw=1.0, clip_on=False)
            hi[2] = max(hi[2], h[2] + 1.5 * rad)
        sizes.append(int(row["size"]))
    if np.all(np.isfinite(lo)):
        span = hi - lo
        ax.set_xlim(lo[0], hi[0])
        ax.set_ylim(lo[1], hi[1])
        ax.set_zlim(lo[2], hi[2])
        if new:  # a figure about as tall as the clusters hang
            ax.figure.set_size_inches(8.0, float(np.clip(6.6 * span[2] / max(span[0], 1e-9) + 1.4, 3.0, 7.0)))
        r = span[2] / max(span[0], 1e-9)  # 3D axes leave a wide margin: zoom in on a flat row of clusters
        ax.set_box_aspect(tuple(np.maximum(span, 1e-9)), zoom=1.4 if r < 0.35 else 1.15 if r < 0.8 else 0.95)
    ax.set_xlabel(r"$x$ ($d$)", fontsize="small")
    ax.set_ylabel(r"$y$ ($d$)", fontsize="small")
    ax.set_zlabel(r"$z$ ($d$)", fontsize="small")
    for axis in (ax.xaxis, ax.zaxis):
        axis.set_major_locator(_locator(4))
    ax.yaxis.set_major_locator(_locator(2))
    ax.yaxis.set_ticklabels([])  # the clusters are a ring or two deep: y ticks would only crowd
    ax.tick_params(labelsize="x-small")
    ax.set_proj_type("ortho")
    ax.view_init(elev=12, azim=-70)
    (ax.figure if new else ax).legend(handles=handles, frameon=False, fontsize="x-small", loc="center right")
    all_sizes = lf.clusters["size"].astype(int).tolist()
    shown = ", ".join(f"$s_{{{i + 1}}}$={s}" for i, s in enumerate(sizes))
    if new:
        panel_letter(ax, "d")
    ax.set_title(f"θ = {lf.theta:g}°, N = {lf.n}, lifted after t = {lf.t:g} s: first {len(sizes)} of "
                 f"{len(all_sizes)} clusters in lift order ({shown})", fontsize="small")
    _save(ax, path)
    return ax


# ----------------------------------------------------------------------------------------------
# Lifted S1 against theta, and the lifted observables against (<k> - k_1/2) / k_1/2
# (Extended Data Figs. 1f,g, 4e,f and 5b)
# ----------------------------------------------------------------------------------------------

def lifted_theta_panel(runs, *, path=None):
    r"""(a) lifted S1 against theta at each lift time t (empty markers; mean and standard error
    over the seeds with a lift at that (theta, t)), with the in-container S1 of the same snapshots
    (filled) - Extended Data Fig. 1f,g; (b) lifted S1, (c) lifted chi and (d) the width W/D of the
    largest lifted cluster against :math:`(\langle k\rangle - k_{1/2}) / k_{1/2}`, for the angles
    whose lifted :math:`k_{1/2}` is bracketed (:func:`tanglenet.dem.results.lifted_k_half`, kind
    "interpolated") - Extended Data Figs. 4e,f and 5b; (Fig. 3b inset) the largest lifted chi
    over the lifts of each angle, a lower bound of the peak height of the lifted chi(<k>) (the paper:
    it rises with theta up to 72 deg).  Returns the Figure."""
    tab = lift_table(runs)
    if tab.empty:
        raise ValueError("no lifts in these runs")
    tab = tab.assign(D=[float(read_json(Path(r) / "manifest.json")["params"]["ring_diameter"]) for r in tab["run"]])
    fig, axes = new_figure(17.5, 3.4, ncols=5)
    ax = axes[4]
    peak = tab.groupby("theta", sort=True).agg(chi_max=("chi", "max"), lifts=("chi", "size")).reset_index()
    ax.plot(peak["theta"], peak["chi_max"], ls="-", marker="s", mfc="none", color=color(0),
            label="largest lifted chi over the lifts\n(a lower bound of the peak height)")
    for th, c, k in peak[["theta", "chi_max", "lifts"]].itertuples(index=False):
        ax.annotate(f"{k}", (th, c), textcoords="offset points", xytext=(0, 5), ha="center", fontsize="x-small")
    ax.set_xlabel(r"$\theta$ (deg)")
    ax.set_ylabel(r"max lifted $\chi$")
    ax.set_title("numbers: lifts per angle", fontsize="small", loc="right")
    ax.legend(frameon=False, fontsize="x-small", loc="lower left")
    panel_letter(ax, "3b inset")
    ax = axes[0]
    for i, (t, g) in enumerate(tab.groupby("t", sort=True)):
        rows = []
        for theta, h in g.groupby("theta", sort=True):
            s1, ic = h["S1"].to_numpy(float), h["ic_S1"].to_numpy(float)
            e = s1.std(ddof=1) / np.sqrt(len(s1)) if len(s1) > 1 else np.nan
            rows.append((theta, s1.mean(), e, ic.mean(), len(h)))
        th, m, e, mi, k = (np.array(c) for c in zip(*rows))
        ax.errorbar(th, m, yerr=np.nan_to_num(e), ls="-", marker="o", mfc="none", color=color(i), capsize=2,
                    label=f"t = {t:g} s, lifted")
        ax.plot(th, mi, ls=":", marker="o", ms=3, color=color(i))
    ax.set_xlabel(r"$\theta$ (deg)")
    ax.set_ylabel(LABELS.get("S1", "S1"))
    ax.set_ylim(-0.02, 1.02)
    ax.set_title("lifted (open); in-container (dotted)", fontsize="small", loc="right")
    ax.legend(frameon=False, fontsize="x-small")
    panel_letter(ax, "ED1f,g")
    kh = lifted_k_half(tab)
    kh = kh[kh["kind"] == "interpolated"].set_index("theta")["k_half"]
    for ax, col, letter, ylab in ((axes[1], "S1", "ED4e", LABELS.get("S1", "S1")),
                                  (axes[2], "chi", "ED4f", LABELS.get("chi", "chi")),
                                  (axes[3], "W_over_D", "ED5b", r"$W/D$ of the largest lifted cluster")):
        for j, (theta, g) in enumerate(tab.groupby("theta", sort=True)):
            if theta not in kh.index:
                continue
            x = (g["mean_degree"].to_numpy(float) - kh[theta]) / kh[theta]
            y = (g["largest_W"] / g["D"]).to_numpy(float) if col == "W_over_D" else g[col].to_numpy(float)
            o = np.argsort(x)
            ax.plot(x[o], y[o], ls="-", marker="o", mfc="none", color=color(j),
                    label=f"theta = {theta:g} deg, k_1/2 = {kh[theta]:.2f}")
        ax.axvline(0.0, color="0.6", lw=0.8, ls="--")
        ax.set_xlabel(r"$(\langle k\rangle - k_{1/2}) / k_{1/2}$ (lifted)")
        ax.set_ylabel(ylab)
        if not len(kh):
            ax.text(0.5, 0.5, "no angle with a bracketed k_1/2", transform=ax.transAxes, ha="center", fontsize="small")
        else:
            ax.legend(frameon=False, fontsize="x-small")
        panel_letter(ax, letter)
    axes[1].set_title("lifted, rescaled by k_1/2", fontsize="small", loc="right")
    _save(fig, path)
    return fig


def _sizes_beside_ring(ax, n: int, edges, label: str, ring_sizes: dict | None, log_bins: bool, letter: str) -> None:
    """n_s of one network (blue) and, from ``ring_sizes``, the ring CP n_s at the closest <k> (black)."""
    k = 2.0 * len(edges) / n
    s, n_s = cluster_size_distribution(n, edges)
    curves = {label: {"s": s, "n_s": n_s}}
    cols = [color(0)]
    if ring_sizes:
        _, rd = min(ring_sizes.items(), key=lambda kv: abs(kv[1]["mean_degree"] - k))
        curves[f"ring CP, N = {rd.get('n')}, <k> = {rd['mean_degree']:.2f}"] = {
            **rd, "giant": min(rd.get("giant", np.inf), 0.5 * rd.get("n", np.inf))}
        cols.append(_BLACK)
    percolation.cluster_size_distribution(curves, ax, tau=None, colors=cols, log_bins=log_bins)
    ax.legend(frameon=False, fontsize="x-small", loc="lower left")
    panel_letter(ax, letter)


def lifted_cluster_size_panel(runs, *, ring_sizes: dict | None = None, ring=None, panels: int = 4, log_bins: bool = True,
                              path=None):
    r"""Extended Data Fig. 6e-h, j for the lifted networks.  (e-h) :math:`n_s` of ``panels`` lifted
    networks spread over the lifted :math:`\langle k\rangle` range (empty markers), each with the ring
    CP :math:`n_s` of ``ring_sizes`` (label -> ``{"s", "n_s", "mean_degree", ...}``, e.g.
    :func:`tanglenet.study.run_data.pooled_cluster_sizes`) at the closest :math:`\langle k\rangle`
    (black); (j) the total cluster number :math:`\sum_s n_s = N_c/N` (connected components of each
    lifted network) of every lift against its
    :math:`\langle k\rangle`, one colour per label, with the ring CP curve of ``ring`` (a curve table
    with mean_degree, num_clusters, n).  ``log_bins``: n_s averaged in logarithmic bins (as
    :func:`tanglenet.plotting.percolation.cluster_size_distribution`).  Returns the Figure."""
    groups = run_groups(runs)
    lifts = [(label, lf) for label, folders in groups.items() for run in folders for lf in load_lifts(run)]
    if not lifts:
        raise ValueError("no lifts in these runs")
    lifts.sort(key=lambda x: 2.0 * len(x[1].edges) / x[1].n)
    pick = sorted({int(round(i)) for i in np.linspace(0, len(lifts) - 1, min(panels, len(lifts)))})
    fig, axes = new_figure(4.0 * (len(pick) + 1), 3.4, ncols=len(pick) + 1)
    for ax, i, letter in zip(axes, pick, "efgh"):
        label, lf = lifts[i]
        k = 2.0 * len(lf.edges) / lf.n
        _sizes_beside_ring(ax, lf.n, lf.edges, f"lifted, {label}, t = {lf.t:g} s, <k> = {k:.2f}", ring_sizes,
                           log_bins, letter)
        for ln in ax.lines[:1]:
            ln.set_markerfacecolor("none")
    ax = axes[-1]
    # N_c of the lifted network: its connected components (as in panels e-h; a lifted cluster that
    # lost links on the way up counts as its pieces)
    for j, label in enumerate(groups):
        pts = [(2.0 * len(lf.edges) / lf.n, float(np.sum(cluster_size_distribution(lf.n, lf.edges)[1])))
               for lb, lf in lifts if lb == label]
        if pts:
            ax.plot(*zip(*pts), ls="none", marker="o", mfc="none", color=color(j), label=f"lifted, {label}")
    if ring is not None:
        percolation.total_cluster_number(ring, ax, label="ring CP")
    ax.set_yscale("log")
    ax.set_xlabel(r"$\langle k\rangle$")
    ax.set_ylabel(r"$\sum_s n_s = N_c/N$")
    ax.legend(frameon=False, fontsize="x-small")
    panel_letter(ax, "j")
    _save(fig, path)
    return fig


def in_container_cluster_size_panel(run, *, ring_sizes: dict | None = None, panels: int = 4, log_bins: bool = True,
                                    path=None):
    r"""Extended Data Fig. 6a-d for one DEM run: :math:`n_s` of the in-container networks at (up to
    ``panels``) snapshots (blue), each with the ring CP :math:`n_s` of ``ring_sizes`` at
    the closest :math:`\langle k\rangle` (black; as :func:`lifted_cluster_size_panel`).  The giant
    cluster is the lone marker at the right.  Returns the Figure."""
    run = Path(run)
    params = read_json(run / "manifest.json")["params"]
    obs = run_observables(run)
    times = [float(t) for t in obs["t"]]
    pick = [times[int(round(i))] for i in np.linspace(0, len(times) - 1, min(panels, len(times)))]
    pick = list(dict.fromkeys(pick))
    fig, axes = new_figure(4.0 * len(pick), 3.4, ncols=len(pick))
    for ax, t, letter in zip(np.atleast_1d(axes), pick, "abcd"):
        e = pd.read_parquet(run / "networks" / f"{snapshot_name_of(t)}.parquet")[["i", "j"]].to_numpy(np.int64)
        n = int(params["n"])
        _sizes_beside_ring(ax, n, e, rf"in-container, $\theta$ = {float(params['theta']):g}°, N = {n}, t = {t:g} s, "
                           f"<k> = {2.0 * len(e) / n:.2f}", ring_sizes, log_bins, letter)
    _save(fig, path)
    return fig
