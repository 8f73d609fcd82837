"""The C-arc CP model in the report (issue 19): shipped tables, DEM bounds on the lifted k_1/2, the
figure `carc_thresholds` and its row in the figure index."""

import math
import warnings
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from tanglenet.carc import SHIPPED_TABLES, lifted_k_half_bounds, shipped_tables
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


def test_lifted_bounds_follow_the_side_of_one_half():
    lifts = pd.DataFrame({"theta": [72.0, 20.0, 46.0], "t": 1.0, "S1": [0.6, 0.246, 0.5],
                          "mean_degree": [3.3, 2.148, 3.0]})
    b = lifted_k_half_bounds(lifts)
    assert b["theta"].tolist() == [20.0, 46.0, 72.0]
    assert b["bound"].tolist() == ["lower", "equal", "upper"]
    with pytest.raises(ValueError, match="'mean_degree'"):
        lifted_k_half_bounds(lifts.drop(columns="mean_degree"))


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
    # the five shipped lifts (20, 46, 72, 98, 112 deg at t = 1 s): three lower bounds, two upper
    assert bounds["theta"].tolist() == [20.0, 46.0, 72.0, 98.0, 112.0]
    assert bounds["bound"].tolist() == ["lower", "upper", "upper", "lower", "lower"]
    dem = [ln for ln in b.lines if ln.get_marker() == "D"]
    assert sorted(float(ln.get_ydata()[0]) for ln in dem) == pytest.approx(sorted(bounds["mean_degree"]))
    # 98 deg: lifted S1 = 0.296 at <k> = 3.22 but the model's within-cluster k_1/2 is 2.99: 4 of 5
    assert "respects 4 of 5 bounds" in note and "values are not in the text" in note


def test_figure_index_lists_the_carc_figure_for_the_fig3a_inset(tmp_path):
    from tanglenet.study.report import figure_index

    (tmp_path / "figures").mkdir()
    (tmp_path / "figures" / "carc_thresholds.png").write_bytes(b"")
    lines, paths = figure_index(tmp_path, {"figures": {"figures": {"carc_thresholds": "figures/carc_thresholds.png"}}})
    row = next(ln for ln in lines if ln.startswith("| Fig. 3a inset |"))
    assert "carc_thresholds.png" in row and "bounds" in row and "not drawn |" not in row
    assert "figures/carc_thresholds.png" in paths
