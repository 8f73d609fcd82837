"""Tables, manifests and atomic writes.

Every output is written to a temporary name in the same folder and renamed into place, so an
interrupted run never leaves a half-written file.  Every output folder carries a
``manifest.json`` with the parameters, the root entropy, the package version and the git
revision.
"""

from __future__ import annotations

import json
import os
import math
import subprocess
import uuid
from contextlib import contextmanager
from pathlib import Path

import numpy as np
import pandas as pd

from ._version import __version__

__all__ = ["atomic_path", "atomic_write_bytes", "atomic_write_text", "jsonable", "to_json", "write_json", "write_npz", "write_table", "read_table",
           "read_configuration", "read_edges", "git_revision", "write_manifest", "read_manifest"]


@contextmanager
def atomic_path(path):
    """Yield a temporary path beside ``path``; on success it is renamed onto ``path``.

    The temporary file is created with mode 0666 less the process umask (the usual permissions
    of a new file, without reading or changing the umask, a process-wide setting).  On any error
    it is removed and ``path`` is left as it was.  Every writer of the package goes through here
    (tables, JSON, text, figures, ``.npz`` arrays)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.parent / f".{path.name}.{uuid.uuid4().hex[:12]}.tmp"
    os.close(os.open(tmp, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o666))
    try:
        yield str(tmp)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def atomic_write_bytes(path, data: bytes) -> Path:
    with atomic_path(path) as tmp:
        with open(tmp, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
    return Path(path)


def atomic_write_text(path, text: str) -> Path:
    return atomic_write_bytes(path, text.encode("utf-8"))


def write_npz(path, **arrays) -> Path:
    """``np.savez`` of ``arrays`` to ``path``, atomically."""
    with atomic_path(path) as tmp:
        with open(tmp, "wb") as fh:
            np.savez(fh, **arrays)
    return Path(path)


def _json_default(o):
    if isinstance(o, np.integer):
        return int(o)
    if isinstance(o, np.floating):
        return float(o)
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, Path):
        return str(o)
    raise TypeError(f"cannot write {type(o).__name__} as JSON")


def jsonable(obj, *, finite_only: bool = False):
    """A JSON-ready copy of a result: dict keys as strings, tuples and arrays as lists, numpy
    scalars as Python numbers; tables (DataFrame, Series) are dropped from dicts and lists.
    ``finite_only``: NaN and infinities become None (strict JSON); otherwise they are kept."""
    if isinstance(obj, dict):
        return {str(k): jsonable(v, finite_only=finite_only) for k, v in obj.items()
                if not isinstance(v, (pd.DataFrame, pd.Series))}
    if isinstance(obj, (list, tuple)):
        return [jsonable(v, finite_only=finite_only) for v in obj if not isinstance(v, (pd.DataFrame, pd.Series))]
    if isinstance(obj, np.ndarray):
        return jsonable(obj.tolist(), finite_only=finite_only)
    if isinstance(obj, (np.bool_, np.integer, np.floating)):
        obj = obj.item()
    if finite_only and isinstance(obj, float) and not math.isfinite(obj):
        return None
    return obj


def to_json(obj, indent: int | None = 2) -> str:
    return json.dumps(obj, indent=indent, default=_json_default, allow_nan=True)


def write_json(path, obj) -> Path:
    return atomic_write_text(path, to_json(obj) + "\n")


def write_table(path, df: pd.DataFrame) -> Path:
    """Write a table atomically: Parquet for ``.parquet``, CSV otherwise."""
    with atomic_path(path) as tmp:
        if Path(path).suffix == ".parquet":
            df.to_parquet(tmp, index=False)
        else:
            df.to_csv(tmp, index=False)
    return Path(path)


def read_table(path) -> pd.DataFrame:
    """Read a CSV or Parquet table; clear errors for a missing or empty file."""
    path = Path(path)
    if not path.exists():
        raise ValueError(f"file not found: {path}")
    if path.stat().st_size == 0:
        raise ValueError(f"file is empty: {path}")
    try:
        if path.suffix in (".parquet", ".pq"):
            df = pd.read_parquet(path)
        else:
            df = pd.read_csv(path)
    except Exception as exc:  # pandas raises many types
        raise ValueError(f"cannot read table {path}: {exc}") from exc
    if len(df) == 0:
        raise ValueError(f"table {path} has no rows")
    return df


def _require(df: pd.DataFrame, cols, path) -> None:
    missing = [c for c in cols if c not in df.columns]
    if missing:
        raise ValueError(f"{path}: missing column(s) {', '.join(missing)}; found {', '.join(map(str, df.columns))}")


def read_configuration(path):
    """Positions, normals and optional radii from a table with columns x, y, z, nx, ny, nz[, r]."""
    df = read_table(path)
    _require(df, ["x", "y", "z", "nx", "ny", "nz"], path)
    try:
        pos = df[["x", "y", "z"]].to_numpy(dtype=np.float64)
        nrm = df[["nx", "ny", "nz"]].to_numpy(dtype=np.float64)
        rad = df["r"].to_numpy(dtype=np.float64) if "r" in df.columns else None
    except (ValueError, TypeError) as exc:
        raise ValueError(f"{path}: non-numeric values in the configuration ({exc})") from exc
    return pos, nrm, rad


def read_edges(path) -> np.ndarray:
    """An edge table with integer columns i, j (0-based)."""
    path = Path(path)
    if path.exists() and path.stat().st_size > 0 and path.suffix not in (".parquet", ".pq"):
        df = pd.read_csv(path)
        if len(df) == 0 and {"i", "j"} <= set(df.columns):
            return np.zeros((0, 2), dtype=np.int64)
    df = read_table(path)
    _require(df, ["i", "j"], path)
    e = df[["i", "j"]].to_numpy()
    if not np.issubdtype(e.dtype, np.integer):
        raise ValueError(f"{path}: edge columns i, j must be integers")
    return e.astype(np.int64)


def git_revision() -> str | None:
    try:
        here = Path(__file__).resolve().parent
        out = subprocess.run(["git", "rev-parse", "HEAD"], cwd=here, capture_output=True, text=True, timeout=5)
        return out.stdout.strip() or None if out.returncode == 0 else None
    except (OSError, subprocess.SubprocessError):
        return None


def write_manifest(folder, params: dict, entropy: int | None, **extra) -> Path:
    """``manifest.json`` with the parameters, root entropy, version and git revision."""
    data = {"tanglenet_version": __version__, "git_revision": git_revision(), "entropy": entropy,
            "params": params, **extra}
    return write_json(Path(folder) / "manifest.json", data)


def read_manifest(folder) -> dict:
    path = Path(folder) / "manifest.json"
    if not path.exists():
        raise ValueError(f"{folder} has no manifest.json")
    return json.loads(path.read_text())
