"""Halving the DEM time step leaves a short run's packing height and energy unchanged (slow).

Four runs of N = 100 C-particles (theta = 72 deg): seeds 1 and 2 at the default time step
(``DemConfig().timestep``: 1.5e-3 tau with k_n = 2e4 m g/d since session 5; the numbers in
docs/dem.md were measured with the first wave's 5e-4 tau at k_n = 2e5) and at dt/2.  Each pours, settles and shakes for 0.3 s (snapshots every 0.1 s,
always at the same phase of the drive).  For the settled and shaken packing heights and the
shaken kinetic energy, the difference of the two time steps' means must lie within three
standard errors of that difference, estimated from the seed-to-seed spread (the noise of a
100-particle packing), with floors of 2 % (heights) and 10 % (energy) of the mean.  Run with
``pytest -m slow tests/test_dem_timestep.py -s`` to see the numbers (a few minutes on a quiet
2-core machine: the dt/2 runs take twice as many steps).
"""

import numpy as np
import pytest

from tanglenet.dem.engine import LammpsMissing, import_lammps

try:
    import_lammps()
except LammpsMissing as exc:  # pragma: no cover
    pytest.skip(f"LAMMPS is not installed ({exc})", allow_module_level=True)

from tanglenet.dem import DemConfig, run_dem  # noqa: E402

pytestmark = [pytest.mark.dem, pytest.mark.slow]

BASE = dict(theta=72.0, n=100, times=(0.0, 0.1, 0.2, 0.3), observables=None, dump=False)


def summary(obs) -> dict:
    """Packing heights (mean and 95th percentile of sphere heights above the floor) of the settled
    packing and averaged over the shaken snapshots, and the shaken kinetic energy per particle."""
    shaken = obs[obs.t > 0]
    return {"height_settled": float(obs.iloc[0].height_mean), "height_top_settled": float(obs.iloc[0].height_top),
            "height_shaken": float(shaken.height_mean.mean()), "height_top_shaken": float(shaken.height_top.mean()),
            "ke_shaken": float(shaken.ke_per_particle.mean())}


def compare(groups: dict, floors: dict) -> dict:
    """Mean difference of the two groups (dt, dt/2) per key, its standard error from the pooled
    within-group spread, and whether it passes (|diff| <= max(3 SE, floor * mean))."""
    (ka, a), (kb, b) = groups.items()
    out = {}
    for key, floor in floors.items():
        xa, xb = np.array([s[key] for s in a]), np.array([s[key] for s in b])
        pooled = np.sqrt((np.var(xa, ddof=1) * (len(xa) - 1) + np.var(xb, ddof=1) * (len(xb) - 1))
                         / (len(xa) + len(xb) - 2))
        se = pooled * np.sqrt(1 / len(xa) + 1 / len(xb))
        diff = xb.mean() - xa.mean()
        tol = max(3 * se, floor * abs(xa.mean()))
        out[key] = {ka: xa.tolist(), kb: xb.tolist(), "diff": float(diff), "se": float(se), "tol": float(tol),
                    "ok": bool(abs(diff) <= tol)}
    return out


FLOORS = {"height_settled": 0.02, "height_shaken": 0.02, "height_top_shaken": 0.02, "ke_shaken": 0.10}


def test_halving_the_time_step(tmp_path):
    groups = {"dt": [], "dt/2": []}
    dt0 = DemConfig().timestep
    for label, dt in (("dt", dt0), ("dt/2", dt0 / 2)):
        for seed in (1, 2):
            res = run_dem(DemConfig(seed=seed, timestep=dt, **BASE), tmp_path / f"{label.replace('/', '_')}_{seed}",
                          progress=False)
            groups[label].append(summary(res.observables))
    result = compare(groups, FLOORS)
    for key, r in result.items():
        print(key, r)
    assert all(r["ok"] for r in result.values()), result
