"""`reproduce`'s figures (what each draws, against the paper's equations and the runs), its `--no-figures`,
`--decimate` and progress, and the one-line errors; the recordings are read back."""

import io
import math
import sys

import numpy as np
import pytest
import rerun as rr

from tmc_mujoco import metrics
from tmc_mujoco.apps import reproduce
from tmc_mujoco.apps.reproduce import studies
from tmc_mujoco.cli import main
from tmc_mujoco.sim.run import run
from tmc_mujoco.viz import figures as vf

WINDOW = (0.0, 8.0)


def _run(controller, **kw):
    return run(reproduce.paper_scenario(controller, horizon=8.0, **kw))


@pytest.fixture(scope="module")
def exact():
    return _run("exact")


def _eq23(x2):
    """The paper's eq. (23) for a = 1, b = 2, u_max = 3, y_ref = 2, as printed."""
    return 2.0 + x2 + 6.0 * np.sign(x2) * np.log(1.0 - np.abs(x2) / 6.0)


def _eq21(x2):
    """The paper's eq. (21), the series truncated after the quadratic term: x1 = y_ref - |x2| x2 / (2 b u_max)."""
    return 2.0 - np.abs(x2) * x2 / 12.0


def test_phase_portrait_draws_eq23_eq21_their_difference_and_the_run(exact):
    lqr = _run("lqr", options={"lqr_gains": (1.0, 1.5)})
    fig = vf.phase_portrait_figure({"exact": exact, "lqr": lqr}, window=WINDOW)
    ax, ax_err = fig.axes
    keep = exact.time < 8.0 - 1e-9
    by_label = {line.get_label(): line for line in ax.get_lines()}
    np.testing.assert_array_equal(by_label["exact"].get_xdata(), exact.axes["x"].position[keep])
    np.testing.assert_array_equal(by_label["exact"].get_ydata(), exact.axes["x"].velocity[keep])
    curves = {"eq23": 0, "eq21": 0}
    for line in ax.get_lines():
        x1, x2 = np.asarray(line.get_xdata(), float), np.asarray(line.get_ydata(), float)
        if x1.size < 100 or line.get_label() in ("exact", "lqr"):
            continue
        if np.allclose(x1, _eq23(x2), rtol=0, atol=1e-9):
            curves["eq23"] += 1
        elif np.allclose(x1, _eq21(x2), rtol=0, atol=1e-12):
            curves["eq21"] += 1
        else:
            pytest.fail(f"a curve that is neither eq. (23) nor eq. (21): {line.get_label()}")
    assert curves == {"eq23": 2, "eq21": 2}  # both branches of each
    v_seen = np.concatenate([r.axes["x"].velocity[r.time < 8.0 - 1e-9] for r in (exact, lqr)])
    branches = [line for line in ax_err.get_lines() if len(line.get_xdata()) > 2]  # not the zero line
    assert len(branches) == 2
    for line in branches:  # exact minus truncated, over the velocities visited
        v, err = np.asarray(line.get_xdata(), float), np.asarray(line.get_ydata(), float)
        np.testing.assert_allclose(err, _eq23(v) - _eq21(v), rtol=0, atol=1e-9)
        assert v.min() >= v_seen.min() and v.max() <= v_seen.max()
    # at the start (x2 = 5 m/s) the truncated curve is 3.5 m off: the paper's "error introduced by the truncation"
    assert _eq23(5.0) - _eq21(5.0) == pytest.approx(5.0 + 6 * math.log(1 / 6) + 25 / 12, abs=1e-12)


def test_responses_draw_each_run_and_the_reference(exact):
    other = _run("paper-tanh", options={"tanh_k": 100.0})
    fig = vf.responses_figure({"exact": exact, "paper": other})
    ax_x, ax_v, ax_u, ax_s = fig.axes
    lines = {line.get_label(): line for line in ax_x.get_lines()}
    np.testing.assert_array_equal(lines["reference"].get_ydata(), exact.axes["x"].reference)
    np.testing.assert_array_equal(lines["paper"].get_ydata(), other.axes["x"].position)
    for ax, signal in ((ax_v, "velocity"), (ax_u, "control"), (ax_s, "switching")):
        drawn = [np.asarray(line.get_ydata()) for line in ax.get_lines() if len(line.get_ydata()) > 2]
        assert len(drawn) == 2
        np.testing.assert_array_equal(drawn[0], getattr(exact.axes["x"], signal))
        np.testing.assert_array_equal(drawn[1], getattr(other.axes["x"], signal))
    t_star = exact.axes["x"].moves[0].plan.duration
    assert any(np.all(np.asarray(line.get_xdata()) == t_star) for line in ax_x.get_lines())  # T* marked


def test_chattering_titles_are_the_tables_switch_counts(exact):
    runs = {"paper-sgn": {0.001: _run("paper"), 0.01: _run("paper", period=0.01)}, "exact": {0.001: exact}}
    fig = vf.chattering_figure(runs, window=WINDOW)
    titles = [ax.get_title() for ax in fig.axes if ax.get_visible()]
    assert len(titles) == 3  # the missing (exact, 10 ms) panel is hidden
    for (law, by_period) in runs.items():
        for period, res in by_period.items():
            row = reproduce.run_row(res, law)
            assert f"{law}, {period * 1e3:g} ms: {row['switches']} sign changes" in titles
    assert any(": 1 sign changes" in t for t in titles) and any("paper-sgn, 1 ms" in t for t in titles)


def test_robustness_shades_the_disturbance_and_draws_every_case(exact):
    uncertain = _run("exact", disturbance=True, mismatch=1.2)
    fig = vf.robustness_figure({"exact": {"nominal": exact, "uncertain": uncertain}}, shade=(4.0, 5.0),
                               window=WINDOW)
    ax_x, ax_u = fig.axes
    for ax in (ax_x, ax_u):
        spans = [(p.get_x(), p.get_x() + p.get_width()) for p in ax.patches]  # axvspan: a Rectangle
        assert (4.0, 5.0) in spans
    lines = {line.get_label(): np.asarray(line.get_ydata()) for line in ax_x.get_lines()}
    keep = uncertain.time < 8.0 - 1e-9
    np.testing.assert_array_equal(lines["uncertain"], uncertain.axes["x"].position[keep])
    assert {"reference", "nominal", "uncertain"} <= set(lines)


class _Terminal(io.StringIO):
    def isatty(self):
        return True


def _read_positions(rrd):
    """(times [s], x positions) of ``plots/x/position`` in a recording, read back through a local Rerun server."""
    pytest.importorskip("datafusion")
    server = rr.server.Server(host="127.0.0.1", datasets={"d": [str(rrd)]})
    try:
        client = server.client()  # kept alive while the query runs
        dataset = client.get_dataset("d")
        df = dataset.filter_contents(["/plots/x/position"]).reader(index="sim_time").to_pandas()
    finally:
        server.shutdown()
    col = "/plots/x/position:Scalars:scalars"
    df = df[df[col].notna()]
    t = df["sim_time"].to_numpy().astype("timedelta64[ns]").astype(np.int64) * 1e-9
    return t, np.array([v[0] for v in df[col]])


@pytest.mark.slow
def test_no_figures_without_matplotlib_decimated_recordings_and_progress(tmp_path, monkeypatch):
    import control  # noqa: F401 - python-control imports matplotlib itself: loaded before matplotlib is blocked

    for mod in ("matplotlib", "matplotlib.figure", "matplotlib.pyplot"):
        monkeypatch.setitem(sys.modules, mod, None)  # as on an install without the plot extra
    err = _Terminal()
    monkeypatch.setattr(sys, "stderr", err)
    out, runs = tmp_path / "rep", {}
    rep = reproduce.reproduce(out, horizon=8.0, chatter=False, figures=False, decimate=10, progress=True, runs=runs)
    assert not (out / "figures").exists()
    md = (out / "report.md").read_text()
    assert "## Figures\n\nNot drawn: this report was made with the figures off" in md and "![" not in md
    # one progress step per run, counted from the same lists the studies run
    assert rep["runtime"]["runs"] == studies.planned_runs(False) == len(runs) == 15
    shown = err.getvalue()
    assert "reproduce" in shown and "/15" in shown and "run" in shown
    # --decimate thins the recordings' plots (every 10th tick and the last), not the tables
    res = runs["table1_exact-sampled"]
    t, x = _read_positions(out / "runs" / "table1_exact-sampled.rrd")
    idx = np.unique(np.r_[np.arange(0, res.time.size, 10), res.time.size - 1])
    np.testing.assert_allclose(t, res.time[idx], atol=1e-9)
    np.testing.assert_array_equal(x, res.axes["x"].position[idx])
    row = next(r for r in rep["table1"] if r["method"] == "exact-sampled")
    assert row["arrival_time"] == metrics.move_metrics(res, res.axes["x"], res.axes["x"].moves[0],
                                                       window=WINDOW).arrival_time


@pytest.mark.slow
def test_progress_is_silent_when_stderr_is_not_a_terminal(tmp_path, monkeypatch):
    err = io.StringIO()
    monkeypatch.setattr(sys, "stderr", err)
    reproduce.reproduce(tmp_path / "r", horizon=8.0, chatter=False, rrd=False, figures=False, progress=True)
    assert err.getvalue() == ""


def test_without_matplotlib_one_line_naming_the_extra_and_the_flag(tmp_path, capsys, monkeypatch):
    monkeypatch.setitem(sys.modules, "matplotlib", None)
    monkeypatch.setitem(sys.modules, "matplotlib.figure", None)
    out = tmp_path / "o"
    assert main(["reproduce", "--out", str(out)]) == 2
    assert capsys.readouterr().err == ("tmc-mujoco: error: reproduce draws figures with matplotlib: pip install "
                                       "'tmc_mujoco[plot]' (or --no-figures for a report without them)\n")
    with pytest.raises(reproduce.MissingExtraError, match=r"\(or figures=False for a report without them\)$"):
        reproduce.reproduce(out)
    assert not out.exists()


@pytest.mark.parametrize("value", ["0", "-3"])
def test_bad_decimate_is_one_line_nothing_written(tmp_path, capsys, value):
    out = tmp_path / "o"
    assert main(["reproduce", "--out", str(out), "--decimate", value]) == 2
    assert capsys.readouterr().err == f"tmc-mujoco: error: --decimate must be a whole number >= 1, got {value}\n"
    with pytest.raises(ValueError, match=rf"^decimate must be a whole number >= 1, got {value}$"):
        reproduce.reproduce(out, decimate=int(value))
    assert not out.exists()


@pytest.mark.parametrize(("argv", "expected"), [
    ([], {"figures": True, "decimate": 1, "progress": True, "rrd": True}),
    (["--no-figures", "--decimate", "10", "--no-progress", "--no-rrd"],
     {"figures": False, "decimate": 10, "progress": False, "rrd": False}),
])
def test_flags_reach_the_library(tmp_path, capsys, monkeypatch, argv, expected):
    seen = {}

    def fake(out, **kw):
        seen.update(kw)
        return {"exact": {"T_star": 2.5, "switch_time": 2.0, "peak_output": 2.75}, "comparisons": [],
                "runtime": {"runs": 0, "total_seconds": 0.0}}

    monkeypatch.setattr(reproduce, "reproduce", fake)
    assert main(["reproduce", "--out", str(tmp_path / "o"), *argv]) == 0
    assert {k: seen[k] for k in expected} == expected
    assert ("figures    " in capsys.readouterr().out) is expected["figures"]
