"""The quick-scale estimators of issue 16: fitted S2/S1 crossings, the Birge-scaled mean of pairs and
the cluster-size exponent with a correction to scaling, on synthetic data with known answers."""

import numpy as np
import pandas as pd
import pytest

from tanglenet.fss import combine_pairs, fit_tau_corrected, ratio_threshold

ETA_C = 2.0


def _noisy_trials(seed=0, trials=30, noise=0.3, step=0.02):
    """S2/S1 crossing exactly at eta_c = 2 for every N, noise so large that the raw ratio curves of
    neighbouring N cross many times inside the window."""
    g = np.random.default_rng(seed)
    rows = []
    for n in (500, 2000, 8000):
        for eta in np.round(np.arange(1.7, 2.3001, step), 10):
            x = (eta - ETA_C) * n ** (1 / 2.6)
            ratio = 0.5 * (1 - np.tanh(x)) + 0.05
            for r in range(trials):
                e1, e2 = 1 + noise * g.standard_normal(2)
                rows.append({"model": "ring", "periodic": False, "n": n, "eta": eta, "trial": r,
                             "S1": 0.2 * max(e1, 0.05), "S2": 0.2 * ratio * max(e2, 0.05)})
    return pd.DataFrame(rows)


def test_fitted_crossing_is_unbiased_and_its_error_calibrated():
    """Over 12 seeds of very noisy curves, the fitted crossing of the largest pair lies within its
    1-sigma bootstrap error in 5..12 cases (68 % -> 8.2 expected; binomial 2-sigma band 5..11, widened
    by one for the error of the error), and the mean over seeds within 0.02 of 2."""
    hits, vals = 0, []
    for seed in range(12):
        r = ratio_threshold(_noisy_trials(seed), n_boot=60, seed=seed, window=(1.85, 2.15), fit_degree=3)
        vals.append(r["eta_c"])
        hits += abs(r["eta_c"] - ETA_C) <= r["eta_c_err"]
        assert r["fit_degree"] == 3 and np.isfinite(r["mean_of_pairs"]["eta_c"])
    assert 5 <= hits <= 12, hits
    assert abs(np.mean(vals) - ETA_C) < 0.02


def test_combine_pairs_birge_scaling():
    """Consistent pairs keep the statistical error; scattered pairs inflate it by sqrt(chi2/dof)."""
    ok = combine_pairs([2.0, 2.001, 1.999], [0.01, 0.01, 0.01])
    assert ok["birge"] == 1.0 and ok["eta_c_err"] == pytest.approx(0.01 / np.sqrt(3))
    bad = combine_pairs([2.0, 2.1, 1.9], [0.01, 0.01, 0.01])
    assert bad["birge"] == pytest.approx(10.0) and bad["eta_c_err"] == pytest.approx(0.1 / np.sqrt(3))
    assert np.isnan(combine_pairs([np.nan], [0.1])["eta_c"])


def test_tau_with_correction_removes_the_small_s_bias():
    """Draws from s^-2.5 (1 - 0.6 s^-1): the plain power law on s >= 2 is biased by > 3 sigma, the
    corrected fit recovers 2.5 within 3 sigma and the amplitude b within 3 sigma."""
    s = np.arange(2, 3001)
    p = s ** -2.5 * (1 - 0.6 / s)
    p /= p.sum()
    draws = np.random.default_rng(4).choice(s, size=300_000, p=p)
    f = fit_tau_corrected(draws, s_min=2, omega=1.0, exclude_largest=False)
    assert abs(f["tau"] - 2.5) < 3 * f["tau_err"]
    assert abs(f["b"] + 0.6) < 3 * f["b_err"]
    assert abs(f["tau_plain"] - 2.5) > 3 * f["tau_plain_err"]
    with pytest.raises(ValueError, match="distinct"):
        fit_tau_corrected(np.array([5, 5, 6]), s_min=5, exclude_largest=False)
