"""The bound scale that slows one axis to T_sync: the lambda in (0, 1) with ``T*(lambda) = T_sync`` on
``axis.scaled(bound_scale=lambda)`` (see :mod:`.sync` for why it exists and is unique).

Every T*(lambda) is evaluated on the planner's scalar solvers directly, on accelerations rounded as the scaled
model's are (no model or plan objects per evaluation): :func:`.planner.solve_one` without a cap and friction,
:func:`.limits.pieces` with them, whose durations add up, in order, to the scaled model's ``plan().duration``.
The root is found by one safeguarded Newton iteration on ``log(lambda - c)`` (``c``: the scale at which the weaker
bound equals the friction, 0 without) with T*'s analytic sensitivity as the slope, started where a plan of two arcs
takes exactly T_sync (:func:`two_arc_scale`, itself one Newton iteration on the final arc's duration); where that
does not meet T_sync to :data:`REL_TOL`, by a bracketed Illinois (modified regula falsi) iteration on
``log T*(e^s)`` against ``s = log(lambda)`` (a straight line of slope -1/2 for the double integrator, so nearly
linear in general), with bisection steps where the bracket holds an infeasible end. Every evaluated pair is
checked to be monotone.
"""

from __future__ import annotations

import math

from ..errors import SyncError
from . import arcs, limits, planner, roots
from .axis import AxisModel
from .checks import T_MAX, T_MAX_SQ

# The scaled plans end at T_sync to this relative tolerance (the planner's own accuracy); checked on every plan.
REL_TOL = 1e-10
_EPS = roots.EPS
_MAX_ITER = 200
# T*(lambda) may rise by this much (relative) between two evaluated scales before it counts as non-monotone:
# rounding of the planner near an unstable axis's band edge, never a real increase.
_MONOTONE_SLACK = 1e-9
# log(lambda) is not searched below this (lambda ~ 1e-300): a move that small is at its target to rounding.
_LOG_LAMBDA_FLOOR = -690.0


def lambda_min(axis: AxisModel, v: float) -> float:
    """Smallest scale (exclusive) whose bounds still move the axis against its friction and whose feasible band
    still contains velocity ``v``; 0 for a frictionless axis with a <= 0.

    Friction is a force: it is not scaled, so the braking branch of v's sign has ``lambda*A -+ F`` and the band
    edge ``1 + a*v/(lambda*A - F*sgn(v)) = 0`` moves with it.
    """
    # (1 + 2^-20): just above, |b*u| - F cancels to a few digits and the plan with it (its first arc's time)
    lam = axis.coulomb / min(axis.u_max, -axis.u_min) * (1.0 + 2.0**-20) if axis.coulomb else 0.0
    if axis.a <= 0.0 or v == 0.0:
        return lam
    acc = axis.acc_pos if v < 0.0 else axis.acc_neg
    if not axis.coulomb:
        return -axis.a * v / acc  # band edge -lambda*acc/a == v
    return max(lam, (-axis.a * v + math.copysign(axis.friction_acc, v)) / acc)


def _relative(x: float, target: float) -> tuple[float, float]:
    """``x - target`` and its rounding error, as :meth:`AxisModel.plan` takes them (x itself, with its sign of
    zero, for target 0)."""
    return arcs.two_sum(x, -target) if target != 0.0 or x == 0.0 else (x, 0.0)


def _scaled_limits(axis: AxisModel, lam: float) -> limits.LimitAxis:
    """The piece planner's view of ``axis.scaled(bound_scale=lam)``, rounded as that model's."""
    u_max, u_min = axis.u_max * lam, axis.u_min * lam
    hi, lo = axis.b * u_max, axis.b * u_min
    u_pos, u_neg = (u_max, u_min) if axis.b > 0 else (u_min, u_max)
    return limits.LimitAxis(axis.a, max(hi, lo), min(hi, lo), u_pos, u_neg, axis.friction_acc, axis.v_max)


def limited_plan(axis: AxisModel, xi: float, xi_lo: float, v: float, lam: float):
    """``(scaled limit axis, pieces, T*)`` of the plan on ``axis.scaled(bound_scale=lam)`` from ``(xi, v)``
    relative to the target, for an axis with a cap or friction; None where that model plans nothing: its inputs
    do not overcome the friction, v is outside its band, or T* is not representable (where ``plan()`` refuses)."""
    if axis.coulomb and not lam > lambda_min(axis, 0.0):
        return None  # the scaled bounds no longer overcome the friction: the axis does not move
    ax = _scaled_limits(axis, lam)
    if not planner.in_band(ax.a, ax.acc_pos + ax.fric, ax.acc_neg - ax.fric, v):
        return None
    axi, low = abs(xi), min(ax.acc_pos, -ax.acc_neg)
    if not (axi / low <= T_MAX_SQ and abs(v) / low <= T_MAX and abs(ax.a) * axi / low <= T_MAX):
        return None
    try:
        raw = limits.pieces(ax, xi, v, xi_lo)
    except (ValueError, ArithmeticError):  # the edge of the band to rounding: nothing reaches the target from here
        return None
    t = 0.0
    for p in raw:  # in order, as the plan adds them up
        t += p[0]
    if not (0.0 <= t <= T_MAX and (not raw or math.isfinite(raw[-1][3]))):
        return None
    return ax, raw, t


def duration(axis: AxisModel, x0, target: float, lam: float) -> float:
    """T* [s] on the model with bounds scaled by ``lam``; inf where that model plans nothing from x0 (its
    ``plan().duration`` otherwise)."""
    x, v = x0
    if axis.limited:
        found = limited_plan(axis, *_relative(x, target), v, lam)
        return math.inf if found is None else found[2]
    m = axis.scaled(bound_scale=lam)
    if not planner.in_band(m.a, *m.braking_accelerations, v):
        return math.inf
    try:
        t = m.plan(x0, target).duration
    except (ValueError, ArithmeticError):  # the edge of the band to rounding: nothing reaches the target from here
        return math.inf
    return t if t >= 0.0 else math.inf


def scale_for(axis: AxisModel, x0, target: float, t_sync: float, own: float, name: str,
              lam0: float | None = None) -> float:
    """The bound scale lambda in (0, 1) with ``T*(lambda) == t_sync``, for ``own < t_sync`` (the axis's own T*),
    ``x0`` a pair of floats; ``lam0``: a start for the Newton iteration (a closed form's, or None: then the
    two-arc scale's, :func:`two_arc_scale`, where there is one)."""
    if lam0 is None:
        lam0 = two_arc_scale(axis, x0, target, t_sync)
    lam = _newton_scale(axis, x0, target, t_sync, own, name, lam0)
    return lam if lam is not None else _illinois_scale(axis, x0, target, t_sync, own, name)


def two_arc_scale(axis: AxisModel, x0, target: float, t_sync: float) -> float | None:
    """The scale at which a plan of two arcs straight to the target (no braking first, no cruise) takes exactly
    ``t_sync``: one safeguarded Newton iteration on the final arc's duration t2, lambda eliminated; None where that
    plan does not exist (moving away, no sign change, lambda outside (0, 1)). A start for :func:`_newton_scale`,
    which checks it on the planner.

    With ``t1 = t_sync - t2``, the input accelerations ``P1``, ``P2`` (scaled by lambda) and the friction ``F``
    against the motion (direction ``sigma``), both end conditions are affine in lambda,
    ``lambda*alpha + beta = 0``: the velocity ``v*e^(a t1) + A1*t1*phi1(a t1) + A2*t2*phi1(-a t2) = 0`` and the
    position ``xi + v*t1*phi1(a t1) + A1*t1^2*phi2(a t1) - A2*t2^2*phi2(-a t2) = 0``, ``A = lambda*P - sigma*F``;
    eliminating lambda leaves ``R(t2) = alpha_v*beta_x - alpha_x*beta_v = 0``.
    """
    x, v = x0
    xi = x - target
    sigma = -1.0 if xi > 0.0 else 1.0
    if xi == 0.0 or sigma * v < 0.0:
        return None
    p1, p2 = (axis.acc_pos, axis.acc_neg) if sigma > 0.0 else (axis.acc_neg, axis.acc_pos)
    a, fs, big_t = axis.a, sigma * axis.friction_acc, t_sync

    def terms(t2: float):
        t1 = big_t - t2
        e1, e2 = math.exp(a * t1), math.exp(-a * t2)
        g1, g2 = t1 * arcs.phi1_f(a * t1), t2 * arcs.phi1_f(-a * t2)  # integrals of e^(a t), e^(-a t)
        h1, h2 = t1 * t1 * arcs.phi2_f(a * t1), t2 * t2 * arcs.phi2_f(-a * t2)
        al_v, be_v = p1 * g1 + p2 * g2, v * e1 - fs * (g1 + g2)
        al_x, be_x = p1 * h1 - p2 * h2, xi + v * g1 - fs * (h1 - h2)
        d_al_v, d_be_v = -p1 * e1 + p2 * e2, -a * v * e1 - fs * (e2 - e1)
        d_al_x, d_be_x = -p1 * g1 - p2 * g2, -v * e1 + fs * (g1 + g2)
        r = al_v * be_x - al_x * be_v
        dr = d_al_v * be_x + al_v * d_be_x - d_al_x * be_v - al_x * d_be_v
        return r, dr, (al_v, be_v, al_x, be_x)

    r_lo, r_hi = terms(0.0)[0], terms(big_t)[0]
    if not r_lo * r_hi < 0.0:
        return None
    sign = 1.0 if r_hi > 0.0 else -1.0  # newton_f wants an increasing function

    def fun(t2: float) -> tuple[float, float]:
        r, dr, _ = terms(t2)
        return sign * r, sign * dr

    t2 = roots.newton_f(fun, big_t * p1 / (p1 - p2), 0.0, big_t)  # from the double integrator's ratio from rest
    al_v, be_v, al_x, be_x = terms(t2)[2]
    lam = -be_v / al_v if abs(al_v) * big_t >= abs(al_x) else -be_x / al_x  # the better conditioned of the two
    return lam if 0.0 < lam < 1.0 else None


def _illinois_scale(axis: AxisModel, x0, target: float, t_sync: float, own: float, name: str) -> float:
    """:func:`scale_for` by the bracketed iteration: the root of the decreasing ``g(s) = log T*(e^s) - log t_sync``
    on ``s = log(lambda) <= 0``, bracket ``[s_lo, s_hi]`` with ``g(s_lo) > 0`` (possibly +inf: infeasible) and
    ``g(s_hi) <= 0``; Illinois steps, bisection where an end is infinite or a step would not shrink the bracket
    enough."""
    log_ts = math.log(t_sync)
    evals: list[tuple[float, float]] = []

    def g(s: float) -> float:
        t = duration(axis, x0, target, math.exp(s))
        evals.append((s, t))
        return math.log(t) - log_ts if t > 0.0 else -math.inf

    s_hi, g_hi = 0.0, math.log(own) - log_ts
    # Double-integrator guess T ~ lambda^(-1/2), kept above the band edge of an unstable axis.
    s_guess = 2.0 * g_hi
    lam_min = lambda_min(axis, x0[1])
    if lam_min > 0.0:
        s_guess = max(s_guess, 0.5 * (math.log(lam_min)))  # the midpoint (in log) between lambda_min and 1
    step = max(1.0, -s_guess)
    s = s_guess
    while True:
        gs = g(s)
        if gs > 0.0:
            s_lo, g_lo = s, gs
            break
        s_hi, g_hi = s, gs
        s -= step
        step *= 2.0
        if s < _LOG_LAMBDA_FLOOR:
            raise SyncError(f"axis {name}: no bound scale >= 1e-300 slows it to T_sync = {t_sync!r} s")

    # g(s_hi) == 0 only if the search above met t_sync exactly: that scale is the answer.
    if g_hi != 0.0:
        _, converged = roots.illinois_f(
            g, s_lo, g_lo, s_hi, g_hi, xtol=4.0 * _EPS, rtol=4.0 * _EPS, ftol=2.0 * _EPS, max_iter=_MAX_ITER
        )
        if not converged:  # pragma: no cover - the bracket halves at least every other step
            raise SyncError(f"axis {name}: the bound-scale iteration did not converge for T_sync = {t_sync!r} s")

    check_monotone(evals, name)
    # The evaluated point whose duration is closest to t_sync.
    s_best, _ = min((e for e in evals if math.isfinite(e[1])), key=lambda e: abs(e[1] - t_sync))
    return math.exp(s_best)


def _newton_scale(axis: AxisModel, x0, target: float, t_sync: float, own: float, name: str,
                  lam0: float | None = None) -> float | None:
    """The bound scale of :func:`scale_for` by safeguarded Newton on ``f(mu) = log t_sync - log T*(c + e^mu)``
    (``mu = log(lambda - c)``, see below), from ``lam0`` (default: the double integrator's law with friction,
    ``T*^2 * (lambda*A - F)`` constant); None where it does not meet t_sync to :data:`REL_TOL` (the bracketed
    iteration then takes over).

    The slope is T*'s own sensitivity. Without a cap and friction, from the costate (``dT*/dlambda = integral of
    p2*b*u``, with ``p2 = (1 - e^(-a(t - t1)))/(a v_s)`` and the two invariants of the arcs)::

        d log T* / d log lambda = (xi + v*t1*phi1(a*t1)) / (T* v_s)

    with ``xi = x0 - target``, ``t1`` the first arc's duration and ``v_s`` the switch velocity: -1/2 for the
    double integrator from rest. With a cap or friction, the pieces' own (:func:`.limits.scale_slope`).
    """
    v = x0[1]
    log_ts = math.log(t_sync)
    evals: list[tuple[float, float]] = []  # (mu, T*)
    duration_and_slope = (_limited_slope if axis.limited else _two_arc_slope)(axis, x0, target)
    # The iteration runs on mu = log(lambda - c), c the scale at which the weaker bound equals the friction (0
    # without): from rest T* grows like (lambda*A - F)^(-1/2) there, so log T* is nearly linear in mu.
    c = axis.coulomb / min(axis.u_max, -axis.u_min)

    def fun(mu: float) -> tuple[float, float]:
        shift = math.exp(mu)
        lam = c + shift
        t, slope = duration_and_slope(lam)
        evals.append((mu, t))
        if not (math.isfinite(t) and t > 0.0):
            return -math.inf, math.nan
        f = log_ts - math.log(t)
        if abs(f) <= 2.0 * _EPS:  # T* = t_sync to rounding: newton_f stops on an exact 0
            return 0.0, 1.0
        return f, slope() * (shift / lam)

    lam_min = lambda_min(axis, v)
    mu_lo = math.log(lam_min - c) if lam_min > 0.0 else _LOG_LAMBDA_FLOOR
    mu_hi = math.log(1.0 - c)
    # the double integrator's law (T*^2 * (lambda*A - F) constant), kept above the band edge of an unstable axis
    mu0 = max(mu_hi + 2.0 * (math.log(own) - log_ts), 0.5 * (mu_lo + mu_hi) if lam_min > 0.0 else mu_lo)
    if lam0 is not None and lam_min < lam0 < 1.0:
        mu0 = math.log(lam0 - c)
    done = {"n": 0}
    need = 2 if axis.limited else 1

    def stop(mu_old, mu_new, lo, hi) -> bool:
        done["n"] += abs(mu_new - mu_old) <= 4.0 * _EPS * max(1.0, abs(mu_new))
        if len(evals) == 8 and axis.coulomb and lam_min > 0.0 and fun(mu_lo + 2.0**-30)[0] > 0.0:
            return True  # friction bounds the slow-down: still short of t_sync next to the lowest scale, no root
        return done["n"] >= need or hi - lo <= 4.0 * _EPS * max(1.0, abs(hi))

    roots.newton_f(fun, mu0, mu_lo, mu_hi, stop=stop, max_iter=60)
    finite = [e for e in evals if math.isfinite(e[1])]
    if not finite:
        return None
    check_monotone([(math.log(c + math.exp(mu)), t) for mu, t in evals], name)
    mu_best, t_best = min(finite, key=lambda e: abs(e[1] - t_sync))
    if abs(t_best - t_sync) > REL_TOL * t_sync:
        return None
    return c + math.exp(mu_best)


def _two_arc_slope(axis: AxisModel, x0, target: float):
    """``lam -> (T*, slope)`` of an axis without cap or friction, on the planner's scalar solver; the slope (a
    callable) is ``d f/d log(lambda) = -d log T*/d log(lambda)``, inf T* where the scaled band excludes v."""
    x, v = x0
    a, b = axis.a, axis.b
    xi, xi_lo = arcs.two_sum(x, -target)

    def duration_and_slope(lam: float):
        hi, lo = b * (axis.u_max * lam), b * (axis.u_min * lam)  # as AxisModel.scaled rounds them
        p_acc, n_acc = max(hi, lo), min(hi, lo)
        if not planner.in_band(a, p_acc, n_acc, v):
            return math.inf, None
        t1, t2, acc1, _ = planner.solve_one(a, p_acc, n_acc, xi, v, xi_lo)
        t = t1 + t2

        def slope() -> float:
            v_s = math.exp(a * t1) * v + acc1 * t1 * arcs.phi1_f(a * t1)
            return -(xi + v * t1 * arcs.phi1_f(a * t1)) / (t * v_s)

        return t, slope

    return duration_and_slope


def _limited_slope(axis: AxisModel, x0, target: float):
    """:func:`_two_arc_slope` for an axis with a cap or friction, on the piece planner (:func:`limited_plan`)."""
    xi, xi_lo = _relative(x0[0], target)
    v = x0[1]

    def duration_and_slope(lam: float):
        found = limited_plan(axis, xi, xi_lo, v, lam)
        if found is None:
            return math.inf, None
        ax, raw, t = found
        return t, lambda: -limits.scale_slope(ax, raw) / t

    return duration_and_slope


def check_monotone(evals: list[tuple[float, float]], name: str) -> None:
    """T*(lambda) must not increase with lambda (to rounding); anything else means a planner fault."""
    pts = sorted(evals)
    for (s0, t0), (s1, t1) in zip(pts, pts[1:], strict=False):
        if math.isfinite(t0) and t1 > t0 * (1.0 + _MONOTONE_SLACK):
            raise SyncError(
                f"axis {name}: T*(lambda) is not monotone: T*({math.exp(s0)!r}) = {t0!r} s < "
                f"T*({math.exp(s1)!r}) = {t1!r} s"
            )


__all__ = ["REL_TOL", "check_monotone", "duration", "lambda_min", "limited_plan", "scale_for", "two_arc_scale"]
