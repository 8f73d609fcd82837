"""Which in-container links are mechanical bonds?  Hopf vs the arc criteria against DEM lifts.

Part 3 of issue 19 (docs/carc.md): :func:`tanglenet.dem.results.bond_prediction` for every
finished lift (``*/lift_t*/summary.json``) under the given folders (run folders, folders of run
folders, or the package's shipped runs), one table, and its summary per opening angle.

    PYTHONPATH=src python docs/carc/dem_lifted.py OUT.csv FOLDER [FOLDER ...]
"""

from __future__ import annotations

import sys
from pathlib import Path

import pandas as pd

from tanglenet.dem.results import bond_prediction
from tanglenet.io import write_table

if __name__ == "__main__":
    lifts = sorted({s.parent for f in sys.argv[2:] for s in Path(f).glob("**/lift_t*/summary.json")})
    table = pd.concat([bond_prediction(lf) for lf in lifts], ignore_index=True)
    write_table(Path(sys.argv[1]), table)
    cols = ["run", "theta", "t", "criterion", "hopf_links", "kept", "co_member_rate", "precision_co_member",
            "recall_co_member", "survives_rate", "precision_survives", "recall_survives", "lifted_S1"]
    print(table[cols].to_string(float_format=lambda v: f"{v:.3f}"))
