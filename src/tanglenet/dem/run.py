"""The DEM run driver: pour, settle, shake, and snapshots of the in-container network.

One run lives in one output folder::

    manifest.json          parameters, root entropy, derived numbers (stiffness, restitution, time
                           step, peak acceleration), LAMMPS seeds and version
    state.json             the commit point: stage, shaking start step, completed snapshots
    cpart.mol              the molecule template
    log.lammps             the LAMMPS log (appended on resume)
    restart/               settled.restart, t<seconds>.restart (one per snapshot)
    snapshots/t<s>.parquet particle, mol, x, y, z (ring centre), nx, ny, nz (ring normal), com_x..z,
                           ux, uy, uz (opening direction, dem.particles.opening_directions)
    networks/t<s>.parquet  in-container Hopf links: i, j (rows of the snapshot table)
    spheres/t<s>.parquet   sphere positions (if ``sphere_positions``)
    dump/dump.<step>.lammpstrj  LAMMPS dump (id mol type x y z radius) that OVITO opens
    observables.csv        one row per snapshot: t, step, S1, S2, chi, mean_degree, heights, KE, alpha-shape
                           volume, number density, eta and packing fraction, ...
    timing.json            wall time, steps and atom-steps per second per stage

Every file is written to a temporary name and renamed; ``state.json`` is written last, so a
killed run resumes from the last restart it names (``run_dem`` again with the same folder).
"""

from __future__ import annotations

import ctypes
import math
import os
import re
import time
from contextlib import ExitStack
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from ..io import (LOCK_NAME, FolderBusy, OutputRefused, atomic_write_text, canonical_json, check_output_folder,
                  folder_lock, read_json, write_json,
                  write_manifest, write_table)
from ..progress import progress_bar
from ..resources import format_bytes, require_memory
from ..random import make_rng, resolve_entropy, seed_sequence
from .config import (LEGACY_PARAMS, SPEED_ONLY, TIME_UNIT_S, DemConfig, checkpoint_due, checkpoint_interval,
                     stored_config)
from .inputs import (NEVER, Layout, build_layout, contact_commands, interaction_commands, molecule_file_text,
                     near_wall_commands, placement_commands, pour_commands, resume_commands, sequential_pour,
                     setup_commands, shake_start_commands, wall_fix_args, check_stiffness, lammps_path)
from .particles import opening_directions, ring_frames
from .portable import bodies_path, bodies_sidecar, body_states, read_bodies, sphere_positions, sphere_velocities, write_bodies

__all__ = ["DemError", "DemResult", "DemRun", "run_dem", "lammps_seeds", "snapshot_name", "read_state",
           "in_container_network", "snapshot_packing", "particle_volume", "DEM_KIND", "check_run_folder",
           "check_batch_folder", "run_estimate", "format_estimate", "check_estimate", "ATOM_STEPS_PER_CORE_S",
           "BYTES_PER_ATOM"]

STATE_VERSION = 1
MAX_LAMMPS_SEED = 900_000_000
#: The kind of result a run folder holds (its manifest says so; older ones are recognised by their contents).
DEM_KIND = "tanglenet.dem.run"
#: Files a run folder may hold before its manifest: the log of the worker process that runs it.
_PRE_MANIFEST = ("worker.log", LOCK_NAME)
#: Folder names of the runs of a batch (`tanglenet dem run` with several theta or replicas).
_BATCH_RUN = re.compile(r"theta[0-9.e+-]+_r[0-9]+")
#: Throughput assumed by :func:`run_estimate`: atom-steps per second on one core (docs/dem.md measured
#: 1.2e6 to 6.7e6 for N = 500 on this package's inputs), and LAMMPS's memory per atom (sphere atoms with
#: rigid bodies, granular contact history and neighbour lists; a generous figure).
ATOM_STEPS_PER_CORE_S = 3.0e6
BYTES_PER_ATOM = 4096
#: Settling steps assumed by the estimate (a settled N = 500 packing took ~50 000; the bound is settle_max).
SETTLE_STEPS_TYPICAL = 50_000


def check_run_folder(out) -> dict | None:
    """May a run be written into (or resumed from) ``out``?  Refused: a file, a folder holding another
    kind of result, a non-empty folder without a manifest (:func:`tanglenet.io.check_output_folder`), and
    a path LAMMPS could not read literally (:func:`tanglenet.dem.inputs.lammps_path`).  Creates nothing."""
    lammps_path(Path(out) / "log.lammps")
    return check_output_folder(out, DEM_KIND, own=lambda p: p.name in _PRE_MANIFEST, force_option=None)


def check_batch_folder(out) -> None:
    """May the runs of a batch (``theta<th>_r<r>`` folders) go into ``out``?  It must be new, empty or hold
    only such folders (each then checked by :func:`check_run_folder`)."""
    out = Path(out)
    lammps_path(out / "log.lammps")
    if (out / "manifest.json").exists():
        raise OutputRefused(f"--out {out} holds a single result (it has a manifest.json); a batch of runs "
                            "(several --theta or --replicas) needs a folder of its own")
    check_output_folder(out, "tanglenet.dem.batch", own=lambda p: p.is_dir() and bool(_BATCH_RUN.fullmatch(p.name)),
                        force_option=None)


def run_estimate(cfg: DemConfig, layout: Layout, *, cores: int = 1) -> dict:
    """What a run will cost, before LAMMPS starts: atoms, steps (settling assumed typical, bounded by
    ``settle_max``), wall time at :data:`ATOM_STEPS_PER_CORE_S` per core, and memory at
    :data:`BYTES_PER_ATOM`.  Rough (a factor of 2 either way), for refusing absurd requests."""
    atoms = int(cfg.n) * int(layout.template.num_spheres)
    settle = min(SETTLE_STEPS_TYPICAL, int(cfg.settle_max / cfg.timestep))
    shake = cfg.steps_for(max(cfg.times))
    seconds = atoms * (settle + shake) / (ATOM_STEPS_PER_CORE_S * max(1, int(cores)))
    return {"atoms": atoms, "settle_steps": settle, "shake_steps": shake, "wall_s": seconds,
            "memory_bytes": atoms * BYTES_PER_ATOM, "cores": int(cores)}


def format_estimate(est: dict) -> str:
    """One line: 'N atoms, S steps, about H h on C core(s), M of memory'."""
    hours = est["wall_s"] / 3600
    wall = f"{est['wall_s'] / 60:.1f} min" if hours < 1 else (f"{hours:.1f} h" if hours < 48 else f"{hours / 24:.0f} days")
    return (f"{est['atoms']} atoms, about {est['settle_steps']} settling + {est['shake_steps']} shaking steps: "
            f"about {wall} on {est['cores']} core(s) and {format_bytes(est['memory_bytes'])} of memory")


def check_estimate(est: dict, *, max_wall_s: float, confirmed: bool) -> None:
    """Refuse a run that cannot fit in memory, or (unless ``confirmed``) would take longer than ``max_wall_s``."""
    require_memory(est["memory_bytes"], f"a DEM run of {est['atoms']} atoms", "lower --n")
    if est["wall_s"] > max_wall_s and not confirmed:
        raise ValueError(f"this run would take {format_estimate(est)}, more than {max_wall_s / 86400:g} days; "
                         "lower --n or the last of --times, or pass --yes to run it anyway")



def _launch_rank() -> int:
    """This process's MPI rank as its launcher tells it (MPICH/Hydra, Open MPI, Slurm), before LAMMPS
    starts; 0 when not launched by one."""
    for var in ("PMI_RANK", "OMPI_COMM_WORLD_RANK", "PMIX_RANK", "SLURM_PROCID"):
        if os.environ.get(var, "").isdigit():
            return int(os.environ[var])
    return 0


class DemError(RuntimeError):
    """A LAMMPS error or a failed stage, with the run's state kept in its folder."""


class Interrupted(RuntimeError):
    """Raised by the ``stop_after`` test hook to simulate a killed run."""


@dataclass(frozen=True)
class DemResult:
    out: Path
    observables: pd.DataFrame
    state: dict
    timing: dict


def snapshot_name(t: float) -> str:
    return f"t{t:.6f}"


def lammps_seeds(entropy: int, spawn_key: tuple[int, ...] = ()) -> tuple[int, int]:
    """Two LAMMPS seeds (positions, orientations of the poured particles) from the root entropy:
    ``SeedSequence(entropy, spawn_key + (0,))`` -> two integers in [1, 900000000] (the range of
    LAMMPS's Marsaglia generator)."""
    state = seed_sequence(entropy, tuple(spawn_key) + (0,)).generate_state(2, dtype=np.uint32)
    return tuple(int(s % MAX_LAMMPS_SEED) + 1 for s in state)


def read_state(out) -> dict | None:
    p = Path(out) / "state.json"
    if not p.exists():
        return None
    try:
        return read_json(p)
    except ValueError as exc:
        raise DemError(f"{p} is corrupted ({exc}); remove the folder or restore the file") from exc


def validate_placements(placements, n: int) -> list[tuple[tuple, tuple, float]]:
    """Hand-placed particles: ``(com (3,), rotation axis (3,), angle in degrees)`` per particle; the
    template (body frame, see :mod:`tanglenet.dem.particles`) is rotated about its centre of mass."""
    out = []
    for k, item in enumerate(placements):
        try:
            com, axis, angle = item
            com = tuple(float(x) for x in com)
            axis = tuple(float(x) for x in axis)
            angle = float(angle)
        except (TypeError, ValueError) as exc:
            raise ValueError(f"placement {k}: expected (com, axis, angle), got {item!r}") from exc
        if len(com) != 3 or len(axis) != 3 or not np.all(np.isfinite(com + axis + (angle,))):
            raise ValueError(f"placement {k}: com and axis need 3 finite numbers each")
        if np.linalg.norm(axis) == 0:
            raise ValueError(f"placement {k}: the rotation axis must not be zero")
        out.append((com, axis, angle))
    if len(out) != n:
        raise ValueError(f"{len(out)} placements for n = {n} particles")
    return out


def in_container_network(centres, normals, *, ring_radius: float) -> np.ndarray:
    """Hopf links (the engine's Eq. 5 kernel) among rings of radius ``ring_radius`` = D/2."""
    from ..geometry import Box
    from ..neighbors import find_links, sort_edges

    c = np.asarray(centres, dtype=np.float64)
    if len(c) == 0:
        return np.zeros((0, 2), dtype=np.int64)
    lo = c.min(axis=0) - 1.0
    hi = c.max(axis=0) + 1.0
    box = Box(tuple(hi - lo), periodic=False, origin=tuple(lo))
    return sort_edges(find_links(c, normals, box=box, kind="ring", radius=ring_radius)).astype(np.int64)


def snapshot_packing(centres, *, ring_diameter: float, particle_volume: float) -> dict:
    r"""Alpha-shape volume and densities of one snapshot's ring centres (Extended Data Fig. 8).

    :math:`V` is the volume of the alpha shape of the N ring centres with alpha radius D (the
    paper's choice; :func:`tanglenet.experiment.volume.packing`), :math:`n = N/V`,
    :math:`\eta = n\pi D^3/3` and :math:`\phi = n v_p` with :math:`v_p` the union volume of one
    particle's spheres.  Lengths in d.  The shape is built on centres, so it leaves out the outer
    half-particle layer: for the small packings of the tests and the quick runs V is well below
    the filled container volume and n, eta, phi lie above the bulk values.  NaN (with the reason in
    ``packing_error``) when the alpha shape does not exist (fewer than 4 particles, coplanar
    centres, or no tetrahedron with circumradius below D).
    """
    from ..experiment.volume import packing

    keys = ("volume", "number_density", "eta_alpha", "packing_fraction")
    try:
        p = packing(np.asarray(centres, dtype=np.float64), diameter=ring_diameter, particle_volume=particle_volume)
    except ValueError as exc:
        return {**{k: float("nan") for k in keys}, "packing_error": str(exc)[:200]}
    return {"volume": p.volume, "number_density": p.number_density, "eta_alpha": p.density,
            "packing_fraction": p.packing_fraction}


def particle_volume(template) -> float:
    """Union volume v_p of one C-particle's spheres (d^3; exact: only neighbours overlap, if at all)."""
    from ..experiment.volume import sphere_union_volume

    return sphere_union_volume(template.positions, template.sphere_diameter)[0]


def contact_overlaps(spheres, *, sphere_diameter: float = 1.0) -> dict:
    """Overlaps of touching spheres of different C-particles in one snapshot (lengths in d).

    ``spheres`` (n, m, 3): sphere centres per particle.  Returns ``num_contacts``,
    ``overlap_mean`` and ``overlap_max`` (d - distance over the pairs closer than d, 0 if none):
    the check that a contact stiffness is stiff enough (docs/dem.md).
    """
    from scipy.spatial import cKDTree

    sph = np.asarray(spheres, dtype=np.float64)
    n, m = sph.shape[:2]
    if n < 2:
        return {"num_contacts": 0, "overlap_mean": 0.0, "overlap_max": 0.0}
    x = sph.reshape(-1, 3)
    owner = np.repeat(np.arange(n), m)
    pairs = cKDTree(x).query_pairs(sphere_diameter, output_type="ndarray")
    pairs = pairs[owner[pairs[:, 0]] != owner[pairs[:, 1]]]
    if len(pairs) == 0:
        return {"num_contacts": 0, "overlap_mean": 0.0, "overlap_max": 0.0}
    ov = sphere_diameter - np.linalg.norm(x[pairs[:, 0]] - x[pairs[:, 1]], axis=1)
    return {"num_contacts": int(len(ov)), "overlap_mean": float(ov.mean()), "overlap_max": float(ov.max())}


def _extra_observables(n: int, edges: np.ndarray, which: str | None) -> dict:
    if not which:
        return {}
    try:
        from ..observables import compute_observables
    except ImportError:
        return {}
    try:
        res = compute_observables(n, edges, observables=which)
    except Exception as exc:  # another module's optional extras must not kill a DEM run
        return {"observables_error": str(exc)[:200]}
    items = res.items() if isinstance(res, dict) else getattr(res, "as_dict", lambda: {})().items()
    return {k: (float(v) if isinstance(v, (float, np.floating)) else int(v)) for k, v in items
            if isinstance(v, (int, float, np.integer, np.floating)) and not isinstance(v, bool)}


class DemRun:
    """A running DEM (the one stateful object): owns the LAMMPS instance and the output folder."""

    def __init__(self, cfg: DemConfig, out, *, progress: bool = True, ranks: int = 1, resume: bool = True,
                 stop_after: int | None = None, placements=None):
        self.cfg = cfg
        self.out = Path(out)
        self.progress = progress
        self.ranks = int(ranks)
        self.resume = resume
        self.stop_after = stop_after
        self.placements = None if placements is None else validate_placements(placements, cfg.n)
        lammps_path(self.out / "log.lammps")  # a folder name LAMMPS cannot read is refused before anything
        self.layout: Layout = build_layout(self._stored_geometry(cfg))
        check_stiffness(cfg, self.layout)
        self.entropy = resolve_entropy(cfg.seed if cfg.seed is not None else self._stored_entropy())
        self.lmp = None
        self.rank = 0
        self.timing = {"settle_wall_s": 0.0, "settle_steps": 0, "shake_wall_s": 0.0, "shake_steps": 0,
                       "snapshot_wall_s": 0.0, "pour_wall_s": 0.0}
        self._snapshots_this_call = 0
        self._pre = True

    def checkpoint_every(self, seconds: float | None = None) -> int:
        """Steps between checkpoints of this run (``seconds`` of one core, default ``checkpoint_s``;
        :func:`~tanglenet.dem.config.checkpoint_interval`: a grid of steps set by the run's size, so where a
        run checkpoints never depends on the wall clock)."""
        seconds = self.cfg.checkpoint_s if seconds is None else seconds
        return checkpoint_interval(seconds, self.cfg.n * self.layout.template.num_spheres)

    def _stored_entropy(self) -> int | None:
        """The root entropy of a run already in ``out`` (so a resume needs no --seed), else None."""
        if not self.resume or read_state(self.out) is None:
            return None
        try:
            return int(read_json(self.out / "manifest.json")["entropy"])
        except (OSError, KeyError, ValueError, TypeError):
            return None

    def _stored_geometry(self, cfg: DemConfig) -> DemConfig:
        """``cfg`` with the container height a run in ``out`` was made with (so that a later change of
        the automatic sizing never moves the walls of a stored run)."""
        if cfg.container_height is not None or not self.resume:
            return cfg
        try:
            manifest = read_json(self.out / "manifest.json")
            height = manifest["layout"]["container"]["height"]
        except (OSError, KeyError, ValueError, TypeError):
            return cfg
        return cfg.replace(container_height=float(height))

    # ------------------------------------------------------------------ LAMMPS plumbing
    def cmd(self, text: str) -> None:
        try:
            self.lmp.command(text)
        except Exception as exc:  # the lammps module raises plain Exception with LAMMPS's message
            raise DemError(f"LAMMPS error in {text!r}: {exc}. The run's state is kept in {self.out} "
                           "(last completed stage in state.json); fix the cause and run again to resume") from exc

    def cmds(self, texts) -> None:
        for t in texts:
            self.cmd(t)

    @property
    def step(self) -> int:
        return int(self.lmp.get_thermo("step"))

    def run_steps(self, nsteps: int) -> None:
        if nsteps <= 0:
            return
        self.cmd(f"run {int(nsteps)} pre {'yes' if self._pre else 'no'} post no")
        self._pre = False

    def kinetic_energy(self) -> float:
        return float(self.lmp.extract_compute("ke", 0, 0))

    def gather(self, *names) -> tuple[np.ndarray, ...]:
        """ids, mol, type, x[, v, f ... for each of ``names``] of all atoms (every rank gets them),
        sorted by id."""
        lmp = self.lmp
        natoms = int(lmp.get_natoms())

        def get(name, kind, width):
            a = np.ctypeslib.as_array(lmp.gather_atoms_concat(name, kind, width), shape=(natoms * width,))
            return a.reshape(natoms, width).copy() if width > 1 else a.astype(np.int64)

        ids, mol, typ = get("id", 0, 1), get("molecule", 0, 1), get("type", 0, 1)
        o = np.argsort(ids)
        return (ids[o], mol[o], typ[o]) + tuple(get(n, 1, 3)[o] for n in ("x",) + names)

    def sphere_array(self, *names) -> tuple[np.ndarray, ...]:
        """(mol ids (n,), sphere positions (n, m, 3)[, per-sphere ``names`` (n, m, 3), e.g. "v", "f"])
        in template order."""
        _, mol, typ, *arrays = self.gather(*names)
        m = self.layout.template.num_spheres
        mols, inv = np.unique(mol, return_inverse=True)
        counts = np.bincount(inv, minlength=len(mols))
        if np.any(counts != m) or typ.min() < 1 or typ.max() > m:
            raise DemError(f"atoms do not form complete C-particles of {m} spheres (counts {np.unique(counts)})")
        outs = []
        for a in arrays:
            out = np.full((len(mols), m, 3), np.nan)
            out[inv, typ - 1] = a
            outs.append(out)
        if np.isnan(outs[0]).any():
            raise DemError("a C-particle has a repeated sphere type")
        return (mols, *outs)

    # ------------------------------------------------------------------ the near-wall group
    #: the funnel wall fix acts only on the spheres within this (d) of the wall (None: on all)
    wall_shell: float | None = 2.0
    #: a stretch of :meth:`advance` assumes no sphere gets faster than this times the fastest now
    speed_factor = 2.0

    def _walled(self, cmds: list[str], frozen_z: float | None = None) -> list[str]:
        return near_wall_commands(cmds, self.layout, self.wall_shell, frozen_z)

    def wall_distance(self, x) -> tuple[np.ndarray, np.ndarray]:
        """(distance of each sphere centre ``x`` (..., 3) from the funnel wall, floor or side (d),
        whether it is above the funnel's open top), with the container where it is now."""
        f = self.layout.funnel
        z = x[..., 2] - float(self.lmp.extract_variable("zw"))
        side = (f.radius_at(z) - np.hypot(x[..., 0], x[..., 1])) * math.cos(math.radians(f.half_angle))
        return np.minimum(z, side), z > f.height

    def advance(self, nsteps: int, *, exclude: str | None = None, inspect=None) -> int:
        """Run up to ``nsteps`` time steps in stretches; returns the steps run.

        The funnel wall fix acts on the group ``walled``; with :attr:`wall_shell` it is re-set
        before every stretch to the spheres within ``wall_shell`` of the wall (or above the open
        top, where the fix skips them anyway), less the group ``exclude``.  A sphere farther than
        its radius from the wall feels no wall force and the fix keeps its (zero) wall history
        while it is outside the group, so this is exact — the same trajectory bit for bit — as long
        as no other sphere reaches the wall within a stretch.  Each stretch is therefore at most
        (wall_shell - d/2) / ((2 v + v_wall + g tau) dt) steps (2 d when ``wall_shell`` is None),
        with v the fastest sphere at its start, v_wall the container's largest shaking speed (a
        factor 2 on the speed, plus what gravity adds in one tau); a sphere found touching the
        wall after a stretch that was outside the group is an error.  ``inspect(mols, spheres,
        velocities)``, called before every stretch and once at the end, may return True to stop
        early."""
        ws = self.wall_shell
        radius = 0.5 * self.layout.template.sphere_diameter
        room = (ws if ws is not None else 2.0) - radius
        dt = self.cfg.timestep
        v_wall = self.cfg.amplitude * self.cfg.angular_frequency
        done, near = 0, None
        while True:
            mols, sph, vel = self.sphere_array("v")
            dist, above = self.wall_distance(sph)
            if near is not None:
                pm, prev = near
                miss = (dist < radius) & ~above & ~prev[np.searchsorted(pm, mols)]  # (particles are only deleted)
                if miss.any():
                    raise DemError(f"{int(miss.sum())} sphere(s) reached the funnel wall from outside the near-wall "
                                   f"group (wall_shell = {ws!r} d) within one stretch; use a larger wall_shell or None")
            if (inspect is not None and inspect(mols, sph, vel)) or done >= nsteps:
                return done
            vmax = float(np.sqrt((vel ** 2).sum(-1)).max()) if vel.size else 0.0
            n = min(nsteps - done, max(1, int(room / ((self.speed_factor * vmax + v_wall + 1.0) * dt))))
            if ws is not None:
                near = (mols, (dist < ws) | above)
                cmds = ["group walled clear", "group walled region near_wall"]
                if exclude is not None:
                    cmds.append(f"group walled subtract walled {exclude}")
                self.cmds(cmds)
            self.run_steps(n)
            done += n

    def wall_z(self, step: int, shake_start: int) -> float:
        if step < shake_start:
            return 0.0
        c = self.cfg
        return c.amplitude * math.sin(c.angular_frequency * (step - shake_start) * c.timestep)

    def rigid_state(self) -> dict:
        """Per-body state from ``compute rigid/local`` (serial runs): mol, centre of mass (n, 3),
        quaternion (n, 4: w, i, j, k) and principal moments (n, 3), sorted by mol."""
        from .engine import import_lammps

        lammps = import_lammps()
        a = np.array(self.lmp.numpy.extract_compute("bodies", lammps.LMP_STYLE_LOCAL, lammps.LMP_TYPE_ARRAY),
                     dtype=np.float64, copy=True).reshape(-1, 11)
        a = a[np.argsort(a[:, 0])]
        return {"mol": a[:, 0].astype(np.int64), "com": a[:, 1:4], "quat": a[:, 4:8], "inertia": a[:, 8:11]}

    @classmethod
    def from_folder(cls, out, **kwargs) -> "DemRun":
        """The run stored in ``out`` (its manifest's parameters), not yet attached to LAMMPS."""
        from ..io import read_manifest

        manifest = read_manifest(out)
        return cls(stored_config(manifest["params"]), out, **kwargs)

    def attach(self, restart: str | None = None, *, frozen_z: float | None = None) -> dict:
        """Start LAMMPS from a restart of this folder (default: the last one in state.json), with
        every fix and compute of the run (``frozen_z``: the container stands at that height, when the
        state is rebuilt from a bodies table); returns the state."""
        state = read_state(self.out)
        if state is None or state.get("restart") is None:
            raise DemError(f"{self.out} has no completed stage to start from (no restart in state.json)")
        rel = restart or state["restart"]
        self._start_lammps()
        self.open_restart(self.out / rel, shake_start=state["shake_start"], frozen_z=frozen_z)
        return state

    def close(self) -> None:
        if self.lmp is not None:
            self.lmp.close()
            self.lmp = None

    # ------------------------------------------------------------------ files
    def _write(self, fn, *args, **kwargs):
        if self.rank == 0:
            fn(*args, **kwargs)

    def _commit_state(self, state: dict) -> None:
        self._write(write_json, self.out / "state.json", state)

    def _restart(self, name: str) -> str:
        rel = f"restart/{name}.restart"
        path = self.out / rel
        tmp = path.with_name(path.name + ".tmp")
        if self.rank == 0:
            path.parent.mkdir(parents=True, exist_ok=True)
        self.cmd(f"write_restart {lammps_path(tmp)}")
        if self.rank == 0:
            os.replace(tmp, path)
        self._write_bodies(path)
        return rel

    def _restart_slot(self, name: str, current: str | None) -> str:
        """Write a restart that is replaced again and again (``name``: a checkpoint, a lift's pull)
        into whichever of its two slots, ``name`` and ``name_b``, the state does not name now
        (``current``): a run killed before the state naming the new one is committed still finds
        the restart its state names, as it was.  After the commit :meth:`_drop_other_slot` removes
        the old slot."""
        return self._restart(f"{name}_b" if current == f"restart/{name}.restart" else name)

    def _drop_other_slot(self, name: str, rel: str) -> None:
        """After the commit of a state naming ``rel`` (a slot of :meth:`_restart_slot`): delete the
        other slot's restart and bodies table."""
        if self.rank != 0:
            return
        other = f"{name}.restart" if rel == f"restart/{name}_b.restart" else f"{name}_b.restart"
        restart = self.out / "restart" / other
        table = bodies_path(restart)
        for p in (restart, table, bodies_sidecar(table)):
            p.unlink(missing_ok=True)

    def _write_bodies(self, restart: Path) -> None:
        """The portable state beside ``restart`` (:mod:`tanglenet.dem.portable`): per particle its
        centre of mass, orientation, velocity and angular velocity, for a resume without the
        restart file (another machine, another LAMMPS build)."""
        m = self.layout.template.num_spheres
        if int(self.lmp.get_natoms()) == 0:   # (a finished lift)
            mols, sph, vel = np.zeros(0, np.int64), np.zeros((0, m, 3)), np.zeros((0, m, 3))
        else:
            mols, sph, vel = self.sphere_array("v")   # (collective: every rank)
        if self.rank == 0:
            lo, hi = self.lmp.extract_box()[:2]
            write_bodies(bodies_path(restart), mols, body_states(self.layout.template, sph, vel), step=self.step,
                         box=(lo, hi), num_spheres=m,
                         source=f"tanglenet.dem.run.DemRun at step {self.step}")

    def open_restart(self, restart: Path, *, shake_start: int, frozen_z: float | None = None) -> str:
        """Start from ``restart`` (LAMMPS is started): its restart file when there is one, else the
        bodies table beside it (:meth:`rebuild`; ``frozen_z``: the container stands there, a lift).
        Returns "restart" or "bodies"."""
        restart = Path(restart)
        if restart.exists():
            self.cmds(self._walled(resume_commands(self.cfg, self.layout, restart, shake_start=shake_start,
                                                   ranks=self.ranks)))
            self._pre = True
            return "restart"
        b = bodies_path(restart)
        if not b.exists():
            raise DemError(f"restart file {restart} is missing, and so is its portable state {b.name}")
        self.rebuild(b, shake_start=shake_start, frozen_z=frozen_z)
        return "bodies"

    def rebuild(self, bodies_file, *, shake_start: int, frozen_z: float | None = None) -> None:
        """Re-create a run's particles from a bodies table (:mod:`tanglenet.dem.portable`): the
        template placed at each centre of mass and orientation, the molecule IDs and the sphere
        velocities v + omega x r restored, the time step reset to the stored one, then every fix
        and compute of the run.  Contact histories start from zero (the one thing not restored)."""
        cfg, lay = self.cfg, self.layout
        tpl = lay.template
        try:
            df, meta = read_bodies(bodies_file)
        except ValueError as exc:
            raise DemError(str(exc)) from None
        if int(meta["num_spheres"]) != tpl.num_spheres:
            raise DemError(f"{bodies_file}: {meta['num_spheres']} spheres per particle, the run's template has "
                           f"{tpl.num_spheres}")
        m = tpl.num_spheres
        mol_file = self.out / "cpart.mol"
        if not mol_file.exists():
            self._write(atomic_write_text, mol_file, molecule_file_text(tpl))
        com = df[["com_x", "com_y", "com_z"]].to_numpy(np.float64)
        rot = df[["rot_x", "rot_y", "rot_z"]].to_numpy(np.float64)
        self.cmds(setup_commands(cfg, lay, mol_file, ranks=self.ranks, box=meta["box"]))
        self.cmds(placement_commands(com, rot, 1))
        n = len(df)
        if int(self.lmp.get_natoms()) != n * m:
            raise DemError(f"rebuilding from {bodies_file}: {int(self.lmp.get_natoms())} spheres created for "
                           f"{n} particles of {m} (a particle outside the box?)")
        ids, mol, typ, x = self.gather()
        want = sphere_positions(tpl, com, rot)
        # created in table order: LAMMPS molecule k (1-based) is row k - 1, its spheres by type
        err = float(np.abs(x - want[mol - 1, typ - 1]).max()) if n else 0.0
        if err > 1e-9:
            raise DemError(f"rebuilding from {bodies_file}: the spheres were placed {err:.3g} d from their stored "
                           "positions")
        stored_mol = df["mol"].to_numpy(np.int64)
        lo_ids = np.full(n, np.iinfo(np.int64).max)
        hi_ids = np.zeros(n, dtype=np.int64)
        np.minimum.at(lo_ids, mol - 1, ids)
        np.maximum.at(hi_ids, mol - 1, ids)
        if np.any(hi_ids - lo_ids + 1 != m):
            raise DemError("rebuilding: a particle's atom IDs are not contiguous")
        self.cmds(f"set atom {int(a)}*{int(b)} mol {int(c)}" for a, b, c in zip(lo_ids, hi_ids, stored_mol))
        omega = df[["omega_x", "omega_y", "omega_z"]].to_numpy(np.float64)
        vel = sphere_velocities(want, com, df[["v_x", "v_y", "v_z"]].to_numpy(np.float64), omega)[mol - 1, typ - 1]
        # each sphere also spins with its body (fix rigid/small counts the spheres' own angular
        # momentum: with zero spin it would set the body up with another angular velocity)
        spin = omega[mol - 1]
        if self.ranks == 1 and n:
            for name, vals in (("v", vel), ("omega", spin)):
                flat = np.zeros((int(ids.max()), 3))
                flat[ids - 1] = vals
                self.lmp.scatter_atoms(name, 1, 3, (ctypes.c_double * flat.size)(*flat.ravel()))
        elif n:
            for i, v, w in zip(ids, vel, spin):   # (several ranks: one command per sphere)
                self.cmd(f"set atom {int(i)} vx {v[0]!r} vy {v[1]!r} vz {v[2]!r} omega {w[0]!r} {w[1]!r} {w[2]!r}")
        self.cmd(f"reset_timestep {int(meta['step'])}")
        self.cmds(self._walled(interaction_commands(cfg, lay, shake_start=shake_start, frozen_z=frozen_z), frozen_z))
        self._pre = True

    def _dump(self, step: int) -> None:
        if not self.cfg.dump:
            return
        path = self.out / "dump" / f"dump.{step}.lammpstrj"
        tmp = path.with_name(path.name + ".tmp")
        if self.rank == 0:
            path.parent.mkdir(parents=True, exist_ok=True)
        self.cmd(f"write_dump all custom {lammps_path(tmp)} id mol type x y z radius modify sort id")
        if self.rank == 0:
            os.replace(tmp, path)

    # ------------------------------------------------------------------ stages
    def _check_folder(self) -> dict | None:
        check_run_folder(self.out)
        try:
            self.out.mkdir(parents=True, exist_ok=True)
            probe = self.out / f".write-probe-{os.getpid()}"
            probe.write_text("")
            probe.unlink()
        except OSError as exc:
            raise ValueError(f"output folder {self.out} is not writable ({exc})") from exc
        state = read_state(self.out) if self.resume else None
        if state is None:
            return None
        manifest = read_json(self.out / "manifest.json")
        old = {**LEGACY_PARAMS, **manifest["params"]}
        new = self.cfg.to_dict()
        new["seed"] = self.entropy
        skip = {"times", "observables", "sphere_positions", "dump", *SPEED_ONLY}
        diff = sorted(k for k in new if k not in skip and canonical_json(old.get(k)) != canonical_json(new[k]))
        if diff:
            raise ValueError(f"{self.out} holds a different run (parameters {', '.join(diff)} differ); "
                             "use another --out folder")
        done = {round(s["t"], 9) for s in state.get("snapshots", [])}
        last_t = max((s["t"] for s in state.get("snapshots", [])), default=-1.0)
        missing = [t for t in self.cfg.times if round(t, 9) not in done and t < last_t]
        if missing:
            raise ValueError(f"times {missing} lie before the last completed snapshot (t = {last_t} s) of the run "
                             f"in {self.out}; they cannot be added on resume")
        return state

    def _start_lammps(self):
        from .engine import new_lammps

        self.lmp = new_lammps()
        self.rank = int(self.lmp.extract_setting("world_rank"))
        self.cmd(f"log {lammps_path(self.out / 'log.lammps')} append")

    def _new_run(self) -> dict:
        cfg, lay = self.cfg, self.layout
        seeds = lammps_seeds(self.entropy, cfg.spawn_key)
        params = cfg.to_dict()
        params["seed"] = self.entropy
        from .engine import import_lammps

        self._write(write_manifest, self.out, params, self.entropy, kind=DEM_KIND)
        manifest = read_json(self.out / "manifest.json") if self.rank == 0 else {}
        if self.rank == 0:
            manifest.update({"derived": cfg.derived(), "layout": lay.to_dict(), "lammps_seeds": list(seeds),
                             "lammps_seed_rule": "insertion round 0: SeedSequence(entropy, spawn_key + (0,))"
                                                 ".generate_state(2) % 900000000 + 1; round k > 0 (if create_atoms "
                                                 "placed fewer than N): spawn_key + (k, 0)",
                             "pour_rule": ("pour_method 'sequential': numpy PCG64 from SeedSequence(entropy, "
                                           "spawn_key + (1,)), random sequential insertion "
                                           "(tanglenet.dem.inputs.sequential_pour)"
                                           if cfg.pour_method == "sequential" else
                                           "pour_method 'lammps': create_atoms random with the LAMMPS seeds"),
                             "checkpoint_every_steps": self.checkpoint_every(),
                             "checkpoint_rule": "a restart whenever the step count crosses a multiple of "
                                                "checkpoint_every_steps = checkpoint_interval(checkpoint_s, "
                                                "n * spheres per particle) while settling and shaking (a lift's "
                                                "pull: checkpoint_interval(600 s, ...)); the trajectory "
                                                "depends on it at round-off level",
                             "lammps_version": int(import_lammps().__version__), "ranks": self.ranks,
                             "placements": self.placements,
                             "contact_model": {"pair": contact_commands(cfg, lay),
                                               "wall": f"fix wall/gran/region {wall_fix_args(cfg, lay)}",
                                               "accelerator": cfg.accelerator, "threads": cfg.threads}})
            write_json(self.out / "manifest.json", manifest)
        mol = self.out / "cpart.mol"
        self._write(atomic_write_text, mol, molecule_file_text(lay.template))
        self.cmds(setup_commands(cfg, lay, mol, ranks=self.ranks))
        m = lay.template.num_spheres
        t_pour = time.perf_counter()
        inserted, rounds = 0, []
        if self.placements is not None:  # hand-placed particles instead of the random pour
            for com, axis, angle in self.placements:
                self.cmd(f"create_atoms 0 single {com[0]!r} {com[1]!r} {com[2]!r} mol cpart {seeds[1]} "
                         f"rotate {angle!r} {axis[0]!r} {axis[1]!r} {axis[2]!r} units box")
            inserted = int(self.lmp.get_natoms()) // m
            rounds.append(inserted)
        if self.placements is None and cfg.pour_method == "sequential":
            rng = make_rng(self.entropy, tuple(cfg.spawn_key) + (1,))
            coms, rotvecs = sequential_pour(lay, cfg.n, rng)
            self.cmds(placement_commands(coms, rotvecs, seeds[1]))
            inserted = int(self.lmp.get_natoms()) // m
            rounds.append(inserted)
        for attempt in range(20 if self.placements is None and cfg.pour_method == "lammps" else 0):
            # create_atoms may place fewer than asked: more rounds with new seeds
            round_seeds = seeds if attempt == 0 else lammps_seeds(self.entropy, tuple(cfg.spawn_key) + (attempt,))
            self.cmds(pour_commands(cfg, lay, round_seeds, cfg.n - inserted, define_region=attempt == 0))
            inserted = int(self.lmp.get_natoms()) // m
            rounds.append(inserted)
            if inserted >= cfg.n:
                break
        if inserted != cfg.n:
            raise ValueError(f"only {inserted} of {cfg.n} C-particles fit the pour cylinder at volume fraction "
                             f"{cfg.pour_volume_fraction}; lower n or the volume fraction")
        self.pour_rounds = rounds
        self.timing["pour_wall_s"] = self.timing.get("pour_wall_s", 0.0) + time.perf_counter() - t_pour
        self.cmds(self._walled(interaction_commands(cfg, lay)))
        self._pre = True
        return {"version": STATE_VERSION, "stage": "pouring", "shake_start": None, "snapshots": []}

    def _settle(self, state: dict, bar) -> dict:
        cfg, lay = self.cfg, self.layout
        mass = lay.template.num_spheres * 1.0
        every = max(1, int(round(cfg.settle_check / cfg.timestep)))
        t_fall = math.sqrt(2.0 * lay.pour_zhi)  # free fall from the top of the pour cylinder (tau)
        max_steps = int(round(cfg.settle_max / cfg.timestep))
        t0 = time.perf_counter()
        steps0 = steps = int(state.get("settle_steps_done", 0))   # > 0: resumed from a settling checkpoint
        grid = self.checkpoint_every()
        while True:
            self.advance(every)
            steps += every
            if checkpoint_due(steps - every, steps, grid):
                state = self._checkpoint(dict(state, stage="settling", settle_steps_done=steps), self.step,
                                         name="settling")
            ke = self.kinetic_energy() / (cfg.n * mass)
            if bar is not None:
                bar.update(every)
                bar.set_postfix_str(f"KE/Mgd={ke:.1e} (settled below {cfg.settle_ke:.0e}), "
                                    f"{steps / max(time.perf_counter() - t0, 1e-9):.0f} steps/s")
            if steps * cfg.timestep >= t_fall and ke < cfg.settle_ke:
                _, sph = self.sphere_array()
                if np.all(sph[..., 2] < lay.funnel.height + 0.5):
                    break
            if steps >= max_steps:
                raise DemError(f"the packing did not settle within settle_max = {cfg.settle_max} tau "
                               f"(KE per particle {ke:.2e} M g d, criterion {cfg.settle_ke:.1e}); raise settle_max")
        self.timing["settle_wall_s"] += time.perf_counter() - t0
        self.timing["settle_steps"] += steps - steps0
        step = self.step
        self.cmds(shake_start_commands(cfg, step))
        self._pre = True
        state = dict(state, stage="settled", shake_start=step, settle_steps=steps,
                     settled_ke_per_particle=ke, restart=None)
        return state

    def _settled(self, state: dict) -> dict:
        state = {k: v for k, v in state.items() if k != "settle_steps_done"}
        state["restart"] = self._restart("settled")
        self._commit_state(state)
        return state

    def _snapshot(self, state: dict, t: float) -> dict:
        cfg, lay = self.cfg, self.layout
        t0 = time.perf_counter()
        step = self.step
        mols, sph, vel = self.sphere_array("v")
        centres, normals = ring_frames(sph, lay.template)
        com = sph.mean(axis=1)
        opening = opening_directions(centres, normals, com)
        n = len(mols)
        edges = in_container_network(centres, normals, ring_radius=lay.template.ring_radius)
        from ..clusters import label_clusters
        from ..observables import cluster_summary

        _, sizes = label_clusters(n, edges)
        summ = cluster_summary(sizes, n, len(edges))
        zf = self.wall_z(step, state["shake_start"])
        zs = sph[..., 2].ravel() - zf
        inside = lay.funnel.contains(sph.reshape(-1, 3), margin=0.5 * lay.template.sphere_diameter - 0.1,
                                     z_floor=zf)
        # sum of m v^2 / 2 over the spheres (m = 1) = the rigid bodies' translational + rotational KE;
        # from the atoms, since ``compute ke/rigid`` is not valid before a step has run after a
        # restart (reading it then crashed a 2-rank run)
        ke = 0.5 * float((vel ** 2).sum()) / (n * lay.template.num_spheres)
        row = {"t": t, "step": step, "tau": (step - state["shake_start"]) * cfg.timestep, "n": n,
               **summ.as_dict(), "height_mean": float(zs.mean()), "height_top": float(np.percentile(zs, 95)),
               "height_max": float(zs.max()), "ke_per_particle": ke, "fraction_inside": float(inside.mean()),
               "wall_z": zf}
        row.update(snapshot_packing(centres, ring_diameter=lay.template.ring_diameter,
                                    particle_volume=particle_volume(lay.template)))
        row.update(contact_overlaps(sph, sphere_diameter=lay.template.sphere_diameter))
        wd, above = self.wall_distance(sph)
        row["wall_overlap_max"] = float(max(0.0, 0.5 * lay.template.sphere_diameter
                                            - float(np.min(wd[~above], initial=np.inf))))
        row.update({k: v for k, v in _extra_observables(n, edges, cfg.observables).items() if k not in row})
        name = snapshot_name(t)
        if self.rank == 0:
            table = pd.DataFrame({"particle": np.arange(n), "mol": mols,
                                  "x": centres[:, 0], "y": centres[:, 1], "z": centres[:, 2],
                                  "nx": normals[:, 0], "ny": normals[:, 1], "nz": normals[:, 2],
                                  "com_x": com[:, 0], "com_y": com[:, 1], "com_z": com[:, 2],
                                  "ux": opening[:, 0], "uy": opening[:, 1], "uz": opening[:, 2]})
            write_table(self.out / "snapshots" / f"{name}.parquet", table)
            write_table(self.out / "networks" / f"{name}.parquet",
                        pd.DataFrame({"i": edges[:, 0], "j": edges[:, 1]}))
            if cfg.sphere_positions:
                m = lay.template.num_spheres
                write_table(self.out / "spheres" / f"{name}.parquet",
                            pd.DataFrame({"particle": np.repeat(np.arange(n), m), "sphere": np.tile(np.arange(m), n),
                                          "x": sph[..., 0].ravel(), "y": sph[..., 1].ravel(),
                                          "z": sph[..., 2].ravel()}))
        self._dump(step)
        rel = self._restart(name)
        snaps = [s for s in state["snapshots"] if round(s["t"], 9) != round(t, 9)]
        snaps.append({"t": t, "step": step, "restart": rel, "row": row})
        state = dict(state, stage="shaking", snapshots=sorted(snaps, key=lambda s: s["t"]), restart=rel)
        self._write_observables(state)
        self.timing["snapshot_wall_s"] += time.perf_counter() - t0
        self._commit_state(state)
        self._snapshots_this_call += 1
        if self.stop_after is not None and self._snapshots_this_call >= self.stop_after:
            raise Interrupted(f"stopped after {self._snapshots_this_call} snapshot(s) (test hook)")
        return state

    def _checkpoint(self, state: dict, step: int, name: str = "checkpoint") -> dict:
        """A restart between snapshots (``restart/checkpoint.restart``, or ``settling.restart`` while
        the pour settles; the two slots of :meth:`_restart_slot` in turn) named in state.json, so a killed long run resumes from
        here instead of from its last snapshot (or from the pour)."""
        rel = self._restart_slot(name, state.get("restart"))
        state = dict(state, restart=rel, checkpoint_step=int(step))
        self._commit_state(state)
        self._drop_other_slot(name, rel)
        self._pre = True  # set up again, as a run resumed from this restart does (same trajectory)
        return state

    def _write_observables(self, state: dict) -> None:
        rows = [s["row"] for s in state["snapshots"]]
        self._write(write_table, self.out / "observables.csv", pd.DataFrame(rows))

    # ------------------------------------------------------------------ main
    def run(self) -> DemResult:
        cfg = self.cfg
        state = self._check_folder()
        held = ExitStack()
        if _launch_rank() == 0:  # one writer per folder: a second process (an orphaned worker, a rerun) stops
            try:                 # here, before LAMMPS opens the folder's log
                held.enter_context(folder_lock(self.out))
            except FolderBusy as exc:
                raise DemError(str(exc)) from None
        try:
            self._start_lammps()
            bar = None
            if state is None or state.get("restart") is None:
                state = self._new_run()
                if self.progress and self.rank == 0:
                    bar = progress_bar(total=None, desc="pour+settle", unit="tau", unit_scale=cfg.timestep, leave=True,
                                       bar_format="{desc}: {n:.0f} tau [{elapsed}{postfix}]")
                state = self._settled(self._settle(state, bar))
                if bar is not None:
                    bar.close()
            elif state.get("stage") == "settling":   # killed while settling: go on from its checkpoint
                self.open_restart(self.out / state["restart"], shake_start=NEVER)
                state = self._settled(self._settle(state, None))
            else:
                self.open_restart(self.out / state["restart"], shake_start=state["shake_start"])
            state = self._shake(state)
        finally:
            self._write_timing()
            held.close()
            if self.lmp is not None:
                self.lmp.close()
                self.lmp = None
        return DemResult(out=self.out, observables=pd.DataFrame([s["row"] for s in state["snapshots"]]),
                         state=state, timing=dict(self.timing))

    def _shake(self, state: dict) -> dict:
        cfg = self.cfg
        s0 = state["shake_start"]
        done = {round(s["t"], 9) for s in state["snapshots"]}
        todo = [t for t in cfg.times if round(t, 9) not in done]
        if not todo:
            return state
        targets = [(t, s0 + cfg.steps_for(t)) for t in todo]
        step = self.step
        bar = None
        if self.progress and self.rank == 0:
            # counts steps, shows simulated seconds (unit_scale), steps/s and time left
            bar = progress_bar(total=targets[-1][1] - s0, initial=step - s0, unit="s", unit_scale=cfg.timestep * TIME_UNIT_S,
                               desc=f"shake theta={cfg.theta:g} N={cfg.n}", leave=True,
                               bar_format="{desc}: {percentage:3.0f}%|{bar}| {n:.3f}/{total:.3f} s simulated "
                                          "[{elapsed}<{remaining}{postfix}]")
        natoms = int(self.lmp.get_natoms())
        grid = self.checkpoint_every()
        try:
            for t, target in targets:
                if target < step:
                    raise DemError(f"snapshot t = {t} s (step {target}) lies before the current step {step}")
                while step < target:
                    nsteps = min(cfg.chunk, target - step)
                    t0 = time.perf_counter()
                    self.advance(nsteps)
                    dt_wall = time.perf_counter() - t0
                    self.timing["shake_wall_s"] += dt_wall
                    self.timing["shake_steps"] += nsteps
                    step += nsteps
                    if step < target and checkpoint_due(step - nsteps, step, grid):
                        state = self._checkpoint(state, step)
                    if bar is not None:
                        bar.update(nsteps)
                        bar.set_postfix_str(f"{nsteps / max(dt_wall, 1e-9):.0f} steps/s, "
                                            f"{natoms * nsteps / max(dt_wall, 1e-9):.2e} atom-steps/s")
                state = self._snapshot(state, t)
                self._pre = True
        finally:
            if bar is not None:
                bar.close()
        return state

    def _write_timing(self) -> None:
        if self.rank != 0 or not self.out.exists():
            return
        t = dict(self.timing)
        if not (t.get("settle_steps") or t.get("shake_steps") or t.get("pour_wall_s")):
            return  # a call that found every snapshot done (a rerun of a finished run): nothing to record
        natoms = self.cfg.n * self.layout.template.num_spheres
        for stage in ("settle", "shake"):
            w, s = t[f"{stage}_wall_s"], t[f"{stage}_steps"]
            t[f"{stage}_steps_per_s"] = s / w if w > 0 else None
            t[f"{stage}_atom_steps_per_s"] = natoms * s / w if w > 0 else None
        t["natoms"] = natoms
        path = self.out / "timing.json"
        old = read_json(path) if path.exists() else {"calls": []}
        old.setdefault("calls", []).append(t)
        write_json(path, old)


def run_dem(cfg: DemConfig, out, *, progress: bool = True, ranks: int = 1, resume: bool = True,
            stop_after: int | None = None, placements=None) -> DemResult:
    """Pour, settle and shake one system; snapshots at ``cfg.times`` (seconds of shaking).

    Resumes from the last restart in ``out`` if the folder holds the same run (``resume=True``).
    ``stop_after`` (tests) raises after that many new snapshots, as if the run had been killed.
    ``placements`` (tests, hand-built systems) replaces the random pour: one ``(com, axis,
    angle_deg)`` per particle, see :func:`validate_placements`.
    """
    return DemRun(cfg, out, progress=progress, ranks=ranks, resume=resume, stop_after=stop_after,
                  placements=placements).run()
