"""Grid sweeps: seeds, resume, refusal of foreign folders, executors, aggregation, CLI errors."""

import signal
import subprocess
import sys
import time

import numpy as np
import pandas as pd
import pytest

from tanglenet.cli.main import main
from tanglenet.ensembles import (NZSpec, SweepSpec, grid_points, load_arrays, load_nz, load_trials, parse_range,
                                 run_nz, run_sweep, run_trial, summarize, summarize_arrays)

SPEC = SweepSpec(models=("ring",), ns=(200, 400), densities=(1.8, 2.2), trials=6, boundaries=(False, True))


def test_parse_range():
    assert parse_range("1.5:1.7:0.1") == [1.5, 1.6, 1.7]
    assert parse_range("2.0,2.5") == [2.0, 2.5]
    with pytest.raises(ValueError, match="smaller than start"):
        parse_range("3.0:1.5:0.05")
    with pytest.raises(ValueError, match="step must be > 0"):
        parse_range("1:2:0")
    with pytest.raises(ValueError, match="start:stop:step"):
        parse_range("1:2")


def test_spec_rejects_bad_input():
    with pytest.raises(ValueError, match="unknown model"):
        SweepSpec(models=("rign",), ns=(10,), densities=(1.0,), trials=1)
    with pytest.raises(ValueError, match="positive integers"):
        SweepSpec(models=("ring",), ns=(500, 0), densities=(1.0,), trials=1)
    with pytest.raises(ValueError, match="trials"):
        SweepSpec(models=("ring",), ns=(500,), densities=(1.0,), trials=0)
    with pytest.raises(ValueError, match="impossible"):
        SweepSpec(models=("er",), ns=(5,), densities=(6.0,), trials=1)


def test_trial_seeds_come_from_grid_position():
    """Trial (p, r) uses SeedSequence(entropy, spawn_key=(p, r)): same row whatever else runs."""
    pts = grid_points(SPEC)
    assert len(pts) == 8 and pts[0] == ("ring", False, 200, 1.8)
    a, _ = run_trial(pts[3], 3, 2, 99)
    b, _ = run_trial(pts[3], 3, 2, 99)
    c, _ = run_trial(pts[3], 3, 1, 99)
    assert a == b and a != c
    from tanglenet.models import sample

    s = sample("ring", pts[3][2], pts[3][3], periodic=pts[3][1], rng=np.random.SeedSequence(99, spawn_key=(3, 2)))
    assert a["S1"] == s.summary.S1 and a["num_links"] == s.summary.num_links


def test_resume_after_partial_run_gives_identical_table(tmp_path):
    full = run_sweep(SPEC, tmp_path / "full", seed=5, workers=1, progress=False)
    part = run_sweep(SPEC, tmp_path / "part", seed=5, workers=1, progress=False, max_trials=17, flush_seconds=0)
    assert len(part) == 17
    rest = run_sweep(SPEC, tmp_path / "part", workers=1, progress=False)  # seed taken from the manifest
    pd.testing.assert_frame_equal(full, rest)
    assert len(full) == 8 * 6 and list(full.columns[:6]) == ["point", "trial", "model", "n", "eta", "periodic"]


def test_same_table_for_any_worker_count(tmp_path):
    one = run_sweep(SPEC, tmp_path / "w1", seed=8, workers=1, progress=False)
    two = run_sweep(SPEC, tmp_path / "w2", seed=8, workers=2, progress=False, batch=2)
    pd.testing.assert_frame_equal(one, two)


def test_more_trials_keeps_old_ones(tmp_path):
    small = run_sweep(SPEC, tmp_path / "d", seed=2, workers=1, progress=False)
    bigger = SweepSpec(**{**SPEC.__dict__, "trials": 8})
    big = run_sweep(bigger, tmp_path / "d", workers=1, progress=False)
    pd.testing.assert_frame_equal(big[big["trial"] < 6].reset_index(drop=True), small)


def test_refuses_foreign_folders(tmp_path):
    run_sweep(SPEC, tmp_path / "d", seed=1, workers=1, progress=False, max_trials=2)
    other = SweepSpec(**{**SPEC.__dict__, "ns": (200, 800)})
    with pytest.raises(ValueError, match="different sweep.*ns"):
        run_sweep(other, tmp_path / "d", workers=1, progress=False)
    with pytest.raises(ValueError, match="seed 1, not 2"):
        run_sweep(SPEC, tmp_path / "d", seed=2, workers=1, progress=False)
    (tmp_path / "junk").mkdir()
    (tmp_path / "junk" / "x.txt").write_text("x")
    with pytest.raises(ValueError, match="no manifest"):
        run_sweep(SPEC, tmp_path / "junk", seed=1, workers=1, progress=False)
    with pytest.raises(ValueError, match="not a single-pass"):
        load_nz(tmp_path / "d")
    nzspec = NZSpec(model="ring", ns=(500,), samples=1)
    with pytest.raises(ValueError, match="tanglenet.sweep"):
        run_nz(nzspec, tmp_path / "d", progress=False)


def test_kill_and_rerun_resumes_to_identical_table(tmp_path):
    """SIGKILL a sweep once its first chunk is on disk; rerunning it (CLI) completes the same table."""
    spec = SweepSpec(models=("ring",), ns=(300, 6000), densities=(1.8, 2.1, 2.4), trials=60)
    ref = tmp_path / "ref"
    run_sweep(spec, ref, seed=4, workers=1, progress=False)
    killed = tmp_path / "killed"
    code = ("import sys; from tanglenet.ensembles import SweepSpec, run_sweep; "
            "spec = SweepSpec(models=('ring',), ns=(300, 6000), densities=(1.8, 2.1, 2.4), trials=60); "
            "run_sweep(spec, sys.argv[1], seed=4, workers=1, progress=False, flush_seconds=0, batch=5)")
    proc = subprocess.Popen([sys.executable, "-c", code, str(killed)], stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)
    t0 = time.time()
    # the child imports the package and compiles its kernels first: on a loaded machine that can take
    # minutes, so wait for its first chunk (or its end) rather than a fixed minute
    while time.time() - t0 < 600 and proc.poll() is None and not list((killed / "trials").glob("chunk-*.parquet")):
        time.sleep(0.01)
    assert proc.poll() is None, "the sweep finished before its first chunk was seen: nothing was killed"
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    partial = load_trials(killed)
    assert 0 < len(partial) < len(load_trials(ref))
    assert main(["sweep", "--model", "ring", "--n", "300,6000", "--eta", "1.8,2.1,2.4", "--trials", "60",
                 "--workers", "1", "--quiet", "--out", str(killed)]) == 0  # the CLI resumes it
    pd.testing.assert_frame_equal(load_trials(ref), load_trials(killed))


def test_summarize_mean_and_sem():
    t = pd.DataFrame({"point": [0, 0, 0, 1], "trial": [0, 1, 2, 0], "model": "ring", "n": [10, 10, 10, 20],
                      "eta": [1.0, 1.0, 1.0, 1.0], "periodic": False, "S1": [0.1, 0.2, 0.6, 0.5]})
    s = summarize(t)
    assert list(s["trials"]) == [3, 1]
    assert s["S1"].iloc[0] == pytest.approx(0.3)
    assert s["S1_sem"].iloc[0] == pytest.approx(np.std([0.1, 0.2, 0.6], ddof=1) / np.sqrt(3))
    assert np.isnan(s["S1_sem"].iloc[1])


def test_summarize_arrays_zero_pads_histograms():
    t = pd.DataFrame({"point": [0, 0], "trial": [0, 1], "model": "ring", "n": 10, "eta": 1.0, "periodic": False})
    a = pd.DataFrame({"point": [0, 0], "trial": [0, 1], "name": ["P_k", "P_k"],
                      "values": [np.array([0.5, 0.5]), np.array([0.2, 0.3, 0.5])]})
    out = summarize_arrays(t, a)
    np.testing.assert_allclose(out[("ring", False, 10, 1.0)]["P_k"]["mean"], [0.35, 0.4, 0.25])


def test_arrays_are_stored_when_observables_requested(tmp_path):
    spec = SweepSpec(models=("ring",), ns=(150,), densities=(2.0,), trials=3, observables=("P_k", "n_s", "spectrum"))
    t = run_sweep(spec, tmp_path / "o", seed=1, workers=1, progress=False)
    arrays = load_arrays(tmp_path / "o")
    assert set(arrays["name"]) >= {"P_k", "n_s", "spectrum", "spectrum_centre_index"}
    avg = summarize_arrays(t, arrays)[("ring", False, 150, 2.0)]
    assert avg["P_k"]["mean"].sum() == pytest.approx(1.0)
    # n_s per node, dense in s: sum_s s n_s = 1
    ns = avg["n_s"]["mean"]
    assert np.sum(np.arange(1, len(ns) + 1) * ns) == pytest.approx(1.0)
    assert len(avg["spectrum"]["centre_index"]) == len(avg["spectrum"]["mean"])
    # the keys are Python values, not the NumPy scalars Parquet gives back
    (key,) = summarize_arrays(load_trials(tmp_path / "o"), arrays)
    assert [type(v) for v in key] == [str, bool, int, float]


def test_summarize_arrays_keys_are_python_scalars_whatever_the_dtypes():
    t = pd.DataFrame({"point": [0], "trial": [0], "model": np.array(["disk"], dtype=object),
                      "n": np.array([10], dtype=np.int32), "eta": np.array([1.5], dtype=np.float32),
                      "periodic": np.array([True])})
    a = pd.DataFrame({"point": [0], "trial": [0], "name": ["P_k"], "values": [np.array([1.0])]})
    (key,) = summarize_arrays(t, a)
    assert key == ("disk", True, 10, 1.5) and [type(v) for v in key] == [str, bool, int, float]


def test_load_arrays_reads_only_sweep_folders(tmp_path):
    spec = NZSpec(model="ring", ns=(100,), samples=(1,), densities=(1.0, 2.0))
    run_nz(spec, tmp_path / "nz", seed=3, progress=False)
    with pytest.raises(ValueError, match="nz is not a sweep folder \\(kind 'tanglenet.nz'\\)"):
        load_arrays(tmp_path / "nz")
    (tmp_path / "plain").mkdir()
    with pytest.raises(ValueError, match="plain has no manifest.json"):
        load_arrays(tmp_path / "plain")
    # a sweep without array observables: an empty table, as before
    run_sweep(SweepSpec(models=("er",), ns=(20,), densities=(1.0,), trials=1), tmp_path / "s", seed=1, workers=1,
              progress=False)
    assert list(load_arrays(tmp_path / "s").columns) == ["point", "trial", "name", "values"]
    assert len(load_arrays(tmp_path / "s")) == 0


def test_nz_store_resumes_and_balances(tmp_path):
    spec = NZSpec(model="ring", ns=(500, 1000), samples=(3, 2), periodic=True, densities=(1.8, 2.0, 2.2))
    out = run_nz(spec, tmp_path / "nz", seed=3, progress=False)
    assert len(out["samples"]) == 5
    assert set(out["curves"]["ensemble"]) == {"fixed_m", "poisson"}
    assert {"wrap_any", "wrap_all", "wrap_one"} <= set(out["curves"].columns)
    again = run_nz(NZSpec(model="ring", ns=(500, 1000), samples=(4, 2), periodic=True, densities=(1.8, 2.0, 2.2)),
                   tmp_path / "nz", progress=False)
    pd.testing.assert_frame_equal(again["curves"][again["curves"]["sample"] < 3].reset_index(drop=True)
                                  .query("not (size == 0 and sample == 3)").reset_index(drop=True),
                                  out["curves"])
    with pytest.raises(ValueError, match="different sweep"):
        run_nz(NZSpec(model="ring", ns=(500, 2000), samples=1, periodic=True, densities=(1.8, 2.0, 2.2)),
               tmp_path / "nz", progress=False)


def test_dask_executor_same_table(tmp_path):
    """A Dask LocalCluster on loopback (tcp://127.0.0.1) gives the same table as one local process."""
    distributed = pytest.importorskip("distributed")
    from tanglenet.ensembles import dask_client

    spec = SweepSpec(models=("ring",), ns=(200,), densities=(2.0, 2.2), trials=4)
    ref = run_sweep(spec, tmp_path / "ref", seed=6, workers=1, progress=False)
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=False, protocol="tcp",
                                  host="127.0.0.1", dashboard_address=None) as cluster:
        client = dask_client(cluster.scheduler_address)
        try:
            got = run_sweep(spec, tmp_path / "dask", seed=6, executor=client, progress=False, batch=1)
        finally:
            client.close()
    pd.testing.assert_frame_equal(ref, got)


def test_dask_is_not_imported_by_the_core():
    code = ("import sys, tanglenet.ensembles, tanglenet.sweep, tanglenet.fss; "
            "sys.exit(1 if any(m == 'dask' or m.startswith('dask.') or m == 'distributed' for m in sys.modules) else 0)")
    assert subprocess.run([sys.executable, "-c", code]).returncode == 0


def test_cli_errors(tmp_path, capsys):
    base = ["sweep", "--trials", "1", "--out", str(tmp_path / "x"), "--quiet"]
    assert main([*base, "--model", "rign", "--n", "100", "--eta", "2"]) == 2
    assert "unknown model" in capsys.readouterr().err
    assert main([*base, "--model", "ring", "--n", "100,0", "--eta", "2"]) == 2
    assert "must be > 0" in capsys.readouterr().err
    assert main([*base, "--model", "ring", "--n", "100", "--eta", "3.0:1.5:0.05"]) == 2
    assert "smaller than start" in capsys.readouterr().err
    assert main(["sweep", "--model", "ring", "--n", "100,200", "--eta", "2", "--trials", "1", "--seed", "1",
                 "--workers", "1", "--quiet", "--out", str(tmp_path / "y")]) == 0
    assert main(["sweep", "--model", "ring", "--n", "100,300", "--eta", "2", "--trials", "1", "--workers", "1",
                 "--quiet", "--out", str(tmp_path / "y")]) == 2
    assert "different sweep" in capsys.readouterr().err
    assert main(["threshold", str(tmp_path / "nothing")]) == 2
    assert "no manifest" in capsys.readouterr().err


def test_cli_summarize_and_threshold_json(tmp_path, capsys):
    import json

    out = tmp_path / "s"
    assert main(["sweep", "--model", "ring", "--n", "200,400,800", "--eta", "1.6:2.6:0.2", "--trials", "8",
                 "--seed", "3", "--workers", "1", "--quiet", "--out", str(out)]) == 0
    capsys.readouterr()
    assert main(["summarize", str(out), "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)["rows"]
    assert len(rows) == 18 and {"S1", "S1_sem", "chi", "mean_degree"} <= set(rows[0])
    assert (out / "summary.csv").exists()
    assert main(["threshold", str(out), "--json", "--bootstrap", "20", "--no-collapse-fit"]) == 0
    rep = json.loads(capsys.readouterr().out)
    m = rep["methods"]["S2_S1_crossing"]
    assert {"eta_c", "eta_c_err", "pairs"} <= set(m)
    assert "fits" in rep["methods"]["degree_fit"]


def test_cli_nz_and_threshold(tmp_path, capsys):
    import json

    out = tmp_path / "nz"
    assert main(["nz", "--model", "ring", "--n", "2000,4000", "--samples", "4", "--periodic", "--seed", "2",
                 "--eta", "1.6:2.8:0.01", "--quiet", "--out", str(out)]) == 0
    capsys.readouterr()
    assert main(["threshold", str(out), "--json", "--bootstrap", "20"]) == 0
    rep = json.loads(capsys.readouterr().out)
    for key in ("S2_S1_crossing_poisson", "wrap_any_crossing", "wrap_all_mean", "wrap_one_crossing"):
        assert "eta_c" in rep["methods"][key] and "eta_c_err" in rep["methods"][key]


def test_walled_nz_records_spanning_and_keeps_the_sweep(tmp_path, capsys):
    """Walled single-pass folders also store first-spanning indices (same configuration as
    sample_sweep for the same seed), and `threshold` reports spanning estimates."""
    import json

    from tanglenet.ensembles import seed_sequence
    from tanglenet.spanning import spanning_sweep
    from tanglenet.sweep import sample_sweep

    out = tmp_path / "nzw"
    assert main(["nz", "--model", "sphere", "--n", "2000,4000", "--samples", "6", "--walls", "--seed", "5",
                 "--max-eta", "3.6", "--eta", "2.0:3.6:0.01", "--quiet", "--out", str(out)]) == 0
    capsys.readouterr()
    data = load_nz(out)
    row = data["samples"].iloc[0]
    ss = seed_sequence(data["manifest"]["entropy"], (int(row["size"]), int(row["sample"])))
    ref = sample_sweep("sphere", int(row["n"]), max_density=3.6, periodic=False, rng=ss)
    span = spanning_sweep("sphere", int(row["n"]), max_density=3.6, rng=seed_sequence(data["manifest"]["entropy"], (0, 0)))
    assert int(row["num_links"]) == int(ref.num_links[-1])
    assert all(int(row[f"first_span_{k}"]) == span[f"first_span_{k}"] for k in ("any", "x", "y", "z", "all"))
    assert main(["threshold", str(out), "--json", "--bootstrap", "20"]) == 0
    rep = json.loads(capsys.readouterr().out)
    for key in ("span_x_crossing", "span_x_mean", "span_any_mean", "span_one_crossing"):
        assert "eta_c" in rep["methods"][key] and "eta_c_err" in rep["methods"][key]
