"""`tanglenet reproduce` at smoke-test sizes: every stage, every figure, the report and its table.

The tiny scale only checks the machinery (its numbers are far too noisy to compare with the
paper); the quick and full scales are run by hand (docs/reproduce.md).
"""

import json
import math

import numpy as np
import pandas as pd
import pytest

pytest.importorskip("matplotlib")

from tanglenet.study.figures import FIGURES  # noqa: E402
from tanglenet.study.reproduce import REPORT_ROWS, SCALES, STAGE_IDS, STAGES, run_reproduce, stage_entropy  # noqa: E402


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("reproduce") / "run"
    res = run_reproduce(out, scale="tiny", seed=12345, workers=1, progress=False)
    return out, res


def test_every_stage_finished(tiny_run):
    out, res = tiny_run
    for name, _, _ in STAGES:
        assert (out / "stages" / f"{name}.json").exists(), name
    for path in sorted(out.rglob("*.json")):  # strict JSON (issue 17): no bare NaN or Infinity anywhere
        json.loads(path.read_text(), parse_constant=lambda token: pytest.fail(f"bare {token} in {path}"))
        assert name in res
    man = json.loads((out / "manifest.json").read_text())
    assert man["entropy"] == 12345 and man["params"]["scale"] == "tiny"
    assert man["kind"] == "tanglenet.reproduce"


def test_every_figure_and_the_report_exist(tiny_run):
    out, res = tiny_run
    figs = res["figures"]["figures"]
    for stem in FIGURES:
        assert figs[stem] == f"figures/{stem}.png", figs[stem]
        png = out / "figures" / f"{stem}.png"
        assert png.stat().st_size > 10_000
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    md = (out / "report.md").read_text()
    html = (out / "report.html").read_text()
    for stem in FIGURES:
        assert f"figures/{stem}.png" in md
    dem, shipped = res["dem"], res["dem_shipped"]
    assert html.count("data:image/png;base64,") == len(FIGURES) + len(dem.get("figures", {})) + len(shipped["figures"])
    assert "tiny" in md
    # the shipped paper-scale runs are drawn whether or not LAMMPS is installed
    assert shipped["available"] and "## DEM at the paper's sizes (shipped runs)" in md
    assert {"dem_shipped_time", "dem_shipped_percolation", "dem_shipped_degree_time", "dem_shipped_packing",
            "dem_shipped_alpha_shape", "dem_shipped_lifted_theta", "dem_shipped_cluster_sizes",
            "dem_shipped_lifted_time", "dem_shipped_network", "dem_shipped_incontainer_sizes"} <= set(shipped["figures"])
    for stem, ref in shipped["figures"].items():
        assert (out / ref).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and f"![{stem}]({ref})" in md
    for row in shipped["table"]:
        assert f"| {row['label']} | {row['t']:.4g} | {row['seeds']} |" in md
    for p in shipped["provenance"]:
        assert f"| {p['run']} | {p['entropy']} |" in md
    if not dem["available"]:  # no LAMMPS: the report says why the DEM part is absent
        assert f"DEM figures (live run): not available — {dem['reason']}" in md
        return
    # the DEM stage (tiny: one small run and one lift): its figures, its table in the report
    lifted_network = {"dem_lifted_time", "dem_degree_time", "dem_degree_distribution", "dem_percolation",
                      "dem_vertical_length", "dem_fss", "dem_lifted_3d"}
    drawn, skipped = set(dem["figures"]), set(dem["figures_skipped"])
    assert drawn | skipped == {"dem_time", "dem_packing", "dem_lifted"} | lifted_network
    assert not drawn & skipped
    # one lift time: no S1(t) of lifted clusters, and the report says why
    assert "one snapshot time" in dem["figures_skipped"]["dem_lifted_time"]
    assert not any(why.startswith("failed") for why in dem["figures_skipped"].values()), dem["figures_skipped"]
    for stem, why in dem["figures_skipped"].items():
        assert f"- {stem}: {why}" in md
    for stem, ref in dem["figures"].items():
        assert ref == f"dem/figures/{stem}.png" and (out / ref).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        assert f"![{stem}]({ref})" in md
    assert "## DEM (LAMMPS), a small live run" in md and "DEM figures (live run): included" in md
    run = dem["runs"][0]
    assert [o["t"] for o in run["observables"]] == dem["times"]
    for o in run["observables"]:
        assert 0 < o["S1"] <= 1 and o["mean_degree"] >= 0
        assert f"| {run['theta']:g} | {o['t']:.4g} | {o['S1']:.3g} |" in md
    lift = run["lifts"][0]
    assert sum(lift["cluster_sizes"]) == dem["n"] and 0 < lift["S1"] <= 1
    # every LAMMPS seed traces back to the dem stage's entropy (spawn key (theta index, 0))
    man = json.loads((out / "dem" / run["folder"] / "manifest.json").read_text())
    assert man["entropy"] == stage_entropy(12345, STAGE_IDS["dem"]) and man["params"]["spawn_key"] == [0, 0]


def test_report_table_has_the_expected_rows_with_finite_numbers(tiny_run):
    out, _ = tiny_run
    table = pd.read_csv(out / "report_table.csv")
    names = list(table["quantity"])
    for row in REPORT_ROWS:
        # the row itself, or its per-N / per-<k> family ("<k>/eta (N = 500)", "C ring at <k> = 2.1")
        hits = table[[q == row or q.startswith(row + " (N =") or q.startswith(row + " at ") for q in names]]
        assert len(hits), f"row {row!r} missing from {names}"
        if row.startswith("eta_c ring (S2/S1"):
            # the fitted crossing is NaN, not a noise crossing, where the curves of 10 tiny sweeps do not
            # cross inside the window; the row then says so
            bad = hits[~np.isfinite(hits["value"])]
            assert (bad["status"] == "not available").all(), bad[["quantity", "status"]]
            continue
        assert np.all(np.isfinite(hits["value"])), (row, hits["value"].tolist())
    kn = table[table["quantity"].str.startswith("<k>/eta (N =")]
    assert len(kn) == len(SCALES["tiny"].fss_ns)
    assert (table["quantity"] == "<k>/eta extrapolated to N -> inf").sum() == 1
    # uncertainties where the quantity has one; the sigma columns follow from them
    for row in ("v_ex ring", "eta_c ring (periodic wrapping)", "<k>_c sphere", "tau"):
        r = table[table["quantity"] == row].iloc[0]
        assert r["error"] > 0 and math.isfinite(r["diff_paper_sigma"])
        assert math.isclose(r["diff_paper_sigma"], (r["value"] - r["paper"]) / r["error"], rel_tol=1e-9)
        # the pull against the row's reference, and the status that follows from it (limit: 2 sigma)
        pull = (r["value"] - r["reference"]) / math.hypot(r["error"], r["reference_err"])
        assert math.isclose(r["pull"], pull, rel_tol=1e-9)
        assert (r["status"] == "reproduced") == (abs(pull) <= 2), (row, pull, r["status"])
        if r["status"] != "reproduced":
            assert r["status"].startswith("not reproduced at this scale: ") and len(r["status"]) > 35
    md = (out / "report.md").read_text()
    assert "| v_ex ring | 1.047 | 1.047 |" in md


def test_rerun_resumes_without_recomputing(tiny_run):
    out, res = tiny_run
    before = {p.name: p.stat().st_mtime_ns for p in (out / "stages").glob("*.json")}
    again = run_reproduce(out, scale="tiny", workers=1, progress=False)
    after = {p.name: p.stat().st_mtime_ns for p in (out / "stages").glob("*.json")}
    assert before == after
    # NaN where the tiny curves do not cross inside the window: equal as NaN
    assert np.array_equal(again["nz_ring"]["threshold"]["eta_c"], res["nz_ring"]["threshold"]["eta_c"], equal_nan=True)
    assert np.array_equal(again["nz_periodic"]["ring"]["mean"]["eta_c"], res["nz_periodic"]["ring"]["mean"]["eta_c"],
                          equal_nan=True)


def test_a_folder_of_another_scale_or_seed_is_refused(tiny_run):
    out, _ = tiny_run
    with pytest.raises(ValueError, match="tiny"):
        run_reproduce(out, scale="quick", progress=False)
    with pytest.raises(ValueError, match="seed"):
        run_reproduce(out, scale="tiny", seed=1, progress=False)


def test_stage_entropies_are_distinct_and_reproducible():
    assert set(STAGE_IDS) == {name for name, _, _ in STAGES}
    assert len(set(STAGE_IDS.values())) == len(STAGE_IDS)
    a = [stage_entropy(7, i) for i in STAGE_IDS.values()]
    assert len(set(a)) == len(a)
    assert a == [stage_entropy(7, i) for i in STAGE_IDS.values()]


def test_cli_refuses_two_scales(tmp_path, capsys):
    from tanglenet.cli.main import main

    assert main(["reproduce", "--quick", "--full", "--out", str(tmp_path / "x")]) == 2
    assert "choose one of" in capsys.readouterr().err


def test_unknown_scale_is_refused(tmp_path):
    with pytest.raises(ValueError, match="unknown scale"):
        run_reproduce(tmp_path / "x", scale="huge", progress=False)
    assert not (tmp_path / "x").exists()


def test_missing_inputs_are_reported_not_raised(tmp_path):
    from tanglenet.study.figures import write_all_figures

    out = write_all_figures(tmp_path, {})
    assert set(out) == set(FIGURES)
    # the experiment panels come from the bundled (simulated) example table, not from the stages
    assert out.pop("fig1_experiment_SIMULATED").endswith(".png")
    # and the C-arc figure from the shipped tables (tanglenet/data/carc) and shipped DEM lifts
    assert out.pop("carc_thresholds").endswith(".png")
    assert all(v.startswith("error:") for v in out.values()), out


def test_a_failing_stage_degrades_gracefully(tiny_run, tmp_path, monkeypatch):
    import shutil

    import tanglenet.study.reproduce as rp

    out, _ = tiny_run
    dst = tmp_path / "copy"
    shutil.copytree(out, dst)

    def boom(ctx):
        raise RuntimeError("no spectra today")

    monkeypatch.setattr(rp, "STAGES", tuple((n, boom if n == "spectra" else f, w) for n, f, w in rp.STAGES))
    res = rp.run_reproduce(dst, scale="tiny", workers=1, progress=False, redo=("spectra", "figures", "report"))
    assert res["spectra"]["failed"]
    assert (dst / "stages" / "spectra.failed.json").exists()
    assert not (dst / "stages" / "spectra.json").exists()  # a rerun retries it
    assert res["figures"]["figures"]["ed_fig9_spectra"].startswith("error:")
    assert res["figures"]["figures"]["fig4_finite_size_scaling"] == "figures/fig4_finite_size_scaling.png"
    md = (dst / "report.md").read_text()
    assert "stage spectra not available: RuntimeError: no spectra today" in md


def test_every_stage_records_wall_and_cpu_seconds(tiny_run):
    out, res = tiny_run
    for name, _, _ in STAGES:
        d = json.loads((out / "stages" / f"{name}.json").read_text())
        assert d["seconds"] >= 0 and d["cpu_seconds"] >= 0, name
    assert sum(json.loads((out / "stages" / f"{n}.json").read_text())["cpu_seconds"] for n, _, _ in STAGES) > 0
    head = (out / "report.md").read_text().split("## Comparison table")[0]
    assert "wall clock" in head and "CPU time of the stages" in head


def test_density_fits_degrade_per_size():
    """One N whose eta(<k>) fit cannot be made (here: 3 densities) leaves the others; the reason is kept,
    and the report says which sizes were not fitted (the ring_fss stage no longer fails on it)."""
    from tanglenet.study.reproduce import _density_fits
    from tanglenet.study.report import _fit_notes

    k = np.linspace(0.5, 4.0, 8)
    good = pd.DataFrame({"n": 1000, "mean_degree": k, "eta": 1.05 * k + 0.02 * k ** 2.5})
    short = pd.DataFrame({"n": 250, "mean_degree": k[:3], "eta": k[:3]})
    fits, failed = _density_fits(pd.concat([short, good], ignore_index=True))
    assert list(fits) == [1000] and list(failed) == [250]
    assert "at least 4 densities" in failed[250]
    assert fits[1000]["ill_determined"] == []
    assert abs(fits[1000]["p3"] - 2.5) < 1e-3
    notes = _fit_notes({"ring_fss": {"fits": fits, "fits_failed": failed}})
    assert len(notes) == 1 and "not fitted at this scale" in notes[0] and "N = 250" in notes[0]
    # a straight line: the power-law term is not determined; kept as an interpolant and said so
    noise = np.random.default_rng(3).normal(0, 0.01, k.size)
    lin = pd.DataFrame({"n": 500, "mean_degree": k, "eta": 1.1 * k + noise})
    fits, failed = _density_fits(lin)
    assert not failed and fits[500]["ill_determined"]  # p2 -> 0 leaves p3 free (or p3 -> 1, p1 ~ -p2)
    assert "ill-determined" in _fit_notes({"ring_fss": {"fits": fits, "fits_failed": {}}})[0]


def test_critical_quantities_are_measured_at_the_more_precise_threshold(tmp_path):
    """tau and the periodic beta/gamma slopes are measured at the run's own periodic eta_c only when it
    is more precise than the stored large-run value; otherwise at that value (a quick run's +-0.04
    eta_c biased tau by -4 sigma, session 8)."""
    from tanglenet.reference import RING_ETA_C_MEASURED
    from tanglenet.study.reproduce import SCALES, Context, _measuring_threshold

    res = {"nz_periodic": {"ring": {"mean": {"eta_c": 2.079, "eta_c_err": 0.038}}}}
    ctx = Context(out=tmp_path, scale=SCALES["tiny"], root=5, workers=1, progress=False, results=res)
    e, de, src = _measuring_threshold(ctx)
    assert (e, de) == (RING_ETA_C_MEASURED.value, RING_ETA_C_MEASURED.error) and "reference" in src
    res["nz_periodic"]["ring"]["mean"] = {"eta_c": 2.1071, "eta_c_err": RING_ETA_C_MEASURED.error / 2}
    assert _measuring_threshold(ctx)[:2] == (2.1071, RING_ETA_C_MEASURED.error / 2)
    res["nz_periodic"] = {}
    assert _measuring_threshold(ctx)[0] == RING_ETA_C_MEASURED.value


def test_gallery_copies_a_finished_run_and_refuses_others(tiny_run, tmp_path):
    from tanglenet.study.gallery import main, write_gallery

    out, res = tiny_run
    dest = tmp_path / "gallery"
    info = write_gallery(out, dest)
    assert info["scale"] == "tiny" and info["entropy"] == "12345"
    for stem in FIGURES:
        assert (dest / "figures" / f"{stem}.png").read_bytes() == (out / "figures" / f"{stem}.png").read_bytes()
    from tanglenet.study.gallery import without_pdf_links
    report = (out / "report.md").read_text()
    assert "([PDF](" in report  # the run's report links its PDFs; the gallery's does not (no PDFs copied)
    assert (dest / "report.md").read_text() == without_pdf_links(report)
    assert ".pdf" not in (dest / "report.md").read_text()
    stages = (dest / "stages.md").read_text()
    for name, _, _ in STAGES:
        assert f"| {name} |" in stages
    assert set(info["stage_seconds"]) == {name for name, _, _ in STAGES}
    # the DEM runs' own wall times, whether or not the dem stage's last call resumed them
    dem_runs = {p.parent.name for p in (out / "dem").glob("*/timing.json")}
    assert set(info["dem_run_seconds"]) == dem_runs
    assert all(v > 0 for v in info["dem_run_seconds"].values())
    assert ("| DEM run |" in stages) == bool(dem_runs)
    assert not list(dest.rglob("*.pdf"))
    # the same run again: replaced in place; another run's gallery: refused without --force
    assert write_gallery(out, dest)["files"] == info["files"]
    g = json.loads((dest / "gallery.json").read_text())
    (dest / "gallery.json").write_text(json.dumps({**g, "entropy": "1"}))
    with pytest.raises(ValueError, match="another run"):
        write_gallery(out, dest)
    assert main([str(out), str(dest)]) == 2
    assert main([str(out), str(dest), "--force"]) == 0
    # an unfinished run is refused, naming the missing stage
    (out / "stages" / "report.json").rename(out / "stages" / "report.json.bak")
    try:
        with pytest.raises(ValueError, match="stage\\(s\\) report"):
            write_gallery(out, tmp_path / "g2")
    finally:
        (out / "stages" / "report.json.bak").rename(out / "stages" / "report.json")
    with pytest.raises(ValueError, match="not a gallery"):
        (tmp_path / "other").mkdir()
        (tmp_path / "other" / "x.txt").write_text("mine")
        write_gallery(out, tmp_path / "other")
