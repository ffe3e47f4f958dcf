"""Peers as reference rows: Ruckig's second-order planner on undamped axes, and a CasADi free-final-time OCP.

Ruckig (optional, in the ``bench`` extra) plans a double integrator with ``max_jerk = inf`` (second order),
``max_velocity = inf`` and ``min_acceleration`` for asymmetric bounds: on an undamped axis (a = 0) its duration is
our T*, and with several DoFs its time synchronization is our :func:`~tmc_mujoco.core.sync.plan_synchronized`'s
``t_sync``. Both are timed on the same cases, interleaved, each call including its own input validation and result
object.
"""

from __future__ import annotations

import math

import numpy as np

from ...core.axis import AxisModel
from .planning import axes_of, gantry, random_states
from .timing import Spread, clock, interleaved, ratio

__all__ = ["bench_casadi", "bench_ruckig", "ruckig_available", "ruckig_duration", "undamped_cases"]

# States within this distance of the switching curve (relative to the move's scale) are left out of the duration
# comparison: there an O(ulp) change of the state moves T* by O(sqrt(ulp)), in either planner.
_OFF_CURVE = 1e-6


def ruckig_available() -> bool:
    try:
        import ruckig  # noqa: F401
    except ImportError:
        return False
    return True


def _ruckig_problem(acc_pos, acc_neg, x0s, targets):
    """(planner, input, trajectory) of Ruckig for n DoFs, second order (no jerk or velocity limit)."""
    from ruckig import InputParameter, Ruckig, Trajectory

    n = len(x0s)
    otg, inp, traj = Ruckig(n), InputParameter(n), Trajectory(n)
    inp.current_position = [float(x) for x, _ in x0s]
    inp.current_velocity = [float(v) for _, v in x0s]
    inp.current_acceleration = [0.0] * n
    inp.target_position = [float(t) for t in targets]
    inp.target_velocity = [0.0] * n
    inp.target_acceleration = [0.0] * n
    inp.max_velocity = [math.inf] * n
    inp.max_acceleration = [float(a) for a in acc_pos]
    inp.min_acceleration = [float(a) for a in acc_neg]
    inp.max_jerk = [math.inf] * n
    return otg, inp, traj


def ruckig_duration(axes: list[AxisModel], x0s, targets) -> float:
    """Ruckig's (time-synchronized) duration [s] from states ``x0s`` [(m, m/s)] to ``targets`` [m] at rest, on
    undamped ``axes`` (their accelerations are its limits).

    Raises:
        RuntimeError: Ruckig does not report a working result.
    """
    from ruckig import Result

    otg, inp, traj = _ruckig_problem([a.acc_pos for a in axes], [a.acc_neg for a in axes], x0s, targets)
    result = otg.calculate(inp, traj)
    if result != Result.Working:
        raise RuntimeError(f"ruckig: {result}")
    return float(traj.duration)


def undamped_cases(n: int, rng) -> list[tuple[AxisModel, tuple[float, float]]]:
    """``n`` random undamped axes (gain of either sign, asymmetric bounds) with a state each, off the switching
    curve (see ``_OFF_CURVE``); the target is 0."""
    out = []
    while len(out) < n:
        b = float(rng.uniform(0.5, 3.0)) * (1.0 if rng.random() < 0.8 else -1.0)
        axis = AxisModel(0.0, b, float(rng.uniform(0.5, 3.0)), -float(rng.uniform(0.5, 3.0)))
        x, v = float(rng.uniform(-2.0, 2.0)), float(rng.uniform(-2.0, 2.0))
        scale = abs(x) + v * v / min(axis.acc_pos, -axis.acc_neg)
        if abs(float(axis.switching_function(x, v))) > _OFF_CURVE * scale:
            out.append((axis, (x, v)))
    return out


def bench_ruckig(n_cases: int, rng, repeats: int) -> dict | None:
    """Ruckig against ``plan()`` (1 DoF) and ``plan_synchronized()`` (3 DoFs) on the same undamped cases; None
    without Ruckig.

    Returns:
        ``cases``, ``worst_rel_1dof`` and ``worst_rel_3dof`` (the largest ``|T_ruckig - T_ours| / T_ours``),
        ``ruckig_1dof_us``, ``plan_us``, ``ruckig_3dof_us``, ``sync_us`` (:class:`Spread` [µs per call]) and
        ``ratio_1dof``, ``ratio_3dof`` (ours over Ruckig's, :class:`Spread`).
    """
    if not ruckig_available():
        return None
    from ...core.sync import plan_synchronized

    cases = undamped_cases(n_cases, rng)
    triples = [cases[i:i + 3] for i in range(0, len(cases) - 2, 3)]
    worst1 = max(abs(ruckig_duration([ax], [x0], [0.0]) - ax.plan(x0).duration) / ax.plan(x0).duration
                 for ax, x0 in cases)
    worst3 = 0.0
    for tri in triples:
        axes, x0s = [ax for ax, _ in tri], [x0 for _, x0 in tri]
        ours = plan_synchronized(axes, x0s, [0.0] * 3).t_sync
        worst3 = max(worst3, abs(ruckig_duration(axes, x0s, [0.0] * 3) - ours) / ours)
    one = [_ruckig_problem([ax.acc_pos], [ax.acc_neg], [x0], [0.0]) for ax, x0 in cases]
    three = [_ruckig_problem([a.acc_pos for a, _ in tri], [a.acc_neg for a, _ in tri], [x for _, x in tri], [0.0] * 3)
             for tri in triples]
    sync_args = [([a for a, _ in tri], [x for _, x in tri], [0.0] * 3) for tri in triples]
    plan_args = [(ax.plan, x0) for ax, x0 in cases]

    def per_call(calls, run):
        def once():
            t0 = clock()
            run(calls)
            return (clock() - t0) / len(calls)
        return once

    t = interleaved({
        "ruckig_1dof": per_call(one, lambda cs: [otg.calculate(inp, traj) for otg, inp, traj in cs]),
        "plan": per_call(plan_args, lambda cs: [plan(x0) for plan, x0 in cs]),
        "ruckig_3dof": per_call(three, lambda cs: [otg.calculate(inp, traj) for otg, inp, traj in cs]),
        "sync": per_call(sync_args, lambda cs: [plan_synchronized(*a) for a in cs]),
    }, repeats)
    return {"cases": len(cases), "triples": len(triples), "worst_rel_1dof": worst1, "worst_rel_3dof": worst3,
            "ruckig_1dof_us": Spread.of(t["ruckig_1dof"]).scaled(1e6), "plan_us": Spread.of(t["plan"]).scaled(1e6),
            "ruckig_3dof_us": Spread.of(t["ruckig_3dof"]).scaled(1e6), "sync_us": Spread.of(t["sync"]).scaled(1e6),
            "ratio_1dof": ratio(t["plan"], t["ruckig_1dof"]), "ratio_3dof": ratio(t["sync"], t["ruckig_3dof"])}


# --- CasADi free-final-time OCP -------------------------------------------------------------------------------------
def _ocp_solver(n: int):
    import casadi as ca

    x = ca.SX.sym("x", 2)
    acc = ca.SX.sym("acc")
    a = ca.SX.sym("a")
    f = ca.Function("f", [x, acc, a], [ca.vertcat(x[1], a * x[1] + acc)])
    X = ca.SX.sym("X", 2, n + 1)
    U = ca.SX.sym("U", n)
    T = ca.SX.sym("T")
    P = ca.SX.sym("P", 3)  # a, x0[0] - target, x0[1]
    h = T / n
    g = [X[:, 0] - P[1:3]]
    for k in range(n):
        xk, uk = X[:, k], U[k]
        k1 = f(xk, uk, P[0])
        k2 = f(xk + h / 2 * k1, uk, P[0])
        k3 = f(xk + h / 2 * k2, uk, P[0])
        k4 = f(xk + h * k3, uk, P[0])
        g.append(X[:, k + 1] - (xk + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)))
    g.append(X[:, n])
    nlp = {"x": ca.vertcat(ca.vec(X), U, T), "f": T, "g": ca.vertcat(*g), "p": P}
    opts = {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes", "ipopt.tol": 1e-10,
            "ipopt.max_iter": 3000}
    return ca.nlpsol("ocp", "ipopt", nlp, opts), int(nlp["g"].shape[0])


def _hermite_guess(axis: AxisModel, x1: float, x2: float, t: float, n: int) -> np.ndarray:
    s = np.linspace(0.0, 1.0, n + 1)
    pos = (2 * s**3 - 3 * s**2 + 1) * x1 + (s**3 - 2 * s**2 + s) * t * x2
    vel = ((6 * s**2 - 6 * s) * x1 + (3 * s**2 - 4 * s + 1) * t * x2) / t
    acc = ((12 * s - 6) * x1 + (6 * s - 4) * t * x2) / t**2
    u = np.clip(acc[:-1] - axis.a * vel[:-1], axis.acc_neg, axis.acc_pos)
    return np.concatenate([np.vstack([pos, vel]).ravel(order="F"), u, [t]])


def bench_casadi(n_cases: int, rng, n: int = 200, tol: float = 1e-6) -> dict | None:
    """Free-final-time OCP vs ``plan()`` on random feasible cases; None without casadi.

    The OCP has the axis's velocity cap as a state bound; axes with dry friction are left out (its sign term is not
    smooth, so IPOPT's answer would not be a reference).
    """
    try:
        import casadi  # noqa: F401
    except ImportError:
        return None
    _, _, ids = gantry()
    axes = [ax for ax in axes_of(ids) if ax[1].coulomb == 0.0]
    solver, n_g = _ocp_solver(n)
    gaps, t_theirs, t_ours, failed = [], 0.0, 0.0, 0
    for i in range(n_cases):
        _, axis, ps, vs = axes[i % len(axes)]
        x1, x2 = random_states(axis, 1, rng, ps, vs)
        v_cap = axis.v_max
        v_lo, v_hi = max(axis.velocity_bounds[0], -v_cap), min(axis.velocity_bounds[1], v_cap)
        x1, x2 = float(x1[0]), float(min(max(x2[0], 0.75 * v_lo), 0.75 * v_hi))
        reps = 200
        t0 = clock()
        for _ in range(reps):
            ours = axis.plan((x1, x2)).duration
        t_ours += (clock() - t0) / reps
        # A generic initial guess, not our answer: a double-integrator time estimate and the cubic Hermite path
        # between the boundary states over that time (consistent positions, velocities and clipped inputs).
        acc = min(axis.acc_pos, -axis.acc_neg)
        t_est = abs(x2) / acc + 2.0 * math.sqrt((abs(x1) + x2 * x2 / (2.0 * acc)) / acc)
        # States are (position, velocity) pairs, column after column: the velocity entries carry the cap.
        lbx = np.concatenate([np.tile([-np.inf, -v_cap], n + 1), np.full(n, axis.acc_neg), [1e-3]])
        ubx = np.concatenate([np.tile([np.inf, v_cap], n + 1), np.full(n, axis.acc_pos), [1e3]])
        t0 = clock()
        for attempt in range(3):  # a larger time guess if IPOPT reports (local) infeasibility
            w0 = _hermite_guess(axis, x1, x2, 1.5 * t_est * 2.0**attempt, n)
            sol = solver(x0=w0, p=[axis.a, x1, x2], lbx=lbx, ubx=ubx, lbg=np.zeros(n_g), ubg=np.zeros(n_g))
            if solver.stats()["success"]:
                break
        t_theirs += clock() - t0
        if not solver.stats()["success"]:
            failed += 1
            continue
        gaps.append(float(sol["x"][-1]) - ours)
    if not gaps:
        return {"cases": 0, "failed": failed, "worst_gap": None, "mean_gap": None, "speed_ratio": None}
    return {"cases": len(gaps), "failed": failed, "worst_gap": min(gaps), "mean_gap": float(np.mean(gaps)),
            "max_gap": max(gaps), "ours_le_theirs": bool(min(gaps) >= -tol), "speed_ratio": t_theirs / t_ours,
            "their_solve_ms": t_theirs / n_cases * 1e3, "our_plan_us": t_ours / n_cases * 1e6}
