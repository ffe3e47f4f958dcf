"""Independent checks that plans are feasible (numerical integration) and optimal (a direct-transcription OCP).

* scipy ``solve_ivp`` (DOP853, rtol 1e-11) of the open-loop bang-bang of >= 500 random plans ends at the target, and
  ``state_at`` agrees with the integration at intermediate times;
* CasADi + IPOPT free-final-time optimal control (RK4 multiple shooting) never beats T* and comes within 1e-3 of it.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from tmc_mujoco import AxisModel, InvalidParameter


def _random_case(rng):
    a = float(rng.choice([0.0, 1.0, 1.0, 1.0]) * rng.choice([-1.0, 1.0]) * np.exp(rng.uniform(np.log(1e-6), np.log(5))))
    b = float(rng.choice([-1.0, 1.0]) * np.exp(rng.uniform(np.log(0.05), np.log(20.0))))
    u_max = float(np.exp(rng.uniform(np.log(0.05), np.log(50.0))))
    u_min = -u_max if rng.random() < 0.4 else -u_max * float(np.exp(rng.uniform(np.log(0.1), np.log(10.0))))
    axis = AxisModel(a, b, u_max, u_min)
    lo, hi = axis.velocity_bounds
    if np.isfinite(lo):
        v = 0.5 * (lo + hi) + 0.45 * rng.uniform(-1.0, 1.0) * (hi - lo)
    else:
        v = rng.uniform(-20.0, 20.0)
    target = rng.uniform(-10.0, 10.0)
    return axis, (rng.uniform(-30.0, 30.0) + target, float(v)), target


def _cases(n, seed):
    """Random plans whose integration is well conditioned: |a| T bounded (explicit integrator cost for a < 0, and
    for a > 0 the open-loop final error grows like e^(a t2) times the switch-time rounding)."""
    rng = np.random.default_rng(seed)
    out = []
    while len(out) < n:
        axis, x0, target = _random_case(rng)
        try:
            p = axis.plan(x0, target)
        except InvalidParameter:  # a*T* beyond 709.78 (refused): excluded by the bound below anyway
            continue
        if p.duration == 0.0 or abs(axis.a) * p.duration > (4.0 if axis.a > 0 else 40.0):
            continue
        out.append((axis, p))
    return out


def _rhs(a, acc):
    return lambda _t, y: [y[1], a * y[1] + acc]


def test_open_loop_plans_reach_target_and_state_at_matches():
    rng = np.random.default_rng(12345)
    worst_end = worst_mid = 0.0
    cases = _cases(500, seed=2024)
    for axis, p in cases:
        a, b = axis.a, axis.b
        xi0 = np.array([p.x0[0] - p.target, p.x0[1]])
        t_check = np.sort(rng.uniform(0.0, p.duration, 4))
        y = xi0
        states = []  # (t, integrated state relative to target)
        t_off = 0.0
        for u, dur in zip(p.controls, (p.switch_time, p.final_time), strict=True):
            if dur <= 0.0:
                continue
            sol = solve_ivp(_rhs(a, b * u), (0.0, dur), y, method="DOP853", rtol=1e-11, atol=1e-13, dense_output=True)
            assert sol.success
            inside = t_check[(t_check >= t_off) & (t_check <= t_off + dur)]
            if inside.size:
                states.append((inside, sol.sol(inside - t_off).T))
            y = sol.y[:, -1]
            t_off += dur
        peak_x = max(abs(xi0[0]), abs(p.switch_state[0] - p.target))
        peak_v = max(abs(xi0[1]), abs(p.switch_state[1]))
        err_end = max(abs(y[0]) / peak_x, abs(y[1]) / peak_v)
        worst_end = max(worst_end, err_end)
        assert err_end <= 1e-8, (axis, p)
        for ts, ys in states:
            got = p.state_at(ts)
            got[:, 0] -= p.target
            e = np.max(np.abs(got - ys) / np.array([peak_x, peak_v]))
            worst_mid = max(worst_mid, e)
            assert e <= 1e-8, (axis, p, ts)
        # controls are the extreme inputs (acc/b: within an ulp or two of the bound)
        for u in p.controls:
            assert u == pytest.approx(axis.u_max, rel=4e-16) or u == pytest.approx(axis.u_min, rel=4e-16)
    print(f"\n{len(cases)} integrated plans: worst end error {worst_end:.2e}, worst state_at error {worst_mid:.2e}")


def test_vectorized_min_time_matches_integration_cases():
    """min_time (the vectorized path) is the time at which the bang-bang, integrated by solve_ivp, reaches the
    target: u1 for the switch time, then u2 until min_time's T. An error dT in T leaves a velocity error ~|A2| dT."""
    for axis, p in _cases(60, seed=99):
        T = float(axis.min_time(np.array([p.x0[0]]), np.array([p.x0[1]]), p.target)[0])
        y = np.array([p.x0[0] - p.target, p.x0[1]])
        for u, dur in zip(p.controls, (p.switch_time, T - p.switch_time), strict=True):
            if dur > 0.0:
                sol = solve_ivp(_rhs(axis.a, axis.b * u), (0.0, dur), y, method="DOP853", rtol=1e-12, atol=1e-14)
                assert sol.success
                y = sol.y[:, -1]
        peak_x = max(abs(p.x0[0] - p.target), abs(p.switch_state[0] - p.target))
        peak_v = max(abs(p.x0[1]), abs(p.switch_state[1]))
        assert abs(y[0]) <= 1e-8 * peak_x and abs(y[1]) <= 1e-8 * peak_v, (axis, p, T, y)


# --- direct optimal control ---------------------------------------------------------------------------------------
OCP_CASES = [
    # a, b, u_max, u_min, x0, target
    (0.0, 1.0, 1.0, None, (1.0, 0.0), 0.0),
    (1.0, 2.0, 3.0, None, (-3.0, 5.0), 2.0),  # the paper's example
    (-1.0, 1.0, 1.0, None, (2.0, 1.0), 0.0),
    (-3.0, -0.5, 2.0, -6.0, (1.0, -2.0), -1.0),
    (0.5, 1.0, 2.0, -0.5, (1.0, 0.3), 0.0),
    (-0.2, 2.0, 1.0, -3.0, (-2.0, 2.0), 1.0),
    (2.0, 1.0, 1.0, None, (0.5, -0.2), 0.0),
    (1e-6, -1.0, 4.0, -1.0, (3.0, 0.0), 0.0),
    (-5.0, 10.0, 1.0, None, (1.0, 3.0), 0.0),  # starts beyond the terminal velocity 2
    (0.0, 1.0, 1.0, -2.0, (-1.5, -1.0), 0.0),
    (-1.5, 1.0, 2.0, None, (0.0, 2.0), -1.0),
]


def _ocp_min_time(a, b, u_max, u_min, x0, target, T_init, N=200):
    import casadi as ca

    opti = ca.Opti()
    X = opti.variable(2, N + 1)
    U = opti.variable(1, N)
    T = opti.variable()
    h = T / N

    def f(x, u):
        return ca.vertcat(x[1], a * x[1] + b * u)

    for k in range(N):
        xk, uk = X[:, k], U[0, k]
        k1 = f(xk, uk)
        k2 = f(xk + h / 2 * k1, uk)
        k3 = f(xk + h / 2 * k2, uk)
        k4 = f(xk + h * k3, uk)
        opti.subject_to(X[:, k + 1] == xk + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4))
    opti.subject_to(opti.bounded(u_min, U, u_max))
    opti.subject_to(X[:, 0] == ca.DM(x0))
    opti.subject_to(X[:, N] == ca.DM([target, 0.0]))
    opti.subject_to(opti.bounded(1e-3, T, 100.0))
    opti.minimize(T)
    # initial guess: a straight line in position, zero input, a duration unrelated to the planner's digits
    opti.set_initial(T, T_init)
    opti.set_initial(X[0, :], np.linspace(x0[0], target, N + 1))
    opti.set_initial(X[1, :], (target - x0[0]) / T_init)
    opti.set_initial(U, 0.0)
    opti.solver(
        "ipopt", {"print_time": False, "ipopt.print_level": 0, "ipopt.sb": "yes"}, {"max_iter": 3000, "tol": 1e-12}
    )
    sol = opti.solve()
    return float(sol.value(T))


@pytest.mark.parametrize(("a", "b", "u_max", "u_min", "x0", "target"), OCP_CASES)
def test_direct_ocp_cannot_beat_planner(a, b, u_max, u_min, x0, target, capfd):
    pytest.importorskip("casadi")
    axis = AxisModel(a, b, u_max, u_min)
    T_star = axis.plan(x0, target).duration
    # IPOPT occasionally reports local infeasibility from the crude straight-line guess; retry other durations.
    for T_init in (round(1.5 * T_star + 1.0), round(2.0 * T_star + 2.0), round(T_star + 0.5, 1)):
        try:
            T_ocp = _ocp_min_time(a, b, axis.u_max, axis.u_min, x0, target, T_init=T_init)
            break
        except RuntimeError:
            continue
    else:
        pytest.fail("IPOPT did not converge from any initial guess")
    capfd.readouterr()  # drop anything IPOPT printed despite print_level 0
    print(f"\nOCP T={T_ocp:.9f} T*={T_star:.9f} gap={T_ocp - T_star:.2e}")
    assert T_ocp >= T_star - 1e-6
    assert T_ocp - T_star <= 1e-3, (T_ocp, T_star)
