"""Per-move figures computed from a :class:`RunResult` alone: arrival, settling, peaks, switch counts.

Arrival, precisely: a move's samples are the control ticks from its start up to and including the tick where the
next set-point begins (the last tick of the run for the last move; :func:`move_slice`). A sample is *inside* when
``|x1 - target| <= tol_pos`` and ``|x2| <= tol_vel`` (both, at the tick). The arrival time is the time, from the
move's start, of the first sample after which every sample of the move is inside; None if the last sample is
outside. It is a property of the samples alone: it does not depend on the run's length as long as the state stays
inside the band, and any sample outside the band, however brief and however late, moves it past that sample (a
correction that leaves the band is a departure, not noise).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .result import AxisTrace, Move, RunResult

TOL_POS = 1e-6  # [m]
TOL_VEL = 1e-6  # [m/s]


@dataclass(frozen=True)
class MoveMetrics:
    """Figures of one move; times are measured from the move's start [s].

    Attributes:
        analytic_time: the planned arrival: T* from the state at the move's start, or in a synchronized run the
            common time T_sync (None if the state is infeasible).
        own_time: T* of the axis alone from that state (None if infeasible).
        arrival_time: first time after which |x1 - target| <= tol_pos and |x2| <= tol_vel hold to the end of the
            move (None if never).
        settling_time: first time after which x1 stays within ``band`` (fraction of the step size) of the target.
        switches: sign changes of u (relative to the hold input) before arrival (all of them if no arrival).
        switches_after: sign changes of u after arrival.
        peak_output: the extreme of x1 in the direction of the move [m].
        peak_control: max |u|.
        final_error: (x1 - target, x2) at the move's last sample.
    """

    axis: str
    index: int
    t_start: float
    x0: tuple[float, float]
    target: float
    analytic_time: float | None
    own_time: float | None
    arrival_time: float | None
    settling_time: float | None
    switches: int
    switches_after: int
    peak_output: float
    peak_control: float
    final_error: tuple[float, float]


def sign_changes(u: np.ndarray) -> int:
    """Number of sign changes in ``u``, zeros skipped (0 is the hold input, not a sign)."""
    sg = np.sign(np.asarray(u, dtype=float))
    sg = sg[sg != 0]
    return int(np.count_nonzero(sg[1:] != sg[:-1]))


def first_time_within(time, inside) -> float | None:
    """First ``time[i]`` from which ``inside[i:]`` is all true; None if the last sample is outside."""
    inside = np.asarray(inside, dtype=bool)
    if inside.size == 0 or not inside[-1]:
        return None
    outside = np.flatnonzero(~inside)
    return float(time[0] if outside.size == 0 else time[outside[-1] + 1])


def move_slice(result: RunResult, move: Move) -> slice:
    """Samples of a move: from its start tick up to and including the tick where the next set-point begins
    (the state reached under this move's last input); the final sample of the run for the last move."""
    period = result.control_period
    k0 = int(round(move.t_start / period))
    k1 = int(round(move.t_end / period))
    return slice(k0, min(k1, len(result.time) - 1) + 1)


def move_metrics(result: RunResult, axis: AxisTrace, move: Move, tol_pos=TOL_POS, tol_vel=TOL_VEL,
                 band=0.02, window: tuple[float, float] | None = None) -> MoveMetrics:
    """Metrics of one move; ``window`` (absolute times [s]) optionally restricts the samples used."""
    sl = move_slice(result, move)
    t = result.time[sl] - move.t_start
    x = axis.position[sl]
    v = axis.velocity[sl]
    u = axis.control[sl]
    if window is not None:
        keep = (t + move.t_start >= window[0]) & (t + move.t_start <= window[1])
        t, x, v, u = t[keep], x[keep], v[keep], u[keep]
    err = x - move.target
    arrived = (np.abs(err) <= tol_pos) & (np.abs(v) <= tol_vel)
    arrival = first_time_within(t, arrived)
    step = abs(move.target - move.x0[0])
    settling = first_time_within(t, np.abs(err) <= band * step) if step > 0 else 0.0
    # The control at the last sample is the next move's first input when one follows; it is not part of this move.
    u_move = u[:-1] if len(u) > 1 else u
    if arrival is None:
        before, after = sign_changes(u_move), 0
    else:
        i_arr = int(np.searchsorted(t, arrival))
        before, after = sign_changes(u_move[: i_arr + 1]), sign_changes(u_move[i_arr:])
    own = None if move.plan is None else move.plan.duration
    up = move.target >= move.x0[0]
    peak = float(np.max(x) if up else np.min(x))
    return MoveMetrics(
        axis=axis.name,
        index=move.index,
        t_start=move.t_start,
        x0=move.x0,
        target=move.target,
        analytic_time=move.planned_time if move.planned_time is not None else own,
        own_time=own,
        arrival_time=arrival,
        settling_time=settling,
        switches=before,
        switches_after=after,
        peak_output=peak,
        peak_control=float(np.max(np.abs(u_move))),
        final_error=(float(err[-1]), float(v[-1])),
    )


def run_metrics(result: RunResult, **kw) -> dict[str, list[MoveMetrics]]:
    """Metrics of every move of every axis."""
    return {name: [move_metrics(result, ax, mv, **kw) for mv in ax.moves] for name, ax in result.axes.items()}


def not_arrived(metrics: dict[str, list[MoveMetrics]]) -> list[tuple[str, int]]:
    """``(axis, move index)`` of every move whose arrival time is None (it did not stay at its target to the move's
    end, or its start had no T*), in the order of ``metrics``; empty when every move arrived."""
    return [(name, mm.index) for name, mms in metrics.items() for mm in mms if mm.arrival_time is None]
