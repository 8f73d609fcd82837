"""`tanglenet sample --model carc` and `tanglenet links --criterion a|b`: round trips and bad input."""

import json

import numpy as np
import pandas as pd
import pytest

from tanglenet.cli.main import main
from tanglenet.geometry import Box, gap_cosines, gap_half_angle, random_openings, random_unit_vectors
from tanglenet.models import sample
from tanglenet.neighbors import arc_orientations, find_arc_links_brute_force


def run(args, capsys):
    code = main(args)
    out = capsys.readouterr()
    return code, out.out, out.err


def test_sample_carc_is_the_library_sample(capsys):
    code, out, _ = run(["sample", "--model", "carc", "--theta", "72", "--n", "2000", "--eta", "1.5", "--seed", "3",
                        "--json"], capsys)
    assert code == 0
    d = json.loads(out)
    s = sample("carc-a-72", 2000, 1.5, rng=3)
    assert d["model"] == "carc-a-72" and d["num_links"] == s.summary.num_links and d["S1"] == s.summary.S1
    code, out, _ = run(["sample", "--model", "carc", "--theta", "20", "--criterion", "b", "--n", "500", "--eta",
                        "1", "--seed", "1", "--json"], capsys)
    assert code == 0 and json.loads(out)["model"] == "carc-b-20"


@pytest.mark.parametrize("args,msg", [
    (["--model", "carc", "--theta", "180"], "got 180.0"),
    (["--model", "carc", "--theta", "-5"], "got -5.0"),
    (["--model", "carc"], "needs --theta"),
    (["--model", "carc", "--theta", "20", "--criterion", "z"], "got 'z'"),
    (["--model", "ring", "--theta", "20"], "--model carc only"),
])
def test_sample_carc_bad_input(args, msg, capsys):
    code, _, err = run(["sample", *args, "--n", "10", "--eta", "1"], capsys)
    assert code == 2 and msg in err and len(err.strip().splitlines()) == 1


def _config(tmp_path, n=300, seed=5, tilt=False):
    rng = np.random.default_rng(seed)
    pos = rng.random((n, 3)) * 4.0
    nrm = random_unit_vectors(n, rng=rng)
    u = random_openings(nrm, rng=rng)
    if tilt:  # out of plane: the CLI projects and renormalises
        u = 2.0 * u + 0.3 * nrm
    df = pd.DataFrame(np.column_stack([pos, nrm, u]), columns=["x", "y", "z", "nx", "ny", "nz", "ux", "uy", "uz"])
    df["theta"] = rng.choice([20.0, 112.0], size=n)
    path = tmp_path / "cfg.csv"
    df.to_csv(path, index=False)
    return path, df


@pytest.mark.parametrize("criterion", ["a", "b"])
def test_links_arc_criterion_round_trip(criterion, tmp_path, capsys):
    cfg, df = _config(tmp_path, tilt=True)
    out = tmp_path / "e.csv"
    pos = df[["x", "y", "z"]].to_numpy()
    nrm = df[["nx", "ny", "nz"]].to_numpy()
    u = df[["ux", "uy", "uz"]].to_numpy()
    box = Box.cube(4.0)
    for extra, theta in (([], df["theta"].to_numpy()), (["--theta", "72"], 72.0)):
        code, _, _ = run(["links", str(cfg), "--out", str(out), "--box", "4.0", "--criterion", criterion, *extra,
                          "--force"], capsys)
        assert code == 0
        ori = arc_orientations(nrm, u, gap_cosines(gap_half_angle(theta, criterion)))
        ref = find_arc_links_brute_force(pos, ori, box=box)
        assert np.array_equal(pd.read_csv(out)[["i", "j"]].to_numpy(), ref) and len(ref) > 10
    # hopf (the default) ignores the openings
    code, _, _ = run(["links", str(cfg), "--out", str(out), "--box", "4.0", "--force"], capsys)
    hopf = pd.read_csv(out)
    assert code == 0 and len(hopf) > len(ref)


def test_links_arc_bad_input(tmp_path, capsys):
    cfg, df = _config(tmp_path)
    out = tmp_path / "e.csv"
    bare = tmp_path / "bare.csv"
    df.drop(columns=["uz", "theta"]).to_csv(bare, index=False)
    nofixed = tmp_path / "notheta.csv"
    df.drop(columns=["theta"]).to_csv(nofixed, index=False)
    par = tmp_path / "par.csv"
    d2 = df.copy()
    d2.loc[3, ["ux", "uy", "uz"]] = d2.loc[3, ["nx", "ny", "nz"]].to_numpy()
    d2.to_csv(par, index=False)
    wide = tmp_path / "wide.csv"
    d3 = df.copy()
    d3.loc[7, "theta"] = 190.0
    d3.to_csv(wide, index=False)
    for path, extra, msg in ((bare, [], "lacks uz"), (nofixed, [], "needs --theta"),
                             (par, ["--theta", "20"], "row 3 is parallel to its ring normal"),
                             (wide, [], "got 190.0"), (cfg, ["--theta", "200"], "got 200.0"),
                             (cfg, ["--criterion", "c"], "got 'c'")):
        args = ["links", str(path), "--out", str(out), "--criterion", "a", *extra]
        if extra[:1] == ["--criterion"]:
            args = ["links", str(path), "--out", str(out), *extra]
        code, _, err = run(args, capsys)
        assert code == 2 and msg in err and len(err.strip().splitlines()) == 1, (msg, err)
