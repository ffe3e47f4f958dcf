"""The switching curves a recording or a figure draws: sampled from an axis model, no rerun or matplotlib here."""

from __future__ import annotations

import numpy as np

from ..core import planner
from ..result import AxisTrace

# Samples per branch of a drawn switching curve.
CURVE_SAMPLES = 256


def curve_velocities(trace: AxisTrace, velocities: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Velocity samples [m/s] of the two branches of a drawn switching curve: ``(v <= 0, v >= 0)``.

    The range covers ``velocities`` with a 20 % margin and at least a little around 0, clipped strictly inside the
    feasible band (the curve runs off to infinity on its edges, a > 0).
    """
    v_lo = float(np.min(velocities)) if velocities.size else 0.0
    v_hi = float(np.max(velocities)) if velocities.size else 0.0
    margin = 0.2 * (v_hi - v_lo)
    around0 = max(0.2 * max(abs(v_lo), abs(v_hi)), 1e-3)
    v_lo = min(v_lo - margin, -around0)
    v_hi = max(v_hi + margin, around0)
    band_lo, band_hi = trace.model.velocity_bounds
    if np.isfinite(band_lo) and np.isfinite(band_hi):
        inset = 1e-3 * (band_hi - band_lo)
        v_lo = max(v_lo, band_lo + inset)
        v_hi = min(v_hi, band_hi - inset)
    cap = trace.model.v_max
    if np.isfinite(cap):  # the branches end at the cap: no move brakes from beyond it
        v_lo, v_hi = max(v_lo, -cap), min(v_hi, cap)
    return np.linspace(v_lo, 0.0, CURVE_SAMPLES), np.linspace(0.0, v_hi, CURVE_SAMPLES)


def switching_curve(trace: AxisTrace, target: float, v: np.ndarray, model=None) -> np.ndarray:
    """Points ``(x1 [m], x2 [m/s])`` of the switching curve through ``(target, 0)`` at velocities ``v``; (M, 2).

    ``model``: the axis model whose curve it is (default the trace's; a synchronized move's is its scaled one, the
    axis of ``Move.executed``). With friction the branches brake with ``A_pos + F`` (v < 0) and ``A_neg - F``
    (v > 0): shifted toward the target.
    """
    m = trace.model if model is None else model
    acc_pos, acc_neg = m.braking_accelerations if m.limited else (m.acc_pos, m.acc_neg)
    x1 = target + planner.curve_position(m.a, acc_pos, acc_neg, v)
    return np.stack([x1, v], axis=-1)


def move_indices(time: np.ndarray, move) -> np.ndarray:
    """Indices of the ticks in ``[t_start, t_end]`` of a move."""
    return np.flatnonzero((time >= move.t_start) & (time <= move.t_end))
