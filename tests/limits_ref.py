"""A 50-digit reference for T* with a velocity cap and Coulomb friction, written for the tests only.

``x' = v, v' = a*v + A - F*sgn(v)``, ``|v| <= v_max``, target at the origin. Independent of the package: no
durations equation, no phi/psi, no Newton. The first phase (brake back to the cap if faster than it, then the
extreme input toward the target, saturating into a cruise at the cap where the hold input is admissible) is followed
in time with the explicit solution of the ODE, piece by piece at the events v = 0 (friction changes sign) and
|v| = v_max; the switch is the instant where it meets the switching curve (the states that stop at the origin
braking with the extreme input, friction included), found by bisection in time. T* is that instant plus the time to
brake from the switch velocity to 0.
"""

from __future__ import annotations

from decimal import Decimal, localcontext

from decimal_ref import curve as decimal_curve

PREC = 50
_ZERO = Decimal(0)


def D(x) -> Decimal:
    return x if isinstance(x, Decimal) else Decimal(float(x))


def _sgn(x: Decimal) -> int:
    return (x > 0) - (x < 0)


class Ref:
    """One axis: ``a`` [1/s], extreme accelerations ``acc_pos > 0 > acc_neg``, friction ``fric`` [m/s^2], cap."""

    def __init__(self, a, acc_pos, acc_neg, fric, v_max=None):
        self.a, self.ap, self.an, self.f = D(a), D(acc_pos), D(acc_neg), D(fric)
        self.vm = None if v_max is None else D(v_max)

    # --- explicit solution of v' = a v + acc and its event times ---------------------------------------------
    def _arc(self, acc, x, v, t):
        a = self.a
        if a == 0:
            return x + v * t + acc * t * t / 2, v + acc * t
        e = (a * t).exp()
        c = v + acc / a
        return x + c * (e - 1) / a - acc * t / a, c * e - acc / a

    def _time_to(self, acc, v0, v1):
        """Time to go from v0 to v1 under acc, or None if never."""
        a = self.a
        if a == 0:
            t = (v1 - v0) / acc
        else:
            q = (acc + a * v1) / (acc + a * v0)
            if q <= 0:
                return None
            t = q.ln() / a
        return t if t >= 0 else None

    def _acc(self, acc_in, v):
        """Net acceleration at velocity v (moving, or about to move in the input's direction from rest)."""
        direction = _sgn(v) if v != 0 else _sgn(acc_in)
        return acc_in - self.f * direction

    def curve(self, v):
        """Position from which braking with the extreme input stops at the origin from velocity v; None if never."""
        v = D(v)
        if v == 0:
            return _ZERO
        # the friction helps the braking: the frictionless curve of the shifted accelerations
        return decimal_curve(self.a, self.ap + self.f, self.an - self.f, v)

    def s(self, x, v):
        g = self.curve(v)
        return (Decimal("-1e999") if v < 0 else Decimal("1e999")) if g is None else x - g

    # --- the first phase ---------------------------------------------------------------------------------------
    def _phase(self, x, v, sigma):
        """The pieces (acc or None for a cruise, duration or None for unbounded, velocity at its end event)."""
        acc1 = self.ap if sigma > 0 else self.an
        acc2 = self.an if sigma > 0 else self.ap
        out = []
        hold_ok = False
        if self.vm is not None:
            hold = sigma * (self.f - self.a * self.vm)
            hold_ok = self.an <= hold <= self.ap
        if self.vm is not None and sigma * v > self.vm:
            net = self._acc(acc2, v)
            out.append((acc2, self._time_to(net, v, sigma * self.vm), sigma * self.vm))
            return out + [(None, None, None)] if hold_ok else out + [(acc1, None, None)]
        if v != 0 and _sgn(v) != sigma:  # moving away: the input of the approach brakes it to rest first
            out.append((acc1, self._time_to(self._acc(acc1, v), v, _ZERO), _ZERO))
        if hold_ok:
            t_cap = self._time_to(self.ap - self.f if sigma > 0 else self.an + self.f,
                                  _ZERO if out else v, sigma * self.vm)
            if t_cap is not None and sigma * (_ZERO if out else v) < self.vm:
                return out + [(acc1, t_cap, sigma * self.vm), (None, None, None)]
        return out + [(acc1, None, None)]

    def _state(self, x, v, phase, t):
        for acc, dur, v_end in phase:
            step = t if dur is None else min(t, dur)
            if acc is None:
                x = x + v * step
            else:
                x, v = self._arc(self._acc(acc, v), x, v, step)
                if step == dur:  # the event itself: its velocity exactly (friction's sign is read from it)
                    v = v_end
            t -= step
            if t <= 0:
                break
        return x, v

    def min_time(self, xi, v, digits: int = 44) -> Decimal:
        with localcontext() as ctx:
            ctx.prec = PREC
            x, v = D(xi), D(v)
            if x == 0 and v == 0:
                return _ZERO
            s0 = self.s(x, v)
            if s0 == 0:
                return self._final(v)
            sigma = 1 if s0 < 0 else -1
            phase = self._phase(x, v, sigma)
            lo, hi = _ZERO, Decimal(1)
            while self.s(*self._state(x, v, phase, hi)) * s0 > 0:
                lo, hi = hi, hi * 2
            tol = hi * Decimal(10) ** (-digits)
            while hi - lo > tol:
                mid = (lo + hi) / 2
                if self.s(*self._state(x, v, phase, mid)) * s0 > 0:
                    lo = mid
                else:
                    hi = mid
            xs, vs = self._state(x, v, phase, hi)
            return hi + self._final(vs)

    def _final(self, vs):
        acc = self.ap + self.f if vs < 0 else self.an - self.f
        return self._time_to(acc, vs, _ZERO)
