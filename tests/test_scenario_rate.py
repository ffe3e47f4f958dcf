"""The scenario key ``axes.NAME.u_rate``: read and checked, and every combination the rate-limited law does not plan
refused in one line naming the key."""

from __future__ import annotations

import math

import pytest

from tmc_mujoco.errors import ScenarioError
from tmc_mujoco.scenario import from_dict


def _data(**axis):
    return {"model": "paper_axis", "duration": 2.0,
            "axes": {"x": {"initial": [0.0, 0.0], "reference": [[0.0, 1.0]], "u_rate": 30.0, **axis}}}


def test_read():
    sc = from_dict(_data())
    assert sc.axes["x"].u_rate == 30.0
    assert from_dict({"model": "paper_axis", "duration": 2.0,
                      "axes": {"x": {"reference": [[0.0, 1.0]]}}}).axes["x"].u_rate is None


@pytest.mark.parametrize("value, why", [(0.0, "expected a number > 0, got 0.0"), (-5, "expected a number > 0"),
                                        (math.inf, "expected a finite number, got inf"),
                                        ("fast", "expected a number, got 'fast'"), (True, "expected a number")])
def test_bad_values(value, why):
    with pytest.raises(ScenarioError, match=rf"^<dict>: axes\.x\.u_rate: {why}"):
        from_dict(_data(u_rate=value))


@pytest.mark.parametrize("extra, key, why", [
    ({"controller": "lqr"}, "axes.x.u_rate", "planned by the exact law only; expected controller 'exact', got 'lqr'"),
    ({"synchronized": True}, "axes.x.u_rate", "synchronized moves with a rate limit are not planned"),
    ({"mismatch": {"a": 1.1}}, "axes.x.u_rate", "the rate-limited law plans on the identified map without a refit"),
    ({"disturbances": [{"axis": "x", "start": 0.5, "stop": 1.0, "amplitude": 0.1}]}, "axes.x.u_rate",
     "the rate-limited law estimates no load"),
    ({"path": {"waypoints": [[0.0], [1.0]]}}, "axes.x.u_rate", "a \\[path\\] scenario's law has no rate limit"),
])
def test_combinations_refused(extra, key, why):
    data = _data()
    if "path" in extra:
        del data["axes"]["x"]["reference"]
    data.update(extra)
    with pytest.raises(ScenarioError, match=rf"^<dict>: {key.replace('.', '[.]')}: {why}"):
        from_dict(data)


def test_cap_refused_on_its_axis():
    with pytest.raises(ScenarioError, match=r"^<dict>: axes\.x\.u_rate: a rate limit with a velocity cap"):
        from_dict(_data(v_max=1.0))


def test_another_controller_refused_when_overridden():
    with pytest.raises(ScenarioError, match=r"^controller 'ptos': axes\.x\.u_rate is planned by the exact law only"):
        from_dict(_data()).with_controller("ptos")
    assert from_dict(_data()).with_controller("exact").controller == "exact"


def test_move_refuses_a_rated_machine(tmp_path):
    from tmc_mujoco.apps.gantry import machine

    axes = "".join(f'[axes.{n}]\nreference = [[0.0, 0.0]]\n' + ('u_rate = 100.0\n' if n == "y" else "") for n in "xyz")
    path = tmp_path / "rated.toml"
    path.write_text(f'model = "cartesian3"\nduration = 1.0\n{axes}')
    with pytest.raises(ScenarioError, match=r"axes\.y\.u_rate: move runs synchronized moves, which have no rate limit"):
        machine(path)
