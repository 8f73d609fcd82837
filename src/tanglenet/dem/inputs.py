r"""LAMMPS input for the C-particle DEM, as lists of command strings (no LAMMPS needed here).

Model (units ``lj`` with d = m = g = 1, see :mod:`tanglenet.dem.config`):

* spheres of diameter d and mass m, ``atom_style sphere`` with a molecule ID per C-particle
  (``fix property/atom mol``); the atom *type* is the sphere's index along the chain (1..m), so a
  sphere's place in its template survives restarts, MPI and re-ordering;
* each C-particle a rigid body, ``fix rigid/small molecule`` (NVE), spheres of one body excluded
  from each other (``neigh_modify exclude molecule/intra all``);
* contacts ``pair_style granular``: ``hooke k_n e tangential linear_history k_t x_t mu damping
  coeff_restitution`` (the effective mass of a contact is that of the rigid bodies);
* the funnel ``region cone ... open 2`` (closed floor, open top) with ``fix wall/gran/region``
  using the same contact law with the wall friction; it moves as
  :math:`z(t) = A \sin(\omega\,(s - s_0)\,\Delta t)` for steps :math:`s \ge s_0` (``v_zw``), so a
  restart at any step reproduces the phase;
* gravity ``fix gravity 1.0 vector 0 0 -1``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .config import DemConfig
from .container import Funnel, build_funnel
from .particles import CParticle, build_c_particle

__all__ = ["Layout", "build_layout", "molecule_file_text", "setup_commands", "pour_commands", "contact_commands",
           "wall_fix_args", "damping_rate", "accelerator_commands", "particle_mass", "sequential_pour",
           "placement_commands", "check_stiffness",
           "interaction_commands", "resume_commands", "shake_start_commands", "near_wall_commands", "NEVER",
           "lammps_path", "LAMMPS_UNSAFE"]

NEVER = 10 ** 15  #: the shaking start step before shaking starts

#: Characters of a file name that LAMMPS would read as syntax even inside the double quotes that
#: :func:`lammps_path` puts around every path: the quote itself, and in the file names of
#: write_restart/read_restart/write_dump ``*`` (the time step) and ``%`` (one file per processor).
#: Everything else (spaces, ``#``, ``$``, ``'``) is safe between double quotes.
LAMMPS_UNSAFE = ('"', "*", "%")


def lammps_path(path) -> str:
    """``path`` as one LAMMPS argument: in double quotes, so that spaces, ``#`` (a comment) and
    ``$`` (a variable) are read literally.  A path LAMMPS cannot take literally
    (:data:`LAMMPS_UNSAFE`, or a control character such as a newline) is refused with a
    ``ValueError`` naming it."""
    text = str(path)
    bad = sorted({c for c in text if c in LAMMPS_UNSAFE or ord(c) < 32 or ord(c) == 127})
    if bad:
        raise ValueError(f"the path {text!r} contains {', '.join(repr(c) for c in bad)}, which LAMMPS would "
                         "read as part of its input syntax; use a folder name without them")
    return f'"{text}"'


@dataclass(frozen=True)
class Layout:
    """Geometry of one run: template, funnel, pour cylinder and simulation box (d units)."""

    template: CParticle
    funnel: Funnel
    pour_radius: float
    pour_zlo: float
    pour_zhi: float
    box_lo: tuple[float, float, float]
    box_hi: tuple[float, float, float]
    insert_radius: float      # the molecule centres go in a cylinder this much narrower/shorter
    insert_zlo: float
    insert_zhi: float
    com_radius: float          # max distance of a sphere centre from the body's centre of mass

    def to_dict(self) -> dict:
        return {"container": self.funnel.to_dict(), "pour_diameter": 2 * self.pour_radius,
                "pour_zlo": self.pour_zlo, "pour_zhi": self.pour_zhi, "pour_height": self.pour_zhi - self.pour_zlo,
                "box_lo": list(self.box_lo), "box_hi": list(self.box_hi),
                "num_spheres": self.template.num_spheres, "sphere_volume": self.template.sphere_volume,
                "neighbour_distance": self.template.neighbour_distance}


def build_layout(cfg: DemConfig) -> Layout:
    """The container and pour cylinder for ``cfg.n`` particles (raises if they do not fit)."""
    tpl = build_c_particle(cfg.theta, cfg.num_spheres, ring_diameter=cfg.ring_diameter)
    big_d = cfg.ring_diameter
    v_particles = cfg.n * tpl.sphere_volume
    pour_radius = 0.5 * cfg.pour_diameter_D * big_d
    funnel = build_funnel(bottom_diameter=cfg.bottom_diameter, half_angle=cfg.half_angle,
                          height=cfg.container_height, min_top_diameter=2 * pour_radius,
                          fill_volume=v_particles / cfg.bulk_packing_fraction, min_height=2.0 * big_d)
    com = tpl.centre_of_mass
    com_radius = float(np.max(np.linalg.norm(tpl.positions - com, axis=1)))
    reach = com_radius + 0.5 * tpl.sphere_diameter
    if pour_radius <= reach + 0.5:
        raise ValueError(f"the pour cylinder (diameter {2 * pour_radius:.1f} d) is too narrow for a C-particle "
                         f"(reach {reach:.1f} d from its centre of mass)")
    # height of the pour cylinder: N particles at the requested volume fraction (the paper's
    # 22 D at diameter 9 D holds N ~ 3500 of theta = 20 deg at 0.05)
    height = v_particles / (cfg.pour_volume_fraction * math.pi * pour_radius ** 2)
    height = max(height, 2 * reach + 1.0)
    # the centres are seeded in the full height of the cylinder, starting one reach above the
    # container top so no particle starts inside the funnel wall, and one reach inside its side
    zlo = funnel.height + cfg.pour_gap + reach
    zhi = zlo + height
    half = max(funnel.top_radius, pour_radius) + 2.0 * tpl.ring_diameter
    amp = cfg.amplitude
    box_lo = (-half, -half, -amp - 2.0 * tpl.ring_diameter)
    # room above for lifting (a lifted cluster may hang as long as the packing is high)
    # (a box cannot grow after a restart; lifted chains of C-particles were seen 5 D long)
    box_hi = (half, half, max(zhi + reach, 3.0 * funnel.height, funnel.height + 12.0 * big_d)
              + 2.0 * tpl.ring_diameter)
    return Layout(template=tpl, funnel=funnel, pour_radius=pour_radius, pour_zlo=zlo, pour_zhi=zhi,
                  box_lo=box_lo, box_hi=box_hi, insert_radius=pour_radius - reach,
                  insert_zlo=zlo, insert_zhi=zhi, com_radius=com_radius)


def check_stiffness(cfg: DemConfig, layout: Layout) -> float:
    """The estimated mean static overlap (d) of a packing in this funnel
    (:meth:`DemConfig.static_overlap_estimate`); ValueError naming the stiffness, the overlap and
    the stiffness that would do if it exceeds ``cfg.max_overlap``."""
    depth = layout.funnel.height
    overlap = cfg.static_overlap_estimate(depth)
    if overlap > cfg.max_overlap:
        raise ValueError(f"DEM parameter stiffness = {cfg.stiffness!r}: the estimated mean static overlap of "
                         f"a packing in a funnel {depth:.0f} d deep is {overlap:.3g} d, above max_overlap = {cfg.max_overlap!r} d; "
                         f"use a stiffness >= {cfg.stiffness * overlap / cfg.max_overlap:.3g}")
    return overlap


def molecule_file_text(tpl: CParticle) -> str:
    """A LAMMPS molecule file: spheres relative to the centre of mass, type k+1 for sphere k."""
    x = tpl.positions - tpl.centre_of_mass
    lines = [f"# C-particle theta = {tpl.theta} deg, {tpl.num_spheres} spheres, D = {tpl.ring_diameter} d "
             "(tanglenet.dem)", "", f"{tpl.num_spheres} atoms", "", "Coords", ""]
    lines += [f"{k + 1} {p[0]:.12f} {p[1]:.12f} {p[2]:.12f}" for k, p in enumerate(x)]
    lines += ["", "Types", ""] + [f"{k + 1} {k + 1}" for k in range(tpl.num_spheres)]
    lines += ["", "Diameters", ""] + [f"{k + 1} {tpl.sphere_diameter:.12g}" for k in range(tpl.num_spheres)]
    lines += ["", "Masses", ""] + [f"{k + 1} 1.0" for k in range(tpl.num_spheres)]
    return "\n".join(lines) + "\n"


def _g(x: float) -> str:
    return repr(float(x))


def damping_rate(cfg: DemConfig, effective_mass: float) -> float:
    """gamma_n (1/tau) of ``gran/hooke/history`` that gives the restitution e for a contact of
    effective mass ``effective_mass`` (m): the damping ``pair_style granular`` computes with
    ``damping coeff_restitution`` for the Hooke law, 2|ln e|/sqrt(pi^2 + ln^2 e) sqrt(m_eff k_n),
    divided by m_eff (``gran/hooke/history`` multiplies its rate by m_eff)."""
    log_e = math.log(cfg.restitution)
    return -2.0 * log_e / math.sqrt(math.pi ** 2 + log_e ** 2) * math.sqrt(cfg.stiffness / effective_mass)


def contact_args(cfg: DemConfig, friction: float, *, effective_mass: float | None = None) -> str:
    """The contact law's arguments for ``pair_style``/``pair_coeff`` or ``fix wall/gran/region``.

    ``effective_mass`` (m): M/2 for two C-particles, M for a C-particle on the wall; only
    ``contact_style = "hooke/history"`` needs it (its damping is a rate, see :func:`damping_rate`).
    """
    kt = cfg.stiffness * cfg.tangential_stiffness_ratio
    if cfg.contact_style == "granular":
        return (f"hooke {_g(cfg.stiffness)} {_g(cfg.restitution)} tangential linear_history {_g(kt)} "
                f"{_g(cfg.tangential_damping_ratio)} {_g(friction)} damping coeff_restitution")
    if effective_mass is None:
        raise ValueError("contact_style 'hooke/history' needs the contact's effective mass")
    gn = damping_rate(cfg, effective_mass)
    return (f"{_g(cfg.stiffness)} {_g(kt)} {_g(gn)} {_g(cfg.tangential_damping_ratio * gn)} {_g(friction)} 1")


def particle_mass(layout: Layout) -> float:
    """M, the mass of one C-particle (m)."""
    return float(layout.template.num_spheres)


def contact_commands(cfg: DemConfig, layout: Layout) -> list[str]:
    """``pair_style`` and ``pair_coeff`` of the contact law (``cfg.contact_style``)."""
    if cfg.contact_style == "granular":
        return ["pair_style granular", f"pair_coeff * * {contact_args(cfg, cfg.friction)}"]
    args = contact_args(cfg, cfg.friction, effective_mass=0.5 * particle_mass(layout))
    return [f"pair_style gran/hooke/history {args}", "pair_coeff * *"]


def wall_fix_args(cfg: DemConfig, layout: Layout) -> str:
    """The contact-law part of ``fix wall/gran/region`` (the same law as the pair, wall friction)."""
    if cfg.contact_style == "granular":
        return f"granular {contact_args(cfg, cfg.wall_friction)}"
    return f"hooke/history {contact_args(cfg, cfg.wall_friction, effective_mass=particle_mass(layout))}"


def accelerator_commands(cfg: DemConfig) -> list[str]:
    """``package omp N`` and ``suffix omp`` (before the styles are defined) when ``cfg.accelerator``."""
    if cfg.accelerator == "omp":
        return [f"package omp {int(cfg.threads)}", "suffix omp"]
    return []


def _comm_cutoff(cfg: DemConfig, layout: Layout) -> float:
    return max(1.4 * cfg.ring_diameter, 2 * layout.com_radius + 1.0 + 2 * cfg.skin)


def setup_commands(cfg: DemConfig, layout: Layout, molecule_path: Path, *, ranks: int = 1, box=None) -> list[str]:
    """Box (the layout's, or ``box`` = (lo, hi)), atom style and the molecule template (a new run)."""
    lo, hi = (layout.box_lo, layout.box_hi) if box is None else box
    cmds = [*accelerator_commands(cfg), "units lj", "dimension 3", "boundary f f f", "atom_style sphere",
            "atom_modify map array"]
    if ranks > 1:
        cmds.append("processors * * 1")
    cmds += [
        f"region box block {_g(lo[0])} {_g(hi[0])} {_g(lo[1])} {_g(hi[1])} {_g(lo[2])} {_g(hi[2])} units box",
        f"create_box {layout.template.num_spheres} box",
        "fix prop all property/atom mol ghost yes",
        f"molecule cpart {lammps_path(molecule_path)}",
        f"timestep {_g(cfg.timestep)}",
    ]
    return cmds


def _variables(cfg: DemConfig, shake_start: int, frozen_z: float | None = None) -> list[str]:
    a, w = cfg.amplitude, cfg.angular_frequency
    zw = (f"(step>=v_shake_start)*{_g(a)}*sin({_g(w)}*(step-v_shake_start)*dt)" if frozen_z is None
          else _g(frozen_z))
    return [f"variable shake_start equal {int(shake_start)}", f"variable zw equal {zw}"]


def _region_motion(frozen_z: float | None) -> tuple[float, str]:
    """(bottom height, ``move`` keyword) of a container region: moving with ``v_zw`` (shaking), or
    standing at ``frozen_z`` (see :func:`interaction_commands`)."""
    return (0.0, " move NULL NULL v_zw") if frozen_z is None else (float(frozen_z), "")


def interaction_commands(cfg: DemConfig, layout: Layout, *, shake_start: int = NEVER,
                         frozen_z: float | None = None) -> list[str]:
    """Contacts, walls, rigid bodies, gravity and the computes: for a new run and after a restart.
    With ``frozen_z`` the container stands at that height (a lift, set up without a restart): the
    region is made there, not moving.  (A moving region made afresh starts from zero displacement:
    moved to the lift's height it would jump there in one step, a wall velocity of the jump over
    dt, ~10^3 d/tau; after a restart the fix's stored region state prevents that.)"""
    f = layout.funnel
    z0, move = _region_motion(frozen_z)
    cmds = [
        *contact_commands(cfg, layout),
        f"neighbor {_g(cfg.skin)} bin",
        "neigh_modify delay 0 every 1 check yes exclude molecule/intra all",
        f"comm_modify vel yes cutoff {_g(_comm_cutoff(cfg, layout))}",
        *_variables(cfg, shake_start, frozen_z),
        f"region cont cone z 0 0 {_g(f.bottom_radius)} {_g(f.top_radius)} {_g(z0)} {_g(f.height + z0)} "
        f"side in open 2{move} units box",
        "fix rigid all rigid/small molecule",
        "fix grav all gravity 1.0 vector 0 0 -1",
        f"fix wall all wall/gran/region {wall_fix_args(cfg, layout)} region cont",
        "compute ke all ke/rigid rigid",
        "compute bodies all rigid/local rigid mol x y z quatw quati quatj quatk inertiax inertiay inertiaz",
        "thermo_style custom step atoms c_ke cpu",
        "thermo_modify lost error norm no",
        "thermo 0",
    ]
    return cmds


def sequential_pour(layout: Layout, n: int, rng: np.random.Generator, *, overlap: float = 1.0,
                    max_tries: int = 20000) -> tuple[np.ndarray, np.ndarray]:
    """Random sequential insertion of ``n`` C-particles in the pour cylinder (no LAMMPS).

    Each particle: centre of mass uniform in the insertion cylinder (``layout.insert_*``),
    orientation uniform on SO(3) (a uniformly random unit quaternion), accepted when every sphere
    centre is at least ``overlap`` (d) from every sphere already placed (what ``create_atoms ...
    overlap 1.0`` asks); up to ``max_tries`` draws per particle.  A uniform grid of cells of side
    ``overlap`` makes it O(n) (LAMMPS's ``create_atoms random ... overlap`` checks every atom:
    85-100 s for N = 500 here, O(N^2)).  Returns (centres of mass (n, 3), rotation vectors
    (n, 3), radians: the rotation of the template's body frame); raises ValueError naming how
    many fit if one cannot be placed.
    """
    tpl = layout.template
    body = tpl.positions - tpl.centre_of_mass
    r_max, zlo, zhi = layout.insert_radius, layout.insert_zlo, layout.insert_zhi
    h = float(overlap)
    cells: dict[tuple[int, int, int], list[int]] = {}
    placed = np.empty((n * len(body), 3))
    num = 0
    coms, rotvecs = np.empty((n, 3)), np.empty((n, 3))
    offsets = [(a, b, c) for a in (-1, 0, 1) for b in (-1, 0, 1) for c in (-1, 0, 1)]
    for i in range(n):
        for _ in range(max_tries):
            u = rng.random(3)
            rad, phi = r_max * math.sqrt(u[0]), 2 * math.pi * u[1]
            com = np.array([rad * math.cos(phi), rad * math.sin(phi), zlo + (zhi - zlo) * u[2]])
            q = rng.standard_normal(4)
            q /= np.linalg.norm(q)
            rot = _quat_matrix(q)
            x = body @ rot.T + com
            keys = [tuple(k) for k in np.floor(x / h).astype(np.int64)]
            ok = True
            for (kx, ky, kz), xi in zip(keys, x):
                for a, b, c in offsets:
                    for j in cells.get((kx + a, ky + b, kz + c), ()):
                        d = placed[j] - xi
                        if d @ d < h * h:
                            ok = False
                            break
                    if not ok:
                        break
                if not ok:
                    break
            if ok:
                break
        else:
            raise ValueError(f"only {i} of {n} C-particles fit the pour cylinder ({max_tries} tries for the next); "
                             "lower n or the pour volume fraction")
        for k, xi in zip(keys, x):
            cells.setdefault(k, []).append(num)
            placed[num] = xi
            num += 1
        coms[i] = com
        rotvecs[i] = _quat_rotvec(q)
    return coms, rotvecs


def _quat_matrix(q: np.ndarray) -> np.ndarray:
    w, x, y, z = q
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def _quat_rotvec(q: np.ndarray) -> np.ndarray:
    w, v = q[0], q[1:]
    if w < 0:
        w, v = -w, -v
    s = float(np.linalg.norm(v))
    if s == 0.0:
        return np.zeros(3)
    return v / s * (2.0 * math.atan2(s, w))


def placement_commands(coms, rotvecs, orientation_seed: int) -> list[str]:
    """``create_atoms single`` of the template at each centre of mass, rotated by each rotation
    vector (angle |v| about v / |v|; ``orientation_seed`` is required by the syntax, unused)."""
    cmds = []
    for c, v in zip(np.asarray(coms, float), np.asarray(rotvecs, float)):
        ang = float(np.linalg.norm(v))
        axis = v / ang if ang > 0 else np.array([0.0, 0.0, 1.0])
        cmds.append(f"create_atoms 0 single {_g(c[0])} {_g(c[1])} {_g(c[2])} mol cpart {int(orientation_seed)} "
                    f"rotate {_g(math.degrees(ang))} {_g(axis[0])} {_g(axis[1])} {_g(axis[2])} units box")
    return cmds


def pour_commands(cfg: DemConfig, layout: Layout, seeds: tuple[int, int], count: int | None = None,
                  *, define_region: bool = True) -> list[str]:
    """Insert ``count`` (default N) molecules at random positions and orientations in the pour
    cylinder, none closer than d to an existing sphere (``create_atoms ... overlap``; it may
    insert fewer: call again with new seeds for the rest)."""
    cmds = []
    if define_region:
        cmds.append(f"region pour cylinder z 0 0 {_g(layout.insert_radius)} {_g(layout.insert_zlo)} "
                    f"{_g(layout.insert_zhi)} units box")
    cmds.append(f"create_atoms 0 random {cfg.n if count is None else int(count)} {seeds[0]} pour mol cpart "
                f"{seeds[1]} overlap 1.0 maxtry 500 units box")
    return cmds


def resume_commands(cfg: DemConfig, layout: Layout, restart: Path, *, shake_start: int, ranks: int = 1) -> list[str]:
    """Read a restart file and re-create everything a restart does not store."""
    cmds = accelerator_commands(cfg)
    if ranks > 1:
        cmds.append("processors * * 1")
    cmds += [f"read_restart {lammps_path(restart)}", "fix prop all property/atom mol ghost yes"]
    return cmds + interaction_commands(cfg, layout, shake_start=shake_start)


def shake_start_commands(cfg: DemConfig, step: int) -> list[str]:
    """Start shaking at the current step."""
    return _variables(cfg, step)[:1]


def near_wall_commands(cmds: list[str], layout: Layout, wall_shell: float | None,
                       frozen_z: float | None = None) -> list[str]:
    """``cmds`` (the output of :func:`interaction_commands`, possibly after a restart's lines) with
    the funnel wall fix acting on a group ``walled`` instead of ``all`` (same fix ID and style: its
    wall contact history still comes back from a restart), ``walled`` = all at first, and with
    ``wall_shell`` (d) a region ``near_wall``: outside the funnel shrunk by ``wall_shell`` along
    its normals (floor raised, side moved in), moving with the container.  The caller re-sets
    ``walled`` to the atoms in ``near_wall`` before each stretch of steps (``DemRun.advance``)."""
    head = "fix wall all wall/gran/region "
    k = [i for i, c in enumerate(cmds) if c.startswith(head)]
    if len(k) != 1:
        raise ValueError(f"expected one `{head}...` in the LAMMPS input, found {len(k)}")
    out = list(cmds)
    out[k[0]] = "fix wall walled wall/gran/region " + out[k[0]][len(head):]
    out.insert(k[0], "group walled union all")
    if wall_shell is not None:
        f = layout.funnel
        ca, ta = math.cos(math.radians(f.half_angle)), math.tan(math.radians(f.half_angle))
        rlo = float(f.bottom_radius + wall_shell * ta - wall_shell / ca)
        rhi = float(f.top_radius - wall_shell / ca)
        if rlo <= 0.0 or wall_shell >= f.height:
            raise ValueError(f"wall_shell = {wall_shell!r} d does not fit in the funnel (floor radius "
                             f"{f.bottom_radius:.3g} d, height {f.height:.3g} d); use wall_shell=None")
        z0, move = _region_motion(frozen_z)
        out.insert(k[0], f"region near_wall cone z 0 0 {_g(rlo)} {_g(rhi)} {_g(wall_shell + z0)} {_g(f.height + z0)} "
                         f"side out{move} units box")
    return out
