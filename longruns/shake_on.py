"""Shake a long run on to later snapshot times (longruns/README.md).

Resumes the run in RUN from its last snapshot or checkpoint with the snapshot times of
``RUN/shake_on.json`` (``{"times": [0, 0.5, 1], "lift": 1}``), every other parameter as its manifest
has it; with ``"lift": T`` it then lifts the snapshot at T in plain mode (as ``tanglenet dem lift RUN
--time T --plain``).  ``resume.sh`` starts it for each folder holding a ``shake_on.json`` with work left
(a lift once begun is resumed by resume.sh's lift loop); a run folder being lifted is locked, so a run
to shake on is a copy of its own.

    python longruns/shake_on.py longruns/<run>        (returns at once if the run is there already)
"""

import json
import sys
from pathlib import Path

from tanglenet.dem.config import stored_config
from tanglenet.dem.lift import LiftConfig, lift_clusters
from tanglenet.dem.run import read_state, run_dem, snapshot_name


def spec(run: Path) -> dict:
    return json.loads((run / "shake_on.json").read_text())


def target_times(run: Path) -> tuple[float, ...]:
    times = spec(run)["times"]
    if not times or any(not isinstance(t, (int, float)) or t < 0 for t in times):
        raise SystemExit(f"{run}/shake_on.json: times must be a non-empty list of seconds >= 0, got {times!r}")
    return tuple(sorted(float(t) for t in times))


def pending(run: Path) -> bool:
    """Whether the run has a snapshot time of shake_on.json still to reach."""
    state = read_state(run) or {}
    made = {round(float(s["t"]), 9) for s in state.get("snapshots", [])}
    return any(round(t, 9) not in made for t in target_times(run))


def lift_time(run: Path) -> float | None:
    t = spec(run).get("lift")
    if t is not None and round(float(t), 9) not in {round(x, 9) for x in target_times(run)}:
        raise SystemExit(f"{run}/shake_on.json: lift time {t!r} is not one of its times")
    return None if t is None else float(t)


def has_work(run: Path) -> bool:
    """Shaking left, or a lift asked for that has not begun (a begun one is resume.sh's lift loop's)."""
    t = lift_time(run)
    return pending(run) or (t is not None and not (run / f"lift_{snapshot_name(t)}" / "lift_state.json").exists())


def main(run: Path) -> None:
    if pending(run):
        params = json.loads((run / "manifest.json").read_text())["params"]
        run_dem(stored_config(params).replace(times=target_times(run)), run, progress=False)
    t = lift_time(run)
    if t is not None:
        lift_clusters(run, t=t, config=LiftConfig(mode="plain"), progress=False)


if __name__ == "__main__":
    if len(sys.argv) != 2:
        raise SystemExit(__doc__)
    main(Path(sys.argv[1]))
