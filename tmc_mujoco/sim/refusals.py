"""What the axis equations cannot represent: MJCF features that couple a selected axis to anything else.

Each selected slide must obey ``m*x'' + c*x' = k*ctrl + constant`` on its own. The checks here refuse, with one line
naming the cause, every feature of a compiled model that adds a term to a selected axis's equation of motion that
is not in it:

* a mass-matrix entry between a selected dof and any other dof, selected or not (a slide carrying an unactuated
  hinge, a tilted slide), at the keyframe and at :data:`NEARBY` configurations around it, since such a coupling can
  vanish at one configuration and not at the next;
* a tendon with stiffness, damping, friction loss or a length limit whose Jacobian reaches a selected dof;
* an active equality constraint whose Jacobian reaches a selected dof;
* an actuator other than the axis's own whose moment reaches a selected dof (several transmission targets, a
  tendon, site or body transmission);
* fluid drag (``density`` or ``viscosity`` in ``<option>``).

Joint terms (stiffness, friction loss, nonlinear damping) and the actuator's own shape are checked in
:mod:`tmc_mujoco.sim.model`; contacts depend on the motion and are watched during the run
(:mod:`tmc_mujoco.sim.health`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import mujoco
import numpy as np

from ..errors import ModelError

__all__ = ["COUPLING_TOL", "NEARBY", "check_coupling", "check_decoupled", "check_representable", "check_transmissions"]

#: Relative size of an off-diagonal mass-matrix entry (or Jacobian entry) above which two dofs count as coupled.
COUPLING_TOL = 1e-9
#: Configurations near the keyframe at which the mass matrix is checked too (each dof moved by up to 0.1 [m] or
#: [rad], a fixed pseudo-random direction per configuration, so the check is reproducible).
NEARBY = 3
_NEARBY_STEP = 0.1

_JOINT = mujoco.mjtObj.mjOBJ_JOINT
_ACTUATOR = mujoco.mjtObj.mjOBJ_ACTUATOR
_TENDON = mujoco.mjtObj.mjOBJ_TENDON
_EQUALITY = mujoco.mjtObj.mjOBJ_EQUALITY
_JOINT_KIND = {int(mujoco.mjtJoint.mjJNT_FREE): "free", int(mujoco.mjtJoint.mjJNT_BALL): "ball",
               int(mujoco.mjtJoint.mjJNT_SLIDE): "slide", int(mujoco.mjtJoint.mjJNT_HINGE): "hinge"}
_TRN_KIND = {int(v): k.removeprefix("mjTRN_").lower() for k, v in mujoco.mjtTrn.__members__.items()}
_EQ_KIND = {int(v): k.removeprefix("mjEQ_").lower() for k, v in mujoco.mjtEq.__members__.items()}


def _name(model: mujoco.MjModel, objtype, i: int) -> str:
    return mujoco.mj_id2name(model, objtype, i) or f"#{i}"


def _dof_joint(model: mujoco.MjModel, dof: int) -> str:
    """``'pole' (hinge)``: the joint that owns a dof, with its kind."""
    jid = int(model.dof_jntid[dof])
    return f"'{_name(model, _JOINT, jid)}' ({_JOINT_KIND.get(int(model.jnt_type[jid]), '?')})"


def _mass_matrix(model: mujoco.MjModel, data: mujoco.MjData) -> np.ndarray:
    M = np.zeros((model.nv, model.nv))
    mujoco.mj_fullM(model, data, M)
    return M


def _coupled_pair(M: np.ndarray, dofs: Sequence[int]) -> tuple[int, int] | None:
    """The first (selected dof, other dof) with ``|M_ij| > COUPLING_TOL * sqrt(M_ii M_jj)``, or None."""
    for i in dofs:
        for j in range(M.shape[0]):
            if j != i and abs(M[i, j]) > COUPLING_TOL * math.sqrt(abs(M[i, i] * M[j, j])):
                return i, j
    return None


def check_decoupled(model: mujoco.MjModel, data: mujoco.MjData, dofs: Sequence[int], names=None,
                    where: str = "the keyframe") -> np.ndarray:
    """Refuse a mass matrix that couples one of ``dofs`` to any other dof of the model, selected or not.

    Args:
        model: the model.
        data: data on which ``mj_forward`` (or at least ``mj_crb``) has run.
        dofs: the selected dof indices.
        names: joint names of ``dofs`` for the message (default: from the model).
        where: the configuration, for the message (``"keyframe 'home'"``).

    Returns:
        The dense mass matrix at ``data``, shape ``(nv, nv)`` [kg, kg*m, kg*m^2].

    Raises:
        ModelError: ``|M_ij| > COUPLING_TOL * sqrt(M_ii * M_jj)`` for a selected i and any j != i.
    """
    M = _mass_matrix(model, data)
    pair = _coupled_pair(M, dofs)
    if pair is not None:
        i, j = pair
        label = dict(zip(dofs, names, strict=True)) if names is not None else {}
        a = label.get(i, _name(model, _JOINT, int(model.dof_jntid[i])))
        b = label.get(j, _name(model, _JOINT, int(model.dof_jntid[j])))
        kind = _JOINT_KIND.get(int(model.jnt_type[int(model.dof_jntid[j])]), "?")
        other = f"a selected {kind} joint" if j in dofs else f"a {kind} joint, not selected"
        raise ModelError(
            f"joints '{a}' and '{b}' are coupled by the mass matrix at {where}: M[{i},{j}] = {float(M[i, j])!r} "
            f"(diagonal {float(M[i, i])!r}, {float(M[j, j])!r}; '{b}' is {other}); a selected axis must be "
            "decoupled from every other dof (perpendicular slides, nothing unactuated carried)"
        )
    return M


def check_coupling(model: mujoco.MjModel, data: mujoco.MjData, dofs: Sequence[int], names, where: str) -> np.ndarray:
    """The mass-matrix check at ``data`` (the keyframe) and at :data:`NEARBY` configurations around it.

    Returns:
        The mass matrix at ``data`` [kg], shape ``(nv, nv)``.

    Raises:
        ModelError: a coupling at the keyframe or near it.
    """
    M = check_decoupled(model, data, dofs, names, where)
    if model.nv <= 1:
        return M
    near = mujoco.MjData(model)
    rng = np.random.default_rng(0)
    for n in range(NEARBY):
        near.qpos[:] = data.qpos
        mujoco.mj_integratePos(model, near.qpos, rng.uniform(-_NEARBY_STEP, _NEARBY_STEP, model.nv), 1.0)
        mujoco.mj_fwdPosition(model, near)
        check_decoupled(model, near, dofs, names, f"a configuration near {where} (#{n + 1} of {NEARBY})")
    return M


def _rows(flat: np.ndarray, n_rows: int, nv: int, sparse=None) -> np.ndarray:
    """A MuJoCo Jacobian-like matrix as a dense ``(n_rows, nv)`` array; ``sparse`` = (rownnz, rowadr, colind)."""
    if sparse is None:
        return np.asarray(flat[: n_rows * nv]).reshape(n_rows, nv)
    dense = np.zeros((n_rows, nv))
    rownnz, rowadr, colind = sparse
    for r in range(n_rows):
        a, k = int(rowadr[r]), int(rownnz[r])
        dense[r, colind[a : a + k]] = flat[a : a + k]
    return dense


def _reaches(row: np.ndarray, dofs: Sequence[int]) -> int | None:
    """The first of ``dofs`` at which a Jacobian row is nonzero (relative to the row's size), or None."""
    scale = float(np.max(np.abs(row))) if row.size else 0.0
    for i in dofs:
        if scale > 0.0 and abs(row[i]) > COUPLING_TOL * scale:
            return i
    return None


def _check_tendons(model: mujoco.MjModel, data: mujoco.MjData, dofs: Sequence[int]) -> None:
    J = _rows(data.ten_J, model.ntendon, model.nv, (model.ten_J_rownnz, model.ten_J_rowadr, model.ten_J_colind))
    for t in range(model.ntendon):
        terms = {"stiffness": float(model.tendon_stiffness[t]), "damping": float(model.tendon_damping[t]),
                 "frictionloss": float(model.tendon_frictionloss[t]),
                 "stiffnesspoly": float(np.max(np.abs(model.tendon_stiffnesspoly[t]))),
                 "dampingpoly": float(np.max(np.abs(model.tendon_dampingpoly[t]))),
                 "a length limit": 1.0 if model.tendon_limited[t] else 0.0}
        acting = [k for k, v in terms.items() if v != 0.0]
        i = _reaches(J[t], dofs)
        if acting and i is not None:
            raise ModelError(
                f"tendon '{_name(model, _TENDON, t)}' has {acting[0]} and acts on joint {_dof_joint(model, i)}; "
                "the axis equations have no tendon forces"
            )


def _check_equalities(model: mujoco.MjModel, data: mujoco.MjData, dofs: Sequence[int]) -> None:
    if not data.nefc:
        return
    sparse = (data.efc_J_rownnz, data.efc_J_rowadr, data.efc_J_colind) if mujoco.mj_isSparse(model) else None
    J = _rows(data.efc_J, data.nefc, model.nv, sparse)
    for r in range(data.nefc):
        if int(data.efc_type[r]) != int(mujoco.mjtConstraint.mjCNSTR_EQUALITY):
            continue
        i = _reaches(J[r], dofs)
        if i is not None:
            e = int(data.efc_id[r])
            kind = _EQ_KIND.get(int(model.eq_type[e]), "?")
            raise ModelError(
                f"equality constraint '{_name(model, _EQUALITY, e)}' ({kind}) acts on joint {_dof_joint(model, i)}; "
                "the axis equations have no constraint forces"
            )


def check_transmissions(model: mujoco.MjModel, data: mujoco.MjData, dofs: Sequence[int],
                        own: dict[int, int]) -> None:
    """Refuse actuators that reach a selected dof other than through the axis's own joint transmission.

    The axis's own actuator has a joint transmission (:mod:`tmc_mujoco.sim.model` selects only those), whose moment
    is its joint alone; any other actuator whose moment reaches a selected dof (a tendon, site, body or slider-crank
    transmission spanning several targets, or a second actuator) adds an input the axis equations do not have.

    Args:
        model: the model.
        data: data at the keyframe, ``mj_forward`` done.
        dofs: the selected dofs.
        own: selected dof -> the id of the actuator that drives it.

    Raises:
        ModelError: another actuator's moment reaches a selected dof.
    """
    sparse = (data.moment_rownnz, data.moment_rowadr, data.moment_colind)
    moment = _rows(data.actuator_moment, model.nactuator, model.nv, sparse)
    for aid in sorted(set(range(model.nactuator)) - set(own.values())):
        i = _reaches(moment[aid], dofs)
        if i is not None:
            trn = _TRN_KIND.get(int(model.actuator_trntype[aid]), "?")
            raise ModelError(f"actuator '{_name(model, _ACTUATOR, aid)}' ({trn} transmission) acts on joint "
                             f"{_dof_joint(model, i)}, which actuator '{_name(model, _ACTUATOR, own[i])}' drives; "
                             "one actuator per axis is expected")


def check_representable(model: mujoco.MjModel, data: mujoco.MjData, dofs: Sequence[int], names, where: str,
                        own: dict[int, int]) -> np.ndarray:
    """Every check of this module, in the order of the module docstring.

    Args:
        model: the model.
        data: data at the keyframe at rest, ``mj_forward`` done.
        dofs: the selected dofs.
        names: their joint names.
        where: the keyframe, for messages.
        own: selected dof -> its actuator id.

    Returns:
        The mass matrix at the keyframe [kg], shape ``(nv, nv)``.

    Raises:
        ModelError: the first feature found that the axis equations cannot represent, one line naming it.
    """
    M = check_coupling(model, data, dofs, names, where)
    _check_tendons(model, data, dofs)
    _check_equalities(model, data, dofs)
    check_transmissions(model, data, dofs, own)
    for opt in ("density", "viscosity"):
        value = float(getattr(model.opt, opt))
        if value != 0.0:
            raise ModelError(f"option {opt} = {value!r}: fluid drag is not in the axis equations; set it to 0")
    return M
