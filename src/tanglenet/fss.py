r"""Finite-size scaling: thresholds, data collapse, eta(<k>; N) fits, excluded volumes.

Ansatz (Kim, Wu & Han, Eqs. 3, 4): near :math:`\eta_c`, with :math:`\bar\nu = d\nu`,

.. math::

    S_i \simeq N^{-\beta/\bar\nu}\,\tilde S_i\big((\eta-\eta_c)N^{1/\bar\nu}\big), \qquad
    \chi \simeq N^{\gamma/\bar\nu}\,\tilde\chi\big((\eta-\eta_c)N^{1/\bar\nu}\big),

so :math:`S_2/S_1` is independent of :math:`N` at :math:`\eta_c` (paper, Fig. 4b; Almeira et al.
2020): curves for different :math:`N` cross there.  The same holds for wrapping probabilities
:math:`R_L(\eta)` in periodic boxes (Newman & Ziff 2001), whose pairwise crossings converge as
:math:`L^{-1/\nu-\omega}` and whose sample-averaged thresholds
:math:`\langle\eta_w\rangle_L = \eta_c + a L^{-1/\nu}+\dots` (Lorenz & Ziff 2001).

Densities are the model's reduced density :math:`\eta = n v_{\rm ex}` (= :math:`\langle k\rangle_c`
for large periodic systems).  Reference exponents of 3D percolation: :data:`EXPONENTS_3D`.
All uncertainties are one standard deviation; bootstrap resamples trials (grid sweeps) or
whole sweeps (single-pass curves), with a fixed seed.
"""

from __future__ import annotations

import warnings

import numpy as np
import pandas as pd
from scipy import optimize, special

from . import reference
from .observables import fit_cluster_exponent, pooled_cluster_sizes
from .shapes import get_shape
from .random import make_rng
from .spanning import SPAN_KINDS

__all__ = ["EXPONENTS_3D", "LITERATURE", "curve_crossings", "ratio_threshold", "nz_ratio_threshold",
           "wrapping_threshold", "scaled", "collapse_quality", "collapse", "fit_collapse",
           "fit_density_vs_degree", "effective_density", "mean_degree_at", "excluded_volume_mc",
           "extrapolate", "spanning_threshold", "fit_tau_corrected", "combine_pairs", "fit_collapse_systematics"]

#: 3D percolation exponents and published thresholds (:mod:`tanglenet.reference`).
EXPONENTS_3D = reference.EXPONENTS_3D
LITERATURE = reference.THRESHOLDS


# ---------------------------------------------------------------------------------------
# Crossings
# ---------------------------------------------------------------------------------------

def curve_crossings(x, ya, yb) -> np.ndarray:
    """All x where the piecewise-linear curves ya(x), yb(x) cross (sign changes of ya - yb).

    Parameters
    ----------
    x : (k,) array
        Common abscissae, increasing.
    ya, yb : (k,) arrays
        The two curves (NaN points are skipped).

    Returns
    -------
    (c,) array
        Crossing abscissae by linear interpolation, in increasing order.

    Examples
    --------
    >>> curve_crossings([0.0, 1.0, 2.0], [0.0, 1.0, 2.0], [2.0, 1.5, 1.0]).round(6).tolist()
    [1.333333]
    """
    x = np.asarray(x, dtype=np.float64)
    d = np.asarray(ya, dtype=np.float64) - np.asarray(yb, dtype=np.float64)
    ok = np.isfinite(d)
    x, d = x[ok], d[ok]
    out = []
    for i in range(len(d) - 1):
        if d[i] == 0:
            out.append(x[i])
        elif d[i] * d[i + 1] < 0:
            out.append(x[i] - d[i] * (x[i + 1] - x[i]) / (d[i + 1] - d[i]))
    if len(d) and d[-1] == 0:
        out.append(x[-1])
    return np.asarray(out)


def _pick(crossings: np.ndarray, near: float | None, x, d) -> float:
    if crossings.size == 0:
        return np.nan
    if near is not None and np.isfinite(near):
        return float(crossings[np.argmin(np.abs(crossings - near))])
    if crossings.size == 1:
        return float(crossings[0])
    # the steepest sign change (noise crossings are shallow)
    slopes = np.abs(np.interp(crossings + 1e-9, x, d) - np.interp(crossings - 1e-9, x, d))
    return float(crossings[np.argmax(slopes)])


def _ratio_curves(mats: dict, idx: dict | None):
    """mean(num)/mean(den) per size from (T, n_eta) matrices, rows resampled by idx."""
    out = {}
    for n, (num, den) in mats.items():
        if idx is not None:
            num = num[idx[n]]
            den = den[idx[n]]
        with np.errstate(invalid="ignore", divide="ignore"), warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            out[n] = np.nanmean(num, axis=0) / np.nanmean(den, axis=0)
    return out


def _fit_root(x, d, degree: int) -> float:
    """Root of the least-squares polynomial of ``degree`` through d(x) inside [x.min(), x.max()]
    (the one nearest the centre of the range; NaN when there is none).  With fewer than degree + 2
    finite points the degree is lowered so that one degree of freedom is left (NaN below 3 points);
    where the polynomial has no root in the range, the straight-line fit's root is taken."""
    ok = np.isfinite(d)
    degree = min(degree, int(ok.sum()) - 2)   # coarse grids (the tiny scale): a lower degree, >= 1 dof
    if degree < 1:
        return np.nan
    xc = 0.5 * (x.min() + x.max())
    for deg in dict.fromkeys((degree, 1)):    # no root of the polynomial in the window: the straight line
        coef = np.polyfit(x[ok] - xc, d[ok], deg)
        r = np.roots(coef)
        r = r[np.abs(r.imag) < 1e-12].real + xc
        r = r[(r >= x.min()) & (r <= x.max())]
        if r.size:
            return float(r[np.argmin(np.abs(r - xc))])
    return np.nan


def combine_pairs(values, errors, boots=None) -> dict:
    r"""Inverse-variance mean of the pair crossings, its error scaled by the Birge ratio.

    The crossings of consecutive sizes scatter by more than their statistical errors where
    corrections to scaling differ from pair to pair (walled cubes: 2.07-2.15 at 1000 trials per
    point, docs/ensembles.md); the error of the mean is the larger of its statistical error (the
    bootstrap spread of the mean when ``boots`` is given, which keeps the correlation of pairs
    sharing a size) and that error times :math:`\sqrt{\chi^2/\mathrm{dof}}`.

    Parameters
    ----------
    values, errors : (k,) arrays
        Pair crossings and their standard deviations (non-finite entries dropped).
    boots : (B, k) array, optional
        Bootstrap replicas of the pair crossings.

    Returns
    -------
    dict
        ``eta_c``, ``eta_c_err``, ``eta_c_err_stat``, ``chi2``, ``dof``, ``birge`` and ``pairs_used``.

    Examples
    --------
    >>> r = combine_pairs([2.0, 2.2], [0.01, 0.01])
    >>> round(r["eta_c"], 6), round(r["eta_c_err"], 6), r["dof"]
    (2.1, 0.1, 1)
    """
    v = np.asarray(values, dtype=np.float64)
    e = np.asarray(errors, dtype=np.float64)
    ok = np.isfinite(v) & np.isfinite(e) & (e > 0)
    if not ok.any():
        return {"eta_c": np.nan, "eta_c_err": np.nan, "eta_c_err_stat": np.nan, "chi2": np.nan, "dof": 0,
                "birge": np.nan, "pairs_used": 0}
    w = 1.0 / e[ok] ** 2
    mean = float(np.sum(w * v[ok]) / w.sum())
    stat = float(1.0 / np.sqrt(w.sum()))
    if boots is not None:
        b = np.asarray(boots, dtype=np.float64)[:, ok]
        good = np.all(np.isfinite(b), axis=1)
        if good.sum() >= 10:
            bm = (b[good] * w).sum(axis=1) / w.sum()
            stat = float(np.std(bm, ddof=1))
    chi2 = float(np.sum(w * (v[ok] - mean) ** 2))
    dof = int(ok.sum()) - 1
    birge = float(np.sqrt(max(1.0, chi2 / dof))) if dof > 0 else 1.0
    return {"eta_c": mean, "eta_c_err": stat * birge, "eta_c_err_stat": stat, "chi2": chi2, "dof": dof,
            "birge": birge, "pairs_used": int(ok.sum())}


def _crossing_analysis(x, mats: dict, *, n_boot: int, seed: int, window=None, correction: float = 1 / 3,
                       halfwidth: float | None = None, fit_degree: int | None = None) -> dict:
    sizes = sorted(mats)
    if len(sizes) < 2:
        raise ValueError("a crossing needs at least two sizes N")
    x = np.asarray(x, dtype=np.float64)
    sel = np.ones(len(x), bool) if window is None else (x >= window[0]) & (x <= window[1])
    x = x[sel]
    mats = {n: (a[:, sel], b[:, sel]) for n, (a, b) in mats.items()}
    if fit_degree is not None:
        return _crossing_fit(x, mats, sizes, n_boot=n_boot, seed=seed, correction=correction, degree=int(fit_degree))

    def local_root(d, centre):
        """Root of the least-squares line through d within +-halfwidth of centre (noise-robust)."""
        if not np.isfinite(centre) or halfwidth is None:
            return centre
        sel = np.isfinite(d) & (np.abs(x - centre) <= halfwidth)
        if sel.sum() < 3:
            return centre
        slope, icpt = np.polyfit(x[sel] - centre, d[sel], 1)
        if slope == 0:
            return np.nan
        return centre - icpt / slope

    def pairs_of(curves, near, centres=None):
        res = []
        for k, (a, b) in enumerate(zip(sizes[:-1], sizes[1:])):
            d = curves[b] - curves[a]
            if centres is None:
                c = curve_crossings(x, curves[b], curves[a])
                raw = _pick(c, None if near is None else near[k], x, d)
                res.append(local_root(d, raw))
            else:
                res.append(local_root(d, centres[k]))
        return np.asarray(res)

    base = _ratio_curves(mats, None)
    point = pairs_of(base, None)
    rng = np.random.default_rng(seed)
    boots = np.full((n_boot, len(point)), np.nan)
    for b in range(n_boot):
        idx = {n: rng.integers(0, mats[n][0].shape[0], mats[n][0].shape[0]) for n in sizes}
        boots[b] = pairs_of(_ratio_curves(mats, idx), point, centres=point if halfwidth is not None else None)
    perr = np.nanstd(boots, axis=0, ddof=1)
    good = np.isfinite(point)
    combined = float(np.mean(point[good])) if good.any() else np.nan
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        comb_boot = np.nanmean(boots[:, good], axis=1) if good.any() else np.full(n_boot, np.nan)
    pairs = [{"n_small": int(a), "n_large": int(b), "eta_cross": float(c), "eta_cross_err": float(e)}
             for a, b, c, e in zip(sizes[:-1], sizes[1:], point, perr)]
    npair = np.array([np.sqrt(a * b) for a, b in zip(sizes[:-1], sizes[1:])], dtype=np.float64)
    extra = extrapolate(npair, point, perr, exponent=correction) if len(sizes) >= 3 else None
    return {"eta_c": pairs[-1]["eta_cross"], "eta_c_err": pairs[-1]["eta_cross_err"],
            "estimate": "crossing of the two largest N",
            "mean_of_pairs": {"eta_c": combined, "eta_c_err": float(np.nanstd(comb_boot, ddof=1))},
            "extrapolated": None if extra is None else {
                **extra, "model": f"eta_cross(N) = eta_c + b N^-{correction:.4g} (N: geometric mean of the pair)"},
            "pairs": pairs, "n_boot": n_boot, "bootstrap_seed": seed, "sizes": [int(n) for n in sizes]}


def _crossing_fit(x, mats: dict, sizes, *, n_boot: int, seed: int, correction: float, degree: int) -> dict:
    """Pair crossings as roots of a polynomial fit of the ratio difference over the whole window;
    every bootstrap replica (trials resampled per size) repeats the same fit, so its spread is the
    error of the estimator as used (no pick near the point estimate)."""
    def pairs_of(curves):
        return np.array([_fit_root(x, curves[b] - curves[a], degree) for a, b in zip(sizes[:-1], sizes[1:])])

    point = pairs_of(_ratio_curves(mats, None))
    rng = np.random.default_rng(seed)
    boots = np.full((n_boot, len(point)), np.nan)
    for b in range(n_boot):
        idx = {n: rng.integers(0, mats[n][0].shape[0], mats[n][0].shape[0]) for n in sizes}
        boots[b] = pairs_of(_ratio_curves(mats, idx))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        # half the central 68 % interval: robust against the replicas whose root left the window
        q16, q84 = np.nanpercentile(boots, [15.87, 84.13], axis=0) if n_boot >= 2 else (np.nan, np.nan)
    perr = 0.5 * (np.asarray(q84) - np.asarray(q16))
    lost = np.mean(~np.isfinite(boots), axis=0) if n_boot else np.zeros(len(point))
    pairs = [{"n_small": int(a), "n_large": int(b), "eta_cross": float(c), "eta_cross_err": float(e),
              "bootstrap_without_root": float(f)}
             for a, b, c, e, f in zip(sizes[:-1], sizes[1:], point, perr, lost)]
    comb = combine_pairs(point, perr, boots)
    npair = np.array([np.sqrt(a * b) for a, b in zip(sizes[:-1], sizes[1:])], dtype=np.float64)
    extra = extrapolate(npair, point, perr, exponent=correction) if len(sizes) >= 3 else None
    return {"eta_c": pairs[-1]["eta_cross"], "eta_c_err": pairs[-1]["eta_cross_err"],
            "estimate": "crossing of the two largest N",
            "mean_of_pairs": {**comb, "model": "inverse-variance mean of the pair crossings, error scaled by the "
                                               "Birge ratio sqrt(chi2/dof) when > 1"},
            "extrapolated": None if extra is None else {
                **extra, "model": f"eta_cross(N) = eta_c + b N^-{correction:.4g} (N: geometric mean of the pair)"},
            "pairs": pairs, "n_boot": n_boot, "bootstrap_seed": seed, "sizes": [int(n) for n in sizes],
            "fit_degree": degree, "window_points": int(len(x)),
            "crossing_method": f"root of a degree-{degree} least-squares polynomial of the ratio difference over "
                               "the window; bootstrap over trials repeats the fit"}


def _matrices(trials: pd.DataFrame, num: str, den: str):
    mats = {}
    etas = np.sort(trials["eta"].unique())
    for n, g in trials.groupby("n"):
        a = g.pivot_table(index="trial", columns="eta", values=num, aggfunc="first").reindex(columns=etas)
        b = g.pivot_table(index="trial", columns="eta", values=den, aggfunc="first").reindex(columns=etas)
        mats[int(n)] = (a.to_numpy(np.float64), b.to_numpy(np.float64))
    return etas, mats


def ratio_threshold(trials: pd.DataFrame, *, numerator: str = "S2", denominator: str = "S1", n_boot: int = 400,
                    seed: int = 0, window=None, correction: float | None = None,
                    halfwidth: float | None = None, fit_degree: int | None = None) -> dict:
    r"""eta_c from the crossings of :math:`\langle S_2\rangle/\langle S_1\rangle` for consecutive N (Fig. 4b).

    ``trials``: per-trial rows of one model and boundary (columns n, eta, trial, S1, S2).
    ``eta_c`` is the crossing of the two largest N and ``eta_c_err`` its standard deviation over
    ``n_boot`` bootstrap resamplings of the trials of each N.  Each crossing is the root of the
    least-squares line through the difference of the two curves within ``halfwidth`` of the
    first sign change (the steepest one): near eta_c the curves of large N are nearly parallel
    and noisy, and a plain sign change would jump between noise crossings.  ``halfwidth=None``
    (the default) uses the raw sign change; a finite halfwidth can make bootstrap roots unstable
    where the two curves are parallel.  Also returned: every
    consecutive-pair crossing with its error (``pairs``), their mean (``mean_of_pairs``) and
    their extrapolation :math:`\eta_\times(N) = \eta_c + bN^{-x}` (``extrapolated``) with
    ``correction`` = x: default 1/3 in non-periodic boxes (the wall deficit of <k> falls like
    :math:`N^{-1/3}`) and :math:`(1/\nu + \omega)/3` in periodic ones.

    Parameters
    ----------
    trials : DataFrame
        Columns n, eta, trial and the two observables (one model and boundary).
    numerator, denominator : str
    n_boot, seed : int
        Bootstrap resamplings and their seed.
    window : (lo, hi), optional
        Densities where crossings are searched.
    correction : float, optional
    halfwidth : float, optional
    fit_degree : int, optional
        When given (needs ``window``), each crossing is the root of a least-squares polynomial of
        this degree through the difference of the two ratio curves over the whole window, and every
        bootstrap replica repeats that fit (error: half the central 68 % interval of the replicas);
        ``mean_of_pairs`` is then the inverse-variance mean of the pairs with a Birge-scaled error
        (:func:`combine_pairs`).  Noise crossings of sparse curves cannot capture this estimator.

    Returns
    -------
    dict
        ``eta_c``, ``eta_c_err``, ``pairs``, ``mean_of_pairs``, ``extrapolated`` and the settings.

    Raises
    ------
    ValueError
        For a missing column, fewer than two N, or a table mixing models or boundaries.

    References
    ----------
    Kim, Wu & Han, Nat. Commun. (2025), doi:10.1038/s41467-025-66228-3, Fig. 4b; J. Almeira et al., Phys. Rev. E 101, 012306 (2020).

    Examples
    --------
    >>> import pandas as pd
    >>> rows = [dict(n=n, eta=e / 10, trial=t, S1=1.0, S2=0.5 + (e / 10 - 2.0) * n / 100)
    ...         for n in (100, 200) for e in range(18, 23) for t in range(3)]
    >>> round(ratio_threshold(pd.DataFrame(rows), n_boot=5)["eta_c"], 6)
    2.0
    """
    for col in ("n", "eta", "trial", numerator, denominator):
        if col not in trials.columns:
            raise ValueError(f"the trial table has no column {col!r}")
    _single_group(trials)
    etas, mats = _matrices(trials, numerator, denominator)
    if correction is None:
        periodic = bool(trials["periodic"].iloc[0]) if "periodic" in trials.columns else False
        correction = (1 / EXPONENTS_3D["nu"] + EXPONENTS_3D["omega"]) / 3 if periodic else 1 / 3
    out = _crossing_analysis(etas, mats, n_boot=n_boot, seed=seed, window=window, correction=correction,
                             halfwidth=halfwidth, fit_degree=fit_degree)
    out["method"] = f"{numerator}/{denominator} crossing"
    out["halfwidth"] = halfwidth
    return out


def _single_group(trials: pd.DataFrame) -> None:
    for col in ("model", "periodic"):
        if col in trials.columns and trials[col].nunique() > 1:
            raise ValueError(f"the table mixes several values of {col!r}; select one group first")


def nz_ratio_threshold(curves: pd.DataFrame, *, ensemble: str = "poisson", numerator: str = "S2",
                       denominator: str = "S1", n_boot: int = 400, seed: int = 0, window=None,
                       halfwidth: float | None = None, fit_degree: int | None = None) -> dict:
    """S2/S1 crossings of single-pass curves (``load_nz(...)["curves"]``); bootstrap over whole sweeps.

    Parameters
    ----------
    curves : DataFrame
        ``load_nz(...)["curves"]``: size, sample, n, ensemble, eta and the observables.
    ensemble : {"poisson", "fixed_m"}
    numerator, denominator : str
    n_boot, seed : int
    window : (lo, hi), optional
    halfwidth : float, optional
    fit_degree : int, optional
        As in :func:`ratio_threshold`.

    Returns
    -------
    dict
        As :func:`ratio_threshold`.

    Raises
    ------
    ValueError
        When no curve has the ensemble.

    Examples
    --------
    >>> import pandas as pd
    >>> rows = [dict(size=n, sample=t, n=n, ensemble="poisson", eta=e / 10, S1=1.0, S2=0.5 + (e / 10 - 2.0) * n / 100)
    ...         for n in (100, 200) for e in range(18, 23) for t in range(3)]
    >>> round(nz_ratio_threshold(pd.DataFrame(rows), n_boot=5)["eta_c"], 6)
    2.0
    """
    c = curves[curves["ensemble"] == ensemble]
    if len(c) == 0:
        raise ValueError(f"no curves of ensemble {ensemble!r}")
    t = c.rename(columns={"sample": "trial"})
    etas, mats = _matrices(t, numerator, denominator)
    periodic = "wrap_any" in c.columns
    corr = (1 / EXPONENTS_3D["nu"] + EXPONENTS_3D["omega"]) / 3 if periodic else 1 / 3
    out = _crossing_analysis(etas, mats, n_boot=n_boot, seed=seed, window=window, correction=corr,
                             halfwidth=halfwidth, fit_degree=fit_degree)
    out["halfwidth"] = halfwidth
    out["method"] = f"{numerator}/{denominator} crossing of single-pass {ensemble} curves"
    return out


# ---------------------------------------------------------------------------------------
# Wrapping
# ---------------------------------------------------------------------------------------

def extrapolate(sizes, values, errors, *, exponent: float, free_exponent: bool = False) -> dict:
    r"""Weighted fit :math:`y(L) = y_\infty + a L^{-x}`; returns y_inf (eta_c), its error, a, chi2.

    ``sizes`` are linear sizes L; errors are scaled by sqrt(chi2/dof) when that exceeds 1.
    With ``free_exponent`` x is fitted too (needs >= 4 sizes); where that fit does not converge
    the fixed-x fit is returned with the reason under ``free_exponent_error``.

    Parameters
    ----------
    sizes, values, errors : (k,) arrays
        Linear sizes L, estimates and their standard deviations (non-finite or zero errors dropped).
    exponent : float
        The correction exponent x.
    free_exponent : bool
        Fit x as well (needs >= 4 sizes).

    Returns
    -------
    dict
        ``eta_c`` (:math:`y_\infty`), ``eta_c_err``, ``amplitude``, ``exponent``, ``chi2``, ``dof``.

    References
    ----------
    C. D. Lorenz & R. M. Ziff, J. Chem. Phys. 114, 3659 (2001).

    Examples
    --------
    >>> import numpy as np
    >>> L = np.array([10.0, 20.0, 40.0])
    >>> r = extrapolate(L, 2.0 + 3.0 * L ** -1.0, np.full(3, 0.01), exponent=1.0)
    >>> round(r["eta_c"], 9), round(r["amplitude"], 9), r["dof"]
    (2.0, 3.0, 1)
    """
    L = np.asarray(sizes, dtype=np.float64)
    y = np.asarray(values, dtype=np.float64)
    e = np.asarray(errors, dtype=np.float64)
    ok = np.isfinite(y) & np.isfinite(e) & (e > 0)
    L, y, e = L[ok], y[ok], e[ok]
    failed = {}
    if free_exponent and len(L) >= 4:
        f = lambda L_, yi, a, x: yi + a * L_ ** (-x)  # noqa: E731
        p0 = [y[-1], (y[0] - y[-1]) * L[0] ** exponent, exponent]
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", optimize.OptimizeWarning)
                p, cov = optimize.curve_fit(f, L, y, p0=p0, sigma=e, absolute_sigma=True, maxfev=20000)
            res = (y - f(L, *p)) / e
            chi2 = float(res @ res)
            dof = len(L) - 3
            scale = max(1.0, chi2 / dof) if dof > 0 else 1.0
            return {"eta_c": float(p[0]), "eta_c_err": float(np.sqrt(cov[0, 0] * scale)), "amplitude": float(p[1]),
                    "exponent": float(p[2]), "exponent_err": float(np.sqrt(cov[2, 2] * scale)), "chi2": chi2,
                    "dof": dof}
        except (RuntimeError, ValueError) as exc:   # no convergence: the fixed-exponent fit, and why
            failed = {"free_exponent_error": f"{type(exc).__name__}: {exc}"}
    if len(L) < 2:
        return {"eta_c": float(y[0]) if len(y) else np.nan, "eta_c_err": float(e[0]) if len(e) else np.nan,
                "amplitude": np.nan, "exponent": exponent, "chi2": np.nan, "dof": 0, **failed}
    A = np.column_stack([np.ones_like(L), L ** (-exponent)])
    W = 1.0 / e**2
    cov = np.linalg.inv(A.T @ (A * W[:, None]))
    p = cov @ (A.T @ (W * y))
    res = (y - A @ p) / e
    chi2 = float(res @ res)
    dof = len(L) - 2
    scale = max(1.0, chi2 / dof) if dof > 0 else 1.0
    return {"eta_c": float(p[0]), "eta_c_err": float(np.sqrt(cov[0, 0] * scale)), "amplitude": float(p[1]),
            "exponent": float(exponent), "chi2": chi2, "dof": dof, **failed}


def wrapping_threshold(samples: pd.DataFrame, *, kind: str = "any", n_boot: int = 400, seed: int = 0,
                       nu: float = EXPONENTS_3D["nu"], omega: float = EXPONENTS_3D["omega"],
                       bracket=None, censored: str = "raise") -> dict:
    r"""eta_c from wrapping in periodic single-pass sweeps (``load_nz(...)["samples"]``).

    ``kind``: ``any``, ``all``, ``x``, ``y``, ``z`` (``one`` averages x, y, z).  Two estimates:

    * ``crossing``: :math:`R_L(\eta)` at fixed density is the sample mean of
      :math:`P(m \ge m_w)` for :math:`m \sim \mathrm{Poisson}(\eta V/v_{\rm ex})` (exact
      regularised gamma); consecutive sizes cross at :math:`\eta_\times(L)`, extrapolated as
      :math:`\eta_c + b L^{-(1/\nu+\omega)}` (L = geometric mean of the pair);
    * ``mean``: the sample mean of the wrapping density :math:`m_w v_{\rm ex}/V` per size,
      extrapolated as :math:`\eta_c + a L^{-1/\nu}`.

    Bootstrap over sweeps gives each crossing's error.  Returns a dict with both estimates,
    per-size values and the fit parameters.

    A sweep that never wrapped (first index 0) is refused (``censored="raise"``) or, with
    ``censored="beyond"``, taken as wrapping beyond its last object: it adds nothing to
    :math:`R_L(\eta)`, which is exact up to :math:`P(\mathrm{Poisson}(\lambda) > N)`, negligible
    well below the sweep's largest density (at 0.77 of it, 6 sigma for N = 500); the ``mean``
    estimate, biased by such sweeps, is then NaN with the reason under ``error``.

    Parameters
    ----------
    samples : DataFrame
        ``load_nz(...)["samples"]`` of periodic sweeps: size, n, volume, excluded_volume and
        first_wrap_{any,x,y,z,all}.
    kind : {"any", "all", "x", "y", "z", "one"}
    n_boot, seed : int
    nu, omega : float
        Exponents of the extrapolations (3D percolation by default).
    bracket : (lo, hi), optional
    censored : {"raise", "beyond"}

    Returns
    -------
    dict
        ``crossing`` and ``mean`` estimates (each with ``eta_c``, ``eta_c_err`` and its fit),
        ``pairs_mean`` (the pair crossings combined without extrapolation, :func:`combine_pairs`),
        ``nu``, ``omega``.

    Raises
    ------
    ValueError
        For a table without the wrapping columns, fewer than two sizes, or (``censored="raise"``)
        sweeps that never wrapped.

    References
    ----------
    Kim, Wu & Han, Nat. Commun. (2025), doi:10.1038/s41467-025-66228-3; M. E. J. Newman & R. M. Ziff, Phys. Rev. E 64, 016706 (2001); C. D. Lorenz & R. M. Ziff,
    J. Chem. Phys. 114, 3659 (2001).

    Examples
    --------
    >>> import pandas as pd
    >>> from tanglenet.sweep import sample_sweep
    >>> rows = []
    >>> for i, n in enumerate((400, 800)):
    ...     for k in range(4):
    ...         sw = sample_sweep("sphere", n, max_density=4.5, periodic=True, rng=100 * i + k)
    ...         rows.append({"size": i, "n": n, "volume": sw.box.volume, "excluded_volume": sw.excluded_volume,
    ...                      **{f"first_wrap_{d}": v for d, v in sw.first_wrap.items()}})
    >>> w = wrapping_threshold(pd.DataFrame(rows), n_boot=5)
    >>> 2.0 < w["mean"]["per_size"][1]["mean_eta_wrap"] < 4.5
    True
    """
    if censored not in ("raise", "beyond"):
        raise ValueError(f"censored must be 'raise' or 'beyond', got {censored!r}")
    cols = ["x", "y", "z"] if kind == "one" else [kind]
    for c in cols:
        if f"first_wrap_{c}" not in samples.columns:
            raise ValueError(f"no wrapping data ({kind!r}); was the sweep periodic?")
    sizes = sorted(samples["size"].unique())
    if len(sizes) < 2:
        raise ValueError("wrapping crossings need at least two sizes")
    groups = []
    for s in sizes:
        g = samples[samples["size"] == s]
        first = np.stack([g[f"first_wrap_{c}"].to_numpy(np.float64) for c in cols])  # (k, T)
        vol = float(g["volume"].iloc[0])
        vex = float(g["excluded_volume"].iloc[0])
        groups.append({"n": int(g["n"].iloc[0]), "L": vol ** (1 / 3), "first": first, "scale": vol / vex})
    never = [int(np.count_nonzero(np.any(g["first"] <= 0, axis=0))) for g in groups]
    if any(never):
        if censored == "raise":
            raise ValueError("some sweeps never wrapped: raise the largest density of the sweep")
        for g in groups:
            g["first"] = np.where(g["first"] <= 0, np.inf, g["first"])   # gammainc(inf, lam) = 0

    def curve(g, idx, eta):
        f = g["first"][:, idx] if idx is not None else g["first"]
        lam = np.atleast_1d(eta) * g["scale"]
        return np.mean([special.gammainc(row[:, None], lam[None, :]).mean(axis=0) for row in f], axis=0)

    def span(ga, gb):
        if bracket is not None:
            return bracket
        w = np.concatenate([(ga["first"] / ga["scale"]).ravel(), (gb["first"] / gb["scale"]).ravel()])
        w = w[np.isfinite(w)]
        return float(w.min()), float(w.max())

    def crossing(ga, gb, ia, ib, near=None):
        lo, hi = span(ga, gb)
        xs = np.linspace(lo, hi, 80)
        d = curve(gb, ib, xs) - curve(ga, ia, xs)
        c = curve_crossings(xs, d, np.zeros_like(d))
        if c.size == 0:
            return np.nan
        c0 = _pick(c, near, xs, d)
        k = int(np.clip(np.searchsorted(xs, c0), 1, len(xs) - 1))
        fa = lambda e: float(curve(gb, ib, e)[0] - curve(ga, ia, e)[0])  # noqa: E731
        try:
            return float(optimize.brentq(fa, xs[k - 1], xs[k], xtol=1e-7))
        except ValueError:
            return c0

    point = np.array([crossing(a, b, None, None) for a, b in zip(groups[:-1], groups[1:])])
    rng = np.random.default_rng(seed)
    boots = np.full((n_boot, len(point)), np.nan)
    for bi in range(n_boot):
        idx = [rng.integers(0, g["first"].shape[1], g["first"].shape[1]) for g in groups]
        boots[bi] = [crossing(a, b, ia, ib, near=p) for a, b, ia, ib, p in
                     zip(groups[:-1], groups[1:], idx[:-1], idx[1:], point)]
    perr = np.nanstd(boots, axis=0, ddof=1)
    Lpair = np.array([np.sqrt(a["L"] * b["L"]) for a, b in zip(groups[:-1], groups[1:])])
    cross_fit = extrapolate(Lpair, point, perr, exponent=1 / nu + omega)
    pairs = [{"n_small": a["n"], "n_large": b["n"], "eta_cross": float(c), "eta_cross_err": float(e)}
             for a, b, c, e in zip(groups[:-1], groups[1:], point, perr)]
    # mean wrapping density per size
    Ls = np.array([g["L"] for g in groups])
    if any(never):
        why = f"sweeps that never wrapped per size {never}: the mean wrapping density would be biased"
        mean_fit = {"eta_c": np.nan, "eta_c_err": np.nan, "error": why}
        mean_free = None
        means = errs = np.full(len(groups), np.nan)
    else:
        means = np.array([np.mean(g["first"] / g["scale"]) for g in groups])
        # the k directions of one sweep are correlated: error from per-sweep averages
        errs = np.array([np.std(np.mean(g["first"], axis=0) / g["scale"], ddof=1) / np.sqrt(g["first"].shape[1])
                         for g in groups])
        mean_fit = extrapolate(Ls, means, errs, exponent=1 / nu)
        mean_free = extrapolate(Ls, means, errs, exponent=1 / nu, free_exponent=True) if len(Ls) >= 4 else None
    per_size = [{"n": g["n"], "L": float(g["L"]), "samples": int(g["first"].shape[1]), "never": k,
                 "mean_eta_wrap": float(m), "mean_eta_wrap_err": float(e)}
                for g, m, e, k in zip(groups, means, errs, never)]
    return {
        "kind": kind,
        "crossing": {"eta_c": cross_fit["eta_c"], "eta_c_err": cross_fit["eta_c_err"], "fit": cross_fit,
                     "pairs": pairs, "largest_pair": pairs[-1],
                     "model": "eta_cross(L) = eta_c + b L^-(1/nu + omega)"},
        "mean": {"eta_c": mean_fit["eta_c"], "eta_c_err": mean_fit["eta_c_err"], "fit": mean_fit,
                 "fit_free_exponent": mean_free,
                 "per_size": per_size, "model": "<eta_wrap>(L) = eta_c + a L^(-1/nu)",
                 **({"error": mean_fit["error"]} if "error" in mean_fit else {})},
        "pairs_mean": {**combine_pairs(point, perr, boots),
                       "model": "inverse-variance mean of the pair crossings (bootstrap keeps the correlation of "
                                "pairs sharing a size), error scaled by the Birge ratio when > 1"},
        "nu": nu, "omega": omega, "n_boot": n_boot, "bootstrap_seed": seed,
    }


# ---------------------------------------------------------------------------------------
# Data collapse
# ---------------------------------------------------------------------------------------

def scaled(summary: pd.DataFrame, quantity: str, *, eta_c: float, nu_bar: float, beta: float | None = None,
           gamma: float | None = None) -> pd.DataFrame:
    r"""Scaled coordinates :math:`x = (\eta-\eta_c)N^{1/\bar\nu}` and :math:`y` (Eqs. 3, 4).

    ``summary``: one row per (n, eta) with columns ``quantity`` and ``quantity_sem``
    (:func:`tanglenet.ensembles.summarize`).  ``S1``/``S2``: :math:`y = S N^{\beta/\bar\nu}`;
    ``chi``: :math:`y = \chi N^{-\gamma/\bar\nu}`.  Returns n, x, y, dy.

    Parameters
    ----------
    summary : DataFrame
    quantity : {"S1", "S2", "chi"}
    eta_c, nu_bar : float
    beta, gamma : float, optional
        The exponent of the quantity (beta for S1, S2; gamma for chi).

    Returns
    -------
    DataFrame
        Columns n, x, y, dy.

    Raises
    ------
    ValueError
        For another quantity, or its exponent missing.

    References
    ----------
    Kim, Wu & Han, Nat. Commun. (2025), doi:10.1038/s41467-025-66228-3, Eqs. 3, 4.

    Examples
    --------
    >>> import pandas as pd
    >>> t = pd.DataFrame({"n": [1000], "eta": [2.2], "S1": [0.1], "S1_sem": [0.01]})
    >>> scaled(t, "S1", eta_c=2.1, nu_bar=3.0, beta=0.3).round(4).to_dict("records")
    [{'n': 1000, 'x': 1.0, 'y': 0.1995, 'dy': 0.02}]
    """
    if quantity in ("S1", "S2"):
        if beta is None:
            raise ValueError("collapsing S1 or S2 needs beta")
        power = beta / nu_bar
    elif quantity == "chi":
        if gamma is None:
            raise ValueError("collapsing chi needs gamma")
        power = -gamma / nu_bar
    else:
        raise ValueError(f"quantity must be S1, S2 or chi, got {quantity!r}")
    n = summary["n"].to_numpy(np.float64)
    y = summary[quantity].to_numpy(np.float64) * n**power
    dy = summary.get(f"{quantity}_sem", pd.Series(np.zeros(len(summary)))).to_numpy(np.float64) * n**power
    x = (summary["eta"].to_numpy(np.float64) - eta_c) * n ** (1.0 / nu_bar)
    return pd.DataFrame({"n": summary["n"].to_numpy(), "x": x, "y": y, "dy": dy})


def collapse_quality(points: pd.DataFrame, *, xrange=None) -> tuple[float, int]:
    r"""Houdayer–Hartmann quality :math:`S` of a collapse (PRB 70, 014418 (2004)), pairwise variant.

    Every point :math:`(x_j, y_j, \delta y_j)` of size :math:`N` is compared with the linear
    interpolation :math:`Y_j \pm \delta Y_j` of every other size at :math:`x_j` (where it is
    bracketed):

    .. math:: S = \frac{1}{\mathcal N}\sum \frac{(y_j - Y_j)^2}{\delta y_j^2 + \delta Y_j^2},

    :math:`\mathcal N` the number of terms.  :math:`S \approx 1` for a collapse within errors.
    ``xrange`` restricts the points compared.  Returns (S, number of terms).

    Parameters
    ----------
    points : DataFrame
        Columns n, x, y, dy (:func:`scaled`).
    xrange : (lo, hi), optional

    Returns
    -------
    (float, int)
        S and the number of terms (NaN, 0 without overlapping sizes).

    References
    ----------
    J. Houdayer & A. K. Hartmann, Phys. Rev. B 70, 014418 (2004).

    Examples
    --------
    >>> import pandas as pd
    >>> pts = pd.DataFrame({"n": [1, 1, 2, 2], "x": [0.0, 1.0, 0.0, 1.0], "y": [0.0, 1.0, 0.0, 1.0],
    ...                     "dy": [0.1] * 4})
    >>> collapse_quality(pts)
    (0.0, 2)
    """
    return _quality(points["n"].to_numpy(), points["x"].to_numpy(np.float64), points["y"].to_numpy(np.float64),
                    points["dy"].to_numpy(np.float64), xrange)


def _quality(n, x, y, dy, xrange):
    terms = []
    sizes = np.unique(n)
    by = {}
    for s_ in sizes:
        sel = n == s_
        o = np.argsort(x[sel], kind="stable")
        by[s_] = (x[sel][o], y[sel][o], dy[sel][o])
    for a in sizes:
        xs, ys, ds = by[a]
        for b in sizes:
            if a == b:
                continue
            hx, hy, hd = by[b]
            k = np.searchsorted(hx, xs)
            ok = (k > 0) & (k < len(hx))
            if xrange is not None:
                ok &= (xs >= xrange[0]) & (xs <= xrange[1])
            k = k[ok]
            w = (xs[ok] - hx[k - 1]) / (hx[k] - hx[k - 1])
            Y = (1 - w) * hy[k - 1] + w * hy[k]
            dY2 = ((1 - w) * hd[k - 1]) ** 2 + (w * hd[k]) ** 2
            den = ds[ok] ** 2 + dY2
            good = den > 0
            terms.append(((ys[ok] - Y) ** 2)[good] / den[good])
    t = np.concatenate(terms) if terms else np.zeros(0)
    return (float(np.mean(t)) if t.size else np.nan), int(t.size)


def collapse(summary: pd.DataFrame, quantity: str, *, eta_c: float, nu_bar: float = EXPONENTS_3D["nu_bar"],
             beta: float = EXPONENTS_3D["beta"], gamma: float = EXPONENTS_3D["gamma"], xrange=(-2.0, 2.0)) -> dict:
    """Scaled points and their collapse quality for given eta_c and exponents.

    Parameters
    ----------
    summary : DataFrame
    quantity : {"S1", "S2", "chi"}
    eta_c, nu_bar, beta, gamma : float
    xrange : (lo, hi) or None

    Returns
    -------
    dict
        ``quality``, ``terms``, the parameters and the scaled ``points``.

    References
    ----------
    Kim, Wu & Han, Nat. Commun. (2025), doi:10.1038/s41467-025-66228-3, Eqs. 3, 4, Figs. 4c, d.

    Examples
    --------
    >>> import numpy as np, pandas as pd
    >>> rows = [dict(n=n, eta=e, S1=n ** -0.2 * (1 + (e - 2.0) * n ** 0.5), S1_sem=0.001)
    ...         for n in (100.0, 400.0) for e in np.linspace(1.9, 2.1, 9)]
    >>> c = collapse(pd.DataFrame(rows), "S1", eta_c=2.0, nu_bar=2.0, beta=0.4, xrange=None)
    >>> c["quality"] < 1e-20, c["terms"] > 0
    (True, True)
    """
    pts = scaled(summary, quantity, eta_c=eta_c, nu_bar=nu_bar, beta=beta, gamma=gamma)
    s, k = collapse_quality(pts, xrange=xrange)
    return {"quantity": quantity, "eta_c": eta_c, "nu_bar": nu_bar, "beta": beta, "gamma": gamma,
            "quality": s, "terms": k, "xrange": list(xrange) if xrange is not None else None, "points": pts}


def fit_collapse(summary: pd.DataFrame, quantity: str, *, eta_c: float, nu_bar: float = EXPONENTS_3D["nu_bar"],
                 beta: float = EXPONENTS_3D["beta"], gamma: float = EXPONENTS_3D["gamma"],
                 fit=("eta_c", "nu_bar", "exponent"), xrange=(-2.0, 2.0), n_boot: int = 0, seed: int = 0,
                 hessian: bool = True) -> dict:
    r"""Fit eta_c and exponents by minimising the collapse quality :math:`S` (Nelder–Mead).

    ``fit`` names the free parameters (``exponent`` is beta for S1/S2, gamma for chi); the
    others stay at the given values.  Errors from the curvature of :math:`\mathcal N S`:
    :math:`\mathrm{cov} = 2c\,(\mathcal N H)^{-1}` with :math:`c=\max(1, S_{\min})` (the
    :math:`\Delta\chi^2 = 1` rule, inflated by a poor minimum).  :math:`S` is not smooth
    (points enter and leave the window), so these are optimistic; with ``n_boot > 0`` the
    errors are instead the spread of fits to ``n_boot`` parametric resamplings
    (:math:`y \to y + \delta y\,\xi`, :math:`\xi \sim N(0, 1)`) and ``error_method`` says which.

    Parameters
    ----------
    summary : DataFrame
    quantity : {"S1", "S2", "chi"}
    eta_c, nu_bar, beta, gamma : float
        Starting values (and the fixed values of the parameters not fitted).
    fit : tuple of {"eta_c", "nu_bar", "exponent"}
    xrange : (lo, hi) or None
    n_boot, seed : int
    hessian : bool

    Returns
    -------
    dict
        The fitted parameters with ``<name>_err``, ``quality``, ``terms``, ``converged``, ``error_method``.

    References
    ----------
    Kim, Wu & Han, Nat. Commun. (2025), doi:10.1038/s41467-025-66228-3, Eqs. 3, 4; J. Houdayer & A. K. Hartmann, Phys. Rev. B 70, 014418 (2004).

    Examples
    --------
    >>> import numpy as np, pandas as pd
    >>> rows = [dict(n=n, eta=e, S1=n ** -0.2 * np.tanh((e - 2.0) * n ** 0.5), S1_sem=0.001)
    ...         for n in (100.0, 400.0, 1600.0) for e in np.linspace(1.9, 2.1, 21)]
    >>> f = fit_collapse(pd.DataFrame(rows), "S1", eta_c=2.01, nu_bar=2.0, beta=0.4, fit=("eta_c",), xrange=None)
    >>> round(f["eta_c"], 3)
    2.0
    """
    expo = "beta" if quantity in ("S1", "S2") else "gamma"
    start = {"eta_c": eta_c, "nu_bar": nu_bar, "beta": beta, "gamma": gamma}
    names = [expo if f == "exponent" else f for f in fit]

    def params(v):
        p = dict(start)
        p.update(dict(zip(names, v)))
        return p

    n_arr = summary["n"].to_numpy(np.float64)
    eta_arr = summary["eta"].to_numpy(np.float64)
    q_arr = summary[quantity].to_numpy(np.float64)
    dq_arr = summary.get(f"{quantity}_sem", pd.Series(np.zeros(len(summary)))).to_numpy(np.float64)

    def objective(v):
        p = params(v)
        if p["nu_bar"] <= 0.5:
            return 1e9
        power = p["beta"] / p["nu_bar"] if quantity in ("S1", "S2") else -p["gamma"] / p["nu_bar"]
        scale = n_arr**power
        x = (eta_arr - p["eta_c"]) * n_arr ** (1.0 / p["nu_bar"])
        s, k = _quality(n_arr, x, q_arr * scale, dq_arr * scale, xrange)
        return s if np.isfinite(s) and k > 10 else 1e9

    v0 = np.array([start[n] for n in names], dtype=np.float64)
    res = optimize.minimize(objective, v0, method="Nelder-Mead",
                            options={"xatol": 1e-5, "fatol": 1e-6, "maxiter": 2000})
    best = params(res.x)
    smin, k = collapse_quality(scaled(summary, quantity, **best), xrange=xrange)
    # numerical Hessian of S
    h = np.maximum(np.abs(res.x) * 1e-3, 1e-4)
    d = len(res.x)
    H = np.zeros((d, d))
    f0 = objective(res.x)
    for i in range(d if (hessian and n_boot == 0) else 0):
        for j in range(i, d):
            ei = np.eye(d)[i] * h[i]
            ej = np.eye(d)[j] * h[j]
            H[i, j] = H[j, i] = (objective(res.x + ei + ej) - objective(res.x + ei - ej)
                                 - objective(res.x - ei + ej) + objective(res.x - ei - ej)) / (4 * h[i] * h[j])
    try:
        cov = 2.0 * max(1.0, smin) * np.linalg.inv(k * H)
        errs = np.sqrt(np.abs(np.diag(cov)))
    except np.linalg.LinAlgError:
        errs = np.full(d, np.nan)
    if not hessian:
        errs = np.full(d, np.nan)
    method = "hessian"
    if n_boot > 0:
        rng = np.random.default_rng(seed)
        col = summary[quantity].to_numpy(np.float64)
        sem = summary[f"{quantity}_sem"].to_numpy(np.float64)
        draws = []
        for _ in range(n_boot):
            resampled = summary.copy()
            resampled[quantity] = col + np.nan_to_num(sem) * rng.standard_normal(len(col))
            r = fit_collapse(resampled, quantity, eta_c=float(best["eta_c"]), nu_bar=float(best["nu_bar"]),
                             beta=float(best["beta"]), gamma=float(best["gamma"]), fit=fit, xrange=xrange,
                             hessian=False)
            draws.append([r[nm] for nm in names])
        errs = np.std(np.asarray(draws), axis=0, ddof=1)
        method = f"parametric bootstrap ({n_boot})"
    out = {"quantity": quantity, "quality": smin, "terms": k, "f0": f0, "converged": bool(res.success),
           "xrange": list(xrange) if xrange is not None else None, "error_method": method}
    for name, v, e in zip(names, res.x, errs):
        out[name] = float(v)
        out[f"{name}_err"] = float(e)
    for name in ("eta_c", "nu_bar", "beta", "gamma"):
        out.setdefault(name, best[name])
    return out


def fit_collapse_systematics(summary: pd.DataFrame, quantity: str, name: str, *, eta_c: float,
                             eta_c_err: float = np.nan, **kw) -> dict:
    r"""One exponent from :func:`fit_collapse` with its statistical and systematic errors.

    The error adds in quadrature (1) the Hessian error of the fit, (2) half the shift of the fit
    when eta_c moves by -+ ``eta_c_err`` and (3) half the spread of the fit over variants that
    corrections to scaling move: the scaling window :math:`|x| \le 1` and :math:`|x| \le 3` instead
    of 2, and the smallest N left out.

    Parameters
    ----------
    summary : DataFrame
        One row per (n, eta) with the quantity and its ``_sem``.
    quantity : {"S1", "S2", "chi"}
    name : {"beta", "gamma", "nu_bar", "eta_c"}
        The fitted parameter whose error is wanted.
    eta_c, eta_c_err : float
        The threshold of the collapse and its error (NaN: no eta_c term).
    **kw
        Passed to :func:`fit_collapse` (``fit``, fixed exponents).

    Returns
    -------
    dict
        :func:`fit_collapse`'s result with ``<name>_err`` the total error and ``<name>_err_stat``,
        ``<name>_err_eta_c``, ``<name>_err_sys`` and ``variants`` (label -> fitted value).

    Examples
    --------
    >>> import numpy as np, pandas as pd
    >>> rows = [dict(n=n, eta=e, S1=n ** -0.2 * (1 + np.tanh((e - 2.0) * n ** 0.5)), S1_sem=0.002)
    ...         for n in (100.0, 400.0, 1600.0) for e in np.linspace(1.8, 2.2, 41)]
    >>> f = fit_collapse_systematics(pd.DataFrame(rows), "S1", "beta", eta_c=2.0, nu_bar=2.0, beta=0.3,
    ...                              fit=("exponent",))
    >>> abs(f["beta"] - 0.4) < 0.01, f["beta_err"] >= f["beta_err_stat"]
    (True, True)
    """
    kw = dict(kw)
    xr = kw.pop("xrange", (-2.0, 2.0))
    f = fit_collapse(summary, quantity, eta_c=eta_c, xrange=xr, **kw)
    f[f"{name}_err_stat"] = f.get(f"{name}_err", np.nan)
    f[f"{name}_err_eta_c"] = np.nan
    if np.isfinite(eta_c_err):
        lo = fit_collapse(summary, quantity, eta_c=eta_c - eta_c_err, xrange=xr, **kw)[name]
        hi = fit_collapse(summary, quantity, eta_c=eta_c + eta_c_err, xrange=xr, **kw)[name]
        f[f"{name}_err_eta_c"] = abs(hi - lo) / 2
    variants = {}
    sizes = sorted(summary["n"].unique())
    cases = [("|x| <= 1", summary, (-1.0, 1.0)), ("|x| <= 3", summary, (-3.0, 3.0))]
    if len(sizes) >= 3:
        cases.append((f"without N = {int(sizes[0])}", summary[summary["n"] != sizes[0]], xr))
    for label, data, x in cases:
        try:
            variants[label] = float(fit_collapse(data, quantity, eta_c=eta_c, xrange=x, **kw)[name])
        except (ValueError, np.linalg.LinAlgError):
            continue
    vals = [f[name]] + [v for v in variants.values() if np.isfinite(v)]
    f["variants"] = variants
    f[f"{name}_err_sys"] = float((max(vals) - min(vals)) / 2) if len(vals) > 1 else np.nan
    parts = [f[f"{name}_err_stat"], f[f"{name}_err_eta_c"], f[f"{name}_err_sys"]]
    f[f"{name}_err"] = float(np.sqrt(sum(x * x for x in parts if np.isfinite(x))))
    return f


# ---------------------------------------------------------------------------------------
# eta(<k>; N) (Fig. 4a)
# ---------------------------------------------------------------------------------------

def _eta_of_k(k, p1, p2, p3):
    return p1 * k + p2 * np.power(k, p3)


def fit_density_vs_degree(summary: pd.DataFrame) -> dict:
    r"""Per N, the empirical fit :math:`\eta = p_1\langle k\rangle + p_2\langle k\rangle^{p_3}` (Fig. 4a).

    ``summary``: rows (n, eta, mean_degree[, mean_degree_sem]).  Returns
    ``{N: {"p1", "p2", "p3", "p1_err", "p2_err", "p3_err", "rms"}}`` (least squares in eta).

    Parameters
    ----------
    summary : DataFrame
        Rows n, eta, mean_degree (at least 4 densities per N).

    Returns
    -------
    dict
        ``{N: {"p1", "p2", "p3", "p1_err", "p2_err", "p3_err", "rms", "k_range"}}``.

    Raises
    ------
    ValueError
        For fewer than 4 densities of an N, or a fit that does not converge.

    References
    ----------
    Kim, Wu & Han, Nat. Commun. (2025), doi:10.1038/s41467-025-66228-3, Fig. 4a.

    Examples
    --------
    >>> import numpy as np, pandas as pd
    >>> k = np.linspace(0.5, 4.0, 8)
    >>> t = pd.DataFrame({"n": 500, "mean_degree": k, "eta": 1.0 * k + 0.1 * k ** 1.5})
    >>> f = fit_density_vs_degree(t)[500]
    >>> round(f["p1"], 4), round(f["p2"], 4), round(f["p3"], 4)
    (1.0, 0.1, 1.5)
    """
    out = {}
    for n, g in summary.groupby("n"):
        k = g["mean_degree"].to_numpy(np.float64)
        eta = g["eta"].to_numpy(np.float64)
        if len(k) < 4:
            raise ValueError(f"N = {n}: the fit needs at least 4 densities")
        try:
            p, cov = optimize.curve_fit(_eta_of_k, k, eta, p0=[1.0, 0.05, 1.5], maxfev=20000)
        except RuntimeError as exc:
            raise ValueError(f"N = {n}: the eta(<k>) fit did not converge ({exc})") from exc
        err = np.sqrt(np.abs(np.diag(cov)))
        rms = float(np.sqrt(np.mean((eta - _eta_of_k(k, *p)) ** 2)))
        out[int(n)] = {"p1": float(p[0]), "p2": float(p[1]), "p3": float(p[2]), "p1_err": float(err[0]),
                       "p2_err": float(err[1]), "p3_err": float(err[2]), "rms": rms,
                       "k_range": [float(k.min()), float(k.max())]}
    return out


def effective_density(mean_degree, n: int, fits: dict) -> np.ndarray:
    r""":math:`\eta_{\rm eff}(\langle k\rangle; N)`: the ring-model density with the same <k> (paper, Fig. 4e,f).

    Uses the fit of this N; for an N between fitted sizes, interpolates eta_eff linearly in
    log N between the two neighbours (outside the fitted range: the nearest size).

    Parameters
    ----------
    mean_degree : float or array
    n : int
    fits : dict
        :func:`fit_density_vs_degree` output.

    Returns
    -------
    array

    Raises
    ------
    ValueError
        Without fits.

    References
    ----------
    Kim, Wu & Han, Nat. Commun. (2025), doi:10.1038/s41467-025-66228-3, Figs. 4e, f.

    Examples
    --------
    >>> fits = {500: {"p1": 1.0, "p2": 0.1, "p3": 1.5}, 2000: {"p1": 1.0, "p2": 0.0, "p3": 1.0}}
    >>> float(effective_density(1.0, 500, fits)), round(float(effective_density(1.0, 1000, fits)), 6)
    (1.1, 1.05)
    """
    k = np.asarray(mean_degree, dtype=np.float64)
    sizes = sorted(int(s) for s in fits)
    if not sizes:
        raise ValueError("no eta(<k>) fits given")
    f = {int(s): v for s, v in fits.items()}
    if n in f:
        p = f[n]
        return _eta_of_k(k, p["p1"], p["p2"], p["p3"])
    if n <= sizes[0] or n >= sizes[-1]:
        s = sizes[0] if n <= sizes[0] else sizes[-1]
        p = f[s]
        return _eta_of_k(k, p["p1"], p["p2"], p["p3"])
    hi = next(s for s in sizes if s > n)
    lo = max(s for s in sizes if s < n)
    w = (np.log(n) - np.log(lo)) / (np.log(hi) - np.log(lo))
    a = _eta_of_k(k, f[lo]["p1"], f[lo]["p2"], f[lo]["p3"])
    b = _eta_of_k(k, f[hi]["p1"], f[hi]["p2"], f[hi]["p3"])
    return (1 - w) * a + w * b


def mean_degree_at(density, n: int, fits: dict) -> np.ndarray:
    r"""The inverse: <k> at which :func:`effective_density` equals ``density`` (root finding).

    Solves :math:`\eta_{\rm eff}(\langle k\rangle; N) = \eta` by Brent's method on
    :math:`\langle k\rangle \in [10^{-9}, 10\max(\eta, 1) + 10]`.

    Parameters
    ----------
    density : float or array_like
        Ring-model densities :math:`\eta` (finite).
    n : int
        System size N (selects or interpolates the fit, as in :func:`effective_density`).
    fits : dict
        :func:`fit_density_vs_degree` output: ``{N: {"p1", "p2", "p3", ...}}``.

    Returns
    -------
    float or array
        A scalar for a scalar ``density``, else an array of its shape.

    Raises
    ------
    ValueError
        Without fits (an empty ``fits``), for a fit without finite ``p1``, ``p2``, ``p3``, for a
        non-finite density, or for a density no <k> on the bracket reaches (no sign change); the
        message names the value and N.  (There is no NaN result: no caller needs one.)

    References
    ----------
    Kim, Wu & Han, Nat. Commun. (2025), doi:10.1038/s41467-025-66228-3, Figs. 4a, e, f (:math:`\eta_{\rm eff}`).

    Examples
    --------
    >>> fits = {500: {"p1": 1.0, "p2": 0.1, "p3": 1.5}}
    >>> round(float(mean_degree_at(1.1, 500, fits)), 9)
    1.0
    >>> mean_degree_at(1.1, 500, {})
    Traceback (most recent call last):
    ...
    ValueError: no eta(<k>) fits given: <k> at eta = 1.1, N = 500 needs at least one
    """
    if not fits:
        raise ValueError(f"no eta(<k>) fits given: <k> at eta = {density!r}, N = {n} needs at least one")
    for size, p in fits.items():
        bad = [k for k in ("p1", "p2", "p3") if not (isinstance(p, dict) and k in p and np.isfinite(p[k]))]
        if bad:
            got = {k: p.get(k) for k in bad} if isinstance(p, dict) else p
            raise ValueError(f"the eta(<k>) fit of N = {size} has no finite {', '.join(bad)} (got {got!r})")
    eta = np.atleast_1d(np.asarray(density, dtype=np.float64))
    out = np.empty_like(eta)
    for i, e in enumerate(eta.tolist()):  # Python floats: the messages show 1.5, not np.float64(1.5)
        if not np.isfinite(e):
            raise ValueError(f"mean_degree_at: density must be finite, got {e!r}")
        g = lambda k: float(effective_density(k, n, fits)) - e  # noqa: E731
        hi = 10.0 * max(e, 1.0) + 10.0
        try:
            out[i] = optimize.brentq(g, 1e-9, hi)
        except ValueError:  # no sign change on the bracket
            raise ValueError(f"no <k> in [1e-9, {hi:g}] gives eta_eff = {e!r} at N = {n} (eta_eff there: "
                             f"{g(1e-9) + e:.4g} ... {g(hi) + e:.4g})") from None
    return out if np.ndim(density) else out[0]


# ---------------------------------------------------------------------------------------
# Excluded volume
# ---------------------------------------------------------------------------------------

def excluded_volume_mc(model: str, *, samples: int = 1_000_000, rng=None, diameter: float = 1.0,
                       batch: int = 1_000_000) -> dict:
    r"""Monte Carlo excluded volume :math:`v_{\rm ex} = \int d^3r\,\langle p_{\rm link}(\mathbf r)\rangle`.

    Object *i* at the origin, object *j* uniform in the cube :math:`[-D, D]^3` (all linked
    pairs have centre distance < D), both normals uniform on the sphere:
    :math:`v_{\rm ex} = 8D^3 \hat p`, standard error :math:`8D^3\sqrt{\hat p(1-\hat p)/M}`.
    Exact: ring :math:`\pi D^3/3`, sphere :math:`4\pi D^3/3`, disk :math:`\pi^2 D^3/8`.

    Parameters
    ----------
    model : str or Shape
    samples : int
        Monte Carlo pairs (> 0).
    rng : Generator, SeedSequence or int
    diameter : float
    batch : int

    Returns
    -------
    dict
        ``excluded_volume``, ``error``, ``exact`` and ``samples``; ``ValueError`` for an unknown
        model or samples <= 0.

    References
    ----------
    Kim, Wu & Han, Nat. Commun. (2025), doi:10.1038/s41467-025-66228-3, Methods, Eq. 7 ("Calculation of the excluded volume of rings").

    Examples
    --------
    >>> r = excluded_volume_mc("sphere", samples=100_000, rng=1)
    >>> bool(abs(r["excluded_volume"] - r["exact"]) < 4 * r["error"])
    True
    """
    shape = get_shape(model)
    if int(samples) <= 0:
        raise ValueError("samples must be > 0")
    g = make_rng(rng)
    D = float(diameter)
    hits = 0
    done = 0
    while done < samples:
        m = min(batch, samples - done)
        r = (g.random((m, 3)) * 2.0 - 1.0) * D
        ni = shape.sample_orientations(m, rng=g)
        nj = shape.sample_orientations(m, rng=g)
        hits += int(np.count_nonzero(shape.pair_test(r, ni, nj, D)))
        done += m
    p = hits / samples
    cube = 8.0 * D**3
    return {"model": shape.name, "excluded_volume": cube * p, "error": cube * np.sqrt(p * (1 - p) / samples),
            "exact": shape.excluded_volume(D), "samples": int(samples)}


def spanning_threshold(samples: pd.DataFrame, *, kind: str = "x", **kwargs) -> dict:
    """eta_c from spanning probabilities of consecutive sizes (walls), as
    :func:`wrapping_threshold` does from wrapping: ``kind`` in any, x, y, z, all, one
    (``censored="beyond"``: a sample that never spanned counts as spanning beyond its sweep).

    Parameters
    ----------
    samples : DataFrame
        ``load_nz(...)["samples"]`` of walled sweeps, or :func:`tanglenet.spanning.spanning_samples`.
    kind : {"any", "x", "y", "z", "all", "one"}
    **kwargs
        Passed to :func:`wrapping_threshold` (n_boot, seed, censored, ...).

    Returns
    -------
    dict
        As :func:`wrapping_threshold`.

    Raises
    ------
    ValueError
        For a table without the spanning columns, an unknown kind, or samples that never spanned.

    References
    ----------
    Y.-B. Yi & E. Tawerghi, Phys. Rev. E 79, 041134 (2009).

    Examples
    --------
    >>> from tanglenet.spanning import spanning_samples
    >>> t = spanning_samples("sphere", [300, 600], 4, max_density=4.5, seed=1)
    >>> 1.5 < spanning_threshold(t, kind="any", n_boot=5)["mean"]["per_size"][0]["mean_eta_wrap"] < 4.5
    True
    """
    cols = {f"first_span_{k}": f"first_wrap_{k}" for k in SPAN_KINDS}
    missing = [c for c in cols if c not in samples.columns]
    if missing:
        raise ValueError(f"not a spanning table: missing columns {missing}")
    used = ["first_span_x", "first_span_y", "first_span_z"] if kind == "one" else [f"first_span_{kind}"]
    if kind not in SPAN_KINDS + ("one",):
        raise ValueError(f"unknown spanning kind {kind!r}; choose one of {', '.join(SPAN_KINDS + ('one',))}")
    if kwargs.get("censored", "raise") == "raise" and (samples[used] <= 0).to_numpy().any():
        raise ValueError(f"some samples never spanned ({kind}): raise the largest density of the sweep, or pass "
                         "censored='beyond'")
    table = samples.drop(columns=[c for c in samples.columns if c.startswith("first_wrap_")])
    return wrapping_threshold(table.rename(columns=cols), kind=kind, **kwargs)


# ---------------------------------------------------------------------------------------
# Cluster-size exponent with a correction to scaling (Fig. 3g)
# ---------------------------------------------------------------------------------------

def fit_tau_corrected(sizes, *, s_min: int = 5, s_max: int | None = None, omega: float = 0.64,
                      exclude_largest: bool = True) -> dict:
    r"""tau of :math:`n_s \propto s^{-\tau}(1 + b\,s^{-\Omega})` by maximum likelihood, b free, Omega fixed.

    Each cluster with :math:`s_{min} \le s \le s_{max}` is a draw from
    :math:`p(s) = s^{-\tau}(1 + b s^{-\Omega}) / Z(\tau, b)` (the sum over the window); the
    likelihood is maximised in (tau, b) and the errors are the square roots of the diagonal of the
    inverse observed Fisher information (numerical Hessian of the negative log-likelihood).  The
    plain power law (b = 0, :func:`tanglenet.observables.fit_cluster_exponent`) is biased by the
    correction term at small s (3D percolation: :math:`\tau_{\rm eff}` rises towards 2.189 with
    s_min); with b free the small sizes constrain the correction instead of biasing tau.

    Parameters
    ----------
    sizes : array_like of int, or list of such arrays
        Cluster sizes, or one array per sample (pooled).
    s_min, s_max : int
        The window (s_max None: the largest size kept).
    omega : float
        Correction exponent :math:`\Omega` in s (3D percolation: 0.64(2), Lorenz & Ziff, PRE 57,
        230 (1998); ER graphs: 1, from Stirling's series of the Borel distribution).
    exclude_largest : bool
        Drop each sample's largest cluster.

    Returns
    -------
    dict
        ``tau``, ``tau_err``, ``b``, ``b_err``, ``omega``, ``s_min``, ``s_max``, ``num_clusters``,
        ``tau_plain`` / ``tau_plain_err`` (the b = 0 fit on the same window) and ``converged``.

    Raises
    ------
    ValueError
        For a window with fewer than three distinct sizes, or s_min < 1.

    References
    ----------
    C. D. Lorenz & R. M. Ziff, Phys. Rev. E 57, 230 (1998); A. Clauset, C. R. Shalizi & M. E. J. Newman,
    SIAM Rev. 51, 661 (2009).

    Examples
    --------
    >>> import numpy as np
    >>> s = np.arange(1, 4001)
    >>> p = s ** -2.5 * (1 - 0.3 / s); p /= p.sum()
    >>> draws = np.random.default_rng(0).choice(s, size=200_000, p=p)
    >>> f = fit_tau_corrected(draws, s_min=1, omega=1.0, exclude_largest=False)
    >>> abs(f["tau"] - 2.5) < 3 * f["tau_err"], abs(f["b"] + 0.3) < 3 * f["b_err"]
    (True, True)
    """

    s = pooled_cluster_sizes(sizes, s_min=s_min, exclude_largest=exclude_largest)
    hi = int(s.max()) if s_max is None else int(s_max)
    w = s[(s >= s_min) & (s <= hi)]
    if np.unique(w).size < 3:
        raise ValueError(f"fewer than three distinct cluster sizes in [{s_min}, {hi}]: cannot fit tau and b")
    grid = np.arange(s_min, hi + 1, dtype=np.float64)
    lg = np.log(grid)
    corr = grid ** (-float(omega))
    counts = np.bincount(w - s_min, minlength=grid.size).astype(np.float64)
    K = counts.sum()
    sum_log = float(counts @ lg)
    bmin = -1.0 / corr.max() + 1e-9          # 1 + b s^-Omega > 0 on the window

    def nll(v):
        tau, b = v
        if b <= bmin:
            return 1e300
        f = 1.0 + b * corr
        x = -tau * lg + np.log(f)
        m = x.max()
        logz = m + np.log(np.exp(x - m).sum())
        return -(-tau * sum_log + float(counts @ np.log(f)) - K * logz)

    plain = fit_cluster_exponent(w, s_min=s_min, s_max=hi, exclude_largest=False)
    best = None
    for b0 in (0.0, -0.5 * abs(bmin), 1.0):
        r = optimize.minimize(nll, [plain.tau, b0], method="Nelder-Mead",
                              options={"xatol": 1e-8, "fatol": 1e-10, "maxiter": 4000})
        if best is None or r.fun < best.fun:
            best = r
    v = best.x
    h = np.array([1e-4, max(1e-4, 1e-3 * abs(v[1]))])
    H = np.zeros((2, 2))
    for i in range(2):
        for j in range(i, 2):
            ei, ej = np.eye(2)[i] * h[i], np.eye(2)[j] * h[j]
            H[i, j] = H[j, i] = (nll(v + ei + ej) - nll(v + ei - ej) - nll(v - ei + ej) + nll(v - ei - ej)) / (4 * h[i] * h[j])
    try:
        cov = np.linalg.inv(H)
        err = np.sqrt(np.abs(np.diag(cov)))
    except np.linalg.LinAlgError:
        err = np.full(2, np.nan)
    return {"tau": float(v[0]), "tau_err": float(err[0]), "b": float(v[1]), "b_err": float(err[1]),
            "omega": float(omega), "s_min": int(s_min), "s_max": hi, "num_clusters": int(K),
            "tau_plain": plain.tau, "tau_plain_err": plain.stderr, "converged": bool(best.success),
            "model": f"n_s ~ s^-tau (1 + b s^-{omega:g}), ML on {s_min} <= s <= {hi}"}
