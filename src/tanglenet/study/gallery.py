"""The reference gallery: a finished ``tanglenet reproduce`` run copied into the documentation.

``tanglenet reproduce --full`` takes hours (its MC stages) and more (its DEM stage, issue 14); its
report, comparison table and PNG figures are worth keeping beside the code that made them, so that
a reader sees the paper's sizes without running them.  :func:`write_gallery` copies them from a
finished run folder into ``dest`` (``docs/reference-gallery`` by ``make gallery``) with
``stages.md``, the wall and CPU time of every stage and the load it ran at, and ``gallery.json``,
the run's provenance (scale, root entropy, tanglenet version, git revision, what was copied).

It refuses an unfinished run (a stage without its result, or no report), and a ``dest`` that holds
another run's gallery (another scale or entropy) unless ``force``: no command overwrites a result
it did not make.  PDFs are not copied (the PNGs are the same figures), and the copied report drops
its links to them.
"""

from __future__ import annotations

import re
from pathlib import Path

from ..io import atomic_write_bytes, atomic_write_text, read_json, write_json
from .reproduce import STAGES

__all__ = ["GALLERY_KIND", "write_gallery", "stage_table", "dem_time_table", "without_pdf_links"]

GALLERY_KIND = "tanglenet.reference-gallery"


def _fmt(sec) -> str:
    if sec is None:
        return "—"
    sec = float(sec)
    if sec >= 3600:
        return f"{sec / 3600:.2f} h"
    return f"{sec / 60:.1f} min" if sec >= 60 else f"{sec:.1f} s"


def stage_table(run) -> tuple[str, dict]:
    """A markdown table of the stages of the reproduce run in ``run``: wall time, CPU time and the
    1-minute load average at the stage's end, from ``stages/<name>.json``; and ``{stage: seconds}``.

    Examples
    --------
    >>> import tempfile, json, pathlib
    >>> d = pathlib.Path(tempfile.mkdtemp()); (d / "stages").mkdir()
    >>> _ = (d / "stages" / "report.json").write_text(json.dumps({"seconds": 2.0, "cpu_seconds": 1.5}))
    >>> md, secs = stage_table(d)
    >>> secs
    {'report': 2.0}
    """
    run = Path(run)
    rows = ["| stage | wall | CPU | load (1 min) at its end |", "|---|---|---|---|"]
    secs = {}
    for name, _, _ in STAGES:
        p = run / "stages" / f"{name}.json"
        if not p.exists():
            continue
        d = read_json(p)
        load = d.get("load_average")
        secs[name] = d.get("seconds")
        rows.append(f"| {name} | {_fmt(d.get('seconds'))} | {_fmt(d.get('cpu_seconds'))} | "
                    f"{'—' if not load else f'{float(load[0]):.1f}'} |")
    total = sum(v for v in secs.values() if v is not None)
    rows.append(f"| **all** | **{_fmt(total)}** | | |")
    return "\n".join(rows) + "\n", secs


def dem_time_table(run) -> tuple[str, dict]:
    """A markdown table of the DEM runs' own wall times in ``run/dem/*/`` (``timing.json``: pour,
    settle, shaking and snapshots summed over the run's calls; each ``lift_t*/summary.json``), and
    ``{run folder: seconds}``; empty when the run has no DEM folders.

    The ``dem`` stage's own time is that of its last call: a stage that resumed finished runs (after a
    stop, or after the runs were computed beside the other stages) took seconds, while the runs
    themselves took hours - this table says how long.

    Examples
    --------
    >>> import tempfile, json, pathlib
    >>> d = pathlib.Path(tempfile.mkdtemp()); (d / "dem" / "theta20_r0" / "lift_t2.000000").mkdir(parents=True)
    >>> _ = (d / "dem" / "theta20_r0" / "timing.json").write_text(json.dumps(
    ...     {"calls": [{"pour_wall_s": 10.0, "settle_wall_s": 50.0, "shake_wall_s": 600.0, "snapshot_wall_s": 5.0}]}))
    >>> _ = (d / "dem" / "theta20_r0" / "lift_t2.000000" / "summary.json").write_text(json.dumps({"t": 2.0, "wall_s": 900.0}))
    >>> md, secs = dem_time_table(d)
    >>> secs
    {'theta20_r0': 1565.0}
    """
    rows = ["| DEM run | pour + settle | shaking | snapshots | lifts | all |", "|---|---|---|---|---|---|"]
    secs = {}
    for folder in sorted(p for p in Path(run, "dem").glob("*") if (p / "timing.json").exists()):
        calls = read_json(folder / "timing.json").get("calls", [])

        def total(key):
            return sum(float(c.get(key) or 0.0) for c in calls)

        settle = total("pour_wall_s") + total("settle_wall_s")
        shake, snap = total("shake_wall_s"), total("snapshot_wall_s")
        lifts = []
        for summ in sorted(folder.glob("lift_t*/summary.json")):
            d = read_json(summ)
            lifts.append((float(d.get("t", float("nan"))), float(d.get("wall_s") or 0.0)))
        lift_s = sum(w for _, w in lifts)
        secs[folder.name] = settle + shake + snap + lift_s
        lift_txt = ", ".join(f"t = {t:g} s: {_fmt(w)}" for t, w in lifts) or "—"
        rows.append(f"| {folder.name} | {_fmt(settle)} | {_fmt(shake)} | {_fmt(snap)} | {lift_txt} | "
                    f"{_fmt(secs[folder.name])} |")
    if not secs:
        return "", secs
    return "\n".join(rows) + "\n", secs


_PDF_LINK = re.compile(r"[ \t]*\(\[PDF\]\([^()]*\.pdf\)\)")


def without_pdf_links(report: str) -> str:
    r"""The report's text without its ``([PDF](...pdf))`` links: the gallery copies the PNGs only.

    >>> without_pdf_links("[a.png](figures/a.png) ([PDF](figures/a.pdf)) (b)")
    '[a.png](figures/a.png) (b)'
    >>> without_pdf_links("![a](figures/a.png)\n([PDF](figures/a.pdf))\n")
    '![a](figures/a.png)\n\n'
    """
    return _PDF_LINK.sub("", report)


def write_gallery(run, dest, *, force: bool = False) -> dict:
    """Copy the finished reproduce run in ``run`` into the gallery folder ``dest``.

    Parameters
    ----------
    run : path
        A folder written by ``tanglenet reproduce`` (any scale) with every stage finished.
    dest : path
        The gallery folder (created; its earlier content from the same run is replaced).
    force : bool
        Replace a gallery of another run (another scale or root entropy).

    Returns
    -------
    dict
        What ``gallery.json`` records: scale, entropy, version, git revision, files, stage seconds.

    Raises
    ------
    ValueError
        For a folder that is not a reproduce run, an unfinished run (naming the missing stages), or
        a ``dest`` holding another run's gallery without ``force``.

    Examples
    --------
    >>> write_gallery("/nonexistent/run", "/tmp/g")
    Traceback (most recent call last):
    ...
    ValueError: /nonexistent/run is not a tanglenet reproduce run (no manifest.json)
    """
    run, dest = Path(run), Path(dest)
    if not (run / "manifest.json").exists():
        raise ValueError(f"{run} is not a tanglenet reproduce run (no manifest.json)")
    man = read_json(run / "manifest.json")
    if man.get("kind") != "tanglenet.reproduce":
        raise ValueError(f"{run} holds a {man.get('kind')!r} result, not a tanglenet reproduce run")
    missing = [name for name, _, _ in STAGES if not (run / "stages" / f"{name}.json").exists()]
    if missing or not (run / "report.md").exists():
        raise ValueError(f"{run} is not finished: no result for stage(s) {', '.join(missing) or '-'}"
                         f"{'' if (run / 'report.md').exists() else ' and no report.md'}; rerun "
                         "tanglenet reproduce on it (it resumes)")
    scale = man["params"].get("scale")
    entropy = str(man["entropy"])
    old = dest / "gallery.json"
    if old.exists() and not force:
        prev = read_json(old)
        if prev.get("kind") != GALLERY_KIND or (prev.get("scale"), str(prev.get("entropy"))) != (scale, entropy):
            raise ValueError(f"{dest} holds the gallery of another run (scale {prev.get('scale')!r}, entropy "
                             f"{prev.get('entropy')}); pass force=True (--force) to replace it")
    elif dest.exists() and any(dest.iterdir()) and not old.exists() and not force:
        raise ValueError(f"{dest} exists and is not a gallery; choose another folder or pass force=True")
    dest.mkdir(parents=True, exist_ok=True)
    files = []
    for src in sorted(list(run.glob("figures/*.png")) + list(run.glob("dem/figures/*.png"))):
        rel = src.relative_to(run)
        (dest / rel).parent.mkdir(parents=True, exist_ok=True)
        atomic_write_bytes(dest / rel, src.read_bytes())
        files.append(str(rel))
    for name in ("report.md", "report_table.csv"):
        if (run / name).exists():
            text = (run / name).read_text()
            atomic_write_text(dest / name, without_pdf_links(text) if name == "report.md" else text)
            files.append(name)
    table, secs = stage_table(run)
    dem_table, dem_secs = dem_time_table(run)
    if dem_table:
        table += ("\nThe DEM runs' own wall times (their `timing.json` and lift summaries; the `dem` stage's "
                  "time above is that of its last call, which resumes runs already finished):\n\n" + dem_table)
    atomic_write_text(dest / "stages.md", f"# Stage times of the {scale} run (root entropy {entropy})\n\n" + table)
    files.append("stages.md")
    info = {"kind": GALLERY_KIND, "scale": scale, "entropy": entropy, "run": str(run),
            "tanglenet_version": man.get("tanglenet_version"),
            "git_revision": man.get("git_revision"), "stage_seconds": secs, "dem_run_seconds": dem_secs,
            "files": files}
    write_json(old, info)
    return info


def main(argv=None) -> int:
    """``python -m tanglenet.study.gallery RUN DEST [--force]`` (``make gallery``)."""
    import argparse
    import sys

    ap = argparse.ArgumentParser(prog="python -m tanglenet.study.gallery", description=__doc__.split("\n\n")[0])
    ap.add_argument("run", help="a finished tanglenet reproduce folder")
    ap.add_argument("dest", help="the gallery folder (e.g. docs/reference-gallery)")
    ap.add_argument("--force", action="store_true", help="replace the gallery of another run")
    args = ap.parse_args(argv)
    try:
        info = write_gallery(args.run, args.dest, force=args.force)
    except ValueError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print(f"wrote {len(info['files'])} files of the {info['scale']} run (entropy {info['entropy']}) into {args.dest}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
