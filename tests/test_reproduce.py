"""`tmc-mujoco reproduce` end to end on a short horizon, and the report's consistency with the planner/metrics."""

import json
import subprocess
import sys

import numpy as np
import pytest

from tmc_mujoco import metrics, reproduce
from tmc_mujoco.axis import AxisModel
from tmc_mujoco.cli import main
from tmc_mujoco.sim import run

HORIZON = 5.5  # covers the first move's arrival (T* = 2.5 s) and the disturbance (4 < t < 5)


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    out = tmp_path_factory.mktemp("reproduce")
    assert main(["reproduce", "--out", str(out), "--horizon", str(HORIZON)]) == 0
    return out, json.loads((out / "report.json").read_text())


def test_exact_matches_planner(report):
    _, rep = report
    plan = AxisModel(1.0, 2.0, 3.0).plan((-3.0, 5.0), 2.0)
    assert rep["exact"]["T_star"] == plan.duration
    assert rep["exact"]["switch_time"] == plan.switch_time
    assert rep["exact"]["T_star"] == pytest.approx(2.5065251, abs=1e-7)
    assert rep["exact"]["peak_output"] == pytest.approx(2.75056, abs=1e-5)


def test_exact_independent_scipy():
    """T*, switch and peak of the paper's example by a scipy shooting solve, independent of the planner."""
    from scipy.integrate import solve_ivp
    from scipy.optimize import least_squares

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
    peak = solve_ivp(f, (0, np.log(6.0)), [-3.0, 5.0], args=(-3.0,), rtol=1e-12, atol=1e-12).y[0, -1]
    assert peak == pytest.approx(reproduce.exact_plan_row(plan)["peak_output"], abs=1e-9)


def test_files_written(report):
    out, rep = report
    assert (out / "report.md").read_text().startswith("# Reproduction")
    rrds = sorted((out / "runs").glob("*.rrd"))
    mujoco_rows = [r for r in rep["table1"] + rep["table2"] + rep["table2_breakdown"] + rep["chattering"]
                   + rep["lut"]["runs"] if r["rrd"]]
    assert {out / r["rrd"] for r in mujoco_rows} == set(rrds)
    for p in rrds[:2]:
        assert p.stat().st_size > 0
    rerun = [sys.executable, "-m", "rerun", "rrd", "verify", str(rrds[0])]
    res = subprocess.run(rerun, capture_output=True, text=True, timeout=60)
    assert res.returncode == 0, res.stderr


def test_schema(report):
    _, rep = report
    assert {"exact", "paper_reported", "table1", "table2", "chattering", "lut"} <= set(rep)
    assert rep["paper_reported"] is not reproduce.PAPER_REPORTED
    assert rep["paper_reported"] == json.loads(json.dumps(reproduce.PAPER_REPORTED))
    methods = [r["method"] for r in rep["table1"]]
    for m in ("exact-plan", "paper-law", "exact-sampled", "lqr-eq27", "lqr-eq27-saturated", "lqr-designed"):
        assert m in methods
    for r in rep["table1"] + rep["table2"]:
        assert isinstance(r["peak_output"], float) and isinstance(r["peak_control"], float)
        assert isinstance(r["switches"], int)
        assert r["settling_time"] is None or isinstance(r["settling_time"], float)
    assert {r["case"] for r in rep["table2"]} == {"nominal", "uncertain"}
    variants = {r["method"] for r in rep["chattering"]}
    assert {"paper-sgn", "paper-tanh-k100", "paper-band-k100", "paper-sat", "ptos", "exact-sampled"} <= variants
    assert {r["control_period"] for r in rep["chattering"]} == {0.001, 0.005, 0.01}
    assert rep["lut"]["errors"] and rep["lut"]["per_call_cost"]["scalar_table_ns"] > 0


def test_rows_recomputed_from_runs(report):
    """Each MuJoCo row equals the metrics of a fresh run of the same scenario."""
    _, rep = report
    t1 = {r["method"]: r for r in rep["table1"]}
    for method, ctl, opts in (("exact-sampled", "exact", {}), ("paper-law", "paper-tanh", {"tanh_k": 100.0})):
        res = run(reproduce.paper_scenario(ctl, horizon=HORIZON, options=opts))
        trace = res.axes["x"]
        mm = metrics.move_metrics(res, trace, trace.moves[0], band=0.02, window=(0.0, 8.0))
        row = t1[method]
        assert row["peak_output"] == mm.peak_output
        assert row["settling_time"] == mm.settling_time
        assert row["arrival_time"] == mm.arrival_time
        assert row["switches"] == mm.switches + mm.switches_after
    es = t1["exact-sampled"]
    assert rep["exact"]["T_star"] <= es["arrival_time"] <= rep["exact"]["T_star"] + 0.002
    assert t1["exact-plan"]["arrival_time"] == rep["exact"]["T_star"]
    uncertain = next(r for r in rep["table2"] if r["case"] == "uncertain" and r["method"] == "exact-sampled")
    assert uncertain["arrival_time"] is not None  # recovers from the disturbance within the horizon


def test_comparisons_reference_paper_values(report):
    _, rep = report
    for c in rep["comparisons"]:
        assert c["agrees"] in (True, False, None)
        if c["agrees"] is False:
            assert c["why"]
    t_star = next(c for c in rep["comparisons"] if c["quantity"].startswith("minimum time"))
    assert t_star["paper"] == reproduce.PAPER_REPORTED["T_star"] and t_star["agrees"] is False


def test_bad_horizon(capsys):
    assert main(["reproduce", "--horizon", "0", "--out", "unused"]) == 2
    assert "horizon" in capsys.readouterr().err
