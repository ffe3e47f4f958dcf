"""The run figure: a legend entry for every kind of mark each panel draws, the disturbances shaded where the
scenario puts them, and the tool path panels for a gantry (``move``'s figure)."""

import numpy as np
import pytest

import tmc_mujoco as tmc
from tmc_mujoco.cli import main

pytest.importorskip("matplotlib")
from tmc_mujoco.viz.figures import run_figure  # noqa: E402

SCENARIO = """
model = "paper_axis"
duration = 6.0
control_period = 0.001
controller = "exact"
[axes.x]
initial = [-3.0, 5.0]
reference = [[0.0, 2.0], [4.0, 2.2]]
[[disturbances]]
axis = "x"
start = 1.0
stop = 1.5
amplitude = 0.5
"""


@pytest.fixture(scope="module")
def disturbed(tmp_path_factory):
    path = tmp_path_factory.mktemp("scen") / "disturbed.toml"
    path.write_text(SCENARIO)
    return tmc.run(tmc.load_scenario(str(path)))


def _style(artist):
    if hasattr(artist, "get_marker"):
        return ("line", artist.get_color(), artist.get_linestyle(), artist.get_marker())
    return ("patch", tuple(np.round(artist.get_facecolor(), 3)))


def _assert_every_mark_in_the_legend(ax):
    legend = ax.get_legend()
    assert legend is not None, ax.get_title()
    labelled = {_style(a) for a in [*ax.get_lines(), *ax.patches] if not a.get_label().startswith("_")}
    named = {t.get_text() for t in legend.get_texts()}
    assert named == {a.get_label() for a in [*ax.get_lines(), *ax.patches] if not a.get_label().startswith("_")}
    for a in [*ax.get_lines(), *ax.patches]:
        if a.get_label().startswith("_"):
            zero_line = hasattr(a, "get_ydata") and np.all(np.asarray(a.get_ydata(), dtype=float) == 0.0)
            assert zero_line or _style(a) in labelled, (ax.get_title(), _style(a))


def test_every_mark_has_a_legend_entry_and_disturbances_are_shaded(disturbed):
    fig = run_figure(disturbed)
    axes = [ax for ax in fig.get_axes() if ax.get_visible()]
    assert len(axes) == 4
    for ax in axes:
        _assert_every_mark_in_the_legend(ax)
    for ax in axes[1:]:
        spans = [p for p in ax.patches if p.get_label() == "disturbance"]
        assert len(spans) == 1, ax.get_title()
        span = spans[0]
        # the scenario's [start, stop)
        assert (span.get_x(), span.get_x() + span.get_width()) == pytest.approx((1.0, 1.5), abs=1e-12)
        labels = {t.get_text() for t in ax.get_legend().get_texts()}
        assert {"switch (plan)", "arrival (measured)", "disturbance"} <= labels, labels
    assert "bounds" in {t.get_text() for t in axes[3].get_legend().get_texts()}


def test_gantry_figure_has_the_tool_path():
    result = tmc.run(tmc.load_scenario("sync_demo"), mode="batched")
    fig = run_figure(result, tool_path=True)
    panels = {ax.get_title(): ax for ax in fig.get_axes() if ax.get_visible()}
    x, y, z = (result.axes[n].position for n in "xyz")
    for title, (u, w) in (("tool path: x-y", (x, y)), ("tool path: x-z", (x, z))):
        line = next(ln for ln in panels[title].get_lines() if ln.get_label() == "tool path")
        np.testing.assert_array_equal(line.get_xdata(), u)
        np.testing.assert_array_equal(line.get_ydata(), w)
        _assert_every_mark_in_the_legend(panels[title])
    assert len(panels) == 4 * 3 + 2


def test_move_plot_draws_the_tool_path(tmp_path):
    fig = tmp_path / "m.svg"
    assert main(["move", "0.2", "0.1", "0.1", "--mode", "batched", "--no-rrd", "--summary", str(tmp_path / "s.json"),
                 "--plot", str(fig), "--no-progress"]) == 0
    svg = fig.read_text()
    assert "tool path: x-y" in svg and "tool path: x-z" in svg
