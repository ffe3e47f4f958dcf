"""Inputs that once ended in a traceback: each is now a valid run or a one-line error with its exit code."""

from __future__ import annotations

import json
import math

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
    assert main(["move", *argv, "--no-rrd", "--summary", str(out), "--no-progress"]) == 0
    summary = json.loads(out.read_text())
    assert _finite_everywhere(summary)
    assert summary["max_path_deviation"] < 1e-9  # the tool stays on a line along x: no y or z command at all


def test_a_line_too_short_to_plan_is_one_line_exit_2(tmp_path, capsys):
    out = tmp_path / "s.json"
    assert main(["move", "1e-310", "0", "0", "--line", "--no-rrd", "--summary", str(out), "--no-progress"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "too small to plan in double precision" in err, err
    assert not out.exists()
