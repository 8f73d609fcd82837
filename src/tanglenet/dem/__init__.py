"""DEM of vibrated C-particles on LAMMPS (the optional ``tanglenet[dem]`` extra).

Importing this package does not import LAMMPS: only :mod:`tanglenet.dem.engine` does, when a run
starts, and it raises :class:`~tanglenet.dem.engine.LammpsMissing` with the install command
(``pip install 'tanglenet[dem]'``) if the extra is missing.

Modules: ``particles`` (C-particle templates), ``container`` (the funnel), ``config`` (parameters
and units), ``inputs`` (LAMMPS commands), ``engine`` (loading LAMMPS), ``run`` (pour, settle,
shake, snapshots), ``lift`` (lifting clusters out of the container), ``worker`` (a run in its own
process), ``results`` (a run folder -> tables: lifts, observables, fits), ``portable`` (bodies tables: a
run or lift resumed without its LAMMPS restarts; shipped runs restored), ``shipped`` (the runs
shipped with the package).  The DEM stage of
``tanglenet reproduce`` is :mod:`tanglenet.study.dem`.

``run``, ``lift`` and ``restore`` here are the functions of :mod:`tanglenet.dem.api` (``tn.dem.run``,
``tn.dem.lift``, ``tn.dem.restore``), bound over the modules of the same names: import from those modules by name
(``from tanglenet.dem.run import DemRun``), never ``import tanglenet.dem.run as ...``.
"""

from .config import DemConfig, load_config
from .container import Funnel, build_funnel
from .engine import LammpsMissing, import_lammps, lammps_info
from .particles import PAPER_SPHERE_COUNTS, CParticle, build_c_particle, ring_frames
from .run import DemError, DemResult, in_container_network, run_dem, snapshot_packing

from .api import lift, restore, run  # noqa: E402  (last: the functions replace the module attributes run and lift)

__all__ = ["DemConfig", "load_config", "Funnel", "build_funnel", "LammpsMissing", "import_lammps", "lammps_info",
           "PAPER_SPHERE_COUNTS", "CParticle", "build_c_particle", "ring_frames", "DemError", "DemResult",
           "in_container_network", "run_dem", "snapshot_packing", "run", "lift", "restore"]
