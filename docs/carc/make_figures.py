"""Figures of docs/carc.md: the arc-aware criteria (a) and (b), and eta_c(theta) if its table exists.

    PYTHONPATH=src python docs/carc/make_figures.py [thresholds_a.csv]
"""

from __future__ import annotations

import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from tanglenet.dem.particles import build_c_particle  # noqa: E402
from tanglenet.geometry import OpenCParticle, are_arcs_linked, gap_cosines, gap_half_angle  # noqa: E402

HERE = Path(__file__).parent
R = 0.5


def _disk(ax, part, color):
    t = np.linspace(0, 2 * np.pi, 60)
    rr = np.linspace(0, part.radius, 2)
    T, RR = np.meshgrid(t, rr)
    v = np.cross(part.normal, part.opening)
    pts = part.centre[:, None, None] + RR * (np.cos(T) * part.opening[:, None, None] + np.sin(T) * v[:, None, None])
    ax.plot_surface(pts[0], pts[1], pts[2], color=color, alpha=0.12, linewidth=0)


def _arc(ax, part, color, label):
    full = part.centreline(200, material_only=False)
    ax.plot(*full.T, color=color, lw=0.8, ls=":")
    arc = part.centreline(200)
    ax.plot(*arc.T, color=color, lw=3.0, label=label)


def figure_a(path: Path):
    fig = plt.figure(figsize=(10, 4.6))
    cases = [("linked: both arcs pierce the other's disk on material", [-1, 0, 0]),
             ("Hopf-linked circles, threaded through i's gap: not arc-linked", [1, 0, 0])]
    for k, (title, u_i) in enumerate(cases):
        ax = fig.add_subplot(1, 2, k + 1, projection="3d")
        pi = OpenCParticle([0, 0, 0], [0, 0, 1], u_i, diameter=1.0, theta=72.0)
        pj = OpenCParticle([R, 0, 0], [0, 1, 0], [1, 0, 0], diameter=1.0, theta=72.0)
        ca = gap_cosines(gap_half_angle(72.0, "a"))
        linked = bool(are_arcs_linked(pi.centre, pi.normal, pi.opening, pj.centre, pj.normal, pj.opening,
                                      gap_cos_i=ca, radius=R)[0])
        _disk(ax, pi, "tab:blue")
        _disk(ax, pj, "tab:orange")
        _arc(ax, pi, "tab:blue", "arc i (dotted: its full circle)")
        _arc(ax, pj, "tab:orange", "arc j")
        ax.scatter(*[R, 0, 0], color="k", s=25)
        ax.text(R + 0.04, 0, 0.05, "p: circle i in disk j", fontsize=8)
        ax.scatter(*[0, 0, 0], color="k", s=25)
        ax.text(-0.35, 0, -0.12, "q: circle j in disk i", fontsize=8)
        ax.quiver(0, 0, 0, *(0.3 * pi.opening), color="tab:blue", arrow_length_ratio=0.25)
        ax.set_title(f"{title}\n(theta = 72 deg, criterion a: {'linked' if linked else 'not linked'})", fontsize=9)
        ax.set_box_aspect((1.5, 1, 1))
        ax.set_xlim(-0.55, 1.05)
        ax.set_ylim(-0.55, 0.55)
        ax.set_zlim(-0.55, 0.55)
        ax.view_init(22, -60)
        ax.set_axis_off()
        if k == 0:
            ax.legend(loc="lower left", fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=130)
    plt.close(fig)


def figure_b(path: Path):
    theta = 46.0
    tpl = build_c_particle(theta)
    big_r = tpl.ring_radius
    d = tpl.sphere_diameter
    fig, ax = plt.subplots(figsize=(6.4, 6.0))
    phi = np.linspace(np.radians(theta / 2), 2 * np.pi - np.radians(theta / 2), 400)
    ax.plot(big_r * np.cos(phi), big_r * np.sin(phi), color="0.4", lw=1, label="centreline (material)")
    for x, y, _ in tpl.positions:
        ax.add_patch(plt.Circle((x, y), d / 2, fc="0.85", ec="0.3", lw=0.8))
    a_a = np.degrees(gap_half_angle(theta, "a"))
    a_b = np.degrees(gap_half_angle(theta, "b", thickness_ratio=d / tpl.ring_diameter))
    for a, style, lab in ((a_a, "--", f"(a): open half-angle theta/2 = {a_a:.1f} deg"),
                          (a_b, "-", f"(b): theta/2 - asin(d/D) = {a_b:.1f} deg")):
        for s in (1, -1):
            ax.plot([0, 1.25 * big_r * np.cos(np.radians(s * a))], [0, 1.25 * big_r * np.sin(np.radians(s * a))],
                    style, color="tab:red" if style == "-" else "tab:blue", lw=1,
                    label=lab if s == 1 else None)
    # a wire of thickness d, centred on the centreline at the edge of (b)'s open gap: it touches the end sphere
    w = np.radians(a_b)
    ax.add_patch(plt.Circle((big_r * np.cos(w), big_r * np.sin(w)), d / 2, fc="none", ec="tab:red", lw=1.5,
                            ls="-", label="another particle's wire (thickness d)"))
    ax.annotate("", xy=(0.6 * big_r, 0), xytext=(0, 0), arrowprops=dict(arrowstyle="->"))
    ax.text(0.2 * big_r, 0.04 * big_r, "u (opening)", fontsize=8)
    ax.set_xlim(-1.2 * big_r, 1.35 * big_r)
    ax.set_ylim(-1.2 * big_r, 1.2 * big_r)
    ax.set_aspect("equal")
    ax.set_title(f"criterion (b), theta = {theta:g} deg, D = 8.8 d: the gap narrowed by the wire", fontsize=9)
    ax.legend(loc="lower left", fontsize=7)
    ax.set_xlabel("x / d")
    ax.set_ylabel("y / d")
    fig.tight_layout()
    fig.savefig(path, dpi=130)
    plt.close(fig)


def figure_thresholds(table: Path, path: Path):
    t = pd.read_csv(table)
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(9, 3.8))
    for col, err, lab, mk in (("eta_c_cross", "eta_c_cross_err", "wrapping crossings, extrapolated", "o"),
                              ("eta_c_mean", "eta_c_mean_err", "mean wrapping density, extrapolated", "s")):
        a1.errorbar(t["theta"], t[col], t[err], fmt=mk, ms=4, capsize=2, label=lab)
        a2.errorbar(t["theta"], t[col] / t["survival"], t[err] / t["survival"], fmt=mk, ms=4, capsize=2, label=lab)
    a1.set_xlabel("opening angle theta (deg)")
    a1.set_ylabel(r"$\eta_c = n_c v_{ex}(\theta)$ (mean arc degree)")
    a2.set_xlabel("opening angle theta (deg)")
    a2.set_ylabel(r"$n_c \pi D^3/3$ (mean Hopf degree at $\eta_c$)")
    a1.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=130)
    plt.close(fig)


if __name__ == "__main__":
    figure_a(HERE / "criterion_a.png")
    figure_b(HERE / "criterion_b.png")
    if len(sys.argv) > 1:
        figure_thresholds(Path(sys.argv[1]), HERE / "eta_c_theta.png")
