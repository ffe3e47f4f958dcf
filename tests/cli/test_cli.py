"""The command line: ``plan`` output and errors, and the installed console script from another directory."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from tmc_mujoco.cli import main


def test_plan_prints_the_hand_solvable_double_integrator(capsys):
    # a = 0, b = 1, |u| <= 1 from (1, 0): brake for 1 s to (0.5, -1), then accelerate for 1 s: T* = 2 (by hand).
    assert main(["plan", "--a", "0", "--b", "1", "--u-max", "1", "--x0", "1", "0", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["T_star"] == pytest.approx(2.0, abs=1e-12)
    assert out["switch_time"] == pytest.approx(1.0, abs=1e-12)
    assert out["switch_state"] == pytest.approx([0.5, -1.0], abs=1e-12)
    assert out["controls"] == [-1.0, 1.0]


def test_plan_text_output_and_asymmetric_bounds(capsys):
    # a = 0, b = 1, u in [-2, 1] from (0, 0) to 1: accelerate at 1 for t1, brake at -2 for t2 = t1/2:
    # distance t1^2/2 + t1^2/4 = 1 -> t1 = 2/sqrt(3), T* = sqrt(3) (by hand).
    assert main(["plan", "--a", "0", "--b", "1", "--u-max", "1", "--u-min", "-2", "--x0", "0", "0",
                 "--target", "1"]) == 0
    text = capsys.readouterr().out
    assert "T*" in text and f"{3 ** 0.5:.9f}"[:10] in text


@pytest.mark.parametrize(("argv", "pattern"), [
    (["--a", "1", "--b", "0", "--u-max", "3", "--x0", "0", "0"], "b must be nonzero"),
    (["--a", "1", "--b", "2", "--u-max", "-3", "--x0", "0", "0"], "u_max must be > 0"),
    (["--a", "1", "--b", "2", "--u-max", "3", "--u-min", "1", "--x0", "0", "0"], "u_min must be < 0"),
    (["--a", "1", "--b", "2", "--u-max", "3", "--x0", "0", "7"], r"outside the feasible velocity band \(-6.0, 6.0\)"),
    (["--a", "nan", "--b", "2", "--u-max", "3", "--x0", "0", "0"], "a must be a finite number"),
    (["--a", "x", "--b", "2", "--u-max", "3", "--x0", "0", "0"], "invalid float value: 'x'"),
    (["--a", "1", "--b", "2", "--u-max", "3", "--x0", "0"], "--x0: expected 2 arguments"),
])
def test_plan_errors_are_one_line_exit_2(argv, pattern, capsys):
    with pytest.raises(SystemExit) as exc:
        sys.exit(main(["plan", *argv]))
    assert exc.value.code == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "Traceback" not in err
    import re

    assert re.search(pattern, err), err


def test_unwritable_output_is_a_one_line_error(tmp_path, capsys):
    blocker = tmp_path / "file"
    blocker.write_text("")
    code = main(["simulate", "--scenario", "paper", "--no-rrd", "--summary", str(blocker / "s.json")])
    assert code == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "cannot write" in err


def test_installed_script_finds_bundled_files_from_any_directory(tmp_path):
    """The console script of this environment (a plain install in CI) runs the bundled scenario from elsewhere."""
    script = Path(sys.executable).parent / "tmc-mujoco"
    if not script.exists():
        pytest.skip("the package is not installed in this environment")
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    proc = subprocess.run([str(script), "simulate", "--scenario", "paper", "--no-rrd", "--summary", "s.json"],
                          cwd=tmp_path, capture_output=True, text=True, env=env, timeout=300)
    assert proc.returncode == 0, proc.stderr
    summary = json.loads((tmp_path / "s.json").read_text())
    assert Path(summary["model"]).is_file()


def test_plan_refuses_states_too_large_for_double_precision(capsys):
    assert main(["plan", "--a", "0", "--b", "1", "--u-max", "1", "--x0", "1e300", "1e300"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "too large to plan in double precision" in err


def test_a_run_that_cannot_write_its_summary_leaves_nothing(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "adir").mkdir()
    assert main(["simulate", "--scenario", "paper", "--summary", "adir"]) == 2  # the .rrd would go to out/
    assert "Is a directory" in capsys.readouterr().err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["adir"] and not any((tmp_path / "adir").iterdir())
