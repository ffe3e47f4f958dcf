"""The axes the path law plans on: each axis's one-tick map as a continuous axis (:func:`map_frame`,
:func:`map_models`), an axis as it slides along a segment with its dry friction in its bounds
(:func:`sliding_models`), and the path planned on those (:func:`sliding_path`)."""

from __future__ import annotations

import math
from collections.abc import Sequence

from ..core.arcs import phi1_f, phi2_f
from ..core.axis import AxisModel
from ..core.discrete import TickMap
from ..core.line import plan_line
from ..core.path import PathPlan, plan_path


def map_frame(tm: TickMap) -> tuple[float, float]:
    """(lead L [s], kappa) of an axis's one-tick map: in the coordinates ``z = x - L*v``, ``V = kappa*v`` the map is
    exactly the zero-order hold of a continuous axis (``z' = V``, ``V' = a'*V + kappa*b'*u``, a' and b' the map's
    effective drift and gain). A line planned for those axes is therefore one the map can follow tick by tick on its
    bounds; the plant's positions are then ahead of it by ``L*v``, along the line where every axis's L/kappa agree.
    (0, 1) for the exact zero-order hold and, to O(h^5), RK4; about (h/2, 1) for MuJoCo's Euler family, which
    moves the position with the new velocity: a line planned on the continuous axes asks it for no input on the
    first tick and twice the bound on the second, and more than the bound when braking.

    The two follow from matching ``z+ - z`` with the hold's ``h*phi1*V + h^2*phi2*kappa*b'*u``: ``alpha + L*(1 -
    beta) = kappa*h*phi1`` and ``gamma - L*delta = kappa*h*delta*phi2/phi1`` (phi of log(beta)); the constant terms
    c1, c2 (rounding of a hold) are left to the deadbeat.
    """
    h, lam = tm.period, math.log(tm.beta)
    p1, p2 = phi1_f(lam), phi2_f(lam)
    kappa = (tm.alpha + tm.gamma / tm.delta * (1.0 - tm.beta)) / (h * (p1 - lam * p2))
    return tm.gamma / tm.delta - kappa * h * p2 / p1, kappa


def map_models(models: Sequence[AxisModel], maps: Sequence[TickMap]) -> list[AxisModel]:
    """The axes a line is planned on for a controller stepping ``maps``: each map's continuous twin in the plan's
    coordinates (:func:`map_frame`), with the model's bounds, friction, and its velocity cap on ``V = kappa*v``."""
    out = []
    for m, tm in zip(models, maps, strict=True):
        _, kappa = map_frame(tm)
        gain = kappa * tm.delta / (tm.period * phi1_f(math.log(tm.beta)))
        out.append(AxisModel(tm.effective_drift, gain, m.u_max, m.u_min, v_max=kappa * m.v_max, coulomb=m.coulomb))
    return out


def sliding_models(models: Sequence[AxisModel], direction: Sequence[float]) -> list[AxisModel]:
    """Each axis as it slides along ``direction``: its dry friction, an input offset of the motion's sign
    (``-|b|*coulomb*sgn(v)`` is ``b*(u - sgn(b)*coulomb*sgn(v))``), moved into its bounds. Along one segment the
    motion's sign does not change, so planning these frictionless models gives the same accelerations as planning
    the frictional ones, and the plan's inputs are then the drive's own (the offset included), which the path law
    applies tick by tick. Axes without friction, or not moving, are returned as they are."""
    out = []
    for m, di in zip(models, direction, strict=True):
        if m.coulomb == 0.0 or di == 0.0:
            out.append(m)
            continue
        off = math.copysign(m.coulomb, m.b) * math.copysign(1.0, di)
        out.append(AxisModel(m.a, m.b, m.u_max - off, m.u_min - off, v_max=m.v_max))
    return out


def sliding_path(models: Sequence[AxisModel], waypoints, plan=plan_line) -> PathPlan:
    """The path through ``waypoints``, each segment planned by ``plan(axes, start, goal)`` on the axes as they slide
    along it (:func:`sliding_models`: dry friction moved into the bounds).

    Raises:
        InvalidParameter: waypoints that are not a path (:func:`~tmc_mujoco.core.path.plan_path`).
    """
    nominal = plan_path(models, waypoints)  # validates the waypoints
    segments, starts, t = [], [], 0.0
    for seg in nominal.segments:
        seg = plan(sliding_models(models, seg.direction), seg.start, seg.goal)
        segments.append(seg)
        starts.append(t)
        t += seg.duration
    return PathPlan(nominal.waypoints, tuple(segments), tuple(starts))
