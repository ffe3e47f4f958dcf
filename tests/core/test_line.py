"""plan_line and plan_path against independent references: the single-axis T* (one moving axis, or equal drifts
with the combined bound), the double integrator's cruise closed form, and event-driven integration of the envelope
ODEs (scipy).

The tests below the mutation-run mark were written against that run's survivors (issue #17).

References from outside the module: bang-bang and cruise profiles solved by hand, the phase-plane distances
``integral v / Up(v) dv`` and ``integral v / -Lo(v) dv`` by scipy's quad on the envelopes re-derived here from the
axis data, and the documented zero-length and start-speed rules.
"""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import quad

import tmc_mujoco as tmc
from tmc_mujoco import AxisModel, InfeasibleStateError, InvalidParameter, plan_line, plan_path
from tmc_mujoco.core.line import switching_curves

integrate = pytest.importorskip("scipy.integrate")
optimize = pytest.importorskip("scipy.optimize")


def _bounds(axes, d):
    """(a_i, lo_i, hi_i) along unit d, written from the axis equations (not from the code under test)."""
    out = []
    for ax, di in zip(axes, d, strict=True):
        if di != 0.0:
            e = sorted((ax.b * ax.u_max / di, ax.b * ax.u_min / di))
            out.append((ax.a, e[0], e[1]))
    return out


def reference_time(axes, start, goal, v_cap=math.inf):
    """Minimum time by event-driven integration: accelerate on min_i(a_i v + hi_i) until the state meets the braking
    curve s = L - D(v) (D by quadrature of v/(-Lo(v))), or the cap, then brake (time by quadrature)."""
    delta = np.subtract(goal, start)
    length = float(np.linalg.norm(delta))
    b = _bounds(axes, delta / length)

    def up(v):
        return min(a * v + hi for a, _, hi in b)

    def lo(v):
        return max(a * v + lo_ for a, lo_, _ in b)

    def dist_brake(v):
        return integrate.quad(lambda w: w / -lo(w), 0.0, v, epsabs=0.0, epsrel=1e-13, limit=200)[0]

    def time_brake(v):
        return integrate.quad(lambda w: 1.0 / -lo(w), 0.0, v, epsabs=0.0, epsrel=1e-13, limit=200)[0]

    def meet(t, y):
        return y[0] + dist_brake(y[1]) - length

    meet.terminal, meet.direction = True, 1

    def capped(t, y):
        return y[1] - v_cap

    capped.terminal = True
    sol = integrate.solve_ivp(lambda t, y: [y[1], up(y[1])], (0.0, 1e6), [0.0, 0.0], events=[meet, capped],
                              rtol=1e-12, atol=1e-15, method="DOP853")
    if sol.t_events[0].size:
        t_sw, v_sw = sol.t_events[0][0], sol.y_events[0][0][1]
        return t_sw + time_brake(v_sw)
    t_c, s_c = sol.t_events[1][0], sol.y_events[1][0][0]
    return t_c + (length - s_c - dist_brake(v_cap)) / v_cap + time_brake(v_cap)


def _axis(rng, a_range=(-3.0, 1.0)):
    a = float(rng.uniform(*a_range))
    b = float(rng.choice([-1.0, 1.0]) * rng.uniform(0.5, 3.0))
    u_max = float(rng.uniform(0.5, 2.0))
    return AxisModel(a, b, u_max, -float(rng.uniform(0.5, 2.0)))


@pytest.mark.parametrize("a", [-3.0, -0.5, 0.0, 1e-9, 0.7, 1.0])
@pytest.mark.parametrize("length", [1e-3, 0.4, 2.0, 30.0])
@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_one_axis_equals_single_axis_time(a, length, sign):
    ax = AxisModel(a, 2.0, 3.0, -1.5)
    if a > 0.0 and a * length > 20.0:
        pytest.skip("far beyond an unstable axis's band: both are exact but e^(aT) overflows")
    want = ax.plan((0.0, 0.0), sign * length).duration
    plan = plan_line([ax], [0.0], [sign * length])
    assert plan.duration == pytest.approx(want, rel=1e-12)
    # a held second axis (d = 0) bounds nothing
    plan2 = plan_line([ax, AxisModel(-1.0, 1.0, 1e-3)], [0.0, 0.25], [sign * length, 0.25])
    assert plan2.duration == pytest.approx(want, rel=1e-12)
    assert plan2.state_at(plan2.duration / 3)[1, 0] == 0.25


def test_equal_drift_is_one_axis_with_the_combined_bound():
    rng = np.random.default_rng(3)
    for _ in range(60):
        a = float(rng.uniform(-2.0, 0.5))
        axes = [AxisModel(a, ax.b, ax.u_max, ax.u_min) for ax in (_axis(rng) for _ in range(3))]
        goal = rng.uniform(-1.0, 1.0, 3)
        length = float(np.linalg.norm(goal))
        b = _bounds(axes, goal / length)
        combined = AxisModel(a, 1.0, min(hi for _, _, hi in b), max(lo for _, lo, _ in b))
        want = combined.plan((0.0, 0.0), length).duration
        assert plan_line(axes, [0.0] * 3, goal).duration == pytest.approx(want, rel=1e-12)


def test_double_integrator_closed_form():
    # a = 0, the x axis binds accelerating, y braking: T = sqrt(2L(1/A + 1/B)) with A, B the combined bounds
    x, y = AxisModel(0.0, 1.0, 1.0, -4.0), AxisModel(0.0, 1.0, 3.0, -0.5)
    d = np.array([0.6, 0.8])
    acc = min(1.0 / 0.6, 3.0 / 0.8)
    dec = min(4.0 / 0.6, 0.5 / 0.8)
    plan = plan_line([x, y], [0.0, 0.0], 2.0 * d)
    assert plan.duration == pytest.approx(math.sqrt(2 * 2.0 * (1 / acc + 1 / dec)), rel=1e-14)
    assert [(arc.kind, arc.axis) for arc in plan.arcs] == [("accelerate", 0), ("brake", 1)]


def test_random_lines_against_event_driven_integration():
    rng = np.random.default_rng(7)
    for _ in range(25):
        axes = [_axis(rng) for _ in range(3)]
        start = rng.uniform(-0.5, 0.5, 3)
        goal = start + rng.uniform(-1.0, 1.0, 3)
        plan = plan_line(axes, start, goal)
        assert plan.duration == pytest.approx(reference_time(axes, start, goal), rel=1e-8)


def _capped(a, b, u_max, u_min, v_max):
    return AxisModel(a, b, u_max, u_min, v_max=v_max)


def test_velocity_cap_cruise():
    ax = _capped(0.0, 1.0, 2.0, -1.0, 0.5)
    plan = plan_line([ax], [0.0], [3.0])
    want = 3.0 / 0.5 + 0.5 / 2 * (1 / 2.0 + 1 / 1.0)  # L/v + v/2 (1/A + 1/B)
    assert plan.duration == pytest.approx(want, rel=1e-14)
    assert plan.v_peak == 0.5 and [a.kind for a in plan.arcs] == ["accelerate", "cruise", "brake"]
    damped = [_capped(-1.0, 1.0, 2.0, -1.0, 0.8), _capped(-0.3, 2.0, 1.0, -1.0, 2.0)]
    plan = plan_line(damped, [0.0, 0.0], [2.0, 1.0])
    d = np.array([2.0, 1.0]) / math.sqrt(5.0)
    assert plan.duration == pytest.approx(reference_time(damped, [0, 0], [2, 1], min(0.8 / d[0], 2.0 / d[1])),
                                          rel=1e-8)


@pytest.mark.parametrize("length", [5.0, 50.0, 500.0])
def test_lingering_at_terminal_speed_and_brake_limit(length):
    # damped: the accelerating arc cruises at its terminal speed for most of a long move
    ax = AxisModel(-2.0, 1.0, 1.0)
    assert plan_line([ax], [0.0], [length]).duration == pytest.approx(ax.plan((0.0, 0.0), length).duration,
                                                                      rel=1e-13)
    # unstable with weak braking: near the band edge the braking arc hovers below -lo/a
    un = AxisModel(1.0, 1.0, 3.0, -1.0)
    far = 0.999999 * length / 500.0 * 3
    assert plan_line([un], [0.0], [far]).duration == pytest.approx(un.plan((0.0, 0.0), far).duration, rel=1e-12)


def test_state_on_the_line_and_at_the_goal():
    rng = np.random.default_rng(11)
    axes = [_axis(rng) for _ in range(3)]
    start, goal = np.array([0.1, -0.2, 0.3]), np.array([0.5, 0.4, -0.1])
    plan = plan_line(axes, start, goal)
    t = np.linspace(0.0, plan.duration, 2001)
    st = plan.state_at(t)
    assert st.shape == (2001, 3, 2)
    d = (goal - start) / np.linalg.norm(goal - start)
    rel = st[..., 0] - start
    perp = rel - (rel @ d)[:, None] * d
    assert np.abs(perp).max() < 1e-15
    assert np.array_equal(st[-1, :, 0], goal) and np.array_equal(st[-1, :, 1], np.zeros(3))
    assert np.array_equal(plan.state_at(plan.duration + 1.0)[:, 0], goal)
    # speeds are the derivative of the positions, inputs within bounds, one axis on a bound
    mid = 0.5 * (t[1:] + t[:-1])
    fd = np.diff(st[..., 0], axis=0) / np.diff(t)[:, None]
    assert np.abs(fd - plan.state_at(mid)[..., 1]).max() < 1e-5
    u = plan.control_at(mid)
    lo, hi = np.array([ax.u_min for ax in axes]), np.array([ax.u_max for ax in axes])
    on = np.isclose(u, lo, rtol=1e-9, atol=0) | np.isclose(u, hi, rtol=1e-9, atol=0)
    assert on.any(axis=1).all()


def test_v0_replans():
    ax = AxisModel(-1.0, 1.0, 2.0)
    full = plan_line([ax], [0.0], [2.0])
    t = 0.3
    s, v, _ = full.path_at(t)
    rest = plan_line([ax], [s], [2.0], v0=v)
    assert rest.duration == pytest.approx(full.duration - t, rel=1e-12)
    with pytest.raises(InfeasibleStateError, match="needs .* m to stop"):
        plan_line([ax], [1.99], [2.0], v0=v)


def test_errors():
    ax = AxisModel(-1.0, 1.0, 1.0)
    with pytest.raises(InvalidParameter, match="one coordinate per axis"):
        plan_line([ax, ax], [0.0], [1.0, 1.0])
    with pytest.raises(InvalidParameter, match="finite"):
        plan_line([ax], [0.0], [math.nan])
    with pytest.raises(InvalidParameter, match="v0"):
        plan_line([ax], [0.0], [1.0], v0=-1.0)
    with pytest.raises(InfeasibleStateError, match="highest admissible"):
        plan_line([ax], [0.0], [1.0], v0=2.0)
    assert plan_line([ax], [1.0], [1.0]).duration == 0.0
    with pytest.raises(InvalidParameter, match="at least two"):
        plan_path([ax], [[0.0]])
    with pytest.raises(InvalidParameter, match="repeats"):
        plan_path([ax], [[0.0], [1.0], [1.0]])
    with pytest.raises(InvalidParameter, match="coordinates"):
        plan_path([ax], [[0.0], [1.0, 2.0]])


def test_path_sums_segments_and_stops_at_corners():
    rng = np.random.default_rng(5)
    axes = [_axis(rng) for _ in range(3)]
    pts = [[0.0, 0.0, 0.0], [0.3, 0.1, 0.0], [0.3, -0.2, 0.2], [0.0, 0.0, 0.0]]
    path = plan_path(axes, pts)
    want = sum(plan_line(axes, p, q).duration for p, q in zip(pts, pts[1:], strict=False))
    assert path.duration == pytest.approx(want, rel=1e-15)
    corners = path.state_at(np.array(path.starts[1:]))
    assert np.allclose(corners[..., 0], pts[1:-1], rtol=0, atol=1e-15)
    assert np.abs(corners[..., 1]).max() < 1e-15
    assert np.array_equal(path.state_at(path.duration)[:, 0], pts[-1])
    assert tmc.PathPlan is type(path)


def test_switching_curves_double_integrator_closed_form():
    # a = 0, one moving axis: accelerating from rest reaches v at s = v^2/(2 A_up); braking from v stops at L after
    # v^2/(2 A_down); the two cross at the plan's peak speed
    axes = [AxisModel(0.0, 2.0, 1.5, -3.0), AxisModel(0.0, 1.0, 1.0)]
    plan = plan_line(axes, (0.0, 0.0), (0.8, 0.0))
    v = np.linspace(0.0, 1.2 * plan.v_peak, 50)
    acc, brk = tmc.core.line.switching_curves(plan, v)
    np.testing.assert_allclose(acc, v**2 / (2 * 3.0), rtol=1e-13, atol=1e-15)
    np.testing.assert_allclose(brk, 0.8 - v**2 / (2 * 6.0), rtol=1e-13, atol=1e-15)
    v_cross = math.sqrt(2 * 0.8 / (1 / 3.0 + 1 / 6.0))
    assert plan.v_peak == pytest.approx(v_cross, rel=1e-14)


def test_switching_curves_end_at_a_terminal_speed():
    # a damped binding axis: the accelerating curve is infinite from the terminal speed -hi/a on
    axes = [AxisModel(-2.0, 1.0, 1.0)]
    plan = plan_line(axes, (0.0,), (3.0,))
    acc, brk = tmc.core.line.switching_curves(plan, [0.25, 0.5, 0.6])
    # closed form of s(v) accelerating on v' = -2 v + 1 from rest: s = -v/2 - log(1 - 2 v)/4
    assert acc[0] == pytest.approx(-0.125 - math.log(0.5) / 4, rel=1e-13)
    assert math.isinf(acc[1]) and math.isinf(acc[2])
    # braking on v' = -2 v - 1 to rest: s = L - (v/2 - log(1 + 2 v)/4)
    assert brk[0] == pytest.approx(3.0 - (0.125 - math.log(1.5) / 4), rel=1e-13)


# --- the survivors of a mutation run (issue #17) ----------------------------------------------------------------------

X = AxisModel(0.0, 1.0, 1.0)  # A = +-1 m/s^2


def test_zero_length_plan_and_messages():
    y = AxisModel(-1.0, 2.0, 1.0)
    p = plan_line([X, y], (0.1, 0.2), (0.1, 0.2))
    assert p.axes == (X, y) and p.start == (0.1, 0.2) and p.goal == (0.1, 0.2)
    assert (p.length, p.direction, p.v0, p.v_peak, p.v_cap, p.arcs) == (0.0, (0.0, 0.0), 0.0, 0.0, math.inf, ())
    assert p.duration == 0.0
    with pytest.raises(InfeasibleStateError, match=r"^start equals goal but v0 = 0\.5 m/s: no line to brake along$"):
        plan_line([X, y], (0.1, 0.2), (0.1, 0.2), v0=0.5)
    with pytest.raises(InvalidParameter,
                       match=r"^start and goal must be sequences of numbers \[m\], got \[None\] and \[1\.0\]$"):
        plan_line([X], [None], [1.0])


def test_bang_bang_path_by_hand():
    # 1 m rest to rest at +-1 m/s^2: s = t^2/2 up to t = 1, then s = 1 - (2 - t)^2/2; T = 2
    p = plan_line([X, AxisModel(-1.0, 1.0, 1.0)], (0.0, 0.3), (1.0, 0.3))  # the second axis holds (d = 0)
    assert p.duration == pytest.approx(2.0, rel=1e-15) and p.v_cap == math.inf
    t = np.array([-0.5, 0.25, 0.5, 1.5, 1.75])
    got = p.path_at(t)
    want = np.array([[0.0, 0.0, 0.0], [0.03125, 0.25, 1.0], [0.125, 0.5, 1.0], [0.875, 0.5, -1.0],
                     [1 - 0.03125, 0.25, -1.0]])
    np.testing.assert_allclose(got, want, rtol=1e-14, atol=1e-15)
    assert tuple(p.path_at(1.5)) == pytest.approx((0.875, 0.5, -1.0), rel=1e-14)  # only the braking arc
    end = p.path_at(p.duration)
    assert tuple(end) == (1.0, 0.0, 0.0)  # exactly, as documented
    assert tuple(p.path_at(3.0)) == (1.0, 0.0, 0.0)


def test_start_is_exact_and_braking_input_on_its_bound():
    ax = AxisModel(-1.0, 1.0, 2.0)
    p = plan_line([ax, AxisModel(-0.5, 2.0, 1.0)], (0.0, 0.0), (0.3, 0.7))
    assert tuple(p.state_at(0.0)[:, 0]) == (0.0, 0.0)  # from the start point, not goal - L*d
    assert tuple(p.state_at(p.duration)[:, 0]) == (0.3, 0.7)
    q = plan_line([ax], (0.0,), (1.0,))
    t_brake = q.arcs[-1].t0 + 0.5 * q.arcs[-1].duration
    assert q.arcs[-1].kind == "brake"
    assert q.control_at(t_brake)[0] == pytest.approx(-2.0, rel=1e-12)  # time-optimal braking: on u_min
    assert q.control_at(0.5 * q.arcs[0].duration)[0] == pytest.approx(2.0, rel=1e-12)


def test_start_speed_rules():
    u = AxisModel(0.5, 1.0, 1.0)  # unstable: brakes only from below 1/0.5 = 2 m/s
    for v0 in (2.0, 2.5):
        with pytest.raises(InfeasibleStateError,
                           match=rf"^v0 = {v0} m/s is not below the line's highest admissible path speed 2\.0 m/s$"):
            plan_line([u], (0.0,), (100.0,), v0=v0)
    capped = AxisModel(0.0, 1.0, 1.0, v_max=0.5)
    p = plan_line([capped], (0.0,), (1.0,), v0=0.5)  # at the cap is allowed: cruise 0.875 m, brake 0.125 m
    assert p.v_cap == 0.5 and p.duration == pytest.approx(0.875 / 0.5 + 0.5, rel=1e-14)
    assert tuple(p.path_at(-1.0)) == (0.0, 0.5, 0.0)
    short = plan_line([X], (0.0,), (0.1,), v0=0.4)  # T < 1 s: at rest after T, not at v0
    assert short.duration < 1.0
    assert tuple(short.path_at(0.5 * (short.duration + 1.0))) == (0.1, 0.0, 0.0)


CURVE_CASES = [
    ([AxisModel(-1.0, 1.0, 2.0, -1.0), AxisModel(0.3, 2.0, 1.0, -1.5), AxisModel(0.0, -1.0, 3.0, -2.0)],
     (0.0, 0.0, 0.0), (1.0, 0.8, -0.5), 0.2),
    # along d = (2, 2, 1)/3 over 9 m: Up = min(0.5v + 4, 3, 4 - v) breaks at v = 1 (root 4),
    # Lo = max(0.5v - 4, -3, -v - 4) at v = 2 (root 8)
    ([AxisModel(0.5, 1.0, 8 / 3), AxisModel(0.0, 1.0, 2.0), AxisModel(-1.0, 1.0, 4 / 3)],
     (0.0, 0.0, 0.0), (6.0, 6.0, 3.0), 0.3),
]


@pytest.mark.parametrize("axes, start, goal, v0", CURVE_CASES)
def test_switching_curves_against_quadrature(axes, start, goal, v0):
    p = plan_line(axes, start, goal, v0=v0)
    d = np.array(p.direction)
    lines = []
    for ax, di in zip(axes, d, strict=True):  # v' in [a v + lo, a v + hi] with (lo, hi) = sorted(b u / d)
        e = sorted((ax.b * ax.u_min / di, ax.b * ax.u_max / di))
        lines.append((ax.a, e[0], e[1]))

    def up(v):
        return min(a * v + hi for a, lo, hi in lines)

    def lo_env(v):
        return max(a * v + lo for a, lo, hi in lines)

    speeds = np.array([0.0, 0.1, 0.3, 0.6, 0.9, 1.2, 1.5, 2.5, 3.5])
    acc, brk = switching_curves(p, speeds)
    for w, fa, fb in zip(speeds, acc, brk, strict=True):
        if not (up(w) > 0 and lo_env(w) < 0):  # at or beyond a root of either envelope: no curve
            assert fa == math.inf and fb == -math.inf
            continue
        if w < v0:
            assert fa == math.inf
        else:
            ref = quad(lambda v: v / up(v), v0, w, epsabs=1e-13, epsrel=1e-12, limit=200)[0]
            assert fa == pytest.approx(ref, rel=1e-9, abs=1e-12)
        ref = quad(lambda v: v / -lo_env(v), 0.0, w, epsabs=1e-13, epsrel=1e-12, limit=200)[0]
        assert fb == pytest.approx(p.length - ref, rel=1e-9, abs=1e-12)
    capped = plan_line([AxisModel(0.0, 1.0, 1.0, v_max=0.5)], (0.0,), (1.0,))
    acc, brk = switching_curves(capped, [0.25, 0.5, 0.75])
    assert acc[0] == pytest.approx(0.03125, rel=1e-14) and brk[0] == pytest.approx(1 - 0.03125, rel=1e-14)
    assert list(acc[1:]) == [math.inf, math.inf] and list(brk[1:]) == [-math.inf, -math.inf]  # at the cap, beyond


# --- the envelope helpers, on lines solved by hand ------------------------------------------------------------------
def test_envelope_pieces_by_hand():
    from tmc_mujoco.core.line import _envelope

    # min(-v + 2, 1.5): the constant binds up to v = 0.5, then -v + 2 down to its root v = 2
    pieces, root = _envelope([(-1.0, 2.0, 0), (0.0, 1.5, 1)], True, math.inf)
    assert pieces == [(0.0, 0.5, 0.0, 1.5, 1), (0.5, 2.0, -1.0, 2.0, 0)] and root == 2.0
    # a tie at v = 0 goes to the line that stays lowest: -v + 1 (root 1), not the constant 1
    pieces, root = _envelope([(0.0, 1.0, 0), (-1.0, 1.0, 1)], True, math.inf)
    assert pieces == [(0.0, 1.0, -1.0, 1.0, 1)] and root == 1.0
    # three lines through (1, 1): after v = 1 the steepest, -2v + 3, binds down to its root 1.5
    pieces, root = _envelope([(0.0, 1.0, 0), (-1.0, 2.0, 1), (-2.0, 3.0, 2)], True, math.inf)
    assert pieces == [(0.0, 1.0, 0.0, 1.0, 0), (1.0, 1.5, -2.0, 3.0, 2)] and root == 1.5
    # lower envelope max(0.5v - 1, -2): braking weakens with speed; the root v = 2 is the brake-speed limit
    pieces, root = _envelope([(0.5, -1.0, 0), (0.0, -2.0, 1)], False, math.inf)
    assert pieces == [(0.0, 2.0, 0.5, -1.0, 0)] and root == 2.0
    pieces, root = _envelope([(0.5, -1.0, 0)], False, 1.5)  # a cap below the root: no root
    assert pieces == [(0.0, 1.5, 0.5, -1.0, 0)] and root == math.inf


def test_terminal_and_brake_speeds_by_hand():
    from tmc_mujoco.core.line import v_brake_of, v_term_of

    assert v_term_of([(0.0, 4.0, -0.5, 2.0, 0)]) == 4.0  # a damped binding axis: -c/a
    assert v_term_of([(0.0, 1.0, 0.0, 1.5, 1), (1.0, 4.0, -0.5, 2.0, 0)]) == 4.0
    assert v_term_of([(0.0, 3.0, -0.5, 2.0, 0)]) == math.inf  # cut by a cap before its root
    assert v_term_of([(0.0, 4.0, 0.5, 2.0, 0)]) == math.inf  # unstable: Up has no root
    assert v_brake_of([(0.0, 4.0, 0.25, -1.0, 0)]) == 4.0  # an unstable axis brakes only below -c/a
    assert v_brake_of([(0.0, 1.0, 0.0, -2.0, 1), (1.0, 4.0, 0.25, -1.0, 0)]) == 4.0
    assert v_brake_of([(0.0, 3.0, 0.25, -1.0, 0)]) == math.inf
    assert v_brake_of([(0.0, 4.0, -0.25, -1.0, 0)]) == math.inf


def testarc_time_andspeed_down_by_hand():
    from scipy.integrate import solve_ivp

    from tmc_mujoco.core.line_arcs import arc_time, speed_down

    assert arc_time(-1.0, 2.0, 2.0, 2.0) == 0.0  # at an equilibrium speed, staying there: no time
    assert arc_time(-1.0, 2.0, 2.0, 3.0) == math.inf  # from it to elsewhere: never
    assert arc_time(0.0, 1.0, 0.5, 2.0) == pytest.approx(1.5, rel=1e-15)  # v' = 1
    # the speed 0.3 s before a braking arc v' = -v - 2 ends at 0.5 m/s, by integrating backward
    sol = solve_ivp(lambda _t, v: [-v[0] - 2.0], (0.3, 0.0), [0.5], rtol=1e-12, atol=1e-14)
    assert speed_down(-1.0, -2.0, 0.5, 0.3) == pytest.approx(sol.y[0, -1], rel=1e-10)
