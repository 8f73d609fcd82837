"""`tanglenet threshold` uses the estimators and error bars of the `reproduce` report (one
implementation, :func:`tanglenet.thresholds.fitted_crossing`), checked against a known answer."""

import json

import numpy as np
import pytest

import tanglenet as tn
from tanglenet import thresholds
from tanglenet.cli.main import main
from tanglenet.ensembles import load_trials


@pytest.fixture(scope="module")
def er_sweep(tmp_path_factory):
    """ER graphs (<k>_c = 1 exactly), N = 500, 2000, 8000, <k> = 0.80..1.20, 20 trials per point."""
    out = tmp_path_factory.mktemp("er") / "sweep"
    tn.sweep("er", n=[500, 2000, 8000], eta="0.8:1.2:0.02", trials=20, out=out, workers=1, seed=11)
    return out


def test_reproduce_and_threshold_call_the_same_estimator():
    from tanglenet.study import reproduce

    assert reproduce.fitted_crossing is thresholds.fitted_crossing
    assert not hasattr(reproduce, "RATIO_FIT_DEGREE")   # no second copy of the settings


def test_threshold_headline_is_the_fitted_mean_of_pairs_and_finds_er_kc(er_sweep, capsys):
    """The headline is the Birge-scaled mean of the cubic-fit crossings over <k>_c = 1 +- 0.2, and it
    lies within 3 sigma of 1 with an error below 0.05 (seed 11: 1.008 +- 0.018; the old raw crossing
    of this folder gave 0.975 +- 0.009 and its mean of pairs 0.955 +- 0.009, -4.8 sigma)."""
    assert main(["threshold", str(er_sweep), "--json", "--bootstrap", "40", "--no-collapse-fit"]) == 0
    rep = json.loads(capsys.readouterr().out)
    g = rep["groups"][0]
    assert g["window"] == [0.8, 1.2] and "<k>_c = 1" in g["window_source"]
    m = rep["methods"]["S2_S1_crossing"]
    assert m["fit_degree"] == thresholds.RATIO_FIT_DEGREE and m["window"] == [0.8, 1.2]
    h = rep["headline"]
    assert h["method"] == "S2_S1_crossing.mean_of_pairs"
    assert h["eta_c"] == m["mean_of_pairs"]["eta_c"] and h["eta_c_err"] == m["mean_of_pairs"]["eta_c_err"]
    assert 0 < h["eta_c_err"] < 0.05
    assert abs(h["eta_c"] - 1.0) < 3 * h["eta_c_err"], h
    # the same function the report's stages call, on the same trials, gives the same numbers
    same = thresholds.fitted_crossing(load_trials(er_sweep), window=(0.8, 1.2), n_boot=40, seed=0)
    assert same["mean_of_pairs"]["eta_c"] == pytest.approx(h["eta_c"], rel=1e-12)
    assert same["mean_of_pairs"]["eta_c_err"] == pytest.approx(h["eta_c_err"], rel=1e-12)


def test_threshold_text_prints_the_headline_and_both_crossing_rows(er_sweep, capsys):
    assert main(["threshold", str(er_sweep), "--bootstrap", "40", "--no-collapse-fit"]) == 0
    text = capsys.readouterr().out
    rep = tn.threshold(er_sweep, bootstrap=40, collapse_fit=False)
    lines = text.splitlines()
    assert lines[0].startswith("er (walls); crossing window 0.8:1.2")
    h = rep["headline"]
    assert f"headline: eta_c = {h['eta_c']:.5f} +- {h['eta_c_err']:.5f}" in lines[1]
    m = rep["methods"]["S2_S1_crossing"]
    assert any("(two largest N)" in ln and f"{m['eta_c']:.5f} +- {m['eta_c_err']:.5f}" in ln for ln in lines)
    assert any("(mean of pairs)" in ln and "Birge" in ln for ln in lines)


def test_user_window_is_used_and_named(er_sweep):
    rep = tn.threshold(er_sweep, bootstrap=20, collapse_fit=False, window="0.9:1.1")
    g = rep["groups"][0]
    assert g["window"] == [0.9, 1.1] and g["window_source"] == "--window"
    assert rep["methods"]["S2_S1_crossing"]["window"] == [0.9, 1.1]


def test_crossing_window_falls_back_to_all_densities_and_says_why():
    etas = np.round(np.arange(1.0, 3.0001, 0.5), 6)          # 1.0, 1.5, ..., 3.0
    w, why = thresholds.crossing_window(etas, 2.11, "the paper's eta_c = 2.11")
    assert w is None and "only 1 of them" in why
    w, why = thresholds.crossing_window(np.arange(1.9, 2.31, 0.05), 2.11, "x")
    assert w == (1.91, 2.31) and why == "x +- 0.2"
    assert thresholds.crossing_window(etas, None, "no reference threshold for carc")[0] is None


def test_periodic_single_pass_headline_is_the_mean_wrapping_density(tmp_path, capsys):
    """Periodic single-pass folders head with the extrapolated mean wrapping density (the report's
    calibrated periodic estimator), and their S2/S1 window is centred on it."""
    out = tmp_path / "nz"
    assert main(["nz", "--model", "ring", "--n", "2000,4000", "--samples", "4", "--periodic", "--seed", "2",
                 "--eta", "1.6:2.8:0.01", "--quiet", "--out", str(out)]) == 0
    capsys.readouterr()
    rep = tn.threshold(out, bootstrap=20)
    h, m = rep["headline"], rep["methods"]
    assert h["method"] == "wrap_any_mean" and h["eta_c"] == m["wrap_any_mean"]["eta_c"]
    lo, hi = rep["groups"][0]["window"]
    assert (lo + hi) / 2 == pytest.approx(m["wrap_any_mean"]["eta_c"], abs=1e-5)
    # fixed seed 2, N = 2000, 4000 with 4 sweeps each: 2.043 +- 0.190 (measured); the value must lie
    # within 2 of its own sigma of the ring's 2.1072 and the error must be a real, finite one
    assert 0 < h["eta_c_err"] < 0.5 and abs(h["eta_c"] - 2.1072) < 2 * h["eta_c_err"]
    assert 1.9 < h["eta_c"] < 2.3
    for key in ("wrap_any_pairs_mean", "S2_S1_crossing_poisson", "S2_S1_crossing_fixed_m"):
        assert "eta_c" in m[key]
    assert m["S2_S1_crossing_poisson"]["fit_degree"] == thresholds.RATIO_FIT_DEGREE
