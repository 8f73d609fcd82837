"""DEM figures: in-container S1(t), chi(t), <k>(t) of shaken runs (Figs. 1f,g,i and 2d style), and
lifted vs in-container values.  Each ``f(runs, ax=None) -> Axes``; ``runs`` maps a label to an
observables table (a run's ``observables.csv``) or a list of them (replicas: mean and standard-error
band).  Tables, not run folders: :func:`tanglenet.dem.results.observables_tables` reads folders.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from ..experiment.volume import alpha_shape
from .style import LABELS, band, color, new_axes, new_figure, panel_letter, save_figure

__all__ = ["observable_vs_time", "s1_vs_time", "chi_vs_time", "mean_degree_vs_time", "dem_panel",
           "lifted_vs_in_container", "lifted_vs_time_panel", "packing_panel", "alpha_shape_3d"]


def _table(run) -> pd.DataFrame:
    if isinstance(run, pd.DataFrame):
        return run
    raise TypeError(f"DEM figures take observables tables (DataFrames), got {type(run).__name__} {run!r}; read run "
                    "folders with tanglenet.dem.results.observables_tables")


def _stats(runs, column: str):
    tables = [_table(r) for r in (runs if isinstance(runs, (list, tuple)) else [runs])]
    df = pd.concat([t[["t", column]] for t in tables], ignore_index=True)
    g = df.groupby("t")[column]
    sem = g.std(ddof=1) / np.sqrt(g.count())
    return g.mean().index.to_numpy(), g.mean().to_numpy(), sem.to_numpy()


def observable_vs_time(runs: dict, column: str, ax=None):
    """``column`` of the in-container network against shaking time t (s), one series per label."""
    ax = new_axes(ax)
    for i, (label, rr) in enumerate(runs.items()):
        t, y, e = _stats(rr, column)
        band(ax, t, y, e, color=color(i), label=str(label))
    ax.set_xlabel(r"$t$ (s)")
    ax.set_ylabel(LABELS.get(column, column))
    ax.legend(frameon=False, fontsize="small")
    return ax


def s1_vs_time(runs: dict, ax=None):
    return observable_vs_time(runs, "S1", ax)


def chi_vs_time(runs: dict, ax=None):
    return observable_vs_time(runs, "chi", ax)


def mean_degree_vs_time(runs: dict, ax=None):
    return observable_vs_time(runs, "mean_degree", ax)


def dem_panel(runs: dict, path=None):
    """S1, chi and <k> against t side by side; saved (png + pdf) if ``path`` is given. Returns the Figure."""
    fig, axes = new_figure(11.0, 3.2, ncols=3)
    # the paper's panels of the same quantities (lifted there, in-container here): Figs. 1f,g, 1i, 2d
    for ax, col, letter in zip(axes, ("S1", "chi", "mean_degree"), ("1f,g", "1i", "2d")):
        observable_vs_time(runs, col, ax)
        ax.set_title(f"in-container {LABELS.get(col, col)}", fontsize="medium")
        panel_letter(ax, letter)
    if path is not None:
        save_figure(fig, path)
    return fig


def lifted_vs_in_container(summaries: dict, column: str = "S1", ax=None):
    """Lifted against in-container ``column`` (S1, chi, mean_degree) from lift ``summary.json``
    dicts, one marker per lift, the diagonal for reference."""
    ax = new_axes(ax)
    lo, hi = np.inf, -np.inf
    for i, (label, items) in enumerate(summaries.items()):
        items = items if isinstance(items, (list, tuple)) else [items]
        x = [s["in_container"][column] for s in items]
        y = [s[column] for s in items]
        ax.plot(x, y, ls="none", marker="o", color=color(i), label=str(label))
        lo, hi = min(lo, *x, *y), max(hi, *x, *y)
    if np.isfinite(lo):
        ax.plot([lo, hi], [lo, hi], color="0.6", lw=0.8, ls="--")
    ax.set_xlabel(f"in-container {LABELS.get(column, column)}")
    ax.set_ylabel(f"lifted {LABELS.get(column, column)}")
    ax.legend(frameon=False, fontsize="small")
    return ax


def lifted_vs_time_panel(runs: dict, lifts: dict, path=None):
    """S1 and <k> against t: the in-container curves of ``runs`` (as :func:`dem_panel`) and, as open
    squares of the same colour, the lifted values of ``lifts`` (label -> lift ``summary.json`` dicts,
    each with its snapshot time ``t``).  Saved (png + pdf) if ``path`` is given. Returns the Figure."""
    fig, axes = new_figure(7.6, 3.2, ncols=2)
    for ax, col, letter in zip(axes, ("S1", "mean_degree"), "ab"):
        observable_vs_time(runs, col, ax)
        panel_letter(ax, letter)
        for i, label in enumerate(runs):
            items = lifts.get(label) or []
            items = items if isinstance(items, (list, tuple)) else [items]
            if items:
                ax.plot([s["t"] for s in items], [s[col] for s in items], ls="none", marker="s", mfc="none",
                        color=color(i), label=f"{label}, lifted")
        ax.set_title(f"{LABELS.get(col, col)}: in-container (filled) and lifted (open)", fontsize="medium")
        ax.legend(frameon=False, fontsize="small")
    if path is not None:
        save_figure(fig, path)
    return fig


def packing_panel(runs: dict, path=None):
    r"""Extended Data Fig. 8b-e: the alpha-shape reduced density :math:`\eta = n\pi D^3/3` and packing
    fraction :math:`\phi = n v_p` against t, and :math:`\eta` against the in-container <k> (mean and
    standard error over replicas at each t, one colour per label) with the line :math:`\eta = \langle k
    \rangle` that the CP model approaches for large N (Fig. 4a).  Saved (png + pdf) if ``path`` is
    given. Returns the Figure."""
    fig, axes = new_figure(11.0, 3.2, ncols=3)
    for ax, col, label, letter in zip(axes[:2], ("eta_alpha", "packing_fraction"),
                                      (r"$\eta = n\pi D^3/3$", r"$\phi = n v_p$"), ("ED8b,c", "ED8d")):
        observable_vs_time(runs, col, ax)
        panel_letter(ax, letter)
        ax.set_ylabel(label)
        ax.set_title(f"alpha-shape (radius D) {label}", fontsize="medium")
        if ax.get_legend() is not None:
            ax.get_legend().remove()  # one legend, in panel e
    ax = axes[2]
    lo, hi = np.inf, -np.inf
    for i, (label, rr) in enumerate(runs.items()):
        t, k, ke = _stats(rr, "mean_degree")
        t2, eta, ee = _stats(rr, "eta_alpha")
        if len(t) != len(t2) or not np.allclose(t, t2):
            continue
        ax.errorbar(k, eta, xerr=np.nan_to_num(ke), yerr=np.nan_to_num(ee), ls="-", marker="o", ms=3,
                    color=color(i), label=str(label))
        ok = np.isfinite(k) & np.isfinite(eta)
        if ok.any():
            lo, hi = min(lo, float(np.min(k[ok]))), max(hi, float(np.max(eta[ok])))
    if np.isfinite(lo):
        ax.plot([lo, hi], [lo, hi], color="0.5", lw=0.8, ls="--", label=r"$\eta = \langle k \rangle$ (CP, large N)")
    ax.set_xlabel(r"in-container $\langle k \rangle$")
    ax.set_ylabel(r"$\eta$ (alpha shape)")
    ax.set_title(r"$\eta$ against $\langle k \rangle$", fontsize="medium")
    ax.legend(frameon=False, fontsize="small")
    panel_letter(ax, "ED8e")
    if path is not None:
        save_figure(fig, path)
    return fig


def alpha_shape_3d(centres, *, diameter: float, ax=None, title: str | None = None, path=None):
    """Extended Data Fig. 8a: the alpha shape (alpha radius ``diameter``) of a packing's ring centres,
    its boundary triangles as a translucent yellow surface, the centres on the boundary cyan and the
    others grey (:func:`tanglenet.experiment.volume.alpha_shape`).  The title gives N, the number on
    the surface and the volume.  Saved (png + pdf) if ``path`` is given.  Returns the Axes (3D)."""
    import matplotlib.pyplot as plt
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    p = np.asarray(centres, dtype=np.float64)
    shape = alpha_shape(p, float(diameter))
    if ax is None:
        fig = plt.figure(figsize=(4.6, 4.6), layout="constrained")
        ax = fig.add_subplot(projection="3d")
    if len(shape.boundary_faces):
        poly = Poly3DCollection(p[shape.boundary_faces], facecolor="#f2d64b", edgecolor="none", alpha=0.25)
        ax.add_collection3d(poly)
    inner = ~shape.surface
    ax.scatter(*p[inner].T, s=1.5, color="0.55", depthshade=False, label="inside")
    ax.scatter(*p[shape.surface].T, s=2.5, color="#1fb5c9", depthshade=False, label="on the alpha shape")
    lo, hi = p.min(axis=0), p.max(axis=0)
    mid, half = (lo + hi) / 2, float(np.max(hi - lo)) / 2
    ax.set_xlim(mid[0] - half, mid[0] + half)
    ax.set_ylim(mid[1] - half, mid[1] + half)
    ax.set_zlim(lo[2], lo[2] + 2 * half)
    ax.set_box_aspect((1, 1, 1))
    ax.set_xlabel("x (d)")
    ax.set_ylabel("y (d)")
    ax.set_zlabel("z (d)")
    head = f"{title}: " if title else ""
    ax.set_title(f"{head}N = {len(p)},\n{shape.num_surface} on the surface, V = {shape.volume:.3g} d$^3$",
                 fontsize="small", loc="right")
    ax.legend(frameon=False, fontsize="x-small", loc="lower left")
    ax.text2D(0.0, 1.0, "ED8a", transform=ax.transAxes, fontweight="bold", va="top")
    if path is not None:
        save_figure(ax.figure, path)
    return ax
