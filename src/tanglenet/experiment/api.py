"""``tn.experiment.summarize``: the notebook form of ``tanglenet experiment summarize``."""

from __future__ import annotations

from .weights import DEFAULT_MASS_TOLERANCE, DEFAULT_MIN_MASS_G, WeightSummary, summarize_weights

__all__ = ["summarize"]


def summarize(table, *, particle_mass=None, n_particles=None, min_mass: float = DEFAULT_MIN_MASS_G,
              mass_tolerance: float = DEFAULT_MASS_TOLERANCE) -> WeightSummary:
    """S1, chi per trial and their mean, standard error and bimodality per (theta, t) of weighed clusters.

    The command ``tanglenet experiment summarize`` with the same option names
    (:func:`tanglenet.experiment.weights.summarize_weights` computes it; docs/experiment.md).

    Parameters
    ----------
    table : path or pandas.DataFrame
        One row per weighed cluster: columns ``trial``, ``theta_deg``, ``t_s``, ``mass_g`` (grams).
    particle_mass : float or dict, optional
        Mass of one particle m_p in grams, or ``{theta_deg: m_p}``; default: column ``particle_mass_g``.
    n_particles : int or dict, optional
        Total particle number N, or ``{theta_deg: N}``; default: column ``n_particles``.
    min_mass : float
        Clusters lighter than this (grams) are dropped, as in the paper (3.5 g); their mass is reported.
    mass_tolerance : float
        Relative tolerance of the checks m_i <= N m_p and sum over a trial <= N m_p.

    Returns
    -------
    WeightSummary
        ``conditions`` (one row per (theta, t)), ``trials``, ``clusters``, ``mass_dropped_g``, ``records()``.

    Examples
    --------
    Two trials of N = 10 particles of 1 g, one cluster of 6 g and one of 4 g each:

    >>> import pandas as pd, tanglenet as tn
    >>> t = pd.DataFrame({"trial": [0, 0, 1, 1], "theta_deg": 72, "t_s": 0, "mass_g": [6.0, 4.0, 6.0, 4.0]})
    >>> res = tn.experiment.summarize(t, particle_mass=1.0, n_particles=10, min_mass=0.5)
    >>> row = res.conditions.iloc[0]
    >>> float(row.S1_mean), float(row.chi_mean), int(row.trials)
    (0.6, 1.6, 2)
    """
    return summarize_weights(table, particle_mass_g=particle_mass, n_particles=n_particles, min_mass_g=min_mass,
                             mass_tolerance=mass_tolerance)
