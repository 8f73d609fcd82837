r"""Parameters of a DEM run, their defaults (from the paper) and the unit system.

Units (LAMMPS ``units lj``): length d (the sphere diameter, 1 mm), mass m (one sphere), and
acceleration g, so the time unit is :math:`\tau = \sqrt{d/g} = \sqrt{10^{-3}/9.81}\,\mathrm{s}
= 10.096\,\mathrm{ms}` and one second is 99.05 tau.

Shaking.  The container moves as :math:`z(t) = A \sin(2\pi f t)` with the paper's amplitude
:math:`A = 0.172 D = 1.514\,\mathrm{mm}` and :math:`f = 20` Hz.  Its peak acceleration is then
:math:`A (2\pi f)^2 = 23.9\,\mathrm{m\,s^{-2}} = 2.44\,g`, which the paper rounds to 2.5 g
(exactly 2.5 g at 20 Hz would need A = 0.176 D, at A = 0.172 D it would need 20.2 Hz): the three
numbers agree to 2.5 %.  We drive with A and f (both primary in the experiment) and record the
resulting peak acceleration; giving ``peak_acceleration`` instead of ``frequency`` derives f.

Contacts: a Hookean normal spring :math:`k_n`, viscous normal damping set by a normal
coefficient of restitution e, a tangential spring with history :math:`k_t` and Coulomb friction
:math:`\mu` (0.4, particle-particle and particle-wall, as in the paper).  Two LAMMPS
implementations of this one law (``contact_style``):

* ``"granular"`` (default): the generic ``pair_style granular`` with ``hooke k_n e tangential
  linear_history k_t x_t mu damping coeff_restitution`` (the first wave's input), and the same in
  ``fix wall/gran/region``.
* ``"hooke/history"``: ``pair_style gran/hooke/history`` and ``fix wall/gran/region
  hooke/history``, the specialised kernels (an OPENMP variant exists, ~20 % faster pair forces,
  ~5 % of a step).  They take damping *rates* :math:`\gamma_n` (force =
  :math:`m_\mathrm{eff}\gamma_n v_n`); we set
  :math:`\gamma_n = 2|\ln e| / \sqrt{\pi^2 + \ln^2 e}\,\sqrt{k_n / m_\mathrm{eff}}` with the
  effective mass of two rigid C-particles, :math:`m_\mathrm{eff} = M/2` (pair) and :math:`M`
  (wall), M the particle's mass, and :math:`\gamma_t = x_t \gamma_n`.  Every C-particle has the
  same mass, so this is exactly ``"granular"``'s damping (tests/test_dem_contact.py: the same
  collisions to 1e-9); only a contact with the lift's hook (a moving group outside the rigid fix,
  mass 10^4 per sphere, so m_eff ~ M) is damped sqrt 2 more strongly (e ~ 0.37 there instead of
  0.5).  Not the default: LAMMPS keeps its contact history in a fix whose ID carries the pair's
  instance count in the process (``NEIGH_HISTORY_HH<k>``), so a restart read in a process that
  has made another instance before (every lift, every resume in Python) drops the friction
  history ("Unused restart file peratom fix info"): a resumed run is not the same trajectory.

Stiffness and time step: :math:`k_n = 2\times10^5\,mg/d`, :math:`\Delta t = 5\times10^{-4}\tau`
(the contact time :math:`t_c = \pi\sqrt{m/(2k_n)} = 5\times10^{-3}\tau` resolved by 10 steps).
Softer springs with larger steps (2e4 with 1.5e-3, 5e4 with 1e-3: 3x and 2x fewer steps) were
measured against it at N = 500 (docs/dem.md, "Speed") and change the packing (heights, <k>):
they are options (``stiffness``, ``timestep``), not the default.

Pour: ``pour_method = "sequential"`` (default) draws isotropic orientations (uniform on SO(3));
the first wave's ``"lammps"`` (``create_atoms random``) draws a random axis and a *uniform*
rotation angle, which is not uniform on SO(3): its ring normals lean towards the vertical
(<|n_z|> = 0.596 +- 0.008 measured for 1500 particles, isotropic 0.5) and it is O(N^2).
``DemConfig.first_wave()`` is the first wave's input.
"""

from __future__ import annotations

import dataclasses
import json
import math
from dataclasses import dataclass
from pathlib import Path

from ..observables import _parse_names
from .particles import default_num_spheres

__all__ = ["DemConfig", "TIME_UNIT_S", "G_SI", "D_SI", "load_config", "CONTACT_STYLES", "ACCELERATORS",
           "SPEED_ONLY", "LEGACY_PARAMS", "stored_config", "replica_configs", "replica_folder",
           "REFERENCE_ATOM_STEPS_PER_S", "checkpoint_interval", "checkpoint_due"]

CONTACT_STYLES = ("hooke/history", "granular")
ACCELERATORS = (None, "omp")
POUR_METHODS = ("sequential", "lammps")
#: parameters that change speed (and round-off), not the physics: a run may resume with others
SPEED_ONLY = ("accelerator", "threads", "checkpoint_s", "chunk")

#: one core's rate on the default DEM input, atom-steps per second (benchmarks/results/dem_quiet.json,
#: session 8: 7.5e6 at N = 500, 6.7e6 at N = 4000); turns ``checkpoint_s`` into a step interval
REFERENCE_ATOM_STEPS_PER_S = 7.0e6


def checkpoint_interval(checkpoint_s: float, natoms: int) -> int:
    """Time steps between checkpoint restarts of a run (or a lift's pull) of ``natoms`` spheres: the
    steps one core runs in ``checkpoint_s`` seconds at :data:`REFERENCE_ATOM_STEPS_PER_S`.

    A checkpoint sets the run up again after its restart (as a run resumed from that restart is set
    up), which changes the trajectory at round-off level, and a granular packing is chaotic.  So
    checkpoints lie on a grid of steps fixed by the run's size and ``checkpoint_s`` alone, never by
    the wall clock: a run is the same trajectory on a fast machine and a loaded one, and wherever it
    is cut and resumed.  (Until session 17 they were taken every ``checkpoint_s`` of wall time, so a
    run whose stage outlasted that interval could not be made again from its manifest.)

    >>> checkpoint_interval(600.0, 36400)   # N = 1400, 26 spheres a particle
    115385
    >>> checkpoint_interval(1e-9, 36400)    # (tests) every chance
    1
    """
    return max(1, int(round(float(checkpoint_s) * REFERENCE_ATOM_STEPS_PER_S / max(1, int(natoms)))))


def checkpoint_due(before: int, after: int, every: int) -> bool:
    """Whether steps ``before`` -> ``after`` cross a multiple of ``every`` (:func:`checkpoint_interval`)."""
    return after // every > before // every

G_SI = 9.81          #: m s^-2
D_SI = 1e-3          #: sphere diameter d in metres
TIME_UNIT_S = math.sqrt(D_SI / G_SI)  #: tau in seconds


@dataclass(frozen=True)
class DemConfig:
    """Everything that defines a DEM run (all lengths in d, times in tau unless named ``*_s``).

    Parameters are grouped: particle, container, pour/settle, shaking, contact, numerics,
    outputs.  ``times`` are the snapshot times in seconds of shaking (0 = the settled packing).
    """

    # particle
    theta: float = 72.0
    num_spheres: int | None = None
    ring_diameter: float = 8.8
    n: int = 500
    # container (the experiment's 3.4 cm bottom hole, closed)
    bottom_diameter: float = 34.0
    half_angle: float = 30.0
    container_height: float | None = None
    bulk_packing_fraction: float = 0.15   # estimate used to size the container and to reject N
    # pour: cylinder of diameter 9 D, height from N at volume fraction 0.05 (22 D for N ~ 3500)
    pour_volume_fraction: float = 0.05
    pour_diameter_D: float = 9.0
    pour_gap: float = 1.0                 # gap between container top and pour cylinder bottom (d)
    pour_method: str = "sequential"       # "sequential" (numpy, O(N)) or "lammps" (create_atoms random)
    settle_ke: float = 1e-4               # settled when KE per particle < settle_ke * (M g d)
    settle_check: float = 1.0             # tau between KE checks
    settle_max: float = 400.0             # tau; give up (error) after this
    # shaking
    amplitude_D: float = 0.172
    frequency_hz: float | None = 20.0
    peak_acceleration: float | None = None   # in g; derives frequency if frequency_hz is None
    times: tuple[float, ...] = (0.0, 1.0, 2.0, 4.0, 8.0)
    # contact model
    contact_style: str = "granular"       # or "hooke/history" (same law, specialised kernel)
    stiffness: float = 2.0e5              # k_n in m g / d
    tangential_stiffness_ratio: float = 2.0 / 7.0
    tangential_damping_ratio: float = 1.0  # x_gamma,t
    restitution: float = 0.5
    friction: float = 0.4
    wall_friction: float = 0.4
    # numerics
    timestep: float = 5.0e-4              # tau
    skin: float = 0.4
    chunk: int = 2000                     # steps between progress updates
    max_overlap: float = 0.01             # refuse k_n whose estimated mean static overlap exceeds this (d)
    # speed only (not physics; a different thread count is another trajectory at round-off level)
    accelerator: str | None = None        # None or "omp" (the OPENMP package's styles)
    threads: int = 1                      # OpenMP threads per process (with accelerator "omp")
    checkpoint_s: float = 600.0           # checkpoint restarts every this many s of one core (checkpoint_interval)
    # outputs
    seed: int | None = None
    spawn_key: tuple[int, ...] = ()
    sphere_positions: bool = False
    dump: bool = True
    observables: str | None = "all"

    # ------------------------------------------------------------------ derived values
    @property
    def amplitude(self) -> float:
        """A in d."""
        return self.amplitude_D * self.ring_diameter

    @property
    def frequency(self) -> float:
        """f in Hz (given, or from the peak acceleration)."""
        if self.frequency_hz is not None:
            return float(self.frequency_hz)
        a_si = self.peak_acceleration * G_SI
        return math.sqrt(a_si / (self.amplitude * D_SI)) / (2 * math.pi)

    @property
    def angular_frequency(self) -> float:
        """omega in 1/tau."""
        return 2 * math.pi * self.frequency * TIME_UNIT_S

    @property
    def peak_acceleration_g(self) -> float:
        """A omega^2 in units of g."""
        return self.amplitude * self.angular_frequency ** 2

    @property
    def contact_time(self) -> float:
        """pi sqrt(m_eff / k_n) with m_eff = m/2 (two single spheres: the shortest contact), tau."""
        return math.pi * math.sqrt(0.5 / self.stiffness)

    def static_overlap_estimate(self, depth: float) -> float:
        """Estimated mean contact overlap (d) of a settled packing in a funnel ``depth`` d deep.

        Mean contact force ~ 0.5 M g (depth / D), M the particle's mass, divided by k_n: an
        empirical scale calibrated on the settled N = 500 packings of docs/dem.md (funnel 39 d
        deep; measured mean overlaps 2.9e-4 d at k_n = 2e5 and 2.4e-3 d at 2e4 m g/d, mean forces
        48-58 m g; the estimate gives 2.9e-4 and 2.9e-3).  The largest overlaps are ~15 times the
        mean (force chains, wedged interlocked rings): 0.003 d and 0.04 d there.
        """
        m = self.num_spheres if self.num_spheres is not None else _default_spheres(self.theta, self.ring_diameter)
        return 0.5 * m * max(depth, 1.0) / self.ring_diameter / self.stiffness

    @classmethod
    def first_wave(cls, **changes) -> "DemConfig":
        """The first wave's input: ``pair_style granular``, k_n = 2e5 m g/d, dt = 5e-4 tau, pour by
        ``create_atoms random`` (anisotropic orientations, O(N^2))."""
        return cls(**{"contact_style": "granular", "stiffness": 2.0e5, "timestep": 5.0e-4, "pour_method": "lammps",
                      **changes})

    def steps_for(self, seconds: float) -> int:
        return int(round(seconds / TIME_UNIT_S / self.timestep))

    # ------------------------------------------------------------------ validation / io
    def __post_init__(self):
        def bad(name, why):
            raise ValueError(f"DEM parameter {name} = {getattr(self, name)!r}: {why}")


        _check_types(self)
        object.__setattr__(self, "times", tuple(sorted(float(t) for t in self.times)))
        object.__setattr__(self, "spawn_key", tuple(int(k) for k in self.spawn_key))
        if not (isinstance(self.theta, (int, float)) and math.isfinite(self.theta) and 0 < self.theta < 180):
            bad("theta", "the opening angle must be in (0, 180) degrees")
        if int(self.n) != self.n or self.n < 1:
            bad("n", "must be a positive integer")
        object.__setattr__(self, "n", int(self.n))
        for name in ("ring_diameter", "bottom_diameter", "stiffness", "timestep", "pour_diameter_D",
                     "settle_check", "settle_max", "settle_ke", "amplitude_D", "skin"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                bad(name, "must be finite and > 0")
        if not (0 < self.pour_volume_fraction < 0.3):
            bad("pour_volume_fraction", "must be in (0, 0.3)")
        if not (0 < self.bulk_packing_fraction < 0.74):
            bad("bulk_packing_fraction", "must be in (0, 0.74)")
        if not (0 < self.restitution <= 1):
            bad("restitution", "must be in (0, 1]")
        for name in ("friction", "wall_friction", "tangential_stiffness_ratio", "tangential_damping_ratio"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0):
                bad(name, "must be >= 0")
        if (self.frequency_hz is None) == (self.peak_acceleration is None):
            raise ValueError("give exactly one of frequency_hz and peak_acceleration (the other follows from "
                             "the amplitude)")
        if self.frequency_hz is not None and not (math.isfinite(self.frequency_hz) and self.frequency_hz > 0):
            bad("frequency_hz", "must be > 0")
        if self.peak_acceleration is not None and not (math.isfinite(self.peak_acceleration)
                                                       and self.peak_acceleration > 0):
            bad("peak_acceleration", "must be > 0 (in g)")
        if not self.times:
            bad("times", "give at least one snapshot time")
        if any(not math.isfinite(t) or t < 0 for t in self.times):
            bad("times", "snapshot times must be >= 0 seconds")
        if int(self.chunk) != self.chunk or self.chunk < 1:
            bad("chunk", "must be a positive integer")
        if self.container_height is not None and not (self.container_height > 0):
            bad("container_height", "must be > 0")
        if not (0 <= self.half_angle < 80):
            bad("half_angle", "must be in [0, 80) degrees")
        if self.contact_style not in CONTACT_STYLES:
            bad("contact_style", f"unknown; choose one of {', '.join(CONTACT_STYLES)}")
        # the time step must resolve a contact: t_c = pi sqrt(m_eff / k_n) with m_eff >= m/2
        t_contact = self.contact_time
        if self.timestep > t_contact / 5:
            bad("timestep", f"too large for the contact time pi sqrt(m/(2 k_n)) = {t_contact:.2e} tau "
                            f"(need <= t_c/5 = {t_contact / 5:.2e} tau)")
        if self.pour_method not in POUR_METHODS:
            bad("pour_method", f"unknown; choose one of {', '.join(POUR_METHODS)}")
        if self.accelerator not in ACCELERATORS:
            bad("accelerator", f"unknown; choose one of {', '.join(repr(a) for a in ACCELERATORS)}")
        if isinstance(self.threads, bool) or int(self.threads) != self.threads or self.threads < 1:
            bad("threads", "must be a positive integer")
        object.__setattr__(self, "threads", int(self.threads))
        if self.threads > 1 and self.accelerator != "omp":
            bad("threads", "more than one thread needs accelerator = 'omp'")
        if not (isinstance(self.max_overlap, (int, float)) and 0 < self.max_overlap <= 0.1):
            bad("max_overlap", "must be in (0, 0.1] d")
        if not (isinstance(self.checkpoint_s, (int, float)) and self.checkpoint_s > 0):
            bad("checkpoint_s", "must be > 0 seconds")
        if self.observables is not None and not isinstance(self.observables, str):
            bad("observables", "must be a string ('all' or a comma list) or None")
        if self.observables:  # an unknown name is refused now, not found after hours of shaking
            try:
                _parse_names(self.observables)
            except ValueError as exc:
                bad("observables", str(exc))

    def to_dict(self) -> dict:
        d = dataclasses.asdict(self)
        d["times"] = list(self.times)
        d["spawn_key"] = list(self.spawn_key)
        return d

    def derived(self) -> dict:
        """Derived numbers that go in the manifest next to the parameters."""
        return {
            "units": {"length": "d = 1 mm", "mass": "m = one sphere", "acceleration": "g = 9.81 m/s^2",
                      "time_unit_s": TIME_UNIT_S, "tau_per_second": 1.0 / TIME_UNIT_S},
            "amplitude_d": self.amplitude, "frequency_hz": self.frequency,
            "angular_frequency_per_tau": self.angular_frequency, "peak_acceleration_g": self.peak_acceleration_g,
            "stiffness_normal": self.stiffness, "stiffness_tangential": self.stiffness * self.tangential_stiffness_ratio,
            "restitution": self.restitution, "friction_particle": self.friction, "friction_wall": self.wall_friction,
            "contact_style": self.contact_style, "contact_time_tau": self.contact_time,
            "steps_per_contact": self.contact_time / self.timestep,
            "timestep_tau": self.timestep, "timestep_s": self.timestep * TIME_UNIT_S,
            "steps_per_second": 1.0 / (TIME_UNIT_S * self.timestep),
        }

    def replace(self, **changes) -> "DemConfig":
        return dataclasses.replace(self, **changes)

    @classmethod
    def from_dict(cls, data: dict) -> "DemConfig":
        names = {f.name for f in dataclasses.fields(cls)}
        unknown = sorted(set(data) - names)
        if unknown:
            raise ValueError(f"unknown DEM parameter(s): {', '.join(unknown)}; known: {', '.join(sorted(names))}")
        data = dict(data)
        for name in ("times", "spawn_key"):
            if isinstance(data.get(name), list):
                data[name] = tuple(data[name])
        return cls(**data)


def _is_number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _check_types(cfg: "DemConfig") -> None:
    """Every parameter has the type its field declares (a config file may hold "10" for 10): a
    ``ValueError`` naming the parameter, before any value is used."""
    for f in dataclasses.fields(cfg):
        v = getattr(cfg, f.name)
        kind = str(f.type)
        if v is None and "None" in kind:
            continue
        if kind.startswith("tuple"):
            ok = isinstance(v, (tuple, list)) and all(_is_number(x) for x in v)
            want = "a list of numbers"
        elif kind.startswith("float"):
            ok, want = _is_number(v), "a number"
        elif kind.startswith("int"):
            ok = _is_number(v) and float(v).is_integer()
            want = "an integer"
        elif kind.startswith("bool"):
            ok, want = isinstance(v, bool), "true or false"
        elif kind.startswith("str"):
            ok, want = isinstance(v, str), "a string"
        else:  # pragma: no cover - a field of another type
            continue
        if not ok:
            raise ValueError(f"DEM parameter {f.name} = {v!r}: must be {want}"
                             + (" or null" if "None" in kind else ""))


#: what a run folder made before these parameters existed was made with (its manifest lacks them)
LEGACY_PARAMS = {"contact_style": "granular", "max_overlap": 0.01, "pour_method": "lammps"}


def replica_folder(theta: float, replica: int) -> str:
    """The folder name of one run of a batch: ``theta<theta:g>_r<replica>`` (e.g. ``theta20_r0``).

    Parameters
    ----------
    theta : float
        Opening angle in degrees.
    replica : int
        Replica index.

    Returns
    -------
    str

    Examples
    --------
    >>> replica_folder(20.0, 0), replica_folder(112.5, 3)
    ('theta20_r0', 'theta112.5_r3')
    """
    return f"theta{theta:g}_r{int(replica)}"


def replica_configs(base: dict, thetas, *, n: int, times, seed: int, replicas: int = 1,
                    spawn_keys: bool = True) -> list[tuple[DemConfig, str]]:
    """The theta x replica runs of a batch: one validated :class:`DemConfig` per (angle, replica).

    The one place where a batch's runs get their seeds: every run has the root entropy ``seed``
    and, with ``spawn_keys``, the spawn key (theta index, replica) (``tanglenet dem run --theta
    20,112 --replicas R`` and the DEM stage of ``tanglenet reproduce``, which uses replica 0).

    Parameters
    ----------
    base : dict
        Any other DemConfig parameters (``theta``, ``n``, ``times`` and ``seed`` in it are
        overridden, and ``spawn_key`` with ``spawn_keys``).
    thetas : sequence of float
        Opening angles in degrees, in (0, 180); the theta index of the spawn key is the position here.
    n : int
        Number of C-particles N of every run.
    times : sequence of float
        Snapshot times in seconds of shaking.
    seed : int
        Root ``SeedSequence`` entropy of every run.
    replicas : int
        Replicas per angle (>= 1).
    spawn_keys : bool
        Give each run the spawn key (theta index, replica); False (a single run, ``tanglenet dem
        run`` with one angle and one replica) keeps the spawn key of ``base`` (default empty).

    Returns
    -------
    list of (DemConfig, str)
        Theta-major, then replica: each run's config and its folder name (:func:`replica_folder`).

    Raises
    ------
    ValueError
        For ``replicas < 1`` or a parameter DemConfig refuses (before any run starts).

    Examples
    --------
    >>> runs = replica_configs({}, [20.0, 112.0], n=50, times=[0.0, 0.5], seed=7, replicas=2)
    >>> [(c.theta, c.spawn_key, name) for c, name in runs]  # doctest: +NORMALIZE_WHITESPACE
    [(20.0, (0, 0), 'theta20_r0'), (20.0, (0, 1), 'theta20_r1'),
     (112.0, (1, 0), 'theta112_r0'), (112.0, (1, 1), 'theta112_r1')]
    """
    if isinstance(replicas, bool) or int(replicas) != replicas or replicas < 1:
        raise ValueError(f"replicas must be >= 1, got {replicas!r}")
    out = []
    for p, theta in enumerate(thetas):
        for r in range(int(replicas)):
            d = dict(base, theta=theta, n=n, times=times, seed=seed)
            if spawn_keys:
                d["spawn_key"] = [p, r]
            cfg = DemConfig.from_dict(d)  # validates before anything starts
            out.append((cfg, replica_folder(cfg.theta, r)))
    return out


def _default_spheres(theta: float, ring_diameter: float) -> int:
    return default_num_spheres(theta, ring_diameter=ring_diameter)


def stored_config(params: dict) -> DemConfig:
    """The DemConfig of a stored run's manifest ``params`` (parameters added since it was made take
    the values it was made with, :data:`LEGACY_PARAMS`, not today's defaults)."""
    return DemConfig.from_dict({**LEGACY_PARAMS, **params})


def load_config(path) -> dict:
    """Parameters from a JSON (or, if ``tomllib`` parses it, TOML) file, as a dict."""
    path = Path(path)
    if not path.exists():
        raise ValueError(f"config file not found: {path}")
    if not path.is_file():
        raise ValueError(f"config {path} is not a file")
    try:
        text = path.read_text(encoding="utf-8")
    except UnicodeDecodeError as exc:
        raise ValueError(f"{path}: not a text file (not UTF-8)") from exc
    if path.suffix == ".toml":
        import tomllib

        try:
            return tomllib.loads(text)
        except tomllib.TOMLDecodeError as exc:
            raise ValueError(f"{path}: not valid TOML ({exc})") from exc
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise ValueError(f"{path}: not valid JSON ({exc})") from exc
    if not isinstance(data, dict):
        raise ValueError(f"{path}: the config must be a JSON object")
    return data

