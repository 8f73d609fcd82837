"""Every threshold estimate of a result folder: the report of ``tanglenet threshold``.

:func:`threshold_report` reads a ``tanglenet sweep`` folder (fixed-eta trials at two or more N) or
a ``tanglenet nz`` folder (single-pass sweeps) and applies each estimator of :mod:`tanglenet.fss`
that the data allow: S2/S1 crossings (Poisson and fixed-M ensembles for single-pass data),
wrapping (periodic) or spanning (walled) thresholds, data collapses at the crossing and the
eta(<k>; N) fits.

The crossing estimator is the one of the ``tanglenet reproduce`` report, and both call the same
function here, :func:`fitted_crossing`: each pair of consecutive N crosses at the root of a cubic
least-squares fit of the difference of their ratio curves over a density window, every bootstrap
replica repeats the fit, and the pairs are combined by an inverse-variance mean whose error is
scaled by the Birge ratio (:func:`tanglenet.fss.combine_pairs`).  Each group's ``headline`` is
the estimate the report quotes for that kind of data: the mean wrapping density of periodic
single-pass sweeps (the calibrated estimator, docs/reproduce.md), else that mean of pairs.
"""

from __future__ import annotations

import numpy as np

from . import fss
from .ensembles import NZ_KIND, load_nz, load_trials, summarize as summarize_table
from .io import jsonable, read_manifest
from .reference import PAPER_ETA_C_RING, value

__all__ = ["threshold_report", "fitted_crossing", "crossing_window", "headline", "RATIO_HALF_WIDTH",
           "RATIO_FIT_DEGREE", "WINDOW_CENTRES"]

#: Half width of the density window of the S2/S1 crossing fits, and the degree of their polynomial.
RATIO_HALF_WIDTH = 0.2
RATIO_FIT_DEGREE = 3

#: Where the crossing window is centred when the data give no independent estimate (periodic
#: single-pass folders centre it on their own mean wrapping density): reduced density eta_c
#: (<k>_c for ER) and its source.  A model not listed is searched over all densities.
WINDOW_CENTRES = {
    "ring": (PAPER_ETA_C_RING, "the paper's eta_c = 2.11"),
    "sphere": (value("lit.eta_c_sphere"), "Lorenz & Ziff's 2.7351"),
    "disk": (value("measured.eta_c_disk"), "the measured thin-disk 2.302 (docs/ensembles.md)"),
    "er": (1.0, "<k>_c = 1 of Erdos-Renyi graphs"),
}


def crossing_window(etas, centre: float | None, source: str, half_width: float = RATIO_HALF_WIDTH):
    """The density window ``centre +- half_width`` clipped to the densities ``etas`` of the data,
    and a sentence saying where it came from; ``(None, "all densities ...")`` when there is no
    centre or fewer than 4 densities lie in the window (the cubic fit needs a degree of freedom)."""
    etas = np.asarray(etas, dtype=np.float64)
    if centre is None or not np.isfinite(centre):
        return None, f"all densities ({source})"
    lo, hi = float(centre) - half_width, float(centre) + half_width
    inside = int(np.sum((etas >= lo - 1e-12) & (etas <= hi + 1e-12)))
    if inside < 4:
        return None, f"all densities: only {inside} of them within {half_width:g} of {source}"
    return (round(lo, 6), round(hi, 6)), f"{source} +- {half_width:g}"


def fitted_crossing(table, *, window, n_boot: int, seed: int, ensemble: str | None = None,
                    numerator: str = "S2", denominator: str = "S1") -> dict:
    """The crossing estimator of the report and of ``tanglenet threshold`` (one implementation).

    ``table``: per-trial rows of fixed-eta sweeps (``ensemble=None``, :func:`tanglenet.fss.ratio_threshold`)
    or single-pass curves (``ensemble="poisson"`` for the paper's fixed-eta curves, ``"fixed_m"``;
    :func:`tanglenet.fss.nz_ratio_threshold`).  Pair crossings are roots of a degree-:data:`RATIO_FIT_DEGREE`
    least-squares polynomial of the ratio difference over ``window`` (``None``: all densities);
    every bootstrap replica repeats the fit; ``mean_of_pairs`` is the inverse-variance mean with a
    Birge-scaled error (the headline of the report), ``eta_c`` the crossing of the two largest N.
    Returns the dict of those functions with ``window`` added."""
    kw = dict(numerator=numerator, denominator=denominator, n_boot=n_boot, seed=seed, window=window,
              fit_degree=RATIO_FIT_DEGREE)
    r = (fss.ratio_threshold(table, **kw) if ensemble is None else
         fss.nz_ratio_threshold(table, ensemble=ensemble, **kw))
    r["window"] = None if window is None else [float(window[0]), float(window[1])]
    return r


def headline(methods: dict, *, periodic: bool, single_pass: bool) -> dict:
    """The estimate the report quotes for data like these: for periodic single-pass sweeps the
    extrapolated mean wrapping density (any direction), else the Birge-scaled mean of the fitted
    S2/S1 pair crossings (fixed-eta curves: the Poisson ensemble of single-pass sweeps)."""
    if single_pass and periodic:
        key, part = "wrap_any_mean", None
        what = "mean wrapping density <eta_wrap>(L) (any direction) extrapolated as eta_c + a L^(-1/nu)"
    else:
        key, part = ("S2_S1_crossing_poisson" if single_pass else "S2_S1_crossing"), "mean_of_pairs"
        what = ("inverse-variance mean of the fitted S2/S1 crossings of consecutive N, error scaled by the "
                "Birge ratio")
    m = methods.get(key, {})
    m = m.get(part, {}) if part else m
    return {"method": key + (f".{part}" if part else ""), "eta_c": m.get("eta_c", np.nan),
            "eta_c_err": m.get("eta_c_err", np.nan), "what": what}


def threshold_report(folder, *, n_boot: int = 400, seed: int = 0, collapse_fit: bool = True, window=None) -> dict:
    """Every threshold estimate of a result folder (the ``tanglenet threshold`` report).

    Parameters
    ----------
    folder : path
        A ``tanglenet sweep`` folder (trials at two or more N) or a ``tanglenet nz`` folder.
    n_boot : int
        Bootstrap resamplings behind every ``eta_c_err`` (crossings, wrapping and spanning alike,
        as in the report).
    seed : int
        Entropy of the bootstrap.
    collapse_fit : bool
        Also fit the data collapses of S1, S2, chi at the headline eta_c (sweep folders).
    window : (float, float) or None
        Densities (lo, hi) of the S2/S1 (and fixed-eta wrapping) crossing fits.  Default: for
        periodic single-pass folders their extrapolated mean wrapping density +-
        :data:`RATIO_HALF_WIDTH`, otherwise the model's threshold in :data:`WINDOW_CENTRES` +- that
        half width (all densities for a model not listed, or when fewer than 4 densities fall in it).

    Returns
    -------
    dict
        ``folder``, ``kind``, ``groups`` (one per model and boundary: ``model``, ``periodic``,
        ``window``, ``window_source``, ``headline`` (:func:`headline`: ``method``, ``eta_c``,
        ``eta_c_err``, ``what``) and ``methods``: name -> estimate with ``eta_c``, ``eta_c_err``
        where it has one; crossing methods also carry ``mean_of_pairs`` and ``pairs``); with one
        group also its ``model``, ``periodic``, ``headline``, ``methods`` at the top level, and
        ``literature`` (the published value for that model, :data:`tanglenet.fss.LITERATURE`)
        where one exists.

    Raises
    ------
    ValueError
        A sweep folder with no finished trials, or fewer than two N for one model.
    """
    man = read_manifest(folder)
    groups = []
    user_window = window
    if man.get("kind") == NZ_KIND:
        data = load_nz(folder)
        params = man["params"]
        periodic = bool(params.get("periodic"))
        methods = {}
        centre, source = WINDOW_CENTRES.get(params["model"], (None, f"no reference threshold for {params['model']}"))
        if periodic:
            for kind in ("any", "one", "all"):
                w = fss.wrapping_threshold(data["samples"], kind=kind, n_boot=n_boot, seed=seed)
                methods[f"wrap_{kind}_crossing"] = w["crossing"]
                methods[f"wrap_{kind}_pairs_mean"] = w["pairs_mean"]
                methods[f"wrap_{kind}_mean"] = w["mean"]
            # S2/S1 curves of periodic boxes also cross (noisily) far below eta_c: look near it
            centre = methods["wrap_any_mean"].get("eta_c", np.nan)
            source = f"the mean wrapping density (any), {centre:.4f}"
        elif "first_span_x" in data["samples"].columns:
            for kind in ("x", "one", "any", "all"):
                try:
                    w = fss.spanning_threshold(data["samples"], kind=kind, n_boot=n_boot, seed=seed,
                                               censored="beyond")
                except ValueError as exc:  # e.g. some sweeps never spanned
                    methods[f"span_{kind}_mean"] = {"error": str(exc)}
                    continue
                methods[f"span_{kind}_crossing"] = w["crossing"]
                methods[f"span_{kind}_mean"] = w["mean"]
        if user_window is not None:
            window, wsource = user_window, "--window"
        else:
            window, wsource = crossing_window(data["curves"]["eta"].unique(), centre, source)
        for ens in ("poisson", "fixed_m"):
            methods[f"S2_S1_crossing_{ens}"] = fitted_crossing(data["curves"], ensemble=ens, window=window,
                                                               n_boot=n_boot, seed=seed)
        groups.append({"model": params["model"], "periodic": periodic, "window": window, "window_source": wsource,
                       "headline": headline(methods, periodic=periodic, single_pass=True), "methods": methods})
    else:
        trials = load_trials(folder)
        if len(trials) == 0:
            raise ValueError(f"{folder} has no finished trials yet")
        for (model, periodic), t in trials.groupby(["model", "periodic"], sort=True):
            if t["n"].nunique() < 2:
                raise ValueError(f"{folder}: thresholds from crossings need at least two N (model {model})")
            if user_window is not None:
                window, wsource = user_window, "--window"
            else:
                window, wsource = crossing_window(t["eta"].unique(),
                                                  *WINDOW_CENTRES.get(model, (None, f"no reference threshold for {model}")))
            methods = {"S2_S1_crossing": fitted_crossing(t, window=window, n_boot=n_boot, seed=seed)}
            if periodic and model != "er":
                t = t.assign(one=1.0)
                for kind in ("any", "one", "all"):
                    r = fitted_crossing(t, numerator=f"wrap_{kind}", denominator="one", window=window,
                                        n_boot=n_boot, seed=seed)
                    r["method"] = f"wrap_{kind} crossing"
                    methods[f"wrap_{kind}_crossing"] = r
            summ = summarize_table(t)
            head = headline(methods, periodic=bool(periodic), single_pass=False)
            eta_c = head["eta_c"]
            if collapse_fit and eta_c is not None and np.isfinite(eta_c):
                for q in ("S1", "S2", "chi"):
                    fixed = fss.collapse(summ, q, eta_c=eta_c, xrange=(-1.5, 1.5))
                    entry = {"quality_at_crossing": fixed["quality"], "terms": fixed["terms"],
                             "eta_c_start": float(eta_c)}
                    try:
                        fit = fss.fit_collapse(summ, q, eta_c=eta_c, xrange=(-1.5, 1.5), n_boot=20, seed=seed)
                        entry.update(fit)
                    except (ValueError, np.linalg.LinAlgError) as exc:
                        entry["error"] = str(exc)
                    methods[f"collapse_{q}"] = entry
            try:
                methods["degree_fit"] = {"fits": {str(k): v for k, v in fss.fit_density_vs_degree(summ).items()},
                                         "model": "eta = p1 <k> + p2 <k>^p3"}
            except ValueError as exc:
                methods["degree_fit"] = {"error": str(exc)}
            groups.append({"model": model, "periodic": bool(periodic), "window": window, "window_source": wsource,
                           "headline": head, "methods": methods})
    for g in groups:
        g["window"] = None if g["window"] is None else [float(g["window"][0]), float(g["window"][1])]
    out = {"folder": str(folder), "kind": man.get("kind"), "groups": jsonable(groups)}
    if len(groups) == 1:
        out["model"] = groups[0]["model"]
        out["periodic"] = groups[0]["periodic"]
        out["headline"] = out["groups"][0]["headline"]
        out["methods"] = out["groups"][0]["methods"]
    lit = fss.LITERATURE.get(out.get("model", ""), None)
    if lit:
        out["literature"] = lit
    return out
