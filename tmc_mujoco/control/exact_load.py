"""The exact law's load estimate (see the comment on loads in :mod:`.exact_constants`): what each tick's miss
against the one-tick map tells of a steady load, and the planning model's bounds shifted by it. A part of
:class:`~tmc_mujoco.control.exact.ExactSampled`, on its state."""

from __future__ import annotations

import dataclasses

from ..errors import InvalidParameter
from .exact_constants import (
    APPROACH_OBSERVER,
    LOAD_AGREE,
    LOAD_CONFIRM,
    LOAD_DISTINCT,
    LOAD_GAIN,
    LOAD_REST,
    LOAD_TOL,
    LOAD_ZERO,
)
from .friction_landing import lost_input


class LoadEstimate:
    """The load-estimate methods of :class:`~tmc_mujoco.control.exact.ExactSampled`."""

    def _estimate(self, v_prev, u_prev, v):
        """The load estimate after the tick from v_prev under the applied u_prev to v (see the comment on loads)."""
        off = self._off_map = abs(v - self._predicted(v_prev, u_prev + self.load)) > LOAD_TOL * self._scale_v
        if not off and self._provisional is None and not self._confirm:
            # the map held and nothing waits for a confirmation: the estimate stands (every tick on the nominal plant)
            self._tick_before = (v_prev, u_prev, v, self.load, False)
            return
        told = self._told(v_prev, u_prev, v) if off else self.load
        before, self._tick_before = self._tick_before, (v_prev, u_prev, v, told, off)
        if self._approach is not None:
            # The final approach is a feedback loop: the load (with whatever model error it hides) is its integral
            # action, a low-pass of what each tick tells
            if off and told is not None:
                self._provisional, self._confirm = None, False
                self._set_load(self.load + APPROACH_OBSERVER * (told - self.load))
            return
        if self._provisional is not None and before is not None and u_prev != before[1]:
            self._confirm = True
        if self._confirm and told is not None:
            # The first tick under a new input tells a load from a gain error: it tells the same load, or misses
            # by the gain error times the input's change.
            self._confirm = False
            provisional, self._provisional = self._provisional, None
            m = self._unshifted
            if abs(told - self.load) > max(LOAD_CONFIRM * max(m.u_max, -m.u_min),
                                           LOAD_GAIN * abs(u_prev - before[1])):
                self._gain_error = True  # no more provisional loads until the refit has measured it
                self._set_load(provisional)
                return
            self._set_load(told)  # a load: its full shift
        if told is None or not off:
            return
        m = self._unshifted
        bound = max(m.u_max, -m.u_min)
        if self.load != 0.0 and abs(told - self.load) <= LOAD_CONFIRM * bound and self._clear(v_prev, v):
            # a load known to a few digits (learned in the friction's band), told exactly
            self._set_load(told)
            return
        if before is None:
            return
        if u_prev == before[1] and before[3] is not None and self._gain_error and \
                max(abs(v_prev), abs(v)) <= LOAD_REST * self._scale_v:
            # Near rest a model error hides no load: a drift error's miss goes with v, a gain error's with the
            # input and the load together, which the estimate drives to zero as the input comes to hold the axis
            # (each tick tells the load again, a gain error's fraction closer).
            self._provisional, self._confirm = None, False
            self._set_load(told)
            return
        if not before[4]:
            if u_prev == before[1] and self._informative(before):
                # The map held on the tick before, and the input did not change: a model error departs gradually
                # (its miss is a function of v and u), so a sudden miss is a load that changed.
                self._provisional, self._confirm = None, False
                self._set_load(told)
            return
        if before[3] is None or abs(told - before[3]) > LOAD_AGREE * bound:
            return
        if abs(u_prev - before[1]) >= LOAD_DISTINCT * bound:
            # Two ticks under different inputs lost the same: a load (a gain error loses in proportion to the input)
            self._provisional, self._confirm = None, False
            self._set_load(told)
        elif not self._gain_error:
            # Two ticks under one input lost the same: a load, or a gain error (alike under one input). Taken for a
            # load provisionally, until the input changes (see _shift); one that would leave no input to move the
            # axis is taken for the gain error, unless the ticks moved against the input: a gain error scales the
            # input's effect and cannot reverse it, so that is a load (and the move is blocked).
            confirmed = self.load if self._provisional is None else self._provisional
            self._provisional = confirmed
            self._set_load(told)
            if self._blocked:
                self._provisional = None
                if (u_prev + told - confirmed) * u_prev >= 0.0:
                    self._set_load(confirmed)

    def _predicted(self, v, u):
        """The map's velocity one tick after v under the total input u: ``TickMap.advance``, with its two commonest
        cases written out, a tick at rest that the friction holds and a tick sliding clear of the friction's band
        (affine there: the map's own numbers agree with the closed form to rounding, far inside LOAD_TOL)."""
        tm = self.tick_map
        soft = tm.soft
        if soft is not None:
            v_bwd, v_fwd = soft.edges(u)
            if v == 0.0:
                if v_bwd <= 0.0 <= v_fwd:
                    return 0.0
            else:
                margin = soft.margin(v, u)
                if v >= v_fwd + margin or v <= v_bwd - margin:  # the regime, as in advance: clear of the band
                    sigma = 1.0 if v >= v_fwd + margin else -1.0
                    edge = v_fwd + margin if sigma > 0.0 else v_bwd - margin
                    w = tm.beta * v + tm.delta * (u - sigma * tm.friction_offset) + tm.c2
                    if sigma * (w - edge) >= 0.0:
                        return w
        elif not tm.coulomb:
            return tm.beta * v + tm.delta * u + tm.c2
        elif v != 0.0:
            sigma = 1.0 if v > 0.0 else -1.0
            w = tm.beta * v + tm.delta * (u - sigma * tm.friction_offset) + tm.c2
            if w * sigma >= 0.0:
                return w
        return tm.advance(0.0, v, u, 1)[1]

    def _told(self, v_prev, u, v):
        """The load a tick (v_prev under the applied u to v) tells: sliding clear of the friction's band, the map is
        affine in the input with the gain delta, exactly; in the band only on the identified map (a fitted friction
        law only approximates the simulator's), and not where the input has less than half its effect (there the
        friction takes it: nothing to tell). None where it tells nothing."""
        tm = self.tick_map
        if tm.soft is None and tm.coulomb and v_prev == 0.0 and v != 0.0:
            # broke away from rest: the tick slid all through with the friction against v, where the map predicted
            # (with the load as estimated) perhaps a tick at rest, so its miss is not the input's alone
            sigma = 1.0 if v > 0.0 else -1.0
            return (v - tm.c2) / tm.delta + sigma * tm.friction_offset - u
        if self._clear(v_prev, v):
            return self.load + (v - tm.advance(0.0, v_prev, u + self.load, 1)[1]) / tm.delta
        if tm.soft is not self._soft:
            return None
        load = self.load
        for _ in range(3):  # Newton on the miss: the gain is a finite difference, good to ~1e-7 in the band
            got = lost_input(tm, v_prev, u, v, -load)
            if got is None:
                return None
            load = -got[0]
        return load

    def _informative(self, tick) -> bool:
        """Whether a tick (v_prev, u, v, ...) on the map says the map holds for the input: one that would tell a
        load (see _told), not one spent where the input has no effect (a gain error is invisible there)."""
        return not self.tick_map.coulomb or self._told(tick[0], tick[1], tick[2]) is not None

    def _clear(self, *velocities) -> bool:
        """Whether these velocities are clear of the band where the simulator's friction is not Coulomb's (twice its
        widest edge, as the refit's sliding ticks, and a period's reach beyond)."""
        laws = [law for law in (self._soft, self.tick_map.soft) if law is not None]
        top = max(self._unshifted.u_max, -self._unshifted.u_min)
        for law in laws:
            clear = 2.0 * max(abs(e) for w in (-top, top) for e in law.edges(w))
            if not all(abs(v) > clear + law.margin(v, top) for v in velocities):
                return False
        return True

    def _set_load(self, load):
        self.load = self._resolved(load)
        self._shift()

    def _resolved(self, load: float) -> float:
        """The load as the law plans on it: 0.0 below what a tick can tell (see LOAD_ZERO)."""
        m = self._unshifted
        return 0.0 if abs(load) <= LOAD_ZERO * max(m.u_max, -m.u_min) else load

    def _shift(self):
        """The planning model: the move's bounds shifted by the load estimate; by a provisional one only where it
        takes authority away (a gain error taken for a load must not make the law count on braking it lacks). A
        load that leaves one bound unable to move the axis blocks the moves."""
        m = self._unshifted
        self._blocked = False
        if self.load == 0.0 and self._provisional is None:
            self.model = m
            return
        lo, hi = m.u_min + self.load, m.u_max + self.load
        if self._provisional is not None:
            lo, hi = max(lo, m.u_min + self._provisional), min(hi, m.u_max + self._provisional)
        try:
            self.model = dataclasses.replace(m, u_max=hi, u_min=lo)
        except InvalidParameter:
            self._blocked = True
