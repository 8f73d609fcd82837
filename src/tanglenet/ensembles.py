r"""Ensembles: sweeps over (model, N, eta, boundary) x T trials, a resumable result store, executors.

A *grid point* ``p`` is one (model, boundary, N, eta) in the fixed order
``for model, for periodic, for N, for eta``; replica ``r`` of point ``p`` draws everything from
``SeedSequence(entropy, spawn_key=(p, r))``, so a trial's result depends only on the root
entropy and its grid position - not on the number of workers, their order, or a restart
(``tanglenet.random``).  Raising ``trials`` later adds replicas and keeps the old ones.

Result folder (one per sweep)::

    DIR/manifest.json               kind "tanglenet.sweep", params, entropy, version, git revision
    DIR/trials/chunk-*.parquet      per-trial rows, written atomically as trials finish
    DIR/arrays/chunk-*.parquet      per-trial arrays (P(k), n_s, spectra) when requested

A rerun of the same sweep reads the chunks, skips finished trials and computes the rest;
a folder written by a different sweep is refused.  The final table is sorted by (point, trial)
and identical to an uninterrupted run.

Single-pass sweeps (``run_nz``) use the same store: grid point = size index, replica = sample,
and each finished sample writes its curves on the density grid (fixed-m and Poisson-weighted)
and its wrapping events.

Executors: ``executor=None`` with ``workers=1`` runs in this process; ``workers > 1`` uses a
local process pool (``spawn``; one numba thread per worker); an object with ``submit`` (a
``concurrent.futures.Executor`` or a ``dask.distributed.Client``) is used as given.  Dask is
imported only when a scheduler address is given (:func:`dask_client`).
"""

from __future__ import annotations

import concurrent.futures as cf
import hashlib
import itertools
import json
import os
import time
import uuid
from dataclasses import asdict, dataclass
from pathlib import Path

import numba
import numpy as np
import pandas as pd

from . import fss
from .io import jsonable, read_manifest, write_manifest, write_table
from .models import MODELS, draw_configuration, links_of, model_names, sample
from .observables import compute_observables
from .random import resolve_entropy, seed_sequence
from .spanning import face_bits, first_spanning
from .shapes import get_shape, shape_names
from .sweep import box_for_sweep, sample_sweep, sweep_configuration, wrapping_of

__all__ = ["SweepSpec", "NZSpec", "parse_range", "grid_points", "run_trial", "run_sweep", "load_trials",
           "load_arrays", "summarize", "summarize_arrays", "run_nz", "load_nz", "dask_client", "SCALARS",
           "threshold_report"]

SWEEP_KIND = "tanglenet.sweep"
NZ_KIND = "tanglenet.nz"
#: The model names (:mod:`tanglenet.shapes` and ``er``), as of import; checks use :func:`model_names`.
MODELS = MODELS

#: Scalar columns every trial row has (plus wrap_* in periodic continuum boxes).
SCALARS = ("S1", "S2", "chi", "mean_degree", "num_links", "num_clusters")
WRAP_COLUMNS = ("wrap_any", "wrap_x", "wrap_y", "wrap_z", "wrap_all", "wrap_one")
KEY_COLUMNS = ("point", "trial", "model", "n", "eta", "periodic")


def parse_range(text: str, what: str = "--eta") -> list[float]:
    """'1.5:3.0:0.05' -> [1.5, 1.55, ..., 3.0] (stop included); or a comma list '2.0,2.1'."""
    text = str(text).strip()
    if ":" in text:
        parts = text.split(":")
        if len(parts) != 3:
            raise ValueError(f"{what}: a range is start:stop:step, got {text!r}")
        try:
            start, stop, step = (float(x) for x in parts)
        except ValueError:
            raise ValueError(f"{what}: {text!r} is not start:stop:step of numbers") from None
        if not all(np.isfinite([start, stop, step])):
            raise ValueError(f"{what}: {text!r} has a non-finite number")
        if step <= 0:
            raise ValueError(f"{what}: the step must be > 0, got {step}")
        if stop < start:
            raise ValueError(f"{what}: stop {stop} is smaller than start {start}")
        k = int(np.floor((stop - start) / step + 1e-9))
        values = [round(start + i * step, 12) for i in range(k + 1)]
    else:
        try:
            values = [float(x) for x in text.split(",") if x.strip()]
        except ValueError:
            raise ValueError(f"{what}: {text!r} is not a comma list of numbers") from None
        if not values:
            raise ValueError(f"{what}: empty list")
    for v in values:
        if not np.isfinite(v) or v <= 0:
            raise ValueError(f"{what}: densities must be finite and > 0, got {v}")
    return values


def _check_model(model: str) -> None:
    if model not in model_names():
        raise ValueError(f"unknown model {model!r}; choose one of {', '.join(model_names())}")


def _check_ns(ns) -> tuple[int, ...]:
    out = []
    for n in ns:
        if isinstance(n, bool) or not float(n).is_integer() or int(n) <= 0:
            raise ValueError(f"N must be positive integers, got {n!r}")
        out.append(int(n))
    if not out:
        raise ValueError("the list of N is empty")
    if len(set(out)) != len(out):
        raise ValueError(f"the list of N has duplicates: {out}")
    return tuple(out)


@dataclass(frozen=True)
class SweepSpec:
    """A grid sweep: models x boundaries x N x densities, ``trials`` replicas per point.

    ``densities`` are eta = n v_ex (the mean degree <k> for ``er``); ``observables`` names the
    extra observables of :func:`tanglenet.observables.compute_observables` to record
    (empty: S1, S2, chi, <k>, link and cluster counts, and wrapping in periodic boxes).
    """

    models: tuple[str, ...]
    ns: tuple[int, ...]
    densities: tuple[float, ...]
    trials: int
    boundaries: tuple[bool, ...] = (False,)
    observables: tuple[str, ...] = ()
    diameter: float = 1.0
    entropy: int | None = None

    def __post_init__(self):
        models = tuple(self.models) if not isinstance(self.models, str) else (self.models,)
        for m in models:
            _check_model(m)
        object.__setattr__(self, "models", models)
        object.__setattr__(self, "ns", _check_ns(self.ns))
        dens = tuple(round(float(x), 12) for x in self.densities)
        if not dens or any(not np.isfinite(x) or x <= 0 for x in dens):
            raise ValueError(f"densities must be finite and > 0, got {self.densities!r}")
        object.__setattr__(self, "densities", dens)
        if isinstance(self.trials, bool) or int(self.trials) != self.trials or int(self.trials) <= 0:
            raise ValueError(f"trials must be a positive integer, got {self.trials!r}")
        object.__setattr__(self, "trials", int(self.trials))
        object.__setattr__(self, "boundaries", tuple(bool(b) for b in self.boundaries))
        object.__setattr__(self, "observables", tuple(self.observables))
        for m in models:
            if m == "er":
                for n in self.ns:
                    if max(dens) > n - 1:
                        raise ValueError(f"mean degree {max(dens)} is impossible for an ER graph of N = {n}")

    def identity(self) -> dict:
        """Parameters that define the grid and its seeds (``trials`` may grow on a rerun)."""
        return {"models": list(self.models), "ns": list(self.ns), "densities": list(self.densities),
                "boundaries": list(self.boundaries), "observables": list(self.observables),
                "diameter": self.diameter}


def grid_points(spec: SweepSpec) -> list[tuple[str, bool, int, float]]:
    """(model, periodic, N, eta) of every grid point, in point-index order."""
    pts = []
    for model, periodic, n, eta in itertools.product(spec.models, spec.boundaries, spec.ns, spec.densities):
        if model == "er" and periodic:
            continue  # no geometry: one boundary only
        pts.append((model, periodic, n, eta))
    return pts


def _split_observables(values: dict) -> tuple[dict, dict]:
    """Scalars -> row columns; arrays -> per-trial arrays, made averageable across trials.

    ``{"s", "n_s"}`` becomes a dense histogram ``n_s[s - 1]``, s = 1..s_max (zero where absent);
    ``{"bins", "density"}`` (a spectrum) becomes ``<name>`` (densities) plus ``<name>_centre_index``
    (bin centres in units of the bin width), so spectra with different ranges align.
    """
    scalars, arrays = {}, {}
    for k, v in values.items():
        if v is None:
            continue
        if isinstance(v, (bool, np.bool_, int, float, np.integer, np.floating)):
            scalars[k] = v
        elif isinstance(v, dict) and {"s", "n_s"} <= set(v):
            sizes = np.asarray(v["s"], dtype=np.int64)
            dense = np.zeros(int(sizes.max()) if sizes.size else 0)
            dense[sizes - 1] = np.asarray(v["n_s"], dtype=np.float64)
            arrays[k] = dense
        elif isinstance(v, dict) and {"bins", "density"} <= set(v):
            bins = np.asarray(v["bins"], dtype=np.float64)
            dens = np.asarray(v["density"], dtype=np.float64)
            if bins.size >= 2 and dens.size == bins.size - 1:
                width = float(np.median(np.diff(bins)))
                centres = 0.5 * (bins[1:] + bins[:-1])
                arrays[k] = dens
                arrays[f"{k}_centre_index"] = np.rint(centres / width)
                scalars[f"{k}_bin_width"] = width
        elif isinstance(v, dict):
            for kk, vv in v.items():
                s, a = _split_observables({f"{k}_{kk}": vv})
                scalars.update(s)
                arrays.update(a)
        else:
            try:
                arr = np.asarray(v, dtype=np.float64)
            except (TypeError, ValueError):
                continue
            if arr.ndim == 0:
                scalars[k] = float(arr)
            else:
                arrays[k] = arr.ravel()
    return scalars, arrays


def run_trial(point: tuple[str, bool, int, float], p: int, r: int, entropy: int, *,
              observables: tuple[str, ...] = (), diameter: float = 1.0) -> tuple[dict, dict]:
    """One trial of grid point ``p`` (``point`` = (model, periodic, N, eta)), replica ``r``.

    Returns ``(row, arrays)``: the scalar row and a dict of 1-D arrays.
    """
    model, periodic, n, eta = point
    rng = np.random.Generator(np.random.PCG64(seed_sequence(entropy, (p, r))))
    s = sample(model, int(n), float(eta), periodic=bool(periodic), rng=rng, diameter=diameter)
    row = {"point": int(p), "trial": int(r), "model": model, "n": int(n), "eta": float(eta),
           "periodic": bool(periodic)}
    row.update({k: getattr(s.summary, k) for k in SCALARS})
    # wrapping (periodic continuum boxes); NaN elsewhere so every row has the same columns
    wrap = dict.fromkeys(WRAP_COLUMNS, np.nan)
    if periodic and model in shape_names():
        wrap.update({k: float(v) for k, v in wrapping_of(s.positions, s.edges, box=s.box).items()})
    row.update(wrap)
    arrays: dict = {}
    if observables:
        values = compute_observables(int(n), s.edges, observables=list(observables))
        sc, arrays = _split_observables(dict(values))
        for k, v in sc.items():
            if k not in row:
                row[k] = v
    return row, arrays


def _run_batch(points, keys, entropy, observables, diameter):
    """Worker entry point: a list of (p, r) keys; returns [(row, arrays), ...]."""
    return [run_trial(points[p], p, r, entropy, observables=observables, diameter=diameter) for p, r in keys]


def _worker_init():
    numba.set_num_threads(1)


def dask_client(address: str):
    """A ``dask.distributed.Client`` for a scheduler at ``address`` (tcp://host:port); imported lazily."""
    try:
        from dask.distributed import Client
    except ImportError as exc:  # pragma: no cover
        raise ValueError("--dask-scheduler needs the dask extra: pip install 'tanglenet[dask]'") from exc
    if not str(address).startswith(("tcp://", "tls://", "inproc://", "ucx://")):
        raise ValueError(f"a Dask scheduler address looks like tcp://host:port, got {address!r}")
    return Client(address, timeout="10s")


def _as_completed(executor, futures):
    mod = type(executor).__module__
    if mod.startswith("distributed") or mod.startswith("dask"):
        from dask.distributed import as_completed

        return as_completed(futures)
    return cf.as_completed(futures)


def _execute(tasks, fn, *, executor, workers):
    """Yield fn(*task) results in completion order, through one code path for every executor."""
    if executor is None and workers <= 1:
        for t in tasks:
            yield fn(*t)
        return
    own = None
    if executor is None:
        import multiprocessing as mp

        own = cf.ProcessPoolExecutor(max_workers=workers, mp_context=mp.get_context("spawn"),
                                     initializer=_worker_init)
        executor = own
    try:
        futures = [executor.submit(fn, *t) for t in tasks]
        for fut in _as_completed(executor, futures):
            yield fut.result()
    finally:
        if own is not None:
            own.shutdown(wait=True, cancel_futures=True)


# ---------------------------------------------------------------------------------------
# The store
# ---------------------------------------------------------------------------------------

def _signature(kind: str, identity: dict, entropy: int) -> str:
    blob = json.dumps({"kind": kind, "identity": identity, "entropy": int(entropy)}, sort_keys=True)
    return hashlib.sha256(blob.encode()).hexdigest()[:16]


def _open_store(folder: Path, kind: str, identity: dict, seed: int | None, params: dict) -> int:
    """Create the folder's manifest or check it against this sweep; return the root entropy."""
    folder = Path(folder)
    mpath = folder / "manifest.json"
    if mpath.exists():
        man = read_manifest(folder)
        if man.get("kind") != kind:
            raise ValueError(f"{folder} holds a {man.get('kind')!r} result, not a {kind!r} one; use another --out")
        old = man.get("identity", {})
        if old != json.loads(json.dumps(identity)):
            diff = sorted(k for k in set(old) | set(identity) if old.get(k) != json.loads(json.dumps(identity)).get(k))
            raise ValueError(f"{folder} was written by a different sweep (differs in: {', '.join(diff)}); "
                             "use another --out")
        entropy = int(man["entropy"])
        if seed is not None and int(seed) != entropy:
            raise ValueError(f"{folder} was written with seed {entropy}, not {seed}; use another --out")
        runs = man.get("runs", [])
        runs.append({"started": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()), "resumed": True})
        write_manifest(folder, params, entropy, kind=kind, identity=identity,
                       signature=_signature(kind, identity, entropy), runs=runs)
        return entropy
    if folder.exists() and any(p for p in folder.iterdir() if not p.name.startswith(".")):
        raise ValueError(f"{folder} exists, is not empty and has no manifest.json; use another --out")
    entropy = resolve_entropy(seed)
    folder.mkdir(parents=True, exist_ok=True)
    write_manifest(folder, params, entropy, kind=kind, identity=identity,
                   signature=_signature(kind, identity, entropy),
                   runs=[{"started": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()), "resumed": False}])
    return entropy


def _read_chunks(folder: Path) -> pd.DataFrame | None:
    files = sorted(Path(folder).glob("chunk-*.parquet"))
    if not files:
        return None
    return pd.concat([pd.read_parquet(f) for f in files], ignore_index=True)


def load_trials(folder) -> pd.DataFrame:
    """Per-trial table of a sweep folder, sorted by (point, trial); duplicates dropped.

    Columns: point, trial, model, n, eta, periodic, S1, S2, chi, mean_degree, num_links,
    num_clusters, [wrap_any, wrap_x, wrap_y, wrap_z, wrap_all, wrap_one], [extra observables].
    """
    folder = Path(folder)
    man = read_manifest(folder)
    if man.get("kind") != SWEEP_KIND:
        raise ValueError(f"{folder} is not a sweep folder (kind {man.get('kind')!r})")
    df = _read_chunks(folder / "trials")
    if df is None:
        return pd.DataFrame(columns=list(KEY_COLUMNS) + list(SCALARS))
    df = df.drop_duplicates(["point", "trial"]).sort_values(["point", "trial"], kind="stable")
    return df.reset_index(drop=True)


def load_arrays(folder) -> pd.DataFrame:
    """Per-trial arrays: columns point, trial, name, values (1-D float arrays)."""
    df = _read_chunks(Path(folder) / "arrays")
    if df is None:
        return pd.DataFrame(columns=["point", "trial", "name", "values"])
    df = df.drop_duplicates(["point", "trial", "name"]).sort_values(["point", "trial", "name"], kind="stable")
    return df.reset_index(drop=True)


def _flush(folder: Path, rows: list, arrays: list) -> None:
    if not rows:
        return
    tag = f"{rows[0]['point']:06d}-{rows[0]['trial']:07d}-{uuid.uuid4().hex[:8]}"
    if arrays:
        write_table(folder / "arrays" / f"chunk-{tag}.parquet", pd.DataFrame(arrays))
    write_table(folder / "trials" / f"chunk-{tag}.parquet", pd.DataFrame(rows))


def run_sweep(spec: SweepSpec, folder, *, seed: int | None = None, workers: int | None = None, executor=None,
              progress: bool = True, flush_seconds: float = 5.0, max_trials: int | None = None,
              batch: int | None = None) -> pd.DataFrame:
    """Run (or resume) a grid sweep into ``folder`` and return its per-trial table.

    ``seed``: root entropy (None: fresh, or the folder's when resuming).  ``workers``: local
    processes (default: all cores); ``executor``: any object with ``submit`` (a Dask Client).
    ``max_trials`` stops after that many new trials (to split a run; the rest on a rerun).
    Rows are flushed as chunk files at least every ``flush_seconds``.
    """
    folder = Path(folder)
    if seed is None and spec.entropy is not None:
        seed = spec.entropy
    params = asdict(spec)
    params.pop("entropy")
    entropy = _open_store(folder, SWEEP_KIND, spec.identity(), seed, params)
    points = grid_points(spec)
    done = load_trials(folder)
    have = set(zip(done["point"].astype(int), done["trial"].astype(int))) if len(done) else set()
    todo = [(p, r) for p in range(len(points)) for r in range(spec.trials) if (p, r) not in have]
    if max_trials is not None:
        # the first max_trials trials in replica-major order (every point's replica 0, then 1, ...)
        keep = set(sorted(todo, key=lambda k: (k[1], k[0]))[:max(0, int(max_trials))])
        todo = [k for k in todo if k in keep]
    if workers is None:
        workers = os.cpu_count() or 1
    # tasks: runs of replicas of one point, sized to ~2e5 objects of work each, interleaved over
    # the points (first run of every point, then the second, ...) so a stopped sweep is balanced
    per_point = []
    for p, grp in itertools.groupby(todo, key=lambda k: k[0]):
        keys = list(grp)
        n = points[p][2]
        size = batch or int(np.clip(200_000 // max(n, 1), 1, 100))
        per_point.append([(points, keys[i:i + size], entropy, spec.observables, spec.diameter)
                          for i in range(0, len(keys), size)])
    tasks = [t for runs in itertools.zip_longest(*per_point) for t in runs if t is not None]
    total = len(points) * spec.trials
    bar = None
    if progress:
        from tqdm.auto import tqdm

        bar = tqdm(total=total, initial=len(have), unit="trial", desc="sweep", smoothing=0.1, dynamic_ncols=True)
    rows: list = []
    arrays: list = []
    last = time.monotonic()
    try:
        for results in _execute(tasks, _run_batch, executor=executor, workers=workers):
            for row, arr in results:
                rows.append(row)
                for name, values in arr.items():
                    arrays.append({"point": row["point"], "trial": row["trial"], "name": name,
                                   "values": np.asarray(values, dtype=np.float64)})
            if bar is not None:
                bar.update(len(results))
            if time.monotonic() - last >= flush_seconds:
                _flush(folder, rows, arrays)
                rows, arrays = [], []
                last = time.monotonic()
    finally:
        _flush(folder, rows, arrays)
        if bar is not None:
            bar.close()
    return load_trials(folder)


# ---------------------------------------------------------------------------------------
# Aggregation
# ---------------------------------------------------------------------------------------

GROUP = ["model", "periodic", "n", "eta"]


def summarize(trials: pd.DataFrame) -> pd.DataFrame:
    """Mean and standard error of the mean of every scalar column per grid point.

    Returns one row per (model, periodic, n, eta) with ``trials`` (count) and for each scalar
    ``X``: ``X`` (mean) and ``X_sem`` = std(ddof=1)/sqrt(T) (NaN for T = 1).
    """
    if len(trials) == 0:
        raise ValueError("no trials to summarize")
    skip = set(GROUP) | {"point", "trial"}
    cols = [c for c in trials.columns if c not in skip and pd.api.types.is_numeric_dtype(trials[c])
            or (c not in skip and pd.api.types.is_bool_dtype(trials[c]))]
    t = trials.copy()
    for c in cols:
        t[c] = t[c].astype(np.float64)
    g = t.groupby(GROUP, sort=True)
    mean = g[cols].mean()
    sem = g[cols].std(ddof=1) / np.sqrt(g[cols].count())
    out = mean.copy()
    for c in cols:
        out[f"{c}_sem"] = sem[c]
    out.insert(0, "trials", g.size())
    ordered = ["trials"] + [x for c in cols if mean[c].notna().any() for x in (c, f"{c}_sem")]
    return out[ordered].reset_index()


def summarize_arrays(trials: pd.DataFrame, arrays: pd.DataFrame) -> dict:
    """Average the per-trial arrays per grid point (zero-padded to the longest; histograms).

    P(k) is indexed by k, n_s by s - 1; spectra are aligned on their bin centres (key
    ``centre_index``; times the trial table's ``<name>_bin_width`` gives the eigenvalue).
    Returns ``{(model, periodic, n, eta): {name: {"mean": array, "sem": array, "trials": T}}}``.
    """
    out: dict = {}
    if len(arrays) == 0:
        return out
    key = trials.set_index(["point", "trial"])[GROUP]
    suffix = "_centre_index"
    index_of = {(int(p), int(r), str(nm)[:-len(suffix)]): v for p, r, nm, v in
                arrays[["point", "trial", "name", "values"]].itertuples(index=False) if str(nm).endswith(suffix)}
    for (p, name), grp in arrays.groupby(["point", "name"], sort=True):
        if str(name).endswith(suffix):
            continue
        vals = list(grp["values"])
        cidx = [index_of.get((int(p), int(r), str(name)), None) for r in grp["trial"]]
        if all(c is not None for c in cidx) and cidx:
            # spectra: align on the bin-centre index
            lo = int(min(c.min() for c in cidx))
            hi = int(max(c.max() for c in cidx))
            aligned = []
            for v, c in zip(vals, cidx):
                row = np.zeros(hi - lo + 1)
                row[(c - lo).astype(np.int64)] = v
                aligned.append(row)
            vals = aligned
            centres = np.arange(lo, hi + 1, dtype=np.float64)
        else:
            centres = None
        width = max(len(v) for v in vals)
        mat = np.zeros((len(vals), width))
        for i, v in enumerate(vals):
            mat[i, :len(v)] = v
        k = tuple(key.loc[(int(grp["point"].iloc[0]), int(grp["trial"].iloc[0]))])
        sem = mat.std(axis=0, ddof=1) / np.sqrt(len(vals)) if len(vals) > 1 else np.full(width, np.nan)
        entry = {"mean": mat.mean(axis=0), "sem": sem, "trials": len(vals)}
        if centres is not None:
            entry["centre_index"] = centres  # multiply by <name>_bin_width for eigenvalue centres
        out.setdefault(k, {})[name] = entry
    return out


# ---------------------------------------------------------------------------------------
# Single-pass sweeps in the store
# ---------------------------------------------------------------------------------------

@dataclass(frozen=True)
class NZSpec:
    r"""Single-pass sweeps of ``model`` for sizes ``ns`` (objects added per sweep), ``samples`` each.

    ``samples``: one count for all sizes or one per size; it may grow on a rerun (not part of
    the identity), like ``trials`` of a grid sweep.

    Each sweep adds N objects to the box where they reach ``max_density``; curves are stored on
    ``densities`` (fixed-m at m = round(eta V / v_ex), and Poisson-weighted).
    """

    model: str
    ns: tuple[int, ...]
    samples: int
    periodic: bool = False
    max_density: float | None = None
    densities: tuple[float, ...] = ()
    diameter: float = 1.0

    def __post_init__(self):
        if self.model not in shape_names():
            raise ValueError(f"unknown model {self.model!r} for a single-pass sweep; choose one of "
                             f"{', '.join(shape_names())}")
        object.__setattr__(self, "ns", _check_ns(self.ns))
        samples = self.samples
        if isinstance(samples, (int, np.integer)) and not isinstance(samples, bool):
            samples = (int(samples),) * len(self.ns)
        samples = tuple(samples)
        if len(samples) != len(self.ns) or any(isinstance(k, bool) or int(k) != k or int(k) <= 0 for k in samples):
            raise ValueError(f"samples must be a positive integer or one per size, got {self.samples!r}")
        object.__setattr__(self, "samples", tuple(int(k) for k in samples))
        eta_max = get_shape(self.model).max_density if self.max_density is None else float(self.max_density)
        if not (np.isfinite(eta_max) and eta_max > 0):
            raise ValueError(f"the largest density must be > 0, got {eta_max}")
        object.__setattr__(self, "max_density", eta_max)
        dens = self.densities
        if not dens:
            dens = tuple(np.round(np.arange(0.4 * eta_max, eta_max + 1e-9, 0.002), 12))
        dens = tuple(round(float(x), 12) for x in dens)
        if any(x <= 0 or x > eta_max + 1e-12 for x in dens):
            raise ValueError(f"densities must lie in (0, {eta_max}] (the largest density)")
        object.__setattr__(self, "densities", dens)

    def identity(self) -> dict:
        """Parameters that define the sweeps and their seeds (``samples`` may grow)."""
        return {"model": self.model, "ns": list(self.ns), "periodic": bool(self.periodic),
                "max_density": self.max_density, "densities": list(self.densities), "diameter": self.diameter}


def _nz_sample(spec: NZSpec, p: int, r: int, entropy: int) -> tuple[pd.DataFrame, dict]:
    t0 = time.perf_counter()
    n = spec.ns[p]
    rng = np.random.Generator(np.random.PCG64(seed_sequence(entropy, (p, r))))
    span = {}
    if spec.periodic:
        sw = sample_sweep(spec.model, n, max_density=spec.max_density, periodic=True, rng=rng, diameter=spec.diameter)
    else:
        # the configuration of sample_sweep (the same draw), kept so that spanning uses its links too
        box = box_for_sweep(spec.model, n, spec.max_density, periodic=False, diameter=spec.diameter)
        pos, nrm = draw_configuration(spec.model, n, box, rng=rng)
        edges = links_of(spec.model, pos, nrm, box=box, diameter=spec.diameter)
        sw = sweep_configuration(spec.model, pos, nrm, box=box, diameter=spec.diameter, edges=edges)
        bits = face_bits(spec.model, pos, nrm, box=box, diameter=spec.diameter)
        span = {f"first_span_{k}": int(v) for k, v in first_spanning(n, edges, bits).items()}
    eta = np.asarray(spec.densities)
    lam = eta * sw.box.volume / sw.excluded_volume
    m = np.clip(np.rint(lam).astype(np.int64), 1, n)
    fixed = sw.at_numbers(m)
    pois = sw.fixed_density(eta, weights="poisson")
    frames = []
    for ens, data in (("fixed_m", fixed), ("poisson", pois)):
        d = {"size": p, "sample": r, "n": n, "ensemble": ens, "eta": eta,
             "density": data["density"].astype(np.float64)}
        for k, v in data.items():
            if k not in ("density", "m"):
                d[k] = np.asarray(v, dtype=np.float64)
        frames.append(pd.DataFrame(d))
    info = {"size": p, "sample": r, "n": n, "length": sw.box.lengths[0], "volume": sw.box.volume,
            "excluded_volume": sw.excluded_volume, "num_links": int(sw.num_links[-1]),
            **{f"first_wrap_{k}": int(v) for k, v in sw.first_wrap.items()},
            **span,
            "seconds": time.perf_counter() - t0}
    return pd.concat(frames, ignore_index=True), info


def run_nz(spec: NZSpec, folder, *, seed: int | None = None, progress: bool = True) -> dict:
    """Run (or resume) single-pass sweeps into ``folder``; returns :func:`load_nz`.

    Samples run one after another in this process (the link search uses all cores).  Each
    finished sample writes ``curves/chunk-p-r.parquet`` and ``samples/chunk-p-r.parquet``.
    """
    folder = Path(folder)
    params = asdict(spec)
    entropy = _open_store(folder, NZ_KIND, spec.identity(), seed, params)
    # round-robin over sizes (replica r of every size, then r + 1), so a stopped run stays balanced
    todo = [(p, r) for r in range(max(spec.samples)) for p in range(len(spec.ns))
            if r < spec.samples[p] and not (folder / "samples" / f"chunk-{p:04d}-{r:06d}.parquet").exists()]
    bar = None
    if progress:
        from tqdm.auto import tqdm

        bar = tqdm(total=sum(spec.samples), initial=sum(spec.samples) - len(todo),
                   unit="sweep", desc="nz", dynamic_ncols=True)
    try:
        for p, r in todo:
            curves, info = _nz_sample(spec, p, r, entropy)
            write_table(folder / "curves" / f"chunk-{p:04d}-{r:06d}.parquet", curves)
            write_table(folder / "samples" / f"chunk-{p:04d}-{r:06d}.parquet", pd.DataFrame([info]))
            if bar is not None:
                bar.update(1)
    finally:
        if bar is not None:
            bar.close()
    return load_nz(folder)


def load_nz(folder) -> dict:
    """A single-pass folder: ``{"manifest", "curves", "samples"}`` (DataFrames sorted by size, sample).

    ``curves``: size, sample, n, ensemble ('fixed_m' | 'poisson'), eta, density, S1, S2, chi,
    mean_degree, [wrap_any, wrap_x, wrap_y, wrap_z, wrap_all, wrap_one].  ``samples``: one row
    per sweep with n, length, volume, excluded_volume and first_wrap_{any,x,y,z,all} (number of
    objects at the first wrapping event, -1 if none); walled sweeps also first_span_{any,x,y,z,all}
    (objects at which a cluster first touches two opposite walls, 0 if never; see
    :mod:`tanglenet.spanning`).
    """
    folder = Path(folder)
    man = read_manifest(folder)
    if man.get("kind") != NZ_KIND:
        raise ValueError(f"{folder} is not a single-pass (nz) folder (kind {man.get('kind')!r})")
    curves = _read_chunks(folder / "curves")
    samples = _read_chunks(folder / "samples")
    if curves is None or samples is None:
        raise ValueError(f"{folder} has no finished sweeps yet")
    curves = curves.sort_values(["size", "sample", "ensemble", "eta"], kind="stable").reset_index(drop=True)
    samples = samples.sort_values(["size", "sample"], kind="stable").reset_index(drop=True)
    return {"manifest": man, "curves": curves, "samples": samples}


# ---------------------------------------------------------------------------------------
# Thresholds of a result folder
# ---------------------------------------------------------------------------------------

def threshold_report(folder, *, n_boot: int = 400, seed: int = 0, collapse_fit: bool = True, window=None) -> dict:
    """Every threshold estimate of a result folder (the `tanglenet threshold` report; :func:`tanglenet.threshold`).

    ``window`` = (lo, hi) restricts the S2/S1 crossing search (default: all densities; for
    periodic single-pass folders, the extrapolated mean wrapping density +- 0.1).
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
            summ = summarize(t)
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
