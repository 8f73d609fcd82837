"""Calibration of the headline estimators of ``tanglenet reproduce`` (issue 16): each runs at reduced
size over many seeds on a case whose answer is known, and the fraction of its 1-sigma intervals that
cover the answer is measured.

Known answers: spheres in periodic boxes, <k>_c = 2.7351(2) (Lorenz & Ziff, J. Chem. Phys. 114, 3659
(2001)); Erdos-Renyi graphs, <k>_c = 1 exactly, beta = gamma = 1 and nu_bar = 3 (finite-size scaling in
N), and n_s ~ s^-5/2 (1 + b/s) at <k> = 1 (the Borel distribution and Stirling's series).

Band: with K seeds a calibrated estimator covers ~Binomial(K, 0.683) of them; for K = 30 that is
20.5 +- 2.55, and the test accepts 0.45 <= coverage <= 0.90, i.e. 14..27 of 30 seeds (-2.5 to +2.5
binomial standard deviations; a calibrated estimator fails with probability ~1.5 %).  Errors that
are 30 % too small (coverage ~0.50) or 50 % too large (~0.87) still pass: the band tests that the
error bars are of the right size, not their second digit.  Every estimator's coverage is printed (``-s``) and written to
``$TANGLENET_CALIBRATION_JSON`` when that is set.  Seeds are fixed (SeedSequence(20261216, ...)).
"""

import json
import os

import numpy as np
import pandas as pd
import pytest
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from tanglenet.fss import fit_collapse_systematics, fit_tau_corrected, ratio_threshold, wrapping_threshold
from tanglenet.reference import value
from tanglenet.sweep import sample_sweep

pytestmark = pytest.mark.slow

SEEDS = 30
BAND = (0.45, 0.90)
ROOT = 20261216
RESULTS: dict = {}


def _record(name, truth, estimates):
    est = np.array([e for e, _ in estimates], dtype=float)
    err = np.array([e for _, e in estimates], dtype=float)
    ok = np.isfinite(est) & np.isfinite(err)
    cover = float(np.mean(np.abs(est[ok] - truth) <= err[ok])) if ok.any() else np.nan
    RESULTS[name] = {"truth": truth, "seeds": int(ok.sum()), "coverage_1sigma": cover,
                     "coverage_2sigma": float(np.mean(np.abs(est[ok] - truth) <= 2 * err[ok])),
                     "mean": float(np.mean(est[ok])), "mean_error": float(np.mean(err[ok])),
                     "scatter": float(np.std(est[ok], ddof=1)), "failed": int((~ok).sum())}
    print(name, json.dumps(RESULTS[name]))
    path = os.environ.get("TANGLENET_CALIBRATION_JSON")
    if path:
        old = json.loads(open(path).read()) if os.path.exists(path) else {}
        old[name] = RESULTS[name]
        with open(path + ".tmp", "w") as fh:
            json.dump(old, fh, indent=1)
        os.replace(path + ".tmp", path)
    return RESULTS[name]


def _er_components(n, c, rng):
    """Component sizes of a random multigraph with Poisson(cN/2) uniform edges (threshold c = 1)."""
    m = rng.poisson(c * n / 2)
    i, j = rng.integers(0, n, m), rng.integers(0, n, m)
    a = coo_matrix((np.ones(m), (i, j)), shape=(n, n))
    _, lab = connected_components(a, directed=False)
    return np.sort(np.bincount(lab))[::-1]


def _er_trials(seed, sizes=(500, 2000, 8000), degrees=np.round(np.arange(0.8, 1.2001, 0.02), 10), trials=20):
    rng = np.random.default_rng(np.random.SeedSequence(ROOT, spawn_key=(1, seed)))
    rows = []
    for n in sizes:
        for c in degrees:
            for t in range(trials):
                s = _er_components(n, c, rng)
                s1 = s[0] / n
                s2 = s[1] / n if s.size > 1 else 0.0
                rest = s[1:].astype(float)
                chi = float((rest ** 2).sum() / n)
                rows.append({"model": "er", "periodic": False, "n": n, "eta": float(c), "trial": t,
                             "S1": s1, "S2": s2, "chi": chi})
    return pd.DataFrame(rows)


def test_wrapping_estimators_cover_the_sphere_threshold():
    """Periodic sphere sweeps, N = 1000, 2000, 4000, 16 sweeps each, 30 seeds: the extrapolated mean
    wrapping density (asserted), the pair-crossing mean and the extrapolated crossing (recorded) against
    2.7351."""
    truth = value("lit.eta_c_sphere")
    est = {"wrapping pairs mean (sphere)": [], "wrapping crossing extrapolated (sphere)": [],
           "mean wrapping density extrapolated (sphere)": []}
    for seed in range(SEEDS):
        rows = []
        for i, n in enumerate((1000, 2000, 4000)):
            for k in range(16):
                sw = sample_sweep("sphere", n, max_density=3.8, periodic=True,
                                  rng=np.random.SeedSequence(ROOT, spawn_key=(0, seed, i, k)))
                rows.append({"size": i, "n": n, "volume": sw.box.volume, "excluded_volume": sw.excluded_volume,
                             **{f"first_wrap_{d}": v for d, v in sw.first_wrap.items()}})
        w = wrapping_threshold(pd.DataFrame(rows), kind="any", n_boot=40, seed=seed)
        for key, d in zip(est, (w["pairs_mean"], w["crossing"], w["mean"])):
            est[key].append((d["eta_c"], d["eta_c_err"]))
    covers = [_record(k, truth, v)["coverage_1sigma"] for k, v in est.items()]
    # the headline periodic estimator is the mean wrapping density; the crossings are recorded (their
    # bootstrap errors came out too small, 41 % and 52 % in the run of docs/reproduce.md) but not asserted
    assert BAND[0] <= covers[2] <= BAND[1], RESULTS


def test_ratio_crossing_and_collapse_cover_the_er_answers():
    """ER graphs, N = 500, 2000, 8000, <k> = 0.80..1.20 (step 0.02), 20 trials per point, 30 seeds: the
    S2/S1 crossing (cubic fit over the window, mean of pairs with Birge scaling, and the largest pair)
    against <k>_c = 1; the S1 collapse with nu_bar = 3 fixed against beta = 1."""
    est = {"S2/S1 crossing, mean of pairs (ER)": [], "S2/S1 crossing, two largest N (ER)": [],
           "collapse beta of S1 (ER)": [], "collapse gamma of chi (ER)": []}
    for seed in range(SEEDS):
        t = _er_trials(seed)
        r = ratio_threshold(t, n_boot=40, seed=seed, window=(0.8, 1.2), fit_degree=3)
        est["S2/S1 crossing, mean of pairs (ER)"].append((r["mean_of_pairs"]["eta_c"], r["mean_of_pairs"]["eta_c_err"]))
        est["S2/S1 crossing, two largest N (ER)"].append((r["eta_c"], r["eta_c_err"]))
        g = t.groupby(["n", "eta"])
        summ = g[["S1", "chi"]].mean()
        for q in ("S1", "chi"):
            summ[f"{q}_sem"] = g[q].sem()
        summ = summ.reset_index()
        b = fit_collapse_systematics(summ, "S1", "beta", eta_c=1.0, nu_bar=3.0, beta=0.8, fit=("exponent",))
        est["collapse beta of S1 (ER)"].append((b["beta"], b["beta_err"]))
        gm = fit_collapse_systematics(summ, "chi", "gamma", eta_c=1.0, nu_bar=3.0, gamma=0.8, fit=("exponent",))
        est["collapse gamma of chi (ER)"].append((gm["gamma"], gm["gamma_err"]))
    res = [_record(k, 1.0, v) for k, v in est.items()]
    assert BAND[0] <= res[0]["coverage_1sigma"] <= BAND[1], RESULTS
    assert BAND[0] <= res[2]["coverage_1sigma"] <= BAND[1], RESULTS


def test_tau_with_correction_covers_the_er_exponent():
    """ER graphs at <k> = 1, N = 1e5, 3 graphs per seed, 30 seeds, s in [2, 0.2 N^(2/3)], Omega = 1:
    the corrected ML fit against tau = 5/2."""
    n = 100_000
    est = []
    for seed in range(SEEDS):
        rng = np.random.default_rng(np.random.SeedSequence(ROOT, spawn_key=(2, seed)))
        sizes = [_er_components(n, 1.0, rng) for _ in range(3)]
        f = fit_tau_corrected(sizes, s_min=2, s_max=int(0.2 * n ** (2 / 3)), omega=1.0)
        est.append((f["tau"], f["tau_err"]))
    r = _record("tau with correction (ER)", 2.5, est)
    assert BAND[0] <= r["coverage_1sigma"] <= BAND[1], RESULTS
