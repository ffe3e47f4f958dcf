"""Moves an unstable axis cannot run forward in double precision are refused before the run, in one line: the paper
axis (a = 1, b = 2, u_max = 3) from rest to 4,300 m needs T* = 4300/6 + 2 ln 2 = 718.05 s (the closed form in
tests/core/test_edges.py), more than ln(DBL_MAX) = 709.78 s for a = 1; a damping of -1e6 likewise."""

import math
import re
import subprocess
import sys

import pytest

from tmc_mujoco.resources import models_dir

SCENARIO = """name = "far"
model = "{model}"
duration = 20.0
control_period = 0.001
controller = "exact"
[axes.x]
joint = "x"
initial = [0.0, 0.0]
reference = [[0.0, {target}]]
"""


@pytest.mark.parametrize(("damping", "target", "at_most"), [(None, 4300.0, math.log(1.7976931348623157e308)),
                                                           ("-1e6", 2.0, None)])
def test_overflowing_moves_are_one_line_exit_2_nothing_written(tmp_path, damping, target, at_most):
    xml = (models_dir() / "paper_axis.xml").read_text()
    if damping is not None:
        xml = re.sub(r'damping="[^"]*"', f'damping="{damping}"', xml)
    (tmp_path / "axis.xml").write_text(xml)
    (tmp_path / "s.toml").write_text(SCENARIO.format(model="axis.xml", target=target))
    proc = subprocess.run([sys.executable, "-m", "tmc_mujoco.cli", "simulate", "s.toml"], cwd=tmp_path,
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2, proc.stderr
    assert proc.stderr.count("\n") == 1 and "axes.x.reference[0]" in proc.stderr and "ln(DBL_MAX)" in proc.stderr
    if at_most is not None:  # a = 1: the horizon is ln(DBL_MAX) seconds
        assert f"at most {at_most:.6g} s" in proc.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["axis.xml", "s.toml"]


def test_a_far_but_representable_move_runs(tmp_path):
    # 40 m: T* = 8.05 s, a*T* far below the limit
    (tmp_path / "axis.xml").write_text((models_dir() / "paper_axis.xml").read_text())
    (tmp_path / "s.toml").write_text(SCENARIO.format(model="axis.xml", target=40.0))
    proc = subprocess.run([sys.executable, "-m", "tmc_mujoco.cli", "simulate", "s.toml", "--no-rrd"], cwd=tmp_path,
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
