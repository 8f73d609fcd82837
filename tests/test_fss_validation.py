"""Slow statistical validation of thresholds and collapses against published values.

Each test runs its own ensemble (fixed seeds) and states its source and tolerance.  Run with
``pytest -m slow tests/test_fss_validation.py`` (minutes on 2 cores).
"""

import numpy as np
import pytest

from tanglenet.ensembles import NZSpec, SweepSpec, parse_range, run_nz, run_sweep, summarize
from tanglenet.fss import EXPONENTS_3D, LITERATURE, collapse, fit_collapse, ratio_threshold, wrapping_threshold
from tanglenet.reference import DISK_ETA_C_MEASURED, RING_ETA_C_MEASURED

pytestmark = pytest.mark.slow

#: Periodic ring threshold measured with this package (single-pass sweeps up to N = 1e7, wrapping).
RING_PERIODIC_ETA_C = RING_ETA_C_MEASURED.value
RING_PERIODIC_ETA_C_ERR = RING_ETA_C_MEASURED.error
PAPER_ETA_C = LITERATURE["ring"]["eta_c"]


@pytest.fixture(scope="module")
def ring_walls(tmp_path_factory):
    """The paper's ensemble: non-periodic cubes, N in {500, 1400, 4000, 8000, 16000}, 300 trials."""
    spec = SweepSpec(models=("ring",), ns=(500, 1400, 4000, 8000, 16000),
                     densities=tuple(parse_range("1.90:2.40:0.02")), trials=300)
    return run_sweep(spec, tmp_path_factory.mktemp("walls"), seed=20261213, progress=False)


def test_ring_walls_S2_S1_crossing_matches_paper(ring_walls):
    """Kim, Wu & Han, Fig. 4b: the S2/S1 curves of N = 500..16000 cross at eta_c = 2.11.

    The crossing of the two largest N must agree with 2.11 within 3 bootstrap standard
    deviations (0.015 with 300 trials per point) plus 0.01 (the paper quotes two decimals).
    """
    r = ratio_threshold(ring_walls, n_boot=200, seed=0)
    assert abs(r["eta_c"] - LITERATURE["ring"]["eta_c"]) < 3 * r["eta_c_err"] + 0.01, r


def test_ring_walls_collapse_with_3d_exponents(ring_walls):
    """Eqs. 3, 4 with eta_c = 2.11 and 3D exponents (beta 0.418, gamma 1.793, nu_bar 2.628).

    The paper (Fig. 4c,d) shows clear collapses; we require the Houdayer-Hartmann quality
    S < 5 for S1, S2 and chi in |x| <= 1.5 (S ~ 1 is perfect), a worse S at eta_c = 2.11 +- 0.1,
    and a fitted nu_bar within 25 % of 2.628 from the S1 collapse.
    """
    summ = summarize(ring_walls)
    for q in ("S1", "S2", "chi"):
        good = collapse(summ, q, eta_c=PAPER_ETA_C, xrange=(-1.5, 1.5))
        off = min(collapse(summ, q, eta_c=PAPER_ETA_C + d, xrange=(-1.5, 1.5))["quality"] for d in (-0.1, 0.1))
        assert good["quality"] < 5 and off > good["quality"], (q, good["quality"], off)
    fit = fit_collapse(summ, "S1", eta_c=PAPER_ETA_C, xrange=(-1.5, 1.5))
    assert abs(fit["nu_bar"] - EXPONENTS_3D["nu_bar"]) < 0.25 * EXPONENTS_3D["nu_bar"], fit


def _nz(tmp_path_factory, model, ns, samples, emax, lo):
    spec = NZSpec(model=model, ns=ns, samples=samples, periodic=True, max_density=emax,
                  densities=tuple(parse_range(f"{lo}:{emax}:0.002")))
    return run_nz(spec, tmp_path_factory.mktemp(model), seed=7, progress=False)


def test_ring_periodic_threshold_single_pass(tmp_path_factory):
    """Periodic single-pass sweeps N = 1e5..1e6: wrapping thresholds agree with the issue-4 value.

    Reference: RING_PERIODIC_ETA_C (this package, sizes up to 1e7, see docs/ensembles.md).
    Tolerance: 3 combined standard deviations.
    """
    d = _nz(tmp_path_factory, "ring", (100_000, 300_000, 1_000_000), (100, 60, 30), 2.6, 1.8)
    w = wrapping_threshold(d["samples"], kind="any", n_boot=100)
    for est in ("mean", "crossing"):
        e = w[est]
        tol = 3 * np.hypot(e["eta_c_err"], RING_PERIODIC_ETA_C_ERR)
        assert abs(e["eta_c"] - RING_PERIODIC_ETA_C) < tol, (est, e)


def test_walls_and_periodic_boxes_give_one_disk_threshold(tmp_path_factory):
    """A threshold does not depend on the boundary conditions: thin disks in walled cubes
    (spanning in x, one-pass sweeps N = 1e4..1e6, extrapolated mean spanning density,
    tanglenet.spanning) and in periodic cubes (wrapping, N = 1e5..1e6) must agree within 3
    combined standard deviations.  Measured for issue 4: 2.3044(31) walls, 2.3014(36) periodic.
    The same spanning code on spheres must give Lorenz & Ziff's 2.7351 (within 3 s.d. + 0.0002).
    """
    from tanglenet.fss import spanning_threshold
    from tanglenet.spanning import spanning_samples

    walls = spanning_samples("disk", [10_000, 30_000, 100_000, 300_000, 1_000_000], [400, 200, 100, 50, 20],
                             max_density=3.0, seed=17)
    w = spanning_threshold(walls, kind="x", n_boot=50)["mean"]
    d = _nz(tmp_path_factory, "disk", (100_000, 300_000, 1_000_000), (100, 60, 30), 2.8, 1.9)
    p = wrapping_threshold(d["samples"], kind="any", n_boot=50)["mean"]
    assert abs(w["eta_c"] - p["eta_c"]) < 3 * np.hypot(w["eta_c_err"], p["eta_c_err"]), (w, p)
    spheres = spanning_samples("sphere", [10_000, 30_000, 100_000, 300_000], [400, 200, 100, 50],
                               max_density=3.5, seed=18)
    s = spanning_threshold(spheres, kind="x", n_boot=50)["mean"]
    ref = LITERATURE["sphere"]
    assert abs(s["eta_c"] - ref["eta_c"]) < 3 * s["eta_c_err"] + ref["eta_c_err"], s


def test_sphere_threshold_is_lorenz_and_ziffs(tmp_path_factory):
    """Spheres: <k>_c = 2.7351 (Lorenz & Ziff, J. Chem. Phys. 114, 3659 (2001)).

    Periodic single-pass sweeps N = 1e5..1e6; the extrapolated mean wrapping density must agree
    within 3 standard deviations plus the literature error.
    """
    d = _nz(tmp_path_factory, "sphere", (100_000, 300_000, 1_000_000), (100, 60, 30), 3.3, 2.3)
    w = wrapping_threshold(d["samples"], kind="any", n_boot=100)
    ref = LITERATURE["sphere"]
    assert abs(w["mean"]["eta_c"] - ref["eta_c"]) < 3 * w["mean"]["eta_c_err"] + ref["eta_c_err"], w["mean"]


def test_disk_threshold_is_the_measured_2_302(tmp_path_factory):
    """Thin disks: <k>_c = 2.302 +- 0.003, measured with this package in periodic and walled boxes
    (docs/ensembles.md; an independent open-source code gets 2.3018 +- 0.0014 with periodic windings).
    The literature's 2.2653 (Yi & Tawerghi, PRE 79, 041134 (2009)) is 1.6 % lower, about 12 of these
    standard deviations; docs/ensembles.md discusses it.

    Periodic single-pass sweeps N = 1e5..1e6; the extrapolated mean wrapping density must agree with
    2.302 within 3 combined standard deviations, and lie clearly above 2.2653.
    """
    d = _nz(tmp_path_factory, "disk", (100_000, 300_000, 1_000_000), (100, 60, 30), 2.8, 1.9)
    w = wrapping_threshold(d["samples"], kind="any", n_boot=100)["mean"]
    ref = DISK_ETA_C_MEASURED
    assert abs(w["eta_c"] - ref.value) < 3 * np.hypot(w["eta_c_err"], ref.error), w
    assert w["eta_c"] - LITERATURE["disk"]["eta_c"] > 3 * w["eta_c_err"], w


def test_cluster_size_exponent_at_threshold():
    """n_s ~ s^-tau at eta_c with tau = 2.189 (Lorenz & Ziff, PRE 57, 230 (1998)); paper Fig. 3g.

    Periodic rings, N = 1e6, eta = RING_PERIODIC_ETA_C, 4 samples pooled, ML fit for
    20 <= s <= 2000: |tau - 2.189| < 0.06.  Corrections to scaling, not statistics (stderr ~0.01),
    dominate: the effective tau rises with s_min (measured 2.08, 2.12, 2.15 for s_min = 5, 10, 20).
    """
    from tanglenet.models import sample
    from tanglenet.observables import fit_cluster_exponent

    sizes = [sample("ring", 1_000_000, RING_PERIODIC_ETA_C, periodic=True,
                    rng=np.random.SeedSequence(11, spawn_key=(k,))).sizes for k in range(4)]
    fit = fit_cluster_exponent(sizes, s_min=20, s_max=2000)
    assert abs(fit.tau - EXPONENTS_3D["tau"]) < 0.06, fit
