"""Live viewing, headless: ``simulate --connect PORT`` streams to a local gRPC sink started here (``rerun --save``
bound to 127.0.0.1 on a free port), and what arrived is the run, read back through a local Rerun server."""

from __future__ import annotations

import signal
import time

import numpy as np
import pytest
import rerun as rr
from readback import read, schema_paths

import tmc_mujoco as tmc
from tmc_mujoco.cli import main
from tmc_mujoco.errors import InvalidParameter
from tmc_mujoco.viz import live


def test_connect_streams_the_run_to_a_local_sink(sink, tmp_path, capsys):
    pytest.importorskip("datafusion")
    port, saved, proc = sink
    summ = tmp_path / "s.json"
    assert main(["simulate", "--scenario", "paper", "--no-rrd", "--summary", str(summ), "--decimate", "10",
                 "--connect", str(port)]) == 0
    capsys.readouterr()
    # Flushed before simulate returned; give the sink a moment to write, then stop it as Ctrl-C would.
    deadline = time.monotonic() + 10.0
    size = -1
    while time.monotonic() < deadline and (not saved.exists() or saved.stat().st_size != size):
        size = saved.stat().st_size if saved.exists() else -1
        time.sleep(0.3)
    proc.send_signal(signal.SIGINT)
    proc.wait(10)
    result = tmc.run(tmc.load_scenario("paper"))
    server = rr.server.Server(host="127.0.0.1", datasets={"live": [str(saved)]})
    try:
        dataset = server.client().get_dataset("live")
        assert {"/plots/x/position", "/phase/x/trajectory", "/events/x"} <= schema_paths(dataset)
        t, values = read(dataset, "/plots/x/position", "Scalars:scalars")
        idx = np.r_[np.arange(0, result.time.size, 10), result.time.size - 1]
        idx = np.unique(idx)
        np.testing.assert_allclose(t, result.time[idx], atol=1e-9)
        np.testing.assert_array_equal(np.array([v[0] for v in values]), result.axes["x"].position[idx])
    finally:
        server.shutdown()


@pytest.mark.parametrize(("given", "url"), [
    (None, "rerun+http://127.0.0.1:9876/proxy"),
    ("9000", "rerun+http://127.0.0.1:9000/proxy"),
    ("rerun+http://10.0.0.5:9876/proxy", "rerun+http://10.0.0.5:9876/proxy"),
])
def test_proxy_url(given, url):
    assert live.proxy_url(given) == url


@pytest.mark.parametrize(("given", "message"), [
    ("http://x:1/proxy", r"must start with rerun://, rerun\+http://, rerun\+https://"),
    ("70000", "port must be in 1..65535"),
])
def test_proxy_url_refused(given, message):
    with pytest.raises(InvalidParameter, match=message):
        live.proxy_url(given)


def test_bad_connect_url_is_refused_before_the_run(tmp_path, capsys):
    summ = tmp_path / "s.json"
    assert main(["simulate", "--scenario", "paper", "--summary", str(summ), "--connect", "http://x"]) == 2
    captured = capsys.readouterr()
    assert captured.out == "" and "viewer URL 'http://x' must start with" in captured.err
    assert not summ.exists()


def test_live_flags_are_exclusive():
    with pytest.raises(SystemExit) as exc:
        main(["simulate", "--spawn", "--serve-web"])
    assert exc.value.code == 2


def test_spawn_asks_rerun_to_spawn(monkeypatch, result):
    """No viewer can open here: check that the sink asks the stream to spawn one on the given port, then logs."""
    calls = []
    monkeypatch.setattr(rr.RecordingStream, "spawn", lambda self, **kw: calls.append(kw))
    monkeypatch.setattr(rr.RecordingStream, "flush", lambda self, **kw: calls.append("flush"))
    live.LiveSink("spawn", port=9877).send(result, tmc.run_metrics(result))
    assert calls == [{"port": 9877, "connect": True}, "flush"]
