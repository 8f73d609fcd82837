"""Fig. 4e,f with the shipped lifts: the lifted theta = 20 deg networks of every N, scaled as the paper does.

The paper (Fig. 4e,f) maps each lifted network's <k> to the ring-model density with the same <k>,
eta_eff(<k>; N), from the empirical fits eta = p1 <k> + p2 <k>^p3 of the ring CP model in a walled
cube (its Fig. 4a), and collapses S1 N^(beta/nu), S2 N^(beta/nu) and chi N^(-gamma/nu) against
(eta_eff - eta_c) N^(1/nu) with eta_c = 2.11 and the 3D exponents (0.41, 1.80, 2.64).  This script
makes those fits as the reproduce ``ring_fss`` stage does (``tanglenet.study.reproduce._density_fits``)
on eta = 1.5 ... 4.0 (step 0.05; wider than the quick stage's 3.0, to reach the lifted <k> of the
late N = 500 lifts), 30 walled configurations per point, N = 500, 1400, 4000, root entropy 20261225
(``tanglenet.ensembles.run_sweep``), then scales every shipped lift of theta = 20 deg.  Where two
sizes overlap in x, each point of the larger N is compared with the smaller N's scaled S1
interpolated linearly in x between its two nearest points (the collapse test); points whose <k> lies
outside the fit's range are marked and not compared.  Writes validation/results/dem_lifted_fss.json
and prints the table.

    python validation/dem_lifted_fss.py
"""

import tempfile
from pathlib import Path

import numpy as np
import pandas as pd

from tanglenet.dem.results import effective_density_points
from tanglenet.ensembles import SweepSpec, load_trials, run_sweep, summarize
from tanglenet.io import jsonable, read_json, write_json
from tanglenet.study.dem import shipped_groups
from tanglenet.study.lift_figures import PAPER_FSS
from tanglenet.study.reproduce import _density_fits

ENTROPY = 20261225
ETAS = tuple(np.round(np.arange(1.5, 4.0001, 0.05), 3))
SIZES = (500, 1400, 4000)
TRIALS = 30


def fits() -> dict:
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp) / "ring_fss"
        run_sweep(SweepSpec(models=("ring",), ns=SIZES, densities=ETAS, trials=TRIALS), folder,
                  seed=ENTROPY, workers=1, progress=False)
        summ = summarize(load_trials(folder))
    f, failed = _density_fits(summ)
    if failed:
        raise SystemExit(f"eta(<k>; N) fits failed: {failed}")
    return f


def main() -> None:
    groups = {label: fs for label, fs in shipped_groups().items()
              if all(float(read_json(r / "manifest.json")["params"]["theta"]) == 20.0 for r in fs)}
    f = fits()
    pts = effective_density_points(groups, f, states=("lifted",))
    b, g, nu, eta_c = PAPER_FSS["beta"], PAPER_FSS["gamma"], PAPER_FSS["nu_bar"], PAPER_FSS["eta_c"]
    pts["run"] = pts["run"].map(lambda s: Path(s).name)
    pts["x"] = (pts["eta_eff"] - eta_c) * pts["n"] ** (1.0 / nu)
    for q in ("S1", "S2"):
        pts[f"{q}_scaled"] = pts[q] * pts["n"] ** (b / nu)
    pts["chi_scaled"] = pts["chi"] * pts["n"] ** (-g / nu)
    pts = pts.sort_values(["n", "x"]).reset_index(drop=True)
    # the collapse test: a larger N's point against the next smaller N's scaled S1 at the same x
    pts["S1_scaled_smaller_n"] = np.nan
    sizes = sorted(set(pts["n"]))
    for small, large in zip(sizes, sizes[1:]):
        ref = pts[(pts["n"] == small) & ~pts["k_extrapolated"]]
        for i in pts.index[(pts["n"] == large) & ~pts["k_extrapolated"]]:
            x = pts.at[i, "x"]
            if len(ref) >= 2 and ref["x"].min() <= x <= ref["x"].max():
                pts.at[i, "S1_scaled_smaller_n"] = float(np.interp(x, ref["x"], ref["S1_scaled"]))
    pts["collapse_diff"] = pts["S1_scaled"] - pts["S1_scaled_smaller_n"]
    cols = ["run", "n", "t", "mean_degree", "S1", "S2", "chi", "eta_eff", "x", "S1_scaled", "S2_scaled",
            "chi_scaled", "k_extrapolated", "S1_scaled_smaller_n", "collapse_diff"]
    print(pts[cols].to_string(index=False, float_format=lambda v: f"{v:.3f}"))
    out = Path(__file__).parent / "results" / "dem_lifted_fss.json"
    write_json(out, jsonable({"entropy": ENTROPY, "etas": list(ETAS), "sizes": list(SIZES), "trials": TRIALS,
                              "exponents": PAPER_FSS, "fits": {str(k): v for k, v in f.items()},
                              "points": pts[cols + ["k_range"]].to_dict("records")}, finite_only=True))
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
