"""The plan of one axis (:class:`MinTimePlan`): its ordered constant-input pieces.

Every plan is a sequence of :class:`.limits.Piece` (accelerate, cruise at a cap, brake along the switching curve; a
split where friction changes sign). The frictionless plan without a cap is two arcs, known from four numbers (the
arc durations and accelerations); a plan with a cap or friction is known from the piece planner's output.
:meth:`.AxisModel.plan` returns either without building its pieces, which are built on first use. Every method reads
the pieces, so the two-arc plan is one case of the same type, not a second one.
"""

from __future__ import annotations

from operator import attrgetter

import numpy as np

from . import arcs, limits
from .limits import Piece


class MinTimePlan:
    """A time-optimal plan: its :attr:`pieces` in order, the last one the final arc along the switching curve.

    Immutable. Without a cap and friction the plan is ``controls[0]`` for ``switch_time`` seconds, then
    ``controls[1]`` until ``duration``. With a cap or friction it can have more pieces (accelerate, cruise at the cap
    with the hold input, brake; a piece boundary where the velocity passes through 0); ``switch_time`` is then the
    start of the final arc, ``controls`` the first piece's input and the final arc's, ``switch_state`` the state
    where the final arc begins.

    Args:
        axis: the axis model.
        x0: initial state ([m], [m/s]).
        target: target position [m].
        switch_time: start of the final arc [s] (0 if x0 is on the switching curve); without a cap and friction the
            duration of the first arc.
        final_time: duration of the final arc along the curve [s].
        acc1, acc2: accelerations of the first and the final arc [m/s^2] (friction included).
        pieces: the ordered pieces; empty: the two arcs these numbers give (none at the target).
    """

    __slots__ = ("_axis", "_x0", "_target", "_t1", "_t2", "_acc1", "_acc2", "_pieces", "_raw")

    def __init__(self, axis, x0: tuple[float, float], target: float, switch_time: float, final_time: float,
                 acc1: float, acc2: float, pieces: tuple[Piece, ...] = ()):
        self._axis = axis
        self._x0 = x0
        self._target = target
        self._t1 = switch_time
        self._t2 = final_time
        self._acc1 = acc1
        self._acc2 = acc2
        self._pieces = pieces or None  # None: built on first use, from the two arcs or from _raw
        self._raw = None  # the piece planner's output, for a plan with a cap or friction (from_raw_pieces)

    axis = property(attrgetter("_axis"), doc="The axis model.")
    x0 = property(attrgetter("_x0"), doc="Initial state ([m], [m/s]).")
    target = property(attrgetter("_target"), doc="Target position [m].")
    switch_time = property(attrgetter("_t1"), doc="Start of the final arc [s].")
    final_time = property(attrgetter("_t2"), doc="Duration of the final arc along the curve [s].")
    acc1 = property(attrgetter("_acc1"), doc="Acceleration of the first arc [m/s^2] (friction included).")
    acc2 = property(attrgetter("_acc2"), doc="Acceleration of the final arc [m/s^2] (friction included).")

    @property
    def pieces(self) -> tuple[Piece, ...]:
        """The ordered pieces (start time, duration, input, start state, acceleration, kind); empty at the target."""
        if self._pieces is None:
            self._pieces = self._two_arcs() if self._raw is None else limits.place(self._raw, self._x0, self._target)
        return self._pieces

    def _two_arcs(self) -> tuple[Piece, ...]:
        if self._t1 + self._t2 == 0.0:
            return ()
        bang = self._axis.bang
        xi, v = arcs.arc_to_origin_f(self._axis.a, self._acc2, self._t2)
        final = Piece(self._t1, self._t2, bang(self._acc2), (xi + self._target, v), self._acc2, "final")
        if self._acc1 == self._acc2:  # on the curve: the final arc alone
            return (final,)
        # A first arc of zero length (t1 rounded to 0: on the curve to rounding, on its far side) is kept: its
        # input is the plan's first control.
        return (Piece(0.0, self._t1, bang(self._acc1), self._x0, self._acc1, "bang"), final)

    @property
    def arcs(self) -> tuple[Piece, ...]:
        """The ordered pieces (:attr:`pieces`)."""
        return self.pieces

    @property
    def first_change(self) -> float:
        """Time [s] of the first change of the input (the end of the first run of equal inputs): the switch time
        of a plan with a first arc, ``duration`` for a plan that is its final arc alone."""
        p = self.pieces
        return next((q.start for q in p[1:] if q.u != p[0].u), self.duration)

    @property
    def duration(self) -> float:
        """T* [s]."""
        return self._t1 + self._t2

    @property
    def at_target(self) -> bool:
        return self._t1 + self._t2 == 0.0

    @property
    def controls(self) -> tuple[float, float]:
        """(u before the switch, u after); (0, 0) if already at the target."""
        p = self.pieces
        return (p[0].u, p[-1].u) if p else (0.0, 0.0)

    @property
    def switch_state(self) -> tuple[float, float]:
        """State at the switch ([m], [m/s]): on the switching curve, ``final_time`` from the target."""
        p = self.pieces
        return p[-1].x0 if p else (self._target, 0.0)

    def state_at(self, t):
        """State at time(s) ``t`` [s] from the plan's start; shape ``t.shape + (2,)``; the target after ``duration``.

        The final arc is evaluated backward from the target, so ``state_at(duration)`` is the target exactly."""
        return limits.state_at(self._axis.a, self.pieces, self._target, np.asarray(t, dtype=float))

    def acceleration_at(self, t):
        """Acceleration [m/s^2] at time(s) ``t`` [s] from the plan's start, ``a*x2 + b*u - |b|*coulomb*sgn(x2)``
        on the arc that runs then (0 on a cruise and from ``duration`` on); shape ``t.shape``. At a switch it is the
        next arc's."""
        t = np.asarray(t, dtype=float)
        v = self.state_at(t)[..., 1]
        acc = np.zeros(t.shape)
        for sel, p in limits.spans(self.pieces, t):
            if p.kind != "cruise":
                acc = np.where(sel, self._axis.a * v + p.acc, acc)
        return acc

    def control_at(self, t):
        """Input at time(s) ``t`` [s]; the hold input 0 from ``duration`` on."""
        return limits.control_at(self.pieces, np.asarray(t, dtype=float))

    def _key(self):
        return (self._axis, self._x0, self._target, self._t1, self._t2, self._acc1, self._acc2, self.pieces)

    def __eq__(self, other):
        return type(other) is MinTimePlan and self._key() == other._key()

    def __hash__(self):
        return hash(self._key())

    def __reduce__(self):
        return (MinTimePlan, self._key())

    def __repr__(self):
        return (f"MinTimePlan(axis={self._axis!r}, x0={self._x0!r}, target={self._target!r}, "
                f"switch_time={self._t1!r}, final_time={self._t2!r}, acc1={self._acc1!r}, acc2={self._acc2!r}, "
                f"pieces={self.pieces!r})")


def from_raw_pieces(axis, x0: tuple[float, float], target: float, raw) -> MinTimePlan:
    """The plan of :func:`.limits.pieces`' output ``raw`` (not empty), its pieces placed on first use."""
    t = 0.0
    for p in raw[:-1]:  # the final arc's start, added up in order as limits.place does
        t += p[0]
    plan = MinTimePlan(axis, x0, target, t, raw[-1][0], raw[0][2], raw[-1][2])
    plan._raw = raw
    return plan
