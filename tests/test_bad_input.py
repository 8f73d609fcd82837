"""Nothing a user types damages a result, exhausts the machine or ends in a traceback (issue 17).

Each case runs one command line through :func:`tanglenet.cli.main.main` in a folder prepared with
existing results (a sweep's manifest, unrelated files, input tables) and asserts the exit code, a
one-line ``tanglenet: error:`` message naming the bad value, and that no existing file changed and
nothing was created (checksums of the whole folder before and after).  Refusals happen before any
allocation or LAMMPS start, so every case takes milliseconds.
"""

import hashlib
import json
import os
import shutil
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from tanglenet.cli.main import main
from tanglenet.io import write_manifest


def _tree(root: Path) -> dict:
    """Path -> sha256 of every file (and '<dir>' for every folder) under root."""
    out = {}
    for p in sorted(root.rglob("*")):
        rel = str(p.relative_to(root))
        out[rel] = "<dir>" if p.is_dir() else hashlib.sha256(p.read_bytes()).hexdigest()
    return out


#: results of the experiment commands, made once (:func:`_results`) and copied into every world:
#: (folder, command line); their inputs are those :func:`world` writes
RESULTS = [
    ("es", ["experiment", "summarize", "d/trials.csv", "--out", "es", "--no-figures"]),
    ("es2", ["experiment", "summarize", "d/w.csv", "--out", "es2", "--no-figures"]),  # d/w.csv changes after
    ("fe", ["experiment", "fit-evolution", "d/series.csv", "--out", "fe", "--no-figures"]),
    ("vo", ["experiment", "volume", "pts.csv", "--diameter", "1", "--out", "vo"]),
    ("sim2", ["experiment", "simulate-weights", "--n-particles", "20", "--trials", "2", "--seed", "1",
              "--out", "sim2"]),
]


def _inputs(root: Path) -> None:
    """The input tables of every world: a configuration, measured weights, per-trial series, points."""
    pd.DataFrame({"x": [0.0, 0.5, 2.0], "y": [0.0, 0.0, 0.0], "z": [0.0, 0.0, 0.0],
                  "nx": [0.0, 0.0, 0.0], "ny": [0.0, 1.0, 0.0], "nz": [1.0, 0.0, 1.0]}).to_csv(root / "cfg.csv", index=False)
    pd.DataFrame({"x": [0.0, 0.5, 0.5], "y": [0.0, 0.0, 0.0], "z": [0.0, 0.0, 0.0],
                  "nx": [0.0, 0.0, 0.0], "ny": [0.0, 1.0, 1.0], "nz": [1.0, 0.0, 0.0]}).to_csv(root / "dup.csv", index=False)
    (root / "d").mkdir()
    weights = pd.DataFrame({"trial": [1, 1, 2], "theta_deg": [45.0] * 3, "t_s": [0.0] * 3, "mass_g": [10.0, 5.0, 15.0],
                            "particle_mass_g": [0.5] * 3, "n_particles": [30] * 3})
    weights.to_csv(root / "d" / "trials.csv", index=False)
    weights.to_csv(root / "d" / "w.csv", index=False)
    rng = np.random.default_rng(1)
    t = np.repeat([0.0, 1.0, 2.0, 4.0, 8.0], 3)
    series = pd.DataFrame({"t_s": t, "mean_degree": 3 + np.log1p(t) + 0.01 * rng.standard_normal(t.size),
                           "theta_deg": 45.0})
    series.to_csv(root / "d" / "series.csv", index=False)
    series.assign(mean_degree=series["mean_degree"] + 0.5).to_csv(root / "d" / "series2.csv", index=False)
    pd.DataFrame(np.random.default_rng(3).uniform(0, 4, (40, 3)), columns=["x", "y", "z"]).to_csv(
        root / "pts.csv", index=False)


@pytest.fixture(scope="module")
def _results(tmp_path_factory):
    """The RESULTS folders, made once by the commands themselves."""
    root = tmp_path_factory.mktemp("results")
    _inputs(root)
    cwd = os.getcwd()
    os.chdir(root)
    try:
        for _, args in RESULTS:
            assert main(args) == 0, args
    finally:
        os.chdir(cwd)
    return root


@pytest.fixture
def world(tmp_path, monkeypatch, _results):
    """A working folder with results a careless command could destroy."""
    monkeypatch.chdir(tmp_path)
    for name, _ in RESULTS:
        shutil.copytree(_results / name, tmp_path / name)
    # a sweep result (its manifest is what the policy reads)
    sweep = tmp_path / "R" / "x"
    sweep.mkdir(parents=True)
    write_manifest(sweep, {"models": ["ring"], "trials": 20}, 42, kind="tanglenet.sweep",
                   identity={"models": ["ring"]})
    # unrelated files
    (tmp_path / "junk").mkdir()
    (tmp_path / "junk" / "notes.txt").write_text("my notes\n")
    _inputs(tmp_path)
    # the weights es2 was made from have changed since (same path, other bytes)
    pd.read_csv("d/w.csv").assign(mass_g=[10.0, 4.0, 15.0]).to_csv("d/w.csv", index=False)
    pd.DataFrame({"i": [0], "j": [1]}).to_csv("edges.csv", index=False)
    # a simulated table made with other parameters
    (tmp_path / "sim").mkdir()
    write_manifest(tmp_path / "sim", {"command": "experiment simulate-weights", "n_particles": 20, "trials": 2,
                                      "seed": 1}, 1, kind="tanglenet.experiment.simulated")
    (tmp_path / "afile").write_text("not a folder\n")
    # manifests that are not manifests
    (tmp_path / "listman").mkdir()
    (tmp_path / "listman" / "manifest.json").write_text("[1, 2]\n")
    (tmp_path / "badman").mkdir()
    (tmp_path / "badman" / "manifest.json").write_text("{not json\n")
    # DEM configs with wrong values
    (tmp_path / "str.json").write_text(json.dumps({"restitution": "0.5"}))
    (tmp_path / "obs.json").write_text(json.dumps({"observables": "bogus"}))
    (tmp_path / "times.json").write_text(json.dumps({"times": "0,1"}))
    (tmp_path / "list.json").write_text("[1]")
    return tmp_path


CORES = os.cpu_count() or 1
DEM = ["dem", "run", "--n", "10", "--times", "0", "--seed", "1", "--no-progress"]

#: (id, command line, exit code, text the one-line message must contain)
CASES = [
    # 1. a command never writes into another command's result or into unrelated files
    ("dem-into-sweep", DEM + ["--out", "R/x"], 2, "holds a tanglenet.sweep result"),
    ("dem-into-junk", DEM + ["--out", "junk"], 2, "is not empty (notes.txt)"),
    ("dem-batch-into-sweep", DEM + ["--replicas", "2", "--out", "R/x"], 2, "holds a single result"),
    ("dem-batch-into-junk", DEM + ["--replicas", "2", "--out", "junk"], 2, "is not empty"),
    ("dem-into-file", DEM + ["--out", "afile"], 2, "is a file, not a folder"),
    ("sweep-into-junk", ["sweep", "--n", "10", "--eta", "2", "--out", "junk", "--quiet"], 2, "is not empty"),
    ("sweep-into-file", ["sweep", "--n", "10", "--eta", "2", "--out", "afile", "--quiet"], 2, "is a file"),
    ("sweep-under-file", ["sweep", "--n", "10", "--eta", "2", "--out", "afile/x", "--quiet"], 2, "is a file"),
    ("nz-into-sweep", ["nz", "--n", "10", "--out", "R/x", "--quiet"], 2, "holds a tanglenet.sweep result"),
    ("summarize-exp-into-sweep", ["experiment", "summarize", "d/trials.csv", "--out", "R/x", "--no-figures"], 2,
     "holds a tanglenet.sweep result"),
    ("simulate-into-sweep", ["experiment", "simulate-weights", "--out", "R/x"], 2, "holds a tanglenet.sweep result"),
    ("simulate-over-other-run", ["experiment", "simulate-weights", "--out", "sim", "--n-particles", "30"], 2,
     "made with other parameters"),
    ("simulate-into-junk", ["experiment", "simulate-weights", "--out", "junk"], 2, "is not empty"),
    ("volume-into-junk", ["experiment", "volume", "cfg.csv", "--diameter", "1", "--out", "junk"], 2, "is not empty"),
    # 2. an output is never an input
    ("links-over-input", ["links", "cfg.csv", "--out", "cfg.csv"], 2, "is the input cfg.csv"),
    ("links-into-folder", ["links", "cfg.csv", "--out", "junk"], 2, "is a folder"),
    ("links-into-result", ["links", "cfg.csv", "--out", "R/x/edges.csv"], 2, "result folder"),
    ("links-over-unrelated-file", ["links", "cfg.csv", "--out", "junk/notes.txt"], 2,
     "junk/notes.txt exists; give another file name, or --force"),
    ("exp-summarize-over-input", ["experiment", "summarize", "d/trials.csv", "--out", "d", "--no-figures"], 2,
     "contains the input d/trials.csv"),
    ("fit-evolution-over-input", ["experiment", "fit-evolution", "d/series.csv", "--out", "d", "--no-figures"], 2,
     "contains the input"),
    ("volume-over-input", ["experiment", "volume", "cfg.csv", "--diameter", "1", "--out", "."], 2,
     "contains the input"),
    ("volume-onto-input", ["experiment", "volume", "cfg.csv", "--diameter", "1", "--out", "cfg.csv"], 2,
     "is the input"),
    # 3. memory bounded by what the request can need, refused before allocating
    ("sweep-eta-grid", ["sweep", "--n", "10", "--eta", "1:2:1e-300", "--out", "t"], 2, "densities, more than"),
    ("sweep-trials", ["sweep", "--n", "10", "--eta", "2", "--trials", "1000000000000", "--out", "t", "--quiet"], 2,
     "the table of 1e+12 trials needs about"),
    ("sweep-huge-n", ["sweep", "--n", "1e12", "--eta", "2", "--trials", "1", "--out", "t", "--quiet"], 2,
     "needs about"),
    ("nz-eta-grid", ["nz", "--n", "10", "--eta", "0.000001:3:0.0000001", "--out", "t"], 2, "densities, more than"),
    ("nz-max-eta", ["nz", "--n", "10", "--max-eta", "1e6", "--out", "t"], 2, "default density grid"),
    ("sample-huge-n", ["sample", "--n", "1000000000000", "--eta", "2"], 2, "needs about"),
    ("analyze-huge-n", ["analyze", "edges.csv", "--n", "1000000000000"], 2, "needs about"),
    ("analyze-bin-width", ["analyze", "edges.csv", "--n", "2", "--observables", "spectrum", "--bin-width", "1e-12",
                           "--no-progress"], 2, "histogram bins"),
    ("threshold-bootstrap", ["threshold", "R/x", "--bootstrap", "1000000000000"], 2,
     "bootstrap must be an integer between 10 and 100000, got 1000000000000"),
    # 4. DEM: absurd sizes refused with the estimate
    ("dem-huge-n", ["dem", "run", "--n", "10000000", "--out", "big", "--no-progress"], 2, "needs about"),
    # 5. paths LAMMPS would read as syntax
    ("dem-star-path", DEM + ["--out", "my*run"], 2, "LAMMPS would read"),
    ("dem-quote-path", DEM + ["--out", 'my"run'], 2, "LAMMPS would read"),
    ("dem-newline-path", DEM + ["--out", "my\nrun"], 2, "LAMMPS would read"),
    # 6. errors that used to be tracebacks
    ("manifest-list", ["summarize", "listman"], 2, "listman/manifest.json is not a manifest (a JSON list"),
    ("manifest-bad-json", ["summarize", "badman"], 2, "badman/manifest.json is not valid JSON"),
    ("summarize-file", ["summarize", "afile"], 2, "afile is a file, not a result folder"),
    ("dem-config-string", DEM + ["--config", "str.json", "--out", "q"], 2, "restitution = '0.5': must be a number"),
    ("dem-config-times-string", ["dem", "run", "--config", "times.json", "--out", "q", "--no-progress"], 2,
     "times = '0,1': must be a list of numbers"),
    ("dem-config-list", DEM + ["--config", "list.json", "--out", "q"], 2, "must be a JSON object"),
    ("dem-config-folder", DEM + ["--config", "junk", "--out", "q"], 2, "is not a file"),
    ("links-missing", ["links", "nope.csv", "--out", "e.csv"], 2, "nope.csv"),
    # 7. validation before the folder is made (no folder left behind)
    ("sweep-bogus-observable", ["sweep", "--n", "10", "--eta", "2", "--observables", "bogus", "--out", "t8",
                                "--quiet"], 2, "unknown observable 'bogus'"),
    ("nz-periodic-small", ["nz", "--periodic", "--n", "10", "--out", "t9", "--quiet"], 2, "periodic box"),
    # 8. DEM config checked before hours of shaking
    ("dem-config-observables", DEM + ["--config", "obs.json", "--out", "q"], 2, "unknown observable 'bogus'"),
    # 10. duplicates, workers, jobs, periodic boxes too small for the data
    ("sweep-duplicate-eta", ["sweep", "--n", "10", "--eta", "2,2", "--out", "t", "--quiet"], 2, "duplicate densities"),
    ("nz-duplicate-eta", ["nz", "--n", "10", "--eta", "2,2", "--out", "t", "--quiet"], 2, "duplicate densities"),
    ("sweep-workers", ["sweep", "--n", "10", "--eta", "2", "--workers", str(CORES + 1), "--out", "t", "--quiet"], 2,
     f"more than the {CORES} cores"),
    ("dem-jobs-zero", DEM + ["--jobs", "0", "--out", "q"], 2, "--jobs must be >= 1"),
    ("dem-duplicate-theta", DEM + ["--theta", "72,72", "--out", "q"], 2, "--theta has duplicates"),
    ("links-duplicate-rows", ["links", "dup.csv", "--out", "e.csv"], 2, "rows 1 and 2 are the same ring"),
    ("links-periodic-box-too-small", ["links", "cfg.csv", "--out", "e.csv", "--periodic", "--box", "1.0"], 2,
     "outside the periodic box"),
    ("volume-duplicate-rows", ["experiment", "volume", "dup.csv", "--diameter", "1"], 2, "repeat a particle centre"),
    # same-kind reruns: other parameters or inputs into a result of the same command are refused (--force replaces)
    ("summarize-rerun-other-params", ["experiment", "summarize", "d/trials.csv", "--out", "es", "--no-figures",
                                      "--min-mass", "1"], 2, "made with other parameters (min_mass_g)"),
    ("summarize-rerun-other-format", ["experiment", "summarize", "d/trials.csv", "--out", "es", "--no-figures",
                                      "--format", "parquet"], 2, "made with other parameters (format)"),
    ("summarize-rerun-other-table", ["experiment", "summarize", "d/w.csv", "--out", "es", "--no-figures"], 2,
     "made with other parameters (table, table_sha256)"),
    ("summarize-rerun-changed-table", ["experiment", "summarize", "d/w.csv", "--out", "es2", "--no-figures"], 2,
     "made with other parameters (table_sha256)"),
    ("fit-rerun-other-params", ["experiment", "fit-evolution", "d/series.csv", "--out", "fe", "--no-figures",
                                "--per-trial"], 2, "made with other parameters (per_trial)"),
    ("fit-rerun-other-table", ["experiment", "fit-evolution", "d/series2.csv", "--out", "fe", "--no-figures"], 2,
     "made with other parameters (table, table_sha256)"),
    ("volume-rerun-other-params", ["experiment", "volume", "pts.csv", "--diameter", "2", "--out", "vo"], 2,
     "made with other parameters (alpha, diameter)"),
    ("simulate-rerun-other-seed", ["experiment", "simulate-weights", "--n-particles", "20", "--trials", "2",
                                   "--seed", "2", "--out", "sim2"], 2, "made with other parameters (seed)"),
]


@pytest.mark.parametrize("args, code, needle", [c[1:] for c in CASES], ids=[c[0] for c in CASES])
def test_bad_command_fails_cleanly_and_changes_nothing(world, capsys, args, code, needle):
    before = _tree(world)
    rc = main(list(args))
    err = capsys.readouterr().err
    lines = [line for line in err.splitlines() if line.strip() and not line.startswith("dem run: ")]
    assert rc == code, err
    assert len(lines) == 1 and lines[0].startswith("tanglenet: error: "), err
    assert needle in lines[0], lines[0]
    assert "Traceback" not in err
    assert _tree(world) == before  # no file changed, none created


@pytest.mark.parametrize("name", [name for name, _ in RESULTS])
def test_a_rerun_with_the_same_inputs_rewrites_identically_and_force_replaces(world, capsys, name):
    """The same command line again: exit 0, every file of the folder byte for byte the same; another
    parameter with --force: exit 0 and the manifest records the new parameters."""
    args = dict(RESULTS)[name]
    if name == "es2":  # its input changed since: the rerun is refused above; restore it
        shutil.copy("d/trials.csv", "d/w.csv")
    before = _tree(world)
    assert main(args) == 0, capsys.readouterr().err
    assert _tree(world) == before
    changed = {"es": ["--min-mass", "1"], "es2": ["--min-mass", "1"], "fe": ["--per-trial"], "vo": ["--alpha", "2"],
               "sim2": ["--seed", "2"]}[name]
    assert main(args + changed) == 2
    assert main(args + changed + ["--force"]) == 0, capsys.readouterr().err
    params = json.loads((world / name / "manifest.json").read_text())["params"]
    key, value = {"es": ("min_mass_g", 1.0), "es2": ("min_mass_g", 1.0), "fe": ("per_trial", True),
                  "vo": ("alpha", 2.0), "sim2": ("seed", 2)}[name]
    assert params[key] == value


def test_dem_run_into_a_sweep_keeps_the_sweep(world, capsys):
    """The issue's command: `dem run --out R/x` over a sweep; the sweep folder still reads as one."""
    before = (world / "R" / "x" / "manifest.json").read_bytes()
    assert main(DEM + ["--out", "R/x"]) == 2
    assert (world / "R" / "x" / "manifest.json").read_bytes() == before
    assert main(["summarize", "R/x"]) == 2
    assert "no finished trials yet" in capsys.readouterr().err  # a sweep folder, not "not a sweep folder"


def test_dem_estimate_refuses_absurd_runs_unless_confirmed(monkeypatch):
    """Beyond the time limit a run needs --yes; beyond the memory it is refused even with it."""
    from tanglenet.dem.config import DemConfig
    from tanglenet.dem.inputs import build_layout
    from tanglenet.dem.run import check_estimate, run_estimate

    cfg = DemConfig(n=100_000, times=(0.0, 8.0))
    est = run_estimate(cfg, build_layout(cfg))
    assert est["atoms"] == 100_000 * build_layout(cfg).template.num_spheres
    assert est["shake_steps"] == cfg.steps_for(8.0)
    monkeypatch.setattr("tanglenet.resources.available_memory", lambda: 1 << 40)
    with pytest.raises(ValueError, match="--yes"):
        check_estimate(est, max_wall_s=7 * 86400, confirmed=False)
    check_estimate(est, max_wall_s=7 * 86400, confirmed=True)
    monkeypatch.setattr("tanglenet.resources.available_memory", lambda: 1 << 30)
    with pytest.raises(ValueError, match="needs about"):
        check_estimate(est, max_wall_s=7 * 86400, confirmed=True)


def test_cli_run_time_refusal_names_yes(world, capsys, monkeypatch):
    monkeypatch.setattr("tanglenet.resources.available_memory", lambda: 1 << 40)
    assert main(["dem", "run", "--n", "100000", "--times", "0,8", "--out", "big", "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert "pass --yes" in err and "days" in err and not (world / "big").exists()


def test_dem_config_values_are_not_overridden_by_defaults(tmp_path, monkeypatch):
    """n, theta and times of --config are used (the command line still wins when given)."""
    import tanglenet.cli.dem_cmd as dem_cmd

    seen = []

    def stop(cfg, layout, *a, **k):  # stop right after the specs are built, before LAMMPS
        seen.append(cfg)
        raise ValueError("stop here")

    monkeypatch.setattr(dem_cmd, "check_stiffness", stop)
    conf = tmp_path / "c.json"
    conf.write_text(json.dumps({"n": 7, "theta": 46.0, "times": [0.0, 0.5], "seed": 3}))
    assert dem_cmd is not None
    assert main(["dem", "run", "--config", str(conf), "--out", str(tmp_path / "o"), "--no-progress"]) == 2
    assert (seen[-1].n, seen[-1].theta, seen[-1].times, seen[-1].seed) == (7, 46.0, (0.0, 0.5), 3)
    assert main(["dem", "run", "--config", str(conf), "--n", "9", "--out", str(tmp_path / "o"), "--no-progress"]) == 2
    assert (seen[-1].n, seen[-1].theta) == (9, 46.0)


def test_lammps_paths_are_quoted():
    """Spaces, '#' and '$(...)' reach LAMMPS literally (in double quotes); '*', '%' and '"' are refused."""
    from tanglenet.dem.inputs import lammps_path, resume_commands, setup_commands
    from tanglenet.dem.config import DemConfig
    from tanglenet.dem.inputs import build_layout

    assert lammps_path("my run/#1/$(v_x)/log.lammps") == '"my run/#1/$(v_x)/log.lammps"'
    for bad in ("a*b", "a%b", 'a"b', "a\nb"):
        with pytest.raises(ValueError, match="LAMMPS would read"):
            lammps_path(bad)
    cfg = DemConfig(n=4)
    lay = build_layout(cfg)
    assert 'molecule cpart "my run/cpart.mol"' in setup_commands(cfg, lay, Path("my run/cpart.mol"))
    assert 'read_restart "my run/r.restart"' in resume_commands(cfg, lay, Path("my run/r.restart"), shake_start=0)


def test_internal_errors_are_one_line_with_a_debug_hint(capsys, monkeypatch):
    import tanglenet.cli.core_cmds as core

    def boom(*a, **k):
        raise ZeroDivisionError("a bug")

    monkeypatch.setattr(core.api, "sample", boom)  # the command calls tanglenet.api.sample
    assert main(["sample", "--n", "10", "--eta", "1"]) == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "internal error: ZeroDivisionError: a bug" in err and "--debug" in err
    with pytest.raises(ZeroDivisionError):
        main(["--debug", "sample", "--n", "10", "--eta", "1"])


def test_unwritable_output_is_one_line(tmp_path, capsys):
    """An output the OS refuses (here under /proc) is one line naming the path, not a traceback."""
    pd.DataFrame({"x": [0.0], "y": [0.0], "z": [0.0], "nx": [0.0], "ny": [0.0], "nz": [1.0]}).to_csv(
        tmp_path / "c.csv", index=False)
    rc = main(["links", str(tmp_path / "c.csv"), "--out", "/proc/tanglenet-no/e.csv"])
    err = capsys.readouterr().err
    assert rc == 2 and err.count("\n") == 1 and "/proc/tanglenet-no" in err and "Traceback" not in err


def test_strict_json_on_stdout(capsys):
    from tanglenet.cli.app import echo_json

    echo_json({"a": float("nan"), "b": [float("inf"), 1.0], "c": np.float64("nan")})
    out = capsys.readouterr().out

    def refuse(name):
        raise AssertionError(f"bare {name} in JSON output")

    assert json.loads(out, parse_constant=refuse) == {"a": None, "b": [None, 1.0], "c": None}


def test_fit_evolution_of_constant_data_does_not_claim_t0(tmp_path, capsys):
    t = np.repeat([0.0, 1.0, 2.0, 4.0, 8.0], 3)
    pd.DataFrame({"t_s": t, "mean_degree": 3.0, "theta_deg": 45.0}).to_csv(tmp_path / "c.csv", index=False)
    assert main(["experiment", "fit-evolution", str(tmp_path / "c.csv"), "--per-trial", "--json"]) == 0
    (fit,) = json.loads(capsys.readouterr().out)
    assert fit["t0_err"] is None  # not determined (was 0: "t0 +- 0")


def test_link_buffer_and_cell_grid_are_bounded():
    """The link hint never exceeds N(N-1)/2; the cell grid stays ~4N + 64 cells for any box."""
    from tanglenet.geometry import Box
    from tanglenet.models import configuration_memory, expected_links
    from tanglenet.neighbors import _grid

    assert expected_links(2000, 1e7) == 2000 * 1999 // 2
    assert configuration_memory(2000, 1e7) < 2**30  # was 85.7 GiB of link buffer
    for lengths in ((1e12, 1e12, 1e12), (1e15, 1.0, 1.0), (1e12, 1e12, 3.0)):
        m = _grid(Box(lengths), 1.0, 200)
        assert float(np.prod(m.astype(float))) <= 4 * 200 + 64 and (m >= 1).all()
    assert (_grid(Box.cube(10.0), 1.0, 1000) == 10).all()  # a dense box keeps its cells


def test_very_dilute_and_very_dense_samples_run():
    """`sample --n 200 --eta 1e-30` (was 442 GiB of cells) and a tiny dense box (was 85.7 GiB of links)."""
    from tanglenet.models import sample

    assert sample("ring", 200, 1e-30, rng=1).summary.num_links == 0
    assert sample("ring", 60, 1e5, rng=1).summary.num_links <= 60 * 59 // 2


def test_validation_before_the_folder_and_a_clean_rerun(tmp_path, capsys):
    """A refused sweep leaves no folder, so the corrected command is not "a different sweep"; a rerun
    with fewer trials keeps the stored trial count; --json summaries are strict JSON."""
    out = str(tmp_path / "t8")
    base = ["sweep", "--n", "20,30", "--eta", "2", "--seed", "1", "--workers", "1", "--quiet", "--out", out]
    assert main(base + ["--trials", "2", "--observables", "bogus"]) == 2
    assert not (tmp_path / "t8").exists()
    assert main(base + ["--trials", "2"]) == 0
    assert main(base + ["--trials", "1"]) == 0
    assert json.loads((tmp_path / "t8" / "manifest.json").read_text())["params"]["trials"] == 2
    capsys.readouterr()
    assert main(["summarize", out, "--json"]) == 0
    json.loads(capsys.readouterr().out, parse_constant=lambda c: pytest.fail(f"bare {c}"))


@pytest.mark.slow
def test_unreachable_dask_scheduler_is_one_line(tmp_path, capsys):
    rc = main(["sweep", "--n", "10", "--eta", "2", "--dask-scheduler", "tcp://127.0.0.1:9", "--quiet",
               "--out", str(tmp_path / "t")])
    err = capsys.readouterr().err
    assert rc == 2 and "cannot reach the Dask scheduler at tcp://127.0.0.1:9" in err and "Traceback" not in err
