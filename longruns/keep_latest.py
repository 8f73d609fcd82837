"""Prune a long run's folder to what a resume needs before it is committed (longruns/README.md).

Deletes the bodies tables of a lift's earlier clusters (``restart/lift_<t>_<k>.bodies.*``) except
the one its ``lift_state.json`` names, and nothing else: the snapshots' bodies tables, the relaxed
state, every result table and every state file stay.  Prints what it removed.

    python longruns/keep_latest.py longruns/<run>
"""

import json
import re
import sys
from pathlib import Path


def keep_latest(run: Path) -> list[Path]:
    named = set()
    for ls in run.glob("lift_t*/lift_state.json"):
        rel = json.loads(ls.read_text()).get("restart")
        if rel:
            named.add(Path(rel).name[:-len(".restart")])
    removed = []
    for p in sorted((run / "restart").glob("lift_t*_[0-9][0-9][0-9][0-9][0-9].bodies.*")):
        stem = re.sub(r"\.bodies\.(parquet|json)$", "", p.name)
        if stem not in named:
            p.unlink()
            removed.append(p)
    return removed


if __name__ == "__main__":
    for arg in sys.argv[1:]:
        for p in keep_latest(Path(arg)):
            print("removed", p)
