"""Ship a long run with the package once a lift of it is done (longruns/README.md).

    python longruns/ship.py RUN DEST --command TEXT [--lift-from TWIN/lift_t<T>] [--replace]

copies the compact tables of the run folder RUN into DEST (``tanglenet.dem.shipped.ship_run``:
snapshots, networks, observables, manifest, every finished lift).  ``--lift-from`` first copies a
finished lift made in a twin folder into RUN: a run folder being lifted is locked, so a run lifted
at two times is two copies of one state (``n1400_theta20_r0_again`` lifted at t = 0,
``..._again_shaken`` shaken on and lifted at 1 s); the lift is copied only if the twin's snapshot
and network at the lift's time equal RUN's, table for table.  ``--replace``: DEST may hold a shipped
copy of *another* run of the same seed (a packing made again from its manifest replacing one that
could not be), which is deleted first; without it ``ship_run`` refuses anything but an earlier copy
of RUN itself.  ``--command`` is recorded in ``shipped.json``: how RUN was made.
"""

import argparse
import shutil
import sys
from pathlib import Path

import pandas as pd

from tanglenet.dem.run import snapshot_name
from tanglenet.dem.shipped import ship_run
from tanglenet.io import read_json


def adopt_lift(run: Path, lift: Path) -> bool:
    """Copy the finished lift folder ``lift`` (of a twin folder of ``run``) into ``run``; False if
    ``run`` already holds a finished lift of that time.  ``ValueError`` if the lift is not finished or
    the twin's snapshot or network at its time differs from ``run``'s."""
    if not (lift / "summary.json").exists():
        raise ValueError(f"{lift} is not a finished lift (no summary.json)")
    if (run / lift.name / "summary.json").exists():
        return False
    stem = snapshot_name(float(read_json(lift / "summary.json")["t"]))
    for sub in ("snapshots", "networks"):
        mine, theirs = run / sub / f"{stem}.parquet", lift.parent / sub / f"{stem}.parquet"
        if not (mine.exists() and theirs.exists() and pd.read_parquet(mine).equals(pd.read_parquet(theirs))):
            raise ValueError(f"{theirs} is not {mine}: {lift} is a lift of another state than {run}'s")
    tmp = run / (lift.name + ".tmp")
    shutil.rmtree(tmp, ignore_errors=True)
    shutil.copytree(lift, tmp, ignore=shutil.ignore_patterns("*.tmp"))
    shutil.rmtree(run / lift.name, ignore_errors=True)   # an unfinished lift of that time in run
    tmp.rename(run / lift.name)
    return True


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("run", type=Path)
    ap.add_argument("dest", type=Path)
    ap.add_argument("--command", required=True, help="how the run was made (recorded in shipped.json)")
    ap.add_argument("--lift-from", type=Path, action="append", default=[], help="a finished lift of a twin folder")
    ap.add_argument("--replace", action="store_true", help="DEST may hold another run of the same seed")
    a = ap.parse_args(argv)
    for lift in a.lift_from:
        print(f"{lift}: {'copied into ' + str(a.run) if adopt_lift(a.run, lift) else 'already there'}")
    if a.replace and (a.dest / "shipped.json").exists():
        old, new = read_json(a.dest / "shipped.json"), read_json(a.run / "manifest.json")
        if old.get("entropy") != new["entropy"] or int(old["n"]) != int(new["params"]["n"]):
            sys.exit(f"{a.dest} holds a run of another seed or N (entropy {old.get('entropy')}, N {old['n']}); "
                     "not replacing it")
        if old.get("source") != str(a.run):
            shutil.rmtree(a.dest)
    info = ship_run(a.run, a.dest, command=a.command)
    print(f"shipped {a.run} -> {a.dest}: times {info['times']}, lifts {info['lifts']}")


if __name__ == "__main__":
    main()
