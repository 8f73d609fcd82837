"""Carry a long run's LAMMPS restarts from one machine to the next (longruns/README.md).

A LAMMPS binary restart holds the contact (friction) histories that a bodies table does not; a lift
resumed from a bodies table on a new machine restarts every contact's friction from zero, which at
N = 500 lowered a lift's S1 by about 0.09 (docs/dem.md, "Portable states").  So before a session ends
the restarts a resume needs are committed, compressed, beside their bodies tables, and unpacked on the
next machine before anything resumes:

    python longruns/pack_restarts.py pack longruns/*/      # before the final commit (save.sh --restarts)
    python longruns/pack_restarts.py unpack longruns/*/    # before resuming (resume.sh does it)

``pack`` writes ``restart/<name>.restart.gz`` for every restart the run's state files name (the
run's current restart, while it has shaking left or no lift; for each unfinished lift, its pull's half-way restart, else its last
cluster's restart, else the snapshot it starts from) and removes every other ``*.restart.gz`` of the folder, so
the tree holds one per run and one per lift (2.8 MB each at N = 1400).  A gz is written to a temporary name and renamed; it is rewritten
only when its restart is newer.  ``unpack`` writes each ``<name>.restart`` that is missing from its gz
(never over an existing restart).  The binary restart format is portable between machines of the
same byte order running the same LAMMPS (the manifest records its version; check it before resuming on a
new machine: `tanglenet dem check`).
"""

import gzip
import json
import os
import shutil
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import shake_on  # noqa: E402


def needed(run: Path) -> set[str]:
    """The restart files (relative to ``run``) a resume of ``run`` reads first."""
    rels = set()
    state = run / "state.json"
    lifts = list(run.glob("lift_t*/lift_state.json"))
    shaking_on = (run / "shake_on.json").exists() and shake_on.pending(run)
    if state.exists() and (shaking_on or not lifts):   # the run itself goes on from its restart
        rel = json.loads(state.read_text()).get("restart")
        if rel:
            rels.add(rel)
    for ls_path in lifts:
        ls = json.loads(ls_path.read_text())
        if ls.get("done"):
            continue
        pull = (ls.get("pull") or {}).get("restart")
        if pull:                      # a resume starts from the pull's half-way restart
            rels.add(pull)
        elif ls.get("restart"):
            rels.add(ls["restart"])
        else:
            cfg = ls_path.with_name("lift_config.json")
            snap = json.loads(cfg.read_text()).get("snapshot_restart") if cfg.exists() else None
            if snap:
                rels.add(snap)
    return rels


def pack(run: Path) -> list[str]:
    done = []
    keep = set()
    for rel in sorted(needed(run)):
        src = run / rel
        if not src.exists():
            continue
        gz = src.with_name(src.name + ".gz")
        keep.add(gz.name)
        if gz.exists() and gz.stat().st_mtime >= src.stat().st_mtime:
            continue
        tmp = gz.with_name(gz.name + ".tmp")
        with open(src, "rb") as fin, gzip.open(tmp, "wb", compresslevel=6) as fout:
            shutil.copyfileobj(fin, fout, 1 << 20)
        os.replace(tmp, gz)
        done.append(f"packed {gz} ({gz.stat().st_size / 1e6:.1f} MB of {src.stat().st_size / 1e6:.1f} MB)")
    for gz in sorted((run / "restart").glob("*.restart.gz")):
        if gz.name not in keep:
            gz.unlink()
            done.append(f"removed {gz}")
    return done


def unpack(run: Path) -> list[str]:
    done = []
    for gz in sorted((run / "restart").glob("*.restart.gz")):
        dst = gz.with_name(gz.name[:-len(".gz")])
        if dst.exists():
            continue
        tmp = dst.with_name(dst.name + ".tmp")
        with gzip.open(gz, "rb") as fin, open(tmp, "wb") as fout:
            shutil.copyfileobj(fin, fout, 1 << 20)
        os.replace(tmp, dst)
        done.append(f"unpacked {dst}")
    return done


if __name__ == "__main__":
    if len(sys.argv) < 3 or sys.argv[1] not in ("pack", "unpack"):
        raise SystemExit("usage: python longruns/pack_restarts.py pack|unpack RUN [RUN ...]")
    action = pack if sys.argv[1] == "pack" else unpack
    for arg in sys.argv[2:]:
        run = Path(arg)
        if (run / "PAUSED").exists():
            continue
        for line in action(run):
            print(line)
