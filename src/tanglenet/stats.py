r"""Small statistics used across the package: one implementation of each.

* :func:`weighted_least_squares` - the linear fit every extrapolation and log-log slope uses;
* :func:`mean_sem` - means and standard errors of the mean per group of a table;
* :func:`ratio_with_error` - :math:`S_2/S_1` with the error propagated from both;
* :func:`interpolate` - linear interpolation of a tabulated curve, NaN outside it.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import pandas as pd

__all__ = ["WLSFit", "weighted_least_squares", "mean_sem", "ratio_with_error", "interpolate"]


class WLSFit(NamedTuple):
    """The result of :func:`weighted_least_squares`."""

    params: np.ndarray
    cov: np.ndarray
    chi2: float
    dof: int

    @property
    def scale(self) -> float:
        """Birge ratio squared, at least 1: errors are scaled by sqrt(scale) for a poor fit."""
        return max(1.0, self.chi2 / self.dof) if self.dof > 0 else 1.0


def weighted_least_squares(design, y, err) -> WLSFit:
    r"""The weighted linear least-squares fit :math:`y \approx A p` with weights :math:`1/\sigma^2`.

    Parameters
    ----------
    design : (m, k) array
        The design matrix :math:`A` (e.g. columns 1 and :math:`L^{-x}`).
    y, err : (m,) arrays
        Values and their standard deviations (all > 0).

    Returns
    -------
    WLSFit
        ``params`` :math:`p = (A^T W A)^{-1} A^T W y`, ``cov`` :math:`(A^T W A)^{-1}`, ``chi2``
        :math:`\sum_i ((y_i - (Ap)_i)/\sigma_i)^2` and ``dof`` = m - k.

    Raises
    ------
    numpy.linalg.LinAlgError
        When :math:`A^T W A` is singular (fewer distinct points than parameters).

    Examples
    --------
    >>> import numpy as np
    >>> x = np.array([1.0, 2.0, 3.0])
    >>> fit = weighted_least_squares(np.column_stack([np.ones(3), x]), 2 * x + 1, np.ones(3))
    >>> np.round(fit.params, 12).tolist(), fit.dof
    ([1.0, 2.0], 1)
    """
    A = np.asarray(design, dtype=np.float64)
    y = np.asarray(y, dtype=np.float64)
    e = np.asarray(err, dtype=np.float64)
    W = 1.0 / e**2
    cov = np.linalg.inv(A.T @ (A * W[:, None]))
    p = cov @ (A.T @ (W * y))
    res = (y - A @ p) / e
    return WLSFit(p, cov, float(res @ res), int(len(y)) - A.shape[1])


def mean_sem(table: pd.DataFrame, by, columns, *, count: str = "count") -> pd.DataFrame:
    """Mean and standard error of the mean of ``columns`` per group of ``by``.

    Parameters
    ----------
    table : DataFrame
    by : list of str
        Group keys (groups sorted).
    columns : list of str
        Numeric columns.

    Returns
    -------
    DataFrame
        One row per group: the keys, ``c`` (mean) and ``c_sem`` = std(ddof=1)/sqrt(count)
        for each column (NaN for one value), and the number of rows in the group (column
        ``count``, named by the argument of that name).

    Examples
    --------
    >>> import pandas as pd
    >>> t = pd.DataFrame({"g": [0, 0, 1], "x": [1.0, 3.0, 5.0]})
    >>> mean_sem(t, ["g"], ["x"])[["g", "x", "x_sem", "count"]].to_dict("list")
    {'g': [0, 1], 'x': [2.0, 5.0], 'x_sem': [1.0, nan], 'count': [2, 1]}
    """
    cols = list(columns)
    g = table.groupby(list(by), sort=True)
    mean = g[cols].mean()
    sem = g[cols].std(ddof=1) / np.sqrt(g[cols].count())
    out = mean.copy()
    for c in cols:
        out[f"{c}_sem"] = sem[c]
    out[count] = g.size()
    return out.reset_index()


def ratio_with_error(num, num_err, den, den_err):
    r""":math:`r = a/b` and :math:`\sigma_r = \sqrt{(\sigma_a/b)^2 + (a\sigma_b/b^2)^2}` (independent errors).

    First-order error propagation, written so that it holds at :math:`a = 0` (where
    :math:`\sigma_r = \sigma_a/|b|`; S2 = 0 happens) and is never negative (the same magnitude as
    :math:`|r|\sqrt{(\sigma_a/a)^2 + (\sigma_b/b)^2}` elsewhere).

    Parameters
    ----------
    num, num_err : float or array
        Numerator a and its 1-sigma error (e.g. :math:`S_2` and its standard error).
    den, den_err : float or array
        Denominator b and its 1-sigma error (e.g. :math:`S_1`).

    Returns
    -------
    r : float or array
    sigma_r : float or array

    Raises
    ------
    ZeroDivisionError
        For a Python-float ``den`` equal to 0 (arrays give inf/NaN instead).

    References
    ----------
    Kim, Wu & Han, Nat. Commun. (2025), doi:10.1038/s41467-025-66228-3, Fig. 4b (the S2/S1 crossings); P. R. Bevington & D. K. Robinson, Data Reduction and Error Analysis for the Physical Sciences, 3rd ed. (McGraw-Hill, 2003), Sec. 3.2.

    Examples
    --------
    >>> r, err = ratio_with_error(1.0, 0.1, 2.0, 0.2)
    >>> float(r), round(float(err), 6)
    (0.5, 0.070711)
    >>> r, err = ratio_with_error(0.0, 0.1, -2.0, 0.2)
    >>> float(r), float(err)
    (-0.0, 0.05)
    """
    r = num / den
    return r, np.sqrt((num_err / den) ** 2 + (num * den_err / den ** 2) ** 2)


def interpolate(x, xs, ys) -> float:
    r"""``ys(x)`` by linear interpolation of the points (xs, ys) in any order; NaN outside them.

    The points are sorted by ``xs`` first (``numpy.interp``); at repeated ``xs`` the result is
    that of ``numpy.interp`` on the sorted points.

    Parameters
    ----------
    x : float
        Where to evaluate (a scalar: the result is converted with ``float``).
    xs, ys : array_like
        Abscissae (any order) and values, of equal length, at least one point.

    Returns
    -------
    float
        NaN for ``x`` below ``min(xs)`` or above ``max(xs)``.

    Raises
    ------
    ValueError
        For empty ``xs``, or ``ys`` longer than ``xs`` (``IndexError`` when it is shorter).
    TypeError
        For an array ``x`` of more than one value.

    References
    ----------
    Kim, Wu & Han, Nat. Commun. (2025), doi:10.1038/s41467-025-66228-3, Fig. 4b (densities read off crossing curves).

    Examples
    --------
    >>> interpolate(1.5, [2.0, 1.0], [20.0, 10.0])
    15.0
    >>> interpolate(3.0, [1.0, 2.0], [10.0, 20.0])
    nan
    """
    xs = np.asarray(xs, dtype=float)
    ys = np.asarray(ys, dtype=float)
    o = np.argsort(xs)
    return float(np.interp(x, xs[o], ys[o], left=np.nan, right=np.nan))
