r"""``tanglenet reproduce``: the paper's Monte Carlo study end to end, its figures and a report.

The study is a list of *stages*.  Each stage is a function ``stage(ctx) -> dict`` that writes its
data under the output folder and finally its result as ``stages/<name>.json`` (atomically);
a stage whose JSON exists is skipped on a rerun, and the grid sweeps inside a stage use the
resumable result store of :mod:`tanglenet.ensembles` (finished trials are kept when a run is
killed), so a rerun resumes where the last one stopped.

=================  ==============================================================================
stage              what it computes (paper figure)
=================  ==============================================================================
excluded_volume    v_ex of rings, spheres, disks by Monte Carlo (Methods; :func:`fss.excluded_volume_mc`)
nz_periodic        single-pass sweeps in periodic cubes: wrapping thresholds of rings, spheres, disks; they
                   set the S2/S1 search window, the collapse eta_c and the periodic beta, gamma
ring_fss           ring CP, non-periodic cubes, N in the paper's sizes, fixed eta (Fig. 4a-d, ED Fig. 7)
ring_broad         ring CP, N = 4000, eta up to 8: S1, chi, C, eccentricity, P(k), n_s (Figs. 2b,c, 3a-e, ED 6)
sphere_broad       sphere CP, N = 4000, non-periodic and periodic: C (Fig. 3e; Dall & Christensen 15/32)
er_broad           ER graphs, N = 4000: C = <k>/N (Fig. 3e)
nz_ring            single-pass sweeps of rings in non-periodic cubes: S2/S1 crossing (Fig. 4b, sharper)
cluster_sizes      n_s at the threshold and the exponent tau (Fig. 3g)
spectra            adjacency spectra of ring, sphere and ER networks at <k> = 0.33, 0.70, 5.7 (Fig. 3f, ED 9)
network            one ring network for the force-directed drawing (Fig. 2a)
collapse           FSS collapses and fitted exponents (Fig. 4c, d); beta, gamma at eta_c in periodic boxes
dem                the DEM study and its figures (:mod:`tanglenet.study.dem`), run only when LAMMPS is installed
figures            every figure as PNG and PDF (``figures/``)
report             ``report.md`` and ``report.html`` (figures inline) with the comparison table
=================  ==============================================================================

Scales: ``tiny`` (CI smoke test, seconds), ``quick`` (minutes on 2 cores), ``full`` (the paper's
sizes and trial counts; hours).  Randomness: one root entropy (``--seed`` or fresh, recorded in
``manifest.json``); stage k draws from ``SeedSequence(root, spawn_key=(k,))`` (its 128-bit
entropy is passed to the sweep store, which spawns ``(point, trial)`` below it), so every number
traces back to the root entropy and does not depend on workers or restarts.
"""

from __future__ import annotations

import math
import os
import sys
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from ..ensembles import NZSpec, SweepSpec, load_trials, run_nz, run_sweep, summarize
from ..fss import (collapse, excluded_volume_mc, fit_collapse_systematics, fit_density_vs_degree, fit_tau_corrected,
                   spanning_threshold, wrapping_threshold)
from ..io import check_output_folder, jsonable, read_json, write_json, write_manifest, write_npz, write_table
from ..models import sample
from ..progress import progress_bar
from ..observables import adjacency_eigenvalues, fit_cluster_exponent, spectral_density
from ..random import resolve_entropy
from ..thresholds import RATIO_HALF_WIDTH, fitted_crossing
from ..reference import EXPONENTS_3D, PAPER_ETA_C_RING, PAPER_EXPONENTS, RING_ETA_C_MEASURED, report_references, value
from ..stats import interpolate, mean_sem, ratio_with_error, weighted_least_squares
from ..dem.engine import lammps_info
from . import dem as dem_stage
from .figures import write_all_figures
from .report import write_report

__all__ = ["Scale", "SCALES", "STAGES", "run_reproduce", "stage_entropy", "REPORT_ROWS", "load_stage"]


def _grid(start: float, stop: float, step: float) -> tuple[float, ...]:
    k = int(math.floor((stop - start) / step + 1e-9))
    return tuple(round(start + i * step, 10) for i in range(k + 1))


@dataclass(frozen=True)
class Scale:
    """Sizes and trial counts of one run of the study (see :data:`SCALES`)."""

    name: str
    vex_samples: int
    fss_ns: tuple[int, ...]
    fss_etas: tuple[float, ...]
    fss_trials: int
    broad_n: int
    broad_etas: tuple[float, ...]
    broad_trials: int
    er_degrees: tuple[float, ...]
    er_trials: int
    nz_ns: tuple[int, ...]
    nz_samples: int
    periodic_ns: tuple[int, ...]
    periodic_samples: int
    ns_n: int
    ns_samples: int
    tau_n: int
    tau_samples: int
    spectra_n: int
    spectra_samples: int
    drawing_n: int
    ecc_trials: int = 3
    n_boot: int = 200
    spectra_degrees: tuple[float, ...] = (0.33, 0.70, 5.7)
    nz_step: float = 0.005
    note: str = ""


SCALES = {
    "tiny": Scale("tiny", vex_samples=40_000, fss_ns=(250, 500, 1000), fss_etas=_grid(1.5, 2.9, 0.2), fss_trials=4,
                  broad_n=400, broad_etas=_grid(0.5, 7.5, 0.5), broad_trials=3, ecc_trials=2, er_degrees=_grid(0.5, 7.5, 1.0),
                  er_trials=2, nz_ns=(250, 500, 1000), nz_samples=10, periodic_ns=(1000, 2000, 4000), periodic_samples=16,
                  ns_n=1000, ns_samples=4, tau_n=4000, tau_samples=2, spectra_n=250, spectra_samples=1,
                  drawing_n=200, n_boot=20,
                  note="smoke-test sizes: every stage runs, the numbers are far too noisy to compare"),
    "quick": Scale("quick", vex_samples=2_000_000, fss_ns=(500, 1400, 4000, 8000, 16000),
                   fss_etas=_grid(1.5, 3.0, 0.05), fss_trials=30, broad_n=4000, broad_etas=_grid(0.2, 8.0, 0.2),
                   broad_trials=15, ecc_trials=5, er_degrees=_grid(0.4, 8.0, 0.4), er_trials=8,
                   nz_ns=(500, 1400, 4000, 8000, 16000), nz_samples=150, nz_step=0.01,
                   periodic_ns=(4000, 8000, 16000, 32000), periodic_samples=30, ns_n=4000, ns_samples=100,
                   tau_n=125000, tau_samples=8, spectra_n=1000, spectra_samples=3, drawing_n=1000, n_boot=200,
                   note="the paper's sizes N = 500 ... 16000 with 30 trials per point (paper: more), 150 single-pass "
                        "sweeps per size in walled cubes, periodic single-pass sweeps N = 4000 ... 32000, one periodic "
                        "N = 125000 box for tau, spectra of N = 1000 networks, 3 per point (paper: N = 4000, 300)"),
    "full": Scale("full", vex_samples=100_000_000, fss_ns=(500, 1400, 4000, 8000, 16000),
                  fss_etas=_grid(1.5, 3.0, 0.025), fss_trials=500, broad_n=4000, broad_etas=_grid(0.1, 10.0, 0.1),
                  broad_trials=200, ecc_trials=100, er_degrees=_grid(0.2, 10.0, 0.2), er_trials=100,
                  nz_ns=(500, 1400, 4000, 8000, 16000), nz_samples=5000,
                  periodic_ns=(64_000, 216_000, 512_000, 1_000_000, 4_096_000), periodic_samples=200,
                  ns_n=4000, ns_samples=1000, tau_n=1_000_000, tau_samples=50, spectra_n=4000, spectra_samples=300,
                  drawing_n=4000, n_boot=400,
                  note="the paper's sizes and 300 spectra per point; 500 trials per fixed-eta point and "
                       "single-pass sweeps up to N = 4.1e6"),
}

#: Reference values: (paper, literature, literature source) (:mod:`tanglenet.reference`).
PAPER = report_references()

#: The quantities every report table has (the smoke test checks them).
REPORT_ROWS = ("v_ex ring", "eta_c ring (S2/S1, single-pass)", "eta_c ring (S2/S1, fixed eta)",
               "eta_c ring (S2/S1, fixed-eta grid)", "eta_c ring (periodic wrapping)", "eta_c ring (walled spanning)", "<k>_c sphere", "<k>_c disk", "tau", "beta", "gamma", "nu_bar",
               "collapse quality S(S1)", "collapse quality S(chi)", "C ring", "C sphere", "C_k>=2 sphere periodic",
               "<k>/eta")


#: Fixed id of each stage in its entropy ``SeedSequence(root, spawn_key=(id,))`` (never reuse an id).
STAGE_IDS = {"excluded_volume": 0, "ring_fss": 1, "ring_broad": 2, "sphere_broad": 3, "er_broad": 4, "nz_ring": 5,
             "nz_periodic": 6, "cluster_sizes": 7, "spectra": 8, "network": 9, "collapse": 10, "dem": 11,
             "figures": 12, "report": 13, "dem_shipped": 14}


def stage_entropy(root: int, index: int) -> int:
    """The 128-bit entropy of stage ``index``: ``SeedSequence(root, spawn_key=(index,))`` state."""
    words = np.random.SeedSequence(int(root), spawn_key=(int(index),)).generate_state(4, np.uint32)
    return int(sum(int(w) << (32 * i) for i, w in enumerate(words)))


@dataclass
class Context:
    out: Path
    scale: Scale
    root: int
    workers: int
    progress: bool
    index: int = 0
    results: dict = field(default_factory=dict)

    @property
    def entropy(self) -> int:
        return stage_entropy(self.root, self.index)

    def path(self, *parts) -> Path:
        p = self.out.joinpath(*parts)
        p.parent.mkdir(parents=True, exist_ok=True)
        return p

    def log(self, msg: str) -> None:
        if self.progress:
            sys.stderr.write(msg + "\n")
            sys.stderr.flush()


def _tqdm(ctx: Context, total: int, desc: str):
    return progress_bar(total=total, desc=desc, unit="trial", enabled=ctx.progress, leave=False)


def _sweep(ctx: Context, name: str, spec):
    folder = ctx.out / "sweeps" / name
    run_sweep(spec, folder, seed=ctx.entropy if not (folder / "manifest.json").exists() else None,
              workers=ctx.workers, progress=ctx.progress)
    return load_trials(folder)




# ---------------------------------------------------------------------------------------------
# stages
# ---------------------------------------------------------------------------------------------

#: The continuum models the paper compares (Fig. 4a, Extended Data Fig. 8), in the order of their
#: stage spawn keys (never reorder: the index is part of each model's random stream), with the
#: density window of their periodic single-pass sweeps (around each threshold; eta = <k> for spheres
#: and disks as for rings, eta = n v_ex).
STUDY_MODELS = ("ring", "sphere", "disk")
PERIODIC_WINDOWS = {"ring": (1.5, 3.0), "sphere": (2.0, 3.8), "disk": (1.6, 3.2)}

def stage_excluded_volume(ctx: Context) -> dict:
    """Monte Carlo excluded volumes (ring vs pi/3; sphere, disk as checks)."""
    out = {}
    for i, model in enumerate(STUDY_MODELS):
        m = ctx.scale.vex_samples if model == "ring" else max(ctx.scale.vex_samples // 4, 10_000)
        rng = np.random.SeedSequence(ctx.entropy, spawn_key=(i,))
        out[model] = excluded_volume_mc(model, samples=m, rng=rng)
    return out


def _measuring_threshold(ctx: Context) -> tuple[float, float, str]:
    """Where to measure critical-point quantities (tau, the periodic beta/gamma slopes): the more
    precise of this run's periodic wrapping threshold and the stored large-run value
    :data:`~tanglenet.reference.RING_ETA_C_MEASURED` (2.1072(10), periodic N <= 1e7).  A quick run's
    own eta_c (+-0.04) biases tau and the slopes far more than their statistical errors (session 8:
    eta_c 2.079 gave tau 2.115 +- 0.017, -4.4 sigma), so they are measured at the known threshold
    unless this run determined it better (the choice is recorded as ``eta_tau_source``)."""
    own = _periodic_ring_threshold(ctx)
    ref = (float(RING_ETA_C_MEASURED.value), float(RING_ETA_C_MEASURED.error),
           "tanglenet periodic N <= 1e7 (reference value)")
    return own if np.isfinite(own[0]) and own[1] < ref[1] else ref


def _periodic_ring_threshold(ctx: Context) -> tuple[float, float, str]:
    """The most precise periodic-box ring threshold of this run (wrapping), or NaN."""
    w = ctx.results.get("nz_periodic", {}).get("ring", {})
    best = (np.nan, np.inf, "")
    for key in ("mean",):  # the calibrated periodic estimator (docs/reproduce.md)
        e, de = w.get(key, {}).get("eta_c", np.nan), w.get(key, {}).get("eta_c_err", np.nan)
        if e is not None and de is not None and np.isfinite(e) and np.isfinite(de) and de < best[1]:
            best = (float(e), float(de), f"periodic wrapping ({key})")
    return best


#: Half width of the density window of the S2/S1 crossing fits and the degree of their polynomial:
#: :mod:`tanglenet.thresholds`, whose :func:`~tanglenet.thresholds.fitted_crossing` the stages call
#: (the estimator of `tanglenet threshold` too).


def _ratio_window(ctx: Context, half_width: float = RATIO_HALF_WIDTH) -> tuple[float, float]:
    """Where to look for S2/S1 crossings: the periodic wrapping threshold +- half_width (data-driven;
    the noisy ratio curves of small ensembles cross spuriously far below the threshold)."""
    e, _, _ = _periodic_ring_threshold(ctx)
    if not np.isfinite(e):
        return (1.7, 2.6)
    return (round(e - half_width, 4), round(e + half_width, 4))


def stage_ring_fss(ctx: Context) -> dict:
    s = ctx.scale
    trials = _sweep(ctx, "ring_fss", SweepSpec(models=("ring",), ns=s.fss_ns, densities=s.fss_etas,
                                               trials=s.fss_trials))
    summ = summarize(trials)
    ratio = trials.assign(ratio=trials["S2"] / trials["S1"])
    rs = mean_sem(ratio, ["n", "eta"], ["ratio"]).drop(columns="count")
    summ = summ.merge(rs.rename(columns={"ratio": "ratio_trialmean", "ratio_sem": "ratio_trialmean_sem"}),
                      on=["n", "eta"])
    # the paper's S2/S1 is the ratio of the ensemble means; its error by propagation
    summ["ratio"], summ["ratio_sem"] = ratio_with_error(summ["S2"], summ["S2_sem"], summ["S1"], summ["S1_sem"])
    write_table(ctx.path("data", "ring_fss_summary.csv"), summ)
    window = _ratio_window(ctx)
    thr = fitted_crossing(trials, n_boot=s.n_boot, seed=ctx.entropy % 2**32, window=window)
    thr["trials_per_point"] = s.fss_trials
    fits, fits_failed = _density_fits(summ)
    k_over_eta = {}
    for n, g in summ.groupby("n"):
        k = interpolate(PAPER_ETA_C_RING, g["eta"], g["mean_degree"])
        ke = interpolate(PAPER_ETA_C_RING, g["eta"], g["mean_degree_sem"])
        k_over_eta[int(n)] = {"eta": PAPER_ETA_C_RING, "mean_degree": k, "ratio": k / PAPER_ETA_C_RING,
                              "ratio_err": ke / PAPER_ETA_C_RING}
    return {"threshold": thr, "fits": fits, "fits_failed": fits_failed, "k_over_eta": k_over_eta,
            "trials": int(len(trials))}


#: A parameter of the eta(<k>) fit whose standard error exceeds this many times its value is "ill-determined".
FIT_ILL_DETERMINED = 10.0


def _density_fits(summ: pd.DataFrame) -> tuple[dict, dict]:
    """The eta(<k>; N) fits (:func:`tanglenet.fss.fit_density_vs_degree`) one N at a time, so that one
    N whose fit cannot be made (too few densities, no convergence: the tiny scale's few trials) leaves
    the others and the rest of the stage standing.  Returns ``(fits, failed)``, ``failed`` mapping N to
    the reason; a fit whose parameters are ill-determined (near a straight line: p3 -> 1 makes p1 and
    p2 degenerate, p2 -> 0 leaves p3 free; a
    standard error above :data:`FIT_ILL_DETERMINED` times the value) is kept, as an interpolant inside
    its <k> range (the only use of the fits), and says so in ``ill_determined``."""
    fits, failed = {}, {}
    for n, g in summ.groupby("n"):
        try:
            f = fit_density_vs_degree(g)[int(n)]
        except (ValueError, RuntimeError, np.linalg.LinAlgError) as exc:
            failed[int(n)] = str(exc)
            continue
        vals = np.array([f["p1"], f["p2"], f["p3"]])
        errs = np.array([f["p1_err"], f["p2_err"], f["p3_err"]])
        if not np.all(np.isfinite(vals)):
            failed[int(n)] = f"N = {int(n)}: the eta(<k>) fit gave non-finite parameters"
            continue
        bad = [name for name, v, e in zip(("p1", "p2", "p3"), vals, errs)
               if not np.isfinite(e) or e > FIT_ILL_DETERMINED * max(abs(v), 1e-12)]
        f["ill_determined"] = bad
        fits[int(n)] = f
    return fits, failed


def stage_ring_broad(ctx: Context) -> dict:
    s = ctx.scale
    spec = SweepSpec(models=("ring",), ns=(s.broad_n,), densities=s.broad_etas, trials=s.broad_trials,
                     observables=("clustering", "clustering_k2", "P_k", "n_s"))
    trials = _sweep(ctx, "ring_broad", spec)
    summ = summarize(trials)
    # the exact eccentricity costs ~0.5 s per dense sample: its own, coarser sweep (every other eta)
    ecc = SweepSpec(models=("ring",), ns=(s.broad_n,), densities=s.broad_etas[1::2], trials=s.ecc_trials,
                    observables=("eccentricity_mean",))
    esum = summarize(_sweep(ctx, "ring_eccentricity", ecc))
    write_table(ctx.path("data", "ring_eccentricity_summary.csv"), esum)
    write_table(ctx.path("data", "ring_broad_summary.csv"), summ)
    s1 = summ.sort_values("eta")
    # k_1/2: the <k> where S1 = 1/2 (first upward crossing)
    above = np.nonzero(s1["S1"].to_numpy() >= 0.5)[0]
    k_half = np.nan
    if above.size and above[0] > 0:
        j = above[0]
        x0, x1 = s1["mean_degree"].iloc[j - 1], s1["mean_degree"].iloc[j]
        y0, y1 = s1["S1"].iloc[j - 1], s1["S1"].iloc[j]
        k_half = float(x0 + (0.5 - y0) * (x1 - x0) / (y1 - y0))
    return {"k_half": k_half, "n": s.broad_n, "trials": int(len(trials))}


def stage_sphere_broad(ctx: Context) -> dict:
    s = ctx.scale
    spec = SweepSpec(models=("sphere",), ns=(s.broad_n,), densities=s.broad_etas, trials=s.broad_trials,
                     boundaries=(False, True), observables=("clustering", "clustering_k2"))
    trials = _sweep(ctx, "sphere_broad", spec)
    summ = summarize(trials)
    write_table(ctx.path("data", "sphere_broad_summary.csv"), summ)
    per = summ[summ["periodic"]]
    # Dall & Christensen: C (k >= 2 nodes) = 15/32 for 3D random geometric graphs; dense points only
    dense = per[per["mean_degree"] >= 4.0]
    t = trials[trials["periodic"] & trials["eta"].isin(dense["eta"])]
    ck2 = t["clustering_k2"].astype(float)
    return {"C_k2_periodic": float(ck2.mean()) if len(ck2) else np.nan,
            "C_k2_periodic_err": float(ck2.std(ddof=1) / np.sqrt(len(ck2))) if len(ck2) > 1 else np.nan,
            "C_k2_trials": int(len(ck2)), "C_k2_min_mean_degree": 4.0, "n": s.broad_n}


def stage_er_broad(ctx: Context) -> dict:
    s = ctx.scale
    spec = SweepSpec(models=("er",), ns=(s.broad_n,), densities=s.er_degrees, trials=s.er_trials,
                     observables=("clustering",))
    summ = summarize(_sweep(ctx, "er_broad", spec))
    write_table(ctx.path("data", "er_broad_summary.csv"), summ)
    return {"rows": int(len(summ))}


def stage_nz_ring(ctx: Context) -> dict:
    s = ctx.scale
    folder = ctx.out / "sweeps" / "nz_ring"
    spec = NZSpec(model="ring", ns=s.nz_ns, samples=s.nz_samples, periodic=False, max_density=3.0,
                  densities=_grid(1.2, 3.0, s.nz_step))
    res = run_nz(spec, folder, seed=None if (folder / "manifest.json").exists() else ctx.entropy,
                 progress=ctx.progress)
    curves = res["curves"]
    window = _ratio_window(ctx)
    thr = fitted_crossing(curves, ensemble="fixed_m", n_boot=s.n_boot, seed=ctx.entropy % 2**32, window=window)
    # the paper's fixed-eta curves for free: the Poisson convolution of the same sweeps
    fixed_eta = fitted_crossing(curves, ensemble="poisson", n_boot=s.n_boot, seed=ctx.entropy % 2**32,
                                window=window)
    c = curves[curves["ensemble"] == "fixed_m"]
    agg = mean_sem(c, ["n", "eta"], ["S1", "S2"]).drop(columns="count")
    agg["ratio"], agg["ratio_sem"] = ratio_with_error(agg["S2"], agg["S2_sem"], agg["S1"], agg["S1_sem"])
    write_table(ctx.path("data", "nz_ring_ratio.csv"), agg)
    return {"threshold": thr, "threshold_fixed_eta": fixed_eta,
            "spanning": _walled_spanning(res["samples"], n_boot=s.n_boot, seed=ctx.entropy % 2**32)}


def _walled_spanning(samples: pd.DataFrame, *, n_boot: int, seed: int) -> dict:
    """eta_c from the spanning probabilities of the walled single-pass sweeps (an estimator
    independent of S2/S1: :func:`tanglenet.spanning.spanning_threshold`), for spanning in one
    direction (mean over x, y, z) and in any direction (a sweep that never spanned, at small N,
    counts as spanning beyond its end: exact for the crossings well below eta = 3); ``{"error":
    ...}`` where it cannot be had."""
    out = {}
    for kind in ("one", "any"):
        try:
            out[kind] = spanning_threshold(samples, kind=kind, n_boot=n_boot, seed=seed, censored="beyond")
        except ValueError as exc:
            out[kind] = {"error": str(exc)}
    return out


def stage_nz_periodic(ctx: Context) -> dict:
    s = ctx.scale
    out = {}
    for i, model in enumerate(STUDY_MODELS):
        folder = ctx.out / "sweeps" / f"nz_periodic_{model}"
        spec = NZSpec(model=model, ns=s.periodic_ns, samples=s.periodic_samples, periodic=True,
                      densities=_grid(*PERIODIC_WINDOWS[model], 0.01))
        ent = stage_entropy(ctx.entropy, i)
        res = run_nz(spec, folder, seed=None if (folder / "manifest.json").exists() else ent, progress=ctx.progress)
        w = wrapping_threshold(res["samples"], kind="any", n_boot=s.n_boot, seed=ent % 2**32)
        wc = res["curves"][res["curves"]["ensemble"] == "poisson"]
        agg = mean_sem(wc, ["n", "eta"], ["wrap_any", "S1", "chi"]).drop(columns="count")
        write_table(ctx.path("data", f"nz_periodic_{model}.csv"), agg)
        out[model] = w
    return out


#: Smallest cluster size of the corrected tau fit (the correction term absorbs what lies above it).
TAU_S_MIN = 4


def stage_cluster_sizes(ctx: Context) -> dict:
    """n_s at the threshold: N = 4000 non-periodic at <k> ~ 2.1 (Fig. 3g) and a large periodic box for tau."""
    s = ctx.scale
    broad = pd.read_csv(ctx.out / "data" / "ring_broad_summary.csv").sort_values("mean_degree")
    eta_fig = interpolate(2.1, broad["mean_degree"], broad["eta"])
    eta_c, eta_c_err, eta_c_source = _measuring_threshold(ctx)
    out = {"eta_fig3g": eta_fig, "eta_tau": float(eta_c), "eta_tau_err": float(eta_c_err),
           "eta_tau_source": eta_c_source}
    jobs = [("fig3g", s.ns_n, eta_fig, False, s.ns_samples), ("tau", s.tau_n, float(eta_c), True, s.tau_samples)]
    for j, (name, n, eta, periodic, reps) in enumerate(jobs):
        path = ctx.path("data", f"cluster_sizes_{name}.npz")
        if path.exists():
            d = np.load(path)
            if not (int(d["n"]) == int(n) and np.isclose(float(d["eta"]), float(eta)) and
                    len(d["offsets"]) - 1 == reps):
                d = None  # written for another threshold or size: recompute
        else:
            d = None
        if d is not None:
            sizes = list(np.split(d["sizes"], d["offsets"][1:-1]))
            k_mean = float(d["mean_degree"])
        else:
            sizes, ks = [], []
            bar = _tqdm(ctx, reps, f"n_s {name}")
            for r in range(reps):
                smp = sample("ring", int(n), float(eta), periodic=periodic,
                             rng=np.random.SeedSequence(ctx.entropy, spawn_key=(j, r)))
                sizes.append(np.sort(smp.sizes)[::-1])
                ks.append(smp.summary.mean_degree)
                bar.update(1)
            bar.close()
            k_mean = float(np.mean(ks))
            offsets = np.concatenate([[0], np.cumsum([len(a) for a in sizes])])
            write_npz(path, sizes=np.concatenate(sizes), offsets=offsets, mean_degree=k_mean, n=n, eta=eta)
        allsz = np.concatenate(sizes)
        counts = np.bincount(allsz)
        svals = np.nonzero(counts)[0]
        out[name] = {"n": int(n), "eta": float(eta), "periodic": periodic, "samples": len(sizes),
                     "mean_degree": k_mean, "s": svals.tolist(), "n_s": (counts[svals] / (n * len(sizes))).tolist()}
        if name == "tau":
            s_min = 10
            s_max = max(int(0.05 * n ** (2.52 / 3)), s_min + 10)
            # two windows: small s (precise, biased by corrections to scaling) and larger s
            for fkey, lo, hi in (("tau_fit_plain", s_min, s_max),
                                 ("tau_fit_large_s", 50, max(int(0.1 * n ** (2.52 / 3)), 60))):
                try:
                    tf = fit_cluster_exponent(sizes, s_min=lo, s_max=hi)
                    out[fkey] = {"tau": tf.tau, "stderr": tf.stderr, "s_min": tf.s_min, "s_max": tf.s_max,
                                 "num_clusters": tf.num_clusters}
                except ValueError as exc:
                    out[fkey] = {"tau": np.nan, "stderr": np.nan, "s_min": lo, "s_max": hi, "error": str(exc)}
            # the headline: n_s ~ s^-tau (1 + b s^-Omega) with Omega of 3D percolation (Lorenz & Ziff 1998)
            try:
                tc = fit_tau_corrected(sizes, s_min=TAU_S_MIN, s_max=s_max, omega=value("lit.Omega_s"))
                out["tau_fit"] = {**tc, "stderr": tc["tau_err"]}
            except ValueError as exc:
                out["tau_fit"] = {"tau": np.nan, "stderr": np.nan, "s_min": TAU_S_MIN, "s_max": s_max,
                                  "error": str(exc)}
    return out


def _split_largest(smp) -> tuple[np.ndarray, np.ndarray]:
    """Eigenvalues of the largest cluster and of the rest of the network (the spectrum of a
    block-diagonal adjacency matrix is the union of its blocks'), so the giant is diagonalised once."""
    big = adjacency_eigenvalues(smp.n, smp.edges, part="largest")
    in_big = smp.labels == smp.labels[np.argmax(np.bincount(smp.labels))]
    keep = ~in_big
    if not keep.any():
        return big, np.zeros(0)
    index = np.cumsum(keep) - 1
    e = smp.edges[keep[smp.edges[:, 0]] & keep[smp.edges[:, 1]]]
    rest = adjacency_eigenvalues(int(keep.sum()), index[e], part="all")
    return big, rest


SPECTRUM_BINS = 0.2 * (np.arange(-101, 103) - 0.5)
"""Common eigenvalue bins: width 0.2, centred on multiples of 0.2, |lambda| <= 20 (ED Fig. 9)."""


def _spectrum_sample(model: str, n: int, eta: float, entropy: int, key: tuple) -> tuple:
    """One sample's unit-area P(lambda) of the whole network and of its largest cluster, and its <k>."""
    smp = sample(model, int(n), float(eta), rng=np.random.SeedSequence(entropy, spawn_key=key))
    big, rest = _split_largest(smp)
    return (key, spectral_density(np.concatenate([big, rest]), bins=SPECTRUM_BINS).density,
            spectral_density(big, bins=SPECTRUM_BINS).density, smp.summary.mean_degree)


def _spectra_pool(workers: int):
    """Spawned workers with single-threaded BLAS: a dense eigvalsh with threads on a busy machine is
    ~10x slower than one thread; the environment is set before the workers import numpy."""
    import concurrent.futures as cf
    import multiprocessing as mp

    saved = {k: os.environ.get(k) for k in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")}
    for k in saved:
        os.environ[k] = "1"
    try:
        pool = cf.ProcessPoolExecutor(max_workers=max(1, workers), mp_context=mp.get_context("spawn"))
        pool.submit(int, 0).result()  # start the workers while the environment is set
    finally:
        for k, v in saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v
    return pool


def stage_spectra(ctx: Context) -> dict:
    """Adjacency spectra (all clusters and the largest) of ring, sphere and ER at given <k>."""
    s = ctx.scale
    curves = {m: pd.read_csv(ctx.out / "data" / f"{m}_broad_summary.csv") for m in ("ring", "sphere")}
    curves["sphere"] = curves["sphere"][~curves["sphere"]["periodic"].astype(bool)]
    out, jobs = {}, {}
    for i, model in enumerate(("ring", "sphere", "er")):
        for j, k in enumerate(s.spectra_degrees):
            key = f"{model}_{k:g}"
            path = ctx.path("data", "spectra", f"{key}.npz")
            if path.exists():
                d = np.load(path)
                out[key] = {"model": model, "target_mean_degree": k, "eta": float(d["eta"]),
                            "mean_degree": float(d["mean_degree"]), "samples": int(d["samples"])}
                continue
            if model == "er":
                eta = k
            else:
                c = curves[model].sort_values("mean_degree")
                eta = interpolate(k, c["mean_degree"], c["eta"])
                if not np.isfinite(eta):  # outside the broad grid: <k> ~ eta
                    eta = k
            jobs[key] = (model, k, float(eta), [(i, j, r) for r in range(s.spectra_samples)])
    if jobs:
        pool = _spectra_pool(ctx.workers) if s.spectra_n >= 1000 else None
        try:
            bar = _tqdm(ctx, sum(len(v[3]) for v in jobs.values()), "spectra")
            for key, (model, k, eta, keys) in jobs.items():
                args = [(model, s.spectra_n, eta, ctx.entropy, kk) for kk in keys]
                if pool is None:
                    res = [_spectrum_sample(*a) for a in args]
                else:
                    res = list(pool.map(_spectrum_sample, *zip(*args)))
                bar.update(len(res))
                res.sort(key=lambda t: t[0])
                dens_all = np.mean([t[1] for t in res], axis=0)
                dens_big = np.mean([t[2] for t in res], axis=0)
                # standard errors per bin over the samples (NaN for one sample): the figures' bands
                sem = (lambda a: np.std(a, axis=0, ddof=1) / np.sqrt(len(a)) if len(a) > 1
                       else np.full(np.shape(a)[1:], np.nan))
                kmean = float(np.mean([t[3] for t in res]))
                path = ctx.path("data", "spectra", f"{key}.npz")
                write_npz(path, bins=SPECTRUM_BINS, all=dens_all, largest=dens_big, eta=eta, mean_degree=kmean,
                          samples=len(res), all_sem=sem(np.array([t[1] for t in res])),
                          largest_sem=sem(np.array([t[2] for t in res])))
                out[key] = {"model": model, "target_mean_degree": k, "eta": eta, "mean_degree": kmean,
                            "samples": len(res)}
            bar.close()
        finally:
            if pool is not None:
                pool.shutdown()
    return out


def stage_network(ctx: Context) -> dict:
    n = ctx.scale.drawing_n
    smp = sample("ring", n, 3.0, rng=np.random.SeedSequence(ctx.entropy))
    write_table(ctx.path("data", "network_edges.csv"), pd.DataFrame(smp.edges, columns=["i", "j"]))
    return {"n": n, "eta": 3.0, "mean_degree": smp.summary.mean_degree, "S1": smp.summary.S1}


def stage_collapse(ctx: Context) -> dict:
    """Collapse quality with the paper's exponents and eta_c; exponents fitted from the collapse."""
    summ = pd.read_csv(ctx.out / "data" / "ring_fss_summary.csv")
    # the most precise threshold of this run (smallest uncertainty) among its estimates
    cands = [_periodic_ring_threshold(ctx)]
    for stage in ("nz_ring", "ring_fss"):
        t = ctx.results.get(stage, {}).get("threshold", {})
        for label, d in (("largest pair", t), ("mean of pairs", t.get("mean_of_pairs", {}))):
            e, de = d.get("eta_c", np.nan), d.get("eta_c_err", np.nan)
            if e is not None and de is not None and np.isfinite(e) and np.isfinite(de):
                cands.append((float(e), float(de), f"S2/S1 {stage} ({label})"))
    cands = [c for c in cands if np.isfinite(c[0])]
    eta_c, eta_c_err, source = min(cands, key=lambda c: c[1]) if cands else (PAPER_ETA_C_RING, np.nan, "paper (no estimate)")
    paper = dict(PAPER_EXPONENTS)
    out = {"eta_c_used": float(eta_c), "eta_c_used_err": eta_c_err, "eta_c_source": source,
           "paper_exponents": paper}
    for q in ("S1", "S2", "chi"):
        c = collapse(summ, q, eta_c=eta_c, **paper)
        out[f"quality_{q}"] = {"quality": c["quality"], "terms": c["terms"], "xrange": c["xrange"]}
    fits = {"fit_beta": ("S1", "beta", {"nu_bar": EXPONENTS_3D["nu_bar"], "fit": ("exponent",)}),
            "fit_gamma": ("chi", "gamma", {"nu_bar": EXPONENTS_3D["nu_bar"], "fit": ("exponent",)}),
            "fit_nu_bar": ("chi", "nu_bar", {"gamma": EXPONENTS_3D["gamma"], "fit": ("nu_bar",)})}
    for key, (q, name, kw) in fits.items():
        f = fit_collapse_systematics(summ, q, name, eta_c=eta_c, eta_c_err=eta_c_err, **kw)
        out[key] = f
        # the collapse quality with the fitted exponent next to the paper's
        out[f"quality_fitted_{q}_{name}"] = {"quality": f.get("quality"), "terms": f.get("terms"),
                                             name: f[name]}
    me, mde, msrc = _measuring_threshold(ctx)
    out["periodic_fss"] = {**_periodic_fss(ctx.out / "data" / "nz_periodic_ring.csv", me, mde), "eta_c_source": msrc}
    return out


def _periodic_fss(path: Path, eta_c: float, eta_c_err: float, nu_bar: float = EXPONENTS_3D["nu_bar"]) -> dict:
    r"""beta and gamma from periodic single-pass sweeps at eta_c (no walls):
    :math:`S_1(\eta_c) \propto N^{-\beta/\bar\nu}`, :math:`\chi(\eta_c) \propto N^{\gamma/\bar\nu}`,
    weighted least squares in log-log with :math:`\bar\nu = 3\nu` (3D percolation); the error adds
    (in quadrature) the shift of the slope when eta_c moves by its error."""
    if not path.exists():
        return {}
    d = pd.read_csv(path)

    def slope(ec, q):
        xs, ys, es = [], [], []
        for n, g in d.groupby("n"):
            g = g.sort_values("eta")
            y = float(np.interp(ec, g["eta"], g[q]))
            e = float(np.interp(ec, g["eta"], g[f"{q}_sem"]))
            if y > 0 and e > 0:
                xs.append(np.log(n))
                ys.append(np.log(y))
                es.append(e / y)
        if len(xs) < 3:
            return np.nan, np.nan, np.nan
        xs, ys, es = map(np.asarray, (xs, ys, es))
        fit = weighted_least_squares(np.column_stack([np.ones_like(xs), xs]), ys, es)
        return float(fit.params[1]), float(np.sqrt(fit.cov[1, 1])), fit.chi2

    out = {"eta_c": eta_c, "nu_bar": nu_bar, "sizes": sorted(int(n) for n in d["n"].unique())}
    for q, name, sign in (("S1", "beta", -1.0), ("chi", "gamma", 1.0)):
        k, ke, chi2 = slope(eta_c, q)
        shift = np.nan
        if np.isfinite(eta_c_err):
            lo, hi = slope(eta_c - eta_c_err, q)[0], slope(eta_c + eta_c_err, q)[0]
            shift = abs(hi - lo) / 2
        err = float(np.hypot(ke, shift)) if np.isfinite(shift) else ke
        out[name] = sign * k * nu_bar
        out[f"{name}_err"] = err * nu_bar
        out[f"{name}_err_stat"] = ke * nu_bar
        out[f"{name}_chi2"] = chi2
    return out


def stage_dem(ctx: Context) -> dict:
    """The DEM study (:func:`tanglenet.study.dem.reproduce_stage` into ``out/dem``) when LAMMPS is
    installed with the packages it needs; otherwise says why not.  Its figure paths come back
    relative to ``out`` (``dem/figures/...``) for the report."""
    try:
        info = lammps_info(check_mpi=False)
    except Exception as exc:  # noqa: BLE001 - any failure to load LAMMPS means "not available"
        return {"available": False, "reason": f"LAMMPS not usable ({exc})"}
    if not info.get("ok"):
        return {"available": False, "reason": "LAMMPS lacks the GRANULAR/RIGID packages the DEM needs", "lammps": info}
    res = dict(dem_stage.reproduce_stage(ctx.out / "dem", scale=ctx.scale.name, seed=ctx.entropy, jobs=ctx.workers))
    # figure paths relative to the run folder, as the report expects them
    res["figures"] = {k: f"dem/{v}" for k, v in res.get("figures", {}).items()}
    return {"available": True, **res}


def stage_dem_shipped(ctx: Context) -> dict:
    """The DEM panels drawn from the paper-scale runs shipped with the package
    (:func:`tanglenet.study.dem.shipped_stage` into ``out/dem``; no LAMMPS needed).  The full scale
    recomputes its DEM runs instead (the ``dem`` stage) and skips this one."""
    if ctx.scale.name == "full":
        return {"available": False, "reason": "the full scale recomputes the DEM runs (dem stage) instead of reading them"}
    res = dict(dem_stage.shipped_stage(ctx.out / "dem", seed=ctx.entropy))
    res["figures"] = {k: f"dem/{v}" for k, v in res.get("figures", {}).items()}
    return res


def stage_figures(ctx: Context) -> dict:
    formats = ("png",) if ctx.scale.name == "tiny" else ("png", "pdf")
    return {"figures": write_all_figures(ctx.out, ctx.results, formats=formats), "formats": list(formats)}


def stage_report(ctx: Context) -> dict:
    return write_report(ctx.out, ctx.results, scale=ctx.scale, root=ctx.root)


STAGES = (
    ("excluded_volume", stage_excluded_volume, 0.03),
    ("nz_periodic", stage_nz_periodic, 0.18),
    ("ring_fss", stage_ring_fss, 0.17),
    ("ring_broad", stage_ring_broad, 0.10),
    ("sphere_broad", stage_sphere_broad, 0.05),
    ("er_broad", stage_er_broad, 0.02),
    ("nz_ring", stage_nz_ring, 0.12),
    ("cluster_sizes", stage_cluster_sizes, 0.02),
    ("spectra", stage_spectra, 0.15),
    ("network", stage_network, 0.01),
    ("collapse", stage_collapse, 0.01),
    ("dem", stage_dem, 0.6),  # about 80 s of a quick run when LAMMPS is installed
    ("dem_shipped", stage_dem_shipped, 0.01),  # figures from the shipped tables, seconds
    ("figures", stage_figures, 0.14),
    ("report", stage_report, 0.01),
)
"""(name, function, rough share of the run time) in execution order."""


def load_stage(out, name: str) -> dict | None:
    p = Path(out) / "stages" / f"{name}.json"
    return read_json(p) if p.exists() else None


def _cpu_seconds() -> float:
    """CPU seconds of this process (all its threads) and of its finished, waited-for children (the
    sweep and spectra pools, the DEM workers: each pool is shut down within its stage)."""
    t = os.times()
    return t.user + t.system + t.children_user + t.children_system


def _fmt_time(sec: float) -> str:
    sec = max(0, int(round(sec)))
    return f"{sec // 60}m{sec % 60:02d}s" if sec >= 60 else f"{sec}s"


def run_reproduce(out, *, scale: str | Scale = "quick", workers: int | None = None, seed: int | None = None,
                  progress: bool = True, stages=None, redo=()) -> dict:
    """Run (or resume) the study into ``out``; returns ``{stage: result}``.

    A stage that raises is recorded as ``{"failed": True, "error": ...}`` (and in
    ``stages/<name>.failed.json``); the later stages and the report still run, marking what
    depends on it as not available, and a rerun retries it.

    ``scale``: ``tiny``, ``quick``, ``full`` or a :class:`Scale`.  ``stages``: names to run (default
    all; a stage's inputs must exist).  ``redo``: names to recompute even if finished (e.g.
    ``figures``, ``report``).  A folder holds one scale and one root entropy; a rerun with another
    scale or seed is refused.
    """
    out = Path(out)
    if isinstance(scale, str) and scale not in SCALES:
        raise ValueError(f"unknown scale {scale!r}; choose one of {', '.join(SCALES)}")
    sc = SCALES[scale] if isinstance(scale, str) else scale
    chosen = [s[0] for s in STAGES] if stages is None else list(stages)
    unknown = (set(chosen) | set(redo)) - {s[0] for s in STAGES}
    if unknown:
        raise ValueError(f"unknown stage(s) {', '.join(sorted(unknown))}; the stages are "
                         f"{', '.join(s[0] for s in STAGES)}")
    man = check_output_folder(out, "tanglenet.reproduce", force_option=None)
    if man is not None:
        if man["params"].get("scale") != sc.name:
            raise ValueError(f"{out} holds a {man['params'].get('scale')!r} run, not {sc.name!r}; use another --out")
        root = int(man["entropy"])
        if seed is not None and int(seed) != root:
            raise ValueError(f"{out} was run with seed {root}, not {seed}; use another --out")
    else:
        root = resolve_entropy(seed)
        out.mkdir(parents=True, exist_ok=True)
        write_manifest(out, {"scale": sc.name, "scale_params": asdict(sc)}, root, kind="tanglenet.reproduce",
                       stage_entropies={name: str(stage_entropy(root, STAGE_IDS[name])) for name, _, _ in STAGES})
    if workers is None:
        workers = os.cpu_count() or 1
    ctx = Context(out=out, scale=sc, root=root, workers=int(workers), progress=progress)
    # the seed first, always (also with progress off): a run that is stopped can be rerun exactly
    sys.stderr.write(f"tanglenet reproduce: scale {sc.name}, seed (root entropy) {root}"
                     f"{' (resumed)' if man is not None else ''}, {ctx.workers} worker(s), into {out}; "
                     f"rerun the same with --seed {root}\n")
    sys.stderr.flush()
    t_start = time.monotonic()
    total_share = sum(w for name, _, w in STAGES if name in chosen) or 1.0
    done_share = 0.0
    failed: list[str] = []
    for i, (name, fn, share) in enumerate(STAGES):
        ctx.index = STAGE_IDS[name]
        prev = load_stage(out, name)
        if prev is not None and name not in redo:
            ctx.results[name] = prev
            if name in chosen:
                done_share += share
            continue
        if name not in chosen:
            continue
        ctx.log(f"[{i + 1}/{len(STAGES)}] {name} ...")
        t0, c0 = time.monotonic(), _cpu_seconds()
        try:
            res = jsonable(fn(ctx))
        except Exception as exc:  # degrade: later stages and the report go on, a rerun retries this one
            msg = f"{type(exc).__name__}: {exc}"
            ctx.log(f"[{i + 1}/{len(STAGES)}] {name} FAILED ({msg}); the report marks what depends on it "
                    "as not available")
            ctx.results[name] = {"failed": True, "error": msg}
            write_json(out / "stages" / f"{name}.failed.json", {"error": msg})
            (out / "stages" / f"{name}.json").unlink(missing_ok=True)  # not finished: a rerun retries it
            failed.append(name)
            continue
        res["seconds"] = time.monotonic() - t0
        res["cpu_seconds"] = _cpu_seconds() - c0
        res["load_average"] = list(os.getloadavg()) if hasattr(os, "getloadavg") else None
        write_json(out / "stages" / f"{name}.json", res)
        (out / "stages" / f"{name}.failed.json").unlink(missing_ok=True)
        ctx.results[name] = res
        done_share += share
        el = time.monotonic() - t_start
        left = el * (total_share - done_share) / done_share if done_share > 0 else float("nan")
        ctx.log(f"[{i + 1}/{len(STAGES)}] {name} done in {_fmt_time(res['seconds'])} "
                f"({res['cpu_seconds']:.0f} s CPU); elapsed {_fmt_time(el)}, "
                f"about {_fmt_time(left) if np.isfinite(left) else '?'} left")
    if failed:
        ctx.log(f"stages that failed (rerun to retry them): {', '.join(failed)}")
    return ctx.results
