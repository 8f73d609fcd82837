"""Portable DEM states (tanglenet.dem.portable): runs and lifts resumed without LAMMPS restart files.

Pure parts: the rigid-body fit (exact round trips, a non-rigid particle refused) and the shipped-
snapshot frames.  LAMMPS parts: a rebuild puts every sphere where the restart has it, with the same
velocity; a run and a lift resume from bodies tables alone; a shipped run restored and rebuilt gives
back its snapshot's ring frames and Hopf network.
"""

import json
import shutil

import numpy as np
import pandas as pd
import pytest
from test_dem_lift import _lammps  # (skips without the tanglenet[dem] extra, as every DEM test does)

from tanglenet.dem.particles import build_c_particle, opening_directions, ring_frames
from tanglenet.dem.portable import (bodies_from_snapshot, bodies_path, body_states, read_bodies, restore_shipped,
                                    sphere_positions, sphere_velocities, write_bodies)


def _random_bodies(tpl, n, seed):
    from scipy.spatial.transform import Rotation

    rng = np.random.default_rng(seed)
    com = rng.uniform(-20, 20, (n, 3))
    rot = Rotation.random(n, random_state=rng).as_rotvec()
    v = rng.normal(size=(n, 3))
    omega = rng.normal(size=(n, 3))
    return com, rot, v, omega


@pytest.mark.parametrize("theta", [20.0, 112.0])
def test_body_state_round_trip_is_exact(theta):
    """Spheres made from (com, rotation, v, omega) give those back to round-off."""
    from scipy.spatial.transform import Rotation

    tpl = build_c_particle(theta)
    com, rot, v, omega = _random_bodies(tpl, 50, 7)
    sph = sphere_positions(tpl, com, rot)
    vel = sphere_velocities(sph, com, v, omega)
    # neighbouring spheres touch: the template is what was placed
    assert np.allclose(np.linalg.norm(np.diff(sph, axis=1), axis=2), tpl.neighbour_distance)
    st = body_states(tpl, sph, vel)
    assert np.abs(st["com"] - com).max() < 1e-12
    same = Rotation.from_rotvec(st["rot"]) * Rotation.from_rotvec(rot).inv()
    assert np.abs(same.magnitude()).max() < 1e-12
    assert np.abs(st["v"] - v).max() < 1e-12 and np.abs(st["omega"] - omega).max() < 1e-11
    # and positions from the fitted state again: the same spheres
    assert np.abs(sphere_positions(tpl, st["com"], st["rot"]) - sph).max() < 1e-12
    # without velocities: at rest
    rest = body_states(tpl, sph)
    assert not rest["v"].any() and not rest["omega"].any()


def test_body_state_refuses_a_particle_that_is_not_the_template():
    tpl = build_c_particle(20.0)
    com, rot, _, _ = _random_bodies(tpl, 3, 1)
    sph = sphere_positions(tpl, com, rot)
    sph[2, 4] += [0.0, 0.01, 0.0]
    with pytest.raises(ValueError, match="particle 2: .*not the rigid template"):
        body_states(tpl, sph)
    with pytest.raises(ValueError, match="shape"):
        body_states(tpl, sph[:, :-1])


def test_bodies_from_snapshot_gives_back_ring_frames():
    """A snapshot table (ring centre, normal, centre of mass) is enough to place the spheres: the
    ring frames and the opening computed from the rebuilt spheres are the table's."""
    tpl = build_c_particle(46.0)
    com, rot, _, _ = _random_bodies(tpl, 40, 3)
    sph = sphere_positions(tpl, com, rot)
    c, n = ring_frames(sph, tpl)
    table = pd.DataFrame({"mol": np.arange(40) * 3 + 5, "x": c[:, 0], "y": c[:, 1], "z": c[:, 2],
                          "nx": n[:, 0], "ny": n[:, 1], "nz": n[:, 2], "com_x": com[:, 0], "com_y": com[:, 1],
                          "com_z": com[:, 2]})
    b = bodies_from_snapshot(table, tpl)
    assert (b["mol"] == table["mol"]).all()
    again = sphere_positions(tpl, b[["com_x", "com_y", "com_z"]].to_numpy(), b[["rot_x", "rot_y", "rot_z"]].to_numpy())
    assert np.abs(again - sph).max() < 1e-11
    assert not b[["v_x", "v_y", "v_z", "omega_x", "omega_y", "omega_z"]].to_numpy().any()
    u = opening_directions(c, n, com)
    c2, n2 = ring_frames(again, tpl)
    assert np.abs(c2 - c).max() < 1e-11 and np.abs(n2 - n).max() < 1e-11
    assert np.abs(opening_directions(c2, n2, again.mean(axis=1)) - u).max() < 1e-10


def test_read_bodies_bad_files(tmp_path):
    tpl = build_c_particle(20.0)
    com, rot, v, om = _random_bodies(tpl, 4, 2)
    p = tmp_path / "restart" / "x.bodies.parquet"
    with pytest.raises(ValueError, match="x.bodies.parquet is missing"):
        read_bodies(p)
    write_bodies(p, [1, 2, 3, 4], {"com": com, "rot": rot, "v": v, "omega": om}, step=5, box=([0] * 3, [1] * 3),
                 num_spheres=tpl.num_spheres, source="test")
    df, meta = read_bodies(p)
    assert meta["step"] == 5 and list(df["mol"]) == [1, 2, 3, 4]
    bad = df.copy()
    bad.loc[1, "mol"] = 1
    bad.to_parquet(p)
    with pytest.raises(ValueError, match="molecule ID twice"):
        read_bodies(p)
    bad = df.copy()
    bad.loc[0, "v_x"] = np.nan
    bad.to_parquet(p)
    with pytest.raises(ValueError, match="non-finite"):
        read_bodies(p)
    df.drop(columns="rot_y").to_parquet(p)
    with pytest.raises(ValueError, match="missing columns rot_y"):
        read_bodies(p)
    assert bodies_path(tmp_path / "restart" / "t1.000000.restart").name == "t1.000000.bodies.parquet"


# --------------------------------------------------------------------------------- LAMMPS
@pytest.fixture(scope="module")
def shaken8(tmp_path_factory):
    """A poured, shaken run of 8 particles (t = 0, 0.02 s), as in test_dem_lift."""
    _lammps()
    from test_dem import SMALL

    from tanglenet.dem import DemConfig, run_dem

    out = tmp_path_factory.mktemp("portable") / "run"
    cfg = DemConfig(**dict(SMALL, theta=20.0, n=8, times=(0.0, 0.02), dump=False))
    run_dem(cfg, out, progress=False)
    return out, cfg


@pytest.mark.dem
def test_rebuild_places_spheres_and_velocities_of_the_restart(shaken8, tmp_path):
    """Every restart has its bodies table; LAMMPS started from the table has every sphere where
    the restart has it (< 1e-9 d) with its velocity (< 1e-9 d/tau), the same molecule IDs, step and
    container phase."""
    from tanglenet.dem.run import DemRun, read_state

    out, cfg = shaken8
    state = read_state(out)
    rel = state["snapshots"][-1]["restart"]
    assert bodies_path(out / rel).exists()
    views = []
    for kind in ("restart", "bodies"):
        work = tmp_path / kind
        shutil.copytree(out, work)
        if kind == "bodies":
            (work / rel).unlink()
        r = DemRun.from_folder(work, progress=False)
        r._start_lammps()
        assert r.open_restart(work / rel, shake_start=state["shake_start"]) == kind
        r.cmd("run 0 post no")
        views.append((r.step, float(r.lmp.extract_variable("zw")), *r.sphere_array("v")))
        r.close()
    (s_a, z_a, m_a, x_a, v_a), (s_b, z_b, m_b, x_b, v_b) = views
    assert s_a == s_b == state["snapshots"][-1]["step"] and z_a == pytest.approx(z_b, abs=1e-12)
    assert (m_a == m_b).all()
    assert np.abs(x_a - x_b).max() < 1e-9
    assert np.abs(v_a - v_b).max() < 1e-9 and np.abs(v_a).max() > 1e-3   # (it was moving)


@pytest.mark.dem
def test_run_and_lift_resume_from_bodies_alone(shaken8, tmp_path):
    """With every restart file removed a run shakes on to a later time, and a lift killed after
    its first cluster resumes from the bodies table of that cluster: sizes still sum to N."""
    from tanglenet.dem import run_dem
    from tanglenet.dem.lift import lift_clusters
    from tanglenet.dem.run import Interrupted

    out, cfg = shaken8
    work = tmp_path / "run"
    shutil.copytree(out, work)
    for p in (work / "restart").glob("*.restart"):
        p.unlink()
    res = run_dem(cfg.replace(times=(0.0, 0.02, 0.04)), work, progress=False)
    assert [round(t, 9) for t in res.observables.t] == [0.0, 0.02, 0.04]
    row = res.observables.iloc[-1]
    assert row.fraction_inside == 1.0 and row.n == 8
    with pytest.raises(Interrupted):
        lift_clusters(work, progress=False, stop_after=1)
    lift = work / "lift_t0.040000"
    for p in (work / "restart").glob("*.restart"):
        p.unlink()
    state = json.loads((lift / "lift_state.json").read_text())
    assert len(state["clusters"]) == 1 and bodies_path(work / state["restart"]).exists()
    done = lift_clusters(work, progress=False)
    assert sum(done.summary["cluster_sizes"]) == 8
    assert sorted(pd.read_parquet(done.out / "members.parquet").particle) == list(range(8))
    # the clusters of a lift of the same snapshot in one go (with its restarts; 8 particles: not chaotic)
    whole = shutil.copytree(out, tmp_path / "whole")
    res = run_dem(cfg.replace(times=(0.0, 0.02, 0.04)), whole, progress=False)
    assert res.observables.iloc[-1].S1 == row.S1
    assert lift_clusters(whole, t=0.04, progress=False).summary["cluster_sizes"] == done.summary["cluster_sizes"]


@pytest.mark.dem
def test_a_shipped_run_restored_gives_back_its_snapshot(tmp_path):
    """A shipped N = 500 run restored (bodies from its tables, no restart) and rebuilt in LAMMPS:
    the ring centres and normals from the rebuilt spheres are the shipped ones (< 1e-9 d) and so is
    the Hopf network; the restored folder refuses to be restored over."""
    _lammps()
    from tanglenet.dem.run import DemRun, in_container_network, read_state
    from tanglenet.dem.shipped import shipped_root

    src = shipped_root() / "n500_theta46_r0"
    out = tmp_path / "restored"
    state = restore_shipped(src, out)
    snap = state["snapshots"][0]
    assert not (out / snap["restart"]).exists() and bodies_path(out / snap["restart"]).exists()
    assert json.loads((out / "manifest.json").read_text())["restored_from"]["shipped"] == "n500_theta46_r0"
    r = DemRun.from_folder(out, progress=False)
    r._start_lammps()
    assert r.open_restart(out / snap["restart"], shake_start=read_state(out)["shake_start"]) == "bodies"
    mols, sph = r.sphere_array()
    r.close()
    table = pd.read_parquet(src / "snapshots" / "t0.000000.parquet")
    assert (mols == table["mol"].to_numpy()).all()
    c, n = ring_frames(sph, r.layout.template)
    assert np.abs(c - table[["x", "y", "z"]].to_numpy()).max() < 1e-9
    assert np.abs(n - table[["nx", "ny", "nz"]].to_numpy()).max() < 1e-9
    edges = in_container_network(c, n, ring_radius=r.layout.template.ring_radius)
    shipped = pd.read_parquet(src / "networks" / "t0.000000.parquet")
    assert edges.tolist() == shipped[["i", "j"]].to_numpy().tolist()
    with pytest.raises(ValueError, match="not empty"):
        restore_shipped(src, out)
    with pytest.raises(ValueError, match="not a shipped run"):
        restore_shipped(tmp_path, tmp_path / "x")


def test_cli_dem_restore(tmp_path, capsys):
    """`tanglenet dem restore NAME --out DIR` makes the folder; an unknown name lists the shipped ones;
    a non-empty folder is refused and left as it was (exit 2)."""
    from tanglenet.cli.main import main

    out = tmp_path / "r"
    assert main(["dem", "restore", "n500_theta98_r0", "--out", str(out)]) == 0
    assert "snapshots at t = 0, 0.5, 1, 2, 4, 8 s" in capsys.readouterr().out
    assert len(list((out / "restart").glob("*.bodies.parquet"))) == 6
    before = (out / "state.json").read_bytes()
    assert main(["dem", "restore", "n500_theta98_r0", "--out", str(out)]) == 2
    assert "not empty" in capsys.readouterr().err and (out / "state.json").read_bytes() == before
    assert main(["dem", "restore", "n9_theta1", "--out", str(tmp_path / "x")]) == 2
    err = capsys.readouterr().err
    assert "no shipped run 'n9_theta1'" in err and "n4000_theta20_r0" in err


def test_restore_upto_keeps_the_earlier_snapshots(tmp_path, capsys):
    """`--upto 2` keeps t <= 2 s (state, tables, observables rows); before the first snapshot is an error."""
    from tanglenet.cli.main import main

    out = tmp_path / "r"
    assert main(["dem", "restore", "n500_theta98_r0", "--out", str(out), "--upto", "2"]) == 0
    state = json.loads((out / "state.json").read_text())
    assert [s["t"] for s in state["snapshots"]] == [0.0, 0.5, 1.0, 2.0]
    assert state["restart"] == "restart/t2.000000.restart"
    assert sorted(p.name for p in (out / "snapshots").iterdir())[-1] == "t2.000000.parquet"
    assert len(list((out / "networks").iterdir())) == 4
    assert pd.read_csv(out / "observables.csv").t.tolist() == [0.0, 0.5, 1.0, 2.0]
    capsys.readouterr()
    assert main(["dem", "restore", "n500_theta98_r0", "--out", str(tmp_path / "e"), "--upto", "-1"]) == 2
    assert "upto = -1.0 s lies before the first snapshot" in capsys.readouterr().err


@pytest.mark.dem
@pytest.mark.parametrize("without_restarts, kill_at", [(False, 2), (True, 1)])
def test_a_lift_killed_mid_pull_resumes_that_pull(shaken8, tmp_path, monkeypatch, without_restarts, kill_at):
    """With a pull checkpoint at every check, a lift killed right after one of them resumes the same
    pull (same hook, steps counted on), from its restart or, with the restarts removed, from its bodies
    table; the clusters are those of a lift in one go (8 particles: not chaotic at this size).  From the
    bodies table the contact histories start from zero: resumed at the first checkpoint the lift is the
    same, resumed at the second it is not (sizes 2 1 2 1 1 1 against 2 2 1 1 1 1, measured), so that
    case is resumed at the first.  Killed at the second, only the slot the state names is left."""
    from tanglenet.dem.lift import _Lift, lift_clusters
    from tanglenet.dem.run import Interrupted

    out, _ = shaken8
    monkeypatch.setattr(_Lift, "pull_checkpoint_s", 0.0)
    whole = lift_clusters(shutil.copytree(out, tmp_path / "whole"), progress=False)
    work = shutil.copytree(out, tmp_path / "cut")
    original = _Lift._pull_checkpoint

    calls = []

    def cut(self, pull, max_rise, *, wall_s):
        original(self, pull, max_rise, wall_s=wall_s)
        calls.append(pull.checks)
        if len(calls) == kill_at:
            raise Interrupted(f"killed after pull checkpoint {kill_at} (test)")

    monkeypatch.setattr(_Lift, "_pull_checkpoint", cut)
    with pytest.raises(Interrupted):
        lift_clusters(work, progress=False)
    monkeypatch.setattr(_Lift, "_pull_checkpoint", original)
    state = json.loads((work / "lift_t0.020000" / "lift_state.json").read_text())
    pull = state["pull"]
    assert pull["checks"] >= 1 and pull["steps"] > 0 and pull["physical"]
    # the two slots of a pull checkpoint in turn: only the one the state names is left
    assert [p.name for p in (work / "restart").glob("*_pull*.restart")] == [pull["restart"].split("/")[-1]]
    assert pull["restart"].endswith(("_pull.restart", "_pull_b.restart"))
    assert bodies_path(work / pull["restart"]).exists()
    if without_restarts:
        for p in (work / "restart").glob("*.restart"):
            p.unlink()
    done = lift_clusters(work, progress=False)
    assert sum(done.summary["cluster_sizes"]) == 8
    assert done.summary["cluster_sizes"] == whole.summary["cluster_sizes"]
    first = done.clusters.iloc[len(state["clusters"])]
    assert first.hook_mol == pull["hook_mol"] and first.steps > pull["steps"]
    assert "pull" not in json.loads((work / "lift_t0.020000" / "lift_state.json").read_text())


@pytest.mark.dem
def test_a_lift_refuses_a_run_folder_another_process_writes(shaken8, tmp_path):
    """Two lifts of one folder would write one lift_state.json: the second stops with a clear error
    (the folder lock of `dem run`), and the folder's files are left as they were."""
    from tanglenet.dem import DemError
    from tanglenet.dem.lift import lift_clusters
    from tanglenet.io import folder_lock

    out, _ = shaken8
    work = shutil.copytree(out, tmp_path / "run")
    before = (work / "state.json").read_bytes()
    with folder_lock(work):
        with pytest.raises(DemError, match="being written by another process"):
            lift_clusters(work, progress=False)
    assert not (work / "lift_t0.020000").exists() and (work / "state.json").read_bytes() == before
