r"""The C-arc continuum-percolation model against the ring model and the lifted DEM (docs/carc.md).

:func:`carc_threshold_panels`: (a) the threshold :math:`\eta_c(\theta) = n_c v_{\rm ex}(\theta)`
of the C-arc model (mean arc degree at the threshold), criteria a and b with error bars, beside
the ring (Hopf) model's value; (b) :math:`k_{1/2}(\theta)` of the C-arc model in Hopf links (all,
and inside arc clusters, the analogue of a lifted network) with its linear fit, the ring model's
:math:`k_{1/2}` (the black line of the paper's Fig. 3a inset) and what the lifted DEM networks say:
lifts that bracket S1 = 1/2 give :math:`k_{1/2}` (a filled marker, the bracket as its bar); lifts all on one side a bound (an open marker with an arrow).
"""

from __future__ import annotations

import numpy as np

from .style import MODEL_COLORS, new_figure, panel_letter

__all__ = ["carc_threshold_panels", "linear_trend"]

CRITERION_STYLE = {"a": ("#E69F00", "o", "criterion a (arcs pierce on material)"),
                   "b": ("#56B4E9", "s", "criterion b (a, gap narrowed by the wire)")}


def linear_trend(theta, k):
    """Least-squares line k = c + s theta over theta > 0: (slope per degree, intercept)."""
    theta = np.asarray(theta, dtype=np.float64)
    k = np.asarray(k, dtype=np.float64)
    ok = (theta > 0) & np.isfinite(k)
    s, c = np.polyfit(theta[ok], k[ok], 1)
    return float(s), float(c)


def carc_threshold_panels(thresholds: dict, k_half, *, ring_eta_c, dem_bounds=None, dem_note: str = "",
                          axes=None):
    """Draw the two panels; returns the Figure.

    Parameters
    ----------
    thresholds : {criterion: DataFrame}
        Columns theta, eta_c_mean, eta_c_mean_err (``tanglenet.carc.shipped_tables()["thresholds_a"]``).
    k_half : DataFrame
        Columns theta, k_half_hopf, k_half_within (``shipped_tables()["k_half_a"]``); its theta = 0
        row is the ring model.
    ring_eta_c : (value, error, label)
        The ring (Hopf) model's eta_c.
    dem_bounds : DataFrame, optional
        :func:`tanglenet.dem.results.lifted_k_half` rows (theta, k_half, k_lower, k_upper, kind);
        None: no DEM points, and ``dem_note`` says why.
    dem_note : str
        A line under panel b (the DEM points' meaning, or why there are none).
    """
    if axes is None:
        fig, axes = new_figure(10.4, 4.4, ncols=2)
    fig = axes[0].figure
    ax = axes[0]
    v, e, label = ring_eta_c
    ax.axhspan(v - e, v + e, color=MODEL_COLORS["ring"], alpha=0.15, lw=0)
    ax.axhline(v, color=MODEL_COLORS["ring"], lw=1.2, label=label)
    for i, (crit, t) in enumerate(sorted(thresholds.items())):
        c, m, lab = CRITERION_STYLE.get(crit, ("0.4", "D", f"criterion {crit}"))
        x = t["theta"].to_numpy(float) + (i - 0.5) * 1.6   # side by side, not on top of each other
        ax.errorbar(x, t["eta_c_mean"], t["eta_c_mean_err"], fmt=m, color=c, ms=4.5, capsize=2, lw=1, label=lab)
    ax.set_xlabel(r"opening angle $\theta$ (deg)")
    ax.set_ylabel(r"$\eta_c = n_c v_{\rm ex}(\theta)$ (mean arc degree)")
    ax.set_title("C-arc CP model, periodic wrapping (N $\\leq$ 4000)", fontsize="small")
    ax.legend(frameon=False, fontsize="x-small", loc="upper right")
    panel_letter(ax, "a")

    ax = axes[1]
    kh = k_half.sort_values("theta")
    ring = kh[kh["theta"] == 0]
    if len(ring):
        ax.axhline(float(ring["k_half_hopf"].iloc[0]), color=MODEL_COLORS["ring"], lw=1.2,
                   label=rf"ring CP model, $k_{{1/2}}$ = {float(ring['k_half_hopf'].iloc[0]):.2f}")
    c = CRITERION_STYLE["a"][0]
    ax.plot(kh["theta"], kh["k_half_within"], "o-", color=c, ms=4.5, lw=1,
            label="C-arc (a): Hopf links inside arc clusters")
    ax.plot(kh["theta"], kh["k_half_hopf"], "o--", color=c, mfc="none", ms=4.5, lw=1,
            label="C-arc (a): all Hopf links")
    s, i0 = linear_trend(kh["theta"], kh["k_half_within"])
    tt = np.linspace(0.0, float(kh["theta"].max()), 50)
    ax.plot(tt, i0 + s * tt, ":", color=c, lw=1.2,
            label=rf"linear fit ($\theta > 0$): {100 * s:.2f} per 100$^\circ$")
    if dem_bounds is not None and len(dem_bounds):
        dem = MODEL_COLORS["dem"]
        span = float(np.nanmax(kh["k_half_hopf"]) - np.nanmin(kh["k_half_within"]))
        first_b = first_v = True
        for r in dem_bounds.itertuples():
            if r.kind in ("interpolated", "crossed", "equal"):
                lo = r.k_half - r.k_lower if np.isfinite(r.k_lower) else 0.0
                hi = r.k_upper - r.k_half if np.isfinite(r.k_upper) else 0.0
                ax.errorbar([r.theta], [r.k_half], yerr=[[lo], [hi]], fmt="D", color=dem, ms=5.5, capsize=2, zorder=4,
                            label="lifted DEM: $k_{1/2}$ between the bracketing lifts" if first_v else None)
                first_v = False
                continue
            up = r.kind == "lower"
            ax.plot([r.theta], [r.k_half], "D", color=dem, mfc="white", ms=5.5, zorder=4,
                    label="lifted DEM: bound on $k_{1/2}$ (all lifts on one side)" if first_b else None)
            first_b = False
            ax.annotate("", xy=(r.theta, r.k_half + (0.09 if up else -0.09) * span), xytext=(r.theta, r.k_half),
                        arrowprops=dict(arrowstyle="-|>", color=dem, lw=1.0, shrinkA=3, shrinkB=0))
    ax.set_xlabel(r"opening angle $\theta$ (deg)")
    ax.set_ylabel(r"$k_{1/2}$ (Hopf degree at $S_1 = 1/2$)")
    ax.set_title("k$_{1/2}$: C-arc model (walled, N = 4000) and lifted DEM (Fig. 3a inset)", fontsize="small")
    ax.legend(frameon=False, fontsize="x-small", loc="upper left")
    panel_letter(ax, "b")
    if dem_note:
        import textwrap

        ax.text(0.0, -0.16, textwrap.fill(dem_note, 105), transform=ax.transAxes, fontsize="xx-small", va="top",
                ha="left")
    return fig
