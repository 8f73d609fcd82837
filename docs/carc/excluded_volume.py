"""v_ex(theta) of the C-arc model by Monte Carlo against (1 - alpha/pi)^2 pi D^3/3 (docs/carc.md).

tanglenet.fss.excluded_volume_mc with SAMPLES pairs per (criterion, angle), rng =
SeedSequence(ENTROPY, spawn_key=(criterion index, angle index)).

    PYTHONPATH=src python docs/carc/excluded_volume.py OUT.csv [samples]
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pandas as pd

from tanglenet.carc import carc_name
from tanglenet.fss import excluded_volume_mc
from tanglenet.io import write_table

ENTROPY = 20260421
ANGLES = (0.0, 20.0, 33.0, 46.0, 59.0, 72.0, 98.0, 112.0, 125.0, 138.0, 151.0)

if __name__ == "__main__":
    samples = int(sys.argv[2]) if len(sys.argv) > 2 else 2_000_000
    rows = []
    for c, crit in enumerate(("a", "b")):
        for a, theta in enumerate(ANGLES):
            mc = excluded_volume_mc(carc_name(theta, crit), samples=samples,
                                    rng=np.random.SeedSequence(ENTROPY, spawn_key=(c, a)))
            rows.append({"criterion": crit, "theta": theta, "v_ex_mc": mc["excluded_volume"], "error": mc["error"],
                         "closed_form": mc["exact"], "ratio_to_ring": mc["excluded_volume"] / (np.pi / 3),
                         "deviation_sigma": (mc["excluded_volume"] - mc["exact"]) / mc["error"],
                         "samples": samples})
    table = pd.DataFrame(rows)
    write_table(Path(sys.argv[1]), table)
    print(table.to_string())
