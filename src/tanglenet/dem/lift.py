r"""Lifting clusters out of the container one by one (Kim, Wu & Han, Methods; issue 6).

Protocol (defaults from the paper).  After shaking stops (the container is frozen where it is,
and the packing is let come to rest: kinetic energy per particle below the run's ``settle_ke``),
the top particle (highest sphere) is hooked and pulled straight up at speed
:math:`v = 0.5\sqrt{g D}` (translation only: ``fix move linear``; the hook's spheres get a large
mass so a contact with it has the other body's effective mass).  Everything else moves under
gravity and contacts.  The lifted cluster is complete when its bottom is more than
``gap`` = 1.1 d above the top of the particles left in the container (or above the floor when
none is left): with :math:`b_i, t_i` the lowest and highest sphere surface of particle i, the
lifted set is the smallest set :math:`L \ni` hook of the form :math:`\{i : b_i \ge b\}` with

.. math:: \min_{i \in L} b_i - \max_{j \notin L} t_j > \mathrm{gap}.

It is then recorded (its particles, their ring centres and normals at that moment, its size,
the Hopf links among them, its vertical length :math:`L_z = \max t - \min b` and largest width
W, the largest horizontal distance between two of its sphere surfaces, and the eccentricity of
the hooked particle in the lifted network) and deleted.  Repeat until no particle is left.

Outputs go to ``<run>/lift_t<seconds>/``: ``clusters.csv`` (one row per cluster in lift order),
``members.parquet`` (cluster, particle, mol, ring centre and normal at completion),
``edges.parquet`` (cluster, i, j: lifted links, rows of the snapshot table), ``lift_state.json``
(the commit point), ``summary.json`` and a restart after each completed cluster, so a killed lift
resumes after the last completed cluster.  A long pull (the giant cluster of a deep packing: hours)
also writes a restart every :attr:`_Lift.pull_checkpoint_s` of one core (plain mode; on a grid of steps
fixed by N, :func:`~tanglenet.dem.config.checkpoint_interval`), named in
``lift_state.json`` under ``pull``: a lift killed in it resumes the same pull there, with the same
hook, steps and completion checks so far.

Efficient mode (``LiftConfig(mode="efficient")``).  The only waiting in the lift is the initial
relax, which already ends on kinetic energy (per particle below ``settle_ke``); completion is the
geometric gap test above, checked every ``check_every`` of hook rise.  Both are the same in both
modes, so the modes differ only by freezing.  At every hook, a particle at rest (no sphere
faster than sqrt(2 ``settle_ke``), the settling criterion as a speed) whose surface distance
(:func:`surface_gaps`, sphere to sphere) to the hooked particle is more than ``freeze_distance``
(3 D) and to every particle not at rest more than ``freeze_margin`` (1.5 D) is *frozen*:

* it leaves the rigid-body integration (``fix rigid/small`` over the group ``active`` only) and
  the funnel wall fix (which acts on a group ``walled``: its wall contact history is kept), its
  velocities are set to zero (it was at rest by the same criterion);
* its spheres get the mass of one particle (M = m x spheres), so a contact between an active body
  and a frozen sphere has the same effective mass M_a M / (M_a + M) as between two bodies (the
  granular pair style takes the atom's mass for atoms outside a rigid fix);
* its contacts with active particles stay (it is a static obstacle); its contacts with other
  frozen particles stay in the neighbour list too, their forces are computed and discarded and
  their tangential history is unchanged (nothing moves).  ``exclude_frozen_pairs=True`` drops
  those pairs (``neigh_modify exclude group frozen frozen``), which is faster but loses their
  tangential (friction) history: once unfrozen, such a contact restarts from zero friction
  (measured: the formerly frozen particles then slip by up to 0.02 d, median 0.002 d, against
  0.001 d / 8e-5 d with the history kept, docs/dem.md).  The default keeps the pairs.

Right after freezing, the forces on the frozen spheres are taken (``run 0``: a setup, no
step).  While nothing active touches a frozen particle differently they stay exactly these
(its contacts with other frozen particles do not change).  At every completion check the
particles that moved (a sphere more than ``move_tol`` = 0.05 d since the hook was set, or fast
enough to do so within one check) are found; a frozen particle *triggers* when a moving one
comes within ``freeze_margin`` of it or when the force on one of its spheres differs from its
frozen value by more than ``thaw_force`` (0.1) particle weights M g (it is being pushed).  Then
every frozen particle within ``freeze_margin`` of a moving or triggered one is unfrozen
(``num_unfreezes``; the rigid fix is re-made, which starts the bodies from the current atom
velocities, the integrated ones' own and zero for the unfrozen).  ``freeze_breaches`` counts
the frozen particles found touching a moving one at a check (it may have been pushed within
the check), ``thaw_force_max`` the largest force change (M g) that triggered a thaw.
Everything is unfrozen when the cluster is released, so the restarts hold no frozen state: a
resumed lift rebuilds it at the next hook from the stored positions and velocities.
``clusters.csv`` records ``num_frozen`` (at the hook), ``num_frozen_end``, ``num_unfreezes``,
``freeze_breaches`` and ``thaw_force_max`` per cluster.

The lift is chaotic beyond a few tens of particles: any change at the round-off level (one
re-made rigid fix in the middle of a pull) changes the cluster sizes from that cluster on, so
the two modes give identical sizes only where the plain lift itself is robust (docs/dem.md).
"""

from __future__ import annotations

import math
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pandas as pd

from ..io import FolderBusy, canonical_json, folder_lock, read_json, write_json, write_table
from ..progress import progress_bar
from .particles import ring_frames
from .config import checkpoint_due
from .portable import bodies_path, read_bodies
from .run import DemError, DemRun, Interrupted, in_container_network, read_state, snapshot_name

__all__ = ["LiftConfig", "LiftResult", "LIFT_MODES", "lifted_set", "lift_clusters", "lift_progress", "hook_eccentricity",
           "cluster_shape", "surface_gaps", "moving_particles"]


LIFT_MODES = ("plain", "efficient")


@dataclass(frozen=True)
class LiftConfig:
    """Lift parameters.

    speed : float
        Hook speed in units of sqrt(g D) (the paper's 0.5).
    gap : float
        Completion gap in d (the paper's 1.1).
    check_every : float
        Hook rise (d) between two completion checks.
    max_rise : float or None
        Give up (error) if the hook has risen this far (d) without completing a cluster.  None
        (the default): the physical bound of each pull, ``(n + 10)(D + d) + h`` for ``n``
        particles left and the hook's starting height ``h`` above the floor: a hanging chain of
        ``n`` linked particles is less than ``n (D + d)`` long, so past it the cluster must be
        clear; only a fault reaches it.  (A fixed 400 d was too short: at N = 500, theta = 20 deg,
        t = 0.5 s a cluster of 250 particles needed 400.25 d of rise; it hung 45.6 D long.)
    hook_mass : float
        Mass given to each sphere of the hooked particle (its motion is prescribed).
    box_growth : float
        When the hooked particle nears the top of the simulation box, the box is raised to this
        many D above it (``change_box``; the pull is bounded by ``max_rise`` in any case).
    mode : str
        ``"plain"``: every particle is integrated during every pull.  ``"efficient"``: particles
        far from everything that is involved in the pull are frozen (see the module docstring
        for exactly what changes).
    freeze_distance : float
        Efficient mode: at each hook, the particles at rest whose surface distance
        (:func:`surface_gaps`) to the hook is more than this (in D), and to every particle not at
        rest more than ``freeze_margin``, are frozen.
    freeze_margin : float
        Efficient mode: a frozen particle within this (in D) of a moving one is unfrozen, and at
        the hook none is frozen this close to a particle not at rest (< ``freeze_distance``).
    move_tol : float
        Efficient mode: during a pull a particle counts as moving once one of its spheres has
        moved more than this (in d) since the hook was set, or moves fast enough to do so within
        one completion check.  At the hook only particles at rest are frozen: no sphere faster
        than sqrt(2 settle_ke) d/tau (the run's settling criterion as a speed).
    exclude_frozen_pairs : bool
        Efficient mode: drop the pairs of two frozen particles from the neighbour list (faster;
        their friction history is lost, see the module docstring).
    thaw_force : float
        Efficient mode: a frozen particle is unfrozen (with every frozen one within
        ``freeze_margin`` of it) as soon as the contact force on one of its spheres differs from
        the force it had when frozen by more than this many particle weights M g (something active
        pushes it; frozen-frozen contacts do not change).
    wall_shell : float
        Both modes: the funnel wall fix acts only on the spheres whose centre is within this (d)
        of the wall (floor or side), refreshed before every stretch of steps short enough that no
        other sphere can reach the wall in it (see :meth:`DemRun.advance`).  This is exact (a sphere
        farther than its radius from the wall feels no wall force and holds no wall history): the
        trajectory is the same bit for bit, at about half the cost of the wall fix on everything.
        ``None`` applies the wall fix to every sphere.  Not a physical parameter: a lift may resume
        with another value.
    """

    speed: float = 0.5
    gap: float = 1.1
    check_every: float = 0.25
    max_rise: float | None = None
    hook_mass: float = 1.0e4
    box_growth: float = 10.0
    mode: str = "plain"
    freeze_distance: float = 3.0
    freeze_margin: float = 1.5
    move_tol: float = 0.05
    exclude_frozen_pairs: bool = False
    thaw_force: float = 0.1
    wall_shell: float | None = 2.0

    def __post_init__(self):
        for name in ("speed", "gap", "check_every", "max_rise", "hook_mass", "box_growth", "freeze_distance",
                     "freeze_margin", "move_tol", "thaw_force"):
            v = getattr(self, name)
            if name == "max_rise" and v is None:
                continue
            if isinstance(v, bool) or not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ValueError(f"lift parameter {name} must be finite and > 0, got {v!r}")
        ws = self.wall_shell
        if ws is not None and (isinstance(ws, bool) or not (isinstance(ws, (int, float)) and math.isfinite(ws)
                                                             and ws > 0.75)):
            raise ValueError(f"lift parameter wall_shell must be None or a finite number of d > 0.75 (more than a "
                             f"sphere radius, with room to move), got {ws!r}")
        if not isinstance(self.exclude_frozen_pairs, bool):
            raise ValueError("lift parameter exclude_frozen_pairs must be True or False, got "
                             f"{self.exclude_frozen_pairs!r}")
        if self.mode not in LIFT_MODES:
            raise ValueError(f"lift parameter mode must be one of {', '.join(map(repr, LIFT_MODES))}, "
                             f"got {self.mode!r}")
        if self.freeze_margin >= self.freeze_distance:
            raise ValueError(f"lift parameter freeze_margin = {self.freeze_margin!r} D must be smaller than "
                             f"freeze_distance = {self.freeze_distance!r} D (frozen particles are released before "
                             "a moving one reaches them)")

    @property
    def efficient(self) -> bool:
        return self.mode == "efficient"


#: parameters that only the efficient mode uses (a lift stored before it existed was a plain one)
_EFFICIENT_KEYS = ("freeze_distance", "freeze_margin", "move_tol", "exclude_frozen_pairs", "thaw_force")
#: parameters that change the cost of a lift but not its trajectory (a resume may change them;
#: ``max_rise`` only bounds a pull, so a larger one resumes a lift that gave up)
_EXACT_KEYS = ("wall_shell", "max_rise")


def _config_differences(stored: dict, given: dict) -> list[str]:
    """Names of the lift parameters in which a stored lift and the given config differ (the
    efficient-only ones count only when either is an efficient lift)."""
    stored = {"mode": "plain", "box_growth": LiftConfig.box_growth, **stored}  # lifts stored before these existed
    keys = (set(stored) | set(given)) - set(_EXACT_KEYS)
    if stored["mode"] == given["mode"] == "plain":
        keys -= set(_EFFICIENT_KEYS)
    return sorted(k for k in keys if canonical_json(stored.get(k)) != canonical_json(given.get(k)))


@dataclass(frozen=True)
class LiftResult:
    out: Path
    clusters: pd.DataFrame
    summary: dict


def lifted_set(bottoms, tops, hook: int, *, gap: float = 1.1, floor: float = 0.0) -> np.ndarray | None:
    """Indices of the lifted cluster, or None while it is not complete (see module docstring).

    ``bottoms``/``tops``: (n,) lowest/highest sphere surface of each particle; ``hook``: the
    hooked particle's index; ``floor``: the container floor (the reference when all are lifted).
    """
    b = np.asarray(bottoms, dtype=np.float64)
    t = np.asarray(tops, dtype=np.float64)
    order = np.argsort(-b, kind="stable")             # highest bottom first
    rank = int(np.nonzero(order == hook)[0][0])
    # max top of the rest for every split k (L = order[:k+1])
    top_rest = np.full(len(b), floor)
    rev = t[order][::-1]
    suffix_max = np.maximum.accumulate(rev)[::-1]     # suffix_max[k] = max t over order[k:]
    top_rest[:-1] = np.maximum(floor, suffix_max[1:])
    low = b[order]                                     # min bottom of L = b of its last member
    for k in range(rank, len(b)):
        if low[k] - top_rest[k] > gap:
            return np.sort(order[:k + 1])
    return None


def surface_gaps(spheres, involved, *, sphere_diameter: float = 1.0) -> np.ndarray:
    r"""(n,) surface distance from each particle to the nearest involved one (d): the smallest
    distance between a sphere of particle i and a sphere of an involved particle, less one sphere
    diameter (negative: two spheres overlap, i.e. touch; -d for the involved ones themselves).

    ``spheres`` (n, m, 3); ``involved``: a boolean mask or indices (at least one).  The efficient
    lift freezes the particles with a gap above ``freeze_distance`` D.  Cost O(n m log(n m)) (a
    k-d tree over the involved spheres)."""
    from scipy.spatial import cKDTree

    x = np.asarray(spheres, dtype=np.float64)
    n, m = x.shape[:2]
    idx = np.asarray(involved)
    mask = idx.astype(bool) if idx.dtype == bool else np.isin(np.arange(n), idx.astype(np.int64))
    if not mask.any():
        raise ValueError("surface_gaps needs at least one involved particle (the hook)")
    dist, _ = cKDTree(x[mask].reshape(-1, 3)).query(x.reshape(-1, 3), k=1)
    return dist.reshape(n, m).min(axis=1) - sphere_diameter


def moving_particles(spheres, reference, velocities, *, move_tol: float, speed_max: float) -> np.ndarray:
    """Boolean (n,): particles with a sphere more than ``move_tol`` (d) from where it was in
    ``reference``, or moving faster than ``speed_max`` (d/tau).  Arrays ``(n, m, 3)``."""
    x = np.asarray(spheres, dtype=np.float64)
    moved = np.sqrt(((x - np.asarray(reference)) ** 2).sum(-1)).max(axis=1) > move_tol
    speed = np.sqrt((np.asarray(velocities, dtype=np.float64) ** 2).sum(-1)).max(axis=1)
    return moved | (speed > speed_max)


def _ranges(ids) -> str:
    """Molecule IDs as LAMMPS ranges (``3:7 9 12:13``) for ``group ... molecule``."""
    ids = np.unique(np.asarray(ids, dtype=np.int64))
    out, start = [], None
    for k, v in enumerate(ids):
        if start is None:
            start = v
        if k + 1 == len(ids) or ids[k + 1] != v + 1:
            out.append(str(start) if start == v else f"{start}:{v}")
            start = None
    return " ".join(out)


def cluster_shape(spheres, *, sphere_diameter: float = 1.0) -> tuple[float, float]:
    """(L_z, W): vertical length and largest horizontal width of a cluster's spheres ``(k, m, 3)``,
    surface to surface (Extended Data Fig. 5)."""
    x = np.asarray(spheres, dtype=np.float64).reshape(-1, 3)
    lz = float(x[:, 2].max() - x[:, 2].min() + sphere_diameter)
    xy = x[:, :2]
    if len(xy) > 2000:  # the widest pair lies on the convex hull
        from scipy.spatial import ConvexHull

        xy = xy[ConvexHull(xy).vertices]
    d = np.sqrt(((xy[:, None, :] - xy[None, :, :]) ** 2).sum(-1))
    return lz, float(d.max() + sphere_diameter)


def hook_eccentricity(k: int, edges, hook: int) -> int:
    """Eccentricity of ``hook`` in the lifted network of ``k`` nodes: the largest shortest-path
    distance from it (the network of a lifted cluster need not be connected: unreachable nodes
    are ignored)."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import shortest_path

    e = np.asarray(edges, dtype=np.int64).reshape(-1, 2)
    if k == 1 or len(e) == 0:
        return 0
    a = coo_matrix((np.ones(len(e)), (e[:, 0], e[:, 1])), shape=(k, k))
    d = shortest_path(a, directed=False, unweighted=True, indices=[hook])[0]
    return int(d[np.isfinite(d)].max())


#: the freeze counters of a pull in which nothing was frozen (clusters.csv columns)
_NO_FREEZE = {"num_frozen": 0, "num_frozen_end": 0, "num_unfreezes": 0, "freeze_breaches": 0, "thaw_force_max": 0.0}


@dataclass
class _Pull:
    """One pull's bookkeeping: the hooked particle, the steps so far, the efficient mode's
    reference state at the hook (sphere positions and mol ids; forces on the frozen spheres) and
    its freeze counters."""
    hook_mol: int
    steps: int = 0
    checks: int = 0          # completion checks so far (the rise bound counts them)
    wall_s: float = 0.0      # wall time of this pull before a resume
    ref: np.ndarray | None = None
    ref_mols: np.ndarray | None = None
    f_ref: np.ndarray | None = None
    counts: dict = field(default_factory=lambda: dict(_NO_FREEZE))


class _Lift:
    #: a pull writes a restart (and its bodies table) every this many s of one core (plain mode; a grid of
    #: steps, :func:`~tanglenet.dem.config.checkpoint_interval`, fixed by the run's N, not the wall clock)
    pull_checkpoint_s = 600.0

    def __init__(self, out, t: float | None, cfg: LiftConfig, progress: bool, stop_after: int | None):
        self.run = DemRun.from_folder(out, progress=False)
        self.run.wall_shell = cfg.wall_shell
        self.out = Path(out)
        self.cfg = cfg
        self.progress = progress
        self.stop_after = stop_after
        state = read_state(self.out)
        if state is None or not state.get("snapshots"):
            raise DemError(f"{self.out} holds no shaken run (no snapshot in state.json): run `tanglenet dem run` "
                           "first")
        snaps = {round(s["t"], 9): s for s in state["snapshots"]}
        if t is None:
            t = max(snaps)
        if round(t, 9) not in snaps:
            raise DemError(f"no snapshot at t = {t} s in {self.out}; available: {sorted(snaps)}")
        self.snap = snaps[round(t, 9)]
        self.state = state
        self.t = float(t)
        self.folder = self.out / f"lift_{snapshot_name(self.t)}"
        self.table = pd.read_parquet(self.out / "snapshots" / f"{snapshot_name(self.t)}.parquet")
        self.index_of_mol = {int(m): int(i) for i, m in zip(self.table.particle, self.table["mol"])}
        self.zf = float(self.snap["row"]["wall_z"])
        self._frozen = np.zeros(0, dtype=np.int64)   # mol ids frozen during the current pull
        self._frozen_group = False                   # the LAMMPS group "frozen" exists
        self._moving = False
        self._spilled: list = []                     # (mol, spheres) spilled and not yet recorded
        self.box_growths = 0
        # the lift's state and tables (lift_state.json, clusters.csv rows, members and edges per
        # cluster), loaded or started by :meth:`lift`
        self.ls: dict | None = None
        self.rows: list = []
        self.members: list = []
        self.edges: list = []

    # ------------------------------------------------------------------ helpers
    def _lift_state(self) -> dict | None:
        p = self.folder / "lift_state.json"
        if not p.exists():
            return None
        try:
            return read_json(p)
        except ValueError as exc:
            raise DemError(f"{p} is corrupted ({exc})") from exc

    def _setup(self, restart_rel: str, relax: bool) -> int:
        """Start LAMMPS from ``restart_rel`` with the container frozen; with ``relax``, first let the
        shaken packing come to rest (the settling criterion of the run).  Returns the relax steps."""
        r = self.run
        r.attach(restart_rel, frozen_z=self.zf)
        r.cmd(f"variable zw equal {self.zf!r}")   # the container stays where shaking left it
        r._pre = True
        steps = self._relax() if relax else 0
        r.cmds(["thermo_style custom step atoms", "uncompute ke", "uncompute bodies"])
        r._pre = True
        return steps

    #: the box grows when the hooked particle comes this close (d) to its top
    _box_margin = 2.0

    def _grow_box(self, spheres) -> bool:
        """Widen the simulation box by ``box_growth`` D on every side face and on the top that a sphere
        of ``spheres`` (..., 3) is within ``_box_margin`` of; True if it grew.

        A run's box ends 12 D above the container and 0.5 D beside its rim; a long cluster (large
        theta) hanging from the hook needs more, and a particle thrown off a lifted cluster can
        leave sideways.  LAMMPS refuses ``change_box`` after ``read_restart`` until every fix has
        claimed its per-atom restart data, hence the ``run 0`` first (a setup, no time step; it sets
        the rigid bodies up again from their atoms, a round-off-level change).  The restarts written
        afterwards carry the larger box."""
        r = self.run
        x = np.asarray(spheres, dtype=np.float64).reshape(-1, 3)
        lo, hi = (np.array(v, dtype=np.float64) for v in r.lmp.extract_box()[:2])
        g, m = self.cfg.box_growth * r.cfg.ring_diameter, self._box_margin
        new_lo, new_hi = lo.copy(), hi.copy()
        for k in (0, 1):
            if x[:, k].min() < lo[k] + m:
                new_lo[k] = min(lo[k], x[:, k].min()) - g
            if x[:, k].max() > hi[k] - m:
                new_hi[k] = max(hi[k], x[:, k].max()) + g
        if x[:, 2].max() > hi[2] - m:
            new_hi[2] = max(hi[2], x[:, 2].max()) + g
        if np.array_equal(new_lo, lo) and np.array_equal(new_hi, hi):
            return False
        faces = " ".join(f"{'xyz'[k]} final {float(new_lo[k])!r} {float(new_hi[k])!r}" for k in range(3))
        r.cmds(["run 0 post no", f"change_box all {faces} units box"])
        r._pre = True
        self.box_growths += 1
        return True

    def _advance(self, nsteps: int) -> tuple[int, np.ndarray]:
        """Run up to ``nsteps`` time steps (:meth:`DemRun.advance`: in stretches, the wall fix on the
        near-wall spheres less the frozen ones); returns (steps run, mol ids of spilled particles).
        Before every stretch a sphere within ``_box_margin`` of a side or the top of the box widens
        it there (:meth:`_grow_box`: nothing is lost through a face; a stretch moves no sphere more
        than 1.5 d), and a particle entirely below the floor has fallen out over the rim (outside
        the funnel nothing stops it): the steps stop there and its mol id is returned."""
        spilled = []

        def inspect(mols, sph, vel):
            out = mols[sph[..., 2].max(axis=1) < self.zf]
            if len(out):
                spilled.append(out)
                return True
            self._grow_box(sph)
            return False

        done = self.run.advance(nsteps, exclude="frozen" if self._frozen_group else None, inspect=inspect)
        return done, (spilled[0] if spilled else np.zeros(0, dtype=np.int64))

    def _run(self, nsteps: int) -> None:
        """Run ``nsteps`` time steps (:meth:`_advance`), deleting spilled particles as they are found
        (:meth:`_spill`; they wait in ``_spilled`` for :meth:`_record_spilled`)."""
        done = 0
        while done < nsteps:
            k, spilled = self._advance(nsteps - done)
            done += k
            if len(spilled):
                self._spill(spilled)

    def _spill(self, mols) -> None:
        """Delete the spilled particles ``mols`` during a pull (the rigid fix is re-made over what is
        left of the active group; the bodies restart from the current atom velocities)."""
        r = self.run
        mols = np.asarray(mols, dtype=np.int64)
        all_mols, sph = r.sphere_array()
        for m in mols:
            self._spilled.append((int(m), sph[int(np.searchsorted(all_mols, m))].copy()))
        r.cmds(["unfix rigid", f"group spilled molecule {_ranges(mols)}", "delete_atoms group spilled mol yes",
                "group spilled delete", f"fix rigid {'active' if self._moving else 'all'} rigid/small molecule"])
        r._pre = True

    def _append(self, row, mem, edg) -> None:
        """Add a recorded cluster (:meth:`_record`) to the lift's tables and state (not yet committed)."""
        self.rows.append(row)
        self.members.append(mem)
        self.edges.append(edg)
        self.ls["clusters"].append({"row": row})

    def _record_spilled(self) -> None:
        """Record the particles spilled since the last call as clusters of one, in lift order
        (``spilled`` True: the experiment would pick each up as a piece of its own)."""
        for m, sph in self._spilled:
            row, mem, edg = self._record(len(self.ls["clusters"]), np.array([m]), sph[None], np.array([0]), 0, 0, 0.0)
            row.update(_NO_FREEZE, spilled=True)
            self._append(row, mem, edg)
        self._spilled = []

    def _relax(self) -> int:
        """Run until the kinetic energy per particle is below the run's ``settle_ke`` (M g d): the
        particles of a shaken packing are still moving when the shaking stops."""
        r = self.run
        c = r.cfg
        mass = r.layout.template.num_spheres
        every = max(1, int(round(c.settle_check / c.timestep)))
        steps = 0
        n = int(r.lmp.get_natoms()) // mass
        while True:
            self._run(every)
            steps += every
            if r.kinetic_energy() / (n * mass) < c.settle_ke:
                return steps
            if steps * c.timestep > c.settle_max:
                raise DemError(f"the shaken packing did not come to rest within settle_max = {c.settle_max} tau")

    def _gather(self, velocities: bool = False, forces: bool = False):
        """(mol ids (n,), sphere positions (n, m, 3)[, sphere velocities (n, m, 3)[, sphere forces
        (n, m, 3)]]) in template order (``forces`` implies ``velocities``)."""
        return self.run.sphere_array(*(("v", "f") if forces else ("v",) if velocities else ()))

    def _set_hook(self, mol: int, n_left: int, move: bool = True, frozen_mols=()) -> None:
        """Hook particle ``mol``; the others (less ``frozen_mols``) become rigid bodies under gravity."""
        r = self.run
        v = self.cfg.speed * math.sqrt(r.cfg.ring_diameter)
        r.cmds([f"group hook molecule {mol}"])
        self._frozen = np.zeros(0, dtype=np.int64)
        if move:
            # (``set ... mass`` while fix rigid/small holds the hook crashed LAMMPS: unfix first)
            r.cmds(["unfix rigid", f"set group hook mass {self.cfg.hook_mass!r}",
                    "group rest subtract all hook"])
            if len(frozen_mols):
                self._freeze(frozen_mols)
            else:
                r.cmds(["group active union rest"])
            r.cmds(["fix rigid active rigid/small molecule", f"fix hookmove hook move linear 0 0 {v!r}"])
        self._moving = move
        r._pre = True

    def _freeze(self, mols) -> None:
        """Freeze ``mols`` (the rigid fix must be off): zero velocity, out of the rigid-body
        integration and the wall fix (``exclude_frozen_pairs``: their mutual pairs out of the
        neighbour list), each sphere given its body's mass so that a contact with an active body
        has the same effective mass as between two bodies."""
        r = self.run
        self._frozen = np.unique(np.asarray(mols, dtype=np.int64))
        self._frozen_group = True
        m = float(r.layout.template.num_spheres)
        r.cmds([f"group frozen molecule {_ranges(self._frozen)}",
                f"set group frozen mass {m!r} vx 0.0 vy 0.0 vz 0.0 omega 0.0 0.0 0.0",
                "group active subtract rest frozen", "group walled subtract all frozen"])
        if self.cfg.exclude_frozen_pairs:
            r.cmds(["neigh_modify exclude group frozen frozen"])

    def _thaw(self, mols) -> None:
        """Unfreeze ``mols`` during a pull: back into the rigid-body integration (bodies re-made from the
        current atom velocities: zero for these, the integrated ones' own for the rest)."""
        r = self.run
        mols = np.unique(np.asarray(mols, dtype=np.int64))
        self._frozen = np.setdiff1d(self._frozen, mols)
        r.cmds(["unfix rigid", f"group thaw molecule {_ranges(mols)}", "set group thaw mass 1.0",
                "group frozen subtract frozen thaw", "group active union active thaw",
                "group walled union walled thaw", "group thaw delete"])
        if self.cfg.exclude_frozen_pairs:
            r.cmds(["neigh_modify exclude none", "neigh_modify exclude molecule/intra all"])
            if len(self._frozen):
                r.cmds(["neigh_modify exclude group frozen frozen"])
        r.cmds(["fix rigid active rigid/small molecule"])
        r._pre = True

    def _release(self, mols) -> None:
        r = self.run
        if self._moving:
            r.cmds(["unfix hookmove", "unfix rigid"])
            if self._frozen_group:  # (it may be empty by now: all thawed)
                r.cmds(["set group frozen mass 1.0", "group walled union all"])
                if self.cfg.exclude_frozen_pairs:
                    r.cmds(["neigh_modify exclude none", "neigh_modify exclude molecule/intra all"])
                r.cmds(["group frozen delete"])
                self._frozen_group = False
            r.cmds(["group active delete", "group rest delete"])
        else:
            r.cmds(["unfix rigid"])
        self._frozen = np.zeros(0, dtype=np.int64)
        r.cmds([f"group lifted molecule {' '.join(str(int(m)) for m in mols)}",
                "delete_atoms group lifted mol yes", "group lifted delete", "group hook delete"])
        if int(r.lmp.get_natoms()) > 0:
            r.cmds(["fix rigid all rigid/small molecule"])
        r._pre = True

    # ------------------------------------------------------------------ main loop
    def lift(self) -> LiftResult:
        self.folder.mkdir(parents=True, exist_ok=True)
        ls = self._lift_state()
        if ls is None:
            ls = {"t": self.t, "lift": asdict(self.cfg), "clusters": [], "restart": None, "done": False}
            write_json(self.folder / "lift_config.json", {"t": self.t, "lift": asdict(self.cfg),
                                                          "snapshot_restart": self.snap["restart"]})
        else:
            stored = {"mode": "plain", **(ls.get("lift") or {})}
            given = asdict(self.cfg)
            diff = _config_differences(stored, given)
            if diff:
                raise ValueError(f"{self.folder} holds a lift with other parameters ("
                                 + ", ".join(f"{k}: stored {stored.get(k)!r}, given {given.get(k)!r}" for k in diff)
                                 + "); use the same ones to resume (a lift cannot change mode half-way) or remove "
                                   "the folder")
        self.ls = ls
        self.rows = [c["row"] for c in ls["clusters"]]
        self.members, self.edges = [], []
        for name, acc in (("members", self.members), ("edges", self.edges)):
            path = self.folder / f"{name}.parquet"
            if self.rows and path.exists():  # only the clusters the state commits (a kill may leave more)
                df = pd.read_parquet(path)
                acc.append(df[df.cluster < len(self.rows)])
        if not ls["done"]:
            fresh = ls["restart"] is None
            start = (ls.get("pull") or {}).get("restart") or ls["restart"] or self.snap["restart"]
            relax_steps = self._setup(start, relax=fresh and not ls.get("pull"))
            if fresh:
                ls["relax_steps"] = relax_steps
                self._record_spilled()   # (thrown out while settling)
                ls["restart"] = self.run._restart(f"lift_{snapshot_name(self.t)}_relaxed")
                self._commit()
            try:
                self._loop()
            finally:
                self.run.close()
        return self._finish()

    def _loop(self) -> None:
        """Lift cluster after cluster (:meth:`_lift_one`) until no particle is left."""
        ls = self.ls
        self._p = self._pull_constants()
        new = 0
        bar = None
        if self.progress:
            bar = progress_bar(total=len(self.table), initial=sum(c["row"]["size"] for c in ls["clusters"]), desc="lift",
                               unit="particle")
        try:
            while int(self.run.lmp.get_natoms()) > 0:
                row = self._lift_one()
                if bar is not None:
                    bar.update(row["size"])
                new += 1
                if self.stop_after is not None and new >= self.stop_after and not ls["done"]:
                    raise Interrupted(f"stopped after {new} lifted cluster(s) (test hook)")
        finally:
            if bar is not None:
                bar.close()
        ls["done"] = True
        write_json(self.folder / "lift_state.json", ls)

    def _pull_constants(self) -> SimpleNamespace:
        """The pull's constants (run units): ``check`` steps between completion checks; the efficient mode's distances (``dist`` to the hook, ``margin``)
        and speeds.  At rest (may be frozen): no sphere faster than ``rest_speed`` = sqrt(2
        settle_ke), the kinetic energy per unit mass of the settling criterion; moving during a
        pull: a sphere moved more than move_tol since the hook was set, or moves faster than
        ``move_speed``, fast enough to do so within one check."""
        r, cfg = self.run, self.cfg
        tpl = r.layout.template
        v = cfg.speed * math.sqrt(r.cfg.ring_diameter)
        check = max(1, int(round(cfg.check_every / v / r.cfg.timestep)))
        return SimpleNamespace(half=0.5 * tpl.sphere_diameter, sphere_diameter=tpl.sphere_diameter,
                               dist=cfg.freeze_distance * tpl.ring_diameter,
                               margin=cfg.freeze_margin * tpl.ring_diameter,
                               weight=float(tpl.num_spheres),   # M g of one particle (m = g = 1)
                               rest_speed=math.sqrt(2.0 * r.cfg.settle_ke), check=check,
                               move_speed=cfg.move_tol / (check * r.cfg.timestep),
                               ring_diameter=r.cfg.ring_diameter)

    def _lift_one(self) -> dict:
        """Hook the top particle, pull until a cluster is complete (the last particle is taken as
        it is), record it, delete it and commit; returns its row."""
        r, cfg = self.run, self.cfg
        t0 = time.perf_counter()
        state = self._gather(cfg.efficient)
        mols, sph = state[0], state[1]
        hook = int(np.argmax(sph[..., 2].max(axis=1)))
        pull = _Pull(hook_mol=int(mols[hook]))
        resumed = self.ls.get("pull")
        if resumed:   # a pull checkpointed half-way (:meth:`_pull_checkpoint`): the same hook, on from there
            pull = _Pull(hook_mol=int(resumed["hook_mol"]), steps=int(resumed["steps"]),
                         checks=int(resumed["checks"]), wall_s=float(resumed["wall_s"]))
            if pull.hook_mol not in set(mols.tolist()):
                raise DemError(f"lift_state.json resumes a pull of particle mol {pull.hook_mol}, which is not in the "
                               "packing")
            self._set_hook(pull.hook_mol, len(mols))
            # the rise bound: this config's max_rise if it sets one, else the physical bound the pull began with
            # (or, if that pull ran under a max_rise, the physical bound of the hook's starting height now)
            rise = cfg.max_rise
            if rise is None:
                rise = float(resumed["max_rise"])
                if not resumed.get("physical", True):
                    hi = int(np.searchsorted(mols, pull.hook_mol))
                    rise = ((len(mols) + 10) * (self._p.ring_diameter + self._p.sphere_diameter)
                            + float(sph[hi, :, 2].max()) - self.zf)
            mols, sph, lifted, hook_i = self._pull(pull, rise)
        elif len(mols) == 1:
            # the last particle comes up alone; no need to pull it (and LAMMPS must keep a
            # rigid-body fix while pair and wall styles hold a pointer to one)
            lifted, hook_i = np.array([0]), 0
            self._set_hook(pull.hook_mol, 1, move=False)
        else:
            self._start_pull(pull, state, hook)
            rise = cfg.max_rise
            if rise is None:   # the physical bound (LiftConfig.max_rise)
                rise = ((len(mols) + 10) * (self._p.ring_diameter + self._p.sphere_diameter)
                        + float(sph[hook, :, 2].max()) - self.zf)
            mols, sph, lifted, hook_i = self._pull(pull, rise)
        if len(self._frozen) and np.isin(mols[lifted], self._frozen).any():
            raise DemError("a frozen particle ended up in a lifted cluster: the efficient lift's freeze "
                           "margin was too small; lift again with mode='plain' or a larger freeze_distance")
        pull.counts["num_frozen_end"] = len(self._frozen)
        k = len(self.ls["clusters"])
        row, mem, edg = self._record(k, mols, sph, lifted, hook_i, pull.steps,
                                     pull.wall_s + time.perf_counter() - t0)
        row.update(pull.counts, spilled=False)
        self._release(mols[lifted])
        self._append(row, mem, edg)
        self.ls.pop("pull", None)
        self.ls["restart"] = r._restart(f"lift_{snapshot_name(self.t)}_{k:05d}")
        self.ls["done"] = int(r.lmp.get_natoms()) == 0
        self._commit()
        return row

    def _start_pull(self, pull: "_Pull", state, hook: int) -> None:
        """Set the hook on particle ``hook`` of ``state`` (efficient mode: freeze the particles at
        rest, farther than ``dist`` from the hook and ``margin`` from everything not at rest, and
        take the forces on them as frozen: a setup, no time step; while nothing active touches
        them differently they stay exactly these)."""
        p = self._p
        mols, sph = state[0], state[1]
        frozen_mols = ()
        if self.cfg.efficient:
            pull.ref, pull.ref_mols = sph, mols
            restless = moving_particles(sph, sph, state[2], move_tol=self.cfg.move_tol, speed_max=p.rest_speed)
            ok = ~restless & (surface_gaps(sph, [hook], sphere_diameter=p.sphere_diameter) > p.dist)
            if restless.any():
                ok &= surface_gaps(sph, restless, sphere_diameter=p.sphere_diameter) > p.margin
            frozen_mols = mols[ok]
        self._set_hook(pull.hook_mol, len(mols), frozen_mols=frozen_mols)
        pull.counts["num_frozen"] = len(frozen_mols)
        if len(frozen_mols):
            self.run.cmds(["run 0 post no"])
            pull.f_ref = self._gather(forces=True)[3]

    def _pull(self, pull: "_Pull", max_rise: float):
        """Pull the hook, checking every ``check`` steps whether a cluster is complete (and, with
        particles frozen, whether to thaw some: :meth:`_watch_frozen`); returns (mol ids, sphere
        positions, lifted rows, hook row) at completion."""
        p, cfg = self._p, self.cfg
        t_start = time.perf_counter()
        # checkpoints on a grid of the pull's steps (the same wherever the lift is cut; checkpoint_interval)
        every = self.run.checkpoint_every(self.pull_checkpoint_s)
        for _ in range(max(0, int(math.ceil(max_rise / cfg.check_every)) - pull.checks)):
            self._run(p.check)
            self._record_spilled()
            pull.steps += p.check
            pull.checks += 1
            state = self._gather(cfg.efficient, forces=bool(len(self._frozen)))
            mols, sph = state[0], state[1]
            hook_i = int(np.searchsorted(mols, pull.hook_mol))  # mols are sorted
            lifted = lifted_set(sph[..., 2].min(axis=1) - p.half, sph[..., 2].max(axis=1) + p.half, hook_i,
                                gap=cfg.gap, floor=self.zf)
            if lifted is not None:
                return mols, sph, lifted, hook_i
            if len(self._frozen):
                self._watch_frozen(pull, state, hook_i)
            elif not cfg.efficient and checkpoint_due(pull.steps - p.check, pull.steps, every):
                self._pull_checkpoint(pull, max_rise, wall_s=pull.wall_s + time.perf_counter() - t_start)
        if cfg.max_rise is None:
            raise DemError(f"the hooked particle rose {max_rise:.6g} d, more than the length of every particle left "
                           "in a chain, without lifting a complete cluster: something holds the cluster (a fault); "
                           "the completed clusters are kept")
        raise DemError(f"the hooked particle rose max_rise = {cfg.max_rise} d without lifting a complete cluster "
                       "(a large cluster hangs as a long chain: resume with a larger max_rise, `tanglenet dem lift "
                       "--max-rise`, or none; the completed clusters are kept)")

    def _pull_checkpoint(self, pull: "_Pull", max_rise: float, *, wall_s: float) -> None:
        """Commit a pull half-way (plain mode): a restart of this moment (two slots in turn,
        :meth:`DemRun._restart_slot`) and,
        in ``lift_state.json`` under ``pull``, the hook, steps, checks and wall time so far and the
        rise bound; a resumed lift goes on with this pull (:meth:`_lift_one`)."""
        name = f"lift_{snapshot_name(self.t)}_pull"
        rel = self.run._restart_slot(name, (self.ls.get("pull") or {}).get("restart"))
        self.ls["pull"] = {"hook_mol": int(pull.hook_mol), "steps": int(pull.steps), "checks": int(pull.checks),
                           "wall_s": float(wall_s), "max_rise": float(max_rise),
                           "physical": self.cfg.max_rise is None, "restart": rel}
        self._commit()
        self.run._drop_other_slot(name, rel)
        self.run._pre = True

    def _watch_frozen(self, pull: "_Pull", state, hook_i: int) -> None:
        """Unfreeze before anything that moves gets near a frozen particle, and as soon as the force
        on a frozen one changes (something active pushes it): every frozen particle within
        ``margin`` of a moving or triggered one is thawed."""
        p = self._p
        mols, sph, vel, force = state
        frozen = np.isin(mols, self._frozen)
        at = np.searchsorted(pull.ref_mols, mols)   # (a spill may have deleted some since the hook)
        moving = moving_particles(sph, pull.ref[at], vel, move_tol=self.cfg.move_tol, speed_max=p.move_speed)
        moving &= ~frozen
        moving[hook_i] = True
        gaps = surface_gaps(sph, moving, sphere_diameter=p.sphere_diameter)
        push = np.zeros(len(mols))
        change = force[frozen] - pull.f_ref[at][frozen]
        push[frozen] = np.sqrt((change ** 2).sum(-1)).max(axis=1) / p.weight
        trigger = frozen & ((gaps < p.margin) | (push > self.cfg.thaw_force))
        if not trigger.any():
            return
        c = pull.counts
        # a breach: a moving particle touches a frozen one (it may have pushed it)
        c["freeze_breaches"] += int(np.count_nonzero(frozen & (gaps < 0.0)))
        c["thaw_force_max"] = max(c["thaw_force_max"], float(push[trigger].max()))
        near = surface_gaps(sph, moving | trigger, sphere_diameter=p.sphere_diameter)
        self._thaw(mols[frozen & (near < p.margin)])
        c["num_unfreezes"] += 1

    def _commit(self) -> None:
        """Write the tables and then ``lift_state.json`` (the commit point; a restart of the state
        it names is already on disk)."""
        ls = self.ls
        ls["box_growths"] = int(ls.get("box_growths", 0)) + self.box_growths
        self.box_growths = 0
        lo, hi = self.run.lmp.extract_box()[:2]
        ls["box"] = [[float(v) for v in lo], [float(v) for v in hi]]
        if self.rows:
            write_table(self.folder / "members.parquet", pd.concat(self.members, ignore_index=True))
            write_table(self.folder / "edges.parquet", pd.concat(self.edges, ignore_index=True))
            write_table(self.folder / "clusters.csv", pd.DataFrame(self.rows))
        write_json(self.folder / "lift_state.json", ls)

    def _record(self, k, mols, sph, lifted, hook_i, steps, wall):
        tpl = self.run.layout.template
        sub = sph[lifted]
        centres, normals = ring_frames(sub, tpl)
        local_hook = int(np.nonzero(lifted == hook_i)[0][0])
        e = in_container_network(centres, normals, ring_radius=tpl.ring_radius)
        lz, w = cluster_shape(sub, sphere_diameter=tpl.sphere_diameter)
        idx = np.array([self.index_of_mol[int(m)] for m in mols[lifted]], dtype=np.int64)
        row = {"cluster": k, "size": int(len(lifted)), "hook_mol": int(mols[hook_i]), "hook_particle":
               int(self.index_of_mol[int(mols[hook_i])]), "num_links": int(len(e)), "L_z": lz, "W": w,
               "L_z_over_D": lz / tpl.ring_diameter, "hook_eccentricity": hook_eccentricity(len(lifted), e, local_hook),
               "steps": int(steps), "wall_s": float(wall)}
        mem = pd.DataFrame({"cluster": k, "particle": idx, "mol": mols[lifted],
                            "x": centres[:, 0], "y": centres[:, 1], "z": centres[:, 2],
                            "nx": normals[:, 0], "ny": normals[:, 1], "nz": normals[:, 2]})
        edg = pd.DataFrame({"cluster": k, "i": idx[e[:, 0]] if len(e) else np.zeros(0, np.int64),
                            "j": idx[e[:, 1]] if len(e) else np.zeros(0, np.int64)})
        return row, mem, edg

    def _finish(self) -> LiftResult:
        from ..observables import cluster_summary

        ls, rows = self.ls, self.rows
        n = len(self.table)
        sizes = [int(r["size"]) for r in rows]
        clusters = pd.DataFrame(rows)
        if not ls["done"]:
            raise DemError("the lift did not finish")
        if sum(sizes) != n:
            raise DemError(f"lifted cluster sizes sum to {sum(sizes)}, not to N = {n}")
        links = int(sum(int(r["num_links"]) for r in rows))
        s = cluster_summary(sizes, n, links)
        summary = {"t": self.t, "n": n, "cluster_sizes": sizes, "S1": s.S1, "S2": s.S2, "chi": s.chi,
                   "mean_degree": s.mean_degree, "num_links": links, "num_clusters": len(sizes),
                   "in_container": {k: self.snap["row"][k] for k in ("S1", "chi", "mean_degree")},
                   "lift": asdict(self.cfg), "wall_s": float(clusters["wall_s"].sum()) if len(clusters) else 0.0,
                   "steps": int(clusters["steps"].sum()) if len(clusters) else 0}
        for key in ("num_frozen", "num_unfreezes", "freeze_breaches"):
            summary[key] = int(clusters[key].fillna(0).sum()) if key in clusters else 0
        spilled = clusters["spilled"].fillna(False).astype(bool) if "spilled" in clusters else pd.Series([], dtype=bool)
        summary["num_spilled"] = int(spilled.sum())
        summary["thaw_force_max"] = (float(clusters["thaw_force_max"].fillna(0).max())
                                     if "thaw_force_max" in clusters and len(clusters) else 0.0)
        write_json(self.folder / "summary.json", summary)
        return LiftResult(out=self.folder, clusters=clusters, summary=summary)


def lift_clusters(out, *, t: float | None = None, config: LiftConfig | None = None, progress: bool = True,
                  stop_after: int | None = None, threads: int | None = None) -> LiftResult:
    """Lift the clusters of the shaken run in ``out`` from its snapshot at ``t`` seconds (default the
    last), one by one, until no particle is left; resumes a killed lift after its last completed
    cluster.  ``stop_after`` (tests) raises after that many new clusters.  ``threads`` (> 1: the
    OPENMP styles on that many threads; 1: none; None: as the run was made) changes the speed, not
    the physics (another thread count is another trajectory at round-off level)."""
    job = _Lift(out, t, config or LiftConfig(), progress, stop_after)
    if threads is not None:
        job.run.cfg = job.run.cfg.replace(accelerator="omp" if threads > 1 else None, threads=int(threads))
    try:   # one writer per run folder: a second lift (or a run) of the same folder stops here
        with folder_lock(job.out):
            return job.lift()
    except FolderBusy as exc:
        raise DemError(str(exc)) from None


def lift_progress(out, *, t: float | None = None) -> dict:
    """How far the lift of run ``out`` from its snapshot at ``t`` (default the last lifted) has come,
    read from its files alone (no LAMMPS; safe while the lift runs): ``n`` particles,
    ``clusters`` and ``particles_lifted`` so far, ``largest`` cluster, ``steps`` and ``wall_s``
    summed over the completed pulls, ``done``; and, when a pull was committed half-way (``pull``):
    its hook, steps, wall time, ``rise`` so far (d: completion checks x ``check_every``) and, from
    its bodies table, ``hook_z`` (the hooked particle's centre of mass), ``hanging`` (particles
    rising at more than half the hook's speed: the chain pulled up with it), ``hanging_bottom``
    (the lowest of their centres) and ``rest_top`` (the highest centre of the particles not
    rising, v_z <= 0.1 of the hook's: the packing's top, or a particle of the hanging chain that
    is still for a moment, so it jumps).  Measured state only: no forecast of what is left.
    ``DemError`` when there is no such lift."""
    out = Path(out)
    folders = sorted(out.glob("lift_t*/lift_state.json"))
    if t is None:
        if not folders:
            raise DemError(f"{out} holds no lift (no lift_t*/lift_state.json)")
        path = max(folders, key=lambda p: float(p.parent.name[len("lift_t"):]))
    else:
        path = out / f"lift_{snapshot_name(float(t))}" / "lift_state.json"
        if not path.exists():
            have = ", ".join(p.parent.name for p in folders) or "none"
            raise DemError(f"no lift at t = {t} s in {out} (lifts: {have})")
    try:
        ls = read_json(path)
    except ValueError as exc:
        raise DemError(f"{path} is corrupted ({exc})") from exc
    n = len(pd.read_parquet(out / "snapshots" / f"{snapshot_name(float(ls['t']))}.parquet", columns=["particle"]))
    rows = [c["row"] for c in ls["clusters"]]
    sizes = [int(r["size"]) for r in rows]
    res = {"run": str(out), "t": float(ls["t"]), "mode": ls["lift"]["mode"], "n": n, "clusters": len(rows),
           "particles_lifted": int(sum(sizes)), "largest": max(sizes, default=0),
           "steps": int(sum(int(r["steps"]) for r in rows)), "wall_s": float(sum(float(r["wall_s"]) for r in rows)),
           "done": bool(ls["done"]), "pull": None}
    pull = ls.get("pull")
    if pull and not ls["done"]:
        p = {k: pull[k] for k in ("hook_mol", "steps", "wall_s")}
        p["rise"] = float(pull["checks"]) * float(ls["lift"]["check_every"])
        bodies = bodies_path(out / pull["restart"])
        if bodies.exists():
            df, _ = read_bodies(bodies)
            hook = df[df["mol"] == int(pull["hook_mol"])]
            if len(hook):
                vz, z = df["v_z"].to_numpy(), df["com_z"].to_numpy()
                v_hook = float(hook["v_z"].iloc[0])
                hanging = vz > 0.5 * v_hook
                rest = vz <= 0.1 * v_hook
                p |= {"hook_z": float(hook["com_z"].iloc[0]), "hanging": int(hanging.sum()),
                      "hanging_bottom": float(z[hanging].min()),
                      "rest_top": float(z[rest].max()) if rest.any() else None}
        res["pull"] = p
    return res
