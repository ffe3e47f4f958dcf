"""The default blueprint shipped with a recording: the gantry in 3D beside, per axis, its plots and phase plane."""

from __future__ import annotations

import rerun.blueprint as rrb

from ..result import RunResult
from .entities import TIMELINE, entity, shows_load


def trajectory_time_range() -> rrb.VisibleTimeRanges:
    """Visible time range of ``phase/{axis}/trajectory`` in the default blueprint: ``(-inf, cursor]`` on sim_time."""
    return rrb.VisibleTimeRanges(
        timeline=TIMELINE,
        start=rrb.TimeRangeBoundary.infinite(),
        end=rrb.TimeRangeBoundary.cursor_relative(seconds=0.0),
    )


def default_blueprint(result: RunResult, with_camera: bool) -> rrb.Blueprint:
    """The layout: 3D gantry (and camera) and events on the left; per axis of ``result.axes``, a row of four time
    series (position and reference, velocity, control, switching function; the input's rate and its bound on an
    axis with a rate limit; the load applied and estimated where :func:`~tmc_mujoco.viz.entities.shows_load`) and
    the phase plane on the right."""
    rows = []
    for name, trace in result.axes.items():
        plots = entity("plots", name)
        series = rrb.Vertical(
            rrb.TimeSeriesView(
                origin=plots, contents=["$origin/position", "$origin/reference"], name=f"{name}: position [m]"
            ),
            rrb.TimeSeriesView(origin=plots, contents=["$origin/velocity", "$origin/v_max/**"],
                               name=f"{name}: velocity [m/s]"),
            rrb.TimeSeriesView(origin=plots, contents=["$origin/control"], name=f"{name}: control u"),
            *([rrb.TimeSeriesView(origin=plots, contents=["$origin/rate", "$origin/u_rate/**"],
                                  name=f"{name}: rate du/dt [u/s]")] if trace.u_rate is not None else []),
            rrb.TimeSeriesView(origin=plots, contents=["$origin/switching_function"], name=f"{name}: s [m]"),
            *([rrb.TimeSeriesView(origin=plots, contents=["$origin/load/**"],
                                  name=f"{name}: load [u]: applied, estimated")] if shows_load(trace) else []),
        )
        phase_root = entity("phase", name)
        phase = rrb.Spatial2DView(
            origin=phase_root,
            name=f"{name}: phase plane (x1 [m], x2 [m/s])",
            # The trajectory shows every point from the start of the run up to the time cursor; everything else
            # (state, curves, points) stays latest-at.
            overrides={f"/{phase_root}/trajectory": trajectory_time_range()},
        )
        rows.append(rrb.Horizontal(series, phase, column_shares=[3, 2]))
    if result.path is not None:
        rows.insert(0, path_row())
    left = [rrb.Spatial3DView(origin="world", contents=["+ $origin/**", "- /world/camera"], name="gantry")]
    if with_camera:
        left.append(rrb.Spatial2DView(origin="world/camera", name="camera"))
    left.append(rrb.TextLogView(origin="events", name="events"))
    return rrb.Blueprint(
        rrb.Horizontal(rrb.Vertical(*left), rrb.Vertical(*rows), column_shares=[2, 3]),
        collapse_panels=True,
    )


def path_row() -> rrb.Horizontal:
    """A path run's row (:mod:`tmc_mujoco.viz.path`): path speed against the plan, the deviation from the path, and
    the (s, v) phase plane with both envelopes' switching curves."""
    series = rrb.Vertical(
        rrb.TimeSeriesView(origin="plots/path", contents=["$origin/speed", "$origin/speed_planned"],
                           name="path speed v [m/s]: measured, planned"),
        rrb.TimeSeriesView(origin="plots/path", contents=["$origin/deviation", "$origin/held_bound"],
                           name="distance from the path [m]"),
    )
    phase = rrb.Spatial2DView(origin="phase/path", name="path phase plane (s [m], v [m/s])",
                              overrides={"/phase/path/trajectory": trajectory_time_range()})
    return rrb.Horizontal(series, phase, column_shares=[3, 2])
