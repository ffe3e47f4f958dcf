"""Batched stepping: stretches of held input rolled out in C, the result bitwise the callback run's.

At a tick every controller is called as usual; if all of them promise to hold their output for K > 1 ticks (and no
reference step or disturbance edge falls inside), the K ticks are rolled out by ``mujoco.rollout`` with the input
held, and each controller then checks, on the states actually reached, that it would have given the same output at
every one of them; the run resumes at the first tick where one would not. The result is the callback run's, without
a Python call per RK4 stage or per tick.

Where the plant does not follow the controllers' models (model error, a load) promises fail at once; the rollout
length then starts small and doubles only while rollouts are accepted whole, and after a refusal at the first tick
rollouts pause for a backoff that doubles with each such refusal, so such runs cost about what the callback run
costs.
"""

from __future__ import annotations

import mujoco
import numpy as np

__all__ = ["step_batched"]

# Rollouts start at the maximum; after a refused promise they restart at the first length and double with each
# whole acceptance.
_FIRST_ROLLOUT = 16  # [ticks]
_MAX_ROLLOUT = 1 << 16  # [ticks]
_MAX_BACKOFF = 1024  # [ticks] without rollouts after repeated refusals at the first tick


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


def _accepted(axes, tq: np.ndarray, tv: np.ndarray, horizon: int) -> int:
    """Ticks from the rollout's start to the first at which some controller would not keep its output (or horizon).

    Ticks k+1 .. k+accepted-1 keep the input; the run resumes at k+accepted.
    """
    accepted = horizon
    for ax in axes:
        ok = ax.controller.holds(tq[: horizon - 1, ax.ident.qpos_index], tv[: horizon - 1, ax.ident.dof_index])
        bad = np.flatnonzero(~ok)
        if bad.size:
            accepted = min(accepted, int(bad[0]) + 1)
    return accepted


def step_batched(run) -> None:
    """Step ``run`` (a :class:`tmc_mujoco.sim.run` run in progress) to its end, held-input stretches in C.

    ``run`` provides ``m``, ``d``, ``n_ticks``, ``n_sub``, ``period``, ``watch`` (the
    :class:`~tmc_mujoco.sim.health.Watch` that fails the run on MuJoCo warnings and contacts), ``axes`` (each with
    ``controller`` and ``ident``),
    ``events()`` (ticks where a reference step or disturbance edge falls), ``compute(k)`` (every controller at tick
    k, the input set and the tick recorded) and ``record_held(k, accepted, tq, tv)`` (ticks k+1 .. k+accepted-1
    reached with tick k's input held).
    """
    m, d, n_ticks, n_sub = run.m, run.d, run.n_ticks, run.n_sub
    roll = _Rollout(m)
    nq, nv = m.nq, m.nv
    next_event = iter(run.events() + [n_ticks])
    event = next(next_event)
    cap, backoff, resume_at = _MAX_ROLLOUT, 1, 0  # optimistic until a promise is refused
    k = 0
    while k < n_ticks:
        run.compute(k)
        while event <= k:
            event = next(next_event)
        horizon = min([ax.controller.hold_ticks() for ax in run.axes] + [event - k, n_ticks - k, cap])
        # A rollout does not report its contacts: where one can act on an axis, every tick is stepped and watched.
        if horizon <= 1 or k < resume_at or run.watch.contact_possible:
            run.watch.advance(d, n_sub, k * run.period)
            k += 1
            run.watch.tick(d, k)
            continue
        steps = roll(d, horizon * n_sub)
        ticks = steps[n_sub - 1 :: n_sub]  # states at ticks k+1 .. k+horizon
        tq, tv = ticks[:, 1 : 1 + nq], ticks[:, 1 + nq : 1 + nq + nv]
        accepted = _accepted(run.axes, tq, tv, horizon)
        # Every physics step of the ticks kept is checked (the rest is dropped: the run resumes after them).
        run.watch.positions(steps[: accepted * n_sub, 1 : 1 + nq], k * run.period)
        run.record_held(k, accepted, tq, tv)
        if accepted == horizon:
            run.watch.counters(roll.scratch, (k + accepted) * run.period)
            roll.resume_at_end(d, ticks[accepted - 1])
            cap, backoff = min(2 * cap, _MAX_ROLLOUT), 1
        else:  # rollout returns no warm start for an inner tick: step there (in C, no callback)
            mujoco.mj_step(m, d, accepted * n_sub)
            cap = _FIRST_ROLLOUT
            if accepted == 1:
                backoff = min(2 * backoff, _MAX_BACKOFF)
                resume_at = k + backoff
        k += accepted
        run.watch.tick(d, k)
    run.watch.counters(d, n_ticks * run.period)
    run.compute(n_ticks)
