"""`tmc-mujoco reproduce` on a short horizon: the exact numbers from hand-derived closed forms and an independent
scipy shooting solve, every MuJoCo row recomputed from its own run, the recordings, and the one-line errors."""

import contextlib
import json
import math
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import brentq, least_squares

from tmc_mujoco import metrics
from tmc_mujoco.apps import reproduce
from tmc_mujoco.apps.reproduce import figures as rp_figures
from tmc_mujoco.cli import main
from tmc_mujoco.core.axis import AxisModel

HORIZON = 8.0  # the shortest accepted: the tables' 0 < t < 8, the first move's arrival and the disturbance
BAND = 0.02  # the report's settling band (2 % of the step), restated from the paper's tables
WINDOW_END = 8.0  # Tables 1 and 2: 0 < t < 8


def _closed_form_first_arc():
    """The paper axis x1' = x2, x2' = x2 + 2u from (-3, 5), u = -3 then +3 to (2, 0), solved by hand.

    Arc 1 (u = -3): x2(t) = 6 - e^t, x1(t) = -2 + 6t - e^t; x2 = 0 (the peak of x1) at t = ln 6, x1 = 6 ln 6 - 8.
    Arc 2 (u = +3) ending at (2, 0), sigma before the end: x2 = 6 e^-sigma - 6, x1 = 2 + 6 sigma - 6 (1 - e^-sigma).
    Continuity of x2 at the switch t1 gives e^-sigma = (12 - e^t1) / 6; continuity of x1 is one equation in t1.
    """
    def sigma(t1):
        return -math.log((12.0 - math.exp(t1)) / 6.0)

    def gap(t1):
        s = sigma(t1)
        return (-2.0 + 6.0 * t1 - math.exp(t1)) - (2.0 + 6.0 * s - 6.0 * (1.0 - math.exp(-s)))

    t1 = brentq(gap, math.log(6.0), math.log(12.0) - 1e-9, xtol=1e-15)
    return {"t_switch": t1, "T_star": t1 + sigma(t1), "peak": 6.0 * math.log(6.0) - 8.0, "peak_time": math.log(6.0)}


CLOSED = _closed_form_first_arc()


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    out = tmp_path_factory.mktemp("reproduce")
    runs = {}
    rep = reproduce.reproduce(out, horizon=HORIZON, runs=runs)
    assert json.loads((out / "report.json").read_text()) == json.loads(json.dumps(rep))
    return out, json.loads((out / "report.json").read_text()), runs


def test_exact_matches_the_closed_form(report):
    _, rep, _ = report
    ex = rep["exact"]
    assert ex["T_star"] == pytest.approx(CLOSED["T_star"], abs=1e-9)
    assert ex["switch_time"] == pytest.approx(CLOSED["t_switch"], abs=1e-9)
    assert ex["peak_output"] == pytest.approx(CLOSED["peak"], abs=1e-9)
    assert ex["peak_time"] == pytest.approx(CLOSED["peak_time"], abs=1e-9)
    assert ex["controls"] == [-3.0, 3.0]


def test_exact_independent_scipy():
    """T*, switch and peak of the paper's example by a scipy shooting solve, independent of the planner."""
    def f(_t, x, u):
        return [x[1], x[1] + 2.0 * u]

    def end(p):
        s1 = solve_ivp(f, (0, p[0]), [-3.0, 5.0], args=(-3.0,), rtol=1e-12, atol=1e-12)
        s2 = solve_ivp(f, (0, p[1]), s1.y[:, -1], args=(3.0,), rtol=1e-12, atol=1e-12)
        return s2.y[:, -1] - [2.0, 0.0]

    sol = least_squares(end, [2.0, 0.5], bounds=([0, 0], [10, 10]), xtol=1e-15, ftol=1e-15, gtol=1e-15)
    plan = AxisModel(1.0, 2.0, 3.0).plan((-3.0, 5.0), 2.0)
    assert sol.x.sum() == pytest.approx(plan.duration, abs=1e-8)
    assert sol.x[0] == pytest.approx(plan.switch_time, abs=1e-8)
    assert sol.x.sum() == pytest.approx(CLOSED["T_star"], abs=1e-8)
    peak = solve_ivp(f, (0, np.log(6.0)), [-3.0, 5.0], args=(-3.0,), rtol=1e-12, atol=1e-12).y[0, -1]
    assert peak == pytest.approx(reproduce.exact_plan_row(plan)["peak_output"], abs=1e-9)


def test_files_written_and_every_recording_verifies(report):
    out, rep, runs = report
    assert (out / "report.md").read_text().startswith("# Reproduction")
    rrds = sorted((out / "runs").glob("*.rrd"))
    mujoco_rows = [r for r in rep["table1"] + rep["table2"] + rep["table2_breakdown"] + rep["chattering"]
                   + rep["lut"]["runs"] if r["rrd"]]
    assert {out / r["rrd"] for r in mujoco_rows} == set(rrds)
    assert {p.stem for p in rrds} == set(runs)  # one recording per MuJoCo run, nothing else
    assert all(p.stat().st_size > 0 for p in rrds)
    res = subprocess.run([sys.executable, "-m", "rerun", "rrd", "verify", *map(str, rrds)],
                         capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stderr


FIGURES = ["chattering.png", "phase_portrait.png", "responses.png", "table2.png"]


def test_figures_written_linked_and_drawn_from_the_runs(report, tmp_path):
    from matplotlib.image import imread

    out, _, runs = report
    assert sorted(p.name for p in (out / "figures").iterdir()) == FIGURES  # no temporary left beside them
    links = re.findall(r"!\[[^\]]*\]\(([^)]+)\)", (out / "report.md").read_text())
    assert sorted(links) == [f"figures/{name}" for name in FIGURES]  # each linked once, relative to report.md
    for name in FIGURES:
        img = imread(out / "figures" / name)
        assert img.ndim == 3 and min(img.shape[:2]) > 300 and img.std() > 0.05, name  # a picture, not a blank
    # Drawn from the runs and nothing else: the same runs give the same bytes.
    with contextlib.ExitStack() as stage:
        again = rp_figures.write_figures(runs, tmp_path, stage)
    assert [f.path for f in again] == links
    for name in FIGURES:
        assert (tmp_path / "figures" / name).read_bytes() == (out / "figures" / name).read_bytes(), name


def test_schema(report):
    _, rep, _ = report
    assert {"exact", "paper_reported", "table1", "table2", "chattering", "lut"} <= set(rep)
    assert rep["paper_reported"] == json.loads(json.dumps(reproduce.PAPER_REPORTED))
    methods = [r["method"] for r in rep["table1"]]
    assert methods == ["exact-plan", "paper-law", "exact-sampled", "lqr-eq27", "lqr-eq27-unbounded-ode",
                       "lqr-eq27-saturated", "lqr-designed", "lqr-designed-aggressive"]
    for r in rep["table1"] + rep["table2"]:
        assert isinstance(r["peak_output"], float) and isinstance(r["peak_control"], float)
        assert isinstance(r["switches"], int)
        assert r["settling_time"] is None or isinstance(r["settling_time"], float)
    assert [(r["method"], r["case"]) for r in rep["table2"]] == [
        ("paper-law", "nominal"), ("paper-law", "uncertain"), ("exact-sampled", "nominal"),
        ("exact-sampled", "uncertain")]
    variants = {r["method"] for r in rep["chattering"]}
    assert {"paper-sgn", "paper-tanh-k100", "paper-band-k100", "paper-sat", "ptos", "exact-sampled"} <= variants
    assert {r["control_period"] for r in rep["chattering"]} == {0.001, 0.005, 0.01}
    assert rep["lut"]["errors"] and rep["lut"]["per_call_cost"]["scalar_table_ns"] > 0


# --- every MuJoCo row from its own run -------------------------------------------------------------------------------
def _first_time_all_inside(t, inside):
    """Plain-loop version of "first time from which every later sample is inside" (None if the last is outside)."""
    if not inside[-1]:
        return None
    i = len(inside) - 1
    while i > 0 and inside[i - 1]:
        i -= 1
    return float(t[i])


def _sign_changes(u):
    signs = [1 if x > 0 else -1 for x in u if x != 0]
    return sum(1 for a, b in zip(signs, signs[1:], strict=False) if a != b)


def _recompute(result):
    """The row's figures from the raw trace, by plain loops (first move, samples with t <= 8 s)."""
    tr = result.axes["x"]
    mv = tr.moves[0]
    assert mv.t_start == 0.0 and mv.x0 == (-3.0, 5.0) and mv.target == 2.0
    idx = [i for i in range(len(result.time)) if result.time[i] <= min(mv.t_end, WINDOW_END) + 1e-9]
    t, x, v, u = (np.array([a[i] for i in idx]) for a in (result.time, tr.position, tr.velocity, tr.control))
    u_move = u[:-1]
    return {
        "settling_time": _first_time_all_inside(t, np.abs(x - 2.0) <= BAND * 5.0),
        "arrival_time": _first_time_all_inside(t, (np.abs(x - 2.0) <= 1e-6) & (np.abs(v) <= 1e-6)),
        "peak_output": float(x.max()),
        "peak_control": float(np.abs(u_move).max()),
        "switches": _sign_changes(u_move),
        "final_error": [float(x[-1] - 2.0), float(v[-1])],
        "clamped_ticks": int(np.sum(np.abs(u_move) > 3.0 * (1 + 1e-12))),
    }, (t, x, v, u_move)


def _mujoco_rows(rep):
    return ([(r, "table1") for r in rep["table1"] if r["run"]] + [(r, "table2") for r in rep["table2"]]
            + [(r, "breakdown") for r in rep["table2_breakdown"]] + [(r, "chatter") for r in rep["chattering"]])


def test_every_mujoco_row_is_recomputed_from_its_own_run(report):
    _, rep, runs = report
    rows = _mujoco_rows(rep)
    assert len([r for r, _ in rows if _ == "table1"]) == 6 and len(rows) == 6 + 4 + 4 + 30
    for row, where in rows:
        res = runs[row["run"]]
        assert res.control_period == row["control_period"]
        mine, _ = _recompute(res)
        for key, value in mine.items():
            assert row[key] == value, (where, row["method"], row.get("case"), key)
        tr = res.axes["x"]
        mm = metrics.move_metrics(res, tr, tr.moves[0], band=BAND, window=(0.0, WINDOW_END))
        assert row["T_star"] == mm.analytic_time == pytest.approx(CLOSED["T_star"], abs=1e-9)
        if row["arrival_time"] is not None:
            assert row["arrival_minus_T_star"] == row["arrival_time"] - row["T_star"]


def test_rows_are_runs_of_what_they_claim(report):
    _, rep, runs = report
    t1 = {r["method"]: r for r in rep["table1"]}
    for method, ctl in (("paper-law", "paper-tanh"), ("exact-sampled", "exact"), ("lqr-eq27", "lqr"),
                        ("lqr-designed", "lqr")):
        assert runs[t1[method]["run"]].controller == ctl
    # Only the unsaturated eq. (27) commands more than u_max (|u(0)| = |-(x1 - 2) - 1.5 x2| = |5 - 7.5| = 2.5, but
    # the loop's unstable growth drives it past 3): every other law stays within the bound.
    assert t1["lqr-eq27"]["clamped_ticks"] > 0
    assert all(r["clamped_ticks"] == 0 for r, _ in _mujoco_rows(rep) if r["method"] != "lqr-eq27")
    # The disturbance: 2 (units of u) exactly on 4 <= t < 5 in the disturbed runs, 0 elsewhere and in the others.
    for r in rep["table2"] + rep["table2_breakdown"]:
        res = runs[r["run"]]
        d = res.axes["x"].disturbance
        on = (res.time >= 4.0 - 1e-9) & (res.time < 5.0 - 1e-9)
        disturbed = r["case"] in ("uncertain", "disturbance-only")
        assert np.all(d[on] == (2.0 if disturbed else 0.0)) and np.all(d[~on] == 0.0), (r["method"], r["case"])
    nominal = {(r["method"]): r for r in rep["table2"] if r["case"] == "nominal"}
    for m in ("paper-law", "exact-sampled"):
        assert {k: v for k, v in nominal[m].items() if k != "case"} == t1[m]
    es = t1["exact-sampled"]
    assert CLOSED["T_star"] <= es["arrival_time"] <= CLOSED["T_star"] + 0.002  # within two 1 ms ticks of T*
    assert t1["exact-plan"]["arrival_time"] == rep["exact"]["T_star"]
    uncertain = next(r for r in rep["table2"] if r["case"] == "uncertain" and r["method"] == "exact-sampled")
    assert uncertain["arrival_time"] is not None  # recovers from the disturbance within the horizon


def test_chattering_figures_recomputed(report):
    _, rep, runs = report
    sample = rep["chattering"]  # all 30 rows: 10 laws x 3 periods
    assert {r["control_period"] for r in sample} == {0.001, 0.005, 0.01}
    for row in sample:
        res = runs[row["run"]]
        _, (t, x, v, u) = _recompute(res)
        inside = (np.abs(x - 2.0) <= 1e-6) & (np.abs(v) <= 1e-6)
        first = next((i for i, ok in enumerate(inside) if ok), None)
        assert row["first_arrival_time"] == (None if first is None else float(t[first]))
        if first is not None:
            off = sum(1 for ok in inside[first:] if not ok) * res.control_period
            assert row["time_off_target_after_first_arrival"] == pytest.approx(off, abs=1e-12)
        tail = t >= t[-1] - 1.0
        assert row["steady_state_error"] == float(np.abs(x[tail] - 2.0).max())
        assert row["significant_switches"] == _sign_changes([0.0 if abs(a) <= 3e-3 else a for a in u])


def test_comparisons_reference_paper_values(report):
    _, rep, _ = report
    for c in rep["comparisons"]:
        # agrees? recomputed from the numbers: within 0.05 % of the paper's value (the documented band); None only
        # where the paper gives no number
        if c["paper"] is None:
            assert c["agrees"] is None
        else:
            expected = c["ours"] is not None and abs(c["ours"] - c["paper"]) <= 5e-4 * abs(c["paper"])
            assert c["agrees"] is expected, c
        assert bool(c["why"]) == (c["agrees"] is False), c
    t_star = next(c for c in rep["comparisons"] if c["quantity"].startswith("minimum time"))
    # 2.5545 (the paper) vs 2.50653 (closed form): 1.9 %, far outside the 0.05 % agreement band
    assert t_star["paper"] == 2.5545 and t_star["ours"] == rep["exact"]["T_star"] and t_star["agrees"] is False


@pytest.mark.parametrize(("horizon", "why"), [
    ("2", "must be finite and in [8, 1000] s (the tables cover 0 < t < 8), got 2.0"),  # was "arrives at never s"
    ("7.999", "must be finite and in [8, 1000] s (the tables cover 0 < t < 8), got 7.999"),
    ("9.0005", "must be a whole number of ticks of every control period (0.001, 0.005, 0.01 s), got 9.0005"),
])
def test_horizon_below_the_tables_or_between_ticks_is_refused(tmp_path, capsys, horizon, why):
    out = tmp_path / "short"
    assert main(["reproduce", "--out", str(out), "--horizon", horizon, "--no-rrd", "--no-chatter"]) == 2
    assert capsys.readouterr().err == f"tmc-mujoco: error: --horizon {why}\n"
    assert not out.exists()


@pytest.mark.parametrize("horizon", ["0", "-1", "nan", "inf", "1e300", "1000.5"])
def test_bad_horizon_is_one_line_exit_2_nothing_written(tmp_path, capsys, horizon):
    out = tmp_path / "o"
    assert main(["reproduce", "--horizon", horizon, "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("tmc-mujoco: error: --horizon must be finite")
    assert not out.exists()


def test_without_the_control_extra_one_line_naming_it(tmp_path, capsys, monkeypatch):
    for mod in ("scipy", "scipy.optimize", "scipy.integrate", "control"):
        monkeypatch.setitem(sys.modules, mod, None)  # "import scipy" now raises ImportError, as on a plain install
    out = tmp_path / "o"
    assert main(["reproduce", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err == ("tmc-mujoco: error: reproduce needs scipy and python-control: "
                   "pip install 'tmc_mujoco[control]'\n")
    assert not out.exists()
    with pytest.raises(reproduce.MissingExtraError):
        reproduce.reproduce(Path(out))


def test_library_names_its_parameter_not_the_flag(tmp_path):
    out = tmp_path / "o"
    with pytest.raises(ValueError, match=r"^horizon must be finite and in \[8, 1000\] s "
                                         r"\(the tables cover 0 < t < 8\), got 0\.0$"):
        reproduce.reproduce(out, horizon=0.0)
    assert not out.exists()


def test_interrupted_reproduction_leaves_nothing(tmp_path, monkeypatch):
    """Ctrl-C (or SIGTERM, raised as a KeyboardInterrupt) after some runs: no recording, no report, no folder."""
    from tmc_mujoco.apps.reproduce import runner as runner_mod

    calls = []
    real = runner_mod.Runner.__call__

    def interrupt_on_the_third_run(self, name, controller, **kw):
        calls.append(name)
        if len(calls) == 3:
            raise KeyboardInterrupt
        return real(self, name, controller, **kw)

    monkeypatch.setattr(runner_mod.Runner, "__call__", interrupt_on_the_third_run)
    out = tmp_path / "rep"
    with pytest.raises(KeyboardInterrupt):
        reproduce.reproduce(out, horizon=8.0, chatter=False)
    assert len(calls) == 3 and not out.exists()  # two recordings were complete: they are gone too
    (tmp_path / "kept").mkdir()  # a folder that existed before keeps what it held, and only that
    (tmp_path / "kept" / "mine.txt").write_text("x")
    calls.clear()
    with pytest.raises(KeyboardInterrupt):
        reproduce.reproduce(tmp_path / "kept", horizon=8.0, chatter=False)
    assert [p.name for p in (tmp_path / "kept").iterdir()] == ["mine.txt"]


@pytest.mark.slow
def test_interrupted_while_drawing_the_figures_leaves_nothing(tmp_path, monkeypatch):
    """Every run done and recorded, the first figure drawn, Ctrl-C on the second: no figure, report or recording."""
    from tmc_mujoco.viz import figures as vf

    drawn = []
    real = vf.save

    def interrupt_on_the_second(fig, path, fmt, **kw):
        drawn.append(path)
        if len(drawn) == 2:
            raise KeyboardInterrupt
        return real(fig, path, fmt, **kw)

    monkeypatch.setattr(vf, "save", interrupt_on_the_second)
    out = tmp_path / "rep"
    with pytest.raises(KeyboardInterrupt):
        reproduce.reproduce(out, horizon=8.0, chatter=False)
    assert len(drawn) == 2 and not drawn[0].exists()  # the first figure was complete: it is gone too
    assert not out.exists()
