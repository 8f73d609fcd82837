"""`tanglenet sample` and `tanglenet links`: JSON shape, round trips, clear errors."""

import json
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest

from tanglenet.cli.main import main
from tanglenet.geometry import Box, random_unit_vectors
from tanglenet.neighbors import find_links_brute_force


def run(args, capsys):
    code = main(args)
    out = capsys.readouterr()
    return code, out.out, out.err


def test_sample_json(capsys):
    code, out, _ = run(["sample", "--model", "ring", "--n", "2000", "--eta", "2.11", "--seed", "3", "--json"], capsys)
    assert code == 0
    d = json.loads(out)
    for key in ["model", "n", "eta", "periodic", "seed", "mean_degree", "S1", "S2", "chi", "num_links", "seconds"]:
        assert key in d
    assert d["seed"] == 3 and d["n"] == 2000 and d["periodic"] is False
    assert d["mean_degree"] == pytest.approx(2 * d["num_links"] / 2000)
    code, out2, _ = run(["sample", "--model", "ring", "--n", "2000", "--eta", "2.11", "--seed", "3", "--json"], capsys)
    d2 = json.loads(out2)
    assert {k: v for k, v in d2.items() if k != "seconds"} == {k: v for k, v in d.items() if k != "seconds"}


@pytest.mark.parametrize("args, needle", [
    (["sample", "--n", "0", "--eta", "2"], "N must be"),
    (["sample", "--n", "10", "--eta", "-1"], ">= 0"),
    (["sample", "--model", "torus", "--n", "10", "--eta", "1"], "unknown model"),
])
def test_sample_errors(args, needle, capsys):
    code, _, err = run(args, capsys)
    assert code == 2 and needle in err and "Traceback" not in err


def _write_config(path, n=300, length=4.0, seed=1):
    rng = np.random.default_rng(seed)
    pos = rng.random((n, 3)) * length
    nrm = random_unit_vectors(n, rng=rng) * 3.0  # not unit length on purpose
    pd.DataFrame({"x": pos[:, 0], "y": pos[:, 1], "z": pos[:, 2],
                  "nx": nrm[:, 0], "ny": nrm[:, 1], "nz": nrm[:, 2]}).to_csv(path, index=False)
    return pos, nrm


def test_links_round_trip(tmp_path, capsys):
    cfg = tmp_path / "c.csv"
    pos, nrm = _write_config(cfg)
    out = tmp_path / "e.csv"
    code, _, _ = run(["links", str(cfg), "--out", str(out), "--box", "4.0"], capsys)
    assert code == 0
    e = pd.read_csv(out)
    assert list(e.columns) == ["i", "j"]
    ref = find_links_brute_force(pos, nrm, box=Box.cube(4.0))
    assert np.array_equal(e.to_numpy(), ref)
    # parquet output, periodic box
    outp = tmp_path / "e.parquet"
    code, _, _ = run(["links", str(cfg), "--out", str(outp), "--box", "4.0", "--periodic"], capsys)
    assert code == 0
    ref = find_links_brute_force(pos, nrm, box=Box.cube(4.0, periodic=True))
    assert np.array_equal(pd.read_parquet(outp).to_numpy(), ref)
    # without --box: bounding region, non-periodic -> same links as the 4.0 cube
    code, _, _ = run(["links", str(cfg), "--out", str(out), "--force"], capsys)  # replaces the first table
    assert np.array_equal(pd.read_csv(out).to_numpy(), find_links_brute_force(pos, nrm, box=Box.cube(4.0)))


def test_links_per_ring_radius(tmp_path, capsys):
    cfg = tmp_path / "c.csv"
    _write_config(cfg)
    df = pd.read_csv(cfg)
    df["r"] = np.linspace(0.3, 0.7, len(df))
    df.to_csv(cfg, index=False)
    out = tmp_path / "e.csv"
    assert run(["links", str(cfg), "--out", str(out), "--box", "4.0"], capsys)[0] == 0
    pos = df[["x", "y", "z"]].to_numpy()
    nrm = df[["nx", "ny", "nz"]].to_numpy()
    ref = find_links_brute_force(pos, nrm, box=Box.cube(4.0), kind="ring_radii", radii=df["r"].to_numpy())
    assert np.array_equal(pd.read_csv(out).to_numpy(), ref)


def test_links_errors(tmp_path, capsys):
    empty = tmp_path / "empty.csv"
    empty.write_text("")
    code, _, err = run(["links", str(empty), "--out", str(tmp_path / "o.csv")], capsys)
    assert code == 2 and "empty" in err
    cfg = tmp_path / "c.csv"
    _write_config(cfg)
    df = pd.read_csv(cfg)
    df.drop(columns=["nz"]).to_csv(tmp_path / "m.csv", index=False)
    code, _, err = run(["links", str(tmp_path / "m.csv"), "--out", str(tmp_path / "o.csv")], capsys)
    assert code == 2 and "nz" in err
    df.loc[7, "y"] = np.inf
    df.to_csv(tmp_path / "inf.csv", index=False)
    code, _, err = run(["links", str(tmp_path / "inf.csv"), "--out", str(tmp_path / "o.csv")], capsys)
    assert code == 2 and "row 7" in err
    df.loc[7, "y"] = 1.0
    df.loc[4, ["nx", "ny", "nz"]] = 0.0
    df.to_csv(tmp_path / "z.csv", index=False)
    code, _, err = run(["links", str(tmp_path / "z.csv"), "--out", str(tmp_path / "o.csv")], capsys)
    assert code == 2 and "zero-length normal in row 4" in err
    code, _, err = run(["links", str(tmp_path / "nope.csv"), "--out", str(tmp_path / "o.csv")], capsys)
    assert code == 2 and "not found" in err


def test_console_script_help_and_exit_code():
    exe = [sys.executable, "-m", "tanglenet.cli.main"]
    h = subprocess.run(exe + ["--help"], capture_output=True, text=True)
    assert h.returncode == 0 and "sample" in h.stdout and "links" in h.stdout
    h = subprocess.run(exe + ["sample", "--help"], capture_output=True, text=True)
    assert "Reduced density" in h.stdout
    bad = subprocess.run(exe + ["sample", "--n", "-3", "--eta", "1"], capture_output=True, text=True)
    assert bad.returncode == 2 and "Traceback" not in bad.stderr
