"""A ``rerun`` process on a loopback port that saves what it receives: the fixture ``sink`` the live-viewing tests
stream to (registered in conftest.py)."""

from __future__ import annotations

import shutil
import signal
import socket
import subprocess
import time

import pytest


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture
def sink(tmp_path):
    """A ``rerun`` process that listens on a loopback port and saves what it receives; yields (port, file)."""
    exe = shutil.which("rerun")
    if exe is None:
        pytest.skip("the rerun command is not installed")
    port, saved = _free_port(), tmp_path / "received.rrd"
    proc = subprocess.Popen([exe, "--bind", "127.0.0.1", "--port", str(port), "--save", str(saved)],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        deadline = time.monotonic() + 30.0
        while True:
            try:
                socket.create_connection(("127.0.0.1", port), timeout=0.2).close()
                break
            except OSError:
                if proc.poll() is not None or time.monotonic() > deadline:
                    pytest.fail("the rerun sink did not start")
                time.sleep(0.05)
        yield port, saved, proc
    finally:
        if proc.poll() is None:
            proc.send_signal(signal.SIGINT)
            try:
                proc.wait(10)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait()
