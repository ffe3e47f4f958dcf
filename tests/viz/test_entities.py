"""entities: the plots, phase-plane and event entities, read back exactly; switching curves on s = 0."""

from __future__ import annotations

import numpy as np
import pytest
from readback import read, schema_paths
from synthetic_run import DECIMATE, DT, ENTITIES

from tmc_mujoco.core.axis import AxisModel
from tmc_mujoco.metrics import move_metrics
from tmc_mujoco.result import AxisTrace
from tmc_mujoco.viz import entities


def ulp32(x):
    x = np.abs(np.asarray(x, dtype=np.float32))
    return np.spacing(x).astype(float)


def s_decimal(model: AxisModel, x1, x2, target):
    """The switching function at (x1, x2), from the 60-digit curve of ``tests/decimal_ref.py`` (not the package's
    ``switching_function``, which the recording's curve is computed with)."""
    from decimal_ref import D, curve

    a, ap, an, tg = D(model.a), D(model.acc_pos), D(model.acc_neg), D(target)
    out = []
    for p, v in zip(np.atleast_1d(x1).astype(float), np.atleast_1d(x2).astype(float), strict=True):
        g = curve(a, ap, an, D(float(v)))
        out.append(np.inf if g is None else float(D(float(p)) - tg - g))
    return np.array(out)


def s_bound(model: AxisModel, x1_32, x2_32):
    """Bound on |s| of a float32-rounded point of the curve: half an ulp in each coordinate times the slope of s.

    ``ds/dx1 = 1``, ``ds/dx2 = -dGamma/dv = -v/(a v + A)`` with the branch's acceleration; safety factor 2.
    """
    v = np.asarray(x2_32, dtype=float)
    acc = np.where(v < 0.0, model.acc_pos, model.acc_neg)
    slope = np.abs(v / (model.a * v + acc))
    return 2.0 * (ulp32(x1_32) / 2 + slope * ulp32(x2_32) / 2)


def test_entities_exist(dataset, result):
    paths = schema_paths(dataset)
    expected = {"/world/gantry/target", "/world/camera", *ENTITIES[1:]}
    # Geoms under their body's entity; the world body is world/gantry itself.
    expected |= {
        "/world/gantry/base",
        "/world/gantry/frame/x_carriage/x_box",
        "/world/gantry/frame/x_carriage/z_tool/geom_2",
    }
    for name, trace in result.axes.items():
        for signal in ("position", "reference", "velocity", "control", "switching_function"):
            expected.add(f"/plots/{name}/{signal}")
        expected |= {f"/phase/{name}/trajectory", f"/phase/{name}/state", f"/events/{name}"}
        for move in trace.moves:
            for what in ("switching_curve", "switch_point", "target"):
                expected.add(f"/phase/{name}/{what}/move_{move.index}")
    assert expected <= paths, sorted(expected - paths)
    # No flat world-pose bodies any more, and the world body is not an entity of its own.
    assert not {"/world/gantry/x_carriage", "/world/gantry/z_tool", "/world/gantry/world"} & paths


@pytest.mark.parametrize("axis", ["x", "z"])
def test_series_round_trip_exactly(dataset, result, axis):
    idx = entities.decimated_indices(result.time.size, DECIMATE)
    assert idx[-1] == result.time.size - 1
    trace = result.axes[axis]
    for signal in ("position", "velocity", "control", "reference"):
        t, values = read(dataset, f"/plots/{axis}/{signal}", "Scalars:scalars")
        got = np.array([v[0] for v in values], dtype=float)
        np.testing.assert_allclose(t, result.time[idx], rtol=0, atol=1e-9)
        np.testing.assert_array_equal(got, getattr(trace, signal)[idx])


@pytest.mark.parametrize("axis", ["x", "z"])
def test_trajectory_grows_on_sim_time(dataset, result, axis):
    """phase/{axis}/trajectory: one (x1, x2) point per decimated tick, at that tick's sim_time (the path so far)."""
    trace = result.axes[axis]
    idx = entities.decimated_indices(result.time.size, DECIMATE)
    expect = np.stack([trace.position[idx], trace.velocity[idx]], axis=-1).astype(np.float32)
    for entity in ("trajectory", "state"):
        t, rows = read(dataset, f"/phase/{axis}/{entity}", "Points2D:positions")
        np.testing.assert_allclose(t, result.time[idx], rtol=0, atol=1e-9)
        assert all(len(r) == 1 for r in rows)  # one point per row: the state at that tick
        np.testing.assert_array_equal(np.array([np.asarray(r[0]) for r in rows], dtype=np.float32), expect)
    # Only points: no strip of the move's future path.
    df = dataset.filter_contents([f"/phase/{axis}/trajectory"]).reader(index=None).to_pandas()
    assert not [c for c in df.columns if "LineStrips2D" in c]


@pytest.mark.parametrize("axis", ["x", "z"])
def test_switching_curves_and_switch_points_lie_on_s_zero(dataset, result, axis):
    trace = result.axes[axis]
    model = trace.model
    for move in trace.moves:
        t, strips = read(dataset, f"/phase/{axis}/switching_curve/move_{move.index}", "LineStrips2D:strips")
        assert t[0] == pytest.approx(move.t_start, abs=1e-9)
        branches = [np.array([np.asarray(p) for p in s], dtype=np.float32) for s in strips[0]]
        assert len(branches) == 2
        assert np.all(branches[0][:, 1] <= 0) and np.all(branches[1][:, 1] >= 0)
        pts = np.concatenate(branches)
        # The curve covers the velocities the move visits.
        mi = entities.move_indices(result.time, move)
        assert pts[:, 1].min() <= trace.velocity[mi].min() and pts[:, 1].max() >= trace.velocity[mi].max()
        x1, x2 = pts[:, 0].astype(float), pts[:, 1].astype(float)
        s = s_decimal(model, x1, x2, move.target)
        bound = s_bound(model, pts[:, 0], pts[:, 1])
        assert np.all(np.abs(s) <= bound), np.max(np.abs(s) / bound)

        _, sw = read(dataset, f"/phase/{axis}/switch_point/move_{move.index}", "Points2D:positions")
        sw = np.asarray(sw[0][0], dtype=np.float32)
        np.testing.assert_array_equal(sw, np.asarray(move.plan.switch_state, dtype=np.float32))
        s_sw = s_decimal(model, float(sw[0]), float(sw[1]), move.target)[0]
        assert abs(s_sw) <= s_bound(model, sw[:1], sw[1:])[0]

        _, tg = read(dataset, f"/phase/{axis}/target/move_{move.index}", "Points2D:positions")
        np.testing.assert_array_equal(np.asarray(tg[0][0]), np.float32([move.target, 0.0]))


def test_curve_stays_inside_feasible_band():
    """a > 0: the drawn curve is finite and strictly inside (lo, hi), and on s = 0 in float64."""
    model = AxisModel(1.0, 2.0, 3.0)  # the paper's axis: band (-6, 6) m/s
    trace = AxisTrace("p", "p", model, 0.0, *(np.zeros(1) for _ in range(6)), ())
    neg, pos = entities.curve_velocities(trace, np.array([-10.0, 10.0]))
    lo, hi = model.velocity_bounds
    for v in (neg, pos):
        assert np.all((v > lo) & (v < hi))
        pts = entities.switching_curve(trace, 0.5, v)
        assert np.all(np.isfinite(pts))
        s = s_decimal(model, pts[:, 0], pts[:, 1], 0.5)
        # Against the exact curve the float64 point is good to its own rounding: an ulp of x1 plus an ulp of x2
        # times the curve's slope |dGamma/dv| = |v/(a v + A)| (~500 next to the band edge); safety factor 4.
        acc = np.where(pts[:, 1] < 0.0, model.acc_pos, model.acc_neg)
        slope = np.abs(pts[:, 1] / (model.a * pts[:, 1] + acc))
        bound = 4 * (np.spacing(np.abs(pts[:, 0]) + 1.0) + slope * np.spacing(np.abs(pts[:, 1])))
        assert np.all(np.abs(s) <= bound), np.max(np.abs(s) / bound)


def test_events(dataset, result):
    for name, trace in result.axes.items():
        t, texts = read(dataset, f"/events/{name}", "TextLog:text")
        texts = [str(x[0]) for x in texts]
        for move in trace.moves:
            start = [s for s in texts if s.startswith(f"{name} move {move.index} start")]
            assert len(start) == 1 and f"T* = {move.plan.duration:.9f} s" in start[0]
            assert any(s.startswith(f"{name} move {move.index} switch") for s in texts)
            prefix = f"{name} move {move.index} arrived"
            arrived = [(ti, s) for ti, s in zip(t, texts, strict=True) if s.startswith(prefix)]
            assert len(arrived) == 1
            t_arr = move.t_start + move_metrics(result, trace, move).arrival_time
            # The exact plan reaches the target at T*, so arrival is the first tick within a tick of t_start + T*.
            assert move.t_start + move.plan.duration - DT <= t_arr <= move.t_start + move.plan.duration + DT
            assert arrived[0][0] == pytest.approx(t_arr, abs=1e-9)
