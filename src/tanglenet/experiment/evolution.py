r"""Logarithmic time evolution: fits of Eq. 2 to the mean degree or any observable series.

Theory
------
The mean degree of vibrated C-particle networks grows logarithmically with the vibration time
(Kim, Wu & Han, Eq. 2, Fig. 2d, Extended Data Fig. 3):

.. math:: \langle k\rangle(t) = k_0 + \alpha \ln(1 + t/t_0),

with :math:`k_0 = \langle k\rangle(0)` the degree at the start, :math:`\alpha` the slope per
e-fold of time at :math:`t \gg t_0` and :math:`t_0 > 0` the crossover time.  The model is linear in
:math:`(k_0, \alpha)` at fixed :math:`t_0`; :func:`fit_log_growth` profiles :math:`t_0` on a
logarithmic grid to start the nonlinear least-squares fit (``scipy.optimize.curve_fit``, trust
region reflective, bounds :math:`t_0 > 0`).

Uncertainties and goodness of fit
---------------------------------
With per-point standard errors :math:`\sigma_j` (``sigma``; by default ``absolute_sigma=True``),
the parameter covariance is :math:`(J^T W J)^{-1}` with :math:`W = \mathrm{diag}(\sigma_j^{-2})`
and the goodness of fit is :math:`\chi^2 = \sum_j r_j^2/\sigma_j^2` with :math:`n - 3` degrees of
freedom and its p-value.  Without ``sigma`` (per-trial points) the covariance is scaled by the
residual variance :math:`\chi^2/(n-3)` (``absolute_sigma=False``) and no p-value is given.
Both are the linearised (Gauss–Newton) errors, good when the relative error of :math:`t_0` is
small; the tests check the pulls over seeds.  When all data lie at :math:`t \gg t_0` and there
is no :math:`t = 0` point, only :math:`k_0 - \alpha\ln t_0` is determined, and the errors of
:math:`k_0` and :math:`t_0` are large and strongly correlated (see ``correlation``).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np
import pandas as pd

__all__ = ["log_growth", "LogGrowthFit", "fit_log_growth", "average_series", "fit_log_growth_table"]

PARAMETERS = ("k0", "alpha", "t0")


def log_growth(t, k0: float, alpha: float, t0: float):
    r""":math:`k_0 + \alpha\ln(1 + t/t_0)` (Eq. 2); ``t`` and ``t0`` in the same unit (seconds).

    Parameters
    ----------
    t : float or array_like
        Vibration times (>= 0 for the physical model; ``log1p`` gives NaN below :math:`-t_0`).
    k0 : float
        :math:`\langle k\rangle(0)`.
    alpha : float
        Slope per e-fold of time at :math:`t \gg t_0`.
    t0 : float
        Crossover time (> 0).

    Returns
    -------
    float64 array
        The shape of ``t`` (0-d for a scalar).

    Raises
    ------
    None
        (Division by ``t0 = 0`` gives inf/NaN with a NumPy warning, not an exception.)

    References
    ----------
    Kim, Wu & Han, Nat. Commun. (2025), doi:10.1038/s41467-025-66228-3, Eq. 2, Fig. 2d and Extended Data Fig. 3.

    Examples
    --------
    >>> import numpy as np
    >>> log_growth([0.0, np.e - 1.0], 2.0, 0.5, 1.0).round(12).tolist()
    [2.0, 2.5]
    """
    return k0 + alpha * np.log1p(np.asarray(t, dtype=np.float64) / t0)


@dataclass(frozen=True)
class LogGrowthFit:
    r"""A fit of Eq. 2: parameters, 1-sigma errors, covariance, data and goodness of fit.

    ``chi2`` is :math:`\sum r_j^2/\sigma_j^2` with ``sigma``, the residual sum of squares without;
    ``p_value`` is :math:`P(\chi^2_{n-3} \ge \chi^2)` (NaN without ``sigma``); ``t0_at_bound``
    flags a :math:`t_0` at the edge of its search range (then the errors are not meaningful), and
    ``t0_relative_error`` above about 1 says the data do not determine :math:`t_0` (only
    :math:`k_0 - \alpha\ln t_0` when all :math:`t \gg t_0`, or linear growth when all
    :math:`t \ll t_0`).  A singular covariance gives infinite errors.
    """

    k0: float
    alpha: float
    t0: float
    k0_err: float
    alpha_err: float
    t0_err: float
    covariance: np.ndarray
    t: np.ndarray
    y: np.ndarray
    sigma: np.ndarray | None
    absolute_sigma: bool
    chi2: float
    dof: int
    p_value: float
    t0_at_bound: bool
    label: str = ""
    observable: str = "mean_degree"
    extra: dict = field(default_factory=dict)

    @property
    def params(self) -> np.ndarray:
        return np.array([self.k0, self.alpha, self.t0])

    @property
    def errors(self) -> np.ndarray:
        return np.array([self.k0_err, self.alpha_err, self.t0_err])

    @property
    def correlation(self) -> np.ndarray:
        d = np.sqrt(np.diag(self.covariance))
        with np.errstate(invalid="ignore", divide="ignore"):
            return self.covariance / np.outer(d, d)

    @property
    def t0_relative_error(self) -> float:
        r""":math:`\sigma_{t_0}/t_0`; above about 1 the data do not determine :math:`t_0` (see module docstring)."""
        return self.t0_err / self.t0

    @property
    def undetermined(self) -> str | None:
        r"""Why the data do not determine the fit, or None when they do: :math:`t_0` at the edge of its
        search range (data not concave in t, e.g. linear growth: :math:`\alpha` and :math:`t_0` run
        off together to absurd values), a singular covariance, or :math:`t_0` or :math:`\alpha` with
        a relative error of 1 or more.  Such a fit is no result and should not be drawn as one."""
        if self.t0_at_bound:
            return (f"t0 ran to the edge of its search range (t0 = {self.t0:.3g}, alpha = {self.alpha:.3g}): "
                    "the data are not concave in t, Eq. 2 cannot bend to them")
        if not np.all(np.isfinite(self.errors)):
            return "singular covariance: the data do not constrain the three parameters"
        if not self.t0_relative_error < 1:
            return f"t0 = {self.t0:.2g} +- {self.t0_err:.2g} s: relative error {self.t0_relative_error:.2g} >= 1"
        if not self.alpha_err < abs(self.alpha):
            return f"alpha = {self.alpha:.2g} +- {self.alpha_err:.2g}: relative error >= 1"
        return None

    @property
    def reduced_chi2(self) -> float:
        return self.chi2 / self.dof if self.dof > 0 else float("nan")

    @property
    def residuals(self) -> np.ndarray:
        """Data minus model at the data times."""
        return self.y - self.predict(self.t)

    @property
    def normalized_residuals(self) -> np.ndarray | None:
        """Residuals in units of ``sigma`` (None without ``sigma``)."""
        return None if self.sigma is None else self.residuals / self.sigma

    def predict(self, t) -> np.ndarray:
        return log_growth(t, self.k0, self.alpha, self.t0)

    def as_dict(self) -> dict:
        """Scalars only (for JSON and tables); NaN stays NaN."""
        return {"label": self.label, "observable": self.observable, "k0": self.k0, "k0_err": self.k0_err,
                "alpha": self.alpha, "alpha_err": self.alpha_err, "t0": self.t0, "t0_err": self.t0_err,
                "chi2": self.chi2, "dof": self.dof, "reduced_chi2": self.reduced_chi2, "p_value": self.p_value,
                "n_points": int(self.t.size), "weighted": self.sigma is not None,
                "absolute_sigma": self.absolute_sigma, "t0_at_bound": self.t0_at_bound,
                "t0_relative_error": self.t0_relative_error, "undetermined": self.undetermined,
                "corr_k0_t0": float(self.correlation[0, 2]), **self.extra}


def _linear_profile(t, y, w, t0_grid):
    """Best (k0, alpha) and chi2 at each fixed t0 (weighted linear least squares)."""
    best = (np.inf, None)
    sw = np.sqrt(w)
    for t0 in t0_grid:
        a = np.column_stack([np.ones_like(t), np.log1p(t / t0)]) * sw[:, None]
        coef, *_ = np.linalg.lstsq(a, y * sw, rcond=None)
        chi2 = float(np.sum((a @ coef - y * sw) ** 2))
        if chi2 < best[0]:
            best = (chi2, (float(coef[0]), float(coef[1]), float(t0)))
    return best[1]


def fit_log_growth(t, y, *, sigma=None, absolute_sigma: bool | None = None, p0=None, label: str = "",
                   observable: str = "mean_degree") -> LogGrowthFit:
    r"""Fit :math:`y(t) = k_0 + \alpha\ln(1+t/t_0)` (Eq. 2) by least squares with :math:`t_0 > 0`.

    Parameters
    ----------
    t : array (n,)
        Times, >= 0 (seconds, or any unit; :math:`t_0` comes out in the same unit).
    y : array (n,)
        Observable: mean degree, or any series (S1, eta, ...).  Repeated times are allowed
        (per-trial points).
    sigma : array (n,), optional
        1-sigma errors of ``y`` (e.g. standard errors of ensemble means), all > 0.
    absolute_sigma : bool, optional
        Treat ``sigma`` as absolute (default when ``sigma`` is given); see the module docstring.
    p0 : (k0, alpha, t0), optional
        Start values; by default the best point of a profile over 81 log-spaced :math:`t_0`.

    Returns
    -------
    LogGrowthFit

    Needs at least three distinct times, and n >= 4 points when the errors come from the scatter.
    Cost O(n) per iteration.
    """
    from scipy import optimize, stats

    t = np.asarray(t, dtype=np.float64).ravel()
    y = np.asarray(y, dtype=np.float64).ravel()
    if t.shape != y.shape:
        raise ValueError(f"t and y differ in length ({t.size} and {y.size})")
    bad = ~(np.isfinite(t) & np.isfinite(y))
    if bad.any():
        raise ValueError(f"point {int(np.flatnonzero(bad)[0])}: t and y must be finite")
    if np.any(t < 0):
        raise ValueError(f"point {int(np.flatnonzero(t < 0)[0])}: times must be >= 0")
    if np.unique(t).size < 3:
        raise ValueError(f"Eq. 2 has three parameters: need data at >= 3 distinct times, got {np.unique(t).size}")
    if sigma is not None:
        sigma = np.asarray(sigma, dtype=np.float64).ravel()
        if sigma.shape != t.shape:
            raise ValueError(f"sigma has {sigma.size} entries for {t.size} points")
        badsig = ~(np.isfinite(sigma) & (sigma > 0))
        if badsig.any():
            i = int(np.flatnonzero(badsig)[0])
            raise ValueError(f"point {i} (t = {t[i]:g}): sigma = {float(sigma[i])!r} must be finite and > 0 "
                             f"(a single trial has no standard error; fit the per-trial points instead)")
    if absolute_sigma is None:
        absolute_sigma = sigma is not None
    if absolute_sigma and sigma is None:
        raise ValueError("absolute_sigma needs sigma")
    if not absolute_sigma and t.size < 4:
        raise ValueError("errors from the scatter need at least 4 points (n - 3 >= 1 degrees of freedom)")

    tpos = t[t > 0]
    t_lo, t_hi = float(tpos.min()), float(t.max())
    lower_t0, upper_t0 = t_lo * 1e-6, t_hi * 1e6
    if p0 is None:
        w = np.ones_like(t) if sigma is None else sigma**-2
        p0 = _linear_profile(t, y, w, np.logspace(np.log10(t_lo) - 3, np.log10(t_hi) + 3, 81))
    p0 = [float(p0[0]), float(p0[1]), float(np.clip(p0[2], lower_t0 * 1.0001, upper_t0 / 1.0001))]
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", optimize.OptimizeWarning)  # singular covariance: reported as inf errors
        try:
            popt, pcov = optimize.curve_fit(log_growth, t, y, p0=p0, sigma=sigma,
                                            absolute_sigma=bool(absolute_sigma),
                                            bounds=([-np.inf, -np.inf, lower_t0], [np.inf, np.inf, upper_t0]),
                                            method="trf", x_scale="jac", max_nfev=20000)
        except RuntimeError as exc:  # no convergence
            raise ValueError(f"the fit of Eq. 2 did not converge{f' ({label})' if label else ''}: {exc}") from exc
    resid = y - log_growth(t, *popt)
    chi2 = float(np.sum((resid / sigma) ** 2)) if sigma is not None else float(np.sum(resid**2))
    dof = int(t.size - 3)
    p_value = float(stats.chi2.sf(chi2, dof)) if (sigma is not None and absolute_sigma and dof > 0) else float("nan")
    pcov = np.where(np.isfinite(pcov), pcov, np.inf)
    scale = max(float(np.max(np.abs(y))), 1e-300)
    if abs(popt[1]) <= 1e-9 * scale:
        # no growth (alpha = 0, e.g. constant data): y does not depend on t0 at all, so t0 is not
        # determined, whatever the covariance (zero for data without scatter) says
        pcov = pcov.copy()
        pcov[2, :] = pcov[:, 2] = np.inf
    err = np.sqrt(np.clip(np.diag(pcov), 0, np.inf))
    at_bound = bool(popt[2] <= lower_t0 * 1.01 or popt[2] >= upper_t0 / 1.01)
    return LogGrowthFit(k0=float(popt[0]), alpha=float(popt[1]), t0=float(popt[2]), k0_err=float(err[0]),
                        alpha_err=float(err[1]), t0_err=float(err[2]), covariance=np.asarray(pcov), t=t, y=y,
                        sigma=sigma, absolute_sigma=bool(absolute_sigma), chi2=chi2, dof=dof, p_value=p_value,
                        t0_at_bound=at_bound, label=label, observable=observable)


def average_series(t, y) -> pd.DataFrame:
    r"""Ensemble mean, standard deviation (ddof = 1), standard error and count at each distinct time.

    Parameters
    ----------
    t : array_like (n,)
        Times of the trials (repeated for trials at the same time).
    y : array_like (n,)
        The observable of each trial.

    Returns
    -------
    pandas.DataFrame
        One row per distinct time, ascending: ``t``, ``mean``, ``std`` (NaN for one trial),
        ``count`` and ``sem`` = std / sqrt(count).  NaN values of ``y`` are left out of the
        statistics of their time.

    Raises
    ------
    ValueError
        For ``t`` and ``y`` of different lengths (from pandas).

    References
    ----------
    Kim, Wu & Han, Nat. Commun. (2025), doi:10.1038/s41467-025-66228-3, Fig. 2d (ensemble averages with standard errors).

    Examples
    --------
    >>> avg = average_series([0, 0, 1, 1], [1.0, 3.0, 2.0, 2.0])
    >>> avg.to_dict("list")
    {'t': [0.0, 1.0], 'mean': [2.0, 2.0], 'std': [1.4142135623730951, 0.0], 'count': [2, 2], 'sem': [1.0, 0.0]}
    """
    df = pd.DataFrame({"t": np.asarray(t, dtype=np.float64), "y": np.asarray(y, dtype=np.float64)})
    g = df.groupby("t", sort=True)["y"]
    out = pd.DataFrame({"t": g.mean().index.to_numpy(), "mean": g.mean().to_numpy(), "std": g.std(ddof=1).to_numpy(),
                        "count": g.count().to_numpy()})
    out["sem"] = out["std"] / np.sqrt(out["count"])
    return out


def fit_log_growth_table(table: pd.DataFrame, *, value: str = "mean_degree", time: str = "t_s",
                         group: str | None = "theta_deg", sigma: str | None = None,
                         average: bool = True) -> list[LogGrowthFit]:
    r"""Fit Eq. 2 to each group of a table (one row per trial, or per averaged point).

    ``average=True``: the trials at each time are averaged and fitted with their standard errors
    as absolute ``sigma`` (each time needs >= 2 trials that differ).  ``sigma`` names a column
    of given 1-sigma errors instead (the table is then already averaged).  ``average=False``: every
    row is one point, unweighted, errors from the scatter.  ``group`` (e.g. ``theta_deg``) gives one
    fit per value; None fits the whole table.  Fits carry the group value in ``label``
    (``"theta_deg=20"``) and in ``extra`` (with ``trials`` when averaged).

    Parameters
    ----------
    table : pandas.DataFrame
        One row per trial (or per averaged point with ``sigma``).
    value : str, optional
        Keyword-only.  Column fitted (default ``"mean_degree"``).
    time : str, optional
        Keyword-only.  Time column (default ``"t_s"``, seconds).
    group : str or None, optional
        Keyword-only.  Column whose values get one fit each, sorted (default ``"theta_deg"``).
    sigma : str or None, optional
        Keyword-only.  Column of 1-sigma errors (then ``average`` is not used).
    average : bool, optional
        Keyword-only.  Average the trials at each time first (default True).

    Returns
    -------
    list of LogGrowthFit
        One per group value, in sorted order.

    Raises
    ------
    ValueError
        For a missing column, a non-finite time or value (naming the row), a time with a single
        trial when averaging, and the errors of :func:`fit_log_growth` (fewer than three distinct
        times, a zero standard error, no convergence, ...).

    References
    ----------
    Kim, Wu & Han, Nat. Commun. (2025), doi:10.1038/s41467-025-66228-3, Eq. 2, Fig. 2d and Extended Data Fig. 3a-c (fit parameters against theta).

    Examples
    --------
    >>> import pandas as pd
    >>> t = [0.0, 1.0, 3.0, 10.0, 30.0]
    >>> tab = pd.DataFrame({"t_s": t, "mean_degree": log_growth(t, 2.0, 0.5, 1.0)})
    >>> fit, = fit_log_growth_table(tab, group=None, average=False)
    >>> round(fit.k0, 6), round(fit.alpha, 6), round(fit.t0, 6)
    (2.0, 0.5, 1.0)
    """
    for col in [value, time] + ([group] if group else []) + ([sigma] if sigma else []):
        if col not in table.columns:
            raise ValueError(f"the table has no column {col!r}; found {', '.join(map(str, table.columns))}")
    groups = [("", table)] if group is None else list(table.groupby(group, sort=True))
    fits = []
    for key, grp in groups:
        label = "" if group is None else f"{group}={key:g}" if isinstance(key, (int, float)) else f"{group}={key}"
        t = pd.to_numeric(grp[time], errors="coerce").to_numpy(dtype=np.float64)
        y = pd.to_numeric(grp[value], errors="coerce").to_numpy(dtype=np.float64)
        bad = ~(np.isfinite(t) & np.isfinite(y))
        if bad.any():
            i = grp.index[int(np.flatnonzero(bad)[0])]
            raise ValueError(f"row {int(i) + 1}: {time} and {value} must be finite numbers")
        extra = {} if group is None else {group: key}
        if sigma is not None:
            s = pd.to_numeric(grp[sigma], errors="coerce").to_numpy(dtype=np.float64)
            fit = fit_log_growth(t, y, sigma=s, label=label, observable=value)
        elif average:
            avg = average_series(t, y)
            few = avg["count"] < 2
            if few.any():
                raise ValueError(f"{label or 'table'}: {int(few.sum())} time(s) (first t = {avg['t'][few].iloc[0]:g}) "
                                 f"have a single trial, so no standard error; fit the per-trial points "
                                 f"(average=False, --per-trial) or give a sigma column")
            fit = fit_log_growth(avg["t"].to_numpy(), avg["mean"].to_numpy(), sigma=avg["sem"].to_numpy(),
                                 label=label, observable=value)
            extra["trials"] = int(avg["count"].sum())
        else:
            fit = fit_log_growth(t, y, label=label, observable=value)
        fits.append(replace(fit, extra=extra))
    return fits
