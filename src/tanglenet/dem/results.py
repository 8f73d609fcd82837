r"""A DEM run folder -> tables: its finished lifts, the lifted and in-container observables, P(k),
the Eq. 2 fits of <k>(t) and eta_eff(<k>; N) (Kim, Wu & Han, Figs. 1f,g,i, 2b-d, 3a-d, 4e,f).

Inputs.  ``runs`` maps a label (one opening angle, e.g. ``"θ = 20°"``) to a run folder of
``tanglenet dem run`` or a list of them (replicas: mean and standard error over the runs); a
single folder or a list of folders is also accepted (then grouped by the angle in their
manifests, as :func:`runs_by_angle` does for a parent folder).  A run's lifts are its finished
``lift_t<s>/`` folders (those with a ``summary.json``, :func:`tanglenet.dem.lift.lift_clusters`).

The lifted network is the union of the networks of all lifted clusters of one lift, on all N
particles: :math:`\langle k\rangle_{\rm lifted} = 2M/N` with M the lifted links, as in
``summary.json``.  The figures of these tables: :mod:`tanglenet.study.lift_figures`.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import numpy as np
import pandas as pd

from ..experiment.evolution import fit_log_growth
from ..fss import effective_density, fit_density_vs_degree
from ..geometry import Box, gap_cosines, gap_half_angle
from ..io import read_json, read_manifest
from ..neighbors import arc_orientations, find_arc_links, sort_edges
from ..observables import build_graph, cluster_size_distribution, degree_distribution, eccentricities, mean_clustering
from ..stats import mean_sem
from .particles import build_c_particle, opening_directions
from .run import snapshot_name

__all__ = ["Lift", "load_lift", "load_lifts", "runs_by_angle", "lift_table", "cluster_table", "degree_distributions",
           "time_series", "mean_degree_fits", "density_fits", "effective_density_points", "angle_label", "run_groups",
           "run_observables", "observables_tables", "BOND_CRITERIA", "bond_prediction", "clustering_table",
           "lifted_cluster_sizes", "lifted_k_half"]


# ----------------------------------------------------------------------------------------------
# loading
# ----------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class Lift:
    """One finished lift of a DEM run.

    ``clusters``: clusters.csv (lift order); ``members``: members.parquet (cluster, particle, mol,
    ring centre x, y, z and normal nx, ny, nz at completion); ``edges``: (M, 2) int64, the lifted
    links of all clusters (rows of the snapshot table), ``edge_cluster`` (M,) the cluster of each;
    ``in_container_edges``: (M0, 2) the in-container links of the same snapshot
    (``networks/t<s>.parquet``), or None if not stored; ``ring_radius``: R = D/2 of the run's
    particle template (d); ``summary``: summary.json.
    """

    run: Path
    folder: Path
    theta: float
    n: int
    t: float
    ring_radius: float
    clusters: pd.DataFrame
    members: pd.DataFrame
    edges: np.ndarray
    edge_cluster: np.ndarray
    in_container_edges: np.ndarray | None
    summary: dict


def _manifest(run: Path) -> dict:
    return read_manifest(run)


def _ring_radius(params: dict) -> float:
    tpl = build_c_particle(float(params["theta"]), params.get("num_spheres"),
                           ring_diameter=float(params.get("ring_diameter", 8.8)))
    return float(tpl.ring_radius)


def load_lift(folder) -> Lift:
    """The lift stored in ``folder`` (``<run>/lift_t<s>/``); raises ``ValueError`` if it is not finished.

    Read once per version of its ``summary.json`` (the figures of one report share it): treat the
    tables of the returned :class:`Lift` as read-only."""
    folder = Path(folder)
    summary = folder / "summary.json"
    if not summary.exists():
        raise ValueError(f"{folder} holds no finished lift (no summary.json)")
    return _read_lift(folder.resolve(), summary.stat().st_mtime_ns)


@lru_cache(maxsize=64)
def _read_lift(folder: Path, _version: int) -> Lift:
    run = folder.parent
    params = _manifest(run)["params"]
    summary = read_json(folder / "summary.json")
    t = float(summary["t"])
    clusters = pd.read_csv(folder / "clusters.csv")
    members = pd.read_parquet(folder / "members.parquet")
    e = pd.read_parquet(folder / "edges.parquet")
    edges = e[["i", "j"]].to_numpy(np.int64).reshape(-1, 2)
    net = run / "networks" / f"{snapshot_name(t)}.parquet"
    ic = pd.read_parquet(net)[["i", "j"]].to_numpy(np.int64).reshape(-1, 2) if net.exists() else None
    return Lift(run=run, folder=folder, theta=float(params["theta"]), n=int(summary["n"]), t=t,
                ring_radius=_ring_radius(params), clusters=clusters, members=members, edges=edges,
                edge_cluster=e["cluster"].to_numpy(np.int64), in_container_edges=ic, summary=summary)


def load_lifts(run) -> list[Lift]:
    """Every finished lift of the run folder ``run``, by snapshot time."""
    lifts = [load_lift(p) for p in sorted(Path(run).glob("lift_t*")) if (p / "summary.json").exists()]
    return sorted(lifts, key=lambda x: x.t)


def angle_label(theta: float) -> str:
    return f"θ = {theta:g}°"


def runs_by_angle(folder) -> dict:
    """``{"θ = 20°": [run folders], ...}`` for the run folders (``theta*_r*``) below ``folder``, by angle."""
    out = {}
    runs = [p for p in Path(folder).iterdir() if (p / "manifest.json").exists() and (p / "observables.csv").exists()]
    for p in sorted(runs, key=lambda p: (float(_manifest(p)["params"]["theta"]), p.name)):
        out.setdefault(angle_label(float(_manifest(p)["params"]["theta"])), []).append(p)
    return out


def run_groups(runs) -> dict:
    """label -> list of run folders."""
    if isinstance(runs, dict):
        return {str(k): [Path(r) for r in (v if isinstance(v, (list, tuple)) else [v])] for k, v in runs.items()}
    items = runs if isinstance(runs, (list, tuple)) else [runs]
    out = {}
    for r in items:
        r = Path(r)
        out.setdefault(angle_label(float(_manifest(r)["params"]["theta"])), []).append(r)
    return out


def run_observables(run: Path) -> pd.DataFrame:
    """The in-container observables of a run folder (its ``observables.csv``; one row per snapshot)."""
    return pd.read_csv(Path(run) / "observables.csv")


def observables_tables(runs: dict) -> dict:
    """``{label: run folder or [run folders]}`` -> the same labels with their observables tables
    (:func:`run_observables`; a DataFrame passes through), for the DEM figures of
    :mod:`tanglenet.plotting.dem`, which take tables, not folders."""
    def one(run):
        return run if isinstance(run, pd.DataFrame) else run_observables(run)

    return {label: [one(r) for r in rr] if isinstance(rr, (list, tuple)) else one(rr) for label, rr in runs.items()}


def _at(obs: pd.DataFrame, t: float) -> pd.Series | None:
    hit = obs[np.isclose(obs["t"].to_numpy(float), t, rtol=0, atol=1e-9)]
    return hit.iloc[0] if len(hit) else None


# ----------------------------------------------------------------------------------------------
# tables
# ----------------------------------------------------------------------------------------------

def lift_table(runs) -> pd.DataFrame:
    """One row per lift: label, run, theta, n, t, the lifted S1, S2, chi, mean_degree, num_links,
    num_clusters, the largest lifted cluster's size, L_z/D and W (d), and the in-container values
    ``ic_S1``, ``ic_S2``, ``ic_chi``, ``ic_mean_degree`` of the same snapshot (observables.csv)."""
    rows = []
    for label, folders in run_groups(runs).items():
        for run in folders:
            obs = run_observables(run)
            for lf in load_lifts(run):
                s = lf.summary
                c = lf.clusters
                big = c.loc[c["size"].idxmax()] if len(c) else None
                o = _at(obs, lf.t)
                rows.append({"label": label, "run": str(run), "theta": lf.theta, "n": lf.n, "t": lf.t,
                             "S1": s["S1"], "S2": s.get("S2", np.nan), "chi": s["chi"], "mean_degree": s["mean_degree"],
                             "num_links": s["num_links"], "num_clusters": s["num_clusters"],
                             "largest_size": np.nan if big is None else int(big["size"]),
                             "largest_L_z_over_D": np.nan if big is None else float(big["L_z_over_D"]),
                             "largest_W": np.nan if big is None else float(big["W"]),
                             **{f"ic_{k}": np.nan if o is None else float(o.get(k, np.nan))
                                for k in ("S1", "S2", "chi", "mean_degree")}})
    return pd.DataFrame(rows, columns=["label", "run", "theta", "n", "t", "S1", "S2", "chi", "mean_degree", "num_links",
                                       "num_clusters", "largest_size", "largest_L_z_over_D", "largest_W", "ic_S1",
                                       "ic_S2", "ic_chi", "ic_mean_degree"])


def _cluster_mean_eccentricity(lf: Lift) -> np.ndarray:
    """Node-averaged eccentricity of each lifted cluster's own network (its largest component)."""
    out = np.zeros(len(lf.clusters))
    for k, cid in enumerate(lf.clusters["cluster"].to_numpy()):
        nodes = np.sort(lf.members.loc[lf.members["cluster"] == cid, "particle"].to_numpy(np.int64))
        ce = lf.edges[lf.edge_cluster == cid]
        if len(nodes) < 2 or len(ce) == 0:
            continue
        out[k] = eccentricities(len(nodes), np.searchsorted(nodes, ce)).mean
    return out


def cluster_table(runs, *, mean_eccentricity: bool = False) -> pd.DataFrame:
    """Every lifted cluster of every lift: the columns of clusters.csv plus label, run, theta, n,
    t, ``rank`` (1 = the largest of its lift, ties in lift order) and, with ``mean_eccentricity``,
    the node-averaged eccentricity of the cluster's own lifted network (``mean_eccentricity``;
    its largest component, :func:`tanglenet.observables.eccentricities`)."""
    parts = []
    for label, folders in run_groups(runs).items():
        for run in folders:
            for lf in load_lifts(run):
                c = lf.clusters.copy()
                c.insert(0, "label", label)
                c.insert(1, "run", str(run))
                c.insert(2, "theta", lf.theta)
                c.insert(3, "n", lf.n)
                c.insert(4, "t", lf.t)
                order = np.lexsort((c["cluster"].to_numpy(), -c["size"].to_numpy()))
                rank = np.empty(len(c), dtype=np.int64)
                rank[order] = np.arange(1, len(c) + 1)
                c["rank"] = rank
                if mean_eccentricity:
                    c["mean_eccentricity"] = _cluster_mean_eccentricity(lf)
                parts.append(c)
    return pd.concat(parts, ignore_index=True) if parts else pd.DataFrame()


def degree_distributions(runs) -> list[dict]:
    r"""P(k) of the in-container and the lifted network at each lift time, averaged over replicas.

    One dict per (label, t, state) with ``label``, ``t``, ``state`` ("in-container" or "lifted"),
    ``P_k`` (:math:`P(k) = N_k/N`, k = 0..k_max, the mean over replicas; each sums to 1),
    ``P_k_err`` (standard error, NaN for one replica), ``mean_degree`` (mean over replicas of
    :math:`\langle k\rangle = 2M/N`), ``replicas`` and ``n``.  The lifted network is the union of
    the lifted clusters' links on all N particles; in-container links come from
    ``networks/t<s>.parquet`` (runs without it give no in-container entry).
    """
    acc = {}
    for label, folders in run_groups(runs).items():
        for run in folders:
            for lf in load_lifts(run):
                for state, edges in (("in-container", lf.in_container_edges), ("lifted", lf.edges)):
                    if edges is None:
                        continue
                    pk = degree_distribution(lf.n, edges)
                    acc.setdefault((label, round(lf.t, 9), state), []).append((pk, 2.0 * len(edges) / lf.n, lf.n))
    out = []
    for (label, t, state), items in acc.items():
        kmax = max(len(p) for p, _, _ in items)
        mat = np.zeros((len(items), kmax))
        for r, (p, _, _) in enumerate(items):
            mat[r, :len(p)] = p
        m = len(items)
        out.append({"label": label, "t": t, "state": state, "P_k": mat.mean(axis=0),
                    "P_k_err": mat.std(axis=0, ddof=1) / np.sqrt(m) if m > 1 else np.full(kmax, np.nan),
                    "mean_degree": float(np.mean([k for _, k, _ in items])), "replicas": m,
                    "n": sorted({n for _, _, n in items})})
    return out


def clustering_table(runs) -> pd.DataFrame:
    r"""Fig. 3e: the mean clustering coefficient :math:`C` (paper's convention,
    :func:`tanglenet.observables.mean_clustering`: :math:`C_i = 0` for :math:`k_i < 2`, averaged
    over all N particles) of every in-container snapshot and every lifted network.

    One row per (run, t, state) with ``label``, ``run`` (folder name), ``theta``, ``n``, ``t``,
    ``state`` ("in-container": the ``clustering`` column of ``observables.csv``; "lifted": computed
    here from the lifted links on all N particles), ``mean_degree`` (2M/N) and ``clustering``.
    Runs made before ``observables.csv`` had the column are computed from ``networks/t<s>.parquet``;
    a snapshot with neither gives no in-container row.
    """
    rows = []
    for label, folders in run_groups(runs).items():
        for run in folders:
            obs = run_observables(run)
            theta = float(_manifest(run)["params"]["theta"])
            for _, r in obs.iterrows():
                c = float(r["clustering"]) if "clustering" in obs else np.nan
                net = Path(run) / "networks" / f"{snapshot_name(float(r['t']))}.parquet"
                if not np.isfinite(c) and net.exists():  # runs made before the column: from the stored network
                    e = pd.read_parquet(net)[["i", "j"]].to_numpy(np.int64).reshape(-1, 2)
                    c = mean_clustering(build_graph(int(r["n"]), e))
                if np.isfinite(c):
                    rows.append({"label": label, "run": run.name, "theta": theta, "n": int(r["n"]), "t": float(r["t"]),
                                 "state": "in-container", "mean_degree": float(r["mean_degree"]), "clustering": c})
            for lf in load_lifts(run):
                rows.append({"label": label, "run": run.name, "theta": lf.theta, "n": lf.n, "t": lf.t, "state": "lifted",
                             "mean_degree": 2.0 * len(lf.edges) / lf.n,
                             "clustering": mean_clustering(build_graph(lf.n, lf.edges))})
    return pd.DataFrame(rows, columns=["label", "run", "theta", "n", "t", "state", "mean_degree", "clustering"])


def lifted_cluster_sizes(runs, *, mean_degree: float = 2.1) -> list[dict]:
    r"""Fig. 3g / Extended Data Fig. 6e-h: the cluster-size distribution :math:`n_s` (clusters of s
    particles per particle) of the lifted network whose :math:`\langle k
angle` is closest to
    ``mean_degree``, one per label.

    The lifted network's clusters are its connected components on all N particles (a lifted
    cluster that broke into pieces on the way up counts as its pieces, as the network of Eq. 5
    does; singletons included).  Each dict: ``label``, ``run``, ``t``, ``n``, ``mean_degree``,
    ``s`` and ``n_s`` (sizes present only), ``giant`` (the largest size).
    """
    out = []
    for label, folders in run_groups(runs).items():
        lifts = [lf for run in folders for lf in load_lifts(run)]
        if not lifts:
            continue
        lf = min(lifts, key=lambda x: abs(2.0 * len(x.edges) / x.n - mean_degree))
        s, n_s = cluster_size_distribution(lf.n, lf.edges)
        out.append({"label": label, "run": lf.run.name, "t": lf.t, "n": lf.n, "mean_degree": 2.0 * len(lf.edges) / lf.n,
                    "s": s, "n_s": n_s, "giant": int(s.max())})
    return out


def lifted_k_half(lifts) -> pd.DataFrame:
    r"""Fig. 3a inset: the lifted :math:`k_{1/2}` (the :math:`\langle k\rangle` where the lifted
    :math:`S_1 = 1/2`) of each angle, from its lifts (several shaking times and seeds pooled).

    ``lifts``: rows with theta, S1 and mean_degree (the lifted values, e.g. :func:`lift_table`).
    Per angle, ``k_lower`` is the largest lifted :math:`\langle k\rangle` with :math:`S_1 < 1/2`
    and ``k_upper`` the smallest with :math:`S_1 > 1/2`.  With both and ``k_lower < k_upper`` the
    crossing is bracketed: ``k_half`` interpolates linearly in S1 between those two lifts
    (``kind`` "interpolated"; the bracket is its uncertainty, no error bar is claimed beyond it).
    Otherwise ``k_half`` is a bound: "lower" (every lift has S1 < 1/2: :math:`k_{1/2} >`
    ``k_lower``), "upper" (every lift S1 > 1/2), "equal" (a lift at S1 = 1/2 exactly) or
    "crossed" (the S1 of the lifts is not monotonic in :math:`\langle k\rangle` across 1/2:
    ``k_half`` the midpoint of the two).  Columns theta, lifts, k_half, k_lower, k_upper, kind,
    sorted by theta.

    Examples
    --------
    >>> t = pd.DataFrame({"theta": [46.0, 46.0, 20.0], "S1": [0.44, 0.834, 0.246],
    ...                   "mean_degree": [2.696, 3.024, 2.148]})
    >>> r = lifted_k_half(t)
    >>> r[["theta", "kind"]].values.tolist(), round(float(r["k_half"].iloc[1]), 3)
    ([[20.0, 'lower'], [46.0, 'interpolated']], 2.746)
    """
    for c in ("theta", "S1", "mean_degree"):
        if c not in lifts.columns:
            raise ValueError(f"the lift table has no column {c!r}")
    rows = []
    for theta, g in pd.DataFrame(lifts).groupby("theta", sort=True):
        s1, k = g["S1"].to_numpy(float), g["mean_degree"].to_numpy(float)
        below, above = s1 < 0.5, s1 > 0.5
        lo = float(k[below].max()) if below.any() else np.nan
        hi = float(k[above].min()) if above.any() else np.nan
        if (s1 == 0.5).any():
            kind, val = "equal", float(k[s1 == 0.5].mean())
        elif below.any() and above.any():
            s_lo = float(s1[below][np.argmax(k[below])])
            s_hi = float(s1[above][np.argmin(k[above])])
            if lo < hi:
                kind, val = "interpolated", lo + (0.5 - s_lo) / (s_hi - s_lo) * (hi - lo)
            else:
                kind, val = "crossed", 0.5 * (lo + hi)
        elif below.any():
            kind, val = "lower", lo
        else:
            kind, val = "upper", hi
        rows.append({"theta": float(theta), "lifts": len(g), "k_half": val, "k_lower": lo, "k_upper": hi, "kind": kind})
    return pd.DataFrame(rows, columns=["theta", "lifts", "k_half", "k_lower", "k_upper", "kind"])


def time_series(runs, column: str) -> dict:
    """label -> {"in-container": (t, mean, sem, per-run table), "lifted": (...)}: ``column`` against t."""
    out = {}
    lifts = lift_table(runs)
    for label, folders in run_groups(runs).items():
        ic = pd.concat([run_observables(r)[["t", column]].assign(run=str(r)) for r in folders], ignore_index=True)
        lt = lifts[lifts["label"] == label][["t", column, "run"]]
        out[label] = {}
        for state, df in (("in-container", ic), ("lifted", lt)):
            if len(df):
                s = mean_sem(df, ["t"], [column], count="replicas")
                out[label][state] = (s["t"].to_numpy(), s[column].to_numpy(), s[f"{column}_sem"].to_numpy(), df)
    return out


def mean_degree_fits(runs) -> dict:
    r"""Fits of Eq. 2, :math:`\langle k\rangle(t) = k_0 + \alpha\ln(1 + t/t_0)`, to the in-container
    and the lifted :math:`\langle k\rangle(t)` of each label (:func:`tanglenet.experiment.evolution.fit_log_growth`).

    Returns ``{label: {"in-container": fit or reason, "lifted": fit or reason}}``: a
    :class:`~tanglenet.experiment.evolution.LogGrowthFit`, or a string saying why there is none.
    With replicas whose standard errors are all > 0 the means are fitted with them as absolute
    errors (three times: the curve passes through the means, the parameter errors are propagated
    from theirs, and there is no goodness of fit); otherwise every run's point is fitted
    unweighted (errors from the scatter, needs 4 points).  "not determined: ..." (a string, never
    a fit) where the data cannot constrain the three parameters: fewer than 3 distinct times, 3
    times of one replica (the curve goes through any 3 points and nothing measures its errors),
    or a fit that :attr:`~tanglenet.experiment.evolution.LogGrowthFit.undetermined` rejects
    (:math:`t_0` at its bound, e.g. convex data, where :math:`\alpha` runs off to thousands, or a
    relative error of :math:`t_0` or :math:`\alpha` of 1 or more).
    """
    out = {}
    for label, series in time_series(runs, "mean_degree").items():
        out[label] = {}
        for state, (t, y, e, df) in series.items():
            if len(t) < 3:
                out[label][state] = f"not determined: {len(t)} time(s), Eq. 2 needs 3"
                continue
            weighted = bool(np.all(np.isfinite(e) & (e > 0)))
            if not weighted and len(df) < 4:
                out[label][state] = (f"not determined: {len(t)} times of one replica for 3 parameters (the curve "
                                     "passes through any 3 points; nothing measures its errors)")
                continue
            try:
                if weighted:
                    fit = fit_log_growth(t, y, sigma=e, label=f"{label}, {state}")
                else:
                    fit = fit_log_growth(df["t"], df["mean_degree"], label=f"{label}, {state}")
            except ValueError as exc:
                out[label][state] = f"not determined: {exc}"
                continue
            why = fit.undetermined
            out[label][state] = fit if why is None else f"not determined: {why}"
    return out


def density_fits(fits) -> dict:
    """eta(<k>; N) fits: a dict (``stages/ring_fss.json`` "fits"), a reproduce folder, or a
    ring_fss summary table (fitted here with :func:`tanglenet.fss.fit_density_vs_degree`)."""
    if isinstance(fits, pd.DataFrame):
        return fit_density_vs_degree(fits)
    if isinstance(fits, (str, Path)):
        p = Path(fits)
        if (p / "stages" / "ring_fss.json").exists():
            return {int(k): v for k, v in read_json(p / "stages" / "ring_fss.json")["fits"].items()}
        if (p / "data" / "ring_fss_summary.csv").exists():
            return fit_density_vs_degree(pd.read_csv(p / "data" / "ring_fss_summary.csv"))
        raise ValueError(f"{p} holds no ring_fss stage (stages/ring_fss.json or data/ring_fss_summary.csv)")
    return {int(k): v for k, v in dict(fits).items()}


def effective_density_points(runs, fits, *, states=("lifted", "in-container")) -> pd.DataFrame:
    r"""Per run and time, :math:`\eta_{\rm eff}(\langle k\rangle; N)` (:func:`tanglenet.fss.effective_density`,
    the ring-model density with the same :math:`\langle k\rangle`) with S1, S2, chi and <k>.

    ``fits``: the eta(<k>; N) fits (see :func:`density_fits`).  Lifted points at the lift
    times, in-container points at every snapshot time.  Columns: label, run, n, t, state,
    mean_degree, S1, S2, chi, eta_eff, ``fit_n`` (the fitted N used: the run's own, the nearest
    when N lies outside the fitted sizes, -1 when the two neighbouring sizes are interpolated),
    ``n_extrapolated`` (N outside the fitted sizes), ``k_range`` (the <k> range the fit(s) used
    were fitted on) and ``k_extrapolated`` (<k> outside it).
    """
    f = density_fits(fits)
    sizes = sorted(f)
    rows = []
    lifts = lift_table(runs)
    for label, folders in run_groups(runs).items():
        for run in folders:
            n = int(_manifest(run)["params"]["n"])
            parts = []
            if "lifted" in states:
                mine = lifts[lifts["run"] == str(run)]
                parts.append(mine[["t", "mean_degree", "S1", "S2", "chi"]].assign(state="lifted"))
            if "in-container" in states:
                o = run_observables(run)
                parts.append(o[["t", "mean_degree", "S1", "S2", "chi"]].assign(state="in-container"))
            # the fit effective_density uses: this N's, the nearest fitted size outside their range,
            # or (fit_n = -1) the two neighbours interpolated in log N
            fit_n = n if n in f else sizes[0] if n < sizes[0] else sizes[-1] if n > sizes[-1] else -1
            ranges = [f[s].get("k_range", [-np.inf, np.inf]) for s in ([fit_n] if fit_n > 0 else sizes)]
            k_lo, k_hi = max(r[0] for r in ranges), min(r[1] for r in ranges)
            for df in parts:
                for r in df.itertuples(index=False):
                    k = float(r.mean_degree)
                    rows.append({"label": label, "run": str(run), "n": n, "t": float(r.t), "state": r.state,
                                 "mean_degree": k, "S1": float(r.S1), "S2": float(r.S2), "chi": float(r.chi),
                                 "eta_eff": float(effective_density(k, n, f)), "fit_n": int(fit_n),
                                 "n_extrapolated": fit_n not in (n, -1), "k_extrapolated": not (k_lo <= k <= k_hi),
                                 "k_range": (float(k_lo), float(k_hi))})
    return pd.DataFrame(rows)


# ----------------------------------------------------------------------------------------------
# which in-container links are mechanical bonds (issue 19, part 3)
# ----------------------------------------------------------------------------------------------

#: the link criteria compared by :func:`bond_prediction`: the paper's Hopf link (Eq. 5) and the
#: arc-aware criteria (a), (b) of :func:`tanglenet.geometry.gap_half_angle`
BOND_CRITERIA = ("hopf", "a", "b")


def _binomial(k: int, n: int) -> tuple[float, float]:
    if n == 0:
        return float("nan"), float("nan")
    p = k / n
    return p, float(np.sqrt(p * (1.0 - p) / n))


def bond_prediction(lift) -> pd.DataFrame:
    r"""How well each link criterion predicts the mechanical bonds that a lift reveals.

    Every in-container Hopf link of the lifted snapshot gets two labels: ``co_member`` (both
    particles end in the same lifted cluster) and ``survives`` (the pair is still Hopf-linked in
    its lifted cluster).  A criterion *keeps* a subset of the Hopf links: Hopf all of them, the
    arc criteria (a), (b) those whose arcs pass through each other's material (opening directions
    from the snapshot's centres of mass, :func:`tanglenet.dem.particles.opening_directions`;
    thickness ratio d/D of the run's template).  Precision = P(label | kept), recall =
    P(kept | label), over the Hopf links of the snapshot.  Hopf's recall is 1 by construction and
    its precision is the label's base rate, which a random subset of the Hopf links would also
    have: a criterion predicts bonds better than chance when its precision is higher.

    Parameters
    ----------
    lift : Lift or path
        A finished lift (:func:`load_lift`, or its ``lift_t<s>`` folder).  Its run folder must hold
        the snapshot table (with centres of mass) and the in-container network of that time.

    Returns
    -------
    pandas.DataFrame
        One row per criterion (:data:`BOND_CRITERIA`): theta, t, n, hopf_links, kept, and per label
        ``<label>_rate``, ``precision_<label>``, ``recall_<label>`` with binomial standard errors
        ``..._se`` (links of one packing are correlated: these are lower bounds), plus the lift's
        S1 and mean degree.

    Raises
    ------
    ValueError
        If a snapshot particle is in no lifted cluster, the in-container network is missing, or an
        arc link is not a Hopf link (the criteria are nested by construction).

    References
    ----------
    Kim, Wu & Han, "Percolation transition in entangled granular networks": Eq. 5 (Hopf link),
    Methods "Entanglement criterion" (a good approximation "especially when theta is small").

    Examples
    --------
    >>> from tanglenet.dem.results import BOND_CRITERIA
    >>> BOND_CRITERIA
    ('hopf', 'a', 'b')
    """
    lf = lift if isinstance(lift, Lift) else load_lift(lift)
    if lf.in_container_edges is None:
        raise ValueError(f"{lf.run} holds no in-container network at t = {lf.t} s (networks/{snapshot_name(lf.t)}.parquet)")
    params = _manifest(lf.run)["params"]
    snap = pd.read_parquet(lf.run / "snapshots" / f"{snapshot_name(lf.t)}.parquet")
    pos = snap[["x", "y", "z"]].to_numpy(np.float64)
    nrm = snap[["nx", "ny", "nz"]].to_numpy(np.float64)
    u = opening_directions(pos, nrm, snap[["com_x", "com_y", "com_z"]].to_numpy(np.float64))
    hopf = sort_edges(lf.in_container_edges)
    cluster = np.full(len(snap), -1, dtype=np.int64)
    cluster[lf.members.particle.to_numpy(np.int64)] = lf.members.cluster.to_numpy(np.int64)
    if (cluster < 0).any():
        raise ValueError(f"{lf.folder}: {int((cluster < 0).sum())} particle(s) of the snapshot are in no lifted cluster")
    key = len(snap) + 1
    code = hopf[:, 0] * key + hopf[:, 1]
    lifted = np.sort(lf.edges, axis=1)
    labels = {"co_member": cluster[hopf[:, 0]] == cluster[hopf[:, 1]],
              "survives": np.isin(code, lifted[:, 0] * key + lifted[:, 1])}
    lo, hi = pos.min(axis=0), pos.max(axis=0)
    box = Box(tuple((hi - lo) * (1 + 1e-9) + 1e-9), origin=tuple(lo))
    ring_d = 2.0 * lf.ring_radius
    rows = []
    for crit in BOND_CRITERIA:
        if crit == "hopf":
            kept = np.ones(len(hopf), dtype=bool)
        else:
            alpha = gap_half_angle(float(params["theta"]), crit, thickness_ratio=1.0 / ring_d)   # d = 1
            arcs = sort_edges(find_arc_links(pos, arc_orientations(nrm, u, gap_cosines(alpha)), box=box,
                                             radius=lf.ring_radius))
            acode = arcs[:, 0] * key + arcs[:, 1]
            if not np.isin(acode, code).all():
                raise ValueError(f"{lf.folder}: an arc link (criterion {crit}) is not an in-container Hopf link")
            kept = np.isin(code, acode)
        row = {"run": lf.run.name, "theta": lf.theta, "t": lf.t, "n": lf.n, "criterion": crit,
               "hopf_links": int(len(hopf)), "kept": int(kept.sum()), "lifted_S1": float(lf.summary["S1"]),
               "lifted_mean_degree": float(lf.summary["mean_degree"])}
        for name, y in labels.items():
            row[f"{name}_rate"] = float(y.mean()) if len(y) else float("nan")
            tp = int((kept & y).sum())
            row[f"precision_{name}"], row[f"precision_{name}_se"] = _binomial(tp, int(kept.sum()))
            row[f"recall_{name}"], row[f"recall_{name}_se"] = _binomial(tp, int(y.sum()))
        rows.append(row)
    return pd.DataFrame(rows)
