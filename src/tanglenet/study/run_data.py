r"""Tables read from a ``tanglenet reproduce`` output folder (its ``data/`` CSVs and ``sweeps/``
stores) that more than one figure module needs: the ring N = 4000 sweep's mean P(k) and n_s near
given <k> (Figs. 2b,c, 3g, Extended Data Fig. 6; the DEM figures' ring CP references)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from ..ensembles import load_arrays, load_trials, summarize_arrays

__all__ = ["mean_degree_distributions", "pooled_cluster_sizes"]


def _csv(out: Path, name: str) -> pd.DataFrame:
    return pd.read_csv(Path(out) / "data" / name)


def _arrays(out: Path, sweep: str):
    folder = Path(out) / "sweeps" / sweep
    return load_trials(folder), load_arrays(folder)


def mean_degree_distributions(out, targets=(1.0, 2.1, 3.0, 5.0)) -> list[dict]:
    """Mean P(k) of the ring N = 4000 sweep at the grid points whose <k> is closest to ``targets``."""
    trials, arrays = _arrays(out, "ring_broad")
    summ = _csv(out, "ring_broad_summary.csv")
    avg = summarize_arrays(trials, arrays[arrays["name"] == "P_k"])
    res = []
    for k in targets:
        row = summ.iloc[int(np.argmin(np.abs(summ["mean_degree"] - k)))]
        key = next((kk for kk in avg if np.isclose(kk[3], row["eta"])), None)
        if key is None:
            continue
        d = avg[key]["P_k"]
        res.append({"P_k": d["mean"], "P_k_err": d["sem"], "mean_degree": float(row["mean_degree"]),
                    "label": rf"$\eta = {row['eta']:.1f}$, $\langle k\rangle = {row['mean_degree']:.2f}$"})
    return res


def pooled_cluster_sizes(out, targets=(1.0, 2.1, 3.0, 5.0)) -> dict:
    """Trial-averaged n_s of the ring N = 4000 sweep at the <k> closest to ``targets``.

    The sweep store keeps n_s per trial as a dense histogram ``n_s[s - 1]``
    (:mod:`tanglenet.ensembles`), so the average is :func:`~tanglenet.ensembles.summarize_arrays`.
    """
    trials, arrays = _arrays(out, "ring_broad")
    summ = _csv(out, "ring_broad_summary.csv")
    avg = summarize_arrays(trials, arrays[arrays["name"] == "n_s"])
    res = {}
    for k in targets:
        row = summ.iloc[int(np.argmin(np.abs(summ["mean_degree"] - k)))]
        key = next((kk for kk in avg if np.isclose(kk[3], row["eta"])), None)
        if key is None:
            continue
        ns = np.asarray(avg[key]["n_s"]["mean"], dtype=float)
        err = np.asarray(avg[key]["n_s"]["sem"], dtype=float)
        s = np.arange(1, ns.size + 1)
        keep = ns > 0
        res[rf"$\langle k\rangle = {row['mean_degree']:.2f}$"] = {
            "s": s[keep], "n_s": ns[keep], "n_s_err": err[keep], "n": int(row["n"]),
            "mean_degree": float(row["mean_degree"]), "giant": float(row["S1"]) * int(row["n"])}
    return res
