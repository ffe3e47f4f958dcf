"""A sweep's processes: none outlives it (SIGKILL, SIGTERM), a worker killed during warm-up is survived or one line,
a stopped worker becomes a ``timeout`` row, ``--workers`` is bounded. Real subprocesses and real signals; every wait
is bounded and every process started here is killed at the end."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

import pandas as pd
import pytest

from tmc_mujoco import cli
from tmc_mujoco.apps import sweep

pytestmark = pytest.mark.skipif(not sys.platform.startswith("linux"), reason="parent-death signals are Linux only")

SPEC = """
base = "gantry"
n_cases = {n}
seed = 1
duration = {duration}
[axes.x]
position = [-0.05, 0.05]
target = [-0.1, 0.1]
"""


def _spec(tmp_path, n=6, duration=0.5):
    p = tmp_path / "s.toml"
    p.write_text(SPEC.format(n=n, duration=duration))
    return p


def _group(pgid: int) -> list[tuple[int, str]]:
    """(pid, state) of the live processes in process group ``pgid`` (zombies are dead: not listed)."""
    out = []
    for d in os.listdir("/proc"):
        if not d.isdigit():
            continue
        try:
            with open(f"/proc/{d}/stat") as f:
                fields = f.read().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[2]) == pgid and fields[0] != "Z":
            out.append((int(d), fields[0]))
    return out


def _wait(cond, timeout: float) -> bool:
    t_end = time.monotonic() + timeout
    while time.monotonic() < t_end:
        if cond():
            return True
        time.sleep(0.1)
    return cond()


@pytest.fixture
def sweep_process(tmp_path):
    """Start ``tmc-mujoco sweep`` in its own process group; kill the whole group at the end, whatever happened."""
    started = []

    def start(n=400, duration=10.0):
        spec = _spec(tmp_path, n, duration)
        p = subprocess.Popen([sys.executable, "-m", "tmc_mujoco.cli", "sweep", str(spec), "--workers", "2",
                              "--no-progress", "--out", str(tmp_path / "o.csv")], start_new_session=True,
                             stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
        started.append(p)
        # main + resource tracker + forkserver + 2 workers
        assert _wait(lambda: len(_group(p.pid)) >= 5, 60), _group(p.pid)
        time.sleep(0.5)  # the workers are running cases
        return p

    yield start
    for p in started:
        for pid, _ in _group(p.pid):
            try:
                os.kill(pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
        p.wait(10)
        p.stderr.close()


@pytest.mark.slow
@pytest.mark.parametrize("sig", [signal.SIGKILL, signal.SIGTERM])
def test_killing_the_sweep_leaves_no_process(sweep_process, tmp_path, sig):
    """Before: SIGKILL left the forkserver, the resource tracker and both workers alive."""
    p = sweep_process()
    os.kill(p.pid, sig)
    assert p.wait(30) == (-9 if sig == signal.SIGKILL else 143)
    assert _wait(lambda: not _group(p.pid), 15), _group(p.pid)
    assert not (tmp_path / "o.csv").exists()
    if sig == signal.SIGTERM:
        assert p.stderr.read().decode().endswith("tmc-mujoco: terminated by SIGTERM; partial outputs removed\n")


def test_worker_killed_during_warm_up_costs_one_fresh_pool(tmp_path, capsys, monkeypatch):
    """Before: a BrokenProcessPool traceback, exit 1. The first worker SIGKILLs itself while the pool warms up."""
    monkeypatch.setenv(sweep.WARMUP_CRASH_ENV, f"once:{tmp_path / 'marker'}")
    out = tmp_path / "o.csv"
    assert cli.main(["sweep", str(_spec(tmp_path)), "--workers", "2", "--no-progress", "--out", str(out)]) == 0
    assert (tmp_path / "marker").exists()  # it did die
    assert pd.read_csv(out)["status"].tolist() == ["ok"] * 6


def test_workers_dying_as_they_start_is_one_line(tmp_path, capsys, monkeypatch):
    monkeypatch.setenv(sweep.WARMUP_CRASH_ENV, "always")
    out = tmp_path / "o.csv"
    assert cli.main(["sweep", str(_spec(tmp_path)), "--workers", "2", "--no-progress", "--out", str(out)]) == 2
    assert capsys.readouterr().err == ("tmc-mujoco: error: the sweep's worker processes died while starting, in two "
                                       "pools of 2; no case was run\n")
    assert not out.exists() and os.listdir(tmp_path) == ["s.toml"]


def _stopped_children() -> list[int]:
    """Stopped (SIGSTOP) processes whose parent's parent is this one (pool workers fork from the forkserver)."""
    me, found = os.getpid(), []
    for d in filter(str.isdigit, os.listdir("/proc")):
        try:
            with open(f"/proc/{d}/stat") as f:
                fields = f.read().rsplit(")", 1)[1].split()
            with open(f"/proc/{fields[1]}/stat") as f:
                grand = int(f.read().rsplit(")", 1)[1].split()[1])
        except OSError:
            continue
        if fields[0] == "T" and grand == me:
            found.append(int(d))
    return found


def test_stopped_worker_is_a_timeout_row_and_the_others_run(tmp_path, capsys, monkeypatch):
    """Before: a SIGSTOPped worker hung the sweep forever. Case 1's worker stops itself; --case-timeout 2 s."""
    monkeypatch.setenv(sweep.STOP_ENV, "1")
    out = tmp_path / "o.csv"
    t0 = time.monotonic()
    assert cli.main(["sweep", str(_spec(tmp_path)), "--workers", "2", "--case-timeout", "2", "--no-progress",
                     "--out", str(out)]) == 0
    assert time.monotonic() - t0 < 60
    df = pd.read_csv(out)
    assert df.set_index("case")["status"].to_dict() == {0: "ok", 1: "timeout", 2: "ok", 3: "ok", 4: "ok", 5: "ok"}
    assert df.loc[df["case"] == 1, "error"].item() == "no result after 2 s (case_timeout); the case was given up"
    assert "rows: ok 5, not_arrived 0, infeasible 0, error 0, crashed 0, timeout 1" in capsys.readouterr().out
    assert _wait(lambda: not _stopped_children(), 10)  # the stopped worker was killed, not left behind


def test_case_timeout_is_a_spec_key_with_a_default(tmp_path):
    assert sweep.load_spec(_spec(tmp_path)).case_timeout == sweep.CASE_TIMEOUT == 600.0
    p = tmp_path / "t.toml"
    p.write_text("case_timeout = 5.0\n" + SPEC.format(n=1, duration=0.5))
    assert sweep.load_spec(p).case_timeout == 5.0


@pytest.mark.parametrize(("argv", "message"), [
    (["--workers", str(sweep.cpu_limit() + 1)], f"--workers must be <= {sweep.cpu_limit()} (the CPUs this process "
                                                f"may use), got {sweep.cpu_limit() + 1}; --oversubscribe allows more"),
    (["--case-timeout", "0"], "--case-timeout must be a finite number of seconds > 0, got 0.0"),
    (["--case-timeout", "nan"], "--case-timeout must be a finite number of seconds > 0, got nan"),
    (["--scheduler", "not a url"], "--scheduler must be a Dask scheduler address such as tcp://HOST:8786, got "
                                   "'not a url' (missing port number in address 'not a url')"),
    (["--scheduler", "foo://bar:1"], "--scheduler must be a Dask scheduler address such as tcp://HOST:8786, got "
                                     "'foo://bar:1' (unknown address scheme 'foo' (known schemes: ['inproc', 'tcp', "
                                     "'tls', 'ucx', 'ws', 'wss']))"),
])
def test_bad_process_flags_are_one_line_exit_2_nothing_written(tmp_path, capsys, argv, message):
    out = tmp_path / "o.csv"
    assert cli.main(["sweep", str(_spec(tmp_path)), *argv, "--no-progress", "--out", str(out)]) == 2
    assert capsys.readouterr().err == f"tmc-mujoco: error: {message}\n"
    assert not out.exists()


def test_oversubscribe_allows_more_workers_than_cpus(tmp_path):
    spec = sweep.load_spec(_spec(tmp_path, n=2))
    with pytest.raises(ValueError, match=r"^workers must be <= \d+ \(the CPUs this process may use\), got \d+; "
                                         r"oversubscribe=True allows more$"):
        sweep.run_sweep(spec, workers=sweep.cpu_limit() + 1, progress=False)
    res = sweep.run_sweep(spec, workers=sweep.cpu_limit() + 1, oversubscribe=True, progress=False)
    assert res.workers == sweep.cpu_limit() + 1 and [r["status"] for r in res.rows] == ["ok", "ok"]


def test_the_forkserver_preloads_the_lifeline():
    assert sweep.PRELOAD[0] == "tmc_mujoco.apps.sweep.lifeline"
