"""Input checks shared by the planners: finite numbers, and the representable ranges of durations and lengths."""

from __future__ import annotations

import math
import sys

import numpy as np

from ..errors import InvalidParameter

# Representable ranges (docs/limits.md). Durations enter the solver squared (K(t2) ~ t2^2, T^2 ~ |xi|/|A|,
# (v/A)^2), so T* must lie between ~sqrt(DBL_MIN) and ~sqrt(DBL_MAX) (2^-8 of it, room for the O(1) factors); the
# axis's length scale |A|/a^2 must be a normal float. On an unstable axis e^(a*t) overflows beyond a*t = ln(DBL_MAX).
_TINY = sys.float_info.min
_T_MIN = math.sqrt(_TINY)
_T_MAX = math.sqrt(sys.float_info.max) * 2.0**-8
_T_MAX_SQ = _T_MAX * _T_MAX
_LOG_HUGE = math.log(sys.float_info.max)


def _finite(name: str, value) -> float:
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise InvalidParameter(f"{name} must be a finite number, got {value!r}") from None
    if not math.isfinite(x):
        raise InvalidParameter(f"{name} must be a finite number, got {x!r}")
    return x


def _finite_array(name: str, value) -> np.ndarray:
    try:
        x = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise InvalidParameter(f"{name} must be finite numbers, got {value!r}") from None
    bad = ~np.isfinite(x)
    if bad.any():
        where = f"[{', '.join(map(str, np.argwhere(bad)[0]))}]" if x.ndim else ""
        raise InvalidParameter(f"{name}{where} must be a finite number, got {float(x[bad][0])!r}")
    return x
