"""The faster DEM input: its parameters, bad input, the sequential pour and checkpoint restarts."""

import json
import os

import numpy as np
import pandas as pd
import pytest
from scipy.spatial import cKDTree
from scipy.spatial.transform import Rotation

from tanglenet.dem import DemConfig
from tanglenet.dem.config import stored_config
from tanglenet.dem.inputs import build_layout, contact_commands, interaction_commands, sequential_pour
from tanglenet.random import make_rng


def test_first_wave_is_the_first_wave_input():
    old = DemConfig.first_wave(theta=20.0)
    assert (old.contact_style, old.stiffness, old.timestep, old.pour_method) == ("granular", 2e5, 5e-4, "lammps")
    new = DemConfig(theta=20.0)
    # the contact is resolved by as many steps as before: t_c / dt ~ 10
    assert old.contact_time / old.timestep == pytest.approx(new.contact_time / new.timestep, rel=0.06)
    # a manifest written before the new parameters existed reads back as the first wave's input
    legacy = {k: v for k, v in old.to_dict().items() if k not in ("contact_style", "pour_method", "max_overlap",
                                                                     "accelerator", "threads", "checkpoint_s")}
    assert stored_config(legacy).contact_style == "granular" and stored_config(legacy).pour_method == "lammps"


def test_both_contact_styles_write_the_same_law():
    lay = build_layout(DemConfig(theta=20.0, n=50))
    g = contact_commands(DemConfig(theta=20.0, n=50), lay)
    h = contact_commands(DemConfig(theta=20.0, n=50, contact_style="hooke/history"), lay)
    assert g[0] == "pair_style granular" and "coeff_restitution" in g[1]
    kn, kt, gn, gt, mu, flag = (float(x) for x in h[0].split()[2:])
    assert (kn, mu, flag) == (2e5, 0.4, 1.0) and kt == pytest.approx(2e5 * 2 / 7) and gt == pytest.approx(gn)
    cmds = interaction_commands(DemConfig(theta=20.0, n=50, accelerator="omp", threads=2), lay)
    assert cmds[0] == "pair_style granular"


@pytest.mark.parametrize("changes,match", [
    ({"accelerator": "gpu"}, "accelerator = 'gpu'"),
    ({"threads": 2}, "threads = 2"),
    ({"threads": 0}, "threads = 0"),
    ({"contact_style": "hertz"}, "contact_style = 'hertz'"),
    ({"pour_method": "drop"}, "pour_method = 'drop'"),
    ({"timestep": 0.002}, r"contact time .* = 4\.97e-03 tau"),
    ({"max_overlap": 0.5}, "max_overlap"),
    ({"checkpoint_s": 0}, "checkpoint_s"),
])
def test_bad_parameters_are_refused_naming_the_value(changes, match):
    with pytest.raises(ValueError, match=match):
        DemConfig(**changes)


def test_too_soft_a_spring_is_refused_with_the_overlap():
    from tanglenet.dem.run import DemRun

    cfg = DemConfig(theta=20.0, n=4000, stiffness=200.0, timestep=0.01)
    with pytest.raises(ValueError, match=r"stiffness = 200.0: the estimated mean static overlap .* is 0\.\d+ d"):
        DemRun(cfg, "/nonexistent/never-created")
    assert not os.path.exists("/nonexistent/never-created")


def test_sequential_pour_places_non_overlapping_particles_reproducibly():
    lay = build_layout(DemConfig(theta=20.0, n=300))
    c1, r1 = sequential_pour(lay, 300, make_rng(7))
    c2, r2 = sequential_pour(lay, 300, make_rng(7))
    assert np.array_equal(c1, c2) and np.array_equal(r1, r2)
    body = lay.template.positions - lay.template.centre_of_mass
    x = np.stack([Rotation.from_rotvec(v).apply(body) + c for c, v in zip(c1, r1)])
    owner = np.repeat(np.arange(300), len(body))
    pairs = cKDTree(x.reshape(-1, 3)).query_pairs(1.0 - 1e-9, output_type="ndarray")
    assert not np.any(owner[pairs[:, 0]] != owner[pairs[:, 1]])
    rho = np.hypot(c1[:, 0], c1[:, 1])
    assert rho.max() <= lay.insert_radius and lay.insert_zlo <= c1[:, 2].min() and c1[:, 2].max() <= lay.insert_zhi
    # orientations isotropic: <|n_z|> = 1/2 with s.e. 0.289/sqrt(300) = 0.017 (3 s.e. allowed; the
    # first wave's create_atoms pour gave 0.596 +- 0.008 for 1500 particles, docs/dem.md)
    normals = Rotation.from_rotvec(r1).apply([0.0, 0.0, 1.0])
    assert abs(np.abs(normals[:, 2]).mean() - 0.5) < 0.05
    assert np.linalg.norm(normals.mean(axis=0)) < 0.15
    with pytest.raises(ValueError, match="only .* of 5000 C-particles fit"):
        sequential_pour(lay, 5000, make_rng(7), max_tries=20)


def _cli(args, capsys):
    from tanglenet.cli.main import main

    code = main(args)
    out = capsys.readouterr()
    return code, out.out + out.err


TOO_MANY = str((os.cpu_count() or 1) + 1)  # one more than this machine has, whatever it has


@pytest.mark.parametrize("extra,match", [
    (["--threads", TOO_MANY], "cores"),
    (["--mpi", TOO_MANY], "cores"),
    (["--threads", "0"], "--threads"),
    (["--jobs", "0"], "--jobs"),
    (["--launcher", " "], "--launcher"),
])
def test_cli_refuses_bad_speed_options(tmp_path, capsys, extra, match):
    out = tmp_path / "run"
    code, text = _cli(["dem", "run", "--n", "10", "--times", "0", "--out", str(out), *extra], capsys)
    assert code == 2, text
    assert match in text and len(text.strip().splitlines()) == 1
    assert not out.exists()


def test_cli_refuses_a_bad_config_value(tmp_path, capsys):
    cfg = tmp_path / "c.json"
    for bad, match in (({"accelerator": "cuda"}, "accelerator = 'cuda'"), ({"stiffness": 50.0, "timestep": 0.02},
                                                                           "overlap")):
        cfg.write_text(json.dumps(bad))
        code, text = _cli(["dem", "run", "--n", "4000", "--theta", "20", "--times", "0", "--out",
                           str(tmp_path / "r"), "--config", str(cfg)], capsys)
        assert code == 2 and match in text and len(text.strip().splitlines()) == 1, text
        assert not (tmp_path / "r").exists()


def _killed_at_checkpoint(monkeypatch, cfg, out, which: str, count: int):
    """Run ``cfg`` into ``out`` and kill it (raise Interrupted) right after its ``count``-th
    checkpoint of kind ``which`` ("checkpoint" while shaking, "settling" while settling); returns
    (state.json then, the steps of those checkpoints)."""
    from tanglenet.dem import run_dem
    from tanglenet.dem.run import DemRun, Interrupted

    real, calls = DemRun._checkpoint, []

    def killed(self, state, step, name="checkpoint"):
        result = real(self, state, step, name)
        if name == which:
            calls.append(step)
            if len(calls) == count:
                raise Interrupted(f"killed after checkpoint {count} of kind {which} (test)")
        return result

    monkeypatch.setattr(DemRun, "_checkpoint", killed)
    with pytest.raises(Interrupted):
        run_dem(cfg, out, progress=False)
    monkeypatch.setattr(DemRun, "_checkpoint", real)
    return json.loads((out / "state.json").read_text()), calls


@pytest.mark.dem
def test_a_run_killed_between_snapshots_resumes_from_its_checkpoint(tmp_path, monkeypatch):
    """Checkpoint restarts while shaking (here after every 100-step chunk): a run killed after its
    second checkpoint resumes from it, not from the last snapshot, and ends where a run in one go
    ends."""
    from tanglenet.dem.engine import LammpsMissing, import_lammps

    try:
        import_lammps()
    except LammpsMissing as exc:  # pragma: no cover
        pytest.skip(str(exc))
    from test_dem import SMALL

    from tanglenet.dem import run_dem

    cfg = DemConfig(**dict(SMALL, times=(0.0, 0.03), chunk=100, checkpoint_s=1e-9, dump=False))
    whole = run_dem(cfg, tmp_path / "whole", progress=False)
    state, calls = _killed_at_checkpoint(monkeypatch, cfg, tmp_path / "cut", "checkpoint", 2)
    # the two slots in turn: the second checkpoint in the second slot, the first one's removed
    assert state["restart"] == "restart/checkpoint_b.restart" and state["checkpoint_step"] == calls[1]
    assert not list((tmp_path / "cut" / "restart").glob("checkpoint.*"))
    resumed = run_dem(cfg, tmp_path / "cut", progress=False)
    assert list(resumed.observables["step"]) == list(whole.observables["step"])
    a = pd.read_parquet(tmp_path / "whole" / "snapshots" / "t0.030000.parquet")
    b = pd.read_parquet(tmp_path / "cut" / "snapshots" / "t0.030000.parquet")
    np.testing.assert_allclose(a[["x", "y", "z", "nx", "ny", "nz"]], b[["x", "y", "z", "nx", "ny", "nz"]], atol=1e-6)
    calls_made = json.loads((tmp_path / "cut" / "timing.json").read_text())["calls"]
    assert calls_made[-1]["settle_steps"] == 0   # resumed, not poured again


@pytest.mark.dem
def test_checkpoints_lie_on_a_step_grid_whatever_the_wall_clock(tmp_path, monkeypatch):
    """A checkpoint sets the run up again (a round-off change of a chaotic trajectory), so where a run
    checkpoints must not depend on how fast the machine is: with a clock that runs 10^4 s per reading
    (a loaded machine, in the extreme) the run checkpoints at the same steps, those that cross a
    multiple of checkpoint_interval, and its snapshot is the same bit for bit.  (Before session 17 the
    interval was wall time: the slow clock checkpointed at every chunk.)"""
    import time

    from tanglenet.dem.engine import LammpsMissing, import_lammps

    try:
        import_lammps()
    except LammpsMissing as exc:  # pragma: no cover
        pytest.skip(str(exc))
    from test_dem import SMALL

    from tanglenet.dem import run_dem
    from tanglenet.dem.config import REFERENCE_ATOM_STEPS_PER_S, checkpoint_interval
    from tanglenet.dem.run import DemRun

    probe = DemConfig(**dict(SMALL, times=(0.0, 0.03), chunk=100, dump=False))
    natoms = probe.n * DemRun(probe, tmp_path / "probe").layout.template.num_spheres
    cfg = probe.replace(checkpoint_s=250 * natoms / REFERENCE_ATOM_STEPS_PER_S)   # every 250 steps
    assert checkpoint_interval(cfg.checkpoint_s, natoms) == DemRun(cfg, tmp_path / "probe").checkpoint_every() == 250
    real = DemRun._checkpoint
    steps = {}

    def recorded(self, state, step, name="checkpoint"):
        steps.setdefault(self.out.name, []).append((name, step))
        return real(self, state, step, name)

    monkeypatch.setattr(DemRun, "_checkpoint", recorded)
    run_dem(cfg, tmp_path / "quick", progress=False)
    clock = iter(range(10**9))
    monkeypatch.setattr(time, "perf_counter", lambda: 1e4 * next(clock))
    run_dem(cfg, tmp_path / "slow", progress=False)
    monkeypatch.undo()
    assert steps["quick"] == steps["slow"] and len(steps["quick"]) >= 2
    state = json.loads((tmp_path / "quick" / "state.json").read_text())
    assert any(name == "checkpoint" for name, _ in steps["quick"])   # some while shaking, not only settling
    for name, step in steps["quick"]:
        if name == "checkpoint":   # shaking: chunks of 100 steps, one checkpoint per multiple of 250 crossed
            assert step // 250 > (step - 100) // 250 and step > state["shake_start"]
    a, b = (pd.read_parquet(tmp_path / f / "snapshots" / "t0.030000.parquet") for f in ("quick", "slow"))
    pd.testing.assert_frame_equal(a, b)
    manifest = json.loads((tmp_path / "quick" / "manifest.json").read_text())
    assert manifest["checkpoint_every_steps"] == 250     # the grid is recorded with the run


@pytest.mark.dem
def test_a_run_killed_while_replacing_its_checkpoint_keeps_the_one_its_state_names(tmp_path, monkeypatch):
    """Killed after the third checkpoint's restart is written and before the state naming it is committed:
    the restart (and bodies table) that state.json names is still the one of the step it records
    (a checkpoint is written into the slot the state does not name), and the run resumes and ends
    where a run in one go ends."""
    from tanglenet.dem.engine import LammpsMissing, import_lammps

    try:
        import_lammps()
    except LammpsMissing as exc:  # pragma: no cover
        pytest.skip(str(exc))
    from test_dem import SMALL

    from tanglenet.dem import run_dem
    from tanglenet.dem.run import DemRun, Interrupted

    cfg = DemConfig(**dict(SMALL, times=(0.0, 0.03), chunk=100, checkpoint_s=1e-9, dump=False))
    out = tmp_path / "cut"
    real, seen = DemRun._commit_state, []

    def killed(self, state):
        if str(state.get("restart", "")).startswith("restart/checkpoint"):
            seen.append(state["restart"])
            if len(seen) == 3:
                raise Interrupted("killed before the state naming the new checkpoint was committed (test)")
        return real(self, state)

    monkeypatch.setattr(DemRun, "_commit_state", killed)
    with pytest.raises(Interrupted):
        run_dem(cfg, out, progress=False)
    monkeypatch.setattr(DemRun, "_commit_state", real)
    assert seen == ["restart/checkpoint.restart", "restart/checkpoint_b.restart", "restart/checkpoint.restart"]
    state = json.loads((out / "state.json").read_text())
    assert state["restart"] == "restart/checkpoint_b.restart"
    named = json.loads((out / "restart" / "checkpoint_b.bodies.json").read_text())
    newer = json.loads((out / "restart" / "checkpoint.bodies.json").read_text())
    assert named["step"] == state["checkpoint_step"] < newer["step"]
    resumed = run_dem(cfg, out, progress=False)
    whole = run_dem(cfg, tmp_path / "whole", progress=False)
    assert list(resumed.observables["step"]) == list(whole.observables["step"])


@pytest.mark.dem
def test_cli_runs_under_a_given_mpi_launcher(tmp_path, capsys):
    """`--launcher` (the recipe for a cluster: e.g. 'srun' or 'mpirun -np {ranks}') with the wheel's
    own mpiexec as the launcher: the run completes on 2 ranks and says so in its manifest."""
    from tanglenet.dem.engine import LammpsMissing, import_lammps, mpiexec_path

    try:
        import_lammps()
    except LammpsMissing as exc:  # pragma: no cover
        pytest.skip(str(exc))
    cfg = tmp_path / "small.json"
    cfg.write_text(json.dumps({"bottom_diameter": 20.0, "pour_diameter_D": 3.5, "settle_ke": 1e-3,
                               "observables": None, "dump": False}))
    out = tmp_path / "mpi"
    code, text = _cli(["dem", "run", "--theta", "72", "--n", "10", "--times", "0", "--seed", "3", "--out", str(out),
                       "--mpi", "2", "--launcher", f"{mpiexec_path()} -n {{ranks}}", "--config", str(cfg),
                       "--no-progress"], capsys)
    assert code == 0, text
    assert json.loads((out / "manifest.json").read_text())["ranks"] == 2
    assert len(pd.read_csv(out / "observables.csv")) == 1


def test_ship_run_copies_the_compact_tables_only(tmp_path):
    from tanglenet.dem.shipped import ship_run, shipped_runs

    run = tmp_path / "run"
    for sub in ("snapshots", "networks", "restart", "dump", "lift_t0.000000", "lift_t0.500000"):
        (run / sub).mkdir(parents=True)
    (run / "manifest.json").write_text(json.dumps({"entropy": 5, "params": {"n": 3, "theta": 20.0},
                                                   "git_revision": "abc", "lammps_version": 20250722}))
    (run / "state.json").write_text(json.dumps({"snapshots": [{"t": 0.0}, {"t": 0.5}]}))
    (run / "observables.csv").write_text("t,S1\n0,0.5\n0.5,0.6\n")
    for t in ("t0.000000", "t0.500000"):
        pd.DataFrame({"x": [1.0]}).to_parquet(run / "snapshots" / f"{t}.parquet")
        pd.DataFrame({"i": [0], "j": [1]}).to_parquet(run / "networks" / f"{t}.parquet")
    (run / "restart" / "settled.restart").write_bytes(b"x" * 1000)
    (run / "lift_t0.000000" / "summary.json").write_text("{}")
    (run / "lift_t0.000000" / "clusters.csv").write_text("size\n3\n")
    for name in ("members.parquet", "edges.parquet"):
        pd.DataFrame({"i": [0], "j": [1]}).to_parquet(run / "lift_t0.000000" / name)
    (run / "lift_t0.500000" / "clusters.csv").write_text("size\n1\n")   # unfinished: no summary
    info = ship_run(run, tmp_path / "ship" / "r0", command="tanglenet dem run ...")
    dest = tmp_path / "ship" / "r0"
    assert info["times"] == [0.0, 0.5] and info["lifts"] == ["lift_t0.000000"] and info["entropy"] == 5
    assert (dest / "snapshots" / "t0.000000.parquet").exists() and (dest / "lift_t0.000000" / "clusters.csv").exists()
    assert not (dest / "restart").exists() and not (dest / "dump").exists() and not (dest / "lift_t0.500000").exists()
    assert [r["entropy"] for r in shipped_runs(tmp_path / "ship")] == [5]
    ship_run(run, dest)   # shipping the same run again replaces its copy
    other = tmp_path / "other"
    other.mkdir()
    (other / "notes.txt").write_text("mine")
    with pytest.raises(ValueError, match="something other than a shipped copy"):
        ship_run(run, other)
    assert (other / "notes.txt").read_text() == "mine"


@pytest.mark.dem
def test_a_run_killed_while_settling_resumes_from_its_settling_checkpoint(tmp_path, monkeypatch):
    """Checkpoints also while the pour settles (an N = 4000 settle takes most of an hour): killed
    after its first one, the run goes on from it (no new pour) and settles at the same step, with
    the same packing, as a run in one go."""
    from tanglenet.dem.engine import LammpsMissing, import_lammps

    try:
        import_lammps()
    except LammpsMissing as exc:  # pragma: no cover
        pytest.skip(str(exc))
    from test_dem import SMALL

    from tanglenet.dem import run_dem

    cfg = DemConfig(**dict(SMALL, times=(0.0,), checkpoint_s=1e-9, dump=False))
    whole = run_dem(cfg, tmp_path / "whole", progress=False)
    state, _ = _killed_at_checkpoint(monkeypatch, cfg, tmp_path / "cut", "settling", 1)
    assert state["stage"] == "settling" and state["restart"] == "restart/settling.restart"
    resumed = run_dem(cfg, tmp_path / "cut", progress=False)
    assert list(resumed.observables["step"]) == list(whole.observables["step"])
    a = pd.read_parquet(tmp_path / "whole" / "snapshots" / "t0.000000.parquet")
    b = pd.read_parquet(tmp_path / "cut" / "snapshots" / "t0.000000.parquet")
    np.testing.assert_allclose(a[["x", "y", "z", "nx", "ny", "nz"]], b[["x", "y", "z", "nx", "ny", "nz"]], atol=1e-6)
