"""Only this program's own abandoned temporaries are ever removed: a live writer in another process keeps its
temporary whatever its process id means here, a user's file is never touched, a killed writer's leftover goes."""

from __future__ import annotations

import fcntl
import os
import signal
import subprocess
import sys
import time

import pytest

from tmc_mujoco.atomic import STALE_AFTER, atomic_path, remove_stale_temporaries

# A writer that stages one output and then waits, holding its temporary, until it is killed.
WRITER = """
import sys, time
from tmc_mujoco.atomic import atomic_path
with atomic_path(sys.argv[1]) as tmp:
    tmp.write_text("half of a recording")
    print(tmp, flush=True)
    time.sleep(600)
"""


def _age(path, seconds: float) -> None:
    """Make ``path`` look last written ``seconds`` ago."""
    t = time.time() - seconds
    os.utime(path, (t, t))


def _can_unshare() -> bool:
    try:
        return subprocess.run(["unshare", "--pid", "--fork", "--kill-child", "true"], capture_output=True,
                              timeout=10).returncode == 0
    except (OSError, subprocess.TimeoutExpired):
        return False


# In a new PID namespace the writer's process id means nothing (or another process) in this one.
NAMESPACES = [pytest.param([], id="this-namespace"),
              pytest.param(["unshare", "--pid", "--fork", "--kill-child"], id="own-pid-namespace",
                           marks=pytest.mark.skipif(not _can_unshare(), reason="unshare --pid not permitted here"))]


def _wait_unlocked(path, timeout: float = 10.0) -> None:
    fd = os.open(path, os.O_RDWR)
    try:
        deadline = time.monotonic() + timeout
        while True:
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
                return
            except BlockingIOError:
                assert time.monotonic() < deadline, "the killed writer still holds its lock"
                time.sleep(0.05)
    finally:
        os.close(fd)


@pytest.fixture(params=NAMESPACES)
def writer(request, tmp_path):
    proc = subprocess.Popen([*request.param, sys.executable, "-c", WRITER, str(tmp_path / "run.rrd")],
                            stdout=subprocess.PIPE, text=True)
    try:
        line = proc.stdout.readline().strip()
        assert line, "the writer did not start"
        yield proc, tmp_path / os.path.basename(line)
    finally:
        proc.kill()
        proc.wait()


def test_a_live_writers_temporary_is_kept_even_when_old_and_its_pid_means_nothing_here(writer, tmp_path):
    proc, tmp = writer
    # Old enough to pass the age guard: only the writer's lock protects it, as for a writer in another PID
    # namespace or on another NFS host, whose process id is not (or is another) process here.
    _age(tmp, 10 * STALE_AFTER)
    assert remove_stale_temporaries(tmp_path) == []
    with atomic_path(tmp_path / "other.json") as p:  # another output written to the same folder
        p.write_text("{}")
    assert tmp.read_text() == "half of a recording"
    assert proc.poll() is None


def test_a_killed_writers_temporary_is_removed_once_old_enough(writer, tmp_path):
    proc, tmp = writer
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    _wait_unlocked(tmp)  # in its own namespace the writer dies a moment after unshare (--kill-child)
    assert remove_stale_temporaries(tmp_path) == []  # fresh: could be a writer that has not locked it yet
    assert tmp.exists()
    _age(tmp, STALE_AFTER + 60)
    with atomic_path(tmp_path / "s.json") as p:  # writing into the folder cleans it
        p.write_text("{}")
    assert sorted(os.listdir(tmp_path)) == ["s.json"]


def test_a_users_files_are_never_removed(tmp_path):
    names = [
        ".thesis.tex.99999-0123456789ab.tmp",  # the shape of an older naming, with a process id that is not alive
        ".thesis.tex.tmc-mujoco-0123456789ab.tmp.bak",
        ".thesis.tex.tmc-mujoco-0123456789AB.tmp",
        "thesis.tex.tmc-mujoco-0123456789ab.tmp",
        ".someone-else.tmp",
    ]
    for name in names:
        (tmp_path / name).write_text("mine")
        _age(tmp_path / name, 10 * STALE_AFTER)
    os.mkdir(tmp_path / ".dir.tmc-mujoco-0123456789ab.tmp")
    (tmp_path / ".link.tmc-mujoco-0123456789ab.tmp").symlink_to(tmp_path / names[0])
    os.mkfifo(tmp_path / ".fifo.tmc-mujoco-0123456789ab.tmp")
    before = sorted(os.listdir(tmp_path))
    assert remove_stale_temporaries(tmp_path) == []
    with atomic_path(tmp_path / "thesis.tex") as p:
        p.write_text("output")
    assert sorted(os.listdir(tmp_path)) == sorted([*before, "thesis.tex"])
    assert all((tmp_path / name).read_text() == "mine" for name in names)


def test_a_temporary_is_named_as_this_programs_and_is_gone_after_the_rename(tmp_path):
    with atomic_path(tmp_path / "out.json") as tmp:
        assert tmp.name.startswith(".out.json.tmc-mujoco-") and tmp.name.endswith(".tmp")
        tmp.write_text("{}")
    assert os.listdir(tmp_path) == ["out.json"]
