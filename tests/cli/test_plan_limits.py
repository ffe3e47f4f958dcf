"""``tmc-mujoco plan --v-max/--coulomb``: the single-axis plan with a velocity cap and dry friction, as the API
takes them; expected values solved by hand."""

from __future__ import annotations

import json
import math
import re
import sys

import pytest

from tmc_mujoco.cli import main


def _json(argv, capsys):
    assert main(["plan", "--a", "0", "--b", "1", *argv, "--json"]) == 0
    return json.loads(capsys.readouterr().out)


def test_friction_slows_accelerating_and_helps_braking(capsys):
    # a = 0, b = 1, |u| <= 1, coulomb 0.5, rest to 1: accelerates at 0.5, brakes at 1.5, so
    # T* = sqrt(2 (1/0.5 + 1/1.5)) = sqrt(16/3); the switch at t1 = sqrt(3) (0.5 t1 = 1.5 t2, t1 + t2 = T*)
    out = _json(["--u-max", "1", "--x0", "0", "0", "--target", "1", "--coulomb", "0.5"], capsys)
    assert out["coulomb"] == 0.5 and out["v_max"] is None
    assert out["T_star"] == pytest.approx(math.sqrt(16.0 / 3.0), rel=1e-14)
    assert out["switch_time"] == pytest.approx(math.sqrt(3.0), rel=1e-14)
    assert [p["u"] for p in out["pieces"]] == [1.0, -1.0]


def test_velocity_cap_cruises(capsys):
    # a = 0, b = 1, u in [-1, 2], rest to 3 capped at 0.5 m/s: T* = L/v + v/2 (1/A + 1/B) = 6 + 0.25 * 1.5
    out = _json(["--u-max", "2", "--u-min", "-1", "--x0", "0", "0", "--target", "3", "--v-max", "0.5"], capsys)
    assert out["v_max"] == 0.5
    assert out["T_star"] == pytest.approx(6.375, rel=1e-14)
    assert [p["kind"] for p in out["pieces"]] == ["bang", "cruise", "final"]
    assert out["pieces"][1]["duration"] == pytest.approx(5.625, rel=1e-14)  # (3 - 0.0625 - 0.125) / 0.5


def test_defaults_keep_the_two_arc_plan(capsys):
    out = _json(["--u-max", "1", "--x0", "1", "0"], capsys)
    assert out["v_max"] is None and out["coulomb"] == 0.0 and "pieces" not in out
    assert out["T_star"] == pytest.approx(2.0, abs=1e-12)


def test_text_lists_the_pieces(capsys):
    assert main(["plan", "--a", "0", "--b", "1", "--u-max", "1", "--x0", "0", "0", "--target", "1",
                 "--v-max", "0.25", "--coulomb", "0.2"]) == 0
    text = capsys.readouterr().out
    assert len(re.findall(r"^piece ", text, flags=re.M)) == 3 and "cruise" in text


@pytest.mark.parametrize(("flags", "pattern"), [
    (["--v-max", "0"], r"v_max must be > 0 m/s"),
    (["--v-max", "-1"], r"v_max must be > 0 m/s"),
    (["--coulomb", "-0.1"], r"coulomb must be >= 0"),
    (["--coulomb", "nan"], r"coulomb must be a finite number"),
    (["--coulomb", "1"], r"coulomb = 1.0 must be below both bounds' magnitudes"),
    (["--coulomb", "x"], r"--coulomb: invalid float value: 'x'"),
])
def test_bad_limits_are_one_line_exit_2(flags, pattern, capsys):
    with pytest.raises(SystemExit) as exc:
        sys.exit(main(["plan", "--a", "0", "--b", "1", "--u-max", "1", "--x0", "0", "0", "--target", "1", *flags]))
    assert exc.value.code == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "Traceback" not in err
    assert re.search(pattern, err), err
