"""Eq. 2 fits: exact recovery, recovery within the stated errors, pulls over seeds, bad input."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from tanglenet.experiment.evolution import average_series, fit_log_growth, fit_log_growth_table, log_growth
from tanglenet.experiment.simulated import DEFAULT_STAND_IN, example_path
from tanglenet.random import make_rng

TRUE = (0.5, 0.9, 2.0)  # k0, alpha, t0 (s): of the order of Extended Data Fig. 3a-c
TIMES = np.array([0.0, 0.5, 1.0, 2.0, 4.0, 8.0, 16.0, 32.0, 64.0, 128.0, 256.0])
SIGMA = 0.05


def noisy(seed: int, sigma: float = SIGMA, times=TIMES) -> np.ndarray:
    return log_growth(times, *TRUE) + sigma * make_rng(seed).standard_normal(times.size)


def test_noise_free_data_recovered_exactly():
    fit = fit_log_growth(TIMES, log_growth(TIMES, *TRUE))
    np.testing.assert_allclose(fit.params, TRUE, rtol=1e-7)
    assert fit.chi2 < 1e-20 and not fit.t0_at_bound


def test_recovery_within_stated_uncertainty_one_seed():
    fit = fit_log_growth(TIMES, noisy(2024), sigma=np.full(TIMES.size, SIGMA))
    pull = (fit.params - np.array(TRUE)) / fit.errors
    assert np.all(np.abs(pull) < 3.0), pull  # 3 sigma
    assert fit.dof == TIMES.size - 3 and 0 < fit.p_value < 1
    assert fit.errors[2] < 0.5 * TRUE[2]  # t0 is determined (relative error below 50 %)


def test_pulls_over_seeds_are_standard_normal():
    """50 seeds: the pulls (fit - true)/sigma of k0, alpha, t0 have mean 0 and spread 1.

    Tolerances: the mean of 50 unit-variance pulls has a standard error 0.14, allowed |mean| < 0.45
    (3.2 se); the sample standard deviation of 50 has se ~0.10, allowed within [0.7, 1.35] (the upper
    side is wider for the mildly non-Gaussian t0).  The reduced chi2 (8 dof) averages to 1 with se 0.07,
    allowed 1 +- 0.25.
    """
    pulls, red = [], []
    for seed in range(50):
        fit = fit_log_growth(TIMES, noisy(seed), sigma=np.full(TIMES.size, SIGMA))
        pulls.append((fit.params - np.array(TRUE)) / fit.errors)
        red.append(fit.reduced_chi2)
    pulls = np.array(pulls)
    assert np.all(np.abs(pulls.mean(axis=0)) < 0.45), pulls.mean(axis=0)
    assert np.all((pulls.std(axis=0, ddof=1) > 0.7) & (pulls.std(axis=0, ddof=1) < 1.35)), pulls.std(axis=0, ddof=1)
    assert abs(np.mean(red) - 1.0) < 0.25


def test_per_trial_unweighted_fit_uses_the_scatter():
    """Five trials per time, no sigma: errors from the residual scatter; recovery within 3 sigma and
    the error of alpha close to the weighted fit of the means (same information)."""
    rng = make_rng(7)
    t = np.repeat(TIMES, 5)
    y = log_growth(t, *TRUE) + 0.1 * rng.standard_normal(t.size)
    fit = fit_log_growth(t, y)
    assert fit.sigma is None and np.isnan(fit.p_value) and not fit.absolute_sigma
    assert np.all(np.abs((fit.params - np.array(TRUE)) / fit.errors) < 3.0)
    avg = average_series(t, y)
    fit_avg = fit_log_growth(avg["t"], avg["mean"], sigma=np.full(len(avg), 0.1 / np.sqrt(5)))
    assert fit.alpha_err == pytest.approx(fit_avg.alpha_err, rel=0.35)
    assert np.sqrt(fit.chi2 / fit.dof) == pytest.approx(0.1, rel=0.25)


def test_average_series():
    avg = average_series([0, 0, 1, 1, 1], [1.0, 3.0, 2.0, 2.0, 5.0])
    assert avg["t"].tolist() == [0.0, 1.0]
    assert avg["mean"].tolist() == [2.0, 3.0]
    assert avg["count"].tolist() == [2, 3]
    assert avg["sem"].iloc[0] == pytest.approx(np.sqrt(2.0) / np.sqrt(2))
    assert avg["sem"].iloc[1] == pytest.approx(np.sqrt(3.0) / np.sqrt(3))


def test_table_fit_recovers_the_simulated_example_stand_in():
    """The shipped example's `density` column is Eq. 2 evaluated exactly at the stand-in parameters."""
    df = pd.read_csv(example_path("mean_degree"))
    fits = fit_log_growth_table(df, value="density", average=False)
    assert [f.extra["theta_deg"] for f in fits] == sorted(DEFAULT_STAND_IN)
    for f in fits:
        np.testing.assert_allclose(f.params, DEFAULT_STAND_IN[f.extra["theta_deg"]], rtol=1e-6)
    # mean degree (weighted means): a finite fit with sensible errors; <k> < eta in a walled box
    for f in fit_log_growth_table(df, value="mean_degree"):
        assert f.sigma is not None and np.all(np.isfinite(f.errors)) and f.extra["trials"] == 30
        assert f.alpha < DEFAULT_STAND_IN[f.extra["theta_deg"]][1]


def test_any_observable_series_with_given_sigma():
    t = np.array([0.0, 1, 3, 10, 30, 100])
    y = log_growth(t, 0.1, 0.2, 5.0)
    df = pd.DataFrame({"t_s": t, "S1": y, "err": 0.01})
    (fit,) = fit_log_growth_table(df, value="S1", group=None, sigma="err")
    assert fit.observable == "S1" and fit.absolute_sigma
    np.testing.assert_allclose(fit.params, (0.1, 0.2, 5.0), rtol=1e-6)


def test_bad_input():
    with pytest.raises(ValueError, match="3 distinct times"):
        fit_log_growth([0, 1, 1, 0], [1, 2, 2, 1])
    with pytest.raises(ValueError, match="point 1: times must be >= 0"):
        fit_log_growth([0, -1, 2, 3], [1, 2, 3, 4])
    with pytest.raises(ValueError, match=r"point 2 \(t = 2\): sigma = 0.0 must be finite and > 0"):
        fit_log_growth([0, 1, 2, 3], [1, 2, 3, 4], sigma=[1, 1, 0, 1])
    with pytest.raises(ValueError, match="at least 4 points"):
        fit_log_growth([0, 1, 2], [1, 2, 3])
    df = pd.DataFrame({"t_s": [0, 1, 2, 3, 3], "theta_deg": 25, "mean_degree": [1, 2, 3, 4, 4.2]})
    with pytest.raises(ValueError, match=r"single trial.*--per-trial"):
        fit_log_growth_table(df)
    with pytest.raises(ValueError, match="no column 'k'"):
        fit_log_growth_table(df, value="k")


def test_undetermined_t0_is_flagged():
    """All data at t >> t0 (no t = 0 point): only k0 - alpha ln t0 is fixed, so t0 is not determined;
    linear data (t << t0): alpha and t0 run off together.  Both give t0_relative_error > 1, while
    alpha stays well determined in the first case."""
    t = np.array([10.0, 20, 40, 80])
    y = 1 + 0.5 * np.log(t) + 0.01 * make_rng(0).standard_normal(4)
    fit = fit_log_growth(t, y, sigma=np.full(4, 0.01))
    assert fit.t0_relative_error > 1 and abs(fit.alpha - 0.5) < 3 * fit.alpha_err
    lin = fit_log_growth(np.arange(6.0), 1 + 2 * np.arange(6.0) + 0.01 * make_rng(1).standard_normal(6))
    assert lin.t0_relative_error > 1
    good = fit_log_growth(TIMES, noisy(3), sigma=np.full(TIMES.size, SIGMA))
    assert good.t0_relative_error < 0.3


def test_convex_data_are_flagged_undetermined_not_fitted():
    """Three convex means (the shipped N = 1400, theta = 20 deg run before its t = 2 s snapshot): Eq. 2
    is concave, so t0 runs to its bound and alpha to ~4e5; ``undetermined`` says so.  A concave law
    with small errors is determined."""
    from tanglenet.experiment.evolution import fit_log_growth

    f = fit_log_growth([0.0, 0.5, 1.0], [2.241, 2.413, 2.681], sigma=[0.01] * 3)
    assert f.t0_at_bound and f.alpha > 1e4
    assert f.undetermined is not None and "edge of its search range" in f.undetermined
    assert f.as_dict()["undetermined"] == f.undetermined
    t = np.array([0.0, 0.25, 0.5, 1.0, 2.0])
    good = fit_log_growth(t, 2.0 + 0.5 * np.log1p(t / 0.3), sigma=np.full(5, 0.005))
    assert good.undetermined is None
