"""Input checks shared by the planners: finite numbers, the representable ranges of durations and lengths, and the
feasible velocity band of an unstable axis."""

from __future__ import annotations

import math
import sys

import numpy as np

from ..errors import InvalidParameter

# Representable ranges (docs/limits.md). Durations enter the solver squared (K(t2) ~ t2^2, T^2 ~ |xi|/|A|,
# (v/A)^2), so T* must lie between ~sqrt(DBL_MIN) and ~sqrt(DBL_MAX) (2^-8 of it, room for the O(1) factors); the
# axis's length scale |A|/a^2 must be a normal float. On an unstable axis e^(a*t) overflows beyond a*t = ln(DBL_MAX).
TINY = sys.float_info.min
T_MIN = math.sqrt(TINY)
T_MAX = math.sqrt(sys.float_info.max) * 2.0**-8
T_MAX_SQ = T_MAX * T_MAX
LOG_HUGE = math.log(sys.float_info.max)


def finite(name: str, value) -> float:
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise InvalidParameter(f"{name} must be a finite number, got {value!r}") from None
    if not math.isfinite(x):
        raise InvalidParameter(f"{name} must be a finite number, got {x!r}")
    return x


def finite_array(name: str, value) -> np.ndarray:
    try:
        x = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise InvalidParameter(f"{name} must be finite numbers, got {value!r}") from None
    bad = ~np.isfinite(x)
    if bad.any():
        where = f"[{', '.join(map(str, np.argwhere(bad)[0]))}]" if x.ndim else ""
        raise InvalidParameter(f"{name}{where} must be a finite number, got {float(x[bad][0])!r}")
    return x


def in_band(a: float, a_pos: float, a_neg: float, v):
    """Feasibility of velocity ``v`` as the arcs see it: ``1 + a*v/A > 0`` for both extreme inputs.

    The same test as the one the arc formulas need, so a velocity an ulp inside :func:`velocity_band` (where
    ``-A/a`` and ``1 + a*v/A`` round differently) is judged consistently.
    """
    if a <= 0.0:
        return np.isfinite(v) if isinstance(v, np.ndarray) else math.isfinite(v)
    if not isinstance(v, np.ndarray):  # one state (plan()): numpy's errstate context costs more than the test
        return 1.0 + a * v / a_pos > 0.0 and 1.0 + a * v / a_neg > 0.0
    with np.errstate(invalid="ignore"):
        return (1.0 + a * v / a_pos > 0.0) & (1.0 + a * v / a_neg > 0.0)


def velocity_band(a: float, a_pos: float, a_neg: float) -> tuple[float, float]:
    """Open velocity interval from which the target is reachable: ``(-A_pos/a, -A_neg/a)`` for a > 0."""
    if a > 0.0:
        return (-a_pos / a, -a_neg / a)
    return (-np.inf, np.inf)
