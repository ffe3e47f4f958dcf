"""References for the rate-limited planner that share no code with it: the plant integrated by the matrix exponential
of the 3-state LTI system, a linear program over piecewise-linear inputs on a grid, and Ruckig (a = 0)."""

from __future__ import annotations

import math

import numpy as np
from scipy.linalg import expm
from scipy.optimize import linprog


def _generator(a: float, b: float) -> np.ndarray:
    """``d/dt (x1, x2, u, w) = M (x1, x2, u, w)``: the plant, ``u' = w`` and a constant rate w."""
    m = np.zeros((4, 4))
    m[0, 1], m[1, 1], m[1, 2], m[2, 3] = 1.0, a, b, 1.0
    return m


def _expm(m: np.ndarray) -> np.ndarray:
    """The matrix exponential by scaling and squaring of a 24-term Taylor series (norm scaled to <= 1/2: the first
    omitted term is below 2^-25/25! ~ 2e-33). scipy's expm gives the same, but its Pade step runs on a threaded BLAS
    that takes milliseconds per 4x4 on a loaded machine; numpy's small products do not."""
    norm = float(np.max(np.sum(np.abs(m), axis=1)))
    squarings = max(0, math.ceil(math.log2(norm / 0.5))) if norm > 0.5 else 0
    x = m / 2.0**squarings
    term, out = np.eye(len(m)), np.eye(len(m))
    for k in range(1, 25):
        term = term @ x / k
        out = out + term
    for _ in range(squarings):
        out = out @ out
    return out


def integrate(a: float, b: float, x0, u0: float, rates, durations, times=()):
    """``(x1, x2, u)`` after each phase of constant input rate (and at the given times), by the matrix exponential.

    Returns:
        ``(ends, at)``: the state after each phase, shape (phases, 3), and at each of ``times``, shape (len, 3).
    """
    m = _generator(a, b)
    z = np.array([x0[0], x0[1], u0, 0.0])
    t0, ends, at = 0.0, [], {}
    order = sorted(range(len(times)), key=lambda i: times[i])
    k = 0
    for w, d in zip(rates, durations, strict=True):
        z[3] = w
        while k < len(order) and times[order[k]] < t0 + d:
            at[order[k]] = (_expm(m * (times[order[k]] - t0)) @ z)[:3]
            k += 1
        z = _expm(m * d) @ z
        t0 += d
        ends.append(z[:3].copy())
    for i in order[k:]:
        at[i] = z[:3]
    return np.array(ends), np.array([at[i] for i in range(len(times))]).reshape(len(times), 3)


def lp_feasible(a, b, u_min, u_max, rate, x0, u0, target, h, n, v_max=math.inf) -> bool:
    """Whether an input linear between the nodes ``k*h`` (``u_0 = u0``, ``u_n = 0``, ``|u_{k+1} - u_k| <= R*h``,
    ``u_k`` within the bounds, ``|x2| <= v_max`` at the nodes) reaches ``(target, 0)`` after ``n`` steps.

    The one-step map of a first-order-hold input is exact (the exponential of the augmented system), so the LP's
    inputs are a subset of the admissible ones (up to the cap between nodes, a relaxation of O(h^2)): its minimum
    feasible n*h can only be at or above the continuous optimum.
    """
    e = expm(_generator(a, b) * h)
    phi, g_u, g_r = e[:2, :2], e[:2, 2], e[:2, 3]
    n_u = n + 1
    coef = np.zeros((2, n_u))
    x = np.array([x0[0] - target, x0[1]], dtype=float)
    vel_rows, vel_off = [], []
    for k in range(n):
        coef = phi @ coef
        x = phi @ x
        coef[:, k] += g_u - g_r / h
        coef[:, k + 1] += g_r / h
        vel_rows.append(coef[1].copy())
        vel_off.append(x[1])
    a_eq = np.vstack([coef, np.eye(1, n_u, 0), np.eye(1, n_u, n)])
    b_eq = np.concatenate([-x, [u0, 0.0]])
    d = np.zeros((n, n_u))
    d[np.arange(n), np.arange(n)] = -1.0
    d[np.arange(n), np.arange(n) + 1] = 1.0
    a_ub, b_ub = [d, -d], [np.full(n, rate * h), np.full(n, rate * h)]
    if math.isfinite(v_max):
        vr, vo = np.array(vel_rows), np.array(vel_off)
        a_ub += [vr, -vr]
        b_ub += [v_max - vo, v_max + vo]
    res = linprog(np.zeros(n_u), A_ub=np.vstack(a_ub), b_ub=np.concatenate(b_ub), A_eq=a_eq, b_eq=b_eq,
                  bounds=[(u_min, u_max)] * n_u, method="highs")
    return res.status == 0


def lp_min_steps(a, b, u_min, u_max, rate, x0, u0, target, h, n_from, n_to, v_max=math.inf):
    """The least n in ``[n_from, n_to]`` the LP finds feasible, or None."""
    for n in range(n_from, n_to + 1):
        if lp_feasible(a, b, u_min, u_max, rate, x0, u0, target, h, n, v_max):
            return n
    return None


def ruckig_trajectory(x1, x2, acc0, acc_max, acc_min, jerk, v_max=math.inf):
    """Ruckig's jerk-limited trajectory of one DoF to rest at 0 (its velocity limit 1e9 for no cap)."""
    from ruckig import InputParameter, Result, Ruckig, Trajectory

    inp = InputParameter(1)
    inp.current_position, inp.current_velocity, inp.current_acceleration = [x1], [x2], [acc0]
    inp.target_position, inp.target_velocity, inp.target_acceleration = [0.0], [0.0], [0.0]
    inp.max_velocity = [v_max if math.isfinite(v_max) else 1e9]
    inp.max_acceleration, inp.min_acceleration, inp.max_jerk = [acc_max], [acc_min], [jerk]
    traj = Trajectory(1)
    result = Ruckig(1).calculate(inp, traj)
    assert result in (Result.Working, Result.Finished), result
    return traj


def ruckig_peak_speed(traj, samples: int = 2001) -> float:
    return max(abs(traj.at_time(t)[1][0]) for t in np.linspace(0.0, traj.duration, samples))
