"""``figures/*.png``: the paper's Section IV figures redrawn from the reproduction's own MuJoCo runs.

Which run goes into which figure is decided here, by the runs' names (:mod:`.studies`); the drawing is
:mod:`tmc_mujoco.viz.figures`. Every figure is staged like the other outputs: a temporary file until the whole
reproduction is done.
"""

from __future__ import annotations

import contextlib
from dataclasses import dataclass
from pathlib import Path

from ...atomic import atomic_path
from ...errors import MissingExtraError
from .choices import CHATTER_PERIODS
from .paper import DISTURBANCE, WINDOW

#: The laws of the chattering figure (variant names of the study), one row each; the other tanh gains are in the
#: table only, since k = 10 and 1000 draw the same picture as k = 100.
CHATTER_FIGURE_LAWS = ("paper-sgn", "paper-tanh-k100", "paper-band-k100", "paper-sat", "ptos", "exact-sampled")


@dataclass(frozen=True)
class FigureFile:
    """One figure of the report: its path relative to the output folder and what it shows."""

    path: str
    caption: str


def require_plot_extra(skip: str = "figures=False") -> None:
    """Raise :class:`MissingExtraError` (one line, naming the extra and ``skip``) unless matplotlib imports."""
    from ...viz.figures import figure_class

    try:
        figure_class()
    except MissingExtraError:
        raise MissingExtraError(f"reproduce draws figures with matplotlib: pip install 'tmc_mujoco[plot]' "
                                f"(or {skip} for a report without them)") from None


def _chatter_name(variant: str, period: float) -> str:
    return f"chatter_{variant}_{period * 1e3:g}ms"


def _specs(runs: dict) -> list[tuple[str, str, object]]:
    """(file name, caption, a function drawing the figure) of every figure whose runs are in ``runs``."""
    from ...viz import figures as vf

    t1 = {"exact law (MuJoCo, 1 ms)": runs["table1_exact-sampled"],
          "paper's law (26), tanh k = 100": runs["table1_paper-law"],
          "LQR eq. (27), saturated": runs["table1_lqr-eq27-saturated"]}
    out = [
        ("phase_portrait.png",
         "Phase portrait (paper Fig. 6, with Fig. 3's curve): the first move under the exact law, the paper's law "
         "and LQR, the exact switching curve (23) and the series-truncated one (21), and the error of the "
         "truncation.",
         lambda: vf.phase_portrait_figure(t1, window=WINDOW, title="phase portrait, 0 < t < 8 s")),
        ("responses.png",
         "State and input responses (paper Figs. 4, 5 and 7): output and reference, velocity, input and switching "
         "function of the exact law against LQR eq. (27) (saturated by the actuator) and the designed LQR.",
         lambda: vf.responses_figure({"exact law": runs["table1_exact-sampled"],
                                      "LQR eq. (27), saturated": runs["table1_lqr-eq27-saturated"],
                                      "LQR designed": runs["table1_lqr-designed"]},
                                     title="exact law against LQR, whole horizon")),
        ("table2.png",
         "Table 2's runs (paper Figs. 8 and 9): output and input of both laws, nominal, under the disturbance and "
         "the +20 % model error (uncertain), and each effect alone; grey: the disturbance.",
         lambda: vf.robustness_figure(
             {law: {"nominal": runs[f"table1_{law}"],
                    **{case: runs[f"table2_{law}_{case}"] for case in ("uncertain", "disturbance-only",
                                                                       "mismatch-only")}}
              for law in ("paper-law", "exact-sampled")},
             shade=(DISTURBANCE["start"], DISTURBANCE["stop"]), window=WINDOW,
             title="disturbance and model error, 0 < t < 8 s")),
    ]
    if _chatter_name(CHATTER_FIGURE_LAWS[0], CHATTER_PERIODS[0]) in runs:
        grid = {law: {p: runs[_chatter_name(law, p)] for p in CHATTER_PERIODS} for law in CHATTER_FIGURE_LAWS}
        out.append(("chattering.png",
                    "Chattering (paper Remark 1): the input of sgn (24), tanh (26) as written and as probably "
                    "meant, a sat boundary layer, PTOS and the exact law at 1, 5 and 10 ms.",
                    lambda: vf.chattering_figure(grid, window=WINDOW, title="the input u(t), 0 < t < 8 s")))
    return out


def write_figures(runs: dict, out: Path, stage: contextlib.ExitStack) -> list[FigureFile]:
    """Draw the figures from ``runs`` ({run name: RunResult}) to ``out/figures/``, each staged in ``stage``.

    Returns:
        The figures written, in the report's order.
    """
    from ...viz.figures import save

    written = []
    for name, caption, draw in _specs(runs):
        rel = f"figures/{name}"
        tmp = stage.enter_context(atomic_path(out / rel))
        save(draw(), tmp, "png")
        written.append(FigureFile(rel, caption))
    return written
