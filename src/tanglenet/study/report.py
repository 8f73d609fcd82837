r"""The report of a ``tanglenet reproduce`` run: one Markdown file and one HTML file.

:func:`report_rows` turns the stage results into the comparison table (quantity, the paper's
value, the literature value, tanglenet's value with its one-standard-deviation uncertainty, and
the differences in units of that uncertainty); :func:`write_report` writes ``report.md``
(figures as relative PNG links) and ``report.html`` (the same, figures embedded as base64 PNG),
plus ``report_table.csv``.  Every number comes from the run's stage JSON files.
"""

from __future__ import annotations

import base64
import math
import time
from pathlib import Path

import numpy as np
import pandas as pd

from .._version import __version__
from ..io import atomic_write_text, git_revision, write_table
from ..reference import (DISK_ETA_C_MEASURED, PAPER_ETA_C_EFF, PAPER_EXPONENTS, PAPER_TAU, RING_ETA_C_MEASURED,
                         report_references)
from ..stats import weighted_least_squares

#: Reference values of the comparison table: (paper, literature, literature source).
PAPER = report_references()

__all__ = ["report_rows", "write_report", "figure_index", "FIGURE_INDEX"]

C_DEGREES = (2.1, 5.7)
_PAPER_EXPONENTS_TEXT = "({beta:.2f}, {gamma:.2f}, {nu_bar:.2f})".format(**PAPER_EXPONENTS)


def _f(x):
    try:
        x = float(x)
    except (TypeError, ValueError):
        return math.nan
    return x


#: A headline row is reproduced when it lies within this many combined standard deviations of its reference.
PULL_LIMIT = 2.0


def _row(quantity, value, err, *, paper=None, literature=None, source="", method="", unit_note="",
         reference=None, reference_err=None, reference_label=None, limitation="", max_abs_diff=None):
    """One row of the table.  ``reference`` (default: the literature value, else the paper's) is what
    the pull (t - r)/sqrt(sigma_t^2 + sigma_r^2) and the status compare with;
    ``limitation`` is why the estimator may miss it at this scale (printed only when it does);
    ``max_abs_diff``: for a value without an error (a collapse quality), the largest |t - r| that
    counts as reproduced."""
    value, err = _f(value), _f(err)
    d_paper = (value - paper) / err if paper is not None and err and np.isfinite(err) and err > 0 else math.nan
    d_lit = (value - literature) / err if literature is not None and err and np.isfinite(err) and err > 0 else math.nan
    if reference is None:
        reference, label = (literature, "literature") if literature is not None else (paper, "paper")
        if reference is None:
            label = ""
    else:
        label = reference_label or ""
    rerr = _f(reference_err) if reference_err is not None else 0.0
    rerr = rerr if np.isfinite(rerr) else 0.0
    pull = math.nan
    if reference is not None and np.isfinite(value) and np.isfinite(err) and err > 0:
        pull = (value - reference) / math.hypot(err, rerr)
    row = {"quantity": quantity, "paper": paper, "literature": literature, "value": value, "error": err,
           "diff_paper_sigma": d_paper, "diff_literature_sigma": d_lit, "source": source, "method": method,
           "reference": reference, "reference_err": rerr, "reference_label": label, "pull": pull,
           "limitation": limitation}
    row["status"] = _status(row, max_abs_diff)
    return row


def _status(row, max_abs_diff=None) -> str:
    """``reproduced``, ``not reproduced at this scale: <reason>``, or why there is no comparison."""
    v, ref = row["value"], row["reference"]
    if not np.isfinite(v):
        return "not available"
    if ref is None:
        return "no reference value"
    if np.isfinite(row["pull"]):
        ok = abs(row["pull"]) <= PULL_LIMIT
    elif max_abs_diff is not None:
        ok = abs(v - ref) <= max_abs_diff
    else:
        return "no uncertainty: not compared"
    if ok:
        return "reproduced"
    return "not reproduced at this scale: " + (row["limitation"] or "cause not known")


def _mean_of_pairs_row(rows: list, threshold: dict, quantity: str, paper, source: str, method: str) -> None:
    """Append the mean-of-pairs crossing row of a ring threshold result, when it has one."""
    mp = threshold.get("mean_of_pairs", {})
    if mp:
        rows.append(_row(quantity, mp.get("eta_c"), mp.get("eta_c_err"), paper=paper, source=source, method=method))


def _interp_with_err(x, xs, ys, es):
    o = np.argsort(np.asarray(xs, dtype=float))
    xs, ys, es = (np.asarray(a, dtype=float)[o] for a in (xs, ys, es))
    return (float(np.interp(x, xs, ys, left=np.nan, right=np.nan)),
            float(np.interp(x, xs, es, left=np.nan, right=np.nan)))


def report_rows(out, results: dict) -> list[dict]:
    """The comparison table as a list of dicts (one per quantity; see :data:`tanglenet.study.reproduce.REPORT_ROWS`)."""
    out = Path(out)
    rows = []
    r = results
    v = r.get("excluded_volume", {}).get("ring", {})
    p, lit, src = PAPER["vex_ring"]
    rows.append(_row("v_ex ring", v.get("excluded_volume"), v.get("error"), paper=p, literature=lit, source=src,
                     method=f"MC, {v.get('samples', 0):,} random pairs in [-D, D]^3 (D = 1)"))
    p = PAPER["eta_c_ring"][0]
    ring_ref = dict(reference=RING_ETA_C_MEASURED.value, reference_err=RING_ETA_C_MEASURED.error,
                    reference_label="tanglenet, periodic N <= 1e7")
    walls_pair = ("the crossing of one pair of N in walled cubes drifts by about +-0.04 from pair to pair "
                  "(corrections to scaling; 2.07-2.15 at 1000 trials per point, docs/ensembles.md)")
    src_ring = PAPER["eta_c_ring"][2]
    for key, quantity, what in (
            ("threshold_fixed_eta", "eta_c ring (S2/S1, fixed eta)",
             "the paper's method on fixed-density curves: the Poisson convolution of the single-pass sweeps (each "
             "sweep gives S1, S2 at every eta)"),
            ("threshold", "eta_c ring (S2/S1, single-pass)", "fixed-m single-pass curves (m = eta V / v_ex objects)")):
        t = r.get("nz_ring", {}).get(key, {})
        sizes = ", ".join(map(str, t.get("sizes", [])))
        mp = t.get("mean_of_pairs", {})
        how = (f"{t.get('crossing_method', 'crossings')} (window eta in {t.get('window')})" if t else "")
        rows.append(_row(quantity, mp.get("eta_c"), mp.get("eta_c_err"), paper=p, source=src_ring, **ring_ref,
                         limitation=walls_pair,
                         method=f"{what}; non-periodic cubes, sweeps of N = {sizes} objects; inverse-variance mean of "
                                f"the crossings of <S2>/<S1> for consecutive N, error scaled by the Birge ratio "
                                f"{_num(mp.get('birge'), 3)} (chi2 = {_num(mp.get('chi2'), 3)}, dof {mp.get('dof')}); "
                                f"{how}; bootstrap over sweeps"))
        rows.append(_row(quantity.replace(")", ", two largest N)"), t.get("eta_c"), t.get("eta_c_err"), paper=p,
                         source=src_ring, **ring_ref, limitation=walls_pair,
                         method=f"the crossing of the two largest N alone; {how}; bootstrap over sweeps"))
    t = r.get("ring_fss", {}).get("threshold", {})
    mp = t.get("mean_of_pairs", {})
    rows.append(_row("eta_c ring (S2/S1, fixed-eta grid)", mp.get("eta_c"), mp.get("eta_c_err"), paper=p,
                     source=src_ring, **ring_ref,
                     limitation=f"{walls_pair}; {t.get('trials_per_point', 'few')} trials per point",
                     method=f"fixed-eta samples on a grid ({t.get('trials_per_point', '?')} trials per point), mean of the "
                            f"pair crossings as above; {t.get('crossing_method', 'crossings')} (window eta in "
                            f"{t.get('window')}); bootstrap over trials"))
    w = r.get("nz_periodic", {}).get("ring", {})
    per_lim = "30 sweeps per size"
    rows.append(_row("eta_c ring (periodic wrapping)", w.get("mean", {}).get("eta_c"),
                     w.get("mean", {}).get("eta_c_err"), paper=p, source=src_ring, **ring_ref, limitation=per_lim,
                     method="the mean wrapping density <eta_wrap>(L) of the periodic single-pass sweeps (any "
                            "direction), extrapolated as eta_c + a L^(-1/nu) (the calibrated estimator: 70 % coverage "
                            "on spheres, docs/reproduce.md)"))
    wc = w.get("pairs_mean", {})
    rows.append(_row("eta_c ring (periodic wrapping, pair crossings)", wc.get("eta_c"), wc.get("eta_c_err"), paper=p,
                     source=src_ring, **ring_ref,
                     limitation=per_lim + "; the bootstrap errors of single crossings are too small (41 % coverage "
                                          "on spheres at N <= 4000)",
                     method="crossings of R_any(eta; L) for consecutive sizes, their inverse-variance mean with a "
                            "Birge-scaled error (the drift of the crossings, L^-(1/nu+omega), is below 1e-3 at these "
                            "L); bootstrap over sweeps"))
    wx = w.get("crossing", {})
    rows.append(_row("eta_c ring (periodic wrapping, extrapolated crossings)", wx.get("eta_c"), wx.get("eta_c_err"),
                     paper=p, source=src_ring, **ring_ref, limitation=per_lim,
                     method="the same crossings extrapolated in L^-(1/nu+omega)"))
    ws = r.get("nz_ring", {}).get("spanning", {})
    for kind, suffix, how in (("one", "", "spanning in one direction (mean of x, y, z)"),
                              ("any", ", any direction", "spanning in any direction")):
        w = ws.get(kind, {})
        rows.append(_row(f"eta_c ring (walled spanning{suffix})", w.get("crossing", {}).get("eta_c"),
                         w.get("crossing", {}).get("eta_c_err"), paper=p, source=src_ring, **ring_ref,
                         limitation="spanning crossings of walled cubes with N <= 16000 and their extrapolation in L",
                         method=f"crossings of the probability of {how} for consecutive sizes of the "
                                "non-periodic single-pass sweeps, extrapolated in L" + (f" ({w['error']})" if "error" in w else "")))
    for model, key, name in (("sphere", "k_c_sphere", "<k>_c sphere"), ("disk", "k_c_disk", "<k>_c disk")):
        w = r.get("nz_periodic", {}).get(model, {})
        p, lit, src = PAPER[key]
        ref = ({} if model == "sphere" else
               dict(reference=DISK_ETA_C_MEASURED.value, reference_err=DISK_ETA_C_MEASURED.error,
                    reference_label="tanglenet, N <= 1e6; the literature's 2.2653 is not reproduced, docs/ensembles.md"))
        rows.append(_row(name, w.get("mean", {}).get("eta_c"), w.get("mean", {}).get("eta_c_err"), paper=p,
                         literature=lit, source=src, **ref, limitation="30 sweeps per size",
                         method="mean wrapping density <eta_wrap>(L) extrapolated as eta_c + a L^(-1/nu), periodic "
                                "single-pass sweeps (eta_c = n_c v_ex, which is <k>_c in a periodic box)"))
        wc = w.get("pairs_mean", {})
        rows.append(_row(f"{name} (wrapping pair crossings)", wc.get("eta_c"), wc.get("eta_c_err"), paper=p,
                         literature=lit, source=src, **ref,
                         limitation="30 sweeps per size; single-crossing bootstrap errors are too small",
                         method="periodic wrapping crossings of consecutive sizes, inverse-variance mean with a "
                                "Birge-scaled error"))
    tf = r.get("cluster_sizes", {}).get("tau_fit", {})
    p, lit, src = PAPER["tau"]
    cs = r.get("cluster_sizes", {}).get("tau", {})
    rows.append(_row("tau", tf.get("tau"), tf.get("stderr"), paper=p, literature=lit, source=src,
                     limitation="one box size: the finite-size cut-off and the correction term leave few decades",
                     method=f"ML fit of n_s ~ s^-tau (1 + b s^-Omega), b free (b = {_num(tf.get('b'), 3)}), Omega = "
                            f"{_num(tf.get('omega'), 3)} (Lorenz & Ziff 1998), on {tf.get('s_min')} <= s <= "
                            f"{tf.get('s_max')}, ring, periodic N = {cs.get('n')}, eta = {_f(cs.get('eta')):.4f} ("
                            f"{r.get('cluster_sizes', {}).get('eta_tau_source', 'this run')}), "
                            f"{cs.get('samples')} samples; error: inverse observed Fisher information"))
    tp = r.get("cluster_sizes", {}).get("tau_fit_plain", {})
    if tp:
        rows.append(_row("tau (plain power law)", tp.get("tau"), tp.get("stderr"), paper=p, literature=lit, source=src,
                         limitation="a plain power law from small s: biased low by the correction to scaling",
                         method=f"ML fit of n_s ~ s^-tau (b = 0) on {tp.get('s_min')} <= s <= {tp.get('s_max')}"))
    tl = r.get("cluster_sizes", {}).get("tau_fit_large_s", {})
    if tl:
        rows.append(_row("tau (larger s)", tl.get("tau"), tl.get("stderr"), paper=p, literature=lit, source=src,
                         limitation="a plain power law near the finite-size cut-off",
                         method=f"the same fit on {tl.get('s_min')} <= s <= {tl.get('s_max')} (less affected by "
                                "corrections to scaling, noisier)"))
    col = r.get("collapse", {})
    walls_fss = ("non-periodic cubes of N <= 16000: the walls add corrections to scaling that the fit with one "
                 "exponent free cannot absorb (with 1000 trials the fitted nu_bar is ~2.3, docs/ensembles.md)")
    for key, fitkey, name in (("beta", "fit_beta", "beta"), ("gamma", "fit_gamma", "gamma"),
                              ("nu_bar", "fit_nu_bar", "nu_bar")):
        fc = col.get(fitkey, {})
        p, lit, src = PAPER[key]
        variants = ", ".join(f"{k}: {_num(v, 4)}" for k, v in fc.get("variants", {}).items())
        lim = walls_fss
        if key == "gamma":
            lim += ("; the chi-collapse error is optimistic (it covered the exact gamma = 1 of ER graphs in 20 % of "
                    "30 seeds, docs/reproduce.md)")
        rows.append(_row(name, fc.get(key), fc.get(f"{key}_err"), paper=p, literature=lit, source=src,
                         limitation=lim,
                         method=f"minimum of the collapse quality S of {fc.get('quantity')} (fixed-eta sweeps in "
                                f"non-periodic cubes, |x| <= 2, eta_c = {_f(col.get('eta_c_used')):.4f} from "
                                f"{col.get('eta_c_source')}, the other exponents 3D; S at the minimum "
                                f"{_num(fc.get('quality'), 3)}); error in quadrature: Hessian of S "
                                f"({_num(fc.get(f'{key}_err_stat'), 2)}), the shift when eta_c moves by its error "
                                f"({_num(fc.get(f'{key}_err_eta_c'), 2)}) and half the spread over the fit variants "
                                f"({_num(fc.get(f'{key}_err_sys'), 2)}; {variants})"))
    pf = col.get("periodic_fss", {})
    for name in ("beta", "gamma"):
        if name in pf:
            p, lit, src = PAPER[name]
            rows.append(_row(f"{name} (periodic, at eta_c)", pf.get(name), pf.get(f"{name}_err"), paper=p,
                             literature=lit, source=src,
                             limitation="4 periodic sizes with 30 sweeps each: the slope of four noisy points",
                             method=f"slope of log {'S1' if name == 'beta' else 'chi'}(eta_c) against log N at eta_c = "
                                    f"{_f(pf.get('eta_c')):.4f} ({pf.get('eta_c_source', 'this run')}), periodic "
                                    f"single-pass sweeps N = {', '.join(map(str, pf.get('sizes', [])))}, times "
                                    f"nu_bar = {pf.get('nu_bar'):.3f}; error: fit and the eta_c error, in quadrature"))
    for q in ("S1", "S2", "chi"):
        qq = col.get(f"quality_{q}", {})
        rows.append(_row(f"collapse quality S({q})", qq.get("quality"), math.nan, paper=None, literature=1.0,
                         source="Houdayer & Hartmann, PRB 70, 014418 (2004): S ~ 1 for a collapse within errors",
                         limitation=walls_fss, max_abs_diff=1.0,
                         method=f"paper's exponents {_PAPER_EXPONENTS_TEXT}, eta_c = {_f(col.get('eta_c_used')):.4f} "
                                f"({col.get('eta_c_source')}), x in {qq.get('xrange')}, {qq.get('terms')} terms; "
                                "reproduced when S <= 2"))
    for model, name in (("ring", "C ring"), ("sphere", "C sphere")):
        path = out / "data" / f"{model}_broad_summary.csv"
        if path.exists():
            s = pd.read_csv(path)
            if "periodic" in s.columns:
                s = s[~s["periodic"].astype(bool)]
            for k in C_DEGREES:
                val, err = _interp_with_err(k, s["mean_degree"], s["clustering"], s["clustering_sem"])
                rows.append(_row(f"{name} at <k> = {k}", val, err, paper=None,
                                 source="paper Fig. 3e (curve only, no number given)",
                                 method=f"N = {int(s['n'].iloc[0])}, non-periodic, interpolated in <k>"))
    sb = r.get("sphere_broad", {})
    p, lit, src = PAPER["C_k2_sphere"]
    rows.append(_row("C_k>=2 sphere periodic", sb.get("C_k2_periodic"), sb.get("C_k2_periodic_err"),
                     literature=lit, source=src,
                     method=f"mean over k >= 2 nodes, periodic N = {sb.get('n')}, {sb.get('C_k2_trials')} samples, <k> >= {sb.get('C_k2_min_mean_degree')}"))
    kh = r.get("ring_broad", {}).get("k_half")
    rows.append(_row(f"k_1/2 ring (N = {r.get('ring_broad', {}).get('n')})", kh, math.nan, source="paper Fig. 3a (line only)",
                     method="<k> where S1 = 1/2, linear interpolation"))
    ke = sorted(r.get("ring_fss", {}).get("k_over_eta", {}).items(), key=lambda kv: int(kv[0]))
    for n, d in ke:
        row = _row(f"<k>/eta (N = {int(n)})", d.get("ratio"), d.get("ratio_err"), literature=1.0,
                   source="paper Fig. 4a: <k> -> eta as N -> inf (no number given); 1 is the N -> inf limit",
                   method=f"non-periodic cube, at eta = {d.get('eta')}")
        row["limit_only"] = True  # 1 is a limit, not a value expected at this N: no sigma difference
        row["diff_literature_sigma"] = math.nan
        row["pull"] = math.nan
        row["status"] = "the N -> inf limit only: not compared at this N"
        rows.append(row)
    if len(ke) >= 3:
        # the walls deplete links in a surface layer: <k>/eta = r_inf - a N^(-1/3); weighted least squares
        x = np.array([float(n) ** (-1 / 3) for n, _ in ke])
        y = np.array([_f(d.get("ratio")) for _, d in ke])
        e = np.array([_f(d.get("ratio_err")) for _, d in ke])
        ok = np.isfinite(y) & np.isfinite(e) & (e > 0)
        if ok.sum() >= 3:
            fit = weighted_least_squares(np.column_stack([np.ones(ok.sum()), x[ok]]), y[ok], e[ok])
            p_, cov, chi2, dof = fit
            rows.append(_row("<k>/eta extrapolated to N -> inf", p_[0], math.sqrt(cov[0, 0] * fit.scale), literature=1.0,
                             source="N -> inf limit (paper Fig. 4a, Dall & Christensen 2002)",
                             method=f"weighted fit r_inf + a N^(-1/3) to the rows above (a = {p_[1]:.3f}, "
                                    f"chi2/dof = {chi2:.1f}/{dof}; error scaled by sqrt(chi2/dof) when > 1)"))
    return rows


def _num(x, digits=4):
    if x is None:
        return "—"
    x = _f(x)
    if not np.isfinite(x):
        return "—"
    return f"{x:.{digits}g}" if abs(x) >= 1e-3 or x == 0 else f"{x:.3e}"


def _val(row):
    v, e = row["value"], row["error"]
    if not np.isfinite(v):
        return "not available"
    if np.isfinite(e):
        d = max(1, min(6, int(-math.floor(math.log10(e))) + 1)) if e > 0 else 4
        return f"{v:.{d}f} ± {e:.{d}f}"
    return _num(v)


def _sig(x):
    x = _f(x)
    return "—" if not np.isfinite(x) else f"{x:+.1f}"


def _ref(row) -> str:
    if row.get("reference") is None:
        return "—"
    e = row.get("reference_err") or 0.0
    txt = _num(row["reference"], 5) + (f" ± {_num(e, 2)}" if e else "")
    return f"{txt} ({row['reference_label']})" if row.get("reference_label") else txt


def _table_md(rows):
    lines = ["| quantity | paper | literature | tanglenet | (t − paper)/σ | (t − lit.)/σ | reference | pull (σ) | status |",
             "|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['quantity']} | {_num(r['paper'])} | {_num(r['literature'])} | {_val(r)} | "
                     f"{_sig(r['diff_paper_sigma'])} | {_sig(r['diff_literature_sigma'])} | {_ref(r)} | "
                     f"{_sig(r.get('pull'))} | {r.get('status', '')} |")
    return "\n".join(lines)


def _notes_md(rows):
    return "\n".join(f"- **{r['quantity']}**: {r['method']}." + (f" Reference: {r['source']}." if r["source"] else "")
                     for r in rows)


def _findings(rows):
    """Plain statements of where the run does and does not reproduce the references (|diff| > 3 sigma)."""
    ok = [r["quantity"] for r in rows if r.get("status") == "reproduced"]
    miss = [f"{r['quantity']} ({r['status'][len('not reproduced at this scale: '):]})" for r in rows
            if str(r.get("status", "")).startswith("not reproduced")]
    out = [f"{len(ok)} rows reproduce their reference within {PULL_LIMIT:g} combined standard deviations "
           f"(column 'status'); {len(miss)} do not at this scale" + (": " + "; ".join(miss) if miss else "") + "."]
    for r in rows:
        if r.get("limit_only"):
            if np.isfinite(r["value"]):
                out.append(f"{r['quantity']}: {_val(r)}, below its N -> inf limit 1 by {1 - r['value']:.4f} "
                           "(links lost at the walls of the non-periodic cube; it grows towards 1 with N, as in "
                           "the paper's Fig. 4a).")
            continue
        for key, ref in (("diff_paper_sigma", "paper"), ("diff_literature_sigma", "literature")):
            d = r[key]
            refval = r[ref]
            if np.isfinite(d) and refval is not None:
                delta = r["value"] - refval
                verdict = "agrees with" if abs(d) <= 2 else ("is marginal against" if abs(d) <= 3 else "does NOT reproduce")
                out.append(f"{r['quantity']}: {_val(r)} {verdict} the {ref} value {_num(refval)} "
                           f"(difference {delta:+.4g}, {d:+.1f} σ).")
    return out


FIGURE_TEXT = {
    "fig2_network_degree": "Fig. 2 — (a) one ring CP network drawn with a force-directed layout (node size and "
                           "colour: degree k); (b,c) P(k) of the ring CP model against the Poisson law of the same "
                           "<k> (Eq. 1). The paper shows DEM networks here; the DEM stage adds them when available.",
    "fig3_cp_comparison": "Fig. 3 — ring CP model (N = 4000, non-periodic): (a) S1(<k>) with k_1/2, (b) chi(<k>), "
                          "(d) mean eccentricity of the largest cluster, (e) C(<k>) ring vs sphere vs ER, (f) adjacency "
                          f"spectra at the same <k>, (g) n_s near the threshold with the s^-{PAPER_TAU:g} line.",
    "fig4_finite_size_scaling": "Fig. 4 — ring CP FSS: (a) <k> vs eta per N with fits eta = p1<k> + p2<k>^p3, "
                                "(b) S2/S1 crossing of fixed-eta samples (inset: zoom), (b, single pass) the same from "
                                "single-pass sweeps, (c) collapse of S1 (empty) and S2 (filled), (d) collapse of chi, "
                                f"with the paper's exponents {_PAPER_EXPONENTS_TEXT} and the measured eta_c; wrapping "
                                "probabilities in periodic boxes.",
    "ed_fig6_cluster_sizes": "Extended Data Fig. 6 — n_s of the ring CP model at several <k> and the total "
                             "cluster number sum_s n_s against <k> (ring, sphere, ER).",
    "ed_fig7_finite_size": "Extended Data Fig. 7 — S1, S2, chi against eta for each N (red line: eta_c) and chi "
                           f"against |eta - eta_c^eff| with eta_c^eff = {PAPER_ETA_C_EFF:g} and the slope -gamma = -{PAPER_EXPONENTS['gamma']:g}.",
    "ed_fig9_spectra": "Extended Data Fig. 9d-l — adjacency spectra P(lambda) (unit area, bin width 0.2) of the "
                       "ring CP (d-f), sphere CP (g-i) and ER (j-l) models at <k> = 0.70, 0.33, 5.7 (the paper's "
                       "column order); blue: all clusters, orange: the largest cluster; bands: standard error over "
                       "the samples (none for one sample).",
    "fig1_experiment_SIMULATED": "Fig. 1e, h, j and Extended Data Fig. 1b,c from the bundled **SIMULATED EXAMPLE "
                                 "DATA** (tanglenet/data/SIMULATED_cluster_weights.csv: ring CP samples, N = 300, "
                                 "NOT measured): S1(t) and chi(t) per angle with standard-error bands, the heat map "
                                 "of S1 over (t, theta), and S1 of every trial; summarised as `tanglenet experiment "
                                 "summarize` does, with clusters under 0.5 g dropped (the paper's 3.5 g would be 7 % "
                                 "of N = 300).",
    "carc_thresholds": "C-arc CP model (issue 19, docs/carc.md; shipped tables tanglenet/data/carc, not rerun) — (a) "
                       "eta_c(theta) = n_c v_ex(theta), the mean arc degree at the threshold, of criteria a and b "
                       "(mean wrapping density of periodic single-pass sweeps, N = 1000-4000, extrapolated; error "
                       "bars: the fit), beside the ring (Hopf) model's measured 2.1072(10); (b) k_1/2(theta), the "
                       "Hopf degree where the largest arc cluster holds half the particles (walled N = 4000, 5 "
                       "samples per density, no error bars; filled: Hopf links inside arc clusters, the analogue of "
                       "a lifted network; open: all Hopf links) with its linear fit, the ring model's k_1/2 (black, "
                       "the line of the paper's Fig. 3a inset) and the lifted DEM k_1/2 of the shipped lifts "
                       "(N = 500; filled diamond: interpolated between the two lifts that bracket S1 = 1/2, bar: "
                       "the bracket; open diamond and arrow: a bound). The paper's inset trend is "
                       "linear but its values are not in the text: no paper line is drawn.",
}


DEM_FIGURE_TEXT = {
    "dem_shipped_time": "DEM, shipped runs — in-container S1, chi and <k> against the shaking time t, mean and standard-"
                        "error band over seeds, one series per (N, theta) (Figs. 1f,g,i and 2d, in-container).",
    "dem_shipped_percolation": "DEM, shipped runs — in-container S1 and chi against <k> at every snapshot (mean ± s.e. "
                               "over seeds, dots: single seeds) against the ring CP curve of this run (Fig. 3a,b; "
                               "Extended Data Fig. 4).",
    "dem_shipped_degree_time": "DEM, shipped runs — in-container <k>(t) with the Eq. 2 fit k0 + alpha ln(1 + t/t0) "
                               "only where the data determine it (several seeds at three times, or four or more "
                               "times, and no parameter with a relative error >= 1); the others say \"not "
                               "determined\" and why, below the panel (Fig. 2d).",
    "dem_shipped_packing": "DEM, shipped runs — (b,c) reduced density eta = n pi D^3/3 and (d) packing fraction "
                           "phi = n v_p from the alpha-shape volume (alpha radius D) of the ring centres against t, "
                           "(e) eta against the in-container <k> with the CP line eta = <k>; mean ± s.e. over the "
                           "seeds of each (theta, N) (Extended Data Fig. 8b-e).",
    "dem_shipped_alpha_shape": "DEM, shipped runs — the alpha shape (alpha radius D, yellow) of the ring centres of "
                               "the largest shipped packing at its last snapshot; cyan: centres on its surface, grey: "
                               "inside (Extended Data Fig. 8a).",
    "dem_shipped_lifted_theta": "DEM, shipped lifts — (ED1f,g) lifted S1 (open; mean ± s.e. over the seeds lifted at "
                                "that theta and t) and in-container S1 (dotted) against theta, one colour per shaking "
                                "time; (ED4e,f) lifted S1 and chi, (ED5b) W/D of the largest lifted cluster against "
                                "(<k> - k_1/2)/k_1/2 for the angles whose lifted k_1/2 is bracketed; (Fig. 3b inset) the largest "
                                "lifted chi over each angle's lifts, a lower bound of the peak height (N = 500).",
    "dem_shipped_cluster_sizes": "DEM, shipped lifts — (e-h) n_s of four lifted networks spread over the lifted <k> "
                                 "(open) with the ring CP n_s (N = 4000, walls) at the closest <k> (black); (j) total "
                                 "cluster number N_c/N of every lift against <k>, with the ring CP curve (Extended Data "
                                 "Fig. 6e-h, j).",
    "dem_shipped_lifted_time": "DEM, shipped lifts — S1 and chi of the clusters lifted out one by one against the "
                               "shaking time t, mean ± s.e. over the seeds lifted at that t (Figs. 1f,g,i; N = 500).",
    "dem_shipped_network": "DEM, shipped lifts — the lifted network of the smallest and the largest shipped angle at "
                           "its latest lift, force-directed layout per component (node size and colour: degree k; "
                           "Fig. 2a).",
    "dem_shipped_incontainer_sizes": "DEM, shipped runs — n_s of the in-container networks of the largest shipped "
                                     "run at four snapshots (blue; the giant cluster: the lone marker) with the ring CP "
                                     "n_s (N = 4000, walls) at the closest <k> (black) (Extended Data Fig. 6a-d).",
    "dem_shipped_spectra": "DEM, shipped runs — adjacency spectrum of the lifted network (blue area; one lift per "
                           "angle, smallest angles first) against the ring CP model (periodic cube, eta = <k>) and "
                           "ER graphs of the same N and <k> (20 networks each, outlines) (Fig. 3f; Extended Data "
                           "Fig. 9 at the lifts' own <k>).",
    "dem_shipped_networks": "DEM, shipped runs — (e) mean clustering coefficient C(<k>) of the in-container "
                            "(filled, every snapshot) and lifted (empty) networks against the ring CP (black) and "
                            "sphere CP (dotted) curves of this run; (g) n_s of the lifted networks with <k> within "
                            "0.5 of 2.1 against the ring CP n_s near <k> = 2.1 and s^-2.19 (Fig. 3e,g).",
    "dem_shipped_degree_distribution": "DEM, shipped runs — P(k) before and after lifting, with the Poisson law of "
                                       "the same <k> (Fig. 2b,c; Extended Data Fig. 2).",
    "dem_shipped_vertical_length": "DEM, shipped runs — L_z/D of the lifted clusters against eccentricity "
                                   "(Fig. 3c,d).",
    "dem_shipped_fss": "DEM, shipped runs — in-container S1, S2, chi against eta_eff(<k>; N) and their collapse "
                       "with the paper's exponents, one colour per (theta, N) (Fig. 4e,f; Extended Data Fig. 7e,f).",
    "dem_shipped_fss_lifted": "DEM, shipped runs — the lifted networks of theta = 20 deg: S1 (empty), S2 (filled), chi "
                              "against eta_eff(<k>; N) and their collapse with the paper's exponents and eta_c, one "
                              "colour per N, mean +- s.e. over the seeds lifted at each t (Fig. 4e,f as the paper "
                              "draws it; Extended Data Fig. 7e,f).",
    "dem_time": "DEM (LAMMPS) — in-container S1, chi and <k> of the shaken packings against the shaking time t "
                "(Figs. 1f,g,i and 2d style).",
    "dem_packing": "DEM (LAMMPS) — reduced density eta = n pi D^3/3 and packing fraction phi = n v_p from the "
                   "alpha-shape volume (alpha radius D) of the ring centres against t, and eta against <k> "
                   "(Extended Data Fig. 8b-e style; live run, small N).",
    "dem_lifted": "DEM (LAMMPS) — S1 and <k> in the container (filled markers) and of the clusters lifted out one "
                  "by one (open squares) at the lift times (Fig. 3a-d, lifted vs in-container).",
    "dem_lifted_time": "DEM (LAMMPS) — S1 and chi of the clusters lifted out one by one against the shaking time t, "
                       "mean ± s.e. over replicas (Figs. 1f,g,i).",
    "dem_degree_time": "DEM (LAMMPS) — <k>(t) of the in-container (filled) and lifted (empty) networks with the Eq. 2 "
                       "fits k0 + alpha ln(1 + t/t0) (curves) only where the data determine them; the fitted "
                       "parameters, or why there is no fit (\"not determined\"), below the panel (Fig. 2d).",
    "dem_degree_distribution": "DEM (LAMMPS) — P(k) of the in-container network before lifting (filled) and of the "
                               "lifted network (the union of the lifted clusters' links on all N particles, empty) at "
                               "the lift times, with the Poisson P(k) of the same <k> (curves; Fig. 2b,c, Extended "
                               "Data Fig. 2).",
    "dem_percolation": "DEM (LAMMPS) — S1 and chi against <k> of the in-container (filled, every snapshot) and lifted "
                       "(empty) networks against the ring CP model of this run (black; Fig. 3a,b, Extended Data "
                       "Fig. 4). chi grows with N: a small DEM system lies far below the peak of the N = 4000 curve.",
    "dem_vertical_length": "DEM (LAMMPS) — left: L_z/D of every lifted cluster against the eccentricity of its hooked "
                           "particle in its lifted network (black-edged: the largest cluster of each lift; lines: mean "
                           "per eccentricity; dotted: L_z/D = e; Fig. 3c); right: L_z/D of the largest lifted cluster "
                           "against the lifted <k> with the ring CP model's mean eccentricity of its largest cluster "
                           "(Fig. 3d, here without the k_1/2 normalisation; the CP curve is for its own N).",
    "dem_fss": "DEM (LAMMPS) — top: S1 (empty), S2 (filled) and chi against eta_eff(<k>; N), the ring-model density "
               "with the same <k> from this run's fits eta = p1 <k> + p2 <k>^p3 (Fig. 4a; Extended Data Fig. 7e,f); "
               "bottom: S_i N^(beta/nu) and chi N^(-gamma/nu) against (eta_eff - eta_c) N^(1/nu) with the paper's "
               "exponents (Fig. 4e,f). Circles lifted, squares in-container networks; points whose <k> lies outside "
               "the range the fit was made on are left out (the title says how many, and which fitted N was used).",
    "dem_lifted_3d": "DEM (LAMMPS) — the first clusters lifted out of one packing, in lift order: each ring is the "
                     "circle of a C-particle's centreline (radius D/2) where its cluster was completed, the clusters "
                     "hung side by side from their hooked particle (grey line) (Fig. 1d).",
}


#: Every panel of the paper's Figs. 1-4 and Extended Data Figs. 1-10 (from the captions of the LaTeX
#: source): (panel, what it shows, [(file stem, panel label in that file), ...] that draw it or
#: its stand-in, why it is not drawn when no file does).  The report resolves the stems against
#: the figures this run wrote (``figures/``, ``dem/figures/``).
FIGURE_INDEX = [
    ("Fig. 1a-c", "photographs of the C-particles, the container and lifted clusters", [],
     "photographs of the experiment (no data to draw)"),
    ("Fig. 1d", "DEM clusters lifted one by one (theta 20, N 4000, t 53 s)", [("dem_lifted_3d", "d")],
     "needs a DEM lift (the dem stage)"),
    ("Fig. 1e", "experiment: S1(t) of the largest lifted cluster", [("fig1_experiment_SIMULATED", "1e")],
     "no experiment table"),
    ("Fig. 1f,g", "DEM: lifted S1(t)", [("dem_shipped_lifted_time", "f,g (shipped lifts, N = 500, t <= 2 s)"),
                                        ("dem_lifted_time", "f,g"), ("dem_time", "1f,g (in-container)"),
                                        ("dem_shipped_time", "1f,g (in-container)")],
     "lifted S1(t) needs DEM lifts at two or more times; in-container S1(t) stands in"),
    ("Fig. 1h", "experiment: chi(t)", [("fig1_experiment_SIMULATED", "1h")], "no experiment table"),
    ("Fig. 1i", "DEM: lifted chi(t)", [("dem_shipped_lifted_time", "i (shipped lifts)"), ("dem_lifted_time", "i"),
                                      ("dem_time", "1i (in-container)"), ("dem_shipped_time", "1i (in-container)")],
     "lifted chi(t) needs DEM lifts at two or more times; in-container chi(t) stands in"),
    ("Fig. 1j", "heat map of lifted S1 over theta and t", [("fig1_experiment_SIMULATED", "1j")],
     "no experiment table"),
    ("Fig. 2a", "network drawing of the lifted DEM clusters", [("dem_shipped_network", "a, a' (shipped lifts, N = 500, "
                                                                                      "t = 2 s)"),
                                                              ("fig2_network_degree", "a (ring CP stand-in)")],
     "needs the shipped lifts (the paper's is theta 20 deg at t = 82 s, N = 4000)"),
    ("Fig. 2b,c", "DEM P(k) before / after lifting vs Poisson", [("dem_degree_distribution", "b, c"),
                                                                ("dem_shipped_degree_distribution", "b, c"),
                                                                ("fig2_network_degree", "b,c (ring CP stand-in)")],
     "needs DEM lifts"),
    ("Fig. 2d", "<k>(t) in-container and lifted with the Eq. 2 fits", [("dem_degree_time", "d"),
                                                                      ("dem_shipped_degree_time", "d (in-container)")],
     "the shipped runs hold no lifts: in-container <k>(t) only"),
    ("Fig. 3a", "S1(<k>): DEM in-container and lifted on the ring CP curve", [("fig3_cp_comparison", "a"),
                                                                            ("dem_percolation", "a"),
                                                                            ("dem_shipped_percolation", "a")], ""),
    ("Fig. 3a inset", "k_1/2 of the lifted networks against theta",
     [("carc_thresholds", "b (lifted DEM k_1/2 from the shipped lifts beside the C-arc model)")],
     "the lifted k_1/2 is interpolated only where an angle's lifts bracket S1 = 1/2 (others: bounds); N = 500, "
     "one seed, not the paper's N = 4000 ensemble"),
    ("Fig. 3b", "chi(<k>), DEM and ring CP", [("fig3_cp_comparison", "b"), ("dem_percolation", "b"),
                                             ("dem_shipped_percolation", "b")], ""),
    ("Fig. 3b inset", "chi peak height of the lifted networks against theta",
     [("dem_shipped_lifted_theta", "3b inset (largest lifted chi over the lifts: a lower bound of the peak)")],
     "needs lifted chi(<k>) curves at several angles"),
    ("Fig. 3c", "L_z/D of the largest lifted cluster vs its eccentricity", [("dem_vertical_length", "c"),
                                                                          ("dem_shipped_vertical_length", "c")],
     "needs DEM lifts"),
    ("Fig. 3d", "L_z/D vs <k>/k_1/2 and the ring CP mean eccentricity", [("fig3_cp_comparison", "d"),
                                                                        ("dem_vertical_length", "d"),
                                                                        ("dem_shipped_vertical_length", "d")], ""),
    ("Fig. 3e", "C(<k>): DEM, ring CP, sphere CP (and ER)", [("fig3_cp_comparison", "e (models only)"),
                                                              ("dem_shipped_networks", "e (DEM, shipped runs)")], ""),
    ("Fig. 3f", "adjacency spectra at equal <k>: DEM area, ring CP and ER outlines",
     [("fig3_cp_comparison", "f (models only)"), ("dem_shipped_spectra", "f (DEM lifted, N = 500, and models at its N, <k>)")],
     ""),
    ("Fig. 3g", "n_s ~ s^-tau near <k> = 2.1: DEM, experiment, ring CP", [("fig3_cp_comparison", "g (ring CP only)"),
                                                                          ("dem_shipped_networks", "g (DEM lifted)")],
     "the experiment n_s is not drawn (no figure draws n_s from the bundled, simulated example table)"),
    ("Fig. 4a", "<k> against eta per N with the eta(<k>) fits", [("fig4_finite_size_scaling", "a")], ""),
    ("Fig. 4b", "S2/S1 crossing (inset: zoom)", [("fig4_finite_size_scaling", "b (and b': single pass)")], ""),
    ("Fig. 4c", "collapse of S1 (empty) and S2 (filled)", [("fig4_finite_size_scaling", "c")], ""),
    ("Fig. 4d", "collapse of chi", [("fig4_finite_size_scaling", "d")], ""),
    ("Fig. 4e,f", "DEM lifted collapses, N 500 / 1400 / 4000", [("dem_fss", "4e, 4f"), ("dem_shipped_fss_lifted", "4e, 4f (lifted, θ = 20°)"), ("dem_shipped_fss", "4e, 4f (in-container)")],
     "needs DEM runs at several N inside the range of the eta(<k>; N) fits"),
    ("ED Fig. 1a", "experimental setup (drawing)", [], "a drawing of the apparatus (no data)"),
    ("ED Fig. 1b,c", "experiment: S1(t) of every trial", [("fig1_experiment_SIMULATED", "ED1b,c")],
     "no experiment table"),
    ("ED Fig. 1d,e", "DEM: S1(t) of every trial (1688 trials)", [],
     "needs many DEM lifts per (theta, t); the quick DEM run lifts once per angle"),
    ("ED Fig. 1f,g", "S1(theta) at fixed t, experiment and DEM", [("dem_shipped_lifted_theta", "f,g (DEM lifts, N = 500, t <= 2 s)")],
     "the experiment part needs S1 at several angles (the example table has two)"),
    ("ED Fig. 2a-h", "DEM P(k) before / after lifting at theta 20, 72, 98, 112", [("dem_degree_distribution", "b, c"),
                                                                               ("dem_shipped_degree_distribution", "b, c")],
     "needs DEM lifts"),
    ("ED Fig. 3a-c", "Eq. 2 fit parameters k0, alpha, t0 against theta", [("dem_shipped_degree_time", "d (values in the notes)"),
                                                                         ("dem_degree_time", "d (values in the notes)")],
     "needs <k>(t) at several angles"),
    ("ED Fig. 3d-h", "<k>(t) of every trial, before / after lifting", [("dem_shipped_degree_time", "d (means)")],
     "per-trial <k>(t) curves are not drawn (the means are)"),
    ("ED Fig. 4a-d", "S1, chi vs <k> per DEM trial (in-container, lifted)", [("dem_percolation", "a, b (dots: trials)"),
                                                                           ("dem_shipped_percolation", "a, b (dots: seeds)")],
     "needs DEM runs"),
    ("ED Fig. 4e,f", "S1, chi against (<k> - k_1/2)/k_1/2",
     [("dem_shipped_lifted_theta", "e,f (the angles with a bracketed k_1/2)")], "needs lifts that bracket S1 = 1/2"),
    ("ED Fig. 5a", "experiment: L_z(t)", [], "no measured L_z in the example table"),
    ("ED Fig. 5b", "width W of the largest lifted cluster vs (<k> - k_1/2)/k_1/2",
     [("dem_shipped_lifted_theta", "b (the angles with a bracketed k_1/2)")], "needs lifts that bracket S1 = 1/2"),
    ("ED Fig. 6a-d", "in-container n_s against the ring CP curves; giant clusters isolated (red line)",
     [("dem_shipped_incontainer_sizes", "a-d (the largest shipped run, N = 4000)"),
      ("ed_fig6_cluster_sizes", "a-d (ring CP only)")], "needs the shipped runs"),
    ("ED Fig. 6e-h", "lifted n_s against the ring CP curves", [("dem_shipped_cluster_sizes", "e-h (shipped lifts)")],
     "needs the shipped lifts"),
    ("ED Fig. 6i", "sum n_s against <k>, in-container", [("ed_fig6_cluster_sizes", "i (models only)")], ""),
    ("ED Fig. 6j", "sum n_s against <k>, lifted", [("dem_shipped_cluster_sizes", "j (shipped lifts, ring CP curve)")],
     "needs the shipped lifts"),
    ("ED Fig. 7a-c", "S1, S2, chi against eta per N (red line: eta_c)", [("ed_fig7_finite_size", "a-c")], ""),
    ("ED Fig. 7d", "chi against abs(eta - eta_c^eff): two parallel branches", [("ed_fig7_finite_size", "d")], ""),
    ("ED Fig. 7e,f", "DEM lifted S1, S2, chi against eta_eff", [("dem_fss", "ED7e, ED7f"), ("dem_shipped_fss_lifted", "ED7e, ED7f (lifted, θ = 20°)"), ("dem_shipped_fss", "ED7e, ED7f (in-container)")],
     "needs DEM runs inside the range of the eta(<k>; N) fits"),
    ("ED Fig. 8a", "alpha shape of a packing (3D rendering)", [("dem_shipped_alpha_shape", "a (N = 4000, shipped)")],
     "needs a shipped run"),
    ("ED Fig. 8b,c", "eta(t) from the alpha-shape volume", [("dem_shipped_packing", "b,c (N = 500-4000, shipped)"),
                                                            ("dem_packing", "ED8b,c (live run)")], "needs the dem stage"),
    ("ED Fig. 8d", "packing fraction phi(t)", [("dem_shipped_packing", "d (shipped)"), ("dem_packing", "ED8d (live run)")],
     "needs the dem stage"),
    ("ED Fig. 8e", "eta against <k> in the container", [("dem_shipped_packing", "e (shipped)"),
                                                        ("dem_packing", "ED8e (live run)")], "needs the dem stage"),
    ("ED Fig. 9a-c", "DEM lifted spectra at <k> 0.70, 0.33, 5.7", [("dem_shipped_spectra", "f', f'' (other angles)")],
     "the shipped lifts have <k> 2.1-3.3 (t = 1 s), not the paper's 0.70, 0.33, 5.7: drawn at their own <k>"),
    ("ED Fig. 9d-l", "ring CP, sphere CP, ER spectra (all clusters, largest)", [("ed_fig9_spectra", "d-l")], ""),
    ("ED Fig. 9m-o", "symmetric motifs (sketches)", [], "schematic drawings (no data)"),
    ("ED Fig. 10a,b", "geometry of two Hopf-linked rings (sketch)", [], "a geometric sketch (no data)"),
]


def _figure_files(results: dict) -> tuple[dict, dict]:
    """({stem: PNG path relative to the run folder} of every figure this run wrote,
    {stem: why it was not drawn})."""
    files, skipped = {}, {}
    for stem, ref in results.get("figures", {}).get("figures", {}).items():
        (files if str(ref).endswith(".png") else skipped)[stem] = str(ref)
    for key in ("dem", "dem_shipped"):
        st = results.get(key, {})
        files.update({k: str(v) for k, v in (st.get("figures") or {}).items()})
        skipped.update({k: str(v) for k, v in (st.get("figures_skipped") or {}).items()})
    return files, skipped


def _link(path: str, out: Path | None = None) -> str:
    """A Markdown link to a PNG, and to the PDF beside it when there is one."""
    pdf = path[:-4] + ".pdf"
    has_pdf = out is None or (Path(out) / pdf).exists()
    return f"[{Path(path).name}]({path})" + (f" ([PDF]({pdf}))" if has_pdf else "")


def figure_index(out, results: dict) -> tuple[list[str], list[str]]:
    """The report's figure index: Markdown lines of a table with every panel of the paper's Figs. 1-4
    and Extended Data Figs. 1-10, the file of this run that draws it (or its stand-in) and which
    panel of it, or "not drawn" with the reason; then every figure file of the run.  Returns
    (lines, figure file paths relative to ``out``)."""
    out = Path(out)
    files, skipped = _figure_files(results)
    lines = ["Every panel of the paper's figures and the file of this run that draws it (or its stand-in); "
             "SIMULATED marks the bundled example table, which is ring-model output, not measured data.", "",
             "| paper panel | what the paper shows | drawn in (panel) | not drawn because |", "|---|---|---|---|"]
    for panel, what, where, why in FIGURE_INDEX:
        drawn = [f"{_link(files[stem], out)} ({label})" for stem, label in where if stem in files]
        reasons = [f"{stem}: {skipped[stem]}" for stem, _ in where if stem in skipped and stem not in files]
        if drawn:
            # a stand-in or a partial counterpart says what is missing; a SIMULATED one says so
            words = ("stand-in", "only", "means", "notes", "in-container")
            full = any(stem in files and not any(w in label for w in words) for stem, label in where)
            note = why if not full and why else ""
            if any("SIMULATED" in stem for stem, _ in where if stem in files):
                note = "SIMULATED EXAMPLE DATA (ring CP model), not measured"
            lines.append(f"| {panel} | {what} | {'; '.join(drawn)} | {note or '—'} |")
        else:
            lines.append(f"| {panel} | {what} | not drawn | {'; '.join(reasons) or why} |")
    listed = {stem for _, _, where, _ in FIGURE_INDEX for stem, _ in where}
    extra = sorted(set(files) - listed)
    paths = sorted(files.values())
    lines += ["", f"All {len(paths)} figure files of this run (PNG; the PDF beside each):", ""]
    lines += [f"- {_link(p, out)}" + (" (not a panel of the paper)" if Path(p).stem in extra else "") for p in paths]
    if skipped:
        lines += ["", "Figures not drawn in this run:", ""] + [f"- {stem}: {why}" for stem, why in sorted(skipped.items())]
    return lines, paths


def _dem_table(dem: dict) -> list[str]:
    """Markdown lines: the DEM runs' S1, chi, <k>, eta and phi per t, and the lifted values."""
    thetas = ", ".join(f"{t:g}" for t in dem.get("thetas", []))
    lines = [f"DEM runs: N = {dem.get('n')} C-particles, opening angles {thetas} deg, DEM scale {dem.get('scale')}, "
             f"{_num(dem.get('wall_s'), 3)} s wall time (last call; a rerun skips finished runs). η_α, φ_α: "
             "alpha-shape (radius D) densities of the ring centres; the shape leaves out the outer half-particle "
             "layer, so for small N they lie far above the bulk values.", "",
             "| θ (deg) | t (s) | S1 | χ | ⟨k⟩ | η_α | φ_α | lifted S1 | lifted ⟨k⟩ |",
             "|---|---|---|---|---|---|---|---|---|"]
    for run in dem.get("runs", []):
        lifted = {round(float(x["t"]), 9): x for x in run.get("lifts", [])}
        for o in run.get("observables", []):
            lf = lifted.get(round(float(o["t"]), 9), {})
            lines.append(f"| {run['theta']:g} | {_num(o.get('t'))} | {_num(o.get('S1'), 3)} | "
                         f"{_num(o.get('chi'), 3)} | {_num(o.get('mean_degree'), 3)} | "
                         f"{_num(o.get('eta_alpha'), 3)} | {_num(o.get('packing_fraction'), 3)} | "
                         f"{_num(lf.get('S1'), 3)} | {_num(lf.get('mean_degree'), 3)} |")
    return lines


def _shipped_table(shipped: dict) -> list[str]:
    """Markdown lines: the shipped paper-scale DEM runs, mean ± s.e. over seeds per (N, theta, t),
    and where each run came from."""
    lines = ["Read from the runs shipped with the package (tanglenet/data/dem; `tanglenet dem run` made them, "
             "nothing is simulated here). In-container networks at every snapshot; ± is the standard error over "
             "seeds.", "",
             "| runs | t (s) | seeds | S1 | χ | ⟨k⟩ | mean height (d) |", "|---|---|---|---|---|---|---|"]
    for r in shipped.get("table", []):
        pm = (lambda q, d=3: f"{_num(r.get(q), d)} ± {_num(r.get(q + '_sem'), 2)}" if r.get("seeds", 1) > 1
              else _num(r.get(q), d))
        lines.append(f"| {r['label']} | {_num(r['t'])} | {r['seeds']} | {pm('S1')} | {pm('chi')} | "
                     f"{pm('mean_degree')} | {pm('height_mean')} |")
    lines += ["", "| run | entropy | spawn key | snapshots (s) | lifts | git | LAMMPS | wall (s) |",
              "|---|---|---|---|---|---|---|---|"]
    for p in shipped.get("provenance", []):
        lines.append(f"| {p['run']} | {p['entropy']} | {p['spawn_key']} | {', '.join(f'{t:g}' for t in p['times'])} | "
                     f"{', '.join(p['lifts']) or '—'} | {p['git_revision']} | {p['lammps_version']} | "
                     f"{_num(p.get('wall_s'), 4)} |")
    commands = sorted({p["command"] for p in shipped.get("provenance", []) if p.get("command")})
    lines += [""] + [f"Command: {c}" for c in commands]
    for p in shipped.get("unusable") or []:
        lines += ["", f"**Left out:** shipped run `{p['folder']}`: {p['reason']}; its panels are drawn without it."]
    lifts = shipped.get("lifts") or []
    if lifts:
        lines += ["", "Lifted networks (`tanglenet dem lift`, plain mode, one lift per row) beside the in-container "
                  "network of the same snapshot:", "",
                  "| run | θ (°) | t (s) | clusters | largest | S1 lifted | S1 in-container | χ lifted | "
                  "⟨k⟩ lifted | ⟨k⟩ in-container | L_z/D of the largest |", "|---|---|---|---|---|---|---|---|---|---|---|"]
        for r in lifts:
            lines.append(f"| {Path(str(r['run'])).name} | {_num(r['theta'])} | {_num(r['t'])} | {r['num_clusters']} | "
                         f"{r.get('largest_size', '—')} | {_num(r['S1'])} | {_num(r.get('ic_S1'))} | {_num(r['chi'])} | "
                         f"{_num(r['mean_degree'])} | {_num(r.get('ic_mean_degree'))} | "
                         f"{_num(r.get('largest_L_z_over_D'))} |")
    bonds = shipped.get("bonds") or []
    if bonds:
        lines += ["", "Which in-container Hopf links are mechanical bonds: precision = P(same lifted cluster | kept), "
                  "recall = P(kept | same lifted cluster) over the Hopf links of the lifted snapshot; Hopf keeps all "
                  "(its precision is the base rate), the arc criteria (a), (b) those whose arcs pass through each "
                  "other's material (docs/carc.md).", "",
                  "| run | θ (°) | t (s) | criterion | links kept | precision | recall | precision, link survives |",
                  "|---|---|---|---|---|---|---|---|"]
        for r in bonds:
            lines.append(f"| {r['run']} | {_num(r['theta'])} | {_num(r['t'])} | {r['criterion']} | {r['kept']} | "
                         f"{_num(r.get('precision_co_member'))} ± {_num(r.get('precision_co_member_se'), 2)} | "
                         f"{_num(r.get('recall_co_member'))} | {_num(r.get('precision_survives'))} |")
    return lines


def _dem_sections(results: dict) -> list[tuple]:
    """(title, Markdown table lines, figures, figures not drawn) of the live DEM stage and of the
    shipped paper-scale runs, each where available."""
    out = []
    dem = results.get("dem", {})
    if dem.get("available"):
        out.append(("DEM (LAMMPS), a small live run", _dem_table(dem), dem.get("figures", {}),
                    dem.get("figures_skipped") or {}))
    shipped = results.get("dem_shipped", {})
    if shipped.get("available"):
        out.append(("DEM at the paper's sizes (shipped runs)", _shipped_table(shipped), shipped.get("figures", {}),
                    shipped.get("figures_skipped") or {}))
    elif shipped.get("reason"):
        out.append(("DEM at the paper's sizes (shipped runs)",
                    [f"Not drawn: {shipped['reason']}. Every panel drawn from the shipped runs (the dem_shipped_* "
                     "figures of the index) is missing; the rest of the report does not depend on them."], {}, {}))
    return out


def _fit_notes(results: dict) -> list[str]:
    """What became of the eta(<k>; N) fits of the ring_fss stage (Fig. 4a; eta_eff of the DEM panels):
    the sizes fitted, those that could not be (and why), those whose parameters are ill-determined."""
    rf = results.get("ring_fss", {})
    if not rf or rf.get("failed"):
        return []
    fits, failed = rf.get("fits") or {}, rf.get("fits_failed") or {}
    sizes = sorted(int(n) for n in fits)
    out = []
    if failed:
        why = "; ".join(f"N = {int(n)}: {msg}" for n, msg in sorted(failed.items(), key=lambda kv: int(kv[0])))
        out.append(f"eta(<k>; N) fits (Fig. 4a; eta_eff of the DEM panels): not fitted at this scale for "
                   f"{len(failed)} size(s) ({why}); fitted for N = {', '.join(map(str, sizes)) or 'none'}. "
                   "Fig. 4a draws no curve and the DEM panels use no eta_eff for the sizes not fitted.")
    ill = {int(n): f.get("ill_determined") for n, f in fits.items() if f.get("ill_determined")}
    if ill:
        txt = "; ".join(f"N = {n}: {', '.join(v)}" for n, v in sorted(ill.items()))
        out.append(f"eta(<k>; N) fits with ill-determined parameters (standard error above 10x the value; "
                   f"near a straight line p2 <k>^p3 is not determined: p3 -> 1 makes p1 and p2 degenerate, p2 -> 0 leaves p3 free) ({txt}): the curves still describe the points and are "
                   "used only inside their <k> range; their parameters are not a result.")
    return out


def write_report(out, results: dict, *, scale, root: int) -> dict:
    """Write ``report.md``, ``report.html`` and ``report_table.csv`` into ``out``; returns their names and the rows."""
    out = Path(out)
    rows = report_rows(out, results)
    write_table(out / "report_table.csv", pd.DataFrame(rows))
    figs = results.get("figures", {}).get("figures", {})
    dem = results.get("dem", {})
    shipped = results.get("dem_shipped", {})
    secs = {k: v.get("seconds") for k, v in results.items() if isinstance(v, dict) and "seconds" in v}
    total = sum(x for x in secs.values() if x)
    cpus = {k: v.get("cpu_seconds") for k, v in results.items() if isinstance(v, dict) and v.get("cpu_seconds") is not None}
    loads = [v["load_average"][0] for v in results.values()
             if isinstance(v, dict) and isinstance(v.get("load_average"), list) and v["load_average"]]
    cpu_line = (f"- CPU time of the stages (this process, its threads and its finished workers): "
                f"{sum(cpus.values()):.0f} s ({', '.join(f'{k} {v:.0f} s' for k, v in cpus.items())})"
                + (f"; 1-min load average at the ends of the stages {min(loads):.1f}-{max(loads):.1f}" if loads else "")
                if cpus else None)
    head = [
        "# tanglenet reproduce — report",
        "",
        f"Kim, Wu & Han, *Percolation transition in entangled granular networks* (Nat. Commun. 2025, "
        f"doi [10.1038/s41467-025-66228-3](https://doi.org/10.1038/s41467-025-66228-3); arXiv 2509.00216): "
        f"the Monte Carlo study, rerun by tanglenet "
        f"{__version__} (git {git_revision() or 'unknown'}) on {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}.",
        "",
        f"- scale: **{scale.name}** — {scale.note}",
        f"- root entropy (seed): `{root}`",
        f"- computing time of the stages: {total:.0f} s "
        f"({', '.join(f'{k} {v:.0f} s' for k, v in secs.items() if v is not None)}; wall clock)",
        *([cpu_line] if cpu_line else []),
        f"- DEM figures (live run): {'included' if dem.get('available') else 'not available — ' + str(dem.get('reason', 'stage not run'))}",
        f"- DEM figures (shipped paper-scale runs): "
        f"{'included' if shipped.get('available') else 'not available — ' + str(shipped.get('reason', 'stage not run'))}",
        "",
        "σ is tanglenet's one-standard-deviation uncertainty (bootstrap or standard error); the last two columns "
        "are (tanglenet − reference)/σ. A dash means no number exists (or no uncertainty, for quality measures).",
        "",
    ]
    findings = _findings(rows) + _fit_notes(results)
    missing = [r["quantity"] for r in rows if not np.isfinite(r["value"])]
    failed = {k: v.get("error") for k, v in results.items() if isinstance(v, dict) and v.get("failed")}
    if failed:
        findings = findings + [f"stage {k} not available: {v}" for k, v in failed.items()]
    body_md = head + ["## Comparison table", "", _table_md(rows), "", "### How each number was obtained", "",
                      _notes_md(rows), "", "## Findings", ""] + [f"- {f}" for f in findings]
    if missing:
        body_md += [f"- not available in this run: {', '.join(missing)}"]
    index_lines, figure_files = figure_index(out, results)
    body_md += ["", "## Figure index", ""] + index_lines
    body_md += ["", "## Figures", ""]

    def pdf_link(ref):
        return [f"([PDF]({ref[:-4]}.pdf))"] if (out / f"{ref[:-4]}.pdf").exists() else []

    for stem, text in FIGURE_TEXT.items():
        ref = figs.get(stem, "not built")
        body_md += [f"### {stem}", "", text, ""]
        body_md += [f"![{stem}]({ref})"] + pdf_link(ref) + [""] if str(ref).endswith(".png") else \
            [f"*not available: {ref}*", ""]
    sections = _dem_sections(results)
    for title, table, dem_figs, skipped in sections:
        body_md += [f"## {title}", ""] + table + [""]
        for stem, ref in dem_figs.items():
            body_md += [f"### {stem}", "", DEM_FIGURE_TEXT.get(stem, stem), "", f"![{stem}]({ref})"] + pdf_link(ref) + [""]
        if skipped:
            body_md += ["### DEM figures not drawn", ""] + [f"- {stem}: {why}" for stem, why in skipped.items()] + [""]
    md = "\n".join(body_md) + "\n"
    atomic_write_text(out / "report.md", md)
    atomic_write_text(out / "report.html", _html(md, out))
    return {"report_md": "report.md", "report_html": "report.html", "rows": rows, "figure_files": figure_files}


def _html(md: str, out: Path) -> str:
    """``report.md`` as an HTML document: CommonMark with tables (markdown-it-py), each PNG figure
    embedded as base64 (the file stands alone), every other link (the PDFs) left relative."""
    from markdown_it import MarkdownIt

    parser = MarkdownIt("commonmark", {"html": False, "typographer": False}).enable("table")
    tokens = parser.parse(md)
    for tok in tokens:
        for child in tok.children or ():
            if child.type != "image":
                continue
            src = str(child.attrGet("src") or "")
            p = out / src
            if src.endswith(".png") and p.is_file():
                child.attrSet("src", "data:image/png;base64," + base64.b64encode(p.read_bytes()).decode("ascii"))
    body = parser.renderer.render(tokens, parser.options, {})
    return ("<!doctype html>\n<html lang='en'><head><meta charset='utf-8'>"
            "<title>tanglenet reproduce — report</title>\n"
            "<style>body{font-family:sans-serif;max-width:1100px;margin:2em auto;padding:0 1em;line-height:1.45}"
            "table{border-collapse:collapse;margin:0.5em 0}td,th{border:1px solid #bbb;padding:3px 8px;"
            "text-align:left;vertical-align:top}th{background:#eee}img{max-width:100%}"
            "code{background:#f4f4f4;padding:0 2px}h3{margin-top:1.6em}</style></head>\n<body>\n"
            + body + "</body></html>\n")
