r"""The shipped example cluster-weight table: SIMULATED from ring-model samples, not measured.

Each stand-in "condition" (opening angle :math:`\theta`, vibration time :math:`t`) is one
reduced density of the ring continuum-percolation model,

.. math:: \eta(\theta, t) = k_0(\theta) + \alpha(\theta)\,\ln(1 + t/t_0(\theta)),

i.e. Eq. 2 read as a map from time to density (a modelling choice for the example, not a claim
about C-particles).  Each trial samples the ring model with ``n_particles`` rings in a
non-periodic cube (:func:`tanglenet.models.sample`), gives every particle a mass
:math:`m_p(\theta)(1 + \sigma_m \xi)` with :math:`\xi` standard normal, sums the masses of each
cluster and rounds them to the balance resolution.  :math:`m_p(\theta)` is the mass of a steel
torus segment (:func:`tanglenet.experiment.volume.torus_segment_volume`, D = 9 mm, d = 1 mm,
density 8.0 g/cm^3 for type 304 stainless steel), about 0.165 g at 25 degrees.

Trial ``r`` of condition ``p`` (flattened over theta, then t) uses
``SeedSequence(entropy, spawn_key=(p, r))``.  Regenerate the shipped files with
``python -m tanglenet.experiment.simulated`` (or ``tanglenet experiment simulate-weights``).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from .._version import __version__
from ..io import write_json, write_table
from ..models import sample
from ..random import make_rng, resolve_entropy, seed_sequence
from .volume import torus_segment_volume

__all__ = ["STEEL_DENSITY_G_PER_MM3", "DEFAULT_STAND_IN", "SimulatedWeights", "simulate_cluster_weights",
           "write_simulated", "EXAMPLE_STEM", "example_path"]

STEEL_DENSITY_G_PER_MM3 = 8.0e-3
#: Eq. 2 parameters (k0, alpha, t0 in s) standing in for two particle sets.
DEFAULT_STAND_IN = {25.0: (0.4, 0.9, 2.0), 45.0: (0.6, 0.9, 1.0)}
EXAMPLE_STEM = "SIMULATED_cluster_weights"
DEFAULT_TIMES = (0.0, 3.0, 10.0, 30.0, 100.0)


def example_path(kind: str = "weights") -> Path:
    """Path of a shipped example file: ``weights`` (CSV), ``mean_degree`` (CSV) or ``meta`` (JSON)."""
    here = Path(__file__).resolve().parent.parent / "data"
    names = {"weights": f"{EXAMPLE_STEM}.csv", "mean_degree": "SIMULATED_mean_degree.csv",
             "meta": f"{EXAMPLE_STEM}.json"}
    if kind not in names:
        raise ValueError(f"unknown example {kind!r}; choose one of {', '.join(names)}")
    return here / names[kind]


@dataclass(frozen=True)
class SimulatedWeights:
    """``weights``: one row per cluster (trial, theta_deg, t_s, mass_g); ``mean_degree``: one row
    per trial (trial, theta_deg, t_s, density, mean_degree, S1, chi from the exact sizes);
    ``meta``: parameters, entropy and the particle mass and N per theta."""

    weights: pd.DataFrame
    mean_degree: pd.DataFrame
    meta: dict = field(default_factory=dict)


def simulate_cluster_weights(*, n_particles: int = 300, stand_in: dict | None = None,
                             times=DEFAULT_TIMES, trials: int = 6, mass_spread: float = 0.01,
                             balance_resolution_g: float = 0.01, diameter_mm: float = 9.0,
                             thickness_mm: float = 1.0, rng: int = 20260101) -> SimulatedWeights:
    """Simulate a cluster-weight experiment from the ring model (module docstring).

    ``rng`` is the root entropy (an integer, recorded in ``meta``).  Cost: one ring-model sample
    of ``n_particles`` per trial.
    """
    entropy = resolve_entropy(rng)
    stand_in = dict(DEFAULT_STAND_IN if stand_in is None else stand_in)
    times = [float(t) for t in times]
    rows, deg_rows, p = [], [], 0
    particle_mass = {}
    for theta, (k0, alpha, t0) in sorted(stand_in.items()):
        m_p = torus_segment_volume(diameter_mm, thickness_mm, theta) * STEEL_DENSITY_G_PER_MM3
        particle_mass[float(theta)] = m_p
        for t in times:
            eta = float(k0 + alpha * np.log1p(t / t0))
            for r in range(trials):
                gen = make_rng(seed_sequence(entropy, (p, r)))
                s = sample("ring", n_particles, eta, rng=gen)
                masses = m_p * (1.0 + mass_spread * gen.standard_normal(n_particles))
                cluster_mass = np.bincount(s.labels, weights=masses)
                cluster_mass = np.round(cluster_mass / balance_resolution_g) * balance_resolution_g
                order = np.argsort(-cluster_mass, kind="stable")  # weighed largest first, as lifted
                for m in cluster_mass[order]:
                    rows.append((r + 1, float(theta), t, round(float(m), 6)))
                deg_rows.append((r + 1, float(theta), t, eta, s.summary.mean_degree, s.summary.S1, s.summary.chi))
            p += 1
    weights = pd.DataFrame(rows, columns=["trial", "theta_deg", "t_s", "mass_g"])
    degree = pd.DataFrame(deg_rows, columns=["trial", "theta_deg", "t_s", "density", "mean_degree", "S1", "chi"])
    meta = {"SIMULATED": True,
            "what": "SIMULATED example data from the ring continuum-percolation model; NOT measured data",
            "generator": "tanglenet.experiment.simulated.simulate_cluster_weights", "entropy": entropy,
            "n_particles": int(n_particles), "particle_mass_g": {f"{k:g}": v for k, v in particle_mass.items()},
            "stand_in_eq2": {f"{k:g}": {"k0": v[0], "alpha": v[1], "t0_s": v[2]} for k, v in sorted(stand_in.items())},
            "times_s": times, "trials": int(trials), "mass_spread": mass_spread,
            "balance_resolution_g": balance_resolution_g, "diameter_mm": diameter_mm, "thickness_mm": thickness_mm,
            "steel_density_g_per_mm3": STEEL_DENSITY_G_PER_MM3, "boundary": "non-periodic cube"}
    return SimulatedWeights(weights=weights, mean_degree=degree, meta=meta)


def write_simulated(folder, sim: SimulatedWeights) -> list[Path]:
    """Write the two CSV tables and the JSON metadata (atomic writes); returns the paths."""
    folder = Path(folder)
    w = sim.weights.copy()
    w["mass_g"] = w["mass_g"].map(lambda m: float(f"{m:.6g}"))
    paths = [write_table(folder / f"{EXAMPLE_STEM}.csv", w),
             write_table(folder / "SIMULATED_mean_degree.csv", sim.mean_degree),
             write_json(folder / f"{EXAMPLE_STEM}.json", {**sim.meta, "tanglenet_version": __version__})]
    return paths


if __name__ == "__main__":  # pragma: no cover - regenerates the shipped example
    out = write_simulated(example_path("weights").parent, simulate_cluster_weights())
    print("\n".join(map(str, out)))
