"""Exact sampled-data minimum-time control for a zero-order hold of period h."""

from __future__ import annotations

import collections
import dataclasses
import math

import numpy as np

from ..core.discrete import TickMap
from ..errors import InfeasibleStateError, InvalidParameter
from . import soft_plans
from .base import AxisController
from .exact_constants import (
    APPROACH_ALPHA,
    APPROACH_K2_TICKS,
    FIT_MIN_TICKS,
    FIT_TICKS,
    FIT_TOL,
    FITTED_REST,
    FOLLOW_TOL,
    FRICTION_REST,
    LOAD_TOL,
    MAX_SIGN_CHANGES,
    REST_HOLD_TICKS,
    REST_TOL,
    SOFT_LEAD,
)
from .exact_load import LoadEstimate
from .exact_ticks import TickPlans
from .ptos import PTOS
from .refit import refit_tick_map


class ExactSampled(LoadEstimate, TickPlans, AxisController):
    """Minimum-time control under a zero-order hold of period h, exact up to rounding.

    The continuous-time optimum switches at an instant that is almost never a tick and ends at T*, which is almost
    never a tick either; applying the continuous law at the ticks crosses the switching curve and chatters around it,
    and riding the curve to its end leaves the state between ticks with no input that lands it exactly. This law
    plans in whole ticks instead. At every tick, from the measured state:

    1. At the target (within rounding): the hold input 0. Nothing flips sign at rest.
    2. If the state is where the last plan put it (to rounding, 1e-12 of the move's scale), that plan's tail is
       still optimal from here (Bellman), and its input is applied: a bang until the switch is two ticks away, the
       second bang along the final arc until its last tick. Any departure (a disturbance, model error) ends this.
    3. Otherwise re-plan exactly in continuous time (:meth:`AxisModel.plan`): T*, the switch time t1, the bangs
       u1, u2. While the switch is at least two ticks away the input is u1 (and a new plan to follow).
    4. Otherwise the input sequence is planned in ticks, with the structure of a discrete-time minimum-time
       solution: ``n1`` ticks of u1, one tick of a free input ``u_a``, ``n2`` ticks of u2, one tick of a free input
       ``u_b``, ending exactly on the target after ``N = n1 + n2 + 2`` ticks. Blocks of constant input are advanced
       by the plant's exact one-period map (``tick_map``: what the simulator's integrator actually does, see
       :class:`~tmc_mujoco.core.discrete.TickMap`; the zero-order hold of the continuous axis by default), so for
       given ``(n1, n2)`` the final state is affine in ``(u_a, u_b)``: a 2x2 linear solve. The smallest ``N`` near
       ``T*/h`` (and ``n1`` next to ``t1/h``) whose ``(u_a, u_b)`` lies within the bounds is taken and its first
       input applied. ``u_a`` is the switching tick's input, ``u_b`` the landing tick's; with ``n2 = 0`` this is the
       two-tick dead-beat pair.
    5. If no such sequence is found within a few ticks of T* (not seen in tests; it would take a state far off the
       plan), the law falls back to the tick that ends on the switching curve, then rides it with u2.

    A tick sequence, once planned, is followed block by block while the state is where the map puts it, through the
    switching tick and into the second bang; the last ticks before the landing are planned again from the measured
    state, and the landing tick's input is the one that stops the axis from the state it meets.

    On the plant it plans on, the result arrives within two ticks of T*, the sign of u changes at most twice (the
    switch, and possibly the landing tick), and it is silent at rest. Under model error the law refits its map from
    the ticks it has seen (see ``FIT_TICKS``) and, should it still enter a limit cycle, hands the move to a PTOS
    final approach (:attr:`approach_engaged`); neither happens on the plant it plans on.

    With a velocity cap or Coulomb friction (``model.v_max``, ``model.coulomb``; the tick map's ``coulomb``) the same
    rules hold on the plan's pieces: step 3 follows the first input until its *first change* is two ticks away (a
    split arc through v = 0 keeps its input); an acceleration that ends in a cruise ends with one tick whose input
    puts the velocity exactly on the cap, the cruise holds it with the map's hold input, and the end of the move is
    the tick plan above with the hold input as the first bang. Friction enters the tick plans as the input offset of
    the approach's velocity sign (:meth:`TickMap.sliding`); a candidate is accepted only if the friction-following
    map (:meth:`TickMap.advance`) lands it on the target and no tick ends beyond the cap. Every sign change of u
    is one of: the switch to braking, the landing tick, and (where the cruise needs a hold of the other sign, or the
    cap tick's input has it) one more.

    Under a steady load the plant steps u + load: the law estimates the load from its map's one-tick miss
    (:attr:`load`, see ``_estimate``) and plans every tick plan on the bounds shifted by it, so on the loaded plant it
    is exact again once the estimate has settled (one tick after a load starts on an affine map). A load that leaves
    no input to hold the axis is held against with the opposing bound and marked (:attr:`load_blocked`). The
    output is the decided total input minus the load, clipped to the unshifted bounds.
    """

    name = "exact"
    uses_tick_map = True

    def __init__(self, model, period, tick_map: TickMap | None = None):
        super().__init__(model, period)
        if tick_map is None:
            tick_map = TickMap.zero_order_hold(model.a, model.b, self.period, coulomb=model.coulomb)
        elif abs(tick_map.period - self.period) > 1e-12 * self.period:
            raise ValueError(f"tick map period {tick_map.period!r} s differs from the control period {period!r} s")
        self.tick_map = tick_map
        self._soft = tick_map.soft  # the simulator's friction law as believed at first (a refit may drop it)
        self._gp, self._gv = tick_map.input_response(1)  # Gamma: one tick of unit input from rest
        self._scale_x = self._scale_v = 1.0
        # A promise: (kind, ticks from the promise for which it holds, the output), and ticks since it was made.
        self._hold = (None, 1, 0.0)
        self._since = 0
        # The blocks (input, ticks) of the planned tick sequence that follow the promised one.
        self._queue = []
        self._sign, self._sign_changes, self._approach = 0.0, 0, None
        self._wait = 0  # ticks of a timed hold before the move starts
        self._adrift = False  # the last re-plan followed a tick off the plan
        self._seen = collections.deque(maxlen=FIT_TICKS)  # (v, u, v one tick later)
        self._last = None  # (v, u) of the last tick, u as applied
        self._off_map = False  # the last tick's velocity was not the map's prediction (a load, model error)
        self._tick_before = None  # the tick before the last: (v, u applied, v one tick later, load it told, off map)
        # the load before one taken provisionally (see _estimate), or None; and whether a new input is to confirm it
        self._provisional, self._confirm = None, False
        self._gain_error = False  # a provisional load turned out a gain error (until the refit)
        self.corrections = 0
        self.load = 0.0  # the steady load as estimated [units of u]: the plant steps u + load
        self.load_blocked = False  # the current move's target lies beyond what the bounds can do against the load
        self._bound_scale = 1.0
        self._unshifted = model  # the controller's model with the move's bound scale, bounds not shifted
        self._ticks = 0  # ticks seen (called or observed): the run's tick index of the next call
        self._load_changes = [(0, 0.0)]  # (tick, the load the law planned on from that tick's output on)

    def set_target(self, target, bound_scale=1.0, delay_ticks: int = 0):
        """As :meth:`AxisController.set_target`; with ``delay_ticks`` the move starts that many ticks later, the
        hold input 0 until then whatever the state (a synchronized move's wait, :attr:`SyncPlan.delays`)."""
        super().set_target(target, bound_scale)
        self._bound_scale, self._unshifted = bound_scale, self.model
        self.load_blocked = False
        self._shift()
        self._scale_x = self._scale_v = 1.0
        self._hold, self._since, self._queue = (None, 1, 0.0), 0, []
        self._sign, self._sign_changes, self._approach = 0.0, 0, None
        self._wait = int(delay_ticks)

    @property
    def approach_engaged(self) -> bool:
        """Whether the current move has been handed to the final approach (the plant is not the planned map)."""
        return self._approach is not None

    def learned(self) -> dict:
        """What the law has measured of its plant, as plain data: ``load`` [units of u] (the steady load as
        estimated), ``load_blocked`` (the current move's load leaves no input to hold the axis) and ``fitted``: the
        axis model the refit implies (``{"a", "b", "coulomb"}``), or None before a refit."""
        m = self.base_model
        fitted = {"a": m.a, "b": m.b, "coulomb": m.coulomb} if self.corrections else None
        return {"load": self.load, "load_blocked": self.load_blocked, "fitted": fitted}

    def __call__(self, x1, x2):
        if self._last is not None:
            self._seen.append((self._last[0], self._last[1], x2))
            self._estimate(self._last[0], self._last[1], x2)
        # the law decides the plant's total input (u + load); the output is that minus the load
        m = self._unshifted
        u = min(max(self._decide(x1, x2) - self.load, m.u_min), m.u_max)
        self._last = (x2, u)
        if self.load != self._load_changes[-1][1]:
            self._load_changes.append((self._ticks, self.load))
        self._ticks += 1
        return u

    def load_trace(self, n: int) -> np.ndarray:
        """The load estimate [units of u] each of the first ``n`` ticks' outputs was decided with (the ticks this
        controller was called or told of, counted from its first call; later ones hold the last estimate); (n,)."""
        trace = np.empty(n)
        for (k, load), (k_next, _) in zip(self._load_changes, [*self._load_changes[1:], (n, 0.0)], strict=True):
            trace[k:k_next] = load
        return trace

    def _decide(self, x1, x2):
        if self._wait > 0:  # a timed hold: promised for the ticks left, whatever the state
            self._hold, self._since = ("wait", self._wait, 0.0), 0
            self._wait -= 1
            return 0.0
        if self._blocked:
            # No input holds the axis against the load, let alone brings it to rest at the target: the bound that
            # opposes the load, held (a move marked, not hunted)
            self.load_blocked = True
            m = self._unshifted
            return (m.u_min if self.load > 0.0 else m.u_max) + self.load
        if self._approach is None:
            u = self._exact(x1, x2)
            if u != 0.0 and math.copysign(1.0, u) != self._sign:
                self._sign_changes += self._sign != 0.0
                self._sign = math.copysign(1.0, u)
            if self._sign_changes <= MAX_SIGN_CHANGES:
                return u
            soft, c = self.tick_map.soft, self.tick_map.coulomb
            # the friction's band near standstill at the approach's inputs (about +-the friction)
            band = {} if soft is None else {"band": max(abs(e) for w in (-c, 0.0, c) for e in soft.edges(w))}
            # with the map's friction: the one the load estimate is consistent with (before a refit the model's
            # may differ from it by the model error in b)
            model = dataclasses.replace(self.base_model, coulomb=c) if c != self.base_model.coulomb else self.base_model
            self._approach = PTOS(model, self.period, alpha=APPROACH_ALPHA,
                                  k2=max(APPROACH_K2_TICKS / self.period, 2.0 * abs(self.base_model.a) + 1e-9),
                                  **band)
            self._approach.set_target(self.target, self._bound_scale)
            self._hold, self._queue = (None, 1, 0.0), []
        xi = x1 - self.target
        if self._at_rest(xi, x2) or self._settles(xi, x2):
            return 0.0
        return self._approach(x1, x2)

    def _at_rest(self, xi, v) -> bool:
        """Whether (xi, v) is at the target for good: within the rest band, or, on a frictional axis, slow enough
        that the friction stops it inside the band under the hold input (in the band where the friction is not
        saturated the velocity decays as e^(-r t), so the axis moves on by |v|/r; sliding, by v^2/(2*F'))."""
        xi, v = abs(xi), abs(v)
        band = REST_TOL * self._scale_x
        if xi <= band and v <= REST_TOL * self._scale_v:
            return True
        return self.tick_map.coulomb != 0.0 and v <= FRICTION_REST * self._scale_v and \
            xi + self._coast(v) <= self._friction_band()

    def _settles(self, xi, v) -> bool:
        """Whether, in the final approach, the hold input leaves a frictional axis at rest within FITTED_REST of the
        target: it coasts on by :meth:`_coast` in the direction of v and sticks. The approach runs because the plant
        is not the map, so a landing finer than that is a relay cycle of the friction's compensation, not a landing
        (measured: +-2e-4 m/s within 8e-7 m of the target, to the end, under a load with b x 0.8 on RK4)."""
        return self.tick_map.coulomb != 0.0 and \
            abs(xi + math.copysign(self._coast(abs(v)), v)) <= FITTED_REST * self._scale_x

    def _friction_band(self) -> float:
        """The rest band a frictional axis coasts into: the rest band, or on a friction law fitted by the refit
        (which only approximates the simulator's near standstill) FITTED_REST of the move's scale: a landing
        planned on that law this close to the target misses by more than it would gain."""
        return (REST_TOL if self.tick_map.soft is self._soft else FITTED_REST) * self._scale_x

    def _at_rest_many(self, xi, v) -> np.ndarray:
        """:meth:`_at_rest` over arrays."""
        xi, v = np.abs(xi), np.abs(v)
        band = REST_TOL * self._scale_x
        rest = (xi <= band) & (v <= REST_TOL * self._scale_v)
        if self.tick_map.coulomb != 0.0:
            rest |= (v <= FRICTION_REST * self._scale_v) & (xi + self._coast(v) <= self._friction_band())
        return rest

    def _coast(self, v):
        """How far a frictional axis at speed |v| (small) moves on under the hold input before it sticks."""
        tm, m = self.tick_map, self.model
        if tm.soft is not None:
            return v / (tm.soft.ref + tm.soft.p)
        return v * v / (2.0 * m.friction_acc) if m.friction_acc > 0.0 else math.inf

    def _tick_end(self, xi, v, u):
        return self.tick_map.advance(xi, v, u, 1)

    def _exact(self, x1, x2):
        m = self.model
        xi = x1 - self.target
        self._scale_x = max(self._scale_x, abs(xi))
        self._scale_v = max(self._scale_v, abs(x2))
        kind, horizon, u_held = self._hold
        self._since += 1
        self._hold, since = (None, 1, 0.0), self._since
        self._since = 0
        queue, self._queue = self._queue, []
        promised = kind == "follow" and since <= horizon
        followed = promised and self._follows(xi, x2, since, u_held)
        # a plan the state did not follow: the plant is not the map (a load, model error), re-planned every tick
        self._adrift = promised and not followed
        if followed:
            # The state is where the plan said: its tail is still the optimum from here (Bellman), so the plan
            # is kept rather than searched again, which could pick another sequence of the same length. A landing
            # in progress is finished even inside the rest band: its last tick takes the residue to rounding.
            if since < horizon:
                self._hold, self._since, self._queue = (kind, horizon, u_held), since, queue
                return u_held
            if queue:  # the block is done: the plan's next one
                return self._promise(xi, x2, queue)
        if self._at_rest(xi, x2):
            self._hold = ("rest", REST_HOLD_TICKS, 0.0)
            return 0.0
        if self.corrections == 0 and self._off_map:
            self._correct()
            m = self.model
        try:
            plan = m.plan((xi, x2))
        except InfeasibleStateError:
            # Beyond the feasible band of an unstable axis nothing reaches the target; push toward the band.
            return float(m.control(xi, x2))
        u1, u2 = plan.controls
        h = self.period
        arcs = plan.pieces
        if arcs and arcs[0].kind == "cruise":  # the hold input of the map the plant steps, not of the continuous axis
            u1 = self.tick_map.hold_input(math.copysign(m.v_max, arcs[0].x0[1]))
        first_change = plan.first_change
        # the tick plan takes over two ticks before the first change; on a map with the simulator's friction law
        # (weaker braking near standstill) the change comes earlier than the continuous plan's: a few ticks more
        lead = 2.0 + (SOFT_LEAD if self.tick_map.soft is not None else 0)
        if first_change >= lead * h:
            # u1 until its first change is two ticks away, if the state follows the model's arc (then each tick's
            # plan is the tail of this one); promised a tick short of that, so rounding cannot move the decision.
            self._hold = ("follow", max(1, int((first_change - (lead + 1.0) * h) / h) + 1), u1)
            self._arc_start = (xi, x2)
            return u1
        if arcs and len(arcs) > 2 and arcs[1].kind == "cruise":
            found = self._cap_plan(xi, x2, u1, arcs)
        else:
            found = self._tick_plan(xi, x2, plan, u1)
        if found is not None:
            return self._promise(xi, x2, found)
        return self._onto_curve(xi, x2, u1, u2) if plan.switch_time < h else u1

    def _cap_plan(self, xi, v, u1, arcs):
        """Blocks that end the acceleration (or the braking back from beyond the cap) exactly on the cap and then
        hold it: whole ticks of u1, one tick whose input puts the velocity on the cap, the hold input for the
        cruise's ticks but the last two (planned again, with the braking); None if no such tick lies within the
        bounds."""
        m, h, tm = self.model, self.period, self.tick_map
        cap = math.copysign(m.v_max, arcs[1].x0[1])
        sigma = math.copysign(1.0, cap)
        for k in range(int(arcs[0].duration / h), -1, -1):
            x, w = tm.advance(xi, v, u1, k)
            if k > 0 and sigma * w >= m.v_max:  # whole ticks of u1 that overshoot (k = 0: back to the cap from above)
                continue
            u_a = (cap - tm.sliding(x, w, 0.0, 1, sigma)[1]) / self._gv if tm.coulomb else \
                (cap - tm.advance(x, w, 0.0, 1)[1]) / self._gv
            if m.u_min <= u_a <= m.u_max:
                n_cruise = max(1, int(arcs[1].duration / h) - 2)
                return [(u1, k)] * (k > 0) + [(u_a, 1), (tm.hold_input(cap), n_cruise)]
        return None

    def _promise(self, xi, v, blocks):
        """Apply the first of ``blocks`` [(input, ticks)], promised for its ticks while the state follows the
        plant's map; the others are kept for when it ends. An input of None is the landing tick's."""
        u, count = blocks[0]
        if u is None:  # the landing tick: the input that stops the axis, from the measured state (one tick)
            tm = self.tick_map
            if tm.soft is not None:
                stop = soft_plans.stop_input(tm, xi, v, self.model.u_min, self.model.u_max)
                return self._promise(xi, v, [(stop, 1)] + list(blocks[1:]))
            if tm.coulomb:  # sliding toward rest: the friction of v's sign
                end = tm.sliding(xi, v, 0.0, 1, math.copysign(1.0, v))[1] if v != 0.0 else 0.0
            else:
                end = tm.advance(xi, v, 0.0, 1)[1]
            u = self._snap(-end / self._gv)
        self._hold, self._arc_start, self._queue = ("follow", count, u), (xi, v), blocks[1:]
        return u

    def _follows(self, xi, v, ticks, u):
        """Whether (xi, v) is, to rounding, the model's state ``ticks`` ticks after the promise under input u."""
        xp, vp = self.tick_map.advance(self._arc_start[0], self._arc_start[1], u, ticks)
        return abs(xi - xp) <= FOLLOW_TOL * self._scale_x and abs(v - vp) <= FOLLOW_TOL * self._scale_v

    def hold_ticks(self):
        return self._hold[1] - self._since

    def holds(self, x1, x2):
        kind, _, u = self._hold
        xi = np.asarray(x1, dtype=float) - self.target
        v = np.asarray(x2, dtype=float)
        if kind == "rest":
            return self._at_rest_many(xi, v) & self._quiet(v)
        if kind == "wait":
            return self._quiet(v)
        if kind != "follow":
            return np.zeros(xi.shape, dtype=bool)
        # The state must follow the model's arc under u to rounding; then every tick's plan is the tail of the one
        # that made the promise and gives u again.
        j = self._since + np.arange(1, xi.size + 1)
        xp, vp = self.tick_map.advance_many(self._arc_start[0], self._arc_start[1], u, j)
        # Half the scalar rule's tolerance: numpy's and libm's exp differ in the last bit, and a tick refused here is
        # simply computed by the scalar rule, while one accepted here must be accepted there too.
        tol = 0.5 * FOLLOW_TOL
        return (np.abs(xi - xp) <= tol * self._scale_x) & (np.abs(v - vp) <= tol * self._scale_v)

    def _quiet(self, v) -> np.ndarray:
        """Whether each tick of a held stretch (velocities ``v`` at ticks 1.., shape (K,)) leaves the load estimate
        as it is: its velocity is the map's prediction from the tick before (a held rest or wait checks no plan)."""
        tm, u = self.tick_map, self._last[1] + self.load
        prev = np.concatenate(([self._last[0]], v[:-1]))
        if tm.coulomb:
            pred = np.array([tm.advance(0.0, w, u, 1)[1] for w in prev.tolist()])
        else:
            pred = tm.beta * prev + tm.delta * u + tm.c2
        return np.cumprod(np.abs(v - pred) <= LOAD_TOL * self._scale_v).astype(bool)

    def _correct(self) -> bool:
        """Refit the map to the ticks seen (:func:`~tmc_mujoco.control.refit.refit_tick_map`, see FIT_TICKS) and
        plan on it, and on the axis model it implies, from now on; False if the ticks determine no map."""
        tm = self.tick_map
        known = self.load if self._provisional is None else self._provisional
        got = refit_tick_map(tm, self._seen, FIT_MIN_TICKS, FIT_TOL, known)
        if got is None:
            return False
        fitted, load = got
        base = self.base_model
        try:
            base = dataclasses.replace(base, a=base.a + (math.log(fitted.beta) - math.log(tm.beta)) / self.period,
                                       b=base.b * fitted.delta / tm.delta, coulomb=fitted.coulomb)
        except InvalidParameter:  # a fit no axis has (friction beyond the bounds): the ticks told nothing usable
            return False
        self.load, self._provisional, self._gain_error = self._resolved(load), None, False
        self.tick_map = fitted
        self._gp, self._gv = fitted.input_response(1)
        scale = self._bound_scale
        self.base_model = base
        self._unshifted = self.base_model if scale == 1.0 else self.base_model.scaled(bound_scale=scale)
        self._shift()
        self._hold, self._queue = (None, 1, 0.0), []
        self._sign_changes = 0  # a limit cycle is counted on the map the law plans on: this one starts afresh
        self.corrections += 1
        return True

    def observe(self, x1, x2):
        if len(x1):
            # Only the last FIT_TICKS of these ticks stay in the window: walk those.
            vals = np.asarray(x2, dtype=float).tolist()
            start = max(0, len(vals) - (self._seen.maxlen or len(vals)))
            u = self._last[1]  # the output held
            prev = self._last[0] if start == 0 else vals[start - 1]
            for v in vals[start:]:
                self._seen.append((prev, u, v))
                prev = v
            self._last = (vals[-1], u)
        self._since += len(x1)
        self._ticks += len(x1)
        self._wait = max(0, self._wait - len(x1))
        if len(x1):
            self._scale_x = max(self._scale_x, float(np.max(np.abs(np.asarray(x1) - self.target))))
            self._scale_v = max(self._scale_v, float(np.max(np.abs(x2))))
