"""`sweep --case K`: the live-viewing flags stream the case (read back from a local gRPC sink started here), the
flags of the whole sweep are refused with it (and those of one case without it), and the sweep's progress bar is
the package's: on standard error only when it is a terminal."""

import concurrent.futures as cf
import io
import signal
import sys
import time

import numpy as np
import pytest
import rerun as rr

from tmc_mujoco import cli
from tmc_mujoco.apps import sweep
from tmc_mujoco.sim.run import run


@pytest.fixture
def nothing_runs(monkeypatch):
    """Running any case is a test failure: a refused flag must come first."""
    def fail(*_a, **_kw):
        raise AssertionError("a case ran")

    monkeypatch.setattr("tmc_mujoco.apps.sweep.output.run_sweep", fail)
    monkeypatch.setattr("tmc_mujoco.apps.pipeline.simulate_and_write", fail)
    monkeypatch.setattr("tmc_mujoco.sim.run.run", fail)


@pytest.mark.parametrize(("argv", "message"), [
    (["--out", "{tmp}/c.csv"], "--out applies to the whole sweep"),
    (["--workers", "2"], "--workers applies to the whole sweep"),
    (["--workers", "0"], "--workers applies to the whole sweep"),  # 0 is given, though falsy
    (["--scheduler", "tcp://10.0.0.5:8786"], "--scheduler applies to the whole sweep"),
    (["--case-timeout", "5"], "--case-timeout applies to the whole sweep"),
    (["--scaling"], "--scaling applies to the whole sweep"),
    (["--out", "{tmp}/c.csv", "--workers", "1", "--oversubscribe"],
     "--out, --workers, --oversubscribe apply to the whole sweep"),
])
def test_whole_sweep_flags_are_refused_with_case(tmp_path, capsys, nothing_runs, argv, message):
    argv = [a.replace("{tmp}", str(tmp_path)) for a in argv]
    assert cli.main(["sweep", "gantry", "--case", "3", *argv]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"tmc-mujoco: error: {message}, not to --case K") and err.count("\n") == 1
    assert not any(tmp_path.iterdir())


@pytest.mark.parametrize("flag", [["--spawn"], ["--serve-web"], ["--connect"], ["--connect", "9000"]])
def test_live_flags_need_case(tmp_path, capsys, nothing_runs, flag):
    assert cli.main(["sweep", "gantry", "--out", str(tmp_path / "c.csv"), *flag]) == 2
    assert capsys.readouterr().err == (f"tmc-mujoco: error: {flag[0]} streams the recording of one case: "
                                       "give --case K too\n")
    assert not any(tmp_path.iterdir())


def test_bad_connect_url_is_refused_before_the_case(capsys, nothing_runs):
    assert cli.main(["sweep", "gantry", "--case", "3", "--connect", "http://x"]) == 2
    assert "viewer URL 'http://x' must start with" in capsys.readouterr().err


def test_case_connect_streams_the_case(sink, tmp_path, capsys):
    pytest.importorskip("datafusion")
    port, saved, proc = sink
    assert cli.main(["sweep", "gantry", "--case", "3"]) == 0
    table = capsys.readouterr().out
    rrd = tmp_path / "case3.rrd"
    assert cli.main(["sweep", "gantry", "--case", "3", "--rrd", str(rrd), "--connect", str(port)]) == 0
    assert capsys.readouterr().out == table + f"recording  {rrd}\n"  # the case's table, unchanged by streaming
    deadline, size = time.monotonic() + 10.0, -1
    while time.monotonic() < deadline and (not saved.exists() or saved.stat().st_size != size):
        size = saved.stat().st_size if saved.exists() else -1
        time.sleep(0.3)
    proc.send_signal(signal.SIGINT)
    proc.wait(10)
    spec = sweep.load_spec(sweep.resolve_spec("gantry"))
    result = run(sweep.case_scenario(spec, 3)[0], mode=sweep.SIM_MODE)
    for path in (saved, rrd):  # what arrived live is what was written: the case's run
        server = rr.server.Server(host="127.0.0.1", datasets={"d": [str(path)]})
        try:
            client = server.client()
            dataset = client.get_dataset("d")
            for axis in result.axes:
                entity = f"/plots/{axis}/position"
                df = dataset.filter_contents([entity]).reader(index="sim_time").to_pandas()
                col = f"{entity}:Scalars:scalars"
                df = df[df[col].notna()]
                t = df["sim_time"].to_numpy().astype("timedelta64[ns]").astype(np.int64) * 1e-9
                np.testing.assert_allclose(t, result.time, atol=1e-9)
                np.testing.assert_array_equal([v[0] for v in df[col]], result.axes[axis].position)
        finally:
            server.shutdown()


class _Terminal(io.StringIO):
    def isatty(self):
        return True


@pytest.mark.parametrize(("stream", "progress", "shown"), [
    (_Terminal(), True, True), (_Terminal(), False, False), (io.StringIO(), True, False),
])
def test_sweep_progress_only_on_a_terminal(monkeypatch, stream, progress, shown):
    spec = sweep.load_spec(sweep.resolve_spec("gantry"))
    monkeypatch.setattr(sys, "stderr", stream)
    with cf.ThreadPoolExecutor(1) as pool:
        res = sweep.run_sweep(spec, executor=pool, progress=progress, cases=[0, 1])
    assert {r["case"] for r in res.rows} == {0, 1}
    text = stream.getvalue()
    assert ("case" in text and "/2" in text) is shown
    assert (text == "") is not shown
