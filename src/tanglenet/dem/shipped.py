"""DEM results shipped with the package: the compact tables of a run folder, nothing to rerun.

A run folder (``tanglenet dem run``) holds restarts and dumps of hundreds of MB; what the
figures and the report need is small: per snapshot the ring centres and normals and the Hopf
network, the observables, and per lift the clusters, their members and their lifted networks.
:func:`ship_run` copies exactly those (plus the run's manifest: parameters, root entropy, git
revision, LAMMPS version; and its timing) into ``dest`` and writes ``shipped.json`` (the command
that made the run, where it came from, the snapshot times and lifts it holds).  The package's own
copies live under ``tanglenet/data/dem/`` (:func:`shipped_root`); :func:`shipped_runs` lists them.
"""

from __future__ import annotations

import shutil
from importlib.resources import files
from pathlib import Path

from ..io import canonical_json, read_json, write_json

__all__ = ["ship_run", "shipped_runs", "shipped_root", "check_shipped", "SHIPPED_FILES", "LIFT_FILES", "SHIPPED_FORMAT"]

#: layout version of a shipped run folder (``shipped.json`` ``format``; folders without it are 1)
SHIPPED_FORMAT = 1

#: files of a run folder that are shipped (snapshots/ and networks/ whole)
SHIPPED_FILES = ("manifest.json", "observables.csv", "timing.json", "state.json")
#: files of each lift_<t>/ folder that are shipped
LIFT_FILES = ("clusters.csv", "members.parquet", "edges.parquet", "summary.json", "lift_config.json")


def shipped_root() -> Path:
    """The package's folder of shipped DEM runs (``tanglenet/data/dem``)."""
    return Path(str(files("tanglenet") / "data" / "dem"))


def _copy(src: Path, dst: Path) -> None:
    """Copy one file; a JSON file is rewritten as strict JSON (a run of an older version may hold
    bare NaN), with the same values."""
    if src.suffix == ".json":
        write_json(dst, read_json(src))
    else:
        shutil.copy2(src, dst)


def ship_run(run, dest, *, command: str | None = None) -> dict:
    """Copy the compact tables of the run folder ``run`` into ``dest`` (replacing an earlier copy
    of the same run only: ``dest`` must be empty, missing, or hold a shipped copy of this run).
    Returns the contents of ``shipped.json``."""
    run, dest = Path(run), Path(dest)
    manifest = read_json(run / "manifest.json")
    if dest.exists() and any(dest.iterdir()):
        old = dest / "shipped.json"
        if not old.exists() or read_json(old).get("entropy") != manifest["entropy"] \
                or canonical_json(read_json(dest / "manifest.json")["params"]) != canonical_json(manifest["params"]):
            raise ValueError(f"{dest} holds something other than a shipped copy of {run}; choose another folder")
    tmp = dest.with_name(dest.name + ".tmp")
    shutil.rmtree(tmp, ignore_errors=True)
    tmp.mkdir(parents=True)
    for name in SHIPPED_FILES:
        if (run / name).exists():
            _copy(run / name, tmp / name)
    for sub in ("snapshots", "networks"):
        if (run / sub).exists():
            shutil.copytree(run / sub, tmp / sub, ignore=shutil.ignore_patterns("*.tmp"))
    lifts = []
    for lift in sorted(run.glob("lift_t*")):
        if not (lift / "summary.json").exists():
            continue  # a lift still going: ship it when it is done
        (tmp / lift.name).mkdir()
        for name in LIFT_FILES:
            if (lift / name).exists():
                _copy(lift / name, tmp / lift.name / name)
        lifts.append(lift.name)
    state = read_json(run / "state.json")
    info = {"format": SHIPPED_FORMAT, "source": str(run), "command": command, "entropy": manifest["entropy"],
            "n": manifest["params"]["n"], "theta": manifest["params"]["theta"],
            "times": [s["t"] for s in state.get("snapshots", [])], "lifts": lifts,
            "git_revision": manifest.get("git_revision"), "lammps_version": manifest.get("lammps_version")}
    write_json(tmp / "shipped.json", info)
    if dest.exists():
        shutil.rmtree(dest)
    tmp.rename(dest)
    return info


def check_shipped(folder) -> tuple[dict | None, str | None]:
    """``(shipped.json contents, None)`` for a complete shipped run folder of this format, else
    ``(contents or None, reason)``: unreadable ``shipped.json``, another format (written by another
    version), or a file the figures read missing (manifest, observables with a row per snapshot,
    each snapshot's particle table and network, each listed lift's tables)."""
    folder = Path(folder)
    try:
        info = read_json(folder / "shipped.json")
    except (OSError, ValueError) as exc:
        return None, f"shipped.json unreadable ({exc})"
    fmt = info.get("format", 1)
    if fmt != SHIPPED_FORMAT:
        return info, f"written by another version of tanglenet (format {fmt!r}; this one reads format {SHIPPED_FORMAT})"
    need = ["manifest.json", "observables.csv"]
    for t in info.get("times", []):
        need += [f"snapshots/t{t:.6f}.parquet", f"networks/t{t:.6f}.parquet"]
    for lift in info.get("lifts", []):
        need += [f"{lift}/{name}" for name in LIFT_FILES if name != "lift_config.json"]
    missing = [n for n in need if not (folder / n).is_file()]
    if missing:
        return info, f"missing {', '.join(missing[:4])}" + (f" and {len(missing) - 4} more" if len(missing) > 4 else "")
    try:
        with open(folder / "observables.csv", encoding="utf-8") as fh:
            rows = max(sum(1 for _ in fh) - 1, 0)
    except (OSError, UnicodeDecodeError) as exc:
        return info, f"observables.csv unreadable ({exc})"
    if rows != len(info.get("times", [])):
        return info, f"observables.csv has {rows} rows for {len(info.get('times', []))} snapshot times"
    return info, None


def shipped_runs(root=None, *, problems: list | None = None) -> list[dict]:
    """``shipped.json`` of every usable shipped run under ``root`` (default the package's), with its
    folder (:func:`check_shipped`).  A run that is not usable is left out; with ``problems`` (a
    list) it is appended there as ``{"folder": ..., "reason": ...}``."""
    root = Path(root) if root is not None else shipped_root()
    out = []
    for p in sorted(root.glob("*/shipped.json")):
        info, why = check_shipped(p.parent)
        if why is None:
            out.append(dict(info, folder=str(p.parent)))
        elif problems is not None:
            problems.append({"folder": p.parent.name, "reason": why})
    return out
