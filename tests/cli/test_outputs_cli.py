"""The CLI's promises about outputs and signals: one line and exit 2 for conflicting paths with nothing written,
JSON on stdout with ``-``, safe default names, SIGTERM handled like Ctrl-C with nothing left behind."""

import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from tmc_mujoco.resources import bundled_scenarios, models_dir

PAPER = bundled_scenarios()["paper"]


def _cli(args, cwd, **kw):
    return subprocess.run([sys.executable, "-m", "tmc_mujoco.cli", *args], cwd=cwd, capture_output=True, text=True,
                          timeout=300, **kw)


def _files(folder: Path):
    return sorted(str(p.relative_to(folder)) for p in folder.rglob("*"))


@pytest.mark.parametrize(("extra", "message"), [
    (["--rrd", "o.x", "--summary", "o.x"], "--summary 'o.x' is also the --rrd output"),
    (["--summary", "scenario.toml"], "--summary 'scenario.toml' is the scenario it reads"),
    (["--rrd", "model.xml", "--no-rrd"], "give --rrd PATH or --no-rrd, not both"),
    (["--rrd", "-"], "--rrd -: a recording is written to a file"),
])
def test_conflicting_outputs_are_one_line_exit_2_nothing_written(tmp_path, extra, message):
    scenario = tmp_path / "scenario.toml"
    scenario.write_text(re.sub(r'(?m)^model = ".*"$', f'model = "{models_dir() / "paper_axis.xml"}"',
                               PAPER.read_text()))
    before = scenario.read_bytes()
    proc = _cli(["simulate", "scenario.toml", *extra], tmp_path)
    assert proc.returncode == 2, proc.stderr
    assert proc.stderr.count("\n") == 1 and message in proc.stderr
    assert scenario.read_bytes() == before
    assert _files(tmp_path) == ["scenario.toml"]


def test_model_as_output_is_refused(tmp_path):
    original = (models_dir() / "paper_axis.xml").read_text()
    (tmp_path / "axis.xml").write_text(original)
    (tmp_path / "s.toml").write_text(re.sub(r'(?m)^model = ".*"$', 'model = "axis.xml"', PAPER.read_text()))
    proc = _cli(["simulate", "s.toml", "--rrd", "axis.xml"], tmp_path)
    assert proc.returncode == 2 and "--rrd 'axis.xml' is the model it reads" in proc.stderr
    assert (tmp_path / "axis.xml").read_text() == original
    assert _files(tmp_path) == ["axis.xml", "s.toml"]


def test_summary_dash_is_json_on_stdout_and_the_table_on_stderr(tmp_path):
    proc = _cli(["simulate", "--scenario", "paper", "--no-rrd", "--summary", "-"], tmp_path)
    assert proc.returncode == 0, proc.stderr
    data = json.loads(proc.stdout)
    assert data["scenario"] == "paper" and set(data["axes"]) == {"x"}
    assert "controller exact" in proc.stderr
    assert _files(tmp_path) == []


def test_scenario_names_become_safe_file_names_under_out(tmp_path):
    text = PAPER.read_text()
    body = "\n".join(line for line in text.splitlines() if not line.startswith(("name", "model")))
    (tmp_path / "s.toml").write_text(f'name = "../../../ESCAPED/x"\nmodel = "{models_dir() / "paper_axis.xml"}"\n'
                                     + body)
    work = tmp_path / "a" / "b" / "c"
    work.mkdir(parents=True)
    proc = _cli(["simulate", str(tmp_path / "s.toml"), "--no-rrd"], work)
    assert proc.returncode == 0, proc.stderr
    assert _files(work) == ["out", "out/ESCAPED_x_summary.json"]
    assert not (tmp_path / "ESCAPED").exists()


def test_negative_numbers_in_scientific_notation_are_values(tmp_path):
    proc = _cli(["plan", "--a", "-1e-3", "--b", "2", "--u-max", "3", "--x0", "-1e-3", "0", "--target", "1",
                 "--json"], tmp_path)
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout)
    assert out["a"] == -1e-3 and out["x0"] == [-1e-3, 0.0]


@pytest.mark.parametrize(("sig", "code"), [(signal.SIGTERM, 143), (signal.SIGHUP, 129)])
def test_termination_signal_is_one_line_and_leaves_nothing(tmp_path, sig, code):
    long = tmp_path / "long.toml"
    long.write_text(f'name = "long"\nmodel = "{models_dir() / "cartesian3.xml"}"\nduration = 600.0\n'
                    'control_period = 0.001\ncontroller = "exact"\n[axes.x]\njoint = "x"\n'
                    'reference = [[0.0, 0.2]]\n')
    proc = subprocess.Popen([sys.executable, "-m", "tmc_mujoco.cli", "simulate", str(long)], cwd=tmp_path,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and not any(p.name.endswith(".tmp") for p in tmp_path.rglob("*")):
        time.sleep(0.05)
    assert any(p.name.endswith(".tmp") for p in tmp_path.rglob("*")), "the run never staged its outputs"
    time.sleep(0.3)
    os.kill(proc.pid, sig)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == code, err
    assert err.strip().count("\n") == 0 and f"terminated by {signal.Signals(sig).name}" in err
    assert _files(tmp_path) == ["long.toml"]
