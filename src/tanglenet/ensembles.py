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
import threading
import time
import uuid
from dataclasses import asdict, dataclass
from pathlib import Path

import numba
import numpy as np
import pandas as pd

from .io import canonical_json, check_output_folder, read_manifest, write_manifest, write_table
from .models import MODELS, box_for, configuration_memory, draw_configuration, links_of, model_names, sample
from .observables import _parse_names, compute_observables
from .progress import progress_bar
from .resources import require_memory
from .random import resolve_entropy, seed_sequence
from .spanning import face_bits, first_spanning
from .stats import mean_sem
from .shapes import get_shape, shape_names
from .sweep import box_for_sweep, sample_sweep, sweep_configuration, wrapping_of

__all__ = ["SweepSpec", "NZSpec", "check_sweep", "check_nz", "parse_range", "grid_points", "run_trial", "run_sweep", "load_trials",
           "load_arrays", "summarize", "summarize_arrays", "run_nz", "load_nz", "summarize_nz", "dask_client",
           "SCALARS"]

SWEEP_KIND = "tanglenet.sweep"
NZ_KIND = "tanglenet.nz"
#: The model names (:mod:`tanglenet.shapes` and ``er``), as of import; checks use :func:`model_names`.
MODELS = MODELS

#: Scalar columns every trial row has (plus wrap_* in periodic continuum boxes).
SCALARS = ("S1", "S2", "chi", "mean_degree", "num_links", "num_clusters")
WRAP_COLUMNS = ("wrap_any", "wrap_x", "wrap_y", "wrap_z", "wrap_all", "wrap_one")
KEY_COLUMNS = ("point", "trial", "model", "n", "eta", "periodic")
#: The most densities a grid may have (a finer one is a typo, or a single-pass sweep's job).
MAX_DENSITIES = 100_000
#: Bytes of one stored row (a trial of a grid sweep; one density of a single-pass curve), in memory.
ROW_BYTES = 256


def parse_range(text: str, what: str = "--eta") -> list[float]:
    r"""'1.5:3.0:0.05' -> [1.5, 1.55, ..., 3.0] (stop included); or a comma list '2.0,2.1'.

    Range values are ``start + i*step`` rounded to 12 decimals, i = 0..floor((stop-start)/step + 1e-9).

    Parameters
    ----------
    text : str
        ``start:stop:step`` (step > 0, stop >= start) or comma-separated numbers.
    what : str, optional
        The option's name, used in error messages (default ``"--eta"``).

    Returns
    -------
    list of float
        All finite and > 0.

    Raises
    ------
    ValueError
        For a range that is not three numbers, a non-finite number, a step <= 0, stop < start, a
        comma list that is empty or not numbers, or any value that is not finite and > 0.

    References
    ----------
    Kim, Wu & Han, Nat. Commun. (2025), doi:10.1038/s41467-025-66228-3, Methods ("Monte Carlo (MC) simulation": ensemble averages over trials at each eta).

    Examples
    --------
    >>> parse_range("1.5:1.7:0.1"), parse_range("2.0,2.1")
    ([1.5, 1.6, 1.7], [2.0, 2.1])
    >>> parse_range("2:1:0.1")
    Traceback (most recent call last):
        ...
    ValueError: --eta: stop 1.0 is smaller than start 2.0
    """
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
        if k + 1 > MAX_DENSITIES:
            raise ValueError(f"{what}: {text!r} gives {k + 1:.3g} densities, more than {MAX_DENSITIES}; "
                             "use a larger step")
        values = [round(start + i * step, 12) for i in range(k + 1)]
    else:
        try:
            values = [float(x) for x in text.split(",") if x.strip()]
        except ValueError:
            raise ValueError(f"{what}: {text!r} is not a comma list of numbers") from None
        if not values:
            raise ValueError(f"{what}: empty list")
        if len(values) > MAX_DENSITIES:
            raise ValueError(f"{what}: {len(values)} densities, more than {MAX_DENSITIES}")
    for v in values:
        if not np.isfinite(v) or v <= 0:
            raise ValueError(f"{what}: densities must be finite and > 0, got {v}")
    _check_unique(values, what)
    return values


def _check_unique(values, what: str) -> None:
    rounded = [round(float(v), 12) for v in values]
    if len(set(rounded)) != len(rounded):
        dup = sorted({v for v in rounded if rounded.count(v) > 1})
        raise ValueError(f"{what}: duplicate densities {dup}")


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
        if len(dens) > MAX_DENSITIES:
            raise ValueError(f"{len(dens)} densities, more than {MAX_DENSITIES}")
        _check_unique(dens, "densities")
        object.__setattr__(self, "densities", dens)
        if isinstance(self.trials, bool) or int(self.trials) != self.trials or int(self.trials) <= 0:
            raise ValueError(f"trials must be a positive integer, got {self.trials!r}")
        object.__setattr__(self, "trials", int(self.trials))
        object.__setattr__(self, "boundaries", tuple(bool(b) for b in self.boundaries))
        object.__setattr__(self, "observables", tuple(self.observables))
        if self.observables:
            _parse_names(list(self.observables))  # an unknown name is refused before the folder is made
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
    r"""(model, periodic, N, eta) of every grid point, in point-index order.

    The order is ``for model, for periodic, for N, for eta``; ``er`` has no geometry and takes
    the walled entry only (its periodic points are skipped, which shifts the later indices).

    Parameters
    ----------
    spec : SweepSpec

    Returns
    -------
    list of (str, bool, int, float)
        Point p is the p-th entry; its replicas draw from ``SeedSequence(entropy, spawn_key=(p, r))``.

    Raises
    ------
    None

    References
    ----------
    Kim, Wu & Han, Nat. Commun. (2025), doi:10.1038/s41467-025-66228-3, Methods ("Monte Carlo (MC) simulation": ensemble averages over trials at each eta).

    Examples
    --------
    >>> grid_points(SweepSpec(models=("er",), ns=(20,), densities=(1.0, 2.0), trials=1))
    [('er', False, 20, 1.0), ('er', False, 20, 2.0)]
    """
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
    r"""One trial of grid point ``p`` (``point`` = (model, periodic, N, eta)), replica ``r``.

    Draws everything from ``SeedSequence(entropy, spawn_key=(p, r))`` with
    :func:`tanglenet.models.sample`; wrapping columns are NaN except in periodic continuum boxes.

    Parameters
    ----------
    point : (str, bool, int, float)
        Model, periodic, N and density eta (the mean degree for ``er``).
    p, r : int
        Grid-point index and replica (the spawn key).
    entropy : int
        Root entropy (>= 0).
    observables : tuple of str, optional
        Keyword-only.  Extra names for :func:`tanglenet.observables.compute_observables`.
    diameter : float, optional
        Keyword-only.  Object diameter D (default 1).

    Returns
    -------
    row : dict
        point, trial, model, n, eta, periodic, :data:`SCALARS`, wrap_* and scalar extras.
    arrays : dict
        Name -> 1-D array (P(k), dense n_s indexed by s - 1, spectra with ``<name>_centre_index``).

    Raises
    ------
    ValueError
        For an unknown model or density out of range (from :func:`tanglenet.models.sample`) and
        for an unknown observable name.

    References
    ----------
    Kim, Wu & Han, Nat. Commun. (2025), doi:10.1038/s41467-025-66228-3, Methods ("Monte Carlo (MC) simulation": ensemble averages over trials at each eta).

    Examples
    --------
    >>> row, arrays = run_trial(("er", False, 10, 2.0), 0, 0, 7)
    >>> row["S1"], row["mean_degree"], row["num_links"], arrays
    (1.0, 2.0, 10, {})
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


def _watch_parent(ppid: int, every_s: float = 0.5) -> None:
    """Exit this worker as soon as the process that started it is gone (killed, even by SIGKILL):
    a pool worker must not outlive the sweep it works for."""
    while True:
        time.sleep(every_s)
        if os.getppid() != ppid:
            os._exit(1)


def _worker_init(ppid: int | None = None):
    numba.set_num_threads(1)
    if ppid is not None:
        threading.Thread(target=_watch_parent, args=(ppid,), daemon=True, name="tanglenet-parent-watch").start()


def dask_client(address: str):
    r"""A ``dask.distributed.Client`` for a scheduler at ``address`` (tcp://host:port); imported lazily.

    Connects with a 10 s timeout.  Without a Dask scheduler, pass ``executor=None`` to
    :func:`run_sweep` (local processes) instead.

    Parameters
    ----------
    address : str
        ``tcp://``, ``tls://``, ``inproc://`` or ``ucx://`` address of a running scheduler.

    Returns
    -------
    dask.distributed.Client

    Raises
    ------
    ValueError
        Without the ``dask`` extra installed, or for an address without one of those schemes.
        Also when no scheduler answers at the address within the 10 s timeout (the message names
        the address).

    References
    ----------
    Dask Development Team, Dask: library for dynamic task scheduling (2016), https://dask.org.

    Examples
    --------
    >>> dask_client("localhost:8786")  # no scheme: refused before any connection
    Traceback (most recent call last):
        ...
    ValueError: ...
    """
    try:
        from dask.distributed import Client
    except ImportError as exc:  # pragma: no cover
        raise ValueError("--dask-scheduler needs the dask extra: pip install 'tanglenet[dask]'") from exc
    if not str(address).startswith(("tcp://", "tls://", "inproc://", "ucx://")):
        raise ValueError(f"a Dask scheduler address looks like tcp://host:port, got {address!r}")
    try:
        return Client(address, timeout="10s")
    except (OSError, TimeoutError) as exc:
        raise ValueError(f"cannot reach the Dask scheduler at {address} ({exc})") from exc


def _is_dask(executor) -> bool:
    mod = type(executor).__module__
    return mod.startswith("distributed") or mod.startswith("dask")


def _execute(tasks, fn, *, executor, workers, window: int | None = None):
    """Yield fn(*task) results in completion order, through one code path for every executor.

    ``tasks`` may be a generator: at most ``window`` (default 2 per worker, 64 for Dask) are
    submitted at a time, so a long task list is never held in memory.  Local pool workers exit
    when this process dies (:func:`_watch_parent`)."""
    tasks = iter(tasks)
    if executor is None and workers <= 1:
        for t in tasks:
            yield fn(*t)
        return
    own = None
    if executor is None:
        import multiprocessing as mp

        own = cf.ProcessPoolExecutor(max_workers=workers, mp_context=mp.get_context("spawn"),
                                     initializer=_worker_init, initargs=(os.getpid(),))
        executor = own
    window = int(window or (64 if _is_dask(executor) else 2 * max(1, int(workers))))
    try:
        first = [executor.submit(fn, *t) for t in itertools.islice(tasks, window)]
        if _is_dask(executor):
            from dask.distributed import as_completed

            queue = as_completed(first)
            for fut in queue:
                nxt = next(tasks, None)
                if nxt is not None:
                    queue.add(executor.submit(fn, *nxt))
                yield fut.result()
            return
        pending = set(first)
        while pending:
            done, pending = cf.wait(pending, return_when=cf.FIRST_COMPLETED)
            for fut in done:
                nxt = next(tasks, None)
                if nxt is not None:
                    pending.add(executor.submit(fn, *nxt))
                yield fut.result()
    finally:
        if own is not None:
            own.shutdown(wait=True, cancel_futures=True)


# ---------------------------------------------------------------------------------------
# The store
# ---------------------------------------------------------------------------------------

def _signature(kind: str, identity: dict, entropy: int) -> str:
    blob = json.dumps({"kind": kind, "identity": canonical_json(identity), "entropy": int(entropy)}, sort_keys=True)
    return hashlib.sha256(blob.encode()).hexdigest()[:16]


def _open_store(folder: Path, kind: str, identity: dict, seed: int | None, params: dict) -> int:
    """Create the folder's manifest or check it against this sweep; return the root entropy."""
    folder = Path(folder)
    man = check_output_folder(folder, kind, force_option=None)
    if man is not None:
        old, new = canonical_json(man.get("identity", {})), canonical_json(identity)
        if old != new:
            diff = sorted(k for k in set(old) | set(new) if old.get(k) != new.get(k))
            raise ValueError(f"{folder} was written by a different sweep (differs in: {', '.join(diff)}); "
                             "use another --out")
        entropy = int(man["entropy"])
        if seed is not None and int(seed) != entropy:
            raise ValueError(f"{folder} was written with seed {entropy}, not {seed}; use another --out")
        runs = man.get("runs", [])
        runs.append({"started": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()), "resumed": True})
        # the parameters a rerun may change (trials, samples) only grow: fewer than stored keeps the stored
        kept = dict(params)
        for key in ("trials", "samples"):
            if key in kept and key in man.get("params", {}):
                kept[key] = _larger(man["params"][key], kept[key])
        write_manifest(folder, kept, entropy, kind=kind, identity=identity,
                       signature=_signature(kind, identity, entropy), runs=runs)
        return entropy
    entropy = resolve_entropy(seed)
    folder.mkdir(parents=True, exist_ok=True)
    write_manifest(folder, params, entropy, kind=kind, identity=identity,
                   signature=_signature(kind, identity, entropy),
                   runs=[{"started": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()), "resumed": False}])
    return entropy


def _larger(old, new):
    """The element-wise larger of two counts (ints, or lists of ints per size)."""
    if isinstance(old, list) and isinstance(new, (list, tuple)) and len(old) == len(new):
        return [max(int(a), int(b)) for a, b in zip(old, new)]
    if isinstance(old, (int, float)) and isinstance(new, (int, float)):
        return max(int(old), int(new))
    return new


def _read_chunks(folder: Path) -> pd.DataFrame | None:
    files = sorted(Path(folder).glob("chunk-*.parquet"))
    if not files:
        return None
    return pd.concat([pd.read_parquet(f) for f in files], ignore_index=True)


def _sweep_folder(folder) -> Path:
    """``folder`` as a Path, if its manifest says it holds a sweep (:func:`run_sweep`); else ``ValueError``."""
    folder = Path(folder)
    man = read_manifest(folder)
    if man.get("kind") != SWEEP_KIND:
        raise ValueError(f"{folder} is not a sweep folder (kind {man.get('kind')!r})")
    return folder


def load_trials(folder) -> pd.DataFrame:
    r"""Per-trial table of a sweep folder, sorted by (point, trial); duplicates dropped.

    Columns: point, trial, model, n, eta, periodic, S1, S2, chi, mean_degree, num_links,
    num_clusters, [wrap_any, wrap_x, wrap_y, wrap_z, wrap_all, wrap_one], [extra observables].
    A folder without finished trials gives an empty table with the key and scalar columns.

    Parameters
    ----------
    folder : str or path
        A folder written by :func:`run_sweep`.

    Returns
    -------
    pandas.DataFrame

    Raises
    ------
    ValueError
        For a folder without ``manifest.json`` or whose manifest is not a sweep's.

    References
    ----------
    Kim, Wu & Han, Nat. Commun. (2025), doi:10.1038/s41467-025-66228-3, Methods ("Monte Carlo (MC) simulation": ensemble averages over trials at each eta).

    Examples
    --------
    >>> import tempfile
    >>> spec = SweepSpec(models=("er",), ns=(20,), densities=(1.0, 2.0), trials=2)
    >>> with tempfile.TemporaryDirectory() as d:
    ...     trials = run_sweep(spec, d, seed=7, workers=1, progress=False)
    ...     again = load_trials(d)
    ...     arrays = load_arrays(d)
    >>> list(again.columns[:6]), len(again)
    (['point', 'trial', 'model', 'n', 'eta', 'periodic'], 4)
    """
    folder = _sweep_folder(folder)
    df = _read_chunks(folder / "trials")
    if df is None:
        return pd.DataFrame(columns=list(KEY_COLUMNS) + list(SCALARS))
    df = df.drop_duplicates(["point", "trial"]).sort_values(["point", "trial"], kind="stable")
    return df.reset_index(drop=True)


def load_arrays(folder) -> pd.DataFrame:
    r"""Per-trial arrays: columns point, trial, name, values (1-D float arrays).

    Sorted by (point, trial, name), duplicates dropped.  As :func:`load_trials`, only a sweep
    folder is read (its manifest says so); one without array observables gives an empty table.

    Parameters
    ----------
    folder : str or path
        A folder written by :func:`run_sweep` with array observables.

    Returns
    -------
    pandas.DataFrame

    Raises
    ------
    ValueError
        For a folder without ``manifest.json`` or whose manifest is not a sweep's (e.g. a
        single-pass ``nz`` folder).

    References
    ----------
    Kim, Wu & Han, Nat. Commun. (2025), doi:10.1038/s41467-025-66228-3, Fig. 2b, c, Fig. 3g and Extended Data Fig. 9 (P(k), n_s and spectra averaged over trials).

    Examples
    --------
    >>> import tempfile
    >>> spec = SweepSpec(models=("er",), ns=(20,), densities=(1.0, 2.0), trials=2)
    >>> with tempfile.TemporaryDirectory() as d:
    ...     trials = run_sweep(spec, d, seed=7, workers=1, progress=False)
    ...     again = load_trials(d)
    ...     arrays = load_arrays(d)
    >>> list(arrays.columns)
    ['point', 'trial', 'name', 'values']
    """
    df = _read_chunks(_sweep_folder(folder) / "arrays")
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
    r"""Run (or resume) a grid sweep into ``folder`` and return its per-trial table.

    ``seed``: root entropy (None: the spec's ``entropy``, fresh, or the folder's when resuming).
    ``workers``: local processes (default: all cores); ``executor``: any object with ``submit``
    (a Dask Client).  ``max_trials`` stops after that many new trials (to split a run; the rest
    on a rerun).  Rows are flushed as chunk files at least every ``flush_seconds``.

    Parameters
    ----------
    spec : SweepSpec
    folder : str or path
        The result folder (created; an existing one must hold this sweep or be empty).
    seed : int or None, optional
        Keyword-only.  Root entropy (>= 0).
    workers : int or None, optional
        Keyword-only.  Local processes; 1 runs in this process.
    executor : object with ``submit``, optional
        Keyword-only.  Used as given (then ``workers`` is not used).
    progress : bool, optional
        Keyword-only.  A progress bar (default True): tqdm on a terminal, plain lines otherwise
        (:func:`tanglenet.progress.progress_bar`).
    flush_seconds : float, optional
        Keyword-only.  Least time between chunk writes (default 5).
    max_trials : int or None, optional
        Keyword-only.  New trials to run at most (replica-major order).
    batch : int or None, optional
        Keyword-only.  Replicas per task (default about 2e5 objects of work).

    Returns
    -------
    pandas.DataFrame
        :func:`load_trials` of the folder.

    Raises
    ------
    ValueError
        For a folder that holds another kind of result, a different sweep or seed, or is not
        empty without a manifest; and the errors of :func:`run_trial`.

    References
    ----------
    Kim, Wu & Han, Nat. Commun. (2025), doi:10.1038/s41467-025-66228-3, Methods ("Monte Carlo (MC) simulation": ensemble averages over trials at each eta); numpy ``SeedSequence`` spawn keys for every draw.

    Examples
    --------
    >>> import tempfile
    >>> spec = SweepSpec(models=("er",), ns=(20,), densities=(1.0, 2.0), trials=2)
    >>> with tempfile.TemporaryDirectory() as d:
    ...     trials = run_sweep(spec, d, seed=7, workers=1, progress=False)
    ...     again = load_trials(d)
    ...     arrays = load_arrays(d)
    >>> trials["point"].tolist(), trials["trial"].tolist(), again.equals(trials), len(arrays)
    ([0, 0, 1, 1], [0, 1, 0, 1], True, 0)
    """
    folder = Path(folder)
    if seed is None and spec.entropy is not None:
        seed = spec.entropy
    if workers is None:
        workers = os.cpu_count() or 1
    check_sweep(spec, workers=1 if executor is not None else workers)  # before the folder is made
    params = asdict(spec)
    params.pop("entropy")
    entropy = _open_store(folder, SWEEP_KIND, spec.identity(), seed, params)
    points = grid_points(spec)
    done = load_trials(folder)
    have = set(zip(done["point"].astype(int), done["trial"].astype(int))) if len(done) else set()
    del done
    # tasks: runs of replicas of one point, sized to ~2e5 objects of work each, interleaved over
    # the points (first run of every point, then the second, ...) so a stopped sweep is balanced;
    # made as they are submitted, never as one list
    sizes = [batch or int(np.clip(200_000 // max(pt[2], 1), 1, 100)) for pt in points]
    if max_trials is not None:
        # the first max_trials trials in replica-major order (every point's replica 0, then 1, ...)
        todo = list(itertools.islice(((p, r) for r in range(spec.trials) for p in range(len(points))
                                      if (p, r) not in have), max(0, int(max_trials))))
        by_point: dict = {}
        for p, r in sorted(todo):
            by_point.setdefault(p, []).append((p, r))
        per_point = [[(points, keys[i:i + sizes[p]], entropy, spec.observables, spec.diameter)
                      for i in range(0, len(keys), sizes[p])] for p, keys in sorted(by_point.items())]
        tasks = (t for runs in itertools.zip_longest(*per_point) for t in runs if t is not None)
    else:
        tasks = _sweep_tasks(points, sizes, spec, have, entropy)
    total = len(points) * spec.trials
    bar = None
    if progress:
        bar = progress_bar(total=total, initial=len(have), unit="trial", desc="sweep", smoothing=0.1)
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


def _sweep_tasks(points, sizes, spec: SweepSpec, have: set, entropy: int):
    """The batches of unfinished trials, round by round: batch k of every point, then k + 1."""
    for k in itertools.count():
        left = False
        for p, size in enumerate(sizes):
            lo = k * size
            if lo >= spec.trials:
                continue
            left = True
            keys = [(p, r) for r in range(lo, min(lo + size, spec.trials)) if (p, r) not in have]
            if keys:
                yield (points, keys, entropy, spec.observables, spec.diameter)
        if not left:
            return


def check_sweep(spec: SweepSpec, *, workers: int = 1) -> None:
    """Refuse, before anything is made, a sweep that cannot run: a periodic box smaller than twice
    the link range, a trial that needs more memory than there is (``workers`` trials at once), or
    a result table that would not fit in memory.

    Parameters
    ----------
    spec : SweepSpec
        The sweep to check.
    workers : int
        Trials that run at once (each needs its own configuration in memory).

    Raises
    ------
    ValueError
        A periodic box smaller than twice the link range, naming N and eta; not enough memory
        (:func:`tanglenet.resources.require_memory`, with the estimate and the option to lower).
    """
    worst = 0.0
    for model, periodic, n, eta in grid_points(spec):
        if model != "er":
            box = box_for(model, n, eta, periodic=periodic, diameter=spec.diameter)
            reach = get_shape(model).cutoff(spec.diameter)
            if periodic and min(box.lengths) < 2 * reach:
                raise ValueError(f"periodic box of N = {n} at eta = {eta:g} has edge {min(box.lengths):.3g}, less "
                                 f"than twice the link range {reach:g}: use more objects or a lower density")
        worst = max(worst, configuration_memory(n, eta))
    require_memory(worst * max(1, int(workers)), f"{max(1, int(workers))} trial(s) at once of the largest "
                   f"grid point", "lower --n (or --workers)")
    rows = float(len(grid_points(spec))) * spec.trials
    require_memory(rows * ROW_BYTES, f"the table of {rows:.3g} trials", "lower --trials or the grid")


# ---------------------------------------------------------------------------------------
# Aggregation
# ---------------------------------------------------------------------------------------

GROUP = ["model", "periodic", "n", "eta"]


def summarize(trials: pd.DataFrame) -> pd.DataFrame:
    r"""Mean and standard error of the mean of every scalar column per grid point.

    Returns one row per (model, periodic, n, eta) with ``trials`` (count) and for each scalar
    ``X``: ``X`` (mean) and ``X_sem`` = std(ddof=1)/sqrt(T) (NaN for T = 1).  Boolean columns are
    averaged as 0/1; columns that are NaN at every point (e.g. wrap_* in walled boxes) are left out.

    Parameters
    ----------
    trials : pandas.DataFrame
        A per-trial table (:func:`load_trials`).

    Returns
    -------
    pandas.DataFrame

    Raises
    ------
    ValueError
        For an empty table.

    References
    ----------
    Kim, Wu & Han, Nat. Commun. (2025), doi:10.1038/s41467-025-66228-3, Methods ("Monte Carlo (MC) simulation": ensemble averages over trials at each eta).

    Examples
    --------
    >>> import pandas as pd
    >>> t = pd.DataFrame({"point": [0, 0], "trial": [0, 1], "model": "er", "periodic": False, "n": 10,
    ...                   "eta": 1.0, "S1": [0.5, 0.7]})
    >>> s = summarize(t)
    >>> s["trials"].tolist(), s["S1"].round(6).tolist(), s["S1_sem"].round(6).tolist()
    ([2], [0.6], [0.1])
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
    r"""Average the per-trial arrays per grid point (zero-padded to the longest; histograms).

    P(k) is indexed by k, n_s by s - 1; spectra are aligned on their bin centres (key
    ``centre_index``; times the trial table's ``<name>_bin_width`` gives the eigenvalue).
    Returns ``{(model, periodic, n, eta): {name: {"mean": array, "sem": array, "trials": T}}}``
    (``sem`` NaN for T = 1).  The key's entries are Python values (str, bool, int, float), whatever
    the table's dtypes (NumPy scalars when read from Parquet).

    Parameters
    ----------
    trials : pandas.DataFrame
        The per-trial table (:func:`load_trials`), for the grid-point keys.
    arrays : pandas.DataFrame
        The per-trial arrays (:func:`load_arrays`).

    Returns
    -------
    dict
        Empty when there are no arrays.

    Raises
    ------
    KeyError
        For an array whose (point, trial) is not in ``trials``.

    References
    ----------
    Kim, Wu & Han, Nat. Commun. (2025), doi:10.1038/s41467-025-66228-3, Fig. 2b, c, Fig. 3g and Extended Data Fig. 9.

    Examples
    --------
    >>> import numpy as np, pandas as pd
    >>> t = pd.DataFrame({"point": [0, 0], "trial": [0, 1], "model": "er", "periodic": False, "n": 4, "eta": 1.0})
    >>> a = pd.DataFrame({"point": [0, 0], "trial": [0, 1], "name": "P_k",
    ...                   "values": [np.array([0.5, 0.5]), np.array([0.0, 0.5, 0.5])]})
    >>> out = summarize_arrays(t, a)[("er", False, 4, 1.0)]["P_k"]
    >>> out["mean"].tolist(), out["trials"]
    ([0.25, 0.5, 0.25], 2)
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
        model, periodic, n, eta = key.loc[(int(grp["point"].iloc[0]), int(grp["trial"].iloc[0]))]
        k = (str(model), bool(periodic), int(n), float(eta))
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
            try:
                get_shape(self.model)  # a parametrised shape (carc-a-72) is built on first use by name
            except ValueError:
                raise ValueError(f"unknown model {self.model!r} for a single-pass sweep; choose one of "
                                 f"{', '.join(shape_names())}") from None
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
            count = (0.6 * eta_max) / 0.002 + 1
            if count > MAX_DENSITIES:
                raise ValueError(f"the default density grid up to {eta_max:g} in steps of 0.002 has {count:.3g} "
                                 f"points, more than {MAX_DENSITIES}; give --eta start:stop:step")
            dens = tuple(np.round(np.arange(0.4 * eta_max, eta_max + 1e-9, 0.002), 12))
        if len(dens) > MAX_DENSITIES:
            raise ValueError(f"{len(dens)} densities, more than {MAX_DENSITIES}")
        dens = tuple(round(float(x), 12) for x in dens)
        if any(x <= 0 or x > eta_max + 1e-12 for x in dens):
            raise ValueError(f"densities must lie in (0, {eta_max}] (the largest density)")
        _check_unique(dens, "densities")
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
    r"""Run (or resume) single-pass sweeps into ``folder``; returns :func:`load_nz`.

    Samples run one after another in this process (the link search uses all cores).  Each
    finished sample writes ``curves/chunk-p-r.parquet`` and ``samples/chunk-p-r.parquet``;
    sample r of size index p draws from ``SeedSequence(entropy, spawn_key=(p, r))``.  Curves are
    stored at fixed m = round(eta V / v_ex) (clipped to 1..N) and Poisson-weighted.

    Parameters
    ----------
    spec : NZSpec
    folder : str or path
        The result folder (created; an existing one must hold this spec or be empty).
    seed : int or None, optional
        Keyword-only.  Root entropy (None: fresh, or the folder's when resuming).
    progress : bool, optional
        Keyword-only.  A progress bar (default True): tqdm on a terminal, plain lines otherwise
        (:func:`tanglenet.progress.progress_bar`).

    Returns
    -------
    dict
        ``{"manifest", "curves", "samples"}`` (see :func:`load_nz`).

    Raises
    ------
    ValueError
        For a folder that holds another kind of result, a different spec or seed, or is not
        empty without a manifest.

    References
    ----------
    M. E. J. Newman & R. M. Ziff, Phys. Rev. E 64, 016706 (2001), doi:10.1103/PhysRevE.64.016706; S. Mertens & C. Moore, Phys. Rev. E 86, 061109 (2012), doi:10.1103/PhysRevE.86.061109, Eq. 3.

    Examples
    --------
    >>> import tempfile
    >>> spec = NZSpec("sphere", ns=(50,), samples=1, densities=(1.0, 2.0))
    >>> with tempfile.TemporaryDirectory() as d:
    ...     res = run_nz(spec, d, seed=2, progress=False)
    >>> sorted(res), res["curves"][["ensemble", "eta"]].values.tolist(), res["samples"]["n"].tolist()
    (['curves', 'manifest', 'samples'], [['fixed_m', 1.0], ['fixed_m', 2.0], ['poisson', 1.0], ['poisson', 2.0]], [50])
    """
    folder = Path(folder)
    check_nz(spec)  # before the folder is made
    params = asdict(spec)
    entropy = _open_store(folder, NZ_KIND, spec.identity(), seed, params)

    def finished(p, r):
        return (folder / "samples" / f"chunk-{p:04d}-{r:06d}.parquet").exists()

    # round-robin over sizes (replica r of every size, then r + 1), so a stopped run stays balanced;
    # the list is walked, never built
    todo = ((p, r) for r in range(max(spec.samples)) for p in range(len(spec.ns))
            if r < spec.samples[p] and not finished(p, r))
    bar = None
    if progress:
        done = sum(1 for f in (folder / "samples").glob("chunk-*.parquet")) if (folder / "samples").exists() else 0
        bar = progress_bar(total=sum(spec.samples), initial=min(done, sum(spec.samples)), unit="sweep", desc="nz")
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


def check_nz(spec: NZSpec) -> None:
    """Refuse, before anything is made, single-pass sweeps that cannot run: a periodic box smaller
    than twice the link range, a sweep whose links do not fit in memory, or stored curves that
    would not.

    Parameters
    ----------
    spec : NZSpec
        The single-pass sweeps to check.

    Raises
    ------
    ValueError
        A periodic box smaller than twice the link range at the largest density; not enough
        memory for one sweep's links or for the stored curves (with the estimate).
    """
    reach = get_shape(spec.model).cutoff(spec.diameter)
    for n in spec.ns:
        box = box_for_sweep(spec.model, n, spec.max_density, periodic=spec.periodic, diameter=spec.diameter)
        if spec.periodic and min(box.lengths) < 2 * reach:
            raise ValueError(f"periodic box of N = {n} at the largest density {spec.max_density:g} has edge "
                             f"{min(box.lengths):.3g}, less than twice the link range {reach:g}: use a larger N")
        require_memory(2 * configuration_memory(n, spec.max_density), f"a single-pass sweep of N = {n} up to "
                       f"eta = {spec.max_density:g}", "lower --n or --max-eta")
    rows = 2.0 * len(spec.densities) * sum(spec.samples)
    require_memory(rows * ROW_BYTES, f"the curves of {sum(spec.samples)} sweeps on {len(spec.densities)} densities",
                   "lower --samples or use a coarser --eta")


def load_nz(folder) -> dict:
    r"""A single-pass folder: ``{"manifest", "curves", "samples"}`` (DataFrames sorted by size, sample).

    ``curves``: size, sample, n, ensemble ('fixed_m' | 'poisson'), eta, density, S1, S2, chi,
    mean_degree, [wrap_any, wrap_x, wrap_y, wrap_z, wrap_all, wrap_one].  ``samples``: one row
    per sweep with n, length, volume, excluded_volume and first_wrap_{any,x,y,z,all} (number of
    objects at the first wrapping event, -1 if none); walled sweeps also first_span_{any,x,y,z,all}
    (objects at which a cluster first touches two opposite walls, 0 if never; see
    :mod:`tanglenet.spanning`).

    Parameters
    ----------
    folder : str or path
        A folder written by :func:`run_nz`.

    Returns
    -------
    dict
        ``manifest`` (dict), ``curves`` and ``samples`` (DataFrames).

    Raises
    ------
    ValueError
        For a folder without ``manifest.json``, one that is not a single-pass folder, or one
        without a finished sweep.

    References
    ----------
    M. E. J. Newman & R. M. Ziff, Phys. Rev. E 64, 016706 (2001), doi:10.1103/PhysRevE.64.016706.

    Examples
    --------
    >>> import tempfile
    >>> with tempfile.TemporaryDirectory() as d:
    ...     run_nz(NZSpec("sphere", ns=(50,), samples=1, densities=(1.0,)), d, seed=2, progress=False)["samples"]["size"].tolist()
    ...     load_nz(d)["manifest"]["kind"]
    [0]
    'tanglenet.nz'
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


def summarize_nz(data: dict) -> pd.DataFrame:
    r"""Mean and standard error over the sweeps of a single-pass folder, per (n, ensemble, eta).

    The table ``tanglenet summarize`` writes for a ``tanglenet nz`` folder: columns n, ensemble,
    eta, ``samples`` (sweeps), every curve column ``X`` (mean) and then every ``X_sem``
    (std(ddof=1)/sqrt(samples), NaN for one sweep).

    Parameters
    ----------
    data : dict
        :func:`load_nz` output (its ``curves``).

    Returns
    -------
    pandas.DataFrame

    References
    ----------
    M. E. J. Newman & R. M. Ziff, Phys. Rev. E 64, 016706 (2001), doi:10.1103/PhysRevE.64.016706.

    Examples
    --------
    >>> import pandas as pd
    >>> c = pd.DataFrame({"size": 100, "sample": [0, 1], "n": 100, "ensemble": "poisson", "eta": 2.0,
    ...                   "S1": [0.2, 0.4]})
    >>> t = summarize_nz({"curves": c})
    >>> t.columns.tolist(), t["S1"].round(6).tolist(), t["S1_sem"].round(6).tolist()
    (['n', 'ensemble', 'eta', 'samples', 'S1', 'S1_sem'], [0.3], [0.1])
    """
    c = data["curves"].drop(columns=["sample", "size"])
    keys = ["n", "ensemble", "eta"]
    cols = [k for k in c.columns if k not in keys]
    table = mean_sem(c, keys, cols, count="samples")
    return table[keys + ["samples"] + cols + [f"{k}_sem" for k in cols]]
