"""Exact sampled-data minimum-time control for a zero-order hold of period h."""

from __future__ import annotations

import collections
import dataclasses
import math

import numpy as np

from ..core import roots
from ..core.discrete import TickMap
from ..core.planner import switching_function_f
from ..errors import InfeasibleStateError, InvalidParameter
from . import soft_plans
from .base import AxisController
from .friction_landing import lost_input
from .ptos import PTOS
from .refit import refit_tick_map
from .soft_plans import free_pair

# Relative slack on the bounds when accepting a tick plan. A plan that rides a bound for many ticks needs exactly
# the bound; rounding puts it a few ulps beyond, and the clipped input's error (1e-9 of one tick) stays inside the
# rest band.
_BOUND_SLACK = 1e-9
# At rest within this band (relative to the move's position and velocity scales, at least 1 m and 1 m/s) the hold
# input is applied, so rounding noise never flips the sign of u. The landing error is set by the representation of the
# target: one ulp of position, amplified by the dead-beat gain (~1/(b h^2)), is ~1e-13 m/s. On an unstable axis (a > 0)
# that drift grows like e^(a t) and is corrected (one dead-beat pair) only once it leaves the band: ~8/a seconds later.
_REST_TOL = 1e-9
# A frictional axis slower than this (relative to the move's velocity scale) whose friction stops it within the
# rest band is at rest too: chasing the last 1e-8 m/s with inputs of +-the friction would only hunt.
_FRICTION_REST = 1e-6
# How closely (relative to the move's scales) the measured state must follow the plan for it to be kept.
_FOLLOW_TOL = 1e-12
# The last tick of the final arc is planned again from the measured state, so the landing pair absorbs the
# rounding accumulated along the arc.
_ARC_MARGIN = 1
# On the plant it plans on the law changes the sign of u at most twice per move (the switch, and possibly the landing
# tick); a disturbance or a small model error adds a re-plan or two, each with its own switch. More changes than this
# mean a limit cycle (the plant is not the map it plans on): the law then hands the rest of the move to a final
# approach that tolerates it, PTOS on the same model with the braking curve discounted to APPROACH_ALPHA and a
# velocity loop of APPROACH_K2_TICKS/h, wide enough that a gain off by a factor 2 either way stays stable.
_MAX_SIGN_CHANGES = 6
APPROACH_ALPHA = 0.5
APPROACH_K2_TICKS = 0.05
# The final approach's load estimate follows each tick's by this fraction (a gain error off by a factor 2 either
# way keeps the observer's loop stable: its gain times the plant's over the model's stays below 2).
APPROACH_OBSERVER = 0.5
# Before that, when a re-plan follows a tick whose velocity was not the map's prediction, the law fits the velocity
# map v+ = beta*v + delta*u + c to the last _FIT_TICKS ticks it saw (least squares). If those ticks hold two inputs
# (with one, a gain error and a constant load cannot be told apart), c is the map's own (no load acted) and the fit
# explains every tick to _FIT_TOL of the input's effect, the law plans on the fitted map from then on: a model error
# in a or b is measured rather than endured, and the penalty shrinks with the error. Once per controller: a later
# departure is a disturbance, which the re-plans absorb.
_FIT_TICKS = 32
_FIT_MIN_TICKS = 12
_FIT_TOL = 1e-7
# A steady load (a payload, a cable chain, a tilted base) shifts the plant's input: it steps u + load. The exact map
# predicts each tick's velocity, so a tick whose velocity misses the prediction (made with the load as estimated)
# tells the load: the miss over the map's gain. Every plan is made on the bounds shifted by the estimate, where the law
# is exact again. A model error misses too, so a miss is taken for a load only where a model error cannot explain it
# (see _estimate): suddenly under a held input, or the same from two ticks under different inputs; from two ticks
# under one input (a gain error looks the same) only provisionally. The misses are measured beyond four times the
# follow tolerance: a tick that follows a plan (each state within the tolerance of it) never moves the estimate, so
# a promise that holds is not broken by it.
_LOAD_TOL = 4.0 * _FOLLOW_TOL
# A provisional load is confirmed by the first tick under a new input if that tick tells it to this fraction of the
# larger bound (a gain error g misses by g times the input's change, a fraction g of the bounds; a load learned in the
# friction's band is known to ~1e-9 of them).
_LOAD_CONFIRM = 1e-6
# Slower than this (relative to the move's velocity scale) an axis is near rest for the load estimate under model error.
_LOAD_REST = 1e-3
# A gain error below this fraction is taken for a load (a drift error changes what a tick tells with v, by ~|da|*v/b).
_LOAD_GAIN = 1e-3
# Two ticks whose inputs differ by this fraction of the larger bound and that tell the same load rule out a gain error.
_LOAD_DISTINCT = 1e-3
# Two ticks' loads agree when within this fraction of the larger bound (a constant load on the map's own plant: to
# rounding, ~1e-12; a drift error's miss changes by ~|da|*u*h per tick, 1e-4 of the bound).
_LOAD_AGREE = 1e-9
# The fallback keeps an unstable axis's velocity this fraction of the band's width inside its edge (see _inside_band).
_EDGE_MARGIN = 1e-12
# A promise to hold the rest input is renewed this often (the check then runs on the states reached).
_REST_HOLD_TICKS = 1000
# How many ticks below and beyond ceil(T*/h) the tick planner searches before it falls back: the discrete plant an
# integrator steps can need a tick less or more than the continuous T* (semi-implicit Euler moves h*b*u*h further per
# tick than the zero-order hold of the continuous axis).
_FEWER_TICKS = 2
_EXTRA_TICKS = 3
# A simulator's dry friction near zero velocity (TickMap.soft) is piecewise affine in the two free inputs of a tick
# plan: Newton from the sliding solution settles in a few iterations once it stays in one piece.
_SOFT_TOL = 1e-13
_SOFT_LEAD = 4
# Ticks to go below which a tick plan is refined on the friction law even while the plant departs from the map
# (above, the refinement, ~1.4 ms, would be repeated every tick for a landing the departures undo).
_SOFT_NEAR = 12


class ExactSampled(AxisController):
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
    the ticks it has seen (see ``_FIT_TICKS``) and, should it still enter a limit cycle, hands the move to a PTOS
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
        self._seen = collections.deque(maxlen=_FIT_TICKS)  # (v, u, v one tick later)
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
        return u

    def _estimate(self, v_prev, u_prev, v):
        """The load estimate after the tick from v_prev under the applied u_prev to v (see the comment on loads)."""
        tm = self.tick_map
        off = self._off_map = abs(v - tm.advance(0.0, v_prev, u_prev + self.load, 1)[1]) > _LOAD_TOL * self._scale_v
        told = self.load
        if off:
            told = self._told(v_prev, u_prev, v)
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
            if abs(told - self.load) > max(_LOAD_CONFIRM * max(m.u_max, -m.u_min),
                                           _LOAD_GAIN * abs(u_prev - before[1])):
                self._gain_error = True  # no more provisional loads until the refit has measured it
                self._set_load(provisional)
                return
            self._set_load(told)  # a load: its full shift
        if told is None or not off:
            return
        m = self._unshifted
        bound = max(m.u_max, -m.u_min)
        if self.load != 0.0 and abs(told - self.load) <= _LOAD_CONFIRM * bound and self._clear(v_prev, v):
            # a load known to a few digits (learned in the friction's band), told exactly
            self._set_load(told)
            return
        if before is None:
            return
        if u_prev == before[1] and before[3] is not None and self._gain_error and \
                max(abs(v_prev), abs(v)) <= _LOAD_REST * self._scale_v:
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
        if before[3] is None or abs(told - before[3]) > _LOAD_AGREE * bound:
            return
        if abs(u_prev - before[1]) >= _LOAD_DISTINCT * bound:
            # Two ticks under different inputs lost the same: a load (a gain error loses in proportion to the input)
            self._provisional, self._confirm = None, False
            self._set_load(told)
        elif not self._gain_error:
            # Two ticks under one input lost the same: a load, or a gain error (alike under one input). Taken for a
            # load provisionally, until the input changes (see _shift); one that would leave no input to move the
            # axis is taken for the gain error.
            confirmed = self.load if self._provisional is None else self._provisional
            self._provisional = confirmed
            self._set_load(told)
            if self._blocked:
                self._provisional = None
                self._set_load(confirmed)

    def _told(self, v_prev, u, v):
        """The load a tick (v_prev under the applied u to v) tells: sliding clear of the friction's band, the map is
        affine in the input with the gain delta, exactly; in the band only on the identified map (a fitted friction
        law only approximates the simulator's), and not where the input has less than half its effect (there the
        friction takes it: nothing to tell). None where it tells nothing."""
        tm = self.tick_map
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
        self.load = load
        self._shift()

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
            if self._sign_changes <= _MAX_SIGN_CHANGES:
                return u
            self._approach = PTOS(self.base_model, self.period, alpha=APPROACH_ALPHA,
                                  k2=max(APPROACH_K2_TICKS / self.period, 2.0 * abs(self.base_model.a) + 1e-9))
            self._approach.set_target(self.target, self._bound_scale)
            self._hold, self._queue = (None, 1, 0.0), []
        xi = x1 - self.target
        if self._at_rest(xi, x2):
            return 0.0
        return self._approach(x1, x2)

    def _at_rest(self, xi, v) -> bool:
        """Whether (xi, v) is at the target for good: within the rest band, or, on a frictional axis, slow enough
        that the friction stops it inside the band under the hold input (in the band where the friction is not
        saturated the velocity decays as e^(-r t), so the axis moves on by |v|/r; sliding, by v^2/(2*F'))."""
        xi, v = abs(xi), abs(v)
        band = _REST_TOL * self._scale_x
        if xi > band:
            return False
        if v <= _REST_TOL * self._scale_v:
            return True
        return self.tick_map.coulomb != 0.0 and v <= _FRICTION_REST * self._scale_v and xi + self._coast(v) <= band

    def _at_rest_many(self, xi, v) -> np.ndarray:
        """:meth:`_at_rest` over arrays."""
        xi, v = np.abs(xi), np.abs(v)
        band = _REST_TOL * self._scale_x
        rest = (xi <= band) & (v <= _REST_TOL * self._scale_v)
        if self.tick_map.coulomb != 0.0:
            rest |= (v <= _FRICTION_REST * self._scale_v) & (xi + self._coast(v) <= band)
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
            self._hold = ("rest", _REST_HOLD_TICKS, 0.0)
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
        lead = 2.0 + (_SOFT_LEAD if self.tick_map.soft is not None else 0)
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
        return abs(xi - xp) <= _FOLLOW_TOL * self._scale_x and abs(v - vp) <= _FOLLOW_TOL * self._scale_v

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
        tol = 0.5 * _FOLLOW_TOL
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
        return np.cumprod(np.abs(v - pred) <= _LOAD_TOL * self._scale_v).astype(bool)

    def _correct(self) -> bool:
        """Refit the map to the ticks seen (:func:`~tmc_mujoco.control.refit.refit_tick_map`, see _FIT_TICKS) and
        plan on it, and on the axis model it implies, from now on; False if the ticks determine no map."""
        tm = self.tick_map
        known = self.load if self._provisional is None else self._provisional
        got = refit_tick_map(tm, self._seen, _FIT_MIN_TICKS, _FIT_TOL, known)
        if got is None:
            return False
        fitted, load = got
        base = self.base_model
        try:
            base = dataclasses.replace(base, a=base.a + (math.log(fitted.beta) - math.log(tm.beta)) / self.period,
                                       b=base.b * fitted.delta / tm.delta, coulomb=fitted.coulomb)
        except InvalidParameter:  # a fit no axis has (friction beyond the bounds): the ticks told nothing usable
            return False
        self.load, self._provisional, self._gain_error = load, None, False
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
            # Only the last _FIT_TICKS of these ticks stay in the window: walk those.
            vals = np.asarray(x2, dtype=float).tolist()
            start = max(0, len(vals) - (self._seen.maxlen or len(vals)))
            u = self._last[1]  # the output held
            prev = self._last[0] if start == 0 else vals[start - 1]
            for v in vals[start:]:
                self._seen.append((prev, u, v))
                prev = v
            self._last = (vals[-1], u)
        self._since += len(x1)
        self._wait = max(0, self._wait - len(x1))
        if len(x1):
            self._scale_x = max(self._scale_x, float(np.max(np.abs(np.asarray(x1) - self.target))))
            self._scale_v = max(self._scale_v, float(np.max(np.abs(x2))))

    def _tick_plan(self, xi, v, plan, u1=None):
        """The shortest feasible tick sequence (n1 x first, u_a, n2 x second, u_b) as blocks [(input, ticks)], or
        None. Of a second bang longer than ``_ARC_MARGIN`` ticks, its last ticks and ``u_b`` are left out: they are
        planned again from the measured state, so the landing absorbs the rounding accumulated along the arc.

        Candidates per N: the plan's order (u1 then u2) with n1 next to t1/h, and "already on the final arc"
        (u2 for N - 2 ticks, then the free pair), which is what a state a rounding error before the curve needs.
        """
        m, h, tm = self.model, self.period, self.tick_map
        lo = m.u_min * (1.0 + _BOUND_SLACK)
        hi = m.u_max * (1.0 + _BOUND_SLACK)
        u1, u2 = plan.controls if u1 is None else (u1, plan.controls[1])
        gp, gv = self._gp, self._gv
        limited = m.limited
        soft = self.tick_map.soft is not None
        if limited:  # ticks slide with the approach's velocity sign; each candidate is checked on the real map
            sigma = -math.copysign(1.0, plan.acc2)
            tm = soft_plans.Sliding(self.tick_map, sigma)
        n_star = max(1, math.ceil(plan.duration / h - 1e-9))
        k1 = int(plan.switch_time / h)
        reached = False
        for n in range(max(1, n_star - _FEWER_TICKS), n_star + _EXTRA_TICKS + 1):
            if n == 1:  # one tick: the state must lie on the one-tick line
                u = -tm.advance(xi, v, 0.0, 1)[1] / gv  # velocity zero after one tick
                x_end, _ = tm.advance(xi, v, u, 1)
                if lo <= u <= hi and abs(x_end) <= 1e-12 * max(1.0, abs(xi)):
                    return [(self._snap(u), 1)]
                continue
            candidates = [(u1, k1, u2), (u1, k1 - 1, u2), (u1, k1 + 1, u2), (u2, n - 2, u2)]
            if soft:
                candidates[3:3] = [(u1, k1 - j, u2) for j in range(2, _SOFT_LEAD + 2)]
            pairs = [(first, n1, second, n - 2 - n1, free_pair(tm, gp, gv, xi, v, first, n1, second, n - 2 - n1))
                     for first, n1, second in candidates if 0 <= n1 <= n - 2]
            if soft:
                # The friction law near standstill only ever weakens the input (measured): no exact plan is
                # shorter than the shortest sliding one (with either sign: a plan that overshoots on the continuous
                # axis may stop short on the map), so the (costly) refinement starts there.
                other = soft_plans.Sliding(self.tick_map, sigma=-sigma)
                alts = [free_pair(other, gp, gv, xi, v, first, n1, second, n2) for first, n1, second, n2, _ in pairs]
                if not reached and not any(p and lo <= p[0] <= hi and lo <= p[1] <= hi
                                           for p in [q for *_, q in pairs] + alts):
                    continue
                reached = True
            for i, (first, n1, second, n2, pair) in enumerate(pairs):
                if pair is None:
                    continue
                u_a, u_b = pair
                exact = not (soft and self._adrift and n > _SOFT_NEAR)
                if soft and exact:
                    # the sliding solutions are only where the exact one starts from; a plan re-made every tick
                    # because the plant is not the map lands inexactly anyway until its last ticks
                    tol = (self._scale_x * _SOFT_TOL, self._scale_v * _SOFT_TOL)
                    refined = soft_plans.refine_pair(self.tick_map, xi, v, (first, n1), (second, n2),
                                                     [pair, alts[i]], lo, hi, tol, (m.u_min, m.u_max))
                    if refined is None:
                        continue
                    u_a, u_b = refined
                if lo <= u_a <= hi and lo <= u_b <= hi:
                    if limited and not self._lands(xi, v, ((first, n1), (u_a, 1), (second, n2), (u_b, 1)), exact):
                        continue
                    if m.a > 0.0 and n2 > 1 and self._on_edge(*self.tick_map.advance(
                            *self.tick_map.advance(xi, v, first, n1), self._snap(u_a), 1)):
                        continue  # a final arc from the band's edge (to rounding) never leaves it
                    blocks = [(first, n1)] if n1 > 0 else []
                    blocks.append((self._snap(u_a), 1))
                    if n2 > _ARC_MARGIN:
                        blocks.append((second, n2 - _ARC_MARGIN))
                    else:
                        blocks += [(second, n2)] * (n2 > 0) + [(None, 1)]  # u_b: from the state it meets
                    return blocks
        return None

    def _snap(self, u):
        """Clip to the bounds, and a value within the slack of a bound is that bound: riding a bound uses it exactly."""
        m = self.model
        for bound in (m.u_min, m.u_max):
            if abs(u - bound) <= _BOUND_SLACK * abs(bound):
                return bound
        return self._clip(u)

    def _onto_curve(self, xi, v, u1, u2):
        """Constant u in [min(u1,u2), max(u1,u2)] whose tick ends on the switching curve."""
        m = self.model

        acc_pos, acc_neg = m.braking_accelerations if m.limited else (m.acc_pos, m.acc_neg)

        def s_of(u):
            x_end, v_end = self._tick_end(xi, v, u)
            return switching_function_f(m.a, acc_pos, acc_neg, x_end, v_end)

        s1, s2 = s_of(u1), s_of(u2)
        if s2 == 0.0 or (s1 > 0.0) == (s2 > 0.0):
            return u2  # already on the curve to rounding: ride it
        (u_pos, s_pos), (u_neg, s_neg) = ((u1, s1), (u2, s2)) if s1 > 0.0 else ((u2, s2), (u1, s1))
        # Bisection, to 4e-16 of the larger end of the bracket.
        u, _ = roots.illinois_f(s_of, u_pos, s_pos, u_neg, s_neg, rtol=4e-16, bisect=True, max_iter=200)
        return self._inside_band(xi, v, self._clip(u))

    def _inside_band(self, xi, v, u):
        """``u``, or on an unstable axis the input whose tick ends _EDGE_MARGIN of the band's width inside the edge
        the tick would reach (or cross): on the edge the velocity stays put under the braking input and the axis
        drives past the target, while a representable distance inside the drift takes it off the edge by itself."""
        if self.model.a <= 0.0:
            return u
        lo, hi = self.model.velocity_bounds
        margin = _EDGE_MARGIN * (hi - lo)
        v_end = self._tick_end(xi, v, u)[1]
        if not self._on_edge(0.0, v_end):
            return u
        goal = hi - margin if v_end > hi - margin else lo + margin
        return self._clip(u + (goal - v_end) / self._gv)

    def _on_edge(self, _x, v) -> bool:
        """Whether velocity v lies within _EDGE_MARGIN of the band's width of an unstable axis's band edge (or
        beyond it)."""
        lo, hi = self.model.velocity_bounds
        margin = _EDGE_MARGIN * (hi - lo)
        return not lo + margin <= v <= hi - margin

    def _lands(self, xi, v, blocks, landing: bool = True) -> bool:
        """Whether ``blocks`` [(input, ticks)] bring (xi, v) to the target on the friction-following map (unless
        not ``landing``), with no tick ending beyond the cap."""
        tm, m = self.tick_map, self.model
        cap = m.v_max * (1.0 + _FOLLOW_TOL)
        x, w = xi, v
        for u, n in blocks:
            for _ in range(n if n <= 2 else 1):
                x, w = tm.advance(x, w, u, 1 if n <= 2 else n)
                if abs(w) > cap:
                    return False
        # to the rest band: the dead-beat pair's rounding (~1e-12 of the scales) is what the landing leaves anyway
        return not landing or (abs(x) <= _REST_TOL * self._scale_x and abs(w) <= _REST_TOL * self._scale_v)
