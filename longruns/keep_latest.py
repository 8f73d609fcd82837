"""Prune a long run's folder to what a resume needs before it is committed (longruns/README.md).

Deletes the bodies tables of a lift's earlier clusters (``restart/lift_<t>_<k>.bodies.*`` with k
below that of the one its ``lift_state.json`` names; a later one may be a cluster being committed
right now), and nothing else: the snapshots' bodies tables, the relaxed
state, every result table and every state file stay.  Prints what it removed.

    python longruns/keep_latest.py longruns/<run>
"""

import json
import re
import sys
from pathlib import Path


PATTERN = re.compile(r"^(lift_t[0-9.]+)_([0-9]{5})\.bodies\.(parquet|json)$")


def keep_latest(run: Path) -> list[Path]:
    named = {}   # lift prefix -> index of the cluster its lift_state.json names
    for ls in run.glob("lift_t*/lift_state.json"):
        rel = json.loads(ls.read_text()).get("restart") or ""
        m = PATTERN.match(Path(rel).name[:-len(".restart")] + ".bodies.json")
        if m:
            named[m.group(1)] = int(m.group(2))
    removed = []
    for p in sorted((run / "restart").glob("lift_t*.bodies.*")):
        m = PATTERN.match(p.name)
        if m and m.group(1) in named and int(m.group(2)) < named[m.group(1)]:
            p.unlink()
            removed.append(p)
    return removed


if __name__ == "__main__":
    for arg in sys.argv[1:]:
        for p in keep_latest(Path(arg)):
            print("removed", p)
