r"""Same physics?  Runs of two DEM inputs over several seeds, compared snapshot by snapshot.

Used to validate a change of contact implementation, stiffness or time step (docs/dem.md, "The
default input and the first wave's"): for each opening angle, ``seeds`` replicas are poured,
settled and shaken with input A and with input B (the same root entropy and spawn keys, so the
same replica index means the same seed; the trajectories differ anyway: the pour of the new
input is drawn differently and the dynamics are chaotic), and at each snapshot time these are
compared between A and B:

``height_mean`` (mean sphere height above the floor), ``height_top`` (its 95th percentile),
``ke_per_particle`` (shaken snapshots only: a settled packing's KE is below the settling
criterion), ``mean_degree`` (<k>) and ``S1``.

The test of one quantity: Welch's t statistic of the two means over the seeds,
:math:`t = (\bar q_B - \bar q_A)/\sqrt{s_A^2/n_A + s_B^2/n_B}` with the Welch-Satterthwaite
degrees of freedom; p its two-sided p-value.  The inputs agree when no comparison has
p < 0.05/m, m the number of comparisons (Bonferroni: a 5 % family-wise false alarm rate when
they do agree), and the number of comparisons with p < 0.05 is not improbably large (its
binomial tail probability >= 0.05; about 0.05 m are expected by chance).  With four seeds the
first test alone missed a systematic +5-8 % shift of <k> at k_n = 2e4 (docs/dem.md).

    python -m tanglenet.dem.validation --n 500 --theta 20,112 --seeds 4 --times 0,0.5,1 \
        --out runs/physics500 [--jobs 2]
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np
import pandas as pd

from ..io import to_json, write_json
from .config import DemConfig
from .worker import run_workers

__all__ = ["QUANTITIES", "compare_inputs", "comparison_table", "run_pairs", "markdown_table"]

QUANTITIES = ("height_mean", "height_top", "ke_per_particle", "mean_degree", "S1")


def _welch(a: np.ndarray, b: np.ndarray) -> tuple[float, float, float]:
    """(t, degrees of freedom, two-sided p) of Welch's test for mean(b) - mean(a)."""
    from scipy import stats

    va, vb = a.var(ddof=1) / len(a), b.var(ddof=1) / len(b)
    se = math.sqrt(va + vb)
    if se == 0.0:
        return (0.0 if a.mean() == b.mean() else math.inf), math.nan, (1.0 if a.mean() == b.mean() else 0.0)
    t = (b.mean() - a.mean()) / se
    dof = (va + vb) ** 2 / (va ** 2 / (len(a) - 1) + vb ** 2 / (len(b) - 1))
    return float(t), float(dof), float(2 * stats.t.sf(abs(t), dof))


def comparison_table(rows_a: pd.DataFrame, rows_b: pd.DataFrame) -> pd.DataFrame:
    """One row per (theta, t, quantity): means, standard errors, Welch t, dof, p.

    ``rows_a``/``rows_b``: the observables.csv rows of every run of input A / B with a ``theta``
    column added (one row per run and snapshot)."""
    out = []
    for (theta, t), ga in rows_a.groupby(["theta", "t"]):
        gb = rows_b[(rows_b.theta == theta) & (np.isclose(rows_b.t, t))]
        for q in QUANTITIES:
            if q == "ke_per_particle" and t == 0:
                continue
            a, b = ga[q].to_numpy(float), gb[q].to_numpy(float)
            if len(a) < 2 or len(b) < 2:
                continue
            tt, dof, p = _welch(a, b)
            out.append({"theta": theta, "t": t, "quantity": q, "n_a": len(a), "n_b": len(b),
                        "mean_a": a.mean(), "se_a": a.std(ddof=1) / math.sqrt(len(a)),
                        "mean_b": b.mean(), "se_b": b.std(ddof=1) / math.sqrt(len(b)),
                        "t_stat": tt, "dof": dof, "p": p})
    return pd.DataFrame(out)


def compare_inputs(table: pd.DataFrame, *, alpha: float = 0.05) -> dict:
    """The verdict of :func:`comparison_table`: agree when no p < alpha / m (Bonferroni) **and**
    the number of comparisons with p < alpha is not improbably large for inputs that agree (its
    binomial tail probability under m independent tests at alpha is >= alpha; the comparisons are
    positively correlated, which makes this lenient).  Four seeds give few degrees of freedom, so
    a systematic shift of a few standard errors in several quantities is caught by the second
    test when no single comparison passes the first."""
    from scipy import stats

    m = len(table)
    worst = table.loc[table.p.idxmin()].to_dict() if m else {}
    below = int((table.p < alpha).sum())
    tail = float(stats.binom.sf(below - 1, m, alpha)) if m else 1.0
    return {"comparisons": m, "alpha": alpha, "threshold": alpha / m if m else None,
            "num_below_alpha": below, "expected_below_alpha": alpha * m, "binomial_tail_p": tail,
            "min_p": float(table.p.min()) if m else None, "worst": worst,
            "agree": bool(m and (table.p >= alpha / m).all() and tail >= alpha)}


def markdown_table(table: pd.DataFrame) -> str:
    """The comparison as a Markdown table (one row per angle, time and quantity)."""
    lines = ["| θ | t (s) | quantity | A: mean ± s.e. | B: mean ± s.e. | Welch t | p |", "|---|---|---|---|---|---|---|"]
    for r in table.itertuples():
        lines.append(f"| {r.theta:g}° | {r.t:g} | {r.quantity} | {r.mean_a:.4g} ± {r.se_a:.2g} | "
                     f"{r.mean_b:.4g} ± {r.se_b:.2g} | {r.t_stat:+.2f} | {r.p:.3f} |")
    return "\n".join(lines)


def run_pairs(cfg_a: DemConfig, cfg_b: DemConfig, thetas, seeds: int, out, *, jobs: int = 2,
              entropy: int = 20261217, names: tuple[str, str] = ("a", "b")) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Run (or resume) ``seeds`` replicas per angle of both inputs under ``out/<names[0]>`` and
    ``out/<names[1]>`` (side by side, :func:`tanglenet.dem.worker.run_workers`); returns their
    observables rows."""
    out = Path(out)
    specs, where = [], []
    for name, cfg in zip(names, (cfg_a, cfg_b)):
        for p, th in enumerate(thetas):
            for r in range(seeds):
                c = cfg.replace(theta=float(th), seed=int(entropy), spawn_key=(p, r))
                folder = out / name / f"theta{th:g}_r{r}"
                specs.append({"config": c.to_dict(), "out": str(folder), "ranks": 1})
                where.append((name, float(th), r, folder))
    done = run_workers(specs, jobs=jobs)
    failed = [d for d in done if "error" in d]
    if failed:
        raise RuntimeError(f"{len(failed)} run(s) failed, e.g. {failed[0]['out']}: {failed[0]['error'][-300:]}")
    tables = {name: [] for name in names}
    for name, th, r, folder in where:
        obs = pd.read_csv(folder / "observables.csv")
        obs["theta"], obs["replica"] = th, r
        tables[name].append(obs)
    return pd.concat(tables[names[0]], ignore_index=True), pd.concat(tables[names[1]], ignore_index=True)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description="Compare the first wave's DEM input (A) with the default (B).")
    ap.add_argument("--n", type=int, default=500)
    ap.add_argument("--theta", default="20,112")
    ap.add_argument("--seeds", type=int, default=4)
    ap.add_argument("--times", default="0,0.5,1")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--entropy", type=int, default=20261217)
    ap.add_argument("--stiffness", type=float, default=None, help="input B's k_n (default: DemConfig's)")
    ap.add_argument("--timestep", type=float, default=None, help="input B's dt (default: DemConfig's)")
    ap.add_argument("--name", default="b", help="folder of input B's runs under OUT")
    ap.add_argument("--out", required=True)
    ap.add_argument("--json", default=None, help="write the table and verdict here (default OUT/comparison.json)")
    args = ap.parse_args(argv)
    times = tuple(float(x) for x in args.times.split(","))
    thetas = [float(x) for x in args.theta.split(",")]
    common = dict(n=args.n, times=times, observables=None, dump=False)
    a = DemConfig.first_wave(**common)
    extra = {k: v for k, v in (("stiffness", args.stiffness), ("timestep", args.timestep)) if v is not None}
    b = DemConfig(**common, **extra)
    rows_a, rows_b = run_pairs(a, b, thetas, args.seeds, args.out, jobs=args.jobs, entropy=args.entropy,
                               names=("a", args.name))
    table = comparison_table(rows_a, rows_b)
    verdict = compare_inputs(table)
    doc = {"a": {k: getattr(a, k) for k in ("contact_style", "stiffness", "timestep", "pour_method")},
           "b": {k: getattr(b, k) for k in ("contact_style", "stiffness", "timestep", "pour_method")},
           "n": args.n, "thetas": thetas, "seeds": args.seeds, "times": list(times), "entropy": args.entropy,
           "verdict": verdict, "table": table.to_dict("records"),
           "overlap_max": {"a": float(rows_a.overlap_max.max()), "b": float(rows_b.overlap_max.max())}}
    write_json(Path(args.json) if args.json else Path(args.out) / f"comparison_{args.name}.json", doc)
    print(markdown_table(table))
    print(to_json(verdict, indent=None, strict=True))
    return 0 if verdict["agree"] else 1


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
