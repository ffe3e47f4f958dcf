"""blueprint: shipped in the recording; the phase view's trajectory shows (-inf, cursor] on sim_time."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

from tmc_mujoco.viz import blueprint


def test_blueprint_shows_trajectory_from_start_to_cursor(rrd, result):
    """The default blueprint gives each phase view's trajectory the visible time range (-inf, cursor] on sim_time."""
    ranges = blueprint.trajectory_time_range().ranges.as_arrow_array()
    assert ranges.to_pylist()[0]["timeline"] == "sim_time"
    bounds = ranges.field("range")
    start, end = bounds.field("start"), bounds.field("end")
    # Union type codes: 1 CursorRelative, 3 Infinite; the end is the cursor itself (offset 0 ns).
    assert start.type.field(start.type_codes[0].as_py()).name == "Infinite"
    assert end.type.field(end.type_codes[0].as_py()).name == "CursorRelative" and end[0].as_py() == 0
    rerun_bin = Path(sys.executable).parent / "rerun"
    out = subprocess.run([str(rerun_bin), "rrd", "print", str(rrd)], capture_output=True, text=True, timeout=60).stdout
    for axis in result.axes:
        lines = [ln for ln in out.splitlines() if f"/ViewContents/overrides/phase/{axis}/trajectory/" in ln]
        assert len(lines) == 1 and "VisibleTimeRanges:ranges" in lines[0], lines
    assert "overrides/phase/x/state" not in out  # the state stays latest-at


def test_blueprint_is_shipped(rrd):
    # The blueprint travels as a second (blueprint) store in the same file.
    rerun_bin = Path(sys.executable).parent / "rerun"
    proc = subprocess.run([str(rerun_bin), "rrd", "print", str(rrd)], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr
    assert "ViewportBlueprint" in proc.stdout and "ContainerBlueprint" in proc.stdout
