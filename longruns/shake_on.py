"""Shake a long run on to later snapshot times (longruns/README.md).

Resumes the run in RUN from its last snapshot or checkpoint with the snapshot times of
``RUN/shake_on.json`` (``{"times": [0, 0.5, 1]}``), every other parameter as its manifest has it.
``resume.sh`` starts it for each folder holding a ``shake_on.json`` whose run has not reached its last
time; a run folder being lifted is locked, so a run to shake on is a copy of its own.

    python longruns/shake_on.py longruns/<run>        (returns at once if the run is there already)
"""

import json
import sys
from pathlib import Path

from tanglenet.dem.config import stored_config
from tanglenet.dem.run import read_state, run_dem


def target_times(run: Path) -> tuple[float, ...]:
    times = json.loads((run / "shake_on.json").read_text())["times"]
    if not times or any(not isinstance(t, (int, float)) or t < 0 for t in times):
        raise SystemExit(f"{run}/shake_on.json: times must be a non-empty list of seconds >= 0, got {times!r}")
    return tuple(sorted(float(t) for t in times))


def pending(run: Path) -> bool:
    """Whether the run has a snapshot time of shake_on.json still to reach."""
    state = read_state(run) or {}
    made = {round(float(s["t"]), 9) for s in state.get("snapshots", [])}
    return any(round(t, 9) not in made for t in target_times(run))


def main(run: Path) -> None:
    if not pending(run):
        print(f"{run}: every time of shake_on.json reached")
        return
    params = json.loads((run / "manifest.json").read_text())["params"]
    cfg = stored_config(params).replace(times=target_times(run))
    run_dem(cfg, run, progress=False)


if __name__ == "__main__":
    if len(sys.argv) != 2:
        raise SystemExit(__doc__)
    main(Path(sys.argv[1]))
