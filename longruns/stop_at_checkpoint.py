"""Stop the running long runs each right after its next checkpoint (longruns/README.md).

Finds every running ``tanglenet dem lift longruns/<run>`` and ``longruns/shake_on.py longruns/<run>``
process, watches the state files of its run (``state.json`` and every ``lift_t*/lift_state.json``:
the commit points), and stops the process (SIGTERM to its process group; they were started with
``setsid``) as soon as one of them is rewritten, so that nothing computed since the last commit is
lost.  A process still running at the deadline is stopped there, and what it loses is printed
(the time since its last commit).  Then ``bash longruns/save.sh --restarts "..."``.

    python longruns/stop_at_checkpoint.py --by 13:25      (UTC; default: in 30 minutes)
"""

import argparse
import contextlib
import datetime as dt
import os
import signal
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def running(longruns: Path = ROOT / "longruns") -> dict[int, Path]:
    """pid -> run folder of each long-run process whose arguments name a folder of ``longruns``."""
    out = {}
    for proc in Path("/proc").iterdir():
        if not proc.name.isdigit():
            continue
        try:
            argv = (proc / "cmdline").read_bytes().split(b"\0")
        except OSError:
            continue
        args = [a.decode(errors="replace") for a in argv if a]
        is_lift = "lift" in args and any(a.endswith("tanglenet") for a in args[:2])
        is_shake = any(a.endswith("shake_on.py") for a in args)
        if not (is_lift or is_shake):
            continue
        try:
            cwd = Path(os.readlink(proc / "cwd"))
        except OSError:
            continue
        for a in args:
            p = (cwd / a).resolve()
            if p.parent == longruns.resolve() and p.is_dir():
                out[int(proc.name)] = p
    return out


def stamps(run: Path) -> dict[Path, float]:
    files = [run / "state.json", *run.glob("lift_t*/lift_state.json")]
    return {f: f.stat().st_mtime for f in files if f.exists()}


def stop(pid: int) -> None:
    with contextlib.suppress(ProcessLookupError):   # it ended by itself meanwhile
        os.killpg(os.getpgid(pid), signal.SIGTERM)


def watch(procs: dict[int, Path], deadline: dt.datetime, poll: float = 2.0) -> dict[str, str]:
    """Stop each process right after its run's next commit, or at ``deadline``; run name -> what happened."""
    procs = dict(procs)
    seen = {pid: stamps(run) for pid, run in procs.items()}
    outcome = {}
    while procs:
        time.sleep(poll)
        late = dt.datetime.now(dt.timezone.utc) >= deadline
        for pid, run in list(procs.items()):
            if not Path(f"/proc/{pid}").exists() or _zombie(pid):
                outcome[run.name] = "ended by itself"
                del procs[pid]
                continue
            now_stamps = stamps(run)
            changed = [f for f, m in now_stamps.items() if seen[pid].get(f) != m]
            if changed:
                time.sleep(1)     # let the commit's rename settle
                outcome[run.name] = f"stopped right after {changed[0].relative_to(run)} was committed"
            elif late:
                last = max(now_stamps.values(), default=time.time())
                outcome[run.name] = f"stopped at the deadline, {time.time() - last:.0f} s after its last commit"
            else:
                continue
            stop(pid)
            del procs[pid]
            print(f"{run.name}: {outcome[run.name]}", flush=True)
    return outcome


def _zombie(pid: int) -> bool:
    try:
        return Path(f"/proc/{pid}/stat").read_text().split(")")[-1].split()[0] == "Z"
    except OSError:
        return True


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--by", help="HH:MM UTC deadline (default: 30 minutes from now)")
    args = ap.parse_args()
    now = dt.datetime.now(dt.timezone.utc)
    if args.by:
        try:
            hh, mm = (int(x) for x in args.by.split(":"))
            deadline = now.replace(hour=hh, minute=mm, second=0, microsecond=0)
        except ValueError:
            raise SystemExit(f"--by {args.by!r}: expected a UTC time HH:MM, such as 13:25") from None
        if deadline < now:
            raise SystemExit(f"--by {args.by}: that is before now ({now:%H:%M} UTC)")
    else:
        deadline = now + dt.timedelta(minutes=30)
    procs = running()
    if not procs:
        print("no long run is running")
        return
    for pid, run in procs.items():
        print(f"watching {run.name} (pid {pid}) until its next commit, at the latest {deadline:%H:%M} UTC")
    watch(procs, deadline)


if __name__ == "__main__":
    main()
