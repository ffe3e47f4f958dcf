"""Inputs that once ended in a traceback: each is now a valid run or a one-line error with its exit code."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from tmc_mujoco.cli import main


def _finite_everywhere(obj) -> bool:
    if isinstance(obj, dict):
        return all(_finite_everywhere(v) for v in obj.values())
    if isinstance(obj, list):
        return all(_finite_everywhere(v) for v in obj)
    return not isinstance(obj, float) or math.isfinite(obj)


@pytest.mark.parametrize("argv", [["1e-300", "0", "0", "--line"], ["0.1", "0", "0", "--via", "1e-300", "0", "0"]])
def test_a_move_along_a_segment_of_1e_300_m_runs(argv, tmp_path, capsys):
    # the segment's squared length underflows to 0: the path deviation once came out nan and broke the JSON writer
    out = tmp_path / "s.json"
    assert main(["move", *argv, "--from", "0", "0", "0", "--no-rrd", "--summary", str(out), "--no-progress"]) == 0
    summary = json.loads(out.read_text())
    assert _finite_everywhere(summary)
    # a line along x: the tool stays within the arrival band of it (0.04 um measured, the same as without the via)
    assert summary["max_path_deviation"] < 1e-6


def test_a_line_too_short_to_plan_is_one_line_exit_2(tmp_path, capsys):
    out = tmp_path / "s.json"
    assert main(["move", "1e-310", "0", "0", "--line", "--no-rrd", "--summary", str(out), "--no-progress"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "too small to plan in double precision" in err, err
    assert not out.exists()


@pytest.mark.parametrize("samples", ["1000001", "1000000000000", "0", "-5"])
def test_plan_samples_outside_2_to_a_million_are_refused_before_anything_is_written(samples, tmp_path, capsys):
    # 10^12 samples once raised MemoryError; 10^9 was killed for memory, 10^8 wrote 4.8 GB
    out = tmp_path / "p.csv"
    assert main(["plan", "--a", "0", "--b", "1", "--u-max", "1", "--x0", "1", "0", "--trajectory", str(out),
                 "--samples", samples]) == 2
    err = capsys.readouterr().err.strip()
    assert err == f"tmc-mujoco: error: --samples must be between 2 and 1000000, got {int(samples)}"
    assert not out.exists()


def test_plan_a_million_samples_is_still_allowed(tmp_path):
    out = tmp_path / "p.npz"
    assert main(["plan", "--a", "0", "--b", "1", "--u-max", "1", "--x0", "1", "0", "--trajectory", str(out),
                 "--samples", "1000000"]) == 0
    t = np.load(out)["time"]
    # T* = 2 s from (1, 0) on the unit double integrator (by hand)
    assert len(t) == 10**6 and t[-1] == pytest.approx(2.0, abs=1e-12)


@pytest.mark.parametrize(("argv", "connect", "positional"), [
    (["move", "--connect", "0.1", "0.2", "0.3"], "", [0.1, 0.2, 0.3]),
    (["move", "0.1", "0.2", "0.3", "--connect"], "", [0.1, 0.2, 0.3]),
    (["move", "0.1", "0.2", "0.3", "--connect", "9877"], "9877", [0.1, 0.2, 0.3]),
    (["move", "--connect", "rerun+http://h:1/proxy", "0.1", "0.2", "0.3"], "rerun+http://h:1/proxy", [0.1, 0.2, 0.3]),
    (["move", "--connect=0.5", "0.1", "0.2", "0.3"], "0.5", [0.1, 0.2, 0.3]),
])
def test_connect_takes_only_a_port_or_a_url(argv, connect, positional):
    from tmc_mujoco.cli import build_parser
    from tmc_mujoco.cli.common import connect_values

    args = build_parser().parse_args(connect_values(argv))
    assert args.connect == connect and [args.x, args.y, args.z] == positional


def test_connect_before_a_scenario_file_leaves_the_file_a_scenario(tmp_path, capsys):
    missing = tmp_path / "my.toml"
    assert main(["simulate", "--connect", str(missing), "--no-rrd"]) == 2
    assert f"cannot read scenario '{missing}'" in capsys.readouterr().err


@pytest.mark.parametrize("value", ["0", "99999999999999999999999", "6250001"])
def test_decimate_outside_1_to_the_tick_limit_is_one_line_exit_2(value, tmp_path, capsys):
    # a value beyond int64 once reached numpy's slicing: IndexError traceback after the run
    out = tmp_path / "s.json"
    assert main(["move", "0.1", "0", "0", "--no-rrd", "--summary", str(out), "--decimate", value]) == 2
    assert capsys.readouterr().err == f"tmc-mujoco: error: --decimate must be between 1 and 6250000, got {value}\n"
    assert not out.exists()
