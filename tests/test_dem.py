"""DEM pipeline on LAMMPS (tanglenet[dem]): small systems, short times (the file runs in ~1 min).

Skipped only when LAMMPS cannot be imported; CI installs the extra, so these run there.
"""

import json
import os
import shutil

import numpy as np
import pandas as pd
import pytest
from scipy.spatial.transform import Rotation

from tanglenet.dem.engine import LammpsMissing, import_lammps

try:
    import_lammps()
except LammpsMissing as exc:  # pragma: no cover - CI has the extra
    pytest.skip(f"LAMMPS is not installed ({exc})", allow_module_level=True)

from tanglenet.dem import DemConfig, DemError, build_c_particle, run_dem  # noqa: E402
from tanglenet.dem.container import Funnel  # noqa: E402
from tanglenet.dem.run import DemRun, Interrupted  # noqa: E402

pytestmark = pytest.mark.dem

#: a small, quick system: 10 particles in a narrow funnel, 0.04 s of shaking
SMALL = dict(theta=72.0, n=10, seed=3, times=(0.0, 0.02, 0.04), bottom_diameter=20.0, pour_diameter_D=3.5,
             settle_ke=1e-3, observables=None)


@pytest.fixture(scope="module")
def interrupted_and_resumed(tmp_path_factory):
    """The small run killed after its first two snapshots, then resumed; and the same run in one go."""
    cfg = DemConfig(**SMALL)
    a = tmp_path_factory.mktemp("dem") / "uninterrupted"
    b = tmp_path_factory.mktemp("dem") / "resumed"
    ra = run_dem(cfg, a, progress=False)
    with pytest.raises(Interrupted):
        run_dem(cfg, b, progress=False, stop_after=2)
    state = json.loads((b / "state.json").read_text())
    rb = run_dem(cfg, b, progress=False)
    return cfg, ra, rb, state


def _read_dump(path):
    lines = path.read_text().splitlines()
    k = next(i for i, line in enumerate(lines) if line.startswith("ITEM: ATOMS"))
    cols = lines[k].split()[2:]
    return pd.DataFrame([list(map(float, line.split())) for line in lines[k + 1:]], columns=cols)


def test_resume_after_interruption(interrupted_and_resumed):
    """A killed run resumes from its last restart; here the result is identical to one run in one go."""
    cfg, ra, rb, state = interrupted_and_resumed
    assert [s["t"] for s in state["snapshots"]] == [0.0, 0.02]
    assert list(rb.observables["t"]) == list(cfg.times)
    assert list(rb.observables["step"]) == list(ra.observables["step"])
    calls = json.loads((rb.out / "timing.json").read_text())["calls"]
    assert len(calls) == 2 and calls[1]["settle_steps"] == 0  # the second call did not pour again
    run_dem(cfg, rb.out, progress=False)   # a finished run again: no work, no third call recorded
    assert len(json.loads((rb.out / "timing.json").read_text())["calls"]) == 2
    for t in ("t0.020000", "t0.040000"):
        pa = pd.read_parquet(ra.out / "snapshots" / f"{t}.parquet")
        pb = pd.read_parquet(rb.out / "snapshots" / f"{t}.parquet")
        np.testing.assert_allclose(pa[["x", "y", "z", "nx", "ny", "nz"]], pb[["x", "y", "z", "nx", "ny", "nz"]],
                                   atol=1e-6)
    # running again with nothing left to do changes nothing
    again = run_dem(cfg, rb.out, progress=False)
    assert list(again.observables["step"]) == list(rb.observables["step"])


def test_near_wall_group_gives_the_same_run_bit_for_bit(interrupted_and_resumed, tmp_path, monkeypatch):
    """Pouring, settling and shaking with the funnel wall fix on every sphere (``wall_shell=None``)
    and on the near-wall spheres only (the default, re-set before every stretch of steps): the
    snapshots agree to the last bit (the small run: 10 particles in a 20 d funnel, shaken at
    2.4 g, so spheres come and go at the floor and the side)."""
    from tanglenet.dem.run import DemRun

    cfg, ra, _, _ = interrupted_and_resumed
    monkeypatch.setattr(DemRun, "wall_shell", None)
    rn = run_dem(cfg, tmp_path / "all", progress=False)
    assert list(rn.observables["step"]) == list(ra.observables["step"])
    for t in ("t0.000000", "t0.020000", "t0.040000"):
        pa = pd.read_parquet(ra.out / "snapshots" / f"{t}.parquet")
        pn = pd.read_parquet(rn.out / "snapshots" / f"{t}.parquet")
        assert pa[["x", "y", "z", "nx", "ny", "nz"]].equals(pn[["x", "y", "z", "nx", "ny", "nz"]]), t


def test_outputs_and_manifest(interrupted_and_resumed):
    cfg, ra, _, _ = interrupted_and_resumed
    man = json.loads((ra.out / "manifest.json").read_text())
    assert man["entropy"] == 3 and man["params"]["n"] == 10
    for path in sorted(ra.out.rglob("*.json")):  # strict JSON (issue 17): no bare NaN or Infinity
        json.loads(path.read_text(), parse_constant=lambda token: pytest.fail(f"bare {token} in {path}"))
    assert {"manifest.json", "state.json", "timing.json"} <= {p.name for p in ra.out.glob("*.json")}
    for key in ("stiffness_normal", "restitution", "timestep_tau", "peak_acceleration_g", "friction_wall"):
        assert key in man["derived"]
    assert len(man["lammps_seeds"]) == 2
    obs = pd.read_csv(ra.out / "observables.csv")
    assert {"t", "S1", "chi", "mean_degree", "height_mean", "ke_per_particle"} <= set(obs.columns)
    for t in cfg.times:
        name = f"t{t:.6f}"
        snap = pd.read_parquet(ra.out / "snapshots" / f"{name}.parquet")
        assert len(snap) == 10 and np.allclose(np.linalg.norm(snap[["nx", "ny", "nz"]], axis=1), 1)
        edges = pd.read_parquet(ra.out / "networks" / f"{name}.parquet")
        row = obs[obs.t == t].iloc[0]
        assert row.num_links == len(edges) and row.mean_degree == pytest.approx(2 * len(edges) / 10)
        assert (ra.out / "restart" / f"{name}.restart").exists()
    dumps = sorted((ra.out / "dump").glob("dump.*.lammpstrj"))
    assert len(dumps) == len(cfg.times)
    d = _read_dump(dumps[0])
    assert list(d.columns) == ["id", "mol", "type", "x", "y", "z", "radius"] and len(d) == 10 * 22


def test_packing_fraction_and_eta_of_snapshots(interrupted_and_resumed):
    """Every snapshot row has the alpha-shape volume V of the ring centres (alpha radius D), n = N/V,
    eta = n pi D^3/3 and phi = n v_p (v_p the union of the particle's 22 touching spheres); V is
    that of the stored centres, finite, positive and below the container volume the spheres fill.

    phi < 1 is not asserted: the shape is built on centres and leaves out the outer half-particle
    layer, which for 10 particles of diameter 8.8 d is nearly all of the packing (measured here:
    V = 40-116 d^3 against a filled volume of 2200-8300 d^3, phi = 2.9, 1.3, 1.0).  The packing
    fraction of the filled container volume, N v_p / V_filled, is the one that must be below 1."""
    from tanglenet.experiment.volume import alpha_shape_volume

    cfg, ra, _, _ = interrupted_and_resumed
    man = json.loads((ra.out / "manifest.json").read_text())
    c = man["layout"]["container"]
    funnel = Funnel(c["bottom_diameter"], c["half_angle"], c["height"])
    tpl = build_c_particle(cfg.theta)
    vp = 22 * np.pi / 6  # touching spheres: the lenses are below 1e-6 d^3
    obs = pd.read_csv(ra.out / "observables.csv")
    assert len(obs) == len(cfg.times)
    for _, row in obs.iterrows():
        vals = row[["volume", "number_density", "eta_alpha", "packing_fraction"]].to_numpy(float)
        assert np.all(np.isfinite(vals)) and np.all(vals > 0), vals
        snap = pd.read_parquet(ra.out / "snapshots" / f"t{row.t:.6f}.parquet")
        assert row.volume == pytest.approx(alpha_shape_volume(snap[["x", "y", "z"]].to_numpy(), tpl.ring_diameter),
                                           rel=1e-9)
        assert row.number_density == pytest.approx(10 / row.volume, rel=1e-12)
        assert row.eta_alpha == pytest.approx(row.number_density * np.pi * tpl.ring_diameter ** 3 / 3, rel=1e-12)
        assert row.packing_fraction == pytest.approx(row.number_density * vp, rel=1e-6)
        filled = funnel.volume_below(row.height_max + 0.5)
        assert row.volume < filled
        assert 0 < 10 * vp / filled < row.packing_fraction and 10 * vp / filled < 1


def test_particles_stay_inside_the_container(interrupted_and_resumed):
    """Every sphere of every snapshot lies inside the (moving) funnel, up to a contact overlap."""
    cfg, ra, _, _ = interrupted_and_resumed
    man = json.loads((ra.out / "manifest.json").read_text())
    c = man["layout"]["container"]
    funnel = Funnel(c["bottom_diameter"], c["half_angle"], c["height"])
    obs = pd.read_csv(ra.out / "observables.csv")
    assert (obs.fraction_inside == 1.0).all()
    for _, row in obs.iterrows():
        d = _read_dump(ra.out / "dump" / f"dump.{int(row.step)}.lammpstrj")
        x = d[["x", "y", "z"]].to_numpy()
        assert funnel.contains(x, margin=0.5 - 0.05, z_floor=row.wall_z).all()
        assert (x[:, 2] - row.wall_z < funnel.height).all()


def test_ring_frames_match_rigid_bodies(interrupted_and_resumed):
    """Ring centre and normal of the snapshot table agree with LAMMPS's rigid-body state
    (compute rigid/local): the normal is the principal axis of largest inertia, the centre sits at
    the template's offset from the centre of mass, in the ring's plane."""
    cfg, ra, _, _ = interrupted_and_resumed
    run = DemRun.from_folder(ra.out, progress=False)
    run.attach("restart/t0.040000.restart")
    try:
        run.cmd("run 0 post no")
        body = run.rigid_state()
    finally:
        run.close()
    snap = pd.read_parquet(ra.out / "snapshots" / "t0.040000.parquet")
    assert body["mol"].tolist() == snap["mol"].tolist()
    np.testing.assert_allclose(body["com"], snap[["com_x", "com_y", "com_z"]], atol=1e-6)
    # the opening direction: unit, in the ring plane, from the centre away from the centre of mass
    u = snap[["ux", "uy", "uz"]].to_numpy()
    away = snap[["x", "y", "z"]].to_numpy() - snap[["com_x", "com_y", "com_z"]].to_numpy()
    np.testing.assert_allclose(np.linalg.norm(u, axis=1), 1.0, atol=1e-12)
    assert np.abs(np.einsum("ij,ij->i", u, snap[["nx", "ny", "nz"]].to_numpy())).max() < 1e-9
    assert (np.einsum("ij,ij->i", u, away) > 0).all()
    q = body["quat"]
    rot = Rotation.from_quat(np.column_stack([q[:, 1], q[:, 2], q[:, 3], q[:, 0]]))
    axes = rot.as_matrix()  # columns: body principal axes in space
    big = np.argmax(body["inertia"], axis=1)
    principal = axes[np.arange(len(big)), :, big]
    normal = snap[["nx", "ny", "nz"]].to_numpy()
    np.testing.assert_allclose(np.abs(np.sum(principal * normal, axis=1)), 1.0, atol=1e-6)
    tpl = build_c_particle(cfg.theta)
    off = snap[["x", "y", "z"]].to_numpy() - body["com"]
    np.testing.assert_allclose(np.linalg.norm(off, axis=1), np.linalg.norm(tpl.centre_of_mass), atol=1e-6)
    np.testing.assert_allclose(np.sum(off * normal, axis=1), 0.0, atol=1e-6)


def _pair_placements(linked: bool, theta=20.0):
    """(com, axis, angle) for two C-particles: threaded through each other (linked) or side by side."""
    tpl = build_c_particle(theta)
    r = tpl.ring_radius
    com_body = tpl.centre_of_mass
    rot_a = Rotation.from_rotvec([0, 0, np.pi])             # A flat, its opening turned to -x
    if linked:
        rot_b = Rotation.from_rotvec([np.pi / 2, 0, 0])     # B upright in the xz plane ...
        centres = [np.array([0.0, 0.0, 6.0]), np.array([r, 0.0, 6.0])]  # ... its centre on A's rim
    else:
        rot_b = rot_a
        centres = [np.array([-5.0, 0.0, 1.0]), np.array([5.0, 0.0, 1.0])]
    out = []
    for c, rot in zip(centres, (rot_a, rot_b)):
        rv = rot.as_rotvec()
        ang = np.linalg.norm(rv)
        axis = rv / ang if ang > 0 else np.array([0.0, 0.0, 1.0])
        out.append((tuple(c + rot.apply(com_body)), tuple(axis), float(np.degrees(ang))))
    return out


@pytest.mark.parametrize("linked", [True, False])
def test_hand_placed_pair(tmp_path, linked):
    """Two hand-placed C-particles settle in the funnel: threaded ones are found Hopf-linked, side by
    side ones are not."""
    cfg = DemConfig(theta=20.0, n=2, seed=1, times=(0.0,), bottom_diameter=30.0, pour_diameter_D=3.0,
                    settle_ke=1e-3, observables=None)
    res = run_dem(cfg, tmp_path / "pair", progress=False, placements=_pair_placements(linked))
    edges = pd.read_parquet(tmp_path / "pair" / "networks" / "t0.000000.parquet")
    assert edges[["i", "j"]].values.tolist() == ([[0, 1]] if linked else [])
    assert res.observables.iloc[0].S1 == (1.0 if linked else 0.5)


def test_bad_input(tmp_path, interrupted_and_resumed, monkeypatch):
    cfg, ra, _, _ = interrupted_and_resumed
    # a folder holding another run
    with pytest.raises(ValueError, match="different run"):
        run_dem(cfg.replace(theta=46.0), ra.out, progress=False)
    # unwritable output folder
    ro = tmp_path / "ro"
    ro.mkdir()
    os.chmod(ro, 0o500)
    if os.geteuid() != 0:  # root ignores permissions
        with pytest.raises(ValueError, match="not writable"):
            run_dem(cfg, ro / "x", progress=False)
    with pytest.raises(ValueError, match="not writable"):
        run_dem(cfg, "/proc/tanglenet-dem", progress=False)
    # N that does not fit a given container
    with pytest.raises(ValueError, match="do not fit"):
        run_dem(DemConfig(**dict(SMALL, n=400, container_height=10.0)), tmp_path / "big", progress=False)
    # a LAMMPS error is surfaced with LAMMPS's message, the state stays
    run = DemRun.from_folder(ra.out, progress=False)
    run.attach()
    try:
        with pytest.raises(DemError, match="Unknown command"):
            run.cmd("no_such_command 1 2 3")
    finally:
        run.close()
    # a corrupted restart
    bad = tmp_path / "corrupt"
    shutil.copytree(ra.out, bad)
    (bad / "restart" / "t0.040000.restart").write_bytes(b"garbage")
    with pytest.raises(DemError, match="LAMMPS error"):
        DemRun.from_folder(bad, progress=False).attach()
    # LAMMPS missing: a clear message with the install command
    import tanglenet.dem.engine as engine

    monkeypatch.setattr(engine, "_LAMMPS", None)
    monkeypatch.setenv("TANGLENET_NO_LAMMPS", "1")
    with pytest.raises(LammpsMissing, match=r"pip install 'tanglenet\[dem\]'"):
        run_dem(cfg, tmp_path / "nolammps", progress=False)


def test_run_workers_reports_a_failed_run(tmp_path):
    """A run in its own process (`python -m tanglenet.dem.worker`) that fails comes back with its
    exit code and the error message from its log."""
    from tanglenet.dem.worker import run_workers

    spec = {"config": dict(SMALL, n=400, container_height=10.0), "out": str(tmp_path / "big")}
    res = run_workers([spec])
    assert res[0]["returncode"] == 2 and "do not fit" in res[0]["error"]
    assert "do not fit" in (tmp_path / "big" / "worker.log").read_text()


def test_cli_run_and_check(tmp_path, capsys):
    from tanglenet.cli.main import main

    conf = tmp_path / "small.json"
    conf.write_text(json.dumps(dict(bottom_diameter=20.0, pour_diameter_D=3.5, settle_ke=1e-3, observables=None)))
    rc = main(["dem", "run", "--theta", "72", "--n", "4", "--times", "0,0.01", "--seed", "5", "--out",
               str(tmp_path / "cli"), "--config", str(conf), "--no-progress", "--json"])
    out = capsys.readouterr().out
    assert rc == 0, out
    res = json.loads(out)
    assert res["seed"] == 5 and [r["t"] for r in res["runs"][0]["observables"]] == [0.0, 0.01]
    # two replicas side by side, one process each, spawn keys (0, r)
    rc = main(["dem", "run", "--theta", "72", "--n", "3", "--times", "0", "--seed", "5", "--replicas", "2",
               "--jobs", "2", "--out", str(tmp_path / "reps"), "--config", str(conf), "--json"])
    res = json.loads(capsys.readouterr().out)
    assert rc == 0 and [r["out"].rsplit("/", 1)[1] for r in res["runs"]] == ["theta72_r0", "theta72_r1"]
    keys = [json.loads((tmp_path / "reps" / f"theta72_r{r}" / "manifest.json").read_text())["params"]["spawn_key"]
            for r in (0, 1)]
    assert keys == [[0, 0], [0, 1]]
    assert main(["dem", "check", "--json", "--no-mpi"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert info["packages_required"] == {"GRANULAR": True, "RIGID": True}
    assert main(["dem", "run", "--theta", "200", "--n", "4", "--out", str(tmp_path / "bad")]) == 2
    assert "theta" in capsys.readouterr().err
