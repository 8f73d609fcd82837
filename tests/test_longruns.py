"""The long-run tools of longruns/: keep_latest.py (what it prunes before a long run's state is committed),
pack_restarts.py (which restarts travel to the next machine), stop_at_checkpoint.py (stopping after a commit),
ship.py (a lift made in a twin folder joins its run only if both hold the same state)."""

import importlib.util
import json
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def _load(name):
    """A script of longruns/ as a module."""
    spec = importlib.util.spec_from_file_location(name, ROOT / "longruns" / f"{name}.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _keep_latest():
    return _load("keep_latest").keep_latest


def test_keep_latest_prunes_only_earlier_clusters(tmp_path):
    """Bodies tables of clusters before the one lift_state.json names go; the named one, a later one
    (being committed), the relaxed state, the snapshots' and every other file stay."""
    run = tmp_path / "run"
    (run / "restart").mkdir(parents=True)
    (run / "lift_t0.000000").mkdir()
    (run / "lift_t0.000000" / "lift_state.json").write_text(
        json.dumps({"restart": "restart/lift_t0.000000_00003.restart", "clusters": []}))
    names = [f"lift_t0.000000_{k:05d}.bodies.{ext}" for k in range(6) for ext in ("parquet", "json")]
    names += ["lift_t0.000000_relaxed.bodies.parquet", "t0.000000.bodies.parquet", "t0.000000.bodies.json",
              "lift_t1.000000_00000.bodies.parquet", "lift_t0.000000_00001.restart"]
    for n in names:
        (run / "restart" / n).write_text("x")
    removed = _keep_latest()(run)
    assert sorted(p.name for p in removed) == sorted(f"lift_t0.000000_{k:05d}.bodies.{e}" for k in range(3)
                                                    for e in ("parquet", "json"))
    left = {p.name for p in (run / "restart").iterdir()}
    assert {"lift_t0.000000_00003.bodies.parquet", "lift_t0.000000_00004.bodies.json",
            "lift_t0.000000_relaxed.bodies.parquet", "t0.000000.bodies.parquet",
            "lift_t1.000000_00000.bodies.parquet",   # a lift with no state file: untouched
            "lift_t0.000000_00001.restart"} <= left
    assert _keep_latest()(run) == []   # nothing more to prune


def test_pack_restarts_carries_only_what_a_resume_reads_and_unpack_restores_it_byte_for_byte(tmp_path):
    """pack: a gz for the pull's half-way restart of an unfinished lift (not its last cluster's), for
    the snapshot a lift without a cluster yet starts from, none for a finished lift or for the run's own
    restart once it is lifted and has no shaking left; stale gz removed.  unpack: the restart back,
    identical, never over an existing one."""
    pr = _load("pack_restarts")
    run = tmp_path / "run"
    (run / "restart").mkdir(parents=True)
    (run / "state.json").write_text(json.dumps({"restart": "restart/t0.000000.restart", "snapshots": []}))
    lifts = {"lift_t0.000000": {"restart": "restart/lift_t0.000000_00003.restart", "done": False,
                                "pull": {"restart": "restart/lift_t0.000000_pull_b.restart"}},
             "lift_t1.000000": {"restart": None, "done": False},
             "lift_t2.000000": {"restart": "restart/lift_t2.000000_00009.restart", "done": True}}
    for name, ls in lifts.items():
        (run / name).mkdir()
        (run / name / "lift_state.json").write_text(json.dumps(ls))
        (run / name / "lift_config.json").write_text(json.dumps(
            {"snapshot_restart": f"restart/t{name[6:]}.restart"}))
    payload = {n: bytes(range(256)) * (k + 3) for k, n in enumerate(
        ["t0.000000", "t1.000000", "lift_t0.000000_00003", "lift_t0.000000_pull_b", "lift_t2.000000_00009"])}
    for n, data in payload.items():
        (run / "restart" / f"{n}.restart").write_bytes(data)
    (run / "restart" / "old_checkpoint.restart.gz").write_bytes(b"stale")
    assert pr.needed(run) == {"restart/lift_t0.000000_pull_b.restart", "restart/t1.000000.restart"}
    pr.pack(run)
    gz = sorted(p.name for p in (run / "restart").glob("*.gz"))
    assert gz == ["lift_t0.000000_pull_b.restart.gz", "t1.000000.restart.gz"]
    assert pr.pack(run) == []       # up to date: nothing rewritten
    for n in ("lift_t0.000000_pull_b", "t1.000000"):
        (run / "restart" / f"{n}.restart").unlink()     # a new machine: no restarts
    (run / "restart" / "t1.000000.restart").write_bytes(b"made here")   # but one made here stays
    pr.unpack(run)
    assert (run / "restart" / "lift_t0.000000_pull_b.restart").read_bytes() == payload["lift_t0.000000_pull_b"]
    assert (run / "restart" / "t1.000000.restart").read_bytes() == b"made here"


def test_stop_at_checkpoint_stops_right_after_a_commit_or_at_the_deadline(tmp_path):
    """Two fake long runs (named like the real ones: a `shake_on.py` and a `tanglenet ... lift`, each
    started in its own session): the one that commits its state is stopped right after, the one that
    does not is stopped at the deadline; both are gone afterwards."""
    import datetime as dt
    import subprocess
    import sys

    mod = _load("stop_at_checkpoint")
    lr = tmp_path / "longruns"
    for name in ("committing", "silent"):
        (lr / name).mkdir(parents=True)
        (lr / name / "state.json").write_text("{}")
    (lr / "committing" / "lift_t0.000000").mkdir()
    (lr / "committing" / "lift_t0.000000" / "lift_state.json").write_text("{}")
    fake = ("import os, sys, time\n"
            "run = sys.argv[-1]\n"
            "time.sleep(1.5)\n"
            "if run.endswith('committing'):\n"
            "    p = os.path.join(run, 'lift_t0.000000', 'lift_state.json')\n"
            "    open(p + '.tmp', 'w').write('{\"k\": 1}'); os.replace(p + '.tmp', p)\n"
            "time.sleep(60)\n")
    (tmp_path / "shake_on.py").write_text(fake)
    (tmp_path / "tanglenet").write_text(fake)
    procs = [subprocess.Popen([sys.executable, str(tmp_path / "tanglenet"), "dem", "lift", "longruns/committing"],
                              cwd=tmp_path, start_new_session=True),
             subprocess.Popen([sys.executable, str(tmp_path / "shake_on.py"), "longruns/silent"],
                              cwd=tmp_path, start_new_session=True)]
    try:
        found = mod.running(lr)
        assert sorted(found.values()) == [lr / "committing", lr / "silent"]
        deadline = dt.datetime.now(dt.timezone.utc) + dt.timedelta(seconds=5)
        outcome = mod.watch(found, deadline, poll=0.2)
        assert outcome["committing"] == "stopped right after lift_t0.000000/lift_state.json was committed"
        assert outcome["silent"].startswith("stopped at the deadline")
        for p in procs:
            assert p.wait(timeout=10) != 0      # killed by the signal
    finally:
        for p in procs:
            if p.poll() is None:
                p.kill()


def _run_folder(root, name, value):
    """A run folder with a t = 1 s snapshot and network table holding ``value`` and a finished lift."""
    import pandas as pd
    run = root / name
    for sub in ("snapshots", "networks"):
        (run / sub).mkdir(parents=True)
        pd.DataFrame({"a": [value, 2.0]}).to_parquet(run / sub / "t1.000000.parquet")
    lift = run / "lift_t1.000000"
    lift.mkdir()
    (lift / "summary.json").write_text(json.dumps({"t": 1.0, "S1": 0.5}))
    (lift / "clusters.csv").write_text(f"cluster,size\n0,{name}\n")
    return run


def test_ship_adopts_a_twin_lift_only_of_the_same_state(tmp_path):
    """adopt_lift copies a finished lift of a twin folder into a run whose snapshot and network at
    the lift's time are equal table for table (replacing an unfinished lift of that time), returns
    False when the run has one finished already, and refuses a twin of another state or an
    unfinished lift, copying nothing."""
    import pytest
    adopt = _load("ship").adopt_lift
    twin = _run_folder(tmp_path, "twin", 1.0)
    run = tmp_path / "run"
    for sub in ("snapshots", "networks"):
        (run / sub).mkdir(parents=True)
        (run / sub / "t1.000000.parquet").write_bytes((twin / sub / "t1.000000.parquet").read_bytes())
    (run / "lift_t1.000000").mkdir()
    (run / "lift_t1.000000" / "lift_state.json").write_text("{}")   # an unfinished lift of that time
    assert adopt(run, twin / "lift_t1.000000") is True
    assert (run / "lift_t1.000000" / "clusters.csv").read_text() == "cluster,size\n0,twin\n"
    assert not (run / "lift_t1.000000" / "lift_state.json").exists()
    assert adopt(run, twin / "lift_t1.000000") is False   # already there
    other = _run_folder(tmp_path, "other", 1.5)
    fresh = tmp_path / "fresh"
    for sub in ("snapshots", "networks"):
        (fresh / sub).mkdir(parents=True)
        (fresh / sub / "t1.000000.parquet").write_bytes((twin / sub / "t1.000000.parquet").read_bytes())
    with pytest.raises(ValueError, match="lift of another state"):
        adopt(fresh, other / "lift_t1.000000")
    (twin / "lift_t1.000000" / "summary.json").unlink()
    with pytest.raises(ValueError, match="not a finished lift"):
        adopt(fresh, twin / "lift_t1.000000")
    assert not (fresh / "lift_t1.000000").exists()
