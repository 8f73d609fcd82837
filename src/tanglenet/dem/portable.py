"""Portable DEM states: a run or a lift resumed without its LAMMPS restart files.

A LAMMPS restart holds every atom, every fix's per-atom data and every contact's history: tens of MB
at N = 4000, tied to the LAMMPS build that wrote it.  A C-particle is a rigid body, so its state is
its centre of mass, its orientation and its velocity and angular velocity: 13 numbers.  Beside
every restart a run writes the *bodies table* of that moment (``restart/<name>.bodies.parquet``:
``mol``, ``com_*``, the rotation vector ``rot_*`` taking the template's body frame to the
particle's, ``v_*`` and ``omega_*``; ``restart/<name>.bodies.json``: the step, the box, the
number of spheres per particle), ~110 B a particle.  When the restart file is missing,
:class:`~tanglenet.dem.run.DemRun` rebuilds the state from the table instead
(:meth:`DemRun.rebuild`): the particles are created again at their positions and orientations
(sphere positions to round-off, ~1e-13 d), each sphere given the velocity ``v + omega x r`` of its
body, the time step reset to the stored one (so the container's shaking phase is the same), and the
molecule IDs restored (a lift keys its particles by them).

What a rebuild does **not** restore: the contact histories, the tangential (friction) springs of
``pair granular`` and of the wall fix.  They restart from zero, as for contacts made afresh, so a
rebuilt run is a physically valid continuation but not the trajectory the restart would have given
(a granular packing is chaotic: the two part within a fraction of a second).  Positions and
velocities are what the rebuild keeps exactly; what it changes is measured in docs/dem.md.

A shipped run (``tanglenet/data/dem/<run>``) has no velocities: :func:`restore_shipped` makes a run
folder from it whose snapshots have bodies tables with zero velocity, built from the shipped ring
centres, normals and centres of mass alone (:func:`bodies_from_snapshot`).  A settled packing (t = 0)
is at rest, so nothing is lost there but the contact histories; a lift starts by letting the packing
come to rest anyway.  Shaking on from a shaken snapshot starts it from rest: a transient.
"""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pandas as pd
from scipy.spatial.transform import Rotation

from ..io import atomic_write_text, read_json, write_json, write_table
from .config import stored_config
from .inputs import build_layout, molecule_file_text
from .particles import CParticle, opening_directions
from .shipped import shipped_root

__all__ = ["BODY_COLUMNS", "bodies_path", "bodies_sidecar", "body_states", "bodies_from_snapshot", "sphere_positions",
           "sphere_velocities", "write_bodies", "read_bodies", "restore_shipped"]

#: the columns of a bodies table, in order
BODY_COLUMNS = ("mol", "com_x", "com_y", "com_z", "rot_x", "rot_y", "rot_z", "v_x", "v_y", "v_z",
                "omega_x", "omega_y", "omega_z")


def bodies_path(restart) -> Path:
    """The bodies table written beside the restart file ``restart`` (``x.restart`` -> ``x.bodies.parquet``)."""
    p = Path(restart)
    name = p.name[:-len(".restart")] if p.name.endswith(".restart") else p.name
    return p.with_name(name + ".bodies.parquet")


def bodies_sidecar(table) -> Path:
    """The sidecar of the bodies table ``table`` (``x.bodies.parquet`` -> ``x.bodies.json``: step, box, ...)."""
    p = Path(table)
    return p.with_name(p.name[:-len(".parquet")] + ".json")


def _body_frame(template: CParticle) -> np.ndarray:
    """Template sphere positions relative to its centre of mass (the molecule file's frame), (m, 3)."""
    return np.asarray(template.positions, dtype=np.float64) - template.centre_of_mass


def _rotation(rotvecs):
    return Rotation.from_rotvec(np.array(rotvecs, dtype=np.float64, copy=True).reshape(-1, 3))


def body_states(template: CParticle, spheres, velocities=None) -> dict:
    """Centre of mass, rotation vector, velocity and angular velocity of rigid C-particles from their
    sphere positions (n, m, 3) in template order (and sphere velocities, else zero velocities).

    The rotation is the least-squares fit (Kabsch) of the template's body frame onto the spheres;
    the angular velocity solves I omega = L with the spheres' inertia and angular momentum about the
    centre of mass (equal sphere masses), exact for a rigid motion.  A particle whose spheres do not
    form the template (a fit residual above 1e-6 d) is an error naming it.
    """
    x = np.asarray(spheres, dtype=np.float64)
    m = template.num_spheres
    if x.ndim != 3 or x.shape[1:] != (m, 3):
        raise ValueError(f"sphere positions must have shape (n, {m}, 3), got {x.shape}")
    com = x.mean(axis=1)
    r = x - com[:, None, :]
    p = _body_frame(template)
    rot = np.zeros((len(x), 3))
    if len(x):
        # Kabsch per particle: R p_k ~ r_k
        h = np.einsum("ka,nkb->nab", p, r)
        u, _, vt = np.linalg.svd(h)
        d = np.sign(np.linalg.det(np.einsum("nab,nbc->nac", u, vt)))
        fix = np.ones((len(x), 3))
        fix[:, 2] = d
        rmat = np.einsum("nba,nb,ncb->nac", vt, fix, u)   # V diag(1, 1, d) U^T
        resid = np.abs(np.einsum("nab,kb->nka", rmat, p) - r).max(axis=(1, 2))
        bad = resid > 1e-6 * max(template.sphere_diameter, 1.0)
        if bad.any():
            i = int(np.argmax(bad))
            raise ValueError(f"particle {i}: its spheres are not the rigid template (fit residual {resid[i]:.3g} d)")
        rot = Rotation.from_matrix(rmat).as_rotvec()
    v = np.zeros_like(com)
    omega = np.zeros_like(com)
    if velocities is not None:
        vel = np.asarray(velocities, dtype=np.float64)
        if vel.shape != x.shape:
            raise ValueError(f"sphere velocities must have shape {x.shape}, got {vel.shape}")
        v = vel.mean(axis=1)
        ang = np.cross(r, vel - v[:, None, :]).sum(axis=1)
        rr = np.einsum("nka,nka->n", r, r)
        inertia = rr[:, None, None] * np.eye(3) - np.einsum("nka,nkb->nab", r, r)
        if len(x):
            omega = np.linalg.solve(inertia, ang[..., None])[..., 0]
    return {"com": com, "rot": rot, "v": v, "omega": omega}


def sphere_positions(template: CParticle, com, rot) -> np.ndarray:
    """(n, m, 3) sphere centres of particles at centres of mass ``com`` rotated by ``rot`` (rotation vectors)."""
    com = np.asarray(com, dtype=np.float64).reshape(-1, 3)
    if not len(com):
        return np.zeros((0, template.num_spheres, 3))
    rmat = _rotation(rot).as_matrix()
    return com[:, None, :] + np.einsum("nab,kb->nka", rmat, _body_frame(template))


def sphere_velocities(spheres, com, v, omega) -> np.ndarray:
    """(n, m, 3) velocities v + omega x (x - com) of rigid bodies' spheres."""
    x = np.asarray(spheres, dtype=np.float64)
    r = x - np.asarray(com, dtype=np.float64)[:, None, :]
    return np.asarray(v, dtype=np.float64)[:, None, :] + np.cross(np.asarray(omega, dtype=np.float64)[:, None, :], r)


def bodies_from_snapshot(table: pd.DataFrame, template: CParticle) -> pd.DataFrame:
    """A bodies table (zero velocities) from a snapshot table (``mol``, ring centre ``x y z``, normal
    ``nx ny nz``, centre of mass ``com_*``): the opening direction u is the in-plane direction of
    centre - centre of mass (:func:`~tanglenet.dem.particles.opening_directions`), and the rotation
    takes the template's frame (opening +x, normal +z) to (u, n x u, n)."""
    c = table[["x", "y", "z"]].to_numpy(np.float64)
    n = table[["nx", "ny", "nz"]].to_numpy(np.float64)
    com = table[["com_x", "com_y", "com_z"]].to_numpy(np.float64)
    n = n / np.linalg.norm(n, axis=1, keepdims=True)
    u = opening_directions(c, n, com)
    rmat = np.stack([u, np.cross(n, u), n], axis=2)   # columns: images of ex, ey, ez
    rot = Rotation.from_matrix(rmat).as_rotvec() if len(c) else np.zeros((0, 3))
    z = np.zeros_like(com)
    return _table(table["mol"].to_numpy(np.int64), {"com": com, "rot": rot, "v": z, "omega": z})


def _table(mols, states: dict) -> pd.DataFrame:
    cols = {"mol": np.asarray(mols, dtype=np.int64)}
    for key in ("com", "rot", "v", "omega"):
        a = np.asarray(states[key], dtype=np.float64).reshape(-1, 3)
        for k, ax in enumerate("xyz"):
            cols[f"{key}_{ax}"] = a[:, k]
    return pd.DataFrame(cols)[list(BODY_COLUMNS)]


def write_bodies(path, mols, states: dict, *, step: int, box, num_spheres: int, source: str) -> None:
    """Write a bodies table and its sidecar (step, box lo/hi, spheres per particle, what made it)."""
    path = Path(path)
    write_table(path, _table(mols, states))
    lo, hi = box
    write_json(bodies_sidecar(path),
               {"step": int(step), "box": [[float(v) for v in lo], [float(v) for v in hi]],
                "num_spheres": int(num_spheres), "source": source,
                "not_restored": "contact histories (tangential springs of pair granular and the wall fix)"})


def read_bodies(path) -> tuple[pd.DataFrame, dict]:
    """A bodies table and its sidecar; ``ValueError`` naming the file when either is missing or malformed."""
    path = Path(path)
    side = bodies_sidecar(path)
    for p in (path, side):
        if not p.is_file():
            raise ValueError(f"portable state {p} is missing")
    df = pd.read_parquet(path)
    missing = [c for c in BODY_COLUMNS if c not in df.columns]
    if missing:
        raise ValueError(f"{path} is not a bodies table (missing columns {', '.join(missing)})")
    meta = read_json(side)
    for key in ("step", "box", "num_spheres"):
        if key not in meta:
            raise ValueError(f"{side} lacks {key!r}")
    vals = df[list(BODY_COLUMNS[1:])].to_numpy()
    if not np.isfinite(vals).all():
        raise ValueError(f"{path} holds non-finite values")
    if df["mol"].duplicated().any():
        raise ValueError(f"{path} holds a molecule ID twice")
    return df, meta


def restore_shipped(shipped, out, *, upto: float | None = None, layout=None) -> dict:
    """Make a run folder ``out`` from the shipped run ``shipped`` (its folder, or the name of one of the
    package's: ``"n1400_theta20_r0"``) that ``tanglenet dem run`` can shake
    on and ``tanglenet dem lift`` can lift: its manifest (with ``restored_from``), state, observables
    and tables, and for every snapshot a bodies table with zero velocities in place of the restart
    (:func:`bodies_from_snapshot`).  With ``upto`` only the snapshots at t <= ``upto`` s (to shake
    on from there: a run resumes from its last snapshot).  ``out`` must not exist or be empty.
    Returns the new state."""
    name, out = shipped, Path(out)
    shipped = Path(shipped)
    if not shipped.is_dir():   # a name: one of the package's shipped runs
        shipped = shipped_root() / str(name)
        if not (shipped / "shipped.json").is_file():
            names = sorted(p.parent.name for p in shipped_root().glob("*/shipped.json"))
            raise ValueError(f"no shipped run {str(name)!r}: give a folder holding shipped.json or one of "
                             + ", ".join(names))
    if not (shipped / "shipped.json").is_file():
        raise ValueError(f"{shipped} is not a shipped run folder (no shipped.json)")
    if out.exists() and any(out.iterdir()):
        raise ValueError(f"{out} exists and is not empty; restore into a new folder")
    info = read_json(shipped / "shipped.json")
    manifest = read_json(shipped / "manifest.json")
    state = read_json(shipped / "state.json")
    snapshots = state.get("snapshots", [])
    if upto is not None:
        snapshots = [s for s in snapshots if s["t"] <= upto + 1e-9]
        if not snapshots:
            raise ValueError(f"upto = {upto!r} s lies before the first snapshot of {shipped.name} "
                             f"(t = {state['snapshots'][0]['t'] if state.get('snapshots') else 'none'})")
    cfg = stored_config(manifest["params"])
    if layout is None:
        height = (manifest.get("layout") or {}).get("container", {}).get("height")
        layout = build_layout(cfg if height is None else cfg.replace(container_height=float(height)))
    tpl = layout.template
    out.mkdir(parents=True, exist_ok=True)
    for sub in ("snapshots", "networks"):
        (out / sub).mkdir()
        for s in snapshots:
            shutil.copy2(shipped / sub / f"t{s['t']:.6f}.parquet", out / sub / f"t{s['t']:.6f}.parquet")
    obs = pd.read_csv(shipped / "observables.csv")
    keep = np.isin(np.round(obs["t"].to_numpy(), 9), [round(s["t"], 9) for s in snapshots])
    write_table(out / "observables.csv", obs[keep])
    manifest["restored_from"] = {"shipped": shipped.name, "shipped_info": info,
                                 "rule": "tanglenet.dem.portable.restore_shipped: bodies from the snapshot tables, "
                                         "zero velocities, no contact histories"}
    write_json(out / "manifest.json", manifest)
    atomic_write_text(out / "cpart.mol", molecule_file_text(tpl))
    snaps = []
    for s in snapshots:
        name = f"t{s['t']:.6f}"
        table = pd.read_parquet(shipped / "snapshots" / f"{name}.parquet")
        rel = f"restart/{name}.restart"
        write_bodies(bodies_path(out / rel), table["mol"], _states(bodies_from_snapshot(table, tpl)),
                     step=int(s["step"]), box=(layout.box_lo, layout.box_hi), num_spheres=tpl.num_spheres,
                     source=f"shipped {shipped.name} snapshot t = {s['t']} s (zero velocities)")
        snaps.append(dict(s, restart=rel))
    new = dict(state, snapshots=snaps, restart=snaps[-1]["restart"] if snaps else None)
    new.pop("checkpoint_step", None)
    write_json(out / "state.json", new)
    return new


def _states(df: pd.DataFrame) -> dict:
    return {key: df[[f"{key}_{a}" for a in "xyz"]].to_numpy(np.float64) for key in ("com", "rot", "v", "omega")}
