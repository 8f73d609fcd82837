r"""Measured cluster weights: loading, validation and the paper's S1, chi per trial and condition.

Theory
------
In the experiment (Kim, Wu & Han, "Experiment methods"; Fig. 1e,h,j; Extended Data Fig. 1) the
clusters of :math:`N` C-particles are lifted one by one after a vibration time :math:`t` and
weighed.  A cluster of mass :math:`m_i` holds

.. math:: s_i = m_i / m_p

particles, with :math:`m_p` the mass of one particle.  The ratio is kept as it is (not rounded):
particle masses scatter and the balance has a finite resolution, so rounding would invent
precision.  Clusters lighter than a threshold :math:`m_{\min}` (3.5 g in the paper, whose size
"is sensitive to the way they are hooked up") are dropped from the cluster list; their total mass
is reported, never hidden.  From the kept sizes, sorted :math:`s_1 \ge s_2 \ge \dots`,

.. math::

    S_1 = s_1 / N, \qquad S_2 = s_2 / N, \qquad \chi = \frac{1}{N} \sum_{i \ne 1} s_i^2 ,

with :math:`N` the total number of particles in the container (not the number weighed), the same
convention as :mod:`tanglenet.observables` (chi excludes the largest cluster).  A trial whose
clusters are all below the threshold has :math:`S_1 = S_2 = \chi = 0`.

Per condition (opening angle :math:`\theta`, vibration time :math:`t`) the trials give the
ensemble mean, the standard deviation (``ddof = 1``), the standard error
:math:`\sigma/\sqrt{n}` (NaN for a single trial) and Sarle's bimodality coefficient of the
:math:`S_1` distribution (:func:`bimodality_coefficient`), which flags the bimodal :math:`S_1` of
fragile large-:math:`\theta` clusters (Extended Data Fig. 1c,e).

Table schema
------------
One row per weighed cluster:

============  =====================================================================
column        meaning
============  =====================================================================
trial         trial label (integer or text); unique within one (theta_deg, t_s)
theta_deg     opening angle of the particle set, degrees, 0 <= theta < 360
t_s           vibration time, seconds, >= 0
mass_g        mass of the cluster, grams, > 0
============  =====================================================================

Optional columns ``particle_mass_g`` and ``n_particles`` give the data set's particle mass and
particle number per row (they must be constant within a trial); the keyword arguments of
:func:`load_weights` override them.  A column ``unit`` (or ``mass_unit``), if present, must read
``g`` on every row.

Units rule
----------
Masses are in grams.  Because a cluster holds at least one particle and at most all :math:`N`,
every row must satisfy

.. math:: m_p / 2 \le m_i \le (1+\epsilon)\, N m_p ,

and the masses of one trial must sum to at most :math:`(1+\epsilon) N m_p`, with the relative
tolerance :math:`\epsilon` (``mass_tolerance``, default 0.02) for the uncertainty of the nominal
:math:`m_p` and the balance calibration.  The lower bound (half a particle) leaves room for the
scatter of single-particle masses and the balance resolution.  A mass written in kilograms (1000
times too small) of any cluster lighter than about 500 particles fails the lower bound; a mass in milligrams (1000 times too
large) of any cluster heavier than :math:`N/1000` particles fails the upper bound or the trial
sum.  The errors name the row and suggest the unit.  Rows are numbered from 1 in the order of the
table (row ``r`` is line ``r + 1`` of a CSV file with a header).
"""

from __future__ import annotations

import contextlib
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from .. import reference
from ..io import read_table

__all__ = [
    "REQUIRED_COLUMNS",
    "DEFAULT_MIN_MASS_G",
    "DEFAULT_MASS_TOLERANCE",
    "BIMODALITY_THRESHOLD",
    "load_weights",
    "trial_observables",
    "condition_summary",
    "summarize_weights",
    "weight_params",
    "bimodality_coefficient",
    "WeightSummary",
]

REQUIRED_COLUMNS = ("trial", "theta_deg", "t_s", "mass_g")
DEFAULT_MIN_MASS_G = reference.value("paper.min_mass_g")
DEFAULT_MASS_TOLERANCE = 0.02
#: Sarle's coefficient of a uniform distribution; larger values suggest bimodality.
BIMODALITY_THRESHOLD = reference.value("lit.bimodality")

_OTHER_MASS_COLUMNS = {"mass_kg": "kilograms", "mass_mg": "milligrams", "mass": "unknown units",
                       "weight": "unknown units", "weight_g": "grams (rename it mass_g)",
                       "mass_gram": "grams (rename it mass_g)"}


def _fmt(x: float) -> str:
    return f"{x:.6g}"


def _where(df: pd.DataFrame, i: int) -> str:
    """'row 5 (trial 2, theta 25 deg, t 8 s)' for the i-th (0-based) row of the raw table."""
    parts = []
    for col, label, unit in (("trial", "trial", ""), ("theta_deg", "theta", " deg"), ("t_s", "t", " s")):
        if col in df.columns:
            v = df[col].iloc[i]
            with contextlib.suppress(TypeError, ValueError):   # not a number: shown as it is
                v = _fmt(float(v)) if col != "trial" or float(v).is_integer() else v
            parts.append(f"{label} {v}{unit}")
    return f"row {i + 1}" + (f" ({', '.join(parts)})" if parts else "")


def _numeric_column(df: pd.DataFrame, col: str) -> np.ndarray:
    raw = df[col]
    values = pd.to_numeric(raw, errors="coerce").to_numpy(dtype=np.float64)
    bad = ~np.isfinite(values)
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        val = raw.iloc[i]
        shown = repr(val) if isinstance(val, str) else _fmt(float(val)) if np.isscalar(val) else repr(val)
        what = "is missing" if pd.isna(val) else f"= {shown} is not a finite number"
        raise ValueError(f"{_where(df, i)}: {col} {what}")
    return values


def _per_row(df: pd.DataFrame, theta: np.ndarray, value, col: str, what: str) -> np.ndarray:
    """A per-dataset quantity as a per-row array: scalar, {theta: value} mapping, or table column."""
    if value is None:
        if col not in df.columns:
            raise ValueError(f"the {what} is needed: pass it (e.g. --{col.replace('_g', '').replace('_', '-')}) "
                             f"or give a column {col} in the table")
        return _numeric_column(df, col)
    if isinstance(value, Mapping):
        table = {float(k): float(v) for k, v in value.items()}
        out = np.empty(len(df), dtype=np.float64)
        for i, th in enumerate(theta):
            if float(th) not in table:
                known = ", ".join(_fmt(k) for k in sorted(table))
                raise ValueError(f"{_where(df, i)}: no {what} given for theta_deg = {_fmt(th)} (given for: {known})")
            out[i] = table[float(th)]
        return out
    v = float(value)
    return np.full(len(df), v, dtype=np.float64)


def load_weights(table, *, particle_mass_g=None, n_particles=None,
                 mass_tolerance: float = DEFAULT_MASS_TOLERANCE) -> pd.DataFrame:
    r"""Read and validate a cluster-weight table; one row per weighed cluster.

    Parameters
    ----------
    table : path (CSV or Parquet) or DataFrame
        Columns ``trial, theta_deg, t_s, mass_g`` (module docstring); extra columns are kept.
    particle_mass_g : float, mapping theta_deg -> float, or None
        Mass :math:`m_p` of one particle in grams (per data set); None reads the column
        ``particle_mass_g``.
    n_particles : int, mapping theta_deg -> int, or None
        Total number :math:`N` of particles in the container; None reads the column ``n_particles``.
    mass_tolerance : float
        Relative tolerance :math:`\epsilon` of the upper bounds :math:`m_i \le (1+\epsilon) N m_p` and
        :math:`\sum_{\rm trial} m_i \le (1+\epsilon) N m_p` (module docstring, "Units rule"); the
        lower bound is :math:`m_i \ge m_p/2`.

    Returns
    -------
    DataFrame
        The table in its original order with ``row`` (1-based), ``trial``, ``theta_deg``, ``t_s``,
        ``mass_g`` (floats), ``particle_mass_g``, ``n_particles`` and ``size``
        :math:`= m_i/m_p` (unrounded), plus any extra columns.

    Raises
    ------
    ValueError
        Missing columns, non-numeric or non-finite entries, masses <= 0, a unit other than grams,
        a cluster lighter than half a particle or heavier than all particles together, a trial whose
        masses sum above N particles; every message names the row (or the trial and its rows).
    """
    if isinstance(table, pd.DataFrame):
        df = table.reset_index(drop=True).copy()
        source = "table"
    else:
        df = read_table(table)
        source = str(Path(table))
    if len(df) == 0:
        raise ValueError(f"{source} has no rows")
    if not (np.isfinite(mass_tolerance) and 0 <= mass_tolerance < 1):
        raise ValueError(f"mass_tolerance must be in [0, 1), got {mass_tolerance}")
    df.columns = [str(c).strip() for c in df.columns]

    missing = [c for c in REQUIRED_COLUMNS if c not in df.columns]
    if missing:
        hint = ""
        if "mass_g" in missing:
            other = [c for c in _OTHER_MASS_COLUMNS if c in df.columns]
            if other:
                hint = (f"; found column {other[0]} ({_OTHER_MASS_COLUMNS[other[0]]}): masses must be given in "
                        f"grams in a column mass_g")
        raise ValueError(f"{source}: missing column(s) {', '.join(missing)} (need {', '.join(REQUIRED_COLUMNS)}); "
                         f"found {', '.join(df.columns)}{hint}")
    for ucol in ("unit", "mass_unit"):
        if ucol in df.columns:
            unit = df[ucol].astype(str).str.strip().str.lower()
            bad = ~unit.isin(["g", "gram", "grams"])
            if bad.any():
                i = int(np.flatnonzero(bad.to_numpy())[0])
                raise ValueError(f"{_where(df, i)}: {ucol} = {df[ucol].iloc[i]!r}; all masses must be in grams "
                                 f"(convert this row, or the column, to g)")
    trial_raw = df["trial"]
    if trial_raw.isna().any():
        i = int(np.flatnonzero(trial_raw.isna().to_numpy())[0])
        raise ValueError(f"{_where(df, i)}: trial is missing")

    theta = _numeric_column(df, "theta_deg")
    t = _numeric_column(df, "t_s")
    mass = _numeric_column(df, "mass_g")
    for values, name, ok, rule in ((theta, "theta_deg", (theta >= 0) & (theta < 360), "in [0, 360)"),
                                   (t, "t_s", t >= 0, ">= 0"),
                                   (mass, "mass_g", mass > 0, "> 0")):
        if not ok.all():
            i = int(np.flatnonzero(~ok)[0])
            raise ValueError(f"{_where(df, i)}: {name} = {_fmt(values[i])} must be {rule}")

    m_p = _per_row(df, theta, particle_mass_g, "particle_mass_g", "particle mass (g)")
    n_p = _per_row(df, theta, n_particles, "n_particles", "particle number N")
    for values, name, ok, rule in ((m_p, "particle mass", np.isfinite(m_p) & (m_p > 0), "a finite number > 0 g"),
                                   (n_p, "particle number N",
                                    np.isfinite(n_p) & (n_p >= 1) & (n_p == np.round(n_p)), "a positive integer")):
        if not ok.all():
            i = int(np.flatnonzero(~ok)[0])
            raise ValueError(f"{_where(df, i)}: the {name} {_fmt(values[i])} must be {rule}")

    light = mass < 0.5 * m_p
    if light.any():
        i = int(np.flatnonzero(light)[0])
        raise ValueError(f"{_where(df, i)}: mass_g = {_fmt(mass[i])} g is lighter than half a particle "
                         f"({_fmt(m_p[i])} g each), so it holds no particle; masses must be in grams - "
                         f"is this row in kilograms?")
    total = n_p * m_p
    heavy = mass > (1.0 + mass_tolerance) * total
    if heavy.any():
        i = int(np.flatnonzero(heavy)[0])
        raise ValueError(f"{_where(df, i)}: mass_g = {_fmt(mass[i])} g is heavier than all N = {int(n_p[i])} "
                         f"particles together ({_fmt(total[i])} g, tolerance {mass_tolerance:g}); masses must be "
                         f"in grams - is this row in milligrams?")

    out = df.copy()
    out.insert(0, "row", np.arange(1, len(df) + 1, dtype=np.int64))
    out["theta_deg"] = theta
    out["t_s"] = t
    out["mass_g"] = mass
    if out["trial"].dtype == object:  # mixed labels (1, "1b"): compare them as text
        out["trial"] = out["trial"].astype(str).str.strip()
    out["particle_mass_g"] = m_p
    out["n_particles"] = n_p.astype(np.int64)
    out["size"] = mass / m_p

    keys = ["theta_deg", "t_s", "trial"]
    for (th, tt, tr), grp in out.groupby(keys, sort=False):
        for col, what in (("particle_mass_g", "particle mass"), ("n_particles", "particle number N")):
            if grp[col].nunique() > 1:
                rows = grp["row"].to_numpy()
                raise ValueError(f"trial {tr} (theta {_fmt(th)} deg, t {_fmt(tt)} s, rows {_rows(rows)}): the "
                                 f"{what} differs between rows ({', '.join(map(_fmt, grp[col].unique()))})")
        m_sum = float(grp["mass_g"].sum())
        limit = float(grp["n_particles"].iloc[0] * grp["particle_mass_g"].iloc[0])
        if m_sum > (1.0 + mass_tolerance) * limit:
            rows = grp["row"].to_numpy()
            raise ValueError(f"trial {tr} (theta {_fmt(th)} deg, t {_fmt(tt)} s, rows {_rows(rows)}): the masses sum "
                             f"to {_fmt(m_sum)} g = {_fmt(m_sum / grp['particle_mass_g'].iloc[0])} particles, more "
                             f"than all N = {int(grp['n_particles'].iloc[0])} particles ({_fmt(limit)} g, tolerance "
                             f"{mass_tolerance:g}); a cluster entered twice, rows from another trial, or masses "
                             f"not in grams?")
    return out


def _rows(rows: np.ndarray, limit: int = 8) -> str:
    rows = list(map(int, rows))
    text = ", ".join(map(str, rows[:limit]))
    return text + (f", ... ({len(rows)} rows)" if len(rows) > limit else "")


def trial_observables(clusters: pd.DataFrame, *, min_mass_g: float = DEFAULT_MIN_MASS_G) -> pd.DataFrame:
    r"""S1, S2, chi and the dropped mass of every trial of a validated table (:func:`load_weights`).

    Clusters with :math:`m_i < m_{\min}` (``min_mass_g``) are dropped; the kept sizes give
    :math:`S_1 = s_1/N`, :math:`S_2 = s_2/N`, :math:`\chi = \sum_{i\ne1} s_i^2/N` (module docstring).

    Returns one row per trial, sorted by (theta_deg, t_s, trial), with ``num_clusters`` (kept),
    ``s1`` (particles), ``S1``, ``S2``, ``chi``, ``num_dropped``, ``mass_dropped_g``,
    ``mass_recorded_g`` (all rows of the trial) and ``recorded_fraction``
    :math:`= \sum m_i / (N m_p)`, the share of all particles that the table accounts for.
    Cost O(rows log rows).
    """
    if not (np.isfinite(min_mass_g) and min_mass_g >= 0):
        raise ValueError(f"the minimum cluster mass must be a finite number >= 0 g, got {min_mass_g}")
    records = []
    for (th, tt, tr), grp in clusters.groupby(["theta_deg", "t_s", "trial"], sort=True):
        n = int(grp["n_particles"].iloc[0])
        m_p = float(grp["particle_mass_g"].iloc[0])
        mass = grp["mass_g"].to_numpy(dtype=np.float64)
        kept = mass >= min_mass_g
        s = np.sort(grp["size"].to_numpy(dtype=np.float64)[kept])[::-1]
        s1 = float(s[0]) if s.size else 0.0
        s2 = float(s[1]) if s.size > 1 else 0.0
        chi = float(np.sum(s[1:] ** 2) / n)
        records.append({"theta_deg": th, "t_s": tt, "trial": tr, "n_particles": n, "particle_mass_g": m_p,
                        "num_clusters": int(s.size), "s1": s1, "S1": s1 / n, "S2": s2 / n, "chi": chi,
                        "num_dropped": int((~kept).sum()), "mass_dropped_g": float(mass[~kept].sum()),
                        "mass_recorded_g": float(mass.sum()), "recorded_fraction": float(mass.sum() / (n * m_p))})
    return pd.DataFrame.from_records(records)


def bimodality_coefficient(values) -> float:
    r"""Sarle's bimodality coefficient of a sample.

    .. math::

        b = \frac{G_1^2 + 1}{G_2 + \dfrac{3 (n-1)^2}{(n-2)(n-3)}},

    with :math:`G_1` the bias-corrected sample skewness, :math:`G_2` the bias-corrected sample excess
    kurtosis (``scipy.stats.skew/kurtosis(bias=False)``) and :math:`n` the sample size.  For large
    :math:`n`, :math:`b \to (\gamma_1^2+1)/\beta_2 \le 1`: 1/3 for a normal, 5/9 for a uniform and 1
    for two equal point masses; :math:`b > 5/9` (:data:`BIMODALITY_THRESHOLD`) suggests bimodality
    (SAS/STAT User's Guide, 1990; Pfister et al., Front. Psychol. 4, 700 (2013),
    doi:10.3389/fpsyg.2013.00700).

    It is an indicator, not a test.  The small-sample correction makes it conservative for
    :math:`n \lesssim 10` (two equal point masses give 0.13 at n = 4 and 0.48 at n = 8), and a
    strongly skewed unimodal sample, such as :math:`S_1` pressed against 1, can exceed 5/9
    (docs/experiment.md gives simulated rates).  NaN for :math:`n < 4` or a sample without spread.
    Cost O(n).
    """
    from scipy import stats

    x = np.asarray(values, dtype=np.float64).ravel()
    n = x.size
    if n < 4 or not np.all(np.isfinite(x)) or np.ptp(x) <= 1e-12 * max(1.0, float(np.max(np.abs(x)))):
        return float("nan")
    g = float(stats.skew(x, bias=False))
    k = float(stats.kurtosis(x, fisher=True, bias=False))
    return (g * g + 1.0) / (k + 3.0 * (n - 1) ** 2 / ((n - 2) * (n - 3)))


def _sem(x: np.ndarray) -> float:
    return float(np.std(x, ddof=1) / np.sqrt(x.size)) if x.size > 1 else float("nan")


def condition_summary(trials: pd.DataFrame) -> pd.DataFrame:
    r"""Ensemble statistics per (theta_deg, t_s) from :func:`trial_observables`.

    Columns: ``theta_deg, t_s, trials, S1_mean, S1_std, S1_sem, chi_mean, chi_std, chi_sem,
    S2_mean, S2_sem, S1_bimodality`` (Sarle's coefficient, :func:`bimodality_coefficient`),
    ``S1_bimodal`` (coefficient > 5/9; None when it is undefined), ``num_dropped`` and ``mass_dropped_g`` (totals over the
    condition's trials), ``mass_dropped_mean_g`` (per trial) and ``recorded_fraction_min``.
    Standard deviations use ``ddof = 1``; the standard error is :math:`\sigma/\sqrt{n}`, NaN for
    one trial.
    """
    records = []
    for (th, tt), grp in trials.groupby(["theta_deg", "t_s"], sort=True):
        s1 = grp["S1"].to_numpy(dtype=np.float64)
        chi = grp["chi"].to_numpy(dtype=np.float64)
        s2 = grp["S2"].to_numpy(dtype=np.float64)
        bc = bimodality_coefficient(s1)
        records.append({"theta_deg": float(th), "t_s": float(tt), "trials": int(len(grp)),
                        "S1_mean": float(s1.mean()), "S1_std": float(np.std(s1, ddof=1)) if s1.size > 1 else np.nan,
                        "S1_sem": _sem(s1),
                        "chi_mean": float(chi.mean()),
                        "chi_std": float(np.std(chi, ddof=1)) if chi.size > 1 else np.nan,
                        "chi_sem": _sem(chi), "S2_mean": float(s2.mean()), "S2_sem": _sem(s2),
                        "S1_bimodality": bc, "S1_bimodal": bool(bc > BIMODALITY_THRESHOLD) if np.isfinite(bc) else None,
                        "num_dropped": int(grp["num_dropped"].sum()),
                        "mass_dropped_g": float(grp["mass_dropped_g"].sum()),
                        "mass_dropped_mean_g": float(grp["mass_dropped_g"].mean()),
                        "recorded_fraction_min": float(grp["recorded_fraction"].min())})
    return pd.DataFrame.from_records(records)


@dataclass(frozen=True)
class WeightSummary:
    """Result of :func:`summarize_weights`.

    ``clusters``: the validated table with a boolean column ``kept``; ``trials``: one row per
    trial (:func:`trial_observables`); ``conditions``: one row per (theta_deg, t_s)
    (:func:`condition_summary`); ``params``: the thresholds used.
    """

    clusters: pd.DataFrame
    trials: pd.DataFrame
    conditions: pd.DataFrame
    params: dict = field(default_factory=dict)

    @property
    def mass_dropped_g(self) -> float:
        """Total mass of the clusters dropped by the threshold, grams."""
        return float(self.clusters.loc[~self.clusters["kept"], "mass_g"].sum())

    def records(self) -> list[dict]:
        """One dict per (theta, t): theta_deg, t_s, trials, S1_mean, S1_sem, chi_mean, chi_sem,
        mass_dropped_g (NaN becomes None, for JSON)."""
        cols = ["theta_deg", "t_s", "trials", "S1_mean", "S1_sem", "chi_mean", "chi_sem", "mass_dropped_g"]
        out = []
        for rec in self.conditions[cols].to_dict(orient="records"):
            row = {}
            for k, v in rec.items():
                if k == "trials":
                    row[k] = int(v)
                else:
                    v = float(v)
                    row[k] = v if np.isfinite(v) else None
            out.append(row)
        return out


def summarize_weights(table, *, particle_mass_g=None, n_particles=None, min_mass_g: float = DEFAULT_MIN_MASS_G,
                      mass_tolerance: float = DEFAULT_MASS_TOLERANCE) -> WeightSummary:
    """Validate a cluster-weight table and compute S1, chi per trial and their ensemble statistics.

    See :func:`load_weights` for the arguments and errors, :func:`trial_observables` for the
    threshold ``min_mass_g`` (grams, default 3.5 as in the paper) and :func:`condition_summary`
    for the statistics.
    """
    clusters = load_weights(table, particle_mass_g=particle_mass_g, n_particles=n_particles,
                            mass_tolerance=mass_tolerance)
    trials = trial_observables(clusters, min_mass_g=min_mass_g)
    clusters = clusters.assign(kept=clusters["mass_g"].to_numpy() >= min_mass_g)
    params = weight_params(particle_mass_g=particle_mass_g, n_particles=n_particles, min_mass_g=min_mass_g,
                           mass_tolerance=mass_tolerance)
    return WeightSummary(clusters=clusters, trials=trials, conditions=condition_summary(trials), params=params)


def weight_params(*, particle_mass_g=None, n_particles=None, min_mass_g: float = DEFAULT_MIN_MASS_G,
                  mass_tolerance: float = DEFAULT_MASS_TOLERANCE) -> dict:
    """The parameters of :func:`summarize_weights` as its result records them (``WeightSummary.params``,
    the manifest of ``tanglenet experiment summarize``), known before the table is read.

    Parameters
    ----------
    particle_mass_g, n_particles : float, int, dict or None
        As in :func:`load_weights` (None: the table's columns).
    min_mass_g, mass_tolerance : float
        As in :func:`summarize_weights`.

    Returns
    -------
    dict
        ``min_mass_g``, ``mass_tolerance``, ``particle_mass_g``, ``n_particles`` (JSON-ready).
    """
    return {"min_mass_g": float(min_mass_g), "mass_tolerance": float(mass_tolerance),
            "particle_mass_g": _jsonable(particle_mass_g), "n_particles": _jsonable(n_particles)}


def _jsonable(value):
    if value is None:
        return "from table columns"
    if isinstance(value, Mapping):
        return {str(k): v for k, v in value.items()}
    return value
