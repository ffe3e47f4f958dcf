"""Every way a run steps MuJoCo: from the control callback, or batched (held stretches rolled out in C, the other
ticks from the Python loop), with an optional record of the tool after every physics step.

Control is sampled: the law's inputs are computed once per control tick from the state at the tick and held
(zero-order hold) until the next one. With RK4, MuJoCo calls the control callback at all four stages of every step
(times t, t+h/2, t+h/2, t+h), and the last stage of one step has the same ``d.time`` as the first of the next, so the
step loop, not the clock, tells the callback when a tick starts: it arms a flag before the first step of each tick
and the callback computes only on the armed call, which is the first stage, evaluated at the tick's state.

Batched: at a tick the law is called as usual; if it promises to hold its inputs for K > 1 ticks (and no reference
step or disturbance edge falls inside), the K ticks are rolled out by ``mujoco.rollout`` with the input held, and
the law then checks, on the states actually reached, that it would have given the same inputs at every one of them;
the run resumes at the first tick where it would not. Where the plant does not follow the law's models (model
error, a load) promises fail at once; the rollout length then starts small and doubles only while rollouts are
accepted whole, and after a refusal at the first tick rollouts pause for a backoff that doubles with each such
refusal, so such runs cost about what the callback run costs. A law that makes no promise (the path law: its inputs
change every tick) is called from the Python loop before each tick, which saves MuJoCo's call into Python at every
RK4 stage. Both modes give bitwise the same result (tested).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Protocol

import mujoco
import numpy as np

from ..control import Law
from .health import Watch

__all__ = ["MODES", "StepRecord", "Stepped", "step"]

MODES = ("callback", "batched")

# Rollouts start at the maximum; after a refused promise they restart at the first length and double with each
# whole acceptance.
_FIRST_ROLLOUT = 16  # [ticks]
_MAX_ROLLOUT = 1 << 16  # [ticks]
_MAX_BACKOFF = 1024  # [ticks] without rollouts after repeated refusals at the first tick


class StepRecord:
    """Some positions after every physics step (a path run's tool: its axes' ``qpos`` entries).

    Args:
        qpos0: the state the run starts from, shape (nq,).
        index: the ``qpos`` addresses to record.
        n_steps: physics steps of the run.
    """

    def __init__(self, qpos0: np.ndarray, index: Sequence[int], n_steps: int):
        self.index = list(index)
        self.pos = np.empty((n_steps + 1, len(self.index)))
        self.pos[0] = qpos0[self.index]

    def at(self, j: int, qpos) -> None:
        """Physics step ``j`` (from the run's start) has reached ``qpos``."""
        self.pos[j] = [qpos[i] for i in self.index]

    def rows(self, j: int, qpos: np.ndarray) -> None:
        """Steps ``j``, ``j + 1``, ... reached the rows of ``qpos`` (shape (n, nq), a rollout's)."""
        self.pos[j : j + len(qpos)] = qpos[:, self.index]


class Stepped(Protocol):
    """What the stepping reads of a run in progress (:class:`~tmc_mujoco.sim.run.Run`)."""

    m: mujoco.MjModel
    d: mujoco.MjData
    n_ticks: int
    n_sub: int  # physics steps per tick
    period: float
    watch: Watch
    law: Law
    qpos_index: list[int]  # per axis, in the law's order
    dof_index: list[int]
    steps: StepRecord | None

    def events(self) -> list[int]:
        """Sorted ticks at which a reference step starts or a load changes (tick 0 among them)."""

    def compute(self, k: int) -> None:
        """The work of tick k: events due, the law's inputs set in ``d.ctrl``, the tick recorded."""

    def record_held(self, k: int, accepted: int, tq: np.ndarray, tv: np.ndarray) -> None:
        """Ticks k+1 .. k+accepted-1, reached with tick k's inputs held (rows of ``qpos``/``qvel`` from k+1 on)."""


def step(run: Stepped, mode: str) -> None:
    """Step ``run`` to its end in ``mode`` (one of :data:`MODES`; checked by the caller)."""
    if mode == "callback":
        _callback(run)
    else:
        _batched(run)
    run.watch.counters(run.d, run.n_ticks * run.period)
    run.compute(run.n_ticks)  # the final state, with the input the law would apply next (not applied)


def _advancer(run: Stepped):
    """``advance(k)``: tick k's physics steps, checked (:meth:`Watch.physics`) and recorded after each one where
    asked; else all of them in one call (this is the per-tick path: nothing looked up in it)."""
    m, d, n_sub, watch, rec = run.m, run.d, run.n_sub, run.watch, run.steps
    step_ = mujoco.mj_step
    if rec is None and not watch.per_step:
        return lambda k: step_(m, d, n_sub)
    h, per_step, physics = float(m.opt.timestep), watch.per_step, watch.physics

    def advance(k: int) -> None:
        j0 = k * n_sub
        for j in range(j0 + 1, j0 + n_sub + 1):
            step_(m, d)
            if rec is not None:
                rec.at(j, d.qpos)
            if per_step:
                physics(d, j * h)

    return advance


def _callback(run: Stepped) -> None:
    """Every tick through the MuJoCo control callback, installed for the stepping and restored after it."""
    d, compute, tick, advance = run.d, run.compute, run.watch.tick, _advancer(run)
    # MuJoCo calls this at every RK4 stage: the three calls after the armed one must cost as little as a no-op.
    now, armed = 0, False

    def callback(_m, _d):
        nonlocal armed
        if armed:
            armed = False
            compute(now)

    previous = mujoco.get_mjcb_control()
    mujoco.set_mjcb_control(callback)
    try:
        for k in range(run.n_ticks):
            now, armed = k, True
            advance(k)
            if armed:  # pragma: no cover - MuJoCo always calls the callback in mj_step
                raise RuntimeError("the control callback was not called")
            tick(d, k + 1)
    finally:
        mujoco.set_mjcb_control(previous)


class _Rollout:
    """Held-input rollouts from the run's current state: the state and input buffers, reused across rollouts."""

    def __init__(self, m: mujoco.MjModel):
        self.m = m
        self.spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
        self.state = np.empty(mujoco.mj_stateSize(m, self.spec))
        self.input_spec = mujoco.mjtState.mjSTATE_CTRL | mujoco.mjtState.mjSTATE_QFRC_APPLIED  # held input and load
        self.inputs = np.empty(mujoco.mj_stateSize(m, self.input_spec))
        self.scratch = mujoco.MjData(m)
        from mujoco import rollout  # loaded by the runs that use it only

        self._rollout = rollout.rollout

    def __call__(self, d: mujoco.MjData, n_steps: int) -> np.ndarray:
        """The full physics state after each of ``n_steps`` steps from ``d`` with its input held, ``(n_steps, ·)``."""
        mujoco.mj_getState(self.m, d, self.state, self.spec)
        mujoco.mj_getState(self.m, d, self.inputs, self.input_spec)
        # Warnings count from this rollout on: a refused tail's warnings are not the run's (d re-steps that part).
        for i in range(len(self.scratch.warning)):
            self.scratch.warning[i].number = 0
        # The constraint solver's warm start is not part of the physics state; carried so that a joint at its
        # limit steps exactly as in the callback run.
        states, _ = self._rollout(self.m, self.scratch, self.state,
                                  np.broadcast_to(self.inputs, (n_steps, self.inputs.size)),
                                  control_spec=self.input_spec, initial_warmstart=d.qacc_warmstart.copy())
        return states[0]

    def resume_at_end(self, d: mujoco.MjData, last_state: np.ndarray) -> None:
        """Put ``d`` in the rollout's final state, warm start included."""
        mujoco.mj_setState(self.m, d, last_state, self.spec)
        d.qacc_warmstart[:] = self.scratch.qacc_warmstart


def _accepted(run: Stepped, tq: np.ndarray, tv: np.ndarray, horizon: int) -> int:
    """Ticks from the rollout's start to the first at which the law would not keep its inputs (or horizon).

    Ticks k+1 .. k+accepted-1 keep the input; the run resumes at k+accepted.
    """
    ok = run.law.holds([tq[: horizon - 1, i] for i in run.qpos_index], [tv[: horizon - 1, i] for i in run.dof_index])
    bad = np.flatnonzero(~ok)
    return int(bad[0]) + 1 if bad.size else horizon


def _batched(run: Stepped) -> None:
    """Held stretches rolled out in C where the law promises them, every other tick from the Python loop."""
    m, d, n_ticks, n_sub, watch, period = run.m, run.d, run.n_ticks, run.n_sub, run.watch, run.period
    roll, advance = _Rollout(m), _advancer(run)
    nq, nv = m.nq, m.nv
    next_event = iter(run.events() + [n_ticks])
    event = next(next_event)
    cap, backoff, resume_at = _MAX_ROLLOUT, 1, 0  # optimistic until a promise is refused
    k = 0
    while k < n_ticks:
        run.compute(k)
        while event <= k:
            event = next(next_event)
        horizon = min(run.law.hold_ticks(), event - k, n_ticks - k, cap)
        # A rollout does not report its contacts: where one can act on an axis, every tick is stepped and watched.
        if horizon <= 1 or k < resume_at or watch.contact_possible:
            advance(k)
            k += 1
            watch.tick(d, k)
            continue
        steps = roll(d, horizon * n_sub)
        ticks = steps[n_sub - 1 :: n_sub]  # states at ticks k+1 .. k+horizon
        tq, tv = ticks[:, 1 : 1 + nq], ticks[:, 1 + nq : 1 + nq + nv]
        accepted = _accepted(run, tq, tv, horizon)
        # Every physics step of the ticks kept is checked (the rest is dropped: the run resumes after them).
        watch.positions(steps[: accepted * n_sub, 1 : 1 + nq], k * period)
        if run.steps is not None:
            run.steps.rows(k * n_sub + 1, steps[: accepted * n_sub, 1 : 1 + nq])
        run.record_held(k, accepted, tq, tv)
        if accepted == horizon:
            watch.counters(roll.scratch, (k + accepted) * period)
            roll.resume_at_end(d, ticks[accepted - 1])
            cap, backoff = min(2 * cap, _MAX_ROLLOUT), 1
        else:  # rollout returns no warm start for an inner tick: step there (in C, no callback)
            mujoco.mj_step(m, d, accepted * n_sub)
            cap = _FIRST_ROLLOUT
            if accepted == 1:
                backoff = min(2 * backoff, _MAX_BACKOFF)
                resume_at = k + backoff
        k += accepted
        watch.tick(d, k)
