"""Strict JSON everywhere (issue 17): every JSON file tanglenet writes parses with a strict parser.

:func:`tanglenet.io.write_json` writes NaN and infinities as ``null`` and lists their places under
``"_nonfinite"`` (JSON pointer -> "nan", "inf", "-inf") so that :func:`tanglenet.io.read_json`
gives the same floats back; files of older versions with bare ``NaN`` tokens
(tests/data/legacy_json) are still read, so their runs resume.
"""

import json
import math
import shutil
from dataclasses import asdict
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from tanglenet.cli.main import main
from tanglenet.io import (NONFINITE_KEY, OutputRefused, check_output_folder, read_json, read_manifest, strict_json,
                          write_json, write_manifest)

LEGACY = Path(__file__).parent / "data" / "legacy_json"
NAN, INF = float("nan"), float("inf")


def strict_load(text: str):
    """json.loads that refuses the bare NaN / Infinity tokens Python's parser accepts."""
    def refuse(token):
        raise ValueError(f"bare {token} in JSON")

    return json.loads(text, parse_constant=refuse)


def same(a, b) -> bool:
    """Deep equality with NaN equal to NaN, and ints told from floats."""
    if isinstance(a, float) or isinstance(b, float):
        return type(a) is type(b) and ((math.isnan(a) and math.isnan(b)) or a == b)
    if isinstance(a, dict):
        return isinstance(b, dict) and a.keys() == b.keys() and all(same(a[k], b[k]) for k in a)
    if isinstance(a, list):
        return isinstance(b, list) and len(a) == len(b) and all(same(x, y) for x, y in zip(a, b))
    return type(a) is type(b) and a == b


# ------------------------------------------------------------------------------------ the writer

def test_nan_and_infinities_are_null_and_come_back(tmp_path):
    doc = {"a": NAN, "b": [1.0, INF, -INF], "c": {"d": (np.float64("nan"), np.int64(3), np.float32(0.5))},
           "e": None, 7: np.array([[1.0, np.nan]]), "f": True, "g": np.bool_(False), "h": Path("x/y")}
    write_json(tmp_path / "d.json", doc)
    parsed = strict_load((tmp_path / "d.json").read_text())
    assert parsed == {"a": None, "b": [1.0, None, None], "c": {"d": [None, 3, 0.5]}, "e": None,
                      "7": [[1.0, None]], "f": True, "g": False, "h": "x/y",
                      NONFINITE_KEY: {"/a": "nan", "/b/1": "inf", "/b/2": "-inf", "/c/d/0": "nan", "/7/0/1": "nan"}}
    back = read_json(tmp_path / "d.json")
    assert same(back, {"a": NAN, "b": [1.0, INF, -INF], "c": {"d": [NAN, 3, 0.5]}, "e": None, "7": [[1.0, NAN]],
                       "f": True, "g": False, "h": "x/y"})
    assert back["e"] is None  # a None written stays None; only the non-finite floats come back as floats


def test_keys_with_pointer_characters_and_deep_nesting(tmp_path):
    doc = {"a/b": {"~x": [[{"y": -INF}]]}, "": NAN}
    write_json(tmp_path / "k.json", doc)
    strict_load((tmp_path / "k.json").read_text())
    assert same(read_json(tmp_path / "k.json"), {"a/b": {"~x": [[{"y": -INF}]]}, "": NAN})


def test_a_file_edited_by_a_plain_json_tool_still_reads(tmp_path):
    """Places the list names that are gone, or no longer null, are left alone (a DEM state edited
    by hand: snapshots removed, a value filled in)."""
    write_json(tmp_path / "s.json", {"snapshots": [{"row": {"volume": NAN}}], "x": NAN, "y": [NAN, None]})
    raw = json.loads((tmp_path / "s.json").read_text())
    raw["snapshots"], raw["x"] = [], 2.5
    (tmp_path / "s.json").write_text(json.dumps(raw))
    assert same(read_json(tmp_path / "s.json"), {"snapshots": [], "x": 2.5, "y": [NAN, None]})


def test_finite_documents_and_lists_carry_no_extra_key():
    assert NONFINITE_KEY not in strict_json({"x": 1.0, "y": [None, 2]})
    assert strict_load(strict_json([NAN, 1.0, {"z": INF}])) == [None, 1.0, {"z": None}]  # a list root: nulls only


def test_refusals_name_the_file(tmp_path):
    with pytest.raises(ValueError, match="_nonfinite"):
        strict_json({NONFINITE_KEY: 1})
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({"a": 1, NONFINITE_KEY: ["/a"]}))
    with pytest.raises(ValueError, match=r"bad\.json: _nonfinite is not an object"):
        read_json(bad)
    bad.write_text("{oops")
    with pytest.raises(ValueError, match=r"bad\.json is not valid JSON"):
        read_json(bad)
    with pytest.raises(ValueError, match="file not found"):
        read_json(tmp_path / "none.json")


def test_a_manifest_with_nan_compares_equal_to_the_same_parameters(tmp_path):
    """NaN != NaN: the output policy compares parameters in their JSON form."""
    write_manifest(tmp_path / "r", {"x": NAN, "y": (1, 2)}, 1, kind="k")
    strict_load((tmp_path / "r" / "manifest.json").read_text())
    assert math.isnan(read_manifest(tmp_path / "r")["params"]["x"])
    assert check_output_folder(tmp_path / "r", "k", params={"x": NAN, "y": [1, 2]}) is not None
    with pytest.raises(OutputRefused, match=r"other parameters \(x\)"):
        check_output_folder(tmp_path / "r", "k", params={"x": 1.0, "y": [1, 2]})


# ------------------------------------------------------------------------------------ older files

@pytest.mark.parametrize("name", ["state.json", "stages/collapse.json", "stages/nz_periodic.json"])
def test_files_of_older_versions_with_bare_nan_are_read_and_rewritten_strict(tmp_path, name):
    text = (LEGACY / name).read_text()
    with pytest.raises(ValueError, match="bare"):
        strict_load(text)  # the fixture really holds bare tokens
    doc = read_json(LEGACY / name)
    assert same(doc, json.loads(text))
    write_json(tmp_path / "new.json", doc)
    strict_load((tmp_path / "new.json").read_text())
    assert same(read_json(tmp_path / "new.json"), doc)


def test_dem_state_of_an_older_version_is_read_with_nan():
    from tanglenet.dem.run import read_state

    row = read_state(LEGACY)["snapshots"][0]["row"]
    assert math.isnan(row["eta_alpha"]) and math.isnan(row["volume"]) and row["S1"] == 0.4


@pytest.mark.parametrize("variant", ["legacy", "strict"])
def test_a_reproduce_run_resumes_from_old_and_new_stage_files(tmp_path, variant):
    """Finished stages written with bare NaN (older versions) or as strict JSON are loaded with their
    NaN and infinities, and the later stages use them as before (a NaN estimate is skipped)."""
    from tanglenet.study.reproduce import SCALES, Context, _periodic_ring_threshold, run_reproduce

    out = tmp_path / "run"
    write_manifest(out, {"scale": "tiny", "scale_params": asdict(SCALES["tiny"])}, 5, kind="tanglenet.reproduce")
    for name in ("collapse", "nz_periodic"):
        src, dst = LEGACY / "stages" / f"{name}.json", out / "stages" / f"{name}.json"
        dst.parent.mkdir(exist_ok=True)
        if variant == "legacy":
            shutil.copy(src, dst)
        else:
            write_json(dst, read_json(src))
            strict_load(dst.read_text())
    res = run_reproduce(out, scale="tiny", stages=[], progress=False)  # loads the finished stages, runs none
    assert set(res) == {"collapse", "nz_periodic"}
    c = res["collapse"]
    assert math.isnan(c["eta_c_used_err"]) and c["fit_beta"]["beta_err"] == INF and c["fit_beta"]["chi2"] == -INF
    ctx = Context(out=out, scale=SCALES["tiny"], root=5, workers=1, progress=False, results=res)
    # the headline periodic estimator is the mean wrapping density: NaN in these files, so skipped
    e, de, label = _periodic_ring_threshold(ctx)
    assert math.isnan(e) and de == INF and label == ""
    res["nz_periodic"]["ring"]["mean"] = {"eta_c": 2.1, "eta_c_err": 0.01}
    assert _periodic_ring_threshold(ctx) == (2.1, 0.01, "periodic wrapping (mean)")


# ------------------------------------------------------------------------------------ the commands

def _inputs(root: Path) -> None:
    pd.DataFrame({"trial": [1, 1, 2], "theta_deg": [45.0] * 3, "t_s": [0.0] * 3, "mass_g": [10.0, 5.0, 15.0],
                  "particle_mass_g": [0.5] * 3, "n_particles": [30] * 3}).to_csv(root / "trials.csv", index=False)
    t = np.repeat([0.0, 1.0, 2.0, 4.0, 8.0], 3)
    rng = np.random.default_rng(1)
    pd.DataFrame({"t_s": t, "mean_degree": 3 + np.log1p(t) + 0.01 * rng.standard_normal(t.size),
                  "theta_deg": 45.0}).to_csv(root / "series.csv", index=False)
    pd.DataFrame(np.random.default_rng(3).uniform(0, 4, (40, 3)), columns=["x", "y", "z"]).to_csv(
        root / "pts.csv", index=False)


def test_every_json_file_of_representative_commands_is_strict(tmp_path, monkeypatch, capsys):
    """A small sweep and its summary, an nz run, the four experiment commands, two cheap reproduce
    stages and one that returns NaN and infinities, and shipping a DEM run written by an older
    version (no LAMMPS): every *.json they leave parses strictly, and what had NaN reads back."""
    import tanglenet.study.reproduce as rp
    from tanglenet.dem.shipped import ship_run, shipped_root

    monkeypatch.chdir(tmp_path)
    _inputs(tmp_path)
    commands = [
        ["sweep", "--n", "10,20", "--eta", "1,2", "--trials", "2", "--seed", "1", "--workers", "1", "--quiet",
         "--out", "sw"],
        ["summarize", "sw"],
        ["nz", "--n", "10,20", "--samples", "2", "--max-eta", "2", "--eta", "1:2:0.5", "--seed", "1", "--quiet",
         "--out", "nz"],
        ["experiment", "summarize", "trials.csv", "--out", "es", "--no-figures"],
        ["experiment", "fit-evolution", "series.csv", "--out", "fe", "--no-figures"],
        ["experiment", "volume", "pts.csv", "--diameter", "1", "--out", "vo"],
        ["experiment", "simulate-weights", "--n-particles", "20", "--trials", "2", "--seed", "1", "--out", "sim"],
    ]
    for args in commands:
        assert main(args) == 0, (args, capsys.readouterr().err)

    def odd_stage(ctx):  # a stage result with every kind of non-finite float
        return {"k_half": np.nan, "range": [-np.inf, np.inf], "nested": {"x": np.float64("nan")}, "ok": 1.5}

    monkeypatch.setattr(rp, "STAGES", tuple((n, odd_stage if n == "er_broad" else f, w) for n, f, w in rp.STAGES))
    res = rp.run_reproduce(tmp_path / "rp", scale="tiny", seed=3, workers=1, progress=False,
                           stages=["excluded_volume", "network", "er_broad"])
    assert math.isnan(res["er_broad"]["k_half"])
    again = rp.run_reproduce(tmp_path / "rp", scale="tiny", workers=1, progress=False, stages=["er_broad"])
    assert same(again["er_broad"], res["er_broad"])  # resumed from the strict file: the same floats

    # a DEM run folder of an older version (bare NaN in state.json), shipped: strict copies, same values
    old = tmp_path / "oldrun"
    shutil.copytree(shipped_root() / "n500_theta20_r0", old)
    state = read_json(old / "state.json")
    state["snapshots"][0]["row"]["eta_alpha"] = NAN
    (old / "state.json").write_text(json.dumps(state, indent=2))  # Python's json: a bare NaN
    (old / "shipped.json").unlink()
    ship_run(old, tmp_path / "shipped" / "run")
    assert math.isnan(read_json(tmp_path / "shipped" / "run" / "state.json")["snapshots"][0]["row"]["eta_alpha"])

    files = sorted(p for p in tmp_path.rglob("*.json") if "oldrun" not in p.parts)
    names = {p.relative_to(tmp_path).as_posix() for p in files}
    assert {"sw/manifest.json", "nz/manifest.json", "es/manifest.json", "fe/manifest.json", "vo/manifest.json",
            "sim/manifest.json", "sim/SIMULATED_cluster_weights.json", "rp/manifest.json",
            "rp/stages/excluded_volume.json", "rp/stages/network.json", "rp/stages/er_broad.json",
            "shipped/run/state.json", "shipped/run/shipped.json", "shipped/run/timing.json",
            "shipped/run/manifest.json"} <= names, names
    for p in files:
        strict_load(p.read_text())
    assert NONFINITE_KEY in strict_load((tmp_path / "rp" / "stages" / "er_broad.json").read_text())
