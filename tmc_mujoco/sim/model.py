"""MJCF loading and identification of decoupled prismatic axes.

Each selected slide joint of a MuJoCo model is turned into an :class:`~tmc_mujoco.core.axis.AxisModel`
``x1' = x2, x2' = a*x2 + b*u`` with

* ``m_eff`` = the joint's diagonal entry of the dense mass matrix ``mj_fullM`` at the keyframe (carried body
  masses plus armature) [kg],
* ``c`` = ``dof_damping`` [N*s/m] (0 with ``<flag damper="disable"/>``), ``a = -c/m_eff`` [1/s],
* ``k`` = the joint force per unit ctrl (actuator gear times its fixed gain) [N/ctrl], ``b = k/m_eff``,
* ``hold`` = the ctrl that cancels the generalized gravity (and any other constant load) at rest [ctrl],
  ``u = ctrl - hold``, so ``u in [ctrl_lo - hold, ctrl_hi - hold]``; with ``actuatorgravcomp`` the compensation is
  part of the actuator force that ``actuatorfrcrange`` clamps, so it takes its share of that range.

The model must make that description exact: slide joints, one direct force actuator per joint, no springs or
velocity-dependent terms other than linear joint damping, and nothing that couples a selected axis to another dof
(the mass matrix, tendons, equality constraints, other actuators: :mod:`tmc_mujoco.sim.refusals`). Everything else
is refused with a :class:`~tmc_mujoco.errors.ModelError` that names the joint and the cause.

Dry friction: a joint's ``frictionloss`` [N] (0 with ``<flag frictionloss="disable"/>`` or ``constraint="disable"``)
becomes the axis's ``coulomb = frictionloss/|k|`` [ctrl], the term
``-|b|*coulomb*sgn(x2)``. MuJoCo's friction loss is a soft constraint: without the noslip solver an axis creeps at
rest under a force below the friction (~0.5 mm/s measured, 2 kg, 1.5 N, RK4 at 1 ms), which the axis model cannot
describe, so it is accepted only with ``<option noslip_iterations="..."/>`` > 0 (then the creep is 0 and sliding
matches Coulomb's law to ~1e-15). Below a velocity of about ``(|applied acceleration| + frictionloss/m)*timeconst``
(``solreffriction``'s time constant, 0.02 s by default) the constraint is not saturated and MuJoCo's friction is a
stiff damper rather than Coulomb's law: the last ticks of a move, where the velocity reaches 0, run there.

The keyframe: a name, or None for ``home`` if the model has it, else the model's ``qpos0`` (:func:`keyframe_id`).

Control addresses: since MuJoCo 4 an actuator may take several inputs (``actuator_ctrlnum``; a ``pid`` takes a
position and a velocity setpoint), ``data.ctrl`` has ``nu = sum(ctrlnum)`` entries over ``nactuator`` actuators, and
an actuator's inputs start at ``actuator_ctrladr``, not at its index. Every read or write of an axis's input goes
through :attr:`AxisIdentification.ctrl_index`.

Only the modules of ``tmc_mujoco.sim`` import mujoco (the layer rules in ``pyproject.toml`` check it).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np

from ..core.axis import AxisModel
from ..errors import InvalidParameter, ModelError
from .refusals import COUPLING_TOL, check_decoupled, check_representable

__all__ = ["COUPLING_TOL", "AxisIdentification", "check_decoupled", "identify_axes", "keyframe_id", "load_model",
           "start_data"]

_JOINT = mujoco.mjtObj.mjOBJ_JOINT
_ACTUATOR = mujoco.mjtObj.mjOBJ_ACTUATOR
_KEY = mujoco.mjtObj.mjOBJ_KEY

_JOINT_TYPE_NAMES = {
    int(mujoco.mjtJoint.mjJNT_FREE): "free",
    int(mujoco.mjtJoint.mjJNT_BALL): "ball",
    int(mujoco.mjtJoint.mjJNT_SLIDE): "slide",
    int(mujoco.mjtJoint.mjJNT_HINGE): "hinge",
}


def load_model(path) -> mujoco.MjModel:
    """Compile an MJCF file.

    Args:
        path: file path (str or Path).

    Returns:
        The compiled model.

    Raises:
        ModelError: the file does not exist or does not compile; the message is one line,
            ``cannot load model 'PATH': <first line of MuJoCo's message>``.
    """
    p = Path(path)
    if not p.is_file():
        raise ModelError(f"cannot load model '{p}': file not found")
    try:
        # The compiler runs the model once; a Python control callback installed by someone else then fails with
        # "Python exception raised" (the model is not yet wrapped), so it is set aside while compiling.
        previous = mujoco.get_mjcb_control()
        mujoco.set_mjcb_control(None)
        try:
            return mujoco.MjModel.from_xml_path(str(p))
        finally:
            mujoco.set_mjcb_control(previous)
    except Exception as exc:  # mujoco raises ValueError; anything else is reported the same way
        lines = [s.strip() for s in str(exc).splitlines() if s.strip()]
        first = lines[0] if lines else type(exc).__name__
        raise ModelError(f"cannot load model '{p}': {first}") from None


@dataclass(frozen=True)
class AxisIdentification:
    """One identified axis of a MuJoCo model.

    Attributes:
        name: axis name (the key in :func:`identify_axes`' result).
        joint: joint name in the model.
        qpos_index: index of the joint position in ``data.qpos``.
        dof_index: index of the joint velocity in ``data.qvel`` (row/column of the mass matrix).
        actuator_index: index of the actuator that drives the joint (rows of the ``actuator_*`` arrays; not an
            index into ``data.ctrl``, see ``ctrl_index``).
        mass: effective mass ``m_eff`` [kg], including armature.
        damping: viscous joint damping ``c`` [N*s/m].
        gear: joint force per unit ctrl [N/ctrl] (actuator gear times its fixed gain; the gear for a motor).
        ctrl_range: effective ctrl limits ``(lo, hi)`` [ctrl]: the intersection of ``ctrlrange``, the actuator
            ``forcerange`` and the joint ``actuatorfrcrange``, each converted to ctrl units.
        hold: ctrl that holds the axis at rest against gravity [ctrl]; 0 for a horizontal axis.
        model: the axis model, ``a = -damping/mass``, ``b = gear/mass``, ``u_max = ctrl_hi - hold``,
            ``u_min = ctrl_lo - hold``.
        joint_range: joint limits ``(lo, hi)`` [m], or None if the joint is unlimited.
        ctrl_index: address of the actuator's input in ``data.ctrl`` (``actuator_ctrladr``); the only index to
            read or write the axis's ctrl with.
        frictionloss: the joint's dry friction force [N]; ``model.coulomb = frictionloss/|gear|`` [ctrl].
        margin: the joint's limit margin ``jnt_margin`` [m]: MuJoCo's limit acts within it of either end of the
            range, so the axis equations hold in the range narrowed by it at both ends.
    """

    name: str
    joint: str
    qpos_index: int
    dof_index: int
    actuator_index: int
    mass: float
    damping: float
    gear: float
    ctrl_range: tuple[float, float]
    hold: float
    model: AxisModel
    joint_range: tuple[float, float] | None
    ctrl_index: int
    frictionloss: float = 0.0
    margin: float = 0.0

    def ctrl_of_u(self, u):
        """MuJoCo ctrl [ctrl] for the axis input ``u`` [ctrl units above the hold]; broadcasts."""
        return np.asarray(u, dtype=float) + self.hold

    def u_of_ctrl(self, ctrl):
        """Axis input ``u`` for a MuJoCo ctrl value; broadcasts."""
        return np.asarray(ctrl, dtype=float) - self.hold

    def outside_range(self, lo: float, hi: float | None = None) -> str | None:
        """Why a position (or the interval of positions ``[lo, hi]``) [m] is not within the joint's range.

        Args:
            lo: the position, or the low end of the interval [m].
            hi: the high end of the interval [m]; None for a single position.

        Returns:
            None if it is within (always, for an unlimited joint; NaN never is), else the reason for a message,
            ``"outside joint 'x' range [-0.5, 0.5] m"`` (``"... m less its margin 0.2 m"`` with a margin).
        """
        if self.joint_range is None:
            return None
        r_lo, r_hi = self.free_range
        if r_lo <= lo and (lo if hi is None else hi) <= r_hi:
            return None
        less = f" less its margin {self.margin!r} m" if self.margin else ""
        return f"outside joint {self.joint!r} range [{self.joint_range[0]!r}, {self.joint_range[1]!r}] m{less}"

    @property
    def free_range(self) -> tuple[float, float]:
        """The positions [m] at which the joint's limit does not act: its range less the margin at each end
        (``(-inf, inf)`` for an unlimited joint)."""
        if self.joint_range is None:
            return (-math.inf, math.inf)
        return (self.joint_range[0] + self.margin, self.joint_range[1] - self.margin)


def _name(model: mujoco.MjModel, objtype, i: int) -> str:
    return mujoco.mj_id2name(model, objtype, i) or f"#{i}"


def _names(model: mujoco.MjModel, objtype, n: int) -> str:
    names = [_name(model, objtype, i) for i in range(n)]
    return ", ".join(names) if names else "(none)"


def _scaled_interval(lo: float, hi: float, k: float) -> tuple[float, float]:
    """The interval ``[lo, hi] / k`` (k nonzero, either sign)."""
    lo, hi = lo / k, hi / k
    return (min(lo, hi), max(lo, hi))


def _actuator_for(model: mujoco.MjModel, jid: int, jname: str) -> int:
    joint_trn = (int(mujoco.mjtTrn.mjTRN_JOINT), int(mujoco.mjtTrn.mjTRN_JOINTINPARENT))
    ids = [
        i
        for i in range(model.nactuator)  # not nu: that counts ctrl inputs, several per multi-input actuator
        if int(model.actuator_trntype[i]) in joint_trn and int(model.actuator_trnid[i, 0]) == jid
    ]
    if not ids:
        raise ModelError(f"joint '{jname}' has no actuator; actuators: {_names(model, _ACTUATOR, model.nactuator)}")
    if len(ids) > 1:
        listed = ", ".join(_name(model, _ACTUATOR, i) for i in ids)
        raise ModelError(f"joint '{jname}' is driven by {len(ids)} actuators ({listed}); exactly one expected")
    return ids[0]


def _check_actuator(model: mujoco.MjModel, aid: int, jname: str) -> None:
    aname = _name(model, _ACTUATOR, aid)
    where = f"actuator '{aname}' on joint '{jname}'"
    if int(model.actuator_dyntype[aid]) != int(mujoco.mjtDyn.mjDYN_NONE):
        raise ModelError(f"{where} has activation dynamics; a direct force actuator (motor) is expected")
    if int(model.actuator_gaintype[aid]) != int(mujoco.mjtGain.mjGAIN_FIXED):
        raise ModelError(f"{where} has a non-fixed gain; a direct force actuator (motor) is expected")
    biased = int(model.actuator_biastype[aid]) != int(mujoco.mjtBias.mjBIAS_NONE)
    if biased and np.any(model.actuator_biasprm[aid] != 0):
        raise ModelError(f"{where} has a bias (position/velocity feedback); a direct force actuator is expected")
    if int(model.actuator_ctrlnum[aid]) != 1:
        raise ModelError(f"{where} takes {int(model.actuator_ctrlnum[aid])} ctrl inputs; exactly one expected")
    if float(model.actuator_delay[aid]) != 0.0:
        raise ModelError(f"{where} has a delay of {float(model.actuator_delay[aid])!r} s; the axis model has none")
    if float(model.actuator_damping[aid]) != 0.0 or np.any(model.actuator_dampingpoly[aid] != 0):
        raise ModelError(f"{where} has actuator damping; put the damping on the joint")
    if float(model.actuator_gainprm[aid, 0]) * float(model.actuator_gear[aid, 0]) == 0.0:
        raise ModelError(f"{where} has zero gain or gear; the input cannot act on the axis")


def _check_joint_terms(model: mujoco.MjModel, jid: int, dof: int, jname: str) -> None:
    """Refuse joint terms that ``x2' = a*x2 + b*u`` cannot represent."""
    terms = {
        "stiffness": float(model.jnt_stiffness[jid]),
        "stiffnesspoly": float(np.max(np.abs(model.jnt_stiffnesspoly[jid]))),
        "dampingpoly": float(np.max(np.abs(model.dof_dampingpoly[dof]))),
    }
    for term, value in terms.items():
        if value != 0.0:
            # A spring pulls toward springref (qpos_spring): name it, since a rest position away from 0 is what
            # makes the force look like a constant load at the keyframe.
            ref = float(model.qpos_spring[model.jnt_qposadr[jid]])
            rest = f" toward springref {ref!r} m" if term.startswith("stiffness") else ""
            raise ModelError(
                f"joint '{jname}' has {term} {value!r}{rest}; the axis model x2' = a*x2 + b*u has only linear damping"
            )
    friction = effective_frictionloss(model, dof)
    if friction != 0.0 and not model.opt.noslip_iterations > 0:
        raise ModelError(
            f"joint '{jname}' has frictionloss {friction!r} N but the model has noslip_iterations 0: MuJoCo's soft "
            "friction then creeps at rest (~0.5 mm/s), which Coulomb's law does not; set <option "
            'noslip_iterations="20"/>'
        )


def _disabled(model: mujoco.MjModel, *flags) -> bool:
    return any(model.opt.disableflags & int(f) for f in flags)


def effective_frictionloss(model: mujoco.MjModel, dof: int) -> float:
    """The dry friction [N] that acts on ``dof``: ``dof_frictionloss``, or 0 where ``<flag frictionloss="disable"/>``
    or ``<flag constraint="disable"/>`` switches friction loss off (the number stays in the model)."""
    if _disabled(model, mujoco.mjtDisableBit.mjDSBL_FRICTIONLOSS, mujoco.mjtDisableBit.mjDSBL_CONSTRAINT):
        return 0.0
    return float(model.dof_frictionloss[dof])


def effective_damping(model: mujoco.MjModel, dof: int) -> float:
    """The viscous damping [N*s/m] that acts on ``dof``: ``dof_damping``, or 0 where ``<flag damper="disable"/>``
    switches joint damping off (the number stays in ``dof_damping``)."""
    if _disabled(model, mujoco.mjtDisableBit.mjDSBL_DAMPER):
        return 0.0
    return float(model.dof_damping[dof])


def _ctrl_range(model: mujoco.MjModel, aid: int, jid: int, k: float, jname: str,
                gravcomp: float = 0.0) -> tuple[float, float]:
    """Effective ctrl limits of actuator ``aid`` driving joint ``jid`` with joint force per ctrl ``k``;
    ``gravcomp``: the gravity compensation [N] MuJoCo adds to the actuator force before clamping it to the joint's
    ``actuatorfrcrange`` (``actuatorgravcomp``), which takes that much of the range."""
    gain = float(model.actuator_gainprm[aid, 0])
    lo, hi = -math.inf, math.inf
    limited = False
    c = int(model.actuator_ctrladr[aid])  # ctrl limits are per input (nu rows), not per actuator
    if model.actuator_ctrllimited[c]:
        limited = True
        lo, hi = (float(v) for v in model.actuator_ctrlrange[c])
    # forcerange clamps the actuator force gain*ctrl, before the gear; actuatorfrcrange clamps the joint force.
    if model.actuator_forcelimited[aid]:
        limited = True
        f_lo, f_hi = _scaled_interval(*(float(v) for v in model.actuator_forcerange[aid]), gain)
        lo, hi = max(lo, f_lo), min(hi, f_hi)
    if model.jnt_actfrclimited[jid]:
        limited = True
        j_lo, j_hi = (float(v) for v in model.jnt_actfrcrange[jid])
        if not j_lo < gravcomp < j_hi:
            raise ModelError(
                f"joint '{jname}': its gravity compensation through the actuator (actuatorgravcomp) {gravcomp!r} N is "
                f"outside its actuatorfrcrange [{j_lo!r}, {j_hi!r}] N; the actuator force would be clipped at rest"
            )
        f_lo, f_hi = _scaled_interval(j_lo - gravcomp, j_hi - gravcomp, k)
        lo, hi = max(lo, f_lo), min(hi, f_hi)
    aname = _name(model, _ACTUATOR, aid)
    if not limited:
        raise ModelError(f"actuator '{aname}' on joint '{jname}' has no force limits; set ctrlrange or forcerange")
    if not (math.isfinite(lo) and math.isfinite(hi)) or not lo < hi:
        raise ModelError(f"actuator '{aname}' on joint '{jname}' has an empty or unbounded ctrl range [{lo!r}, {hi!r}]")
    return (lo, hi)


def _axis_map(joints) -> dict[str, str]:
    if isinstance(joints, str):
        raise ModelError(f"joints must be a mapping or a sequence of joint names, got the string {joints!r}")
    if isinstance(joints, Mapping):
        axes = {str(k): str(v) for k, v in joints.items()}
    else:
        axes = {str(j): str(j) for j in joints}
        if len(axes) != len(joints):
            raise ModelError(f"joint names must be distinct, got {list(joints)!r}")
    if not axes:
        raise ModelError("no joints selected")
    seen: dict[str, str] = {}
    for name, joint in axes.items():
        if joint in seen:
            raise ModelError(f"joint '{joint}' is selected twice (axes '{seen[joint]}' and '{name}')")
        seen[joint] = name
    return axes


def identify_axes(
    model: mujoco.MjModel, joints: Mapping[str, str] | Sequence[str], keyframe: str | None = None
) -> dict[str, AxisIdentification]:
    """Identify decoupled prismatic axes of a model.

    Args:
        model: the compiled model.
        joints: axis name -> joint name; a sequence of joint names means axis name == joint name.
        keyframe: name of the keyframe at which the mass matrix and the gravity load are evaluated (at rest,
            ctrl 0); None: ``home`` if the model has a keyframe of that name, else the model's reference
            configuration ``qpos0`` (see :func:`keyframe_id`).

    Returns:
        Axis name -> :class:`AxisIdentification`, in the order given.

    Raises:
        ModelError: unknown keyframe or joint; a joint is not a slide joint, has spring/friction terms, has no
            or several actuators, its actuator is not a limited direct force actuator; a feature the axis
            equations cannot represent (:mod:`tmc_mujoco.sim.refusals`: mass-matrix coupling to any dof, tendons,
            equality constraints, other actuators on the joint, fluid drag); the axis cannot be held at rest
            within its ctrl range.
    """
    axes = _axis_map(joints)
    if _disabled(model, mujoco.mjtDisableBit.mjDSBL_ACTUATION):
        raise ModelError('the model disables actuation (<flag actuation="disable"/>): no input can act on an axis')
    kid = keyframe_id(model, keyframe)
    data = _at_rest(model, kid)
    # Every joint is checked before the couplings, and the couplings before any hold.
    found = [(name, jname, *_select(model, jname)) for name, jname in axes.items()]
    where = "qpos0" if kid < 0 else f"keyframe '{_name(model, _KEY, kid)}'"
    M = check_representable(model, data, [f[3] for f in found], [f[1] for f in found], where,
                            {f[3]: f[4] for f in found})
    # Net generalized force on each dof at rest with ctrl 0 (gravity, gravcomp, constant passive loads).
    load = data.qfrc_actuator + data.qfrc_passive - data.qfrc_bias
    return {name: _identify(model, name, jname, jid, dof, aid, M, load,
                            float(data.qfrc_gravcomp[dof]) if model.jnt_actgravcomp[jid] else 0.0)
            for name, jname, jid, dof, aid in found}


def keyframe_id(model: mujoco.MjModel, keyframe: str | None) -> int:
    """The keyframe a run starts from and is identified at.

    Args:
        model: the compiled model.
        keyframe: a keyframe name; None: ``home`` if the model has it, else none.

    Returns:
        The keyframe's index, or -1 for the model's reference configuration ``qpos0`` (at rest, ctrl 0).

    Raises:
        ModelError: ``keyframe`` is a name the model does not have; the message lists the keyframes it has.
    """
    if keyframe is None:
        return mujoco.mj_name2id(model, _KEY, "home")
    kid = mujoco.mj_name2id(model, _KEY, keyframe)
    if kid < 0:
        raise ModelError(f"keyframe '{keyframe}' not found; keyframes: {_names(model, _KEY, model.nkey)}")
    return kid


def start_data(model: mujoco.MjModel, keyframe: str | None) -> mujoco.MjData:
    """Fresh data at the keyframe a run starts from (:func:`keyframe_id`), as the keyframe sets it; nothing computed.

    Raises:
        ModelError: ``keyframe`` is a name the model does not have.
    """
    data = mujoco.MjData(model)
    kid = keyframe_id(model, keyframe)
    if kid >= 0:
        mujoco.mj_resetDataKeyframe(model, data, kid)
    return data


def _at_rest(model: mujoco.MjModel, kid: int) -> mujoco.MjData:
    """Data at keyframe ``kid`` (or ``qpos0`` for -1) at rest with the input off, forward dynamics computed."""
    data = mujoco.MjData(model)
    if kid < 0:
        mujoco.mj_resetData(model, data)
    else:
        mujoco.mj_resetDataKeyframe(model, data, kid)
    # The hold is the load at rest with the input off: velocity terms and the keyframe's own ctrl are removed.
    data.qvel[:] = 0.0
    data.ctrl[:] = 0.0
    if model.na:
        data.act[:] = 0.0
    mujoco.mj_forward(model, data)
    return data


def _select(model: mujoco.MjModel, jname: str) -> tuple[int, int, int]:
    """``(joint id, dof, actuator id)`` of a slide joint the axis model can describe, or a ModelError."""
    if "\0" in jname:  # MuJoCo reads names as C strings: the name would end at the NUL, another joint's name
        raise ModelError(f"joint name {jname!r} contains a NUL character; joints: {_names(model, _JOINT, model.njnt)}")
    jid = mujoco.mj_name2id(model, _JOINT, jname)
    if jid < 0:
        raise ModelError(f"joint '{jname}' not found; joints: {_names(model, _JOINT, model.njnt)}")
    jtype = int(model.jnt_type[jid])
    if jtype != int(mujoco.mjtJoint.mjJNT_SLIDE):
        kind = _JOINT_TYPE_NAMES.get(jtype, str(jtype))
        raise ModelError(f"joint '{jname}' is a {kind} joint, not a slide joint")
    dof = int(model.jnt_dofadr[jid])
    _check_joint_terms(model, jid, dof, jname)
    aid = _actuator_for(model, jid, jname)
    _check_actuator(model, aid, jname)
    return jid, dof, aid


def _identify(model: mujoco.MjModel, name: str, jname: str, jid: int, dof: int, aid: int, M: np.ndarray,
              load: np.ndarray, gravcomp: float) -> AxisIdentification:
    """The identification of one selected axis, given the mass matrix ``M`` [kg], the load at rest ``load`` and the
    gravity compensation routed through its actuator ``gravcomp`` [N]."""
    mass = float(M[dof, dof])
    damping = effective_damping(model, dof)
    k = float(model.actuator_gear[aid, 0]) * float(model.actuator_gainprm[aid, 0])
    lo, hi = _ctrl_range(model, aid, jid, k, jname, gravcomp)
    hold = -float(load[dof]) / k
    if hold == 0.0:
        hold = 0.0  # normalize -0.0 so u_max/u_min print cleanly
    if not lo < hold < hi:
        raise ModelError(
            f"joint '{jname}' cannot be held at rest against gravity: hold ctrl {hold!r} is outside the "
            f"ctrl range [{lo!r}, {hi!r}] of actuator '{_name(model, _ACTUATOR, aid)}'"
        )
    if not mass > 0.0:
        raise ModelError(f"joint '{jname}' has effective mass {mass!r} kg; a positive mass is expected")
    friction = effective_frictionloss(model, dof)
    extra = {"coulomb": friction / abs(k)} if friction else {}  # a frictionless axis: the model as before
    try:
        axis = AxisModel(a=-damping / mass, b=k / mass, u_max=hi - hold, u_min=lo - hold, **extra)
    except InvalidParameter as exc:
        raise ModelError(f"joint '{jname}': {exc}") from None
    jrange = tuple(float(v) for v in model.jnt_range[jid]) if model.jnt_limited[jid] else None
    return AxisIdentification(
        name=name,
        joint=jname,
        qpos_index=int(model.jnt_qposadr[jid]),
        dof_index=dof,
        actuator_index=aid,
        mass=mass,
        damping=damping,
        gear=k,
        ctrl_range=(lo, hi),
        hold=hold,
        model=axis,
        joint_range=jrange,
        ctrl_index=int(model.actuator_ctrladr[aid]),
        frictionloss=friction,
        margin=float(model.jnt_margin[jid]) if jrange is not None else 0.0,
    )
