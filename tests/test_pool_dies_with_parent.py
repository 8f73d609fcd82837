"""A sweep killed with SIGKILL leaves no pool worker behind (issue 17, item 9).

Before the fix the ``spawn`` workers of the local process pool sat blocked on their pipe for over
a minute (~230 MB each) after their parent was killed; now each watches its parent and exits
within about a second.  Marked slow: it starts a sweep in a fresh interpreter with two workers.
"""

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

import tanglenet

SRC = str(Path(tanglenet.__file__).parents[1])


def _children(pid: int) -> list[int]:
    """Live pool workers of ``pid`` (processes whose parent it is and whose command runs spawn_main)."""
    out = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            text = stat.read_text()
            cmd = (stat.parent / "cmdline").read_bytes()
        except OSError:
            continue
        fields = text[text.rindex(")") + 2:].split()
        if int(fields[1]) == pid and b"spawn_main" in cmd:
            out.append(int(stat.parent.name))
    return out


def _alive(pid: int) -> bool:
    try:
        fields = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return False
    return fields[fields.rindex(")") + 2] != "Z"  # a zombie has exited


@pytest.mark.slow
@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="reads /proc (Linux)")
def test_sigkill_of_a_sweep_leaves_no_worker(tmp_path):
    script = ("from tanglenet.ensembles import SweepSpec, run_sweep\n"
              "spec = SweepSpec(models=('ring',), ns=(3000,), densities=(2.0,), trials=100000)\n"
              f"run_sweep(spec, {str(tmp_path / 'out')!r}, seed=1, workers=2, progress=False, batch=1, flush_seconds=0)\n")
    env = dict(os.environ, PYTHONPATH=SRC + os.pathsep + os.environ.get("PYTHONPATH", ""))
    proc = subprocess.Popen([sys.executable, "-c", script], env=env)
    try:
        deadline = time.monotonic() + 240
        workers = []
        # both workers started and trials finished (the workers are past their start-up)
        while time.monotonic() < deadline and (len(workers) < 2 or not list(tmp_path.glob("out/trials/chunk-*"))):
            time.sleep(0.5)
            workers = _children(proc.pid)
            assert proc.poll() is None, "the sweep ended before it could be killed"
        assert len(workers) == 2, f"the pool did not start its workers: {workers}"
        time.sleep(2.0)
    finally:
        proc.send_signal(signal.SIGKILL)
        proc.wait()
    deadline = time.monotonic() + 20
    while time.monotonic() < deadline and any(_alive(w) for w in workers):
        time.sleep(0.25)
    left = [w for w in workers if _alive(w)]
    for w in left:  # do not leave them to the next test
        os.kill(w, signal.SIGKILL)
    assert not left, f"pool workers {left} outlived their killed parent"
