"""One place builds the theta x replica runs of a DEM batch (:func:`tanglenet.dem.config.replica_configs`):
``tanglenet dem run`` and the DEM stage of ``tanglenet reproduce`` get exactly the configs (seeds, spawn
keys, folders) that their own loops built before (the loops are copied here from main at 9e99478).
No LAMMPS needed: the runs are intercepted before they start."""

import pytest

from tanglenet.cli import dem_cmd
from tanglenet.cli.main import main
from tanglenet.dem.config import DemConfig, replica_configs
from tanglenet.study import dem as study_dem


def _old_cli_specs(base, thetas, n, t_list, entropy, replicas, out):
    """The loop of cli/dem_cmd.py `run` at 9e99478."""
    specs = []
    single = len(thetas) == 1 and replicas == 1
    for p, th in enumerate(thetas):
        for r in range(replicas):
            d = dict(base, theta=th, n=n, times=t_list, seed=entropy)
            if not single:
                d["spawn_key"] = [p, r]
            cfg = DemConfig.from_dict(d)
            folder = out if single else out / f"theta{cfg.theta:g}_r{r}"
            specs.append((cfg, folder))
    return specs


def _old_stage_specs(sc, seed, out, scale):
    """The loop of study/dem.py `reproduce_stage` at 9e99478."""
    specs = []
    for p, theta in enumerate(sc.thetas):
        cfg = DemConfig.from_dict(dict(sc.config, theta=theta, n=sc.n, times=sc.times, seed=int(seed),
                                       spawn_key=[p, 0]))
        specs.append({"config": cfg.to_dict(), "out": str(out / f"theta{theta:g}_r0"), "ranks": 1,
                      "progress": scale == "full", "lift_times": list(sc.lift_times)})
    return specs


class _Stop(Exception):
    pass


@pytest.mark.parametrize("thetas, replicas, base", [
    ([72.0], 1, {}),
    ([72.0], 1, {"spawn_key": [4], "bottom_diameter": 20.0}),  # a single run keeps the --config spawn key
    ([20.0, 112.0], 1, {}),
    ([20.0, 112.5], 3, {"bottom_diameter": 20.0, "spawn_key": [9, 9]}),
    ([72], 2, {}),
])
def test_replica_configs_equal_the_command_lines_old_loop(tmp_path, thetas, replicas, base):
    old = _old_cli_specs(base, thetas, 40, [0.0, 0.5], 1234, replicas, tmp_path)
    single = len(thetas) == 1 and replicas == 1
    new = [(cfg, tmp_path if single else tmp_path / name)
           for cfg, name in replica_configs(base, thetas, n=40, times=[0.0, 0.5], seed=1234, replicas=replicas,
                                            spawn_keys=not single)]
    assert [(c.to_dict(), f) for c, f in new] == [(c.to_dict(), f) for c, f in old]
    assert len({c.spawn_key for c, _ in new}) == len(new) or single


@pytest.mark.parametrize("scale", ["tiny", "quick", "full"])
def test_reproduce_stage_specs_are_unchanged(tmp_path, monkeypatch, scale):
    seen = []

    def fake_run_workers(specs, jobs):
        seen.extend(specs)
        raise _Stop

    monkeypatch.setattr(study_dem, "run_workers", fake_run_workers)
    with pytest.raises(_Stop):
        study_dem.reproduce_stage(tmp_path, scale=scale, seed=20261213)
    assert seen == _old_stage_specs(study_dem.DEM_SCALES[scale], 20261213, tmp_path, scale)
    assert [tuple(s["config"]["spawn_key"]) for s in seen] == [(p, 0) for p in range(len(seen))]


@pytest.mark.parametrize("extra", [[], ["--theta", "20,112", "--replicas", "2"], ["--replicas", "3"]])
def test_dem_run_specs_are_unchanged(tmp_path, monkeypatch, capsys, extra):
    seen = []

    def fake_side_by_side(specs, **kw):
        seen.extend(specs)
        raise _Stop

    def fake_run_dem(cfg, folder, progress):
        seen.append((cfg, folder))
        raise _Stop

    monkeypatch.setattr(dem_cmd, "_run_side_by_side", fake_side_by_side)
    monkeypatch.setattr(dem_cmd, "_lammps_or_fail", lambda: None)
    monkeypatch.setattr(dem_cmd, "run_dem", fake_run_dem)
    out = tmp_path / "o"
    with pytest.raises(_Stop):
        main(["--debug", "dem", "run", "--n", "10", "--times", "0,0.1", "--seed", "77", "--no-progress", "--out",
              str(out), *extra])
    thetas = [20.0, 112.0] if "--theta" in extra else [DemConfig.theta]
    replicas = int(extra[extra.index("--replicas") + 1]) if "--replicas" in extra else 1
    old = _old_cli_specs({}, thetas, 10, [0.0, 0.1], 77, replicas, out)
    assert [(c.to_dict(), f) for c, f in seen] == [(c.to_dict(), f) for c, f in old]
