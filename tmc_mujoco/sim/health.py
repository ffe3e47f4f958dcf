"""A run's health: MuJoCo's warnings and contacts on a selected axis make the run fail instead of reporting it.

When the state blows up (a value beyond 1e10 or not finite) MuJoCo resets the data to ``qpos0`` and carries on, a
run that does not look would report the reset state as arrived. MuJoCo counts each kind of warning in
``data.warning`` (the counts survive the reset) and passes its message to a process-global warning handler, whose
default prints it and appends it to ``MUJOCO_LOG.TXT`` in the working directory. A run therefore:

* installs a handler that collects the messages (:func:`capture_warnings`), so nothing is written to the user's
  folder, and restores the previous handler afterwards, also when the run fails;
* checks at every control tick that the clock did not jump back (a reset sets ``data.time`` to 0), so a reset state
  never reaches a controller (:meth:`Watch.tick`), and every warning counter at the end of the run and after every
  stretch stepped by ``mujoco.rollout`` (:meth:`Watch.counters`);
* if a contact can act on a selected axis at all (the geoms' collision filters and explicit pairs allow one between
  a body the axis moves and one it does not), checks the contacts after every physics step (a contact can start and
  end within one control period): one with a nonzero force fails the run, since the axis equations have no contact
  forces;
* checks that every selected axis with a joint range stays where its limit does not act (the range less the joint's
  margin, within the arrival tolerance 1e-6 m) at every physics step, the batched mode's rollouts included: a limit
  would stop the axis with a force the axis equations do not have, and a move that ran into it could look arrived
  early.

Each failure is a one-line :class:`~tmc_mujoco.errors.RunFailed`.
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterator, Mapping

import mujoco
import numpy as np

from ..errors import RunFailed
from ..metrics import TOL_POS
from .model import AxisIdentification

__all__ = ["Watch", "capture_warnings"]

_GEOM = mujoco.mjtObj.mjOBJ_GEOM
_N_WARNING = int(mujoco.mjtWarning.mjNWARNING)
# Why each warning makes the run's result untrustworthy.
_WHY = {
    int(mujoco.mjtWarning.mjWARN_INERTIA): "the mass matrix is near singular",
    int(mujoco.mjtWarning.mjWARN_CONTACTFULL): "the contact buffer is full, contacts were dropped",
    int(mujoco.mjtWarning.mjWARN_CNSTRFULL): "the constraint buffer is full, constraints were dropped",
    int(mujoco.mjtWarning.mjWARN_BADQPOS): "the position diverged and MuJoCo reset the state",
    int(mujoco.mjtWarning.mjWARN_BADQVEL): "the velocity diverged and MuJoCo reset the state",
    int(mujoco.mjtWarning.mjWARN_BADQACC): "the acceleration diverged and MuJoCo reset the state",
    int(mujoco.mjtWarning.mjWARN_BADCTRL): "an input was not finite and MuJoCo zeroed it",
}
_KIND = {int(v): k for k, v in mujoco.mjtWarning.__members__.items()}


@contextlib.contextmanager
def capture_warnings() -> Iterator[list[str]]:
    """MuJoCo's warning messages collected in a list for the duration, instead of stderr and ``MUJOCO_LOG.TXT``.

    The handler is global to the process, like the control callback: the previous one is restored on exit.
    """
    messages: list[str] = []
    previous = mujoco.get_mju_user_warning()
    mujoco.set_mju_user_warning(lambda msg: messages.append(" ".join(str(msg).split())))
    try:
        yield messages
    finally:
        mujoco.set_mju_user_warning(previous)


def _moved_bodies(m: mujoco.MjModel, ident: AxisIdentification) -> np.ndarray:
    """Bodies an axis's slide moves (its joint's body and every body below it), shape ``(nbody,)`` bool."""
    root = int(m.jnt_bodyid[int(m.dof_jntid[ident.dof_index])])
    moved = np.zeros(m.nbody, dtype=bool)
    moved[root] = True
    for b in range(root + 1, m.nbody):  # a body's parent always has a smaller index
        moved[b] = moved[int(m.body_parentid[b])]
    return moved


def _contact_possible(m: mujoco.MjModel, moved: Mapping[str, np.ndarray]) -> bool:
    """Whether the collision filters or explicit pairs allow a contact between a body an axis moves and one it
    does not (conservative: parent-child filtering and excluded pairs are not taken into account)."""
    if m.opt.disableflags & int(mujoco.mjtDisableBit.mjDSBL_CONTACT) or m.ngeom == 0:
        return False
    if m.nflex:
        return True  # flex contacts have no geom on one side: not classified here
    filt = ((m.geom_contype[:, None] & m.geom_conaffinity[None, :]) | (m.geom_conaffinity[:, None]
                                                                       & m.geom_contype[None, :])) != 0
    pairs = np.zeros_like(filt)
    pairs[m.pair_geom1, m.pair_geom2] = pairs[m.pair_geom2, m.pair_geom1] = True
    for mv in moved.values():
        side = mv[m.geom_bodyid]
        if np.any((filt | pairs) & (side[:, None] != side[None, :])):
            return True
    return False


class Watch:
    """The health checks of one run (see the module docstring).

    Args:
        m: the model.
        ids: the run's axes.
        period: the control period [s].
        messages: the list :func:`capture_warnings` fills.
    """

    def __init__(self, m: mujoco.MjModel, ids: Mapping[str, AxisIdentification], period: float,
                 messages: list[str]):
        self.m, self.ids, self.period, self.messages = m, ids, period, messages
        self._moved = {name: _moved_bodies(m, ident) for name, ident in ids.items()}
        #: True if a contact can act on a selected axis: contacts are then checked after every physics step, and
        #: the batched mode steps tick by tick (a rollout does not report its contacts).
        self.contact_possible = _contact_possible(m, self._moved)
        self._h = float(m.opt.timestep)
        # (axis, qpos address, lowest and highest position allowed) per limited axis: where the limit does not act,
        # widened by the arrival tolerance, so a move that lands on the end of its range within it may touch it (the
        # limit's force there is ~1e-4 of a drive's)
        self._limits = [(name, ident.qpos_index, ident.free_range[0] - TOL_POS, ident.free_range[1] + TOL_POS)
                        for name, ident in ids.items() if ident.joint_range is not None]
        #: True if something is checked after every physics step (the run then steps one at a time).
        self.per_step = self.contact_possible or bool(self._limits)

    def tick(self, d: mujoco.MjData, k: int) -> None:
        """The state at tick ``k`` has been reached in ``d``: fail on a reset."""
        t = k * self.period
        if d.time < t - 0.5 * self.period:  # the clock went back: MuJoCo reset the data
            self._reset(d, t)

    def _reset(self, d: mujoco.MjData, t: float) -> None:
        self.counters(d, t, at=True)
        raise RunFailed(f"run failed at t = {t:.6g} s: MuJoCo reset the state (clock at {d.time:.6g} s)")

    def physics(self, d: mujoco.MjData, t: float) -> None:
        """A physics step has just taken ``d`` to time ``t`` [s]: fail on a reset, on a selected axis outside the
        positions where its limit does not act, or on a contact on one (found during that step)."""
        if d.time < t - 0.5 * self._h:
            self._reset(d, t)
        qpos = d.qpos
        for name, iq, lo, hi in self._limits:
            if not lo <= qpos[iq] <= hi:
                self._limit_failed(name, float(qpos[iq]), t)
        if self.contact_possible and d.ncon:
            self._contacts(d, t)

    def positions(self, qpos: np.ndarray, t0: float) -> None:
        """Rows of ``qpos`` (shape (n, nq)) are the states after each of n physics steps from ``t0`` [s] (a
        rollout's): fail at the first one with a selected axis outside the positions where its limit does not act."""
        for name, iq, lo, hi in self._limits:
            x = qpos[:, iq]
            bad = np.flatnonzero(~((lo <= x) & (x <= hi)))
            if bad.size:
                self._limit_failed(name, float(x[bad[0]]), t0 + (int(bad[0]) + 1) * self._h)

    def _limit_failed(self, name: str, x: float, t: float) -> None:
        ident = self.ids[name]
        lo, hi = ident.joint_range
        less = f" less its margin {ident.margin:g} m" if ident.margin else ""
        raise RunFailed(
            f"run failed at t = {t:.6g} s: axis '{name}' (joint '{ident.joint}') reached its joint limit at "
            f"{x:.9g} m (range [{lo:g}, {hi:g}] m{less}); the axis equations have no limit forces"
        )

    def counters(self, d: mujoco.MjData, t: float, at: bool = False) -> None:
        """Fail if any of ``d``'s warning counters is nonzero.

        Args:
            d: the data (the run's, or a rollout's scratch data).
            t: when it was noticed [s]: the tick it happened at if ``at``, else a bound (MuJoCo's message, quoted,
                says when).
            at: whether ``t`` is the tick of the warning.
        """
        for i in range(_N_WARNING):
            if d.warning[i].number:
                said = self.messages[-1] if self.messages else f"no message, last info {d.warning[i].lastinfo}"
                raise RunFailed(f"run failed {'at' if at else 'by'} t = {t:.6g} s: "
                                f"{_WHY.get(i, 'the simulation is unreliable')} ({_KIND.get(i, i)}: {said})")

    def _contacts(self, d: mujoco.MjData, t: float) -> None:
        m = self.m
        for i in range(d.ncon):
            c = d.contact[i]
            if c.exclude or c.efc_address < 0:
                continue
            if not np.any(d.efc_force[c.efc_address : c.efc_address + c.dim] != 0.0):
                continue
            g1, g2 = int(c.geom1), int(c.geom2)
            for name, moved in self._moved.items():
                if g1 < 0 or g2 < 0 or moved[m.geom_bodyid[g1]] != moved[m.geom_bodyid[g2]]:
                    n1 = mujoco.mj_id2name(m, _GEOM, g1) or f"#{g1}"
                    n2 = mujoco.mj_id2name(m, _GEOM, g2) or f"#{g2}"
                    raise RunFailed(
                        f"run failed at t = {t:.6g} s: a contact between geoms '{n1}' and '{n2}' acts on axis "
                        f"'{name}' (joint '{self.ids[name].joint}'); the axis equations have no contact forces"
                    )
