"""longruns/keep_latest.py: what it prunes before a long run's state is committed, and what it keeps."""

import importlib.util
import json
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def _keep_latest():
    spec = importlib.util.spec_from_file_location("keep_latest", ROOT / "longruns" / "keep_latest.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod.keep_latest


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
