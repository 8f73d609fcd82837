"""One writer per result folder: the folder lock (tanglenet.io.folder_lock), a DEM run refusing a
folder another live process writes, and DEM workers that die with the process that started them
(session 6: an orphaned worker of a killed `dem run` and its restart wrote one folder at once)."""

import os
import signal
import subprocess
import sys
import textwrap
import time

import pytest

from tanglenet.io import FolderBusy, folder_lock

HOLD = textwrap.dedent("""
    import sys, time
    from tanglenet.io import folder_lock
    with folder_lock(sys.argv[1]):
        print("held", flush=True)
        time.sleep(60)
""")


def _holder(folder):
    proc = subprocess.Popen([sys.executable, "-c", HOLD, str(folder)], stdout=subprocess.PIPE, text=True)
    assert proc.stdout.readline().strip() == "held"
    return proc


def test_a_second_writer_is_refused_naming_the_holder_and_a_dead_holder_frees_the_folder(tmp_path):
    proc = _holder(tmp_path)
    try:
        with pytest.raises(FolderBusy, match=f"pid {proc.pid}"):
            with folder_lock(tmp_path):
                pass
    finally:
        proc.kill()  # SIGKILL: no cleanup runs, the lock file stays
        proc.wait()
    assert (tmp_path / ".lock").exists()
    with folder_lock(tmp_path):  # the kernel dropped the dead holder's lock
        assert (tmp_path / ".lock").read_text() == str(os.getpid())


@pytest.mark.dem
def test_dem_run_refuses_a_folder_another_process_writes(tmp_path):
    from tanglenet.dem.engine import LammpsMissing, import_lammps

    try:
        import_lammps()
    except LammpsMissing as exc:  # pragma: no cover
        pytest.skip(str(exc))
    from test_dem import SMALL

    from tanglenet.dem import DemConfig, run_dem
    from tanglenet.dem.run import DemError

    out = tmp_path / "run"
    out.mkdir()
    proc = _holder(out)
    try:
        with pytest.raises(DemError, match="another process"):
            run_dem(DemConfig(**dict(SMALL, times=(0.0,))), out, progress=False)
    finally:
        proc.kill()
        proc.wait()
    assert not (out / "log.lammps").exists() and not (out / "state.json").exists()  # nothing touched


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="PR_SET_PDEATHSIG is Linux's")
def test_a_worker_dies_with_the_process_that_started_it(tmp_path):
    parent = textwrap.dedent("""
        import subprocess, sys, time
        from tanglenet.dem.worker import _die_with_parent
        child = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(120)"], preexec_fn=_die_with_parent)
        print(child.pid, flush=True)
        time.sleep(120)
    """)
    proc = subprocess.Popen([sys.executable, "-c", parent], stdout=subprocess.PIPE, text=True)
    child = int(proc.stdout.readline())
    os.kill(proc.pid, signal.SIGKILL)  # as `kill -9` or the end of a session would
    proc.wait()
    for _ in range(100):
        try:
            os.kill(child, 0)
        except ProcessLookupError:
            break
        time.sleep(0.1)
    else:
        os.kill(child, signal.SIGKILL)
        pytest.fail("the worker outlived the process that started it")
