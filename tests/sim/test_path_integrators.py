"""Lines and polylines on every MuJoCo integrator: the path law plans on the one-tick map MuJoCo steps
(:func:`~tmc_mujoco.control.path_models.map_frame`), so the Euler family follows its line as RK4 does.

Expected values: the map's frame from the integrators' own update rules, solved by hand; the runs against the
true plant's exact line time (its identified axes, ``plan_line``), the waypoints and the goal."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest

import tmc_mujoco as tmc
from tmc_mujoco.control.path_models import map_frame, map_models
from tmc_mujoco.core.axis import AxisModel
from tmc_mujoco.core.discrete import TickMap
from tmc_mujoco.resources import models_dir
from tmc_mujoco.scenario import from_dict
from tmc_mujoco.sim.run import run

INTEGRATORS = ("RK4", "Euler", "implicit", "implicitfast")
H = 0.001
LINE = [[0.0, 0.0, 0.0], [0.3, 0.2, 0.1]]
POLYLINE = [[0.0, 0.0, 0.0], [0.1, 0.0, 0.0], [0.3, 0.1, 0.0], [0.3, 0.2, 0.1]]


def _euler_map(c: float, b: float, n_sub: int, dt: float) -> TickMap:
    """n_sub steps of MuJoCo's Euler on ``v' = -c*v + b*u`` (damping implicit, the position moved with the new
    velocity), composed by hand: each step is [[1, dt*q], [0, q]] on (x, v) plus u*b*dt*q*(dt, 1), q = 1/(1+c*dt)."""
    q = 1.0 / (1.0 + c * dt)
    step = np.array([[1.0, dt * q], [0.0, q]])
    M, g = np.eye(2), np.zeros(2)
    for _ in range(n_sub):
        M, g = step @ M, step @ g + b * dt * q * np.array([dt, 1.0])
    return TickMap(n_sub * dt, M[0, 1], M[1, 1], g[0], g[1])


def test_frame_of_the_hold_and_of_euler_by_hand():
    # the zero-order hold is its own continuous twin: no lead, no scale
    lead, kappa = map_frame(TickMap.zero_order_hold(-2.0, 3.0, H))
    assert abs(lead) <= 1e-15 and kappa == pytest.approx(1.0, abs=1e-12)
    # undamped semi-implicit Euler, one step: x_n = x_0 + h*(v_1 + ... + v_n) = the hold's arc + (h/2)*(v_n - v_0)
    lead, kappa = map_frame(TickMap(H, H, 1.0, H * H * 5.0, H * 5.0))
    assert lead == pytest.approx(H / 2, rel=1e-12) and kappa == pytest.approx(1.0, rel=1e-12)
    # n undamped steps of dt: x_n over one tick h = n*dt leads by dt/2 per unit of velocity
    lead, kappa = map_frame(_euler_map(0.0, 5.0, 4, H / 4))
    assert lead == pytest.approx(H / 8, rel=1e-10) and kappa == pytest.approx(1.0, rel=1e-12)


@pytest.mark.parametrize("c", [0.0, 2.0, 30.0, -5.0])
def test_the_map_in_its_frame_is_the_hold_of_its_twin(c):
    """Stepping the damped Euler map tick by tick under changing inputs, (x - L*v, kappa*v) is the continuous
    axis's zero-order hold, written here from its closed form (e^(a t), not the library's arcs)."""
    tm = _euler_map(c, 4.0, 5, H / 5)
    (lead, kappa), twin = map_frame(tm), map_models([AxisModel(-c, 4.0, 10.0)], [tm])[0]
    a, b = twin.a, twin.b
    x, v = 0.01, 0.3
    z, w = x - lead * v, kappa * v
    rng = np.random.default_rng(3)
    for u in rng.uniform(-10.0, 10.0, 200):
        x, v = x + tm.alpha * v + tm.gamma * u, tm.beta * v + tm.delta * u
        e = math.exp(a * H)
        f1 = (e - 1.0) / a if a else H
        f2 = (f1 - H) / a if a else H * H / 2
        z, w = z + w * f1 + b * u * f2, e * w + b * u * f1
        assert x - lead * v == pytest.approx(z, abs=1e-13) and kappa * v == pytest.approx(w, rel=1e-11, abs=1e-14)


def _own(xml: str) -> str:
    """A gantry of the tests' own: more and less damping than the bundled one, more and less friction, a weaker y."""
    xml = xml.replace('damping="20" frictionloss="2.0"', 'damping="45" frictionloss="4.0"')
    xml = xml.replace('damping="8" frictionloss="1.2"', 'damping="1.5" frictionloss="2.5"')
    xml = xml.replace('damping="4" frictionloss="1.5"', 'damping="12" frictionloss="0.8"')
    return xml.replace('ctrlrange="-40 40"', 'ctrlrange="-30 30"')


def _run(tmp_path, gantry, integrator, waypoints, mode="callback", caps=None):
    xml = (models_dir() / "cartesian3.xml").read_text()
    xml = _own(xml) if gantry == "own" else xml
    if gantry == "frictionless":
        xml = re.sub(r'frictionloss="[\d.]+"', 'frictionloss="0"', xml)
    xml = re.sub(r'integrator="\w+"', f'integrator="{integrator}"', xml)
    (tmp_path / "g.xml").write_text(xml)
    axes = {n: {"joint": n} | ({"v_max": caps[n]} if caps and n in caps else {}) for n in "xyz"}
    data = {"name": "line", "model": "g.xml", "duration": 1.0, "control_period": H, "axes": axes,
            "path": {"waypoints": waypoints}}
    return run(from_dict(data, tmp_path, source="test"), margin=0.2, mode=mode)


def _corner_times(r, waypoints, tol=1e-6):
    """The first physics step [s] at which the tool is within ``tol`` of each inner corner, in order."""
    p, out, t = r.path, [], 0.0
    for corner in waypoints[1:-1]:
        near = np.nonzero((np.linalg.norm(p.step_pos - corner, axis=1) <= tol) & (p.step_time >= t))[0]
        assert len(near), f"never within {tol} m of the corner {corner}"
        t = float(p.step_time[near[0]])
        out.append(t)
    return out


def _on_time_on_the_line_at_the_goal(r, waypoints):
    p = r.path
    # per segment: each corner, then the goal, at most 3 ticks later than the line's own time to it from the last
    late = [t - s for t, s in zip(_corner_times(r, waypoints), p.plan.starts[1:], strict=True)]
    metrics = tmc.run_metrics(r)
    arrival = max(metrics[n][0].arrival_time for n in "xyz")
    late.append(arrival - p.plan.duration)
    steps = np.diff([0.0, *late])
    assert np.all(steps <= 3.0 * H), steps / H
    for i, name in enumerate("xyz"):
        assert abs(r.axes[name].position[-1] - waypoints[-1][i]) <= 1e-9


@pytest.mark.parametrize("integrator", INTEGRATORS)
@pytest.mark.parametrize("gantry", ["bundled", "own", "frictionless"])
@pytest.mark.parametrize("waypoints", [LINE, POLYLINE], ids=["line", "polyline"])
def test_every_integrator_on_time_on_the_line_at_the_goal(tmp_path, gantry, integrator, waypoints):
    r = _run(tmp_path, gantry, integrator, waypoints)
    # before the law planned on the map, the Euler family arrived 60-122 ticks late, 1.6-8.5 um off
    assert r.path.max_deviation <= 10e-6
    _on_time_on_the_line_at_the_goal(r, waypoints)


@pytest.mark.parametrize("integrator", INTEGRATORS)
@pytest.mark.parametrize("waypoints", [LINE, [[0.0, 0.0, 0.0], [0.1, 0.4, -0.05]], POLYLINE],
                         ids=["x-capped", "y-capped", "polyline"])
def test_capped_lines_cruise_on_or_under_the_caps(tmp_path, integrator, waypoints):
    """The bundled gantry's drive caps (scenarios/gantry.toml). The cruise used to start and end inside a tick: x
    peaked at 0.250348 m/s, the binding input clipped, the line was re-planned and arrived up to 9 ticks late."""
    caps = {"x": 0.25, "y": 0.3}
    r = _run(tmp_path, "bundled", integrator, waypoints, caps=caps)
    for name, cap in caps.items():
        assert np.abs(r.axes[name].velocity).max() <= cap
    assert r.path.replans == 0 and r.path.max_deviation <= 10e-6
    _on_time_on_the_line_at_the_goal(r, waypoints)


@pytest.mark.parametrize("integrator", ["Euler", "implicitfast"])
def test_batched_is_bitwise_the_callback_run_on_the_euler_family(tmp_path, integrator):
    a = _run(tmp_path, "own", integrator, POLYLINE, mode="callback")
    b = _run(tmp_path, "own", integrator, POLYLINE, mode="batched")
    np.testing.assert_array_equal(a.qpos, b.qpos)
    np.testing.assert_array_equal(a.path.step_pos, b.path.step_pos)
