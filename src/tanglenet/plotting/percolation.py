r"""Percolation figures: :math:`S_1`, :math:`\chi`, eccentricity and :math:`C` against :math:`\langle k\rangle`
(paper Fig. 3a, b, d, e), cluster-size distributions (Fig. 3g, Extended Data Fig. 6), and the
finite-size-scaling panels (Fig. 4a-d, Extended Data Fig. 7).

Input convention ("curve table"): a :class:`pandas.DataFrame` with one row per grid point, the
columns ``n`` (number of objects N), ``eta`` (:math:`\eta`) and, for each observable
``q`` drawn, its ensemble mean ``q`` and standard error ``q_sem`` (or ``q_err``) - exactly
what :func:`tanglenet.ensembles.summarize` returns.  Missing error columns draw no band.
Every function is ``f(result, ax=None, **options) -> Axes``.
"""

from __future__ import annotations

import numpy as np

from ..reference import PAPER_ETA_C_EFF, PAPER_EXPONENTS, PAPER_TAU

from .style import LABELS, MARKERS, MODEL_COLORS, MODEL_STYLES, band, color, model_color, new_axes

__all__ = ["curves", "order_parameter", "susceptibility", "eccentricity", "clustering", "cluster_size_distribution",
           "total_cluster_number", "mean_degree_vs_density", "ratio_crossing", "collapse", "finite_size_curves",
           "susceptibility_distance"]


def _err(df, col):
    for suffix in ("_err", "_sem"):
        if col + suffix in df.columns:
            return df[col + suffix].to_numpy()
    return None


def curves(table, y: str, ax=None, *, x: str = "mean_degree", by: str | None = "n", label_fmt: str = "N = {}",
           filled: bool = True, colors=None, marker: bool = True):
    """Mean of ``y`` against ``x`` with standard-error bands, one curve per value of ``by``."""
    ax = new_axes(ax)
    groups = [(None, table)] if by is None or by not in table.columns else list(table.groupby(by, sort=True))
    for i, (key, g) in enumerate(groups):
        c = colors[i] if colors is not None else color(i)
        band(ax, g[x], g[y], _err(g, y), color=c, label=None if key is None else label_fmt.format(key),
             marker=MARKERS[i % len(MARKERS)] if marker else None, filled=filled)
    ax.set_xlabel(LABELS.get(x, x))
    ax.set_ylabel(LABELS.get(y, y))
    if len(groups) > 1 or groups[0][0] is not None:
        ax.legend(frameon=False, fontsize="small")
    return ax


def order_parameter(table, ax=None, *, k_half: float | None = None, x: str = "mean_degree", by: str | None = "n",
                    colors=None):
    r"""Fig. 3a: :math:`S_1(\langle k\rangle)`; a dotted line marks :math:`k_{1/2}` where :math:`S_1 = 1/2`.

    ``colors``: one per curve (default the series colours; one model alone: its colour,
    :data:`~tanglenet.plotting.style.MODEL_COLORS`)."""
    ax = curves(table, "S1", ax, x=x, by=by, colors=colors)
    if k_half is not None and np.isfinite(k_half):
        ax.axvline(k_half, color="0.4", ls=":", lw=1)
        ax.axhline(0.5, color="0.6", ls=":", lw=0.8)
        ax.annotate(rf"$k_{{1/2}} = {k_half:.2f}$", (k_half, 0.5), xytext=(6, -14), textcoords="offset points",
                    fontsize="small")
    ax.set_ylim(-0.02, 1.02)
    return ax


def susceptibility(table, ax=None, *, x: str = "mean_degree", by: str | None = "n", colors=None):
    r"""Fig. 3b: :math:`\chi(\langle k\rangle)`, the mean size of the non-largest clusters (``colors`` as
    :func:`order_parameter`)."""
    return curves(table, "chi", ax, x=x, by=by, colors=colors)


def eccentricity(table, ax=None, *, x: str = "mean_degree", by: str | None = "n", k_half: float | None = None,
                 colors=None):
    r"""Fig. 3d: node-averaged eccentricity of the largest cluster against :math:`\langle k\rangle`.

    With ``k_half`` the x axis is :math:`\langle k\rangle / k_{1/2}` as in the paper.
    """
    if k_half is not None:
        table = table.copy()
        table["_x"] = table[x] / k_half
        ax = curves(table, "eccentricity_mean", ax, x="_x", by=by, colors=colors)
        ax.set_xlabel(r"$\langle k\rangle / k_{1/2}$")
    else:
        ax = curves(table, "eccentricity_mean", ax, x=x, by=by, colors=colors)
    ax.set_ylabel(r"$\bar e$ of the largest cluster (links)")
    return ax


def clustering(tables: dict, ax=None, *, x: str = "mean_degree", logy: bool = False):
    r"""Fig. 3e: mean clustering coefficient :math:`C(\langle k\rangle)` of several models.

    ``tables`` maps a label to a curve table; the label's first word picks the line style as in
    the paper (``ring``: solid black, ``sphere``: dotted, ``ER``: dashed).
    """
    ax = new_axes(ax)
    styles = {m: (MODEL_STYLES[m], MODEL_COLORS[m], mk) for m, mk in (("ring", "o"), ("sphere", "s"), ("er", "^"))}
    for i, (label, t) in enumerate(tables.items()):
        ls, c, m = styles.get(str(label).split()[0].lower(), ("-", color(i), MARKERS[i % len(MARKERS)]))
        t = t.sort_values(x)
        e = _err(t, "clustering")
        if e is not None:
            ax.fill_between(t[x], t["clustering"] - e, t["clustering"] + e, color=c, alpha=0.25, lw=0)
        ax.plot(t[x], t["clustering"], ls=ls, color=c, marker=m, ms=3, mfc="white", label=label, lw=1.2)
    ax.set_xlabel(LABELS.get(x, x))
    ax.set_ylabel(LABELS["clustering"])
    if logy:
        ax.set_yscale("log")
    ax.legend(frameon=False, fontsize="small")
    return ax


def _log_binned(s, ns, bins_per_decade: int = 5, err=None):
    """Logarithmically binned n_s: the mean of n_s over the integers of each bin (sizes absent count 0).

    Returns (centres, values, errors) for every bin from s = 1 to the largest size; a bin without any
    cluster has value NaN, so a line drawn through the values breaks there (an isolated giant
    cluster stays an isolated point).  ``err``: the standard error of each n_s; a bin's error is
    the root sum of squares over its integers divided by its width (NaN without ``err``).
    """
    s = np.asarray(s, dtype=float)
    ns = np.asarray(ns, dtype=float)
    e = None if err is None else np.asarray(err, dtype=float)
    if s.size == 0:
        return s, ns, ns.copy()
    smax = s.max()
    edges = np.unique(np.floor(np.logspace(0, np.log10(smax) + 1e-9, int(np.log10(max(smax, 2)) * bins_per_decade) + 2)))
    edges = np.append(edges, smax + 1)
    centres, vals, errs = [], [], []
    for lo, hi in zip(edges[:-1], edges[1:]):
        m = (s >= lo) & (s < hi)
        width = hi - lo
        centres.append(np.sqrt(lo * (hi - 1)) if hi - 1 > lo else lo)
        total = ns[m].sum() if m.any() else 0.0
        vals.append(total / width if total > 0 else np.nan)
        errs.append(np.sqrt(np.nansum(e[m] ** 2)) / width if e is not None and total > 0 else np.nan)
    return np.asarray(centres), np.asarray(vals), np.asarray(errs)


def cluster_size_distribution(result, ax=None, *, tau: float | None = PAPER_TAU, log_bins: bool = True,
                              anchor: float | None = None, colors=None, giant: dict | None = None):
    r"""Fig. 3g / Extended Data Fig. 6: :math:`n_s = N_s/N` against :math:`s` on log-log axes.

    ``result`` maps a label to ``{"s": sizes, "n_s": values}`` (optional ``"n_s_err"``: standard
    errors, drawn as a band; ``"giant"``: the mean size of the largest cluster) or is one such
    dict.  Lines join neighbouring non-empty bins only, and never reach beyond half the giant
    cluster's size: the giant cluster is a lone marker (the paper's "isolated data points").  With ``tau`` a
    guide line :math:`\propto s^{-\tau}` (the paper's blue line) runs through the first curve at
    ``s = anchor`` (default: the geometric middle of its contiguous range from s = 2) over that
    range.  ``log_bins`` averages n_s in logarithmic bins (per integer size) so the sparse
    large-s tail is readable.  ``colors``: one per curve.  ``giant``: label -> the giant cluster
    size, drawn as a red vertical line (Extended Data Fig. 6c,d).  Bands are symmetric in log
    (:math:`n_s \times (1 + e/n_s)^{\pm 1}`), so they stay positive on log axes.
    """
    ax = new_axes(ax)
    if "s" in result and "n_s" in result:
        result = {None: result}
    first = None
    for i, (label, d) in enumerate(result.items()):
        c = colors[i] if colors is not None else color(i)
        s, ns = np.asarray(d["s"], dtype=float), np.asarray(d["n_s"], dtype=float)
        err = d.get("n_s_err")
        if log_bins:
            s, ns, e = _log_binned(s, ns, err=err)
        else:
            e = np.full_like(ns, np.nan) if err is None else np.asarray(err, dtype=float)
            ns = np.where(ns > 0, ns, np.nan)
        ok = np.isfinite(ns) & (ns > 0)
        g = d.get("giant")
        finite = s < 0.5 * g if g is not None and np.isfinite(g) and g > 4 else np.ones_like(ok)
        okb = ok & np.isfinite(e) & finite
        if okb.any():
            f = 1.0 + np.where(okb, e, np.nan) / ns
            ax.fill_between(s, ns / f, ns * f, color=c, alpha=0.25, lw=0)
        mk = MARKERS[i % len(MARKERS)]
        ax.plot(s, np.where(finite, ns, np.nan), marker=mk, ls="-", lw=0.8, ms=3.5, color=c, mfc="white", label=label)
        if (ok & ~finite).any():  # the giant cluster: markers only
            ax.plot(s[ok & ~finite], ns[ok & ~finite], marker=mk, ls="none", ms=4.5, color=c, mfc="white")
        if first is None and ok.any():
            # the contiguous run of non-empty bins from the smallest size: the finite clusters
            stop = int(np.argmin(ok)) if not ok.all() else ok.size
            first = (s[:stop][ok[:stop]], ns[:stop][ok[:stop]])
    ax.set_xscale("log")
    ax.set_yscale("log")
    if tau is not None and first is not None and first[0].size >= 2:
        s_lo, s_hi = max(2.0, first[0].min()), max(first[0].max(), 4.0)
        s0 = anchor if anchor is not None else float(np.sqrt(s_lo * s_hi))
        y0 = np.interp(np.log(s0), np.log(first[0]), np.log(first[1]))
        xs = np.logspace(np.log10(s_lo), np.log10(s_hi), 20)
        ax.plot(xs, np.exp(y0) * (xs / s0) ** (-tau), color=MODEL_COLORS["dem"], lw=1.5, ls="-", alpha=0.8,
                label=rf"$s^{{-{tau:g}}}$", zorder=3)
    for label, size in (giant or {}).items():
        if size is not None and np.isfinite(size) and size > 1:
            ax.axvline(size, color="#D55E00", lw=1.0, ls="-", zorder=0)
    ax.set_xlabel(LABELS["s"])
    ax.set_ylabel(LABELS["n_s"])
    ax.legend(frameon=False, fontsize="small")
    return ax


def total_cluster_number(table, ax=None, *, x: str = "mean_degree", by: str | None = None, label: str | None = None,
                         color_index: int = 0):
    r"""Extended Data Fig. 6i, j: normalised total cluster number :math:`\sum_s n_s = N_c/N` against :math:`\langle k\rangle`.

    The curve takes the colour of the model its ``label`` names (ring black, ER red; see
    :data:`~tanglenet.plotting.style.MODEL_COLORS`), else the series colour ``color_index``."""
    t = table.copy()
    if "total_cluster_number" not in t.columns:
        t["total_cluster_number"] = t["num_clusters"] / t["n"]
        e = _err(t, "num_clusters")
        if e is not None:
            t["total_cluster_number_err"] = e / t["n"]
    ax = curves(t, "total_cluster_number", ax, x=x, by=by,
                colors=None if by else [model_color(label or "", default=color(color_index))])
    if label:
        ax.lines[-1].set_label(label)
        ax.legend(frameon=False, fontsize="small")
    ax.set_yscale("log")
    return ax


def mean_degree_vs_density(table, ax=None, *, fits: dict | None = None):
    r"""Fig. 4a: :math:`\langle k\rangle` against :math:`\eta` per N, the line :math:`\langle k\rangle = \eta`, and fits.

    ``fits`` maps N to ``(p1, p2, p3)`` of :math:`\eta = p_1\langle k\rangle + p_2\langle k\rangle^{p_3}`,
    drawn as lines (inverted numerically along the data's :math:`\langle k\rangle` range).
    """
    ax = new_axes(ax)
    for i, (n, g) in enumerate(table.groupby("n", sort=True)):
        g = g.sort_values("eta")
        ax.errorbar(g["eta"], g["mean_degree"], yerr=_err(g, "mean_degree"), ls="none",
                    marker=MARKERS[i % len(MARKERS)], ms=3.5, color=color(i), mfc="white", label=f"N = {n}")
        if fits and n in fits and fits[n] is not None and np.all(np.isfinite(fits[n])):
            p1, p2, p3 = fits[n]
            k = np.linspace(max(g["mean_degree"].min(), 1e-3), g["mean_degree"].max(), 100)
            ax.plot(p1 * k + p2 * k ** p3, k, color=color(i), lw=1)
    lim = [table["eta"].min(), table["eta"].max()]
    ax.plot(lim, lim, color="0.5", ls=":", lw=1, label=r"$\langle k\rangle = \eta$")
    ax.set_xlabel(LABELS["eta"])
    ax.set_ylabel(LABELS["mean_degree"])
    ax.legend(frameon=False, fontsize="small")
    return ax


def ratio_crossing(table, ax=None, *, eta_c: float | None = None, eta_c_err: float | None = None,
                   zoom: tuple[float, float] | None = None, inset: bool = True):
    r"""Fig. 4b: :math:`S_2/S_1` against :math:`\eta` per N; they cross at :math:`\eta_c` (zoom in an inset).

    ``table`` needs ``ratio`` (and ``ratio_err``) columns, the ensemble mean of :math:`S_2/S_1`
    (or the ratio of means, as the caller decides and documents).
    """
    ax = curves(table, "ratio", None if ax is None else ax, x="eta", by="n")
    ax.set_ylabel(LABELS["ratio"])
    if eta_c is not None and np.isfinite(eta_c):
        ax.axvline(eta_c, color="0.3", ls=":", lw=1)
        if eta_c_err is not None and np.isfinite(eta_c_err):
            ax.axvspan(eta_c - eta_c_err, eta_c + eta_c_err, color="0.5", alpha=0.15, lw=0)
    if inset:
        lo, hi = zoom if zoom is not None else ((eta_c - 0.08, eta_c + 0.08) if eta_c is not None and np.isfinite(eta_c)
                                                else (table["eta"].quantile(0.4), table["eta"].quantile(0.6)))
        sub = table[(table["eta"] >= lo) & (table["eta"] <= hi)]
        if len(sub):
            ins = ax.inset_axes([0.58, 0.52, 0.4, 0.45])
            for i, (n, g) in enumerate(table.groupby("n", sort=True)):
                g = g[(g["eta"] >= lo) & (g["eta"] <= hi)]
                if len(g):
                    band(ins, g["eta"], g["ratio"], _err(g, "ratio"), color=color(i),
                         marker=MARKERS[i % len(MARKERS)], markersize=2.5)
            if eta_c is not None and np.isfinite(eta_c):
                ins.axvline(eta_c, color="0.3", ls=":", lw=1)
            ins.set_xlim(lo, hi)
            ins.tick_params(labelsize="x-small")
            ax.legend(frameon=False, fontsize="small", loc="lower left")
    return ax


def collapse(table, ax=None, *, eta_c: float, observable: str = "S1", beta: float = PAPER_EXPONENTS["beta"],
             gamma: float = PAPER_EXPONENTS["gamma"], nu_bar: float = PAPER_EXPONENTS["nu_bar"], filled: bool | None = None):
    r"""Fig. 4c, d: finite-size-scaling collapse (paper Eqs. 3, 4).

    x = :math:`(\eta - \eta_c) N^{1/\bar\nu}`; y = :math:`S_i N^{\beta/\bar\nu}` (``observable`` S1 or S2) or
    :math:`\chi N^{-\gamma/\bar\nu}` (chi).  The paper draws :math:`S_1` empty and :math:`S_2` filled.
    """
    ax = new_axes(ax)
    if observable == "chi":
        power, ylab = -gamma / nu_bar, r"$\chi\,N^{-\gamma/\bar\nu}$"
    else:
        power, ylab = beta / nu_bar, rf"$S_{observable[-1]}\,N^{{\beta/\bar\nu}}$"
    if filled is None:
        filled = observable != "S1"
    for i, (n, g) in enumerate(table.groupby("n", sort=True)):
        xs = (g["eta"] - eta_c) * float(n) ** (1.0 / nu_bar)
        scale = float(n) ** power
        e = _err(g, observable)
        band(ax, xs, g[observable] * scale, None if e is None else e * scale, color=color(i),
             marker=MARKERS[i % len(MARKERS)], filled=filled, line=False,
             label=f"N = {n}" if observable != "S2" else None)
    ax.set_xlabel(r"$(\eta - \eta_c)\,N^{1/\bar\nu}$")
    ax.set_ylabel(ylab)
    if ax.get_legend_handles_labels()[0]:
        ax.legend(frameon=False, fontsize="small")
    return ax


def finite_size_curves(table, y: str, ax=None, *, eta_c: float | None = None):
    r"""Extended Data Fig. 7a-c: :math:`S_1`, :math:`S_2` or :math:`\chi` against :math:`\eta` per N, red line at :math:`\eta_c`."""
    ax = curves(table, y, ax, x="eta", by="n")
    if eta_c is not None and np.isfinite(eta_c):
        ax.axvline(eta_c, color="#D55E00", lw=1.2, ls="--", label=rf"$\eta_c$ = {eta_c:.3f}")
        ax.legend(frameon=False, fontsize="small")
    return ax


def susceptibility_distance(table, ax=None, *, eta_c_eff: float = PAPER_ETA_C_EFF,
                            gamma: float = PAPER_EXPONENTS["gamma"], fit_range: tuple[float, float] = (0.1, 0.8)):
    r"""Extended Data Fig. 7d: :math:`\chi` against :math:`|\eta - \eta_c^{\rm eff}|` (log-log), both branches.

    One colour per N; filled markers and solid lines :math:`\eta > \eta_c^{\rm eff}`, empty markers and
    dashed lines :math:`\eta < \eta_c^{\rm eff}`, with standard-error bands: the two branches of each N
    run parallel where :math:`\chi \sim |\eta - \eta_c^{\rm eff}|^{-\gamma}`.  The blue guide has slope
    :math:`-\gamma`, its height the least-squares fit (in log) to the lower branch of the largest N in
    ``fit_range`` of :math:`|\eta - \eta_c^{\rm eff}|`, drawn over that range.
    """
    ax = new_axes(ax)
    guide = None
    groups = list(table.groupby("n", sort=True))
    for i, (n, g) in enumerate(groups):
        g = g.sort_values("eta")
        d = (g["eta"] - eta_c_eff).to_numpy()
        chi = g["chi"].to_numpy()
        e = _err(g, "chi")
        for side, filled, ls in ((d > 0, True, "-"), (d < 0, False, "--")):
            ok = side & (chi > 0) & (np.abs(d) > 1e-9)
            if not ok.any():
                continue
            x, y = np.abs(d[ok]), chi[ok]
            o = np.argsort(x)
            if e is not None:
                ee = e[ok][o]
                ax.fill_between(x[o], np.maximum(y[o] - ee, y[o] * 0.05), y[o] + ee, color=color(i), alpha=0.2, lw=0)
            ax.plot(x[o], y[o], ls=ls, lw=0.8, marker=MARKERS[i % len(MARKERS)], ms=3.5, color=color(i),
                    mfc=color(i) if filled else "white", label=f"N = {n}" if filled else None)
        if i == len(groups) - 1:
            sel = (d < 0) & (chi > 0) & (np.abs(d) >= fit_range[0]) & (np.abs(d) <= fit_range[1])
            if sel.sum() >= 2:
                guide = float(np.mean(np.log(chi[sel]) + gamma * np.log(np.abs(d[sel]))))
    if guide is not None:
        xs = np.logspace(np.log10(fit_range[0]), np.log10(fit_range[1]), 10)
        ax.plot(xs, np.exp(guide) * xs ** (-gamma), color=MODEL_COLORS["dem"], lw=2.0, alpha=0.7,
                label=rf"slope $-\gamma = -{gamma:g}$", zorder=4)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel(rf"$|\eta - \eta_c^{{\rm eff}}|$, $\eta_c^{{\rm eff}}$ = {eta_c_eff:g}")
    ax.set_ylabel(LABELS["chi"])
    from matplotlib.lines import Line2D

    handles, labels = ax.get_legend_handles_labels()
    handles += [Line2D([], [], color="0.3", ls="-", marker="o", ms=3.5), Line2D([], [], color="0.3", ls="--", marker="o",
                                                                                mfc="white", ms=3.5)]
    labels += [r"$\eta > \eta_c^{\rm eff}$", r"$\eta < \eta_c^{\rm eff}$"]
    ax.legend(handles, labels, frameon=False, fontsize="x-small")
    return ax
