"""Every threshold estimate of a result folder: the report of ``tanglenet threshold``.

:func:`threshold_report` reads a ``tanglenet sweep`` folder (fixed-eta trials at two or more N) or
a ``tanglenet nz`` folder (single-pass sweeps) and applies each estimator of :mod:`tanglenet.fss`
that the data allow: S2/S1 crossings (Poisson and fixed-M ensembles for single-pass data),
wrapping (periodic) or spanning (walled) thresholds, data collapses at the crossing and the
eta(<k>; N) fits.
"""

from __future__ import annotations

import numpy as np

from . import fss
from .ensembles import NZ_KIND, load_nz, load_trials, summarize as summarize_table
from .io import jsonable, read_manifest

__all__ = ["threshold_report"]


def threshold_report(folder, *, n_boot: int = 400, seed: int = 0, collapse_fit: bool = True, window=None) -> dict:
    """Every threshold estimate of a result folder (the ``tanglenet threshold`` report).

    Parameters
    ----------
    folder : path
        A ``tanglenet sweep`` folder (trials at two or more N) or a ``tanglenet nz`` folder.
    n_boot : int
        Bootstrap resamplings behind every ``eta_c_err`` (wrapping/spanning use a quarter, >= 50).
    seed : int
        Entropy of the bootstrap.
    collapse_fit : bool
        Also fit the data collapses of S1, S2, chi at the crossing (sweep folders).
    window : (float, float) or None
        Densities (lo, hi) where the S2/S1 crossing is searched; default all densities, and for
        periodic single-pass folders the extrapolated mean wrapping density +- 0.1.

    Returns
    -------
    dict
        ``folder``, ``kind``, ``groups`` (one per model and boundary: ``model``, ``periodic``,
        ``methods``: name -> estimate with ``eta_c``, ``eta_c_err`` where it has one); with one
        group also its ``model``, ``periodic``, ``methods`` at the top level, and ``literature``
        (the published value for that model, :data:`tanglenet.fss.LITERATURE`) where one exists.

    Raises
    ------
    ValueError
        A sweep folder with no finished trials, or fewer than two N for one model.
    """
    man = read_manifest(folder)
    groups = []
    if man.get("kind") == NZ_KIND:
        data = load_nz(folder)
        params = man["params"]
        methods = {}
        if params.get("periodic"):
            for kind in ("any", "one", "all"):
                w = fss.wrapping_threshold(data["samples"], kind=kind, n_boot=max(50, n_boot // 4), seed=seed)
                methods[f"wrap_{kind}_crossing"] = w["crossing"]
                methods[f"wrap_{kind}_mean"] = w["mean"]
            if window is None and np.isfinite(methods["wrap_any_mean"]["eta_c"]):
                # S2/S1 curves of periodic boxes also cross (noisily) far below eta_c: look near it
                c = methods["wrap_any_mean"]["eta_c"]
                window = (c - 0.1, c + 0.1)
        elif "first_span_x" in data["samples"].columns:
            for kind in ("x", "one", "any", "all"):
                try:
                    w = fss.spanning_threshold(data["samples"], kind=kind, n_boot=max(50, n_boot // 4), seed=seed)
                except ValueError as exc:  # e.g. some sweeps never spanned
                    methods[f"span_{kind}_mean"] = {"error": str(exc)}
                    continue
                methods[f"span_{kind}_crossing"] = w["crossing"]
                methods[f"span_{kind}_mean"] = w["mean"]
        for ens in ("poisson", "fixed_m"):
            r = fss.nz_ratio_threshold(data["curves"], ensemble=ens, n_boot=n_boot, seed=seed, window=window)
            r["window"] = list(window) if window is not None else None
            methods[f"S2_S1_crossing_{ens}"] = r
        groups.append({"model": params["model"], "periodic": bool(params.get("periodic")), "methods": methods})
    else:
        trials = load_trials(folder)
        if len(trials) == 0:
            raise ValueError(f"{folder} has no finished trials yet")
        for (model, periodic), t in trials.groupby(["model", "periodic"], sort=True):
            if t["n"].nunique() < 2:
                raise ValueError(f"{folder}: thresholds from crossings need at least two N (model {model})")
            methods = {"S2_S1_crossing": fss.ratio_threshold(t, n_boot=n_boot, seed=seed, window=window)}
            if periodic and model != "er":
                t = t.assign(one=1.0)
                for kind in ("any", "one", "all"):
                    r = fss.ratio_threshold(t, numerator=f"wrap_{kind}", denominator="one", n_boot=n_boot, seed=seed)
                    r["method"] = f"wrap_{kind} crossing"
                    methods[f"wrap_{kind}_crossing"] = r
            summ = summarize_table(t)
            eta_c = methods["S2_S1_crossing"]["eta_c"]
            if collapse_fit and np.isfinite(eta_c):
                for q in ("S1", "S2", "chi"):
                    fixed = fss.collapse(summ, q, eta_c=eta_c, xrange=(-1.5, 1.5))
                    entry = {"quality_at_crossing": fixed["quality"], "terms": fixed["terms"]}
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
            groups.append({"model": model, "periodic": bool(periodic), "methods": methods})
    out = {"folder": str(folder), "kind": man.get("kind"), "groups": jsonable(groups)}
    if len(groups) == 1:
        out["model"] = groups[0]["model"]
        out["periodic"] = groups[0]["periodic"]
        out["methods"] = out["groups"][0]["methods"]
    lit = fss.LITERATURE.get(out.get("model", ""), None)
    if lit:
        out["literature"] = lit
    return out
