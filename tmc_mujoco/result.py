"""What a simulation run produces: plain arrays that recordings, metrics and summaries consume."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .core.axis import AxisModel, MinTimePlan
from .core.jerk import RateLimitedPlan
from .core.path import PathPlan


@dataclass(frozen=True)
class Move:
    """One reference step of one axis.

    Attributes:
        index: k, counted from 0 per axis.
        t_start, t_end: the interval [s] during which this set-point is commanded.
        x0: measured state ([m], [m/s]) at ``t_start``.
        target: set-point [m].
        plan: the exact plan from ``x0`` under the true axis model (None if x0 is infeasible).
        planned_time: in a synchronized run, the arrival the controllers planned for this move (T_sync, or the
            axis's own negligible T* if it holds); on an axis with a rate limit the third-order T*
            (``rate_plan.duration``); None otherwise.
        final_approach: the controller handed this move to its final approach (the exact law met a plant unlike
            its model and entered a limit cycle; see :class:`~tmc_mujoco.control.exact.ExactSampled`).
        min_ticks: the discrete plant's optimum: the fewest control periods that take ``x0`` exactly to the target
            on the map the simulator steps (:func:`~tmc_mujoco.core.discrete.min_ticks`); None where not computed
            (no plan, a capped or frictional axis, a move longer than the search covers).
        sync_plan: in a synchronized run, the plan the move ran when it is not ``plan``: the true axis with its
            bounds scaled (:class:`~tmc_mujoco.core.sync.SyncPlan`); None otherwise.
        delay: the wait at rest [s] before the move started (``SyncPlan.delays``).
        learned: what the controller had measured of the plant at the move's end (the exact law: ``load``
            [units of u], ``load_blocked``, ``fitted`` a, b, coulomb after a refit, else None; the path law:
            ``lost_input``, ``authority``, ``drift``, see :meth:`~tmc_mujoco.control.path.PathController.learned`);
            None for a controller that measures nothing.
        rate_plan: on an axis with a rate limit, the exact third-order plan from ``x0`` and the input held at
            ``t_start`` (:class:`~tmc_mujoco.core.jerk.RateLimitedPlan`; None if infeasible); None otherwise.
    """

    index: int
    t_start: float
    t_end: float
    x0: tuple[float, float]
    target: float
    plan: MinTimePlan | None
    planned_time: float | None = None
    final_approach: bool = False
    min_ticks: int | None = None
    sync_plan: MinTimePlan | None = None
    delay: float = 0.0
    learned: dict | None = None
    rate_plan: RateLimitedPlan | None = None

    @property
    def executed(self) -> MinTimePlan | None:
        """The plan the move ran: its synchronized one if any, else ``plan`` (it starts ``delay`` after ``t_start``)."""
        return self.sync_plan if self.sync_plan is not None else self.plan


@dataclass(frozen=True)
class AxisTrace:
    """Per-axis signals, one sample per control tick (arrays of shape (N,)).

    ``control`` is the controller's input u (ctrl units above the hold value); the actuator received
    ``control + u_hold``. ``disturbance`` is the external load in units of u: the joint also felt the force
    ``gear * disturbance`` (MuJoCo's ``qfrc_applied``), which the actuator's limits do not clip. ``load_estimate``
    is the steady load [units of u] the controller planned each tick with (the exact law's
    :meth:`~tmc_mujoco.control.exact.ExactSampled.load_trace`), None for a controller that estimates none.
    ``u_rate`` is the axis's input rate bound R [units of u per s] (the scenario's ``u_rate``; ``model`` is the
    plant's second-order model without it), None without one.
    """

    name: str
    joint: str
    model: AxisModel
    u_hold: float
    position: np.ndarray
    velocity: np.ndarray
    control: np.ndarray
    disturbance: np.ndarray
    reference: np.ndarray
    switching: np.ndarray
    moves: tuple[Move, ...]
    load_estimate: np.ndarray | None = None
    u_rate: float | None = None


@dataclass(frozen=True)
class PathTrace:
    """What a path run (a scenario with ``[path]``) adds to its :class:`RunResult`.

    Attributes:
        plan: the plan on the plant's own models, their dry friction taken off their bounds along each segment
            (``t_line = plan.duration``).
        controller_plan: the plan the path law tracked (:attr:`~tmc_mujoco.control.path.PathController.plan`), on
            the continuous twins of its one-tick maps (positions ``x - L*v``, velocities ``kappa*v``).
        t_start: start of the move [s].
        step_time: time of every physics step [s], shape (M,); step_pos: the tool (axis positions) there [m],
            shape (M, n_axes).
        deviation: the tool's distance from the polyline at every physics step [m], shape (M,).
        max_deviation: its maximum [m]; held_bound: the bound under a held input [m]
            (:func:`~tmc_mujoco.control.path.held_deviation_bound`).
        replans: how often the law re-planned from the projected state (a bound was exceeded, or an axis showed
            less damping than its model).
    """

    plan: PathPlan
    controller_plan: PathPlan
    t_start: float
    step_time: np.ndarray
    step_pos: np.ndarray
    deviation: np.ndarray
    max_deviation: float
    held_bound: float
    replans: int


@dataclass(frozen=True)
class GeomInfo:
    """A box-like visual of a body, in the body frame: MuJoCo geom type name, half sizes [m], pose, rgba."""

    body: str
    name: str
    kind: str
    size: tuple[float, float, float]
    pos: tuple[float, float, float]
    quat: tuple[float, float, float, float]
    rgba: tuple[float, float, float, float]


@dataclass(frozen=True)
class RunResult:
    """A finished run. ``time`` has shape (N,): the control ticks, plus the final time.

    ``qpos``/``qvel``/``ctrl``: (N, nq) / (N, nv) / (N, nu); ``body_pos``/``body_quat``: (N, nbody, 3/4), world
    frame, quaternions w-x-y-z, for ``body_names``; ``body_parents`` gives the kinematic tree.
    """

    scenario: str
    model_path: str
    controller: str
    timestep: float
    control_period: float
    duration: float
    time: np.ndarray
    qpos: np.ndarray
    qvel: np.ndarray
    ctrl: np.ndarray
    axes: dict[str, AxisTrace]
    body_names: tuple[str, ...] = ()
    body_parents: tuple[int, ...] = ()  # index into body_names of each body's parent (-1 for the root)
    body_pos: np.ndarray = field(default_factory=lambda: np.zeros((0, 0, 3)))
    body_quat: np.ndarray = field(default_factory=lambda: np.zeros((0, 0, 4)))
    geoms: tuple[GeomInfo, ...] = ()
    #: A path run's plan, tool path and deviation; None for a run without ``[path]``.
    path: PathTrace | None = None
