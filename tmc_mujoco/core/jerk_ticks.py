"""Rate-limited moves in whole control ticks, on the exact one-period map a simulator steps (:class:`.TickMap`).

A sampled law holds its input for one period h, so its inputs are a staircase ``u_0, u_1, ...`` and the rate limit
reads ``|u_{k+1} - u_k| <= R*h``. The continuous optimum (:mod:`.jerk`) is ``u(t) = clip(g(t))`` with ``g`` a
zig-zag of slopes ``+-R``: ``+s*R`` until ``tau1``, ``-s*R`` until ``tau2``, ``+s*R`` until g reaches the hold input
at T, the hold input after (s = +-1 the frame; holds at a bound are where g runs past it, the clip). The tick plan
keeps that shape and samples it at the end of every tick::

    u_k = clip(g((k+1)*h), u_min, u_max),        k = 0 .. N-1

Any samples of an R-Lipschitz function h apart differ by at most ``R*h``, and ``g(0)`` is the input held before the
plan, so every step of the staircase keeps the rate, into the plan and out of it (``T <= (N+1)*h``: the hold input
is within ``R*h`` of the last sample), and the clip keeps the bounds. The samples are affine in ``(tau1, tau2)`` as
long as no sample changes phase, and the map is affine in the inputs, so the state after N ticks is a continuous
piecewise-affine function of ``(tau1, tau2)``; landing on ``(target, 0)`` is two equations in two unknowns, solved
by Newton's method on it, which is exact (to rounding) once it stays on one piece. N is the smallest count, from a
few ticks below the continuous T*/h on, with a consistent root (``0 <= tau1 <= tau2 <= T <= (N+1)*h``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .discrete import TickMap

_NEWTON = 30


@dataclass(frozen=True)
class TickPlan:
    """Inputs for N ticks that land a map on the target at rest, within the rate and the bounds.

    Attributes:
        inputs: ``u_0 .. u_{N-1}`` [units of u], shape (N,).
        states: the map's states ``(xi_k, v_k)`` before each tick and after the last, ``xi = x - target``, shape
            (N+1, 2).
        hold: the input that keeps the axis at rest on the map (held from tick N on).
        frame: s, +1 if the zig-zag starts upward.
        tau: ``(tau1, tau2, T)`` [s] of the zig-zag.
    """

    inputs: np.ndarray
    states: np.ndarray
    hold: float
    frame: float
    tau: tuple[float, float, float]

    @property
    def ticks(self) -> int:
        return len(self.inputs)

    def scale(self, period: float) -> float:
        """The move's length scale [m]: its largest distance from the target, or velocity times ``period``."""
        return float(max(np.max(np.abs(self.states[:, 0])), np.max(np.abs(self.states[:, 1])) * period))


def _responses(tm: TickMap, n: int) -> tuple[np.ndarray, np.ndarray]:
    """The effect of one unit of input at tick k on the state after n ticks, for k = 0 .. n-1 (shape (n,) each)."""
    gp, gv = tm.input_response(1)
    m = np.arange(n - 1, -1, -1, dtype=float)  # ticks after tick k
    lam = math.log(tm.beta)
    if lam == 0.0:
        s = m
    else:
        s = np.expm1(m * lam) / math.expm1(lam)  # 1 + beta + ... + beta^(m-1), without the cancellation near 1
    return gp + tm.alpha * gv * s, gv * np.exp(m * lam)


def _samples(frame: float, rate: float, u0: float, hold: float, tau1: float, tau2: float, t: np.ndarray,
             u_min: float, u_max: float):
    """The zig-zag's clipped samples at times ``t`` and their derivatives in ``tau1``, ``tau2``; and T."""
    sr = frame * rate
    g2 = u0 + 2.0 * sr * tau1 - sr * tau2
    end = tau2 + (hold - g2) / sr
    g = np.where(t <= tau1, u0 + sr * t, np.where(t <= tau2, u0 + 2.0 * sr * tau1 - sr * t, g2 + sr * (t - tau2)))
    after = t >= end
    g = np.where(after, hold, g)
    free = (g > u_min) & (g < u_max) & ~after
    d1 = np.where(free & (t > tau1), 2.0 * sr, 0.0)
    d2 = np.where(free & (t > tau2), -2.0 * sr, 0.0)
    return np.clip(g, u_min, u_max), d1, d2, end


def _residual(tm, n, frame, rate, u0, hold, bounds, free_state, tau, resp, t):
    """The landing miss ``(x_N, v_N)`` of the zig-zag ``tau``, its Jacobian in ``tau`` on the piece, T, inputs."""
    gp, gv = resp
    u, d1, d2, end = _samples(frame, rate, u0, hold, tau[0], tau[1], t, *bounds)
    f = np.array([free_state[0] + gp @ u, free_state[1] + gv @ u])
    jac = np.array([[gp @ d1, gp @ d2], [gv @ d1, gv @ d2]])
    return f, jac, end, u


def _solve(tm, n, frame, rate, u0, hold, bounds, free_state, tau, resp):
    """Newton's method on the piecewise-affine landing residual; ``(tau1, tau2, T, inputs)`` or None.

    Where a piece has no free sample after a turn (ramps shorter than a tick: every sample there is clipped) the
    residual is flat in that turn; the step then uses the secant over one tick, which crosses to the next piece.
    """
    h = tm.period
    t = (np.arange(n) + 1.0) * h
    args = (tm, n, frame, rate, u0, hold, bounds, free_state)
    tau = np.array(tau, dtype=float)
    for _ in range(_NEWTON):
        f, jac, end, u = _residual(*args, tau, resp, t)
        det = jac[0, 0] * jac[1, 1] - jac[0, 1] * jac[1, 0]
        if not abs(det) > 1e-9 * abs(jac[0, 0] * jac[1, 1]) + 1e-300:
            cols = []
            for e in np.eye(2):
                hi = _residual(*args, tau + 0.5 * h * e, resp, t)[0]
                lo = _residual(*args, tau - 0.5 * h * e, resp, t)[0]
                cols.append((hi - lo) / h)
            jac = np.column_stack(cols)
            det = jac[0, 0] * jac[1, 1] - jac[0, 1] * jac[1, 0]
        if det == 0.0 or not math.isfinite(det):
            return None
        step = np.array([f[0] * jac[1, 1] - f[1] * jac[0, 1], f[1] * jac[0, 0] - f[0] * jac[1, 0]]) / det
        size = float(np.max(np.abs(step)))
        radius = max(4.0 * h, 0.05 * end) if math.isfinite(end) else 4.0 * h
        if size > radius:  # far from the guess the pieces mislead: at most a few ticks at a time
            step *= radius / size
        tau = tau - step
        if size <= 1e-15 * (float(np.sum(np.abs(tau))) + h):
            u, _, _, end = _samples(frame, rate, u0, hold, tau[0], tau[1], t, *bounds)
            return float(tau[0]), float(tau[1]), end, u
    return None


def _run(tm: TickMap, xi: float, v: float, inputs: np.ndarray) -> np.ndarray:
    """The map's states tick by tick under ``inputs`` (what the simulator will meet), shape (N+1, 2)."""
    out = np.empty((len(inputs) + 1, 2))
    out[0] = xi, v
    alpha, beta, gamma, delta, c1, c2 = tm.alpha, tm.beta, tm.gamma, tm.delta, tm.c1, tm.c2
    for k, u in enumerate(inputs.tolist()):
        xi, v = xi + alpha * v + gamma * u + c1, beta * v + delta * u + c2
        out[k + 1] = xi, v
    return out


def tick_plan(tm: TickMap, u_min: float, u_max: float, rate: float, x0: tuple[float, float], target: float,
              u_prev: float, guesses, n_guess: int, below: int = 8, above: int = 8,
              tol: float = 1e-9) -> TickPlan | None:
    """The rate-limited tick plan with the fewest ticks from ``n_guess - below`` to ``n_guess + above``.

    Args:
        tm: the plant's one-period map (no friction).
        u_min, u_max: the input bounds; rate: R [units of u per s].
        x0: the state at the plan's first tick ([m], [m/s]); target [m].
        u_prev: the input held before the first tick (the zig-zag starts there).
        guesses: ``(frame, tau1, tau2)`` starts for Newton's method, e.g. from the continuous plan.
        n_guess: where the count search is centred (the continuous T*/h).
        tol: the largest landing miss accepted, relative to the move's length scale (checked on the map run tick
            by tick).

    Returns:
        The plan, or None if no count in the range has a consistent root from the guesses.
    """
    xi, v = x0[0] - target, x0[1]
    hold = tm.hold_input(0.0)
    h = tm.period
    for n in range(max(1, n_guess - below), n_guess + above + 1):
        resp = _responses(tm, n)
        free_state = tm.advance(xi, v, 0.0, n)
        for frame, tau1, tau2 in guesses:
            sol = _solve(tm, n, frame, rate, min(max(u_prev, u_min), u_max), hold, (u_min, u_max), free_state,
                         (tau1, tau2), resp)
            if sol is None:
                continue
            t1, t2, end, u = sol
            slack = 1e-12 * (end + h)
            if not (-slack <= t1 <= t2 + slack and t2 <= end + slack and end <= (n + 1) * h + slack):
                continue
            plan = TickPlan(u, _run(tm, xi, v, u), hold, frame, (t1, t2, end))
            miss = max(abs(plan.states[-1, 0]), abs(plan.states[-1, 1]) * h)
            if miss <= tol * plan.scale(h):
                return plan
    return None


def dead_beat(tm: TickMap, u_min: float, u_max: float, rate: float, x0: tuple[float, float], target: float,
              u_prev: float) -> TickPlan | None:
    """The two-tick plan: the inputs ``u_0, u_1`` that take the map exactly to ``(target, 0)`` (a 2x2 solve), if they
    keep the bounds and the rate from ``u_prev`` through both into the hold input. No plan lands in fewer ticks from
    a state that one input does not stop, so where it exists it is the minimum; it is what corrects the rounding left
    at the end of a move (on an unstable axis the rest is not kept without it)."""
    xi, v = x0[0] - target, x0[1]
    hold = tm.hold_input(0.0)
    gp, gv = tm.input_response(1)
    fx, fv = tm.advance(xi, v, 0.0, 2)  # both ticks at u = 0, then the inputs' effects added
    ax, av = tm.propagate(gp, gv, 1)  # u_0's effect after two ticks; u_1's is (gp, gv)
    det = ax * gv - av * gp
    if det == 0.0:
        return None
    u0 = (-fx * gv + fv * gp) / det
    u1 = (-ax * fv + av * fx) / det
    rh = rate * tm.period
    inputs = np.array([u0, u1])
    steps = np.abs(np.diff([u_prev, u0, u1, hold]))
    if not (np.all(steps <= rh) and u_min <= min(u0, u1) and max(u0, u1) <= u_max):
        return None
    return TickPlan(inputs, _run(tm, xi, v, inputs), hold, 1.0, (0.0, 0.0, 2.0 * tm.period))


def guesses_from(plan, delay: float) -> list[tuple[float, float, float]]:
    """Newton starts from a continuous :class:`~tmc_mujoco.core.jerk.RateLimitedPlan`: its zig-zag's turns (a hold
    between opposite ramps turns at its middle) moved by ``delay`` [s], in its own frame, then in the other."""
    ramps = [(p.start, p.end, p.rate) for p in plan.phases if p.rate != 0.0]
    turns = []
    for (_, end0, r0), (start1, _, r1) in zip(ramps, ramps[1:], strict=False):
        if r0 != r1:
            turns.append(0.5 * (end0 + start1))
    if not ramps:
        return []
    frame = math.copysign(1.0, ramps[-1][2])
    turns = turns[-2:]
    tau = ([0.0] * (2 - len(turns)) + turns) if len(turns) < 2 else turns
    if len(turns) == 0:  # a single ramp to the hold: the zig-zag's turns are anywhere on it
        tau = [0.0, 0.0]
    t1, t2 = tau[0] + delay if tau[0] > 0.0 else 0.0, tau[1] + delay
    return [(frame, t1, t2), (-frame, 0.0, t2), (frame, 0.0, t2)]


__all__ = ["TickPlan", "dead_beat", "guesses_from", "tick_plan"]
