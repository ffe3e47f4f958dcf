"""The discrete plant MuJoCo steps for one axis, read off the compiled model by probing ``mj_step``.

Every MuJoCo integrator steps a linear, decoupled slide axis by an affine map of (position, velocity, input); over
one control period (``n_sub`` physics steps with the input held) the map keeps that shape (see
:class:`~tmc_mujoco.core.discrete.TickMap`). Its six numbers are found from four probes of one period each, from the
keyframe state with the axis moved slightly, and a fifth probe checks that the map is affine to rounding: a force
that depends on the position (a spring), or one that is not linear in the velocity (dry friction, a joint limit in
reach, a contact), fails that check and is named.

Gravity is switched off in the probes and the input is measured above the hold, as the controllers see it: the
hold cancels gravity exactly in the model's own arithmetic, up to rounding of the hold itself.

Dry friction (``frictionloss``, accepted with noslip, see :mod:`.model`) makes the map affine per sign of the
velocity only: sliding, it is the constant force ``-frictionloss*sgn(v)``, i.e. the input offset
``-sgn(v)*frictionloss/gear``. So the six numbers are probed with the friction off, the map gets
``coulomb = frictionloss/|gear|`` (:class:`~tmc_mujoco.core.discrete.TickMap` follows the sign), and one probe per
sign with the friction on, sliding fast enough that MuJoCo's friction constraint is saturated, checks it. Near zero
velocity the constraint is not saturated and MuJoCo steps the regularized law of
:class:`~tmc_mujoco.core.soft_friction.SoftFriction`: its numbers are read from ``mj_forward`` (the frictionless
acceleration, the friction row's reference ``efc_aref = -r*v``), the mass matrix and one ``mj_step`` (the implicit
damping factor of the Euler family), and the substeps are checked against ``mj_step`` at velocities across the band
under several inputs, to 1e-12.
"""

from __future__ import annotations

import copy

import mujoco
import numpy as np

from ..core.discrete import TickMap
from ..core.soft_friction import SoftFriction
from ..errors import ModelError
from .model import AxisIdentification

# Relative size of the probe offsets: small enough to stay clear of joint limits, large enough that the
# differences keep ~13 significant digits.
_PROBE_POS = 1e-3  # [m]
_PROBE_VEL = 1e-2  # [m/s]
# The fifth probe must agree with the affine prediction to this, relative to the size of the motion it predicts.
_AFFINE_TOL = 1e-8


def _period_map(m: mujoco.MjModel, d: mujoco.MjData, q0, ident: AxisIdentification, n_sub: int):
    """A function (x, v, u) -> state after one period, for the axis alone, everything else at its keyframe rest."""
    qadr, dof, cadr = ident.qpos_index, ident.dof_index, ident.ctrl_index

    def step(x: float, v: float, u: float) -> np.ndarray:
        mujoco.mj_resetData(m, d)
        d.qpos[:] = q0
        d.qpos[qadr] += x
        d.qvel[dof] = v
        d.ctrl[cadr] = u  # the hold is 0 here: gravity is off
        mujoco.mj_step(m, d, n_sub)
        return np.array([d.qpos[qadr] - q0[qadr], d.qvel[dof]])

    return step


def identify_tick_map(
    model: mujoco.MjModel,
    ident: AxisIdentification,
    period: float,
    qpos0,
    *,
    damping_scale: float = 1.0,
    gain_scale: float = 1.0,
) -> TickMap:
    """The exact one-period map of ``ident``'s axis as ``model`` steps it.

    Args:
        model: the compiled model (not modified: a copy is probed).
        ident: the axis.
        period: the control period [s], a whole number of ``model.opt.timestep``.
        qpos0: the configuration the run starts from (the keyframe's qpos), shape (nq,).
        damping_scale: scale of the joint's damping in the probed copy (a model error on a).
        gain_scale: scale of the actuator's gain in the probed copy (a model error on b).

    Returns:
        The map, in the controller's units (input above the hold).

    Raises:
        ModelError: the period's map is not affine in (position, velocity, input), or depends on the position.
    """
    m = copy.copy(model)
    friction = ident.frictionloss  # 0 where a disable flag switches it off
    m.dof_frictionloss[ident.dof_index] = 0.0  # probed without it, added as the per-sign input offset
    m.opt.gravity[:] = 0.0
    m.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONTACT
    m.dof_damping[ident.dof_index] *= damping_scale
    m.actuator_gear[ident.actuator_index] *= gain_scale
    d = mujoco.MjData(m)
    n_sub = round(period / m.opt.timestep)
    step = _period_map(m, d, np.asarray(qpos0, dtype=float), ident, n_sub)
    lo, hi = ident.model.u_min, ident.model.u_max
    du = min(1.0, hi / 2.0, -lo / 2.0)
    c = step(0.0, 0.0, 0.0)
    col_x = (step(_PROBE_POS, 0.0, 0.0) - c) / _PROBE_POS
    col_v = (step(0.0, _PROBE_VEL, 0.0) - c) / _PROBE_VEL
    col_u = (step(0.0, 0.0, du) - c) / du
    probe = np.array([-0.5 * _PROBE_POS, -0.7 * _PROBE_VEL, -0.6 * du])
    got = step(*probe)
    want = c + col_x * probe[0] + col_v * probe[1] + col_u * probe[2]
    scale = np.abs(col_x * probe[0]) + np.abs(col_v * probe[1]) + np.abs(col_u * probe[2]) + np.abs(c) + 1e-300
    name = f"axis {ident.name!r} (joint {ident.joint!r})"
    if np.any(np.abs(got - want) > _AFFINE_TOL * scale):
        raise ModelError(
            f"{name}: one control period is not an affine map of position, velocity and input (relative error "
            f"{float(np.max(np.abs(got - want) / scale)):.1e}): a joint limit, contact, dry friction or actuator "
            "dynamics acts on it; the time-optimal law needs x2' = a*x2 + b*u"
        )
    if abs(col_x[0] - 1.0) > _AFFINE_TOL or abs(col_x[1]) * period > _AFFINE_TOL:
        raise ModelError(
            f"{name}: the axis's velocity depends on its position (dv/dx = {col_x[1]:.3g} 1/s^2 per period): a "
            "spring (joint stiffness) or another position-dependent force acts on it"
        )
    args = (period, float(col_v[0]), float(col_v[1]), float(col_u[0]), float(col_u[1]), float(c[0]), float(c[1]))
    tm = TickMap(*args, coulomb=friction / abs(ident.gear * gain_scale))  # in the probed copy's input units
    if friction:
        q0 = np.asarray(qpos0, dtype=float)
        soft = _soft_friction(m, d, q0, ident, n_sub, friction, du)
        m.dof_frictionloss[ident.dof_index] = friction
        step = _period_map(m, d, q0, ident, n_sub)
        _check_sliding(tm, step, du, soft, name)
        _check_soft(soft, step, du, name)
        tm = TickMap(*args, coulomb=tm.coulomb, soft=soft)
    return tm


def _soft_friction(m, d, q0, ident: AxisIdentification, n_sub: int, friction: float, du: float) -> SoftFriction:
    """The regularized friction law of the axis (see :mod:`tmc_mujoco.core.soft_friction`), read off the model with
    the friction off (``m`` as probed) and, for the reference damping, one evaluation with it on."""
    dof, cadr = ident.dof_index, ident.ctrl_index

    def forward(v: float, u: float) -> float:
        mujoco.mj_resetData(m, d)
        d.qpos[:] = q0
        d.qvel[dof], d.ctrl[cadr] = v, u
        mujoco.mj_forward(m, d)
        return float(d.qacc[dof])

    s = forward(0.0, 0.0)
    p = (forward(_PROBE_VEL, 0.0) - s) / _PROBE_VEL
    q = (forward(0.0, du) - s) / du
    full = np.zeros((m.nv, m.nv))
    mujoco.mj_fullM(m, d, full)
    mass = float(full[dof, dof])  # the mass matrix is diagonal in the axis's row (refusals)
    rk4 = m.opt.integrator == mujoco.mjtIntegrator.mjINT_RK4
    k = 1.0
    if not rk4:  # the Euler family: one step is v + h*k*qacc, k the implicit damping factor
        acc = forward(0.0, du)
        mujoco.mj_step(m, d)
        k = (float(d.qvel[dof])) / (m.opt.timestep * acc)
    m.dof_frictionloss[dof] = friction
    forward(_PROBE_VEL, 0.0)
    rows = np.flatnonzero((d.efc_type == mujoco.mjtConstraint.mjCNSTR_FRICTION_DOF) & (d.efc_id == dof))
    ref = -float(d.efc_aref[rows[0]]) / _PROBE_VEL
    m.dof_frictionloss[dof] = 0.0
    return SoftFriction(float(m.opt.timestep), n_sub, bool(rk4), p, q, s, friction / mass, ref, k)


def _check_soft(soft: SoftFriction, step, du: float, name: str) -> None:
    """The regularized law's substeps must be MuJoCo's across the unsaturated band, under inputs below and above the
    friction and of either sign."""
    for u in (-2.0 * du, -0.3 * du, 0.0, 0.4 * du, 1.7 * du):
        v_bwd, v_fwd = soft.edges(u)
        width = v_fwd - v_bwd
        for v in np.linspace(v_bwd - 2.0 * width, v_fwd + 2.0 * width, 9):
            got = step(0.0, float(v), u)
            want = np.array(soft.period(0.0, float(v), u))
            scale = width + abs(v) + abs(soft.q * u) * soft.step * soft.n_sub
            if np.any(np.abs(got - want) > 1e-12 * np.array([scale * soft.step * soft.n_sub, scale])):
                raise ModelError(
                    f"{name}: near zero velocity MuJoCo's friction (frictionloss) is not the clipped reference law "
                    f"the exact controller steps (at v = {v:.3g} m/s, u = {u:.3g}: {got} against {want}); a solver "
                    "option (noslip_iterations too low, a custom solref) or another constraint changes it"
                )


def _check_sliding(tm: TickMap, step, du: float, soft: SoftFriction, name: str) -> None:
    """One period sliding each way with the friction on must be the map with the friction's input offset."""
    # Fast enough that the friction constraint stays saturated under either input: twice the farthest edge of the
    # unsaturated band, plus the period's own velocity change.
    edges = [abs(e) for u in (du, -du) for e in soft.edges(u)]
    v_probe = 2.0 * max(edges) + 2.0 * soft.margin(0.0, du) + _PROBE_VEL
    for sigma in (1.0, -1.0):
        for u in (du, -du):
            got = step(0.0, sigma * v_probe, u)
            want = np.array(tm.sliding(0.0, sigma * v_probe, u, 1, sigma))
            scale = np.abs(want) + abs(tm.gamma * tm.coulomb) + abs(tm.delta * tm.coulomb)
            if np.any(np.abs(got - want) > _AFFINE_TOL * scale):
                raise ModelError(
                    f"{name}: sliding at {sigma * v_probe:.3g} m/s with frictionloss is not the frictionless map "
                    f"with a constant friction force (relative error {float(np.max(np.abs(got - want) / scale)):.1e}); "
                    "Coulomb's law is expected while the axis slides"
                )


__all__ = ["identify_tick_map"]
