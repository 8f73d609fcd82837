"""``tn.dem.run`` and ``tn.dem.lift``: the notebook form of ``tanglenet dem run`` and ``tanglenet dem lift``.

Both names are bound in :mod:`tanglenet.dem` over the modules of the same name, so
``tanglenet.dem.run`` is this function; the engine modules are imported by name
(``from tanglenet.dem.run import DemRun``, ``from tanglenet.dem.lift import LiftConfig``).
One system per call (several angles or replicas side by side: the command line).
"""

from __future__ import annotations

from pathlib import Path

from ..io import read_manifest
from ..random import resolve_entropy
from .config import DemConfig, load_config
from .engine import import_lammps
from .inputs import build_layout, check_stiffness
from .lift import LiftConfig, LiftResult, lift_clusters
from .portable import restore_shipped
from .run import DemResult, run_dem

__all__ = ["run", "lift", "restore"]


def run(out, *, theta: float = 72.0, n: int = 500, times=(0.0, 1.0, 2.0, 4.0, 8.0), seed: int | None = None,
        config=None, first_wave: bool = False, threads: int = 1, progress: bool = False, **params) -> DemResult:
    """Pour N C-particles into the funnel, let them settle, shake, and write snapshots and networks.

    ``tanglenet dem run`` for one system (:func:`tanglenet.dem.run.run_dem`; docs/dem.md).  A run
    folder that holds the same run is resumed.

    Parameters
    ----------
    out : path
        Output folder of the run.
    theta : float
        Opening angle in degrees, in (0, 180).
    n : int
        Number of C-particles N.
    times : sequence of float
        Snapshot times in seconds of shaking (0 = the settled packing).
    seed : int, optional
        Root ``SeedSequence`` entropy; default: the folder's (resuming), else fresh (recorded).
    config : path or dict, optional
        Any other :class:`tanglenet.dem.config.DemConfig` parameter (a JSON/TOML file or a dict).
    first_wave : bool
        The first wave's input (``pair_style granular``, k_n = 2e5 m g/d, ``create_atoms`` pour).
    threads : int
        OpenMP threads (speed only; another trajectory at round-off level).
    progress : bool
    **params
        DemConfig parameters by name (they win over ``config``), e.g. ``bottom_diameter=20.0``.

    Returns
    -------
    DemResult
        ``out``, ``observables`` (one row per snapshot: t, S1, chi, mean_degree, ...), ``state``, ``timing``.

    Examples
    --------
    Four particles in a narrow funnel, settled, shaken for 0.01 s and lifted (10-40 s; needs LAMMPS):

    >>> import tempfile, tanglenet as tn
    >>> with tempfile.TemporaryDirectory() as d:
    ...     res = tn.dem.run(d, theta=72, n=4, times=[0.0, 0.01], seed=3, bottom_diameter=16.0,
    ...                      pour_diameter_D=3.0, settle_ke=1e-2, observables=None)
    ...     lifted = tn.dem.lift(d)
    >>> res.observables["t"].tolist(), sum(lifted.summary["cluster_sizes"])
    ([0.0, 0.01], 4)
    """
    if isinstance(threads, bool) or int(threads) != threads or threads < 1:
        raise ValueError(f"threads must be an integer >= 1, got {threads!r}")
    if config is None:
        base = {}
    elif isinstance(config, dict):
        base = dict(config)
    else:
        base = load_config(config)
    base.update(params)
    if first_wave:  # the first wave's input; values given explicitly still win
        stiff = DemConfig.first_wave()
        base = {k: getattr(stiff, k) for k in ("contact_style", "stiffness", "timestep", "pour_method")} | base
    if threads > 1:
        base = dict(base, accelerator="omp", threads=int(threads))
    given = seed if seed is not None else base.get("seed")
    if given is None and (Path(out) / "manifest.json").exists():
        given = read_manifest(out).get("entropy")
    cfg = DemConfig.from_dict(dict(base, theta=float(theta), n=int(n), times=tuple(float(t) for t in times),
                                   seed=resolve_entropy(given)))
    check_stiffness(cfg, build_layout(cfg))  # geometry errors (N does not fit, too soft a spring) before LAMMPS
    import_lammps()
    return run_dem(cfg, out, progress=progress)


def lift(out, *, time: float | None = None, speed: float = 0.5, gap: float = 1.1, efficient: bool = False,
         freeze_distance: float = 3.0, freeze_margin: float = 1.5, thaw_force: float = 0.1, wall_shell: float = 2.0,
         max_rise: float | None = None, exclude_frozen_pairs: bool = False, threads: int | None = None,
         progress: bool = False) -> LiftResult:
    """Lift the clusters one by one from the top of a shaken packing: ``tanglenet dem lift``.

    :func:`tanglenet.dem.lift.lift_clusters` does it (restart-safe: it resumes after the last
    completed cluster).  The option names and defaults are the command's (docs/dem.md, Lifting).

    Parameters
    ----------
    out : path
        Folder of a shaken run (:func:`run`).
    time : float, optional
        Lift from the snapshot at this time (s); default the last.
    speed, gap : float
        Hook speed in sqrt(g D) (the paper's 0.5); completion gap in sphere diameters d (1.1).
    efficient : bool
        Freeze the particles far from everything that moves (exact only on small systems).
    freeze_distance, freeze_margin, thaw_force, exclude_frozen_pairs
        The efficient mode's parameters.
    wall_shell : float
        Run the wall fix on spheres within this (d) of the wall only; 0: on every sphere.
    max_rise : float, optional
        Give up a pull after this rise (d) without completing a cluster (default the physical bound).
    threads : int, optional
        OpenMP threads (default: as the run was made).
    progress : bool

    Returns
    -------
    LiftResult
        ``clusters`` (one row per lifted cluster) and ``summary`` (cluster_sizes, S1, chi,
        mean_degree, in_container, ...).

    Examples
    --------
    See :func:`run` (a run, then its lift).
    """
    cfg = LiftConfig(speed=speed, gap=gap, mode="efficient" if efficient else "plain",
                     freeze_distance=freeze_distance, freeze_margin=freeze_margin, thaw_force=thaw_force,
                     exclude_frozen_pairs=exclude_frozen_pairs, wall_shell=wall_shell if wall_shell else None,
                     max_rise=max_rise)
    if threads is not None and (isinstance(threads, bool) or int(threads) != threads or threads < 1):
        raise ValueError(f"threads must be an integer >= 1, got {threads!r}")
    import_lammps()
    return lift_clusters(out, t=time, config=cfg, progress=progress, threads=threads)


def restore(shipped, out, *, upto: float | None = None) -> dict:
    """A run folder made from a shipped run, to shake on or lift: ``tanglenet dem restore``.

    :func:`tanglenet.dem.portable.restore_shipped` does it: each snapshot's particles from the
    shipped tables (ring centre, normal, centre of mass), at rest, without contact histories
    (docs/dem.md, Portable states).  Needs no LAMMPS; :func:`run` (with later times) and
    :func:`lift` then do.

    Parameters
    ----------
    shipped : str or path
        A shipped run's name (a folder of ``tanglenet/data/dem``, e.g. ``"n1400_theta20_r0"``) or folder.
    out : path
        The new (or empty) run folder.
    upto : float, optional
        Only the snapshots at t <= ``upto`` s (to shake on from there).

    Returns
    -------
    dict
        The new folder's state (``snapshots``: t, step, restart for each).

    Examples
    --------
    >>> import tempfile, tanglenet as tn
    >>> with tempfile.TemporaryDirectory() as d:
    ...     state = tn.dem.restore("n4000_theta20_r0", d + "/n4000", upto=1.0)
    >>> [s["t"] for s in state["snapshots"]]
    [0.0, 0.5, 1.0]
    """
    return restore_shipped(shipped, out, upto=upto)
