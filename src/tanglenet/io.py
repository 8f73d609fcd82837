"""Tables, manifests and atomic writes.

Every output is written to a temporary name in the same folder and renamed into place, so an
interrupted run never leaves a half-written file.  Every output folder carries a
``manifest.json`` with the parameters, the root entropy, the package version and the git
revision.
"""

from __future__ import annotations

import errno
import hashlib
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

__all__ = ["atomic_path", "atomic_write_bytes", "atomic_write_text", "jsonable", "to_json", "strict_json", "write_json",
           "read_json", "loads_json", "canonical_json", "NONFINITE_KEY", "file_sha256", "write_npz", "write_table", "read_table",
           "read_configuration", "read_edges", "git_revision", "write_manifest", "read_manifest", "manifest_kind",
           "OutputRefused", "check_output_folder", "check_output_file", "check_not_input", "FolderBusy", "folder_lock",
           "LOCK_NAME"]

#: The lock file a long-running writer holds in its output folder (:func:`folder_lock`).
LOCK_NAME = ".lock"


class FolderBusy(RuntimeError):
    """Another live process holds the folder's lock (:func:`folder_lock`)."""


@contextmanager
def folder_lock(folder):
    """Hold an exclusive lock on ``folder`` (``fcntl.flock`` of ``folder/.lock``, which records the
    holder's pid) while the block runs, so that two processes never write one result at once (a
    killed parent's orphaned worker and its restart, say).  The operating system drops the lock
    when the holder dies, however it dies, so a stale lock file never blocks a resume.  Raises
    :class:`FolderBusy` naming the holder's pid when another live process holds it.  Where
    ``fcntl`` does not exist (Windows) the block runs unlocked."""
    try:
        import fcntl  # POSIX only: the standard library, not an extra
    except ImportError:  # pragma: no cover
        yield
        return
    path = Path(folder) / LOCK_NAME
    fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError as exc:
            if exc.errno not in (errno.EAGAIN, errno.EACCES, errno.EWOULDBLOCK):
                raise
            holder = os.pread(fd, 32, 0).decode(errors="replace").strip() or "unknown"
            raise FolderBusy(f"{folder} is being written by another process (pid {holder}); "
                             "let it finish or stop it, then run again (a finished or killed run resumes)") from None
        os.ftruncate(fd, 0)
        os.pwrite(fd, str(os.getpid()).encode(), 0)
        yield
    finally:
        os.close(fd)  # closing the descriptor releases the lock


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


def to_json(obj, indent: int | None = 2, *, strict: bool = False) -> str:
    """JSON text of ``obj``; ``strict``: NaN and infinities become ``null`` (RFC 8259 JSON)."""
    if strict:
        return json.dumps(jsonable(obj, finite_only=True), indent=indent, default=_json_default, allow_nan=False)
    return json.dumps(obj, indent=indent, default=_json_default, allow_nan=True)


#: The key under which :func:`write_json` lists where a document had NaN or an infinity.
NONFINITE_KEY = "_nonfinite"


def _pointer_part(key: str) -> str:
    return key.replace("~", "~0").replace("/", "~1")


def _strict_tree(obj, pointer: str, marks: dict):
    """``obj`` (already :func:`jsonable`) with every non-finite float replaced by None; ``marks``
    gets JSON pointer (RFC 6901) -> "nan" / "inf" / "-inf" for each one replaced."""
    if isinstance(obj, dict):
        return {k: _strict_tree(v, f"{pointer}/{_pointer_part(k)}", marks) for k, v in obj.items()}
    if isinstance(obj, list):
        return [_strict_tree(v, f"{pointer}/{i}", marks) for i, v in enumerate(obj)]
    if isinstance(obj, float) and not math.isfinite(obj):
        marks[pointer] = "nan" if math.isnan(obj) else ("inf" if obj > 0 else "-inf")
        return None
    return obj


def strict_json(obj, indent: int | None = 2) -> str:
    """Strict (RFC 8259) JSON text of a document, as :func:`write_json` writes it.

    NaN and infinities become ``null``; where ``obj`` is a dict, their places are listed under
    ``"_nonfinite"`` (JSON pointer -> ``"nan"``, ``"inf"`` or ``"-inf"``; the key only appears
    when there is something to list) so that :func:`read_json` gives the same floats back.  Dict
    keys become strings, tuples and arrays lists, numpy scalars Python numbers, paths strings.

    Parameters
    ----------
    obj : dict, list or scalar
        The document (tables in it are dropped, as by :func:`jsonable`).
    indent : int or None
        Indentation of the text (None: one line).

    Returns
    -------
    str
        The JSON text.

    Raises
    ------
    ValueError
        A dict document that has a ``"_nonfinite"`` key of its own.
    """
    marks: dict = {}
    tree = _strict_tree(jsonable(obj), "", marks)
    if isinstance(tree, dict):
        if NONFINITE_KEY in tree:
            raise ValueError(f"cannot write a document with its own {NONFINITE_KEY!r} key")
        if marks:
            tree[NONFINITE_KEY] = marks
    return json.dumps(tree, indent=indent, default=_json_default, allow_nan=False)


def write_json(path, obj) -> Path:
    """Write ``obj`` to ``path`` as strict JSON (:func:`strict_json`), atomically.

    Every JSON file of the package goes through here (manifests, DEM state, lift state and
    summaries, timing, reproduce stages, shipped-run records, benchmark results); read them with
    :func:`read_json`.

    Parameters
    ----------
    path : str or Path
        The file to write (its folder is created).
    obj : dict, list or scalar
        The document; NaN and infinities become ``null``, recorded for :func:`read_json`.

    Returns
    -------
    Path
        ``path``.
    """
    return atomic_write_text(path, strict_json(obj) + "\n")


def _restore_nonfinite(doc, marks, path) -> None:
    """Put NaN and infinities back where ``marks`` (pointer -> "nan" / "inf" / "-inf") says.  A
    place that is gone or no longer holds null (the file was edited with a plain JSON tool) is
    left as it is."""
    values = {"nan": math.nan, "inf": math.inf, "-inf": -math.inf}
    if not isinstance(marks, dict) or not all(v in values for v in marks.values()):
        raise ValueError(f"{path}: {NONFINITE_KEY} is not an object of JSON pointers to 'nan', 'inf' or '-inf'")
    for pointer, what in marks.items():
        parts = [p.replace("~1", "/").replace("~0", "~") for p in str(pointer).split("/")[1:]]
        if not parts:
            continue
        node = doc
        try:
            for part in parts[:-1]:
                node = node[int(part)] if isinstance(node, list) else node[part]
            last = int(parts[-1]) if isinstance(node, list) else parts[-1]
            if node[last] is None:
                node[last] = values[what]
        except (KeyError, IndexError, ValueError, TypeError):
            continue


def loads_json(text: str, path="JSON text"):
    """Parse a document written by :func:`write_json` (NaN and infinities restored from its
    ``"_nonfinite"`` list) or by older versions (bare ``NaN``/``Infinity`` tokens, which Python's
    parser accepts).

    Parameters
    ----------
    text : str
        The JSON text.
    path : str or Path
        Where the text comes from, for the error messages.

    Returns
    -------
    object
        The document.

    Raises
    ------
    ValueError
        Text that is not JSON, or a ``"_nonfinite"`` list naming places the document lacks.
    """
    try:
        doc = json.loads(text)
    except json.JSONDecodeError as exc:
        raise ValueError(f"{path} is not valid JSON: {exc}") from exc
    if isinstance(doc, dict) and NONFINITE_KEY in doc:
        _restore_nonfinite(doc, doc.pop(NONFINITE_KEY), path)
    return doc


def read_json(path):
    """Read a JSON file of the package (:func:`write_json`, or bare NaN of older versions).

    Parameters
    ----------
    path : str or Path
        The file.

    Returns
    -------
    object
        The document, with NaN and infinities where they were written.

    Raises
    ------
    ValueError
        A missing file, one that is not UTF-8 text or not valid JSON (naming the file).
    """
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"{path} is not a file" if path.exists() else f"file not found: {path}")
    try:
        text = path.read_text(encoding="utf-8")
    except UnicodeDecodeError as exc:
        raise ValueError(f"{path} is not JSON (not UTF-8 text)") from exc
    return loads_json(text, path)


def canonical_json(obj):
    """``obj`` as strict JSON would give it back (NaN and infinities as None, tuples as lists,
    keys as strings): compare parameters in this form (NaN is not equal to itself).

    Parameters
    ----------
    obj : object
        Parameters, a manifest's or a command's.

    Returns
    -------
    object
        Its strict JSON form, parsed.
    """
    return json.loads(to_json(obj, indent=None, strict=True))


def file_sha256(path) -> str:
    """SHA-256 (hex) of a file's bytes: the identity of an input a result records, so that a rerun
    on a changed file is told from one on the same data.

    Parameters
    ----------
    path : str or Path
        The file.

    Returns
    -------
    str
        64 hexadecimal digits.

    Raises
    ------
    ValueError
        A missing path, or one that is not a file.
    """
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"{path} is not a file" if path.exists() else f"file not found: {path}")
    digest = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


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
    """The ``manifest.json`` of a result folder; every failure is a ``ValueError`` naming the file."""
    path = Path(folder) / "manifest.json"
    if not path.exists():
        if Path(folder).exists() and not Path(folder).is_dir():
            raise ValueError(f"{folder} is a file, not a result folder")
        raise ValueError(f"{folder} has no manifest.json")
    if not path.is_file():
        raise ValueError(f"{path} is not a file")
    data = read_json(path)
    if not isinstance(data, dict):
        raise ValueError(f"{path} is not a manifest (a JSON {type(data).__name__}, not an object)")
    return data


# ---------------------------------------------------------------------------------------
# The output policy: an output folder belongs to one kind of result, an output is never an input
# ---------------------------------------------------------------------------------------

class OutputRefused(ValueError):
    """An output path that this command may not write (another result, unrelated files, an input)."""


#: Manifests written before results carried a ``kind``: their command or contents say which they are.
_LEGACY_COMMANDS = {"experiment summarize": "tanglenet.experiment.summarize",
                    "experiment fit-evolution": "tanglenet.experiment.fit-evolution",
                    "experiment volume": "tanglenet.experiment.volume"}


def manifest_kind(manifest: dict) -> str | None:
    """The kind of result a manifest describes (``"tanglenet.sweep"``, ``"tanglenet.dem.run"``, ...).

    Manifests without a ``kind`` (older DEM runs and experiment commands) are recognised by
    their parameters; ``None`` if nothing says."""
    kind = manifest.get("kind")
    if isinstance(kind, str):
        return kind
    params = manifest.get("params")
    if isinstance(params, dict):
        if params.get("command") in _LEGACY_COMMANDS:
            return _LEGACY_COMMANDS[params["command"]]
        if {"theta", "n", "times"} <= set(params) and ("layout" in manifest or "derived" in manifest):
            return "tanglenet.dem.run"
    return None


def _visible(folder: Path) -> list[Path]:
    return sorted(p for p in folder.iterdir() if not p.name.startswith("."))


def _resolved(path) -> Path:
    return Path(path).expanduser().resolve()


def check_not_input(out, inputs, *, what: str = "--out") -> None:
    """Refuse an output path that is an input, or a folder that contains one (it would be written over).

    ``inputs``: the files or folders the command reads."""
    o = _resolved(out)
    for src in inputs:
        if src is None:
            continue
        i = _resolved(src)
        if o == i:
            raise OutputRefused(f"{what} {out} is the input {src}; write the result somewhere else")
        if o in i.parents:
            raise OutputRefused(f"{what} {out} contains the input {src}; write the result somewhere else")


def check_output_file(out, *, inputs=(), what: str = "--out", force: bool = False,
                      force_option: str | None = "--force") -> None:
    """Refuse an output file that is an input, an existing folder, a file inside a result folder,
    or (unless ``force``) any existing file: a command never replaces a file it cannot tell it made.

    Parameters
    ----------
    out : path
        The output file.
    inputs : sequence of paths
        The command's inputs (an output may not be one of them, even with ``force``).
    what : str
        The option's name in messages.
    force : bool
        Replace an existing file (never an input or a folder).
    force_option : str or None
        The option that sets ``force``, named in the message (None: the command has none).

    Raises
    ------
    OutputRefused
        A one-line reason naming ``out``.
    """
    out = Path(out)
    check_not_input(out, inputs, what=what)
    if out.is_dir():
        raise OutputRefused(f"{what} {out} is a folder; give a file name")
    if out.exists() and not force:
        hint = f", or {force_option} to replace it" if force_option else ""
        raise OutputRefused(f"{what} {out} exists; give another file name{hint}")
    if out.parent.is_file():
        raise OutputRefused(f"{what} {out}: {out.parent} is a file, not a folder")
    if out.name == "manifest.json" or (out.parent / "manifest.json").is_file():
        raise OutputRefused(f"{what} {out} lies in the result folder {out.parent} (it has a manifest.json); "
                            "write the file somewhere else")


def check_output_folder(folder, kind: str, *, params: dict | None = None, inputs=(), force: bool = False,
                        what: str = "--out", own=None, force_option: str | None = "--force") -> dict | None:
    """May a command that makes results of ``kind`` write into ``folder``?  Creates nothing.

    Refused (:class:`OutputRefused`, one line naming the folder): a path that is a file; a folder
    whose manifest says it holds another kind of result; a non-empty folder without a manifest
    (hidden files aside), unless every entry passes ``own`` (a predicate on a path: files this
    command itself makes, e.g. the per-run folders of a DEM batch); an output that is or contains
    one of ``inputs``; and, when ``params`` is given, a folder of the same kind made with other
    parameters.  ``force`` lifts the last three refusals (never a file, or an input); the
    messages name ``force_option`` (None: the command has no such option).  Returns the folder's
    manifest (same kind: a resume or a rerun), else ``None``.
    """
    hint = f" (or {force_option} to write into it)" if force_option else ""
    folder = Path(folder)
    check_not_input(folder, inputs, what=what)
    if folder.exists() and not folder.is_dir():
        raise OutputRefused(f"{what} {folder} is a file, not a folder")
    for parent in folder.parents:
        if parent.exists():
            if not parent.is_dir():
                raise OutputRefused(f"{what} {folder}: {parent} is a file, not a folder")
            break
    if not folder.exists():
        return None
    entries = _visible(folder)
    if not (folder / "manifest.json").exists():
        if entries and not force and not (own is not None and all(own(p) for p in entries)):
            names = ", ".join(p.name for p in entries[:3]) + (", ..." if len(entries) > 3 else "")
            raise OutputRefused(f"{what} {folder} is not empty ({names}) and has no manifest.json (no result of this "
                                "command); "
                                f"use another folder{hint}")
        return None
    man = read_manifest(folder)
    have = manifest_kind(man)
    if have != kind and not force:
        raise OutputRefused(f"{what} {folder} holds a {have or 'unknown'!s} result, not a {kind} one; "
                            "use another folder")
    if have != kind:
        return None
    if params is not None and not force:
        old = canonical_json(man.get("params", {}))
        new = canonical_json(params)
        diff = sorted(k for k in set(old) | set(new) if old.get(k) != new.get(k))
        if diff:
            raise OutputRefused(f"{what} {folder} holds a {kind} result made with other parameters "
                                f"({', '.join(diff)}); use another folder"
                                + (f", or {force_option} to replace it" if force_option else ""))
    return man
