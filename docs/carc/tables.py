"""Markdown tables of docs/carc.md from the CSVs next to this script (prints them)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

HERE = Path(__file__).parent


def vex():
    t = pd.read_csv(HERE / "excluded_volume.csv")
    out = ["| theta (deg) | v_ex (a), MC | closed form (a) | dev (sigma) | v_ex (b), MC | closed form (b) | dev (sigma) |",
           "|---|---|---|---|---|---|---|"]
    for theta, g in t.groupby("theta"):
        a = g[g.criterion == "a"].iloc[0]
        b = g[g.criterion == "b"].iloc[0]
        out.append(f"| {theta:g} | {a.v_ex_mc:.4f} ± {a.error:.4f} | {a.closed_form:.4f} | {a.deviation_sigma:+.1f} "
                   f"| {b.v_ex_mc:.4f} ± {b.error:.4f} | {b.closed_form:.4f} | {b.deviation_sigma:+.1f} |")
    chi2 = float((t.deviation_sigma ** 2).sum())
    out.append(f"\nchi^2 = {chi2:.1f} for {len(t)} values; {int(t.samples.iloc[0]):.0e} pairs each.")
    return "\n".join(out)


def thresholds(crit):
    p = HERE / f"thresholds_{crit}.csv"
    if not p.exists():
        return f"(no table for criterion {crit})"
    t = pd.read_csv(p)
    out = ["| theta (deg) | (1 - alpha/pi)^2 | eta_c, mean wrapping | eta_c, crossings | n_c pi D^3/3 (Hopf degree) |",
           "|---|---|---|---|---|"]
    for _, r in t.iterrows():
        out.append(f"| {r.theta:g} | {r.survival:.4f} | {r.eta_c_mean:.3f} ± {r.eta_c_mean_err:.3f} | "
                   f"{r.eta_c_cross:.2f} ± {r.eta_c_cross_err:.2f} | {r.eta_c_mean / r.survival:.2f} ± "
                   f"{r.eta_c_mean_err / r.survival:.2f} |")
    return "\n".join(out)


def dem():
    d = pd.read_csv(HERE / "dem_incontainer.csv")
    out = ["| theta | t (s) | runs | Hopf links | arc/Hopf (a) | random openings (a) | arc/Hopf (b) | random (b) "
           "| S1 Hopf | S1 (a) | S1 (b) |", "|---|---|---|---|---|---|---|---|---|---|---|"]
    for (th, tt), g in d.groupby(["theta", "t"]):
        sem = lambda x: x.std(ddof=1) / np.sqrt(len(x))  # noqa: E731
        out.append(f"| {th:g} | {tt:g} | {len(g)} | {g.hopf_links.sum()} | {g.fraction_a.mean():.3f} ± "
                   f"{sem(g.fraction_a):.3f} | {g.random_openings_a.iloc[0]:.3f} | {g.fraction_b.mean():.3f} ± "
                   f"{sem(g.fraction_b):.3f} | {g.random_openings_b.iloc[0]:.3f} | {g.S1_hopf.mean():.3f} | "
                   f"{g.S1_a.mean():.3f} | {g.S1_b.mean():.3f} |")
    return "\n".join(out)


def k_half(crit):
    p = HERE / f"k_half_{crit}.csv"
    if not p.exists():
        return f"(no k_1/2 table for criterion {crit})"
    t = pd.read_csv(p)
    out = ["| theta (deg) | k_1/2, all Hopf links | k_1/2, Hopf links inside arc clusters | arc degree at S1 = 1/2 |",
           "|---|---|---|---|"]
    for _, r in t.iterrows():
        out.append(f"| {r.theta:g} | {r.k_half_hopf:.2f} | {r.k_half_within:.2f} | {r.k_half_arc:.2f} |")
    ok = t.dropna()
    ok = ok[ok.theta > 0]
    if len(ok) >= 3:
        for col in ("k_half_hopf", "k_half_within"):
            s, c = np.polyfit(ok.theta, ok[col], 1)
            out.append(f"\nlinear fit of {col} over theta > 0: slope {s * 100:.3f} per 100 deg, intercept {c:.2f}")
    return "\n".join(out)


if __name__ == "__main__":
    for title, text in (("v_ex", vex()), ("eta_c (a)", thresholds("a")), ("eta_c (b)", thresholds("b")),
                        ("DEM", dem()), ("k_1/2 (a)", k_half("a"))):
        print(f"### {title}\n\n{text}\n")
