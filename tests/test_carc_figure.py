"""The C-arc CP model in the report (issue 19): shipped tables, DEM bounds on the lifted k_1/2, the
figure `carc_thresholds` and its row in the figure index."""

import math
import warnings
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from tanglenet.carc import SHIPPED_TABLES, shipped_tables
from tanglenet.dem.results import lifted_k_half
from tanglenet.reference import RING_ETA_C_MEASURED

DOCS = Path(__file__).resolve().parents[1] / "docs" / "carc"


def test_shipped_tables_are_the_docs_tables():
    import tanglenet

    data = Path(tanglenet.__file__).parent / "data" / "carc"
    for fname in SHIPPED_TABLES.values():
        assert (data / fname).read_bytes() == (DOCS / fname).read_bytes(), fname


def test_shipped_tables_hold_the_ring_limit():
    """theta = 0 is the ring model exactly: v_ex = pi D^3/3 within 3 sigma, eta_c within 2 sigma of the
    measured 2.1072(10) (the table's 2.156 +- 0.036 is 1.4 sigma off), k_1/2 the same for all three columns."""
    t = shipped_tables()
    assert set(t) == set(SHIPPED_TABLES)
    v = t["excluded_volume"].query("theta == 0")
    assert (abs(v["v_ex_mc"] - math.pi / 3) < 3 * v["error"]).all()
    for crit in ("a", "b"):
        r = t[f"thresholds_{crit}"].query("theta == 0").iloc[0]
        assert abs(r["eta_c_mean"] - RING_ETA_C_MEASURED.value) < 2 * math.hypot(r["eta_c_mean_err"],
                                                                               RING_ETA_C_MEASURED.error)
        assert len(t[f"thresholds_{crit}"]) == 11 and (t[f"thresholds_{crit}"]["eta_c_mean_err"] > 0).all()
    k0 = t["k_half_a"].query("theta == 0").iloc[0]
    assert k0["k_half_hopf"] == k0["k_half_within"] == k0["k_half_arc"]


def test_lifted_k_half_interpolates_a_bracket_and_bounds_the_rest():
    lifts = pd.DataFrame({"theta": [72.0, 20.0, 46.0, 46.0, 46.0, 98.0, 98.0], "t": [1.0, 1.0, 0.5, 1.0, 0.0, 1.0, 2.0],
                          "S1": [0.6, 0.246, 0.44, 0.834, 0.2, 0.55, 0.45], "mean_degree": [3.3, 2.148, 2.696, 3.024, 2.2, 3.0, 3.2]})
    b = lifted_k_half(lifts).set_index("theta")
    assert b.index.tolist() == [20.0, 46.0, 72.0, 98.0]
    assert b["kind"].tolist() == ["lower", "interpolated", "upper", "crossed"]
    assert b.loc[20.0, "k_half"] == 2.148 and b.loc[72.0, "k_half"] == 3.3
    # S1 = 1/2 on the straight line through (2.696, 0.44) and (3.024, 0.834); the t = 0 lift lies below both
    assert b.loc[46.0, "k_half"] == pytest.approx(2.696 + 0.06 / 0.394 * 0.328, rel=1e-12)
    assert (b.loc[46.0, "k_lower"], b.loc[46.0, "k_upper"], b.loc[46.0, "lifts"]) == (2.696, 3.024, 3)
    assert b.loc[98.0, "k_half"] == pytest.approx(3.1)
    with pytest.raises(ValueError, match="'mean_degree'"):
        lifted_k_half(lifts.drop(columns="mean_degree"))


def test_carc_figure_draws_the_tables_and_the_shipped_bounds():
    pytest.importorskip("matplotlib")
    from tanglenet.study.figures import FIGURES, carc_dem_bounds, carc_model

    assert FIGURES["carc_thresholds"] is carc_model
    with warnings.catch_warnings():
        warnings.simplefilter("error", UserWarning)
        fig = carc_model(None, {})
        fig.canvas.draw()
    a, b = fig.axes[:2]
    t = shipped_tables()
    ys = [c.lines[0].get_ydata() for c in a.containers]
    assert any(np.allclose(y, t["thresholds_a"]["eta_c_mean"]) for y in ys)
    assert any(np.allclose(y, t["thresholds_b"]["eta_c_mean"]) for y in ys)
    assert any(np.allclose(ln.get_ydata(), RING_ETA_C_MEASURED.value) for ln in a.lines)
    bounds, note = carc_dem_bounds()
    from tanglenet.study.dem import shipped_groups, shipped_lifts

    lifts = shipped_lifts(shipped_groups())[0]
    # one row per lifted angle (20, 46, 72, 98, 112 deg at least); its kind follows the sides of 1/2
    assert bounds["theta"].tolist() == sorted(set(lifts["theta"])) and len(bounds) >= 5
    for r in bounds.itertuples():
        s1 = lifts.loc[lifts["theta"] == r.theta, "S1"]
        expect = ("interpolated", "crossed") if (s1 < 0.5).any() and (s1 > 0.5).any() else (
            ("lower",) if (s1 < 0.5).all() else ("upper",) if (s1 > 0.5).all() else ("equal",))
        assert r.kind in expect, (r.theta, r.kind, s1.tolist())
    dem = [ln for ln in b.lines if ln.get_marker() == "D"]
    assert sorted(float(ln.get_ydata()[0]) for ln in dem) == pytest.approx(sorted(bounds["k_half"]))
    k = t["k_half_a"].set_index("theta")["k_half_within"]
    agree = sum(bool((r.kind == "lower" and k[r.theta] > r.k_half) or (r.kind == "upper" and k[r.theta] < r.k_half)
                     or (r.kind in ("interpolated", "crossed") and r.k_lower <= k[r.theta] <= r.k_upper))
                for r in bounds.itertuples())
    assert f"agrees with {agree} of {len(bounds)} angles" in note and "values are not in the text" in note


def test_figure_index_lists_the_carc_figure_for_the_fig3a_inset(tmp_path):
    from tanglenet.study.report import figure_index

    (tmp_path / "figures").mkdir()
    (tmp_path / "figures" / "carc_thresholds.png").write_bytes(b"")
    lines, paths = figure_index(tmp_path, {"figures": {"figures": {"carc_thresholds": "figures/carc_thresholds.png"}}})
    row = next(ln for ln in lines if ln.startswith("| Fig. 3a inset |"))
    assert "carc_thresholds.png" in row and "lifted DEM k_1/2" in row and "not drawn |" not in row
    assert "figures/carc_thresholds.png" in paths
