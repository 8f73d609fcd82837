"""Loading the LAMMPS library from the ``lammps[mpi]`` wheel (the only module that imports it).

The wheel's shared library links ``libmpi.so.12`` from the ``mpich`` wheel, which sits in the
environment's ``lib/`` folder where the dynamic loader does not look.  ``LD_LIBRARY_PATH`` is
read at process start, so instead the MPI library is loaded with ``ctypes`` and
``RTLD_GLOBAL`` before ``lammps`` is imported; users never set anything.
"""

from __future__ import annotations

import contextlib
import ctypes
import os
import shutil
import subprocess
import sys
from pathlib import Path

__all__ = ["LammpsMissing", "import_lammps", "new_lammps", "lammps_info", "mpiexec_path", "lmp_path",
           "REQUIRED_PACKAGES"]

REQUIRED_PACKAGES = ("GRANULAR", "RIGID")
INSTALL_HINT = "install the DEM extra: pip install 'tanglenet[dem]' (it brings lammps[mpi] and mpich)"
_LAMMPS = None


class LammpsMissing(ImportError):
    """LAMMPS (the ``tanglenet[dem]`` extra) is not installed or cannot be loaded."""


def _libmpi_candidates() -> list[Path]:
    from importlib.metadata import PackageNotFoundError, files

    out = []
    with contextlib.suppress(PackageNotFoundError):   # no mpich wheel: only the prefix's lib/ is searched
        for f in files("mpich") or ():
            if f.name.startswith("libmpi.so"):
                out.append(Path(f.locate()).resolve())
    lib = Path(sys.prefix) / "lib"
    out += sorted(lib.glob("libmpi.so*"))
    return [p for p in out if p.exists()]


def _preload_mpi() -> None:
    for p in _libmpi_candidates():
        if p.name == "libmpi.so.12" or p.name.startswith("libmpi.so.12"):
            try:
                ctypes.CDLL(str(p), mode=ctypes.RTLD_GLOBAL)
                return
            except OSError:
                continue


def import_lammps():
    """The ``lammps`` module, with the wheel's MPI library preloaded; ``LammpsMissing`` otherwise."""
    global _LAMMPS
    if _LAMMPS is not None:
        return _LAMMPS
    if os.environ.get("TANGLENET_NO_LAMMPS"):  # for testing the missing-extra path
        raise LammpsMissing(f"LAMMPS is disabled (TANGLENET_NO_LAMMPS is set); {INSTALL_HINT}")
    _preload_mpi()
    try:
        import lammps  # noqa: PLC0415
    except ImportError as exc:
        raise LammpsMissing(f"LAMMPS cannot be imported ({exc}); {INSTALL_HINT}") from exc
    except OSError as exc:
        raise LammpsMissing(f"the LAMMPS library cannot be loaded ({exc}); {INSTALL_HINT}") from exc
    _LAMMPS = lammps
    return lammps


def new_lammps(*, screen: bool = False, extra_args: list[str] | None = None):
    """A fresh ``lammps.lammps`` instance (exceptions enabled, no log: open one with ``log FILE append``)."""
    lammps = import_lammps()
    args = ["-nocite", "-log", "none"]
    if not screen:
        args += ["-screen", "none"]
    args += list(extra_args or [])
    try:
        lmp = lammps.lammps(cmdargs=args)
    except Exception as exc:  # the library raises plain Exception
        raise LammpsMissing(f"LAMMPS failed to start ({exc}); {INSTALL_HINT}") from exc
    return lmp


def lmp_path() -> str | None:
    """The wheel's ``lmp`` console script (next to this Python), or one on PATH."""
    here = Path(sys.executable).parent / "lmp"
    return str(here) if here.exists() else shutil.which("lmp")


def mpiexec_path() -> str | None:
    here = Path(sys.executable).parent / "mpiexec"
    return str(here) if here.exists() else shutil.which("mpiexec")


def lammps_info(check_mpi: bool = True) -> dict:
    """Version, the packages the DEM needs, and whether ``mpiexec -n 2`` runs LAMMPS."""
    lammps = import_lammps()
    lmp = new_lammps()
    try:
        installed = list(lmp.installed_packages)
        info = {"lammps_version": int(lmp.version()), "lammps_module": getattr(lammps, "__version__", None),
                "packages_required": {p: p in installed for p in REQUIRED_PACKAGES},
                "has_mpi_support": bool(lmp.has_mpi_support), "has_exceptions": bool(lmp.has_exceptions),
                "lmp": lmp_path(), "mpiexec": mpiexec_path()}
    finally:
        lmp.close()
    info["ok"] = all(info["packages_required"].values())
    if check_mpi:
        info["mpi_runs"] = _check_mpi()
    return info


def _check_mpi() -> bool | str:
    mpiexec, lmp = mpiexec_path(), lmp_path()
    if not mpiexec or not lmp:
        return "mpiexec or lmp not found"
    script = "units lj\nregion b block 0 4 0 4 0 4\ncreate_box 1 b\nprint \"ranks $(v_n)\"\n"
    try:
        out = subprocess.run([mpiexec, "-n", "2", lmp, "-nocite", "-log", "none", "-var", "n", "2"],
                             input=script.replace("$(v_n)", "${n}"), capture_output=True, text=True, timeout=60)
    except (OSError, subprocess.SubprocessError) as exc:
        return f"failed: {exc}"
    if out.returncode != 0:
        return f"failed (exit {out.returncode}): {out.stderr.strip()[-300:]}"
    return "2 x 1 x 1 MPI processor grid" in out.stdout or "MPI processor grid" in out.stdout
