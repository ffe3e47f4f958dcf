"""A live sink that cannot reach a viewer is refused in one line before the run (no Rerun retries, no log lines)."""

from __future__ import annotations

import socket
import time

import pytest

from tmc_mujoco.cli import main
from tmc_mujoco.errors import InvalidParameter
from tmc_mujoco.viz import live


@pytest.fixture
def refusing_port():
    """A port bound here but not listening: a connection to it is refused at once."""
    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    yield s.getsockname()[1]
    s.close()


@pytest.fixture
def listening_port():
    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    s.listen()
    yield s.getsockname()[1]
    s.close()


def _run(argv, tmp_path, capsys):
    summary = tmp_path / "s.json"
    t0 = time.monotonic()
    code = main([*argv, "--no-rrd", "--summary", str(summary), "--no-progress"])
    captured = capsys.readouterr()
    return code, captured.err.strip(), time.monotonic() - t0, summary


@pytest.mark.parametrize("form", ["{port}", "rerun+http://127.0.0.1:{port}/proxy"])
def test_connect_with_nothing_listening_is_exit_2_before_the_run(form, refusing_port, tmp_path, capsys):
    url = form.format(port=refusing_port)
    code, err, seconds, summary = _run(["simulate", "--scenario", "paper", "--connect", url], tmp_path, capsys)
    assert code == 2 and not summary.exists()
    assert err == (f"tmc-mujoco: error: no Rerun viewer at rerun+http://127.0.0.1:{refusing_port}/proxy "
                   "(Connection refused): start one (rerun) or give its address")
    assert seconds < 5.0  # not Rerun's 6 s of retries, nor the run


def test_the_check_passes_where_something_listens(listening_port):
    live.LiveSink("connect", url=str(listening_port)).check()


def test_viewer_address_of_each_url_form():
    assert live.viewer_address(None) == ("127.0.0.1", 9876)
    assert live.viewer_address("9877") == ("127.0.0.1", 9877)
    assert live.viewer_address("rerun+https://viewer.example:443/proxy") == ("viewer.example", 443)
    assert live.viewer_address("rerun://host") == ("host", 9876)
    with pytest.raises(InvalidParameter, match="has no valid port"):
        live.viewer_address("rerun+http://host:99999/proxy")


def test_spawn_without_a_display_is_exit_2_before_the_run(monkeypatch, tmp_path, capsys):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    monkeypatch.setattr(live.sys, "platform", "linux")
    monkeypatch.setattr(live.shutil, "which", lambda name: "/usr/bin/" + name)
    code, err, _, summary = _run(["simulate", "--scenario", "paper", "--spawn"], tmp_path, capsys)
    assert code == 2 and not summary.exists()
    assert err.startswith("tmc-mujoco: error: spawning a viewer needs a display") and len(err.splitlines()) == 1


def test_spawn_without_the_rerun_executable_is_exit_2_before_the_run(monkeypatch, tmp_path, capsys):
    monkeypatch.setenv("DISPLAY", ":0")
    monkeypatch.setattr(live.shutil, "which", lambda name: None)
    code, err, _, summary = _run(["move", "0.1", "0", "0", "--spawn"], tmp_path, capsys)
    assert code == 2 and not summary.exists()
    assert err.startswith("tmc-mujoco: error: spawning a viewer needs the 'rerun' executable") and "\n" not in err


def test_a_stream_that_fails_after_the_check_is_one_line(monkeypatch, tmp_path, capsys, listening_port):
    # the viewer vanished between the check and the stream: Rerun's RuntimeError becomes one line, exit 2
    def fail(self, **_):
        raise RuntimeError("gRPC has been unable to connect for 6s, uri: rerun+http://127.0.0.1:1/proxy\nmore")

    monkeypatch.setattr(live.LiveSink, "_open", lambda self, rec: None)  # no connection: disconnect returns at once
    monkeypatch.setattr(live.rr.RecordingStream, "flush", fail)
    code, err, _, _ = _run(["simulate", "--scenario", "paper", "--connect", str(listening_port)], tmp_path, capsys)
    assert code == 2
    assert err == ("tmc-mujoco: error: streaming to the viewer failed: gRPC has been unable to connect for 6s, "
                   "uri: rerun+http://127.0.0.1:1/proxy")
