"""The paper's Section IV in MuJoCo, beside the exact law, with the paper's numbers (``tmc-mujoco reproduce``).

Everything here is recomputed: the exact plan from :mod:`tmc_mujoco.core.planner`, every MuJoCo row from its own
:class:`~tmc_mujoco.result.RunResult` by :func:`tmc_mujoco.metrics.move_metrics`. The only numbers typed in by hand are
the paper's reported values, all in :data:`PAPER_REPORTED` (:mod:`.paper`).

Setting (paper Section IV): ``models/paper_axis.xml`` (a = 1, b = 2, u_max = 3), RK4 at 1 ms, 20 s, x0 = (-3, 5),
reference eq. (25) (2 on [0, 8), 3 on [8, 12), 0 on [12, 20)). Tables 1 and 2 use the interval 0 < t < 8, the
first move (target 2).

Outputs in ``out`` (default ``out/reproduce/``): ``report.md``, ``report.json`` (schema in :func:`reproduce`),
``figures/*.png`` (the paper's figures redrawn from the runs, linked from ``report.md``; :mod:`.figures`) and
``runs/<run>.rrd``, one recording per MuJoCo run.

Needs the ``control`` extra (scipy for the root finding and the unbounded ODE, python-control for the LQR design):
without it, :func:`reproduce` raises :class:`MissingExtraError` before writing anything. The figures need
matplotlib (the ``plot`` extra; python-control depends on it, so the ``control`` extra brings it): without it, the
same error naming the ``plot`` extra, unless ``figures=False``. ``horizon`` is the simulated time of every run,
finite, in (0, :data:`MAX_HORIZON`] s; reference steps at or after it are dropped, and a row whose event falls after
it says "never".

Modules: :mod:`.paper` (the example and the paper's numbers), :mod:`.choices` (this reproduction's choices),
:mod:`.rows` (a run to a table row), :mod:`.runner` (the scenario and its runs), :mod:`.studies` (the tables and
studies), :mod:`.compare` (ours beside the paper's), :mod:`.figures` (``figures/*.png``), :mod:`.markdown`
(``report.md``), :mod:`.report` (the entry).
"""

from __future__ import annotations

from ...errors import InvalidParameter, MissingExtraError
from .figures import CHATTER_FIGURE_LAWS, require_plot_extra
from .paper import HORIZON, MAX_HORIZON, PAPER_REPORTED
from .report import check_decimate, check_horizon, reproduce, require_control_extra
from .rows import exact_plan_row, run_row
from .runner import paper_scenario

__all__ = [
    "CHATTER_FIGURE_LAWS", "HORIZON", "MAX_HORIZON", "PAPER_REPORTED", "InvalidParameter", "MissingExtraError",
    "check_decimate", "check_horizon", "exact_plan_row", "paper_scenario", "reproduce", "require_control_extra",
    "require_plot_extra", "run_row",
]
