"""The project's two root finders, each as a scalar form (plain floats) and an array form (numpy, elementwise).

* :func:`newton_f` / :func:`newton`: safeguarded Newton on an *increasing* function inside a bracket ``[lo, hi]``
  (``hi`` may be +inf). The bracket shrinks with the sign of every evaluated value; a Newton point that is not
  finite or falls outside the bracket is replaced by bisection (or, while ``hi`` is infinite, by the expansion
  ``2*max(lo, x) + 1``). A decreasing function is handled by negating the value and the slope (exact in floating
  point).
* :func:`illinois_f` / :func:`illinois`: a bracketed method on two ends of opposite sign, Illinois (modified regula
  falsi: the value kept at an end that survives two steps in a row is halved) with bisection where the secant
  point leaves the bracket, or plain bisection.

Semantics shared by both forms, so that the array form equals the scalar form elementwise for the same function:

* a value ``f < 0`` moves the lower end (Newton) or counts as the negative side (bracketed); any other value,
  nan included, counts as "at or above the root";
* a zero value ends the iteration at that point;
* the bracket updates use ``max(lo, x)`` and ``min(hi, x)`` with Python's rule for nan (the bracket is kept).

The array forms evaluate the function only at the elements not yet converged: ``fun(x, idx)`` gets the iterates
and their indices into the batch, so the cost follows the slowest few elements, not the size of the batch.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from ..errors import InvalidParameter

EPS = 2.220446049250313e-16  # float64 machine epsilon (numpy.finfo(float).eps)
# Relative step (and bracket width) below which Newton has converged: a few ulps of the root.
NEWTON_RTOL = 4.0 * EPS
MAX_NEWTON = 100


# --- safeguarded Newton ----------------------------------------------------------------------------------------


def newton_f(
    fun: Callable[[float], tuple[float, float]],
    x: float,
    lo: float,
    hi: float,
    *,
    rtol: float = NEWTON_RTOL,
    final_small_step: bool = False,
    inclusive: bool = False,
    stop: Callable[[float, float, float, float], bool] | None = None,
    max_iter: int = MAX_NEWTON,
) -> float:
    """Root of an increasing scalar function by safeguarded Newton inside ``[lo, hi]``.

    Args:
        fun: ``fun(x) -> (f, df)``, the value and slope at ``x``.
        x: start, inside the bracket.
        lo, hi: the bracket; ``hi`` may be ``math.inf`` (the bracket is then expanded until a value >= 0 is met).
        rtol: the iteration stops when a step moves ``x`` by at most ``rtol*|x_new|`` or the (finite) bracket is
            narrower than ``rtol*hi``.
        final_small_step: a Newton step of at most ``rtol*|x|`` is taken and ends the iteration even where it lands
            on or outside the bracket (the bracket test would replace it by a bisection step when the root sits on
            an end of the bracket to rounding).
        inclusive: a Newton point on an end of the bracket is accepted (by default it must lie strictly inside).
        stop: ``stop(x, x_new, lo, hi) -> bool`` replaces the stopping rule of ``rtol``.
        max_iter: at most this many evaluations.

    Returns:
        The last iterate: the root to the stopping rule, or after ``max_iter`` evaluations.
    """
    for _ in range(max_iter):
        f, df = fun(x)
        if f == 0.0:
            return x
        if f < 0.0:
            lo = max(lo, x)
        else:
            hi = min(hi, x)
        # IEEE division, without Python's ZeroDivisionError: a zero slope gives no Newton point.
        step = f / df if df != 0.0 else math.nan
        new = x - step
        if final_small_step and abs(step) <= rtol * abs(x):
            return new
        inside = lo <= new <= hi if inclusive else lo < new < hi
        if not (inside and math.isfinite(new)):
            new = 0.5 * (lo + hi) if math.isfinite(hi) else 2.0 * max(lo, x) + 1.0
        if stop is not None:
            if stop(x, new, lo, hi):
                return new
        elif abs(new - x) <= rtol * abs(new) or (math.isfinite(hi) and hi - lo <= rtol * hi):
            return new
        x = new
    return x


def newton(
    fun: Callable[[np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray]],
    x: np.ndarray,
    lo: np.ndarray,
    hi: np.ndarray,
    *,
    rtol: float = NEWTON_RTOL,
    final_small_step: bool = False,
    inclusive: bool = False,
    stop: Callable[[np.ndarray, np.ndarray, np.ndarray, np.ndarray], np.ndarray] | None = None,
    max_iter: int = MAX_NEWTON,
) -> np.ndarray:
    """Array form of :func:`newton_f`: each element of ``x`` (shape (n,)) iterates on its own bracket.

    Args:
        fun: ``fun(x, idx) -> (f, df)`` at the iterates ``x`` of the batch elements ``idx`` (both shape (k,)).
        x, lo, hi: starts and brackets, shape (n,) (not modified).
        rtol, final_small_step, inclusive, max_iter: as for :func:`newton_f`.
        stop: elementwise ``stop(x, x_new, lo, hi) -> bool array``, replacing the rule of ``rtol``.

    Returns:
        The roots, shape (n,); equal elementwise to :func:`newton_f` on the same function.
    """
    x = np.array(x, dtype=float)
    lo = np.array(lo, dtype=float)
    hi = np.array(hi, dtype=float)
    idx = np.arange(x.size)
    for _ in range(max_iter):
        every = idx.size == x.size  # no element converged yet: the arrays themselves, no gather and scatter
        xs, los, his = (x, lo, hi) if every else (x[idx], lo[idx], hi[idx])
        f, df = fun(xs, idx)
        below = f < 0.0
        los = np.where(below & (xs > los), xs, los)
        his = np.where(~below & (xs < his), xs, his)
        with np.errstate(invalid="ignore", divide="ignore"):
            step = f / df  # a zero slope gives an infinite or nan step: no Newton point, as in the scalar form
            newton_x = xs - step
            if inclusive:
                inside = (newton_x >= los) & (newton_x <= his)
            else:
                inside = (newton_x > los) & (newton_x < his)
            newton_ok = inside & np.isfinite(newton_x)
            if newton_ok.all():  # the common case once close: no bisection or expansion point needed
                x_new = newton_x
            else:
                fallback = np.where(
                    np.isfinite(his), 0.5 * (los + his), 2.0 * np.where(xs > los, xs, los) + 1.0
                )
                x_new = np.where(newton_ok, newton_x, fallback)
            zero = f == 0.0
            done = zero
            if final_small_step:
                small = np.abs(step) <= rtol * np.abs(xs)
                x_new = np.where(small, newton_x, x_new)
                done = done | small
            x_new = np.where(zero, xs, x_new)
            if stop is not None:
                converged = done | stop(xs, x_new, los, his)
            else:
                converged = (
                    done
                    | (np.abs(x_new - xs) <= rtol * np.abs(x_new))
                    | (np.isfinite(his) & (his - los <= rtol * his))
                )
        if every:
            x, lo, hi = x_new, los, his
        else:
            x[idx], lo[idx], hi[idx] = x_new, los, his
        idx = idx[~converged]
        if idx.size == 0:
            break
    return x


# --- bracketed: Illinois / bisection ---------------------------------------------------------------------------


def _check_bracket(f_pos, f_neg) -> None:
    f_pos, f_neg = np.asarray(f_pos, dtype=float), np.asarray(f_neg, dtype=float)
    bad = ~(f_pos > 0.0) | (f_neg > 0.0)
    if np.any(bad):
        i = np.flatnonzero(bad.ravel())[0] if bad.ndim else 0
        fp, fn = np.broadcast_to(f_pos, bad.shape).ravel(), np.broadcast_to(f_neg, bad.shape).ravel()
        raise InvalidParameter(
            f"a bracketed root needs f(x_pos) > 0 >= f(x_neg), got f(x_pos) = {float(fp[i])!r} and "
            f"f(x_neg) = {float(fn[i])!r}" + (f" at element {i}" if bad.ndim else "")
        )


def illinois_f(
    fun: Callable[[float], float],
    x_pos: float,
    f_pos: float,
    x_neg: float,
    f_neg: float,
    *,
    xtol: float = 0.0,
    rtol: float = 0.0,
    ftol: float = 0.0,
    bisect: bool = False,
    secant_from: str = "negative",
    latest: str | None = None,
    inclusive: bool = False,
    max_iter: int = 100,
) -> tuple[float, bool]:
    """Root of a scalar function between an end with ``f > 0`` and an end with ``f <= 0`` (in either order).

    Each step evaluates one point: the false-position point of the two ends (Illinois) or their midpoint
    (``bisect``); a secant point that is not inside the bracket is replaced by the midpoint. The new point replaces
    the end of its sign; when it replaces the same end as the step before, the value kept at the other end is
    halved (Illinois), so that end moves too and convergence stays superlinear.

    Args:
        fun: ``fun(x) -> f``.
        x_pos, f_pos: the end with a value > 0 (+inf allowed: an infeasible end) and that value.
        x_neg, f_neg: the end with a value <= 0 and that value.
        xtol, rtol: the iteration stops once the bracket is at most ``max(xtol, rtol*max(|x_pos|, |x_neg|))``
            wide, checked before each step.
        ftol: the iteration stops at a point whose value is at most ``ftol`` in magnitude.
        bisect: midpoint steps only.
        secant_from: the end the false-position formula is written from: ``"negative"`` (the end with f <= 0)
            or ``"latest"`` (the end evaluated last).
        latest: which end (``"pos"``, ``"neg"``) the caller evaluated last, or None: then the first step never
            halves a value.
        inclusive: a secant point on an end is accepted; otherwise it must lie strictly inside, and a step that
            lands on an end (a bracket one ulp wide) ends the iteration.
        max_iter: at most this many evaluations.

    Returns:
        ``(x, converged)``: the last evaluated point (Illinois) or the midpoint of the final bracket (bisection),
        and False if ``max_iter`` evaluations did not meet a stopping rule.

    Raises:
        InvalidParameter: the ends do not bracket a sign change (``f_pos > 0 >= f_neg`` fails; a nan ``f_neg``
            counts as <= 0, as every value that is not > 0 does).
    """
    if not f_pos > 0.0 or f_neg > 0.0:
        _check_bracket(f_pos, f_neg)
    last = 1 if latest == "pos" else (-1 if latest == "neg" else 0)
    from_latest = secant_from == "latest"
    for _ in range(max_iter):
        mid = 0.5 * (x_pos + x_neg)
        if abs(x_pos - x_neg) <= max(xtol, rtol * max(abs(x_pos), abs(x_neg))):
            return (mid if bisect else (x_pos if last == 1 else x_neg)), True
        if bisect:
            new = mid
        else:
            if from_latest and last == 1:
                new = x_pos - f_pos * (x_pos - x_neg) / (f_pos - f_neg)
            else:
                new = x_neg - f_neg * (x_neg - x_pos) / (f_neg - f_pos)
            a, b = (x_pos, x_neg) if x_pos < x_neg else (x_neg, x_pos)
            # an infinite end makes the secant point the other end itself: bisect instead
            if not (a <= new <= b if inclusive else a < new < b) or not math.isfinite(f_pos - f_neg):
                new = mid
        if not inclusive and (new == x_pos or new == x_neg):
            return (mid if bisect else (x_pos if last == 1 else x_neg)), True
        fn = fun(new)
        if abs(fn) <= ftol:
            return new, True
        if fn > 0.0:
            x_pos, f_pos = new, fn
            if last == 1:
                f_neg *= 0.5
            last = 1
        else:
            x_neg, f_neg = new, fn
            if last == -1:
                f_pos *= 0.5
            last = -1
    if bisect:
        return 0.5 * (x_pos + x_neg), False
    return (x_pos if last == 1 else x_neg), False


def illinois(
    fun: Callable[[np.ndarray, np.ndarray], np.ndarray],
    x_pos: np.ndarray,
    f_pos: np.ndarray,
    x_neg: np.ndarray,
    f_neg: np.ndarray,
    *,
    xtol: float = 0.0,
    rtol: float = 0.0,
    ftol: float = 0.0,
    bisect: bool = False,
    secant_from: str = "negative",
    latest: str | None = None,
    inclusive: bool = False,
    max_iter: int = 100,
) -> tuple[np.ndarray, np.ndarray]:
    """Array form of :func:`illinois_f`: each element (shape (n,)) iterates on its own bracket.

    Args:
        fun: ``fun(x, idx) -> f`` at the points ``x`` of the batch elements ``idx`` (both shape (k,)).
        x_pos, f_pos, x_neg, f_neg: the ends and their values, shape (n,) (not modified).
        xtol, rtol, ftol, bisect, secant_from, latest, inclusive, max_iter: as for :func:`illinois_f`.

    Returns:
        ``(x, converged)``, shape (n,) each; equal elementwise to :func:`illinois_f` on the same function.

    Raises:
        InvalidParameter: some element's ends do not bracket a sign change.
    """
    _check_bracket(f_pos, f_neg)
    xp, fp = np.array(x_pos, dtype=float), np.array(f_pos, dtype=float)
    xn, fn_ = np.array(x_neg, dtype=float), np.array(f_neg, dtype=float)
    n = xp.size
    last = np.full(n, 1 if latest == "pos" else (-1 if latest == "neg" else 0))
    out = np.full(n, np.nan)
    converged = np.zeros(n, dtype=bool)
    idx = np.arange(n)

    def result(sel):
        mid = 0.5 * (xp[sel] + xn[sel])
        return mid if bisect else np.where(last[sel] == 1, xp[sel], xn[sel])

    with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
        for _ in range(max_iter):
            p, q, f_p, f_q, lst = xp[idx], xn[idx], fp[idx], fn_[idx], last[idx]
            mid = 0.5 * (p + q)
            # Python's max() rule (the first argument unless the second is larger), as in the scalar form.
            size = np.where(np.abs(q) > np.abs(p), np.abs(q), np.abs(p))
            tol = np.where(rtol * size > xtol, rtol * size, xtol)
            narrow = np.abs(p - q) <= tol
            if bisect:
                new = mid
            else:
                from_pos = (lst == 1) if secant_from == "latest" else np.zeros(idx.size, dtype=bool)
                new = np.where(from_pos, p - f_p * (p - q) / (f_p - f_q), q - f_q * (q - p) / (f_q - f_p))
                a, b = np.where(p < q, p, q), np.where(p < q, q, p)
                inside = (a <= new) & (new <= b) if inclusive else (a < new) & (new < b)
                new = np.where(inside & np.isfinite(f_p - f_q), new, mid)
            on_end = np.zeros(idx.size, dtype=bool) if inclusive else (new == p) | (new == q)
            stopped = narrow | on_end
            if stopped.any():
                sel = idx[stopped]
                out[sel], converged[sel] = result(sel), True
            keep = ~stopped
            idx, new = idx[keep], new[keep]
            if idx.size == 0:
                break
            fv = fun(new, idx)
            root = np.abs(fv) <= ftol
            out[idx[root]], converged[idx[root]] = new[root], True
            pos = fv > 0.0
            lst = last[idx]
            fn_[idx] = np.where(pos & (lst == 1), 0.5 * fn_[idx], fn_[idx])
            fp[idx] = np.where(~pos & (lst == -1), 0.5 * fp[idx], fp[idx])
            xp[idx] = np.where(pos, new, xp[idx])
            fp[idx] = np.where(pos, fv, fp[idx])
            xn[idx] = np.where(pos, xn[idx], new)
            fn_[idx] = np.where(pos, fn_[idx], fv)
            last[idx] = np.where(pos, 1, -1)
            idx = idx[~root]
            if idx.size == 0:
                break
    if idx.size:
        out[idx] = result(idx)
    return out, converged
