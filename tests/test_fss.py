"""Finite-size scaling on synthetic data with known answers, excluded volumes, eta(<k>) fits."""

import re

import numpy as np
import pandas as pd
import pytest

from tanglenet.fss import (EXPONENTS_3D, collapse, collapse_quality, curve_crossings, effective_density,
                           excluded_volume_mc, extrapolate, fit_collapse, fit_density_vs_degree, mean_degree_at,
                           ratio_threshold, scaled, wrapping_threshold)

ETA_C, NU_BAR, BETA = 2.0, EXPONENTS_3D["nu_bar"], EXPONENTS_3D["beta"]


def _synthetic_trials(seed=0, trials=60, noise=0.05, step=0.02):
    """Trials obeying Eq. 3 exactly (S1 = N^-b/nub f(x), S2/S1 = g(x)) with multiplicative noise."""
    g = np.random.default_rng(seed)
    rows = []
    for n in (500, 2000, 8000):
        for eta in np.round(np.arange(1.8, 2.2001, step), 10):
            x = (eta - ETA_C) * n ** (1 / NU_BAR)
            s1 = n ** (-BETA / NU_BAR) * (1 + np.tanh(x))
            ratio = 0.5 * (1 - np.tanh(x)) + 0.05
            for r in range(trials):
                e1, e2 = 1 + noise * g.standard_normal(2)
                rows.append({"model": "ring", "periodic": False, "n": n, "eta": eta, "trial": r, "S1": s1 * e1,
                             "S2": s1 * ratio * e2})
    return pd.DataFrame(rows)


def test_curve_crossings_of_lines():
    x = np.linspace(0, 1, 11)
    np.testing.assert_allclose(curve_crossings(x, x, 1 - x), [0.5])
    assert curve_crossings(x, x, x + 1).size == 0


def test_ratio_threshold_recovers_known_crossing():
    """Synthetic S2/S1 curves cross exactly at eta_c = 2; estimate within 3 bootstrap sigma (and 0.01)."""
    t = _synthetic_trials()
    r = ratio_threshold(t, n_boot=100, seed=1)
    assert abs(r["eta_c"] - ETA_C) < max(3 * r["eta_c_err"], 1e-3) and r["eta_c_err"] < 0.01
    assert len(r["pairs"]) == 2 and r["pairs"][0]["eta_cross_err"] > 0
    with pytest.raises(ValueError, match="no column"):
        ratio_threshold(t.drop(columns="S2"))


def test_collapse_quality_good_and_bad():
    """Exact FSS data collapse with S ~ 1 (noise-level); a wrong eta_c gives S >> 1; the fit finds eta_c."""
    t = _synthetic_trials(trials=20, noise=0.1, step=0.005)
    g = t.groupby(["n", "eta"])
    summ = g["S1"].mean().to_frame()
    summ["S1_sem"] = g["S1"].sem()
    summ = summ.reset_index()
    good = collapse(summ, "S1", eta_c=ETA_C, beta=BETA, nu_bar=NU_BAR)
    bad = collapse(summ, "S1", eta_c=ETA_C + 0.03, beta=BETA, nu_bar=NU_BAR)
    assert good["quality"] < 2.5 and bad["quality"] > 10 * good["quality"]
    fit = fit_collapse(summ, "S1", eta_c=ETA_C + 0.01, beta=BETA, nu_bar=NU_BAR * 1.1)
    assert abs(fit["eta_c"] - ETA_C) < max(4 * fit["eta_c_err"], 0.003)
    assert abs(fit["nu_bar"] - NU_BAR) < max(4 * fit["nu_bar_err"], 0.15)
    pts = scaled(summ, "S1", eta_c=ETA_C, beta=BETA, nu_bar=NU_BAR)
    assert set(pts.columns) == {"n", "x", "y", "dy"}
    with pytest.raises(ValueError, match="needs beta"):
        scaled(summ, "S1", eta_c=2.0, nu_bar=2.6)
    s, k = collapse_quality(pts.assign(dy=0.0))
    assert k == 0 or np.isnan(s) or s >= 0


def test_wrapping_threshold_on_synthetic_thresholds():
    """Per-sweep wrapping densities ~ Normal(eta_c + a L^(-1/nu), w L^(-1/nu)): both estimators find eta_c."""
    g = np.random.default_rng(3)
    rows = []
    eta_c, vex = 2.0, 1.0
    for size, n in enumerate((10_000, 40_000, 160_000, 640_000)):
        vol = n * vex / 3.0
        L = vol ** (1 / 3)
        for s in range(150):
            eta_w = eta_c + 0.3 * L ** (-1 / 0.876) + 0.5 * L ** (-1 / 0.876) * g.standard_normal()
            m = int(eta_w * vol / vex)
            rows.append({"size": size, "sample": s, "n": n, "volume": vol, "excluded_volume": vex,
                         "first_wrap_any": m, "first_wrap_x": m, "first_wrap_y": m, "first_wrap_z": m,
                         "first_wrap_all": m})
    r = wrapping_threshold(pd.DataFrame(rows), kind="any", n_boot=20)
    assert abs(r["mean"]["eta_c"] - eta_c) < 4 * r["mean"]["eta_c_err"] + 1e-3
    assert abs(r["crossing"]["largest_pair"]["eta_cross"] - eta_c) < 0.02


def test_extrapolate_exact_line():
    L = np.array([10.0, 20.0, 40.0, 80.0])
    y = 2.0 + 0.5 * L ** -1.2
    r = extrapolate(L, y, np.full(4, 1e-4), exponent=1.2)
    assert r["eta_c"] == pytest.approx(2.0, abs=1e-9) and r["amplitude"] == pytest.approx(0.5, rel=1e-6)
    rf = extrapolate(L, y, np.full(4, 1e-4), exponent=1.0, free_exponent=True)
    assert rf["exponent"] == pytest.approx(1.2, rel=1e-3)


def test_density_vs_degree_fit_and_inverse():
    k = np.linspace(0.5, 4, 15)
    eta = 1.02 * k + 0.08 * k**1.7
    summ = pd.DataFrame({"n": 4000, "eta": eta, "mean_degree": k})
    fits = fit_density_vs_degree(summ)
    p = fits[4000]
    assert (p["p1"], p["p2"], p["p3"]) == pytest.approx((1.02, 0.08, 1.7), rel=1e-4)
    np.testing.assert_allclose(effective_density(k, 4000, fits), eta, rtol=1e-6)
    np.testing.assert_allclose(mean_degree_at(eta, 4000, fits), k, rtol=1e-6)
    # interpolation in log N between two fitted sizes
    fits2 = {1000: {**p, "p1": 1.1}, 4000: p}
    mid = effective_density(2.0, 2000, fits2)
    assert effective_density(2.0, 4000, fits2) < mid < effective_density(2.0, 1000, fits2)


@pytest.mark.parametrize("density, fits, needle", [
    (1.5, {}, "no eta(<k>) fits given: <k> at eta = 1.5, N = 500"),          # used to be NaN, silently
    (1.5, {500: {}}, "fit of N = 500 has no finite p1, p2, p3"),
    (1.5, {500: {"p1": np.nan, "p2": 0.1, "p3": 1.5}}, "no finite p1 (got {'p1': nan})"),
    (float("nan"), {500: {"p1": 1.0, "p2": 0.1, "p3": 1.5}}, "density must be finite, got nan"),
    (-2.0, {500: {"p1": 1.0, "p2": 0.1, "p3": 1.5}}, "gives eta_eff = -2.0 at N = 500"),  # below eta_eff(0)
    ([1.1, -2.0], {500: {"p1": 1.0, "p2": 0.1, "p3": 1.5}}, "gives eta_eff = -2.0"),  # one bad entry of many
])
def test_mean_degree_at_refuses_what_it_cannot_invert(density, fits, needle):
    with pytest.raises(ValueError, match=re.escape(needle)):
        mean_degree_at(density, 500, fits)


@pytest.mark.parametrize("model", ["ring", "sphere", "disk"])
def test_excluded_volume_monte_carlo(model):
    """MC v_ex within 4 standard errors of the exact pi/3, 4 pi/3, pi^2/8 (D = 1), 2e5 pairs."""
    r = excluded_volume_mc(model, samples=200_000, rng=7)
    assert abs(r["excluded_volume"] - r["exact"]) < 4 * r["error"]
    with pytest.raises(ValueError, match="unknown"):
        excluded_volume_mc("er")
