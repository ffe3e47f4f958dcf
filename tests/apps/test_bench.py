"""The benchmark (tmc_mujoco.apps.bench) in --quick mode: every row printed, the JSON schema (medians with their
spreads), the CasADi check of our T* against an independent OCP solve, Ruckig's durations against ours, and bad input
failing before any timing. No timing assertions."""

from __future__ import annotations

import contextlib
import io
import json
import re

import casadi  # noqa: F401 - in the test extra: the CasADi rows must run, not be skipped
import numpy as np
import pytest

from tmc_mujoco import cli
from tmc_mujoco.apps import bench
from tmc_mujoco.control import CONTROLLERS
from tmc_mujoco.errors import TmcError

# The rows the module docstring promises in --quick mode, typed here (not taken from bench.py), besides one
# "controller NAME per tick" row per controller.
EXPECTED_ROWS = [
    "plan() latency, paper axis, 1000 calls in batches of 100",
    "plan() latency, gantry axes without friction, 1000 calls",
    "plan() latency, gantry axes with dry friction, 1000 calls",
    "plan() latency, gantry axes, friction and caps 0.25/0.3/0.4 m/s, 1000 calls",
    "plan_synchronized(), gantry axes with friction and caps, 30 cases",
    "min_time, paper axis, 1e+05 states",
    "min_time, gantry z (asymmetric), 1e+05 states",
    "min_time, gantry z with dry friction, 1e+05 states",
    "gantry demo sim.run (mode callback), 12000 steps",  # scenarios/gantry.toml: 12 s at the 1 ms timestep
    "gantry demo sim.run (mode batched), 12000 steps",
    "  per step: bare mj_step",
    "  per step: mj_step + no-op Python mjcb_control",
    "  per step: mj_step + exact controllers from the loop",
    "  per step: prepare (compile + identify)",
    "Ruckig 1-DoF vs plan(), undamped, 30 cases: worst relative T difference",
    "Ruckig 3-DoF time-synchronized vs plan_synchronized(), 10 cases: worst relative T difference",
    "Ruckig 1-DoF calculate()",
    "plan() on the same cases",
    "Ruckig 3-DoF calculate()",
    "plan_synchronized() on the same cases",
    "CasADi OCP N=200 RK4, worst T gap (theirs - ours), 3 cases",
    "CasADi OCP solve vs plan()",
]
LINE_ROWS = [
    *(row for n in (50, 200, 1000) for row in (
        f"plan_line vs toppra N={n}, undamped, 5 lines: worst ours/theirs - 1",
        f"  toppra N={n} solve (median T gap ...)")),
    "  plan_line on the same lines",
    "gantry (0.05, 0.0, 0.02) -> (0.3, -0.2, 0.1): t_line vs T_sync",
    "  synchronized move off the line, planned",
    "plan_line (3D gantry line)",
]


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    """One `bench --quick --json` through the CLI; the rows run_bench returned are kept to check the printout."""
    out = tmp_path_factory.mktemp("bench") / "sub" / "bench.json"  # a missing parent is created
    seen = {}
    real = bench.run_bench

    def spy(**kw):
        seen["figures"], seen["rows"] = real(**kw)
        return seen["figures"], seen["rows"]

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(bench, "run_bench", spy)
        buf = io.StringIO()
        with contextlib.redirect_stdout(buf):
            assert cli.main(["bench", "--quick", "--json", str(out)]) == 0
    return buf.getvalue(), seen["rows"], json.loads(out.read_text()), out


def test_every_row_is_printed_by_name(quick):
    text, rows, _, out = quick
    lines = text.splitlines()
    assert lines[0].startswith("machine: ") and lines[-1] == f"json       {out}"
    table_lines = [line for line in lines if line.startswith("| ")]
    assert len(table_lines) == 1 + len(rows)  # the header, then one line per row, in order
    for line, row in zip(table_lines[1:], rows, strict=True):
        assert line.startswith(f"| {row.figure} | "), row.figure
    figures = [r.figure for r in rows]
    expected = EXPECTED_ROWS + [f"controller {name} per tick" for name in CONTROLLERS] + LINE_ROWS
    # toppra's solve rows name the T gap they measured: compare them by their fixed part
    figures = [re.sub(r"\(median T gap [^)]*\)", "(median T gap ...)", f) for f in figures]
    assert sorted(figures) == sorted(expected)  # no row missing, none unaccounted for


def _is_spread(x) -> bool:
    return (isinstance(x, dict) and set(x) == {"median", "min", "max", "n"} and x["min"] <= x["median"] <= x["max"]
            and x["n"] >= 3)


def test_json_schema_and_the_casadi_check(quick):
    _, _, data, _ = quick
    for key, kind in (("plan_latency_us", float), ("min_time_states_per_s", float), ("min_time_vs_log1p", float),
                      ("controller_us", dict)):
        assert isinstance(data[key], kind), key
    # Every timing is repeated: a median with its spread, the ratios too (issue: "Performance you can trust").
    for key in ("plan_latency", "plan_latency_gantry", "plan_latency_gantry_plain", "plan_latency_gantry_capped",
                "sim_overhead_ratio", "callback_overhead_ratio",
                "callback_floor_ratio"):
        assert _is_spread(data[key]), key
    assert data["plan_latency"]["median"] == data["plan_latency_us"]
    for which in ("paper", "gantry_z", "gantry_z_friction"):
        assert all(_is_spread(v) for v in data["min_time"][which].values())
    assert data["repeats"] == 3 and all(_is_spread(v) for v in data["sim_per_step_us"].values())
    assert set(data["controller_us"]) == set(CONTROLLERS) == set(data["controller"])  # every controller timed
    assert set(data["sim_overhead_by_mode"]) == {"callback", "batched"}
    assert data["sim_overhead_by_mode"]["batched"] == data["sim_overhead_ratio"]["median"]
    assert data["sim_overhead_by_mode"]["callback"] == data["callback_overhead_ratio"]["median"]
    assert data["sweep_scaling_2v1"] is None  # not measured in --quick mode
    cas = data["casadi"]
    # Quick mode solves 3 OCPs; all must converge, and IPOPT's free-final-time T can never beat the exact T* (RK4,
    # N = 200, tol 1e-10): ours <= theirs + 1e-6 is correctness, not timing.
    assert cas["cases"] == 3 and cas["failed"] == 0
    assert cas["worst_gap"] >= -1e-6 and cas["ours_le_theirs"] is True
    assert cas["worst_gap"] <= cas["mean_gap"] <= cas["max_gap"] < 0.05  # and the OCP is near-optimal too
    rk = data["ruckig"]  # ruckig is in the bench extra, so in the test extra
    assert rk["cases"] == 30 and rk["triples"] == 10
    assert rk["worst_rel_1dof"] <= 1e-12 and rk["worst_rel_3dof"] <= 1e-12
    assert all(_is_spread(rk[k]) for k in ("ruckig_1dof_us", "plan_us", "ratio_1dof", "sync_us", "ratio_3dof"))
    assert data["quick"] is True and data["machine"]["nproc"] >= 1 and data["machine"]["ruckig"]


def test_json_has_the_second_step_ratios_and_goals(quick):
    """Issue "Performance, second step": the ratios of plan() and plan_synchronized() to Ruckig and of plan() with
    friction to plan() without, each a spread of per-round ratios, and every row with a goal in ``goals``."""
    _, rows, data, _ = quick
    for key in ("plan_vs_ruckig_ratio", "sync_vs_ruckig_ratio", "plan_friction_ratio", "plan_friction_capped_ratio"):
        assert _is_spread(data[key]), key
    assert data["plan_vs_ruckig_ratio"] == data["ruckig"]["ratio_1dof"]
    assert data["sync_vs_ruckig_ratio"] == data["ruckig"]["ratio_3dof"]
    with_goal = {r.figure: r for r in rows if r.goal and r.value is not None}
    assert set(data["goals"]) == set(with_goal)
    for figure, row in with_goal.items():
        assert data["goals"][figure] == {"goal": row.goal, "met": row.met() == "yes"}
    by_name = {r.figure: r for r in rows}
    assert by_name["plan() on the same cases"].goal == "<= 3x"
    assert by_name["plan_synchronized() on the same cases"].goal == "<= 10x"
    friction = by_name["plan() latency, gantry axes with dry friction, 1000 calls"]
    assert friction.goal == "<= 1.3x" and friction.ratio == data["plan_friction_ratio"]["median"]
    assert by_name["gantry demo sim.run (mode batched), 12000 steps"].goal == "<= 1.25x"
    sync = data["sync_limited"]
    assert all(_is_spread(sync[k]) for k in ("sync_us", "own_plans_us", "ratio"))
    assert by_name["plan_synchronized(), gantry axes with friction and caps, 30 cases"].ratio == sync["ratio"]["median"]


def test_without_ruckig_the_row_says_so(monkeypatch):
    from tmc_mujoco.apps.bench import peers

    monkeypatch.setattr(peers, "ruckig_available", lambda: False)
    assert peers.bench_ruckig(3, np.random.default_rng(0), 1) is None
    (row,) = bench._ruckig_rows(None)
    assert "ruckig not installed" in row.figure and row.value is None and row.met() == ""


def test_ratio_spread_is_per_round():
    from tmc_mujoco.apps.bench.timing import ratio

    r = ratio([2.0, 4.0, 3.0], [1.0, 1.0, 2.0])
    assert r.median == 3.0 / 1.0 and (r.min, r.max) == (1.5, 4.0) and r.n == 3


def test_goal_check_of_a_row():
    assert bench.Row("x", 10.0, "µs", 0.5, "", "<= 20µs").met() == "yes"
    assert bench.Row("x", 30.0, "µs", 1.5, "", "<= 20µs").met() == "NO"
    assert bench.Row("x", 1.0, "s", 2.0, "", "<= 1.2x").met() == "NO"
    assert bench.Row("x", 3.0, "cases/s", 1.9, "", ">= 1.8x").met() == "yes"
    assert bench.Row("x", None, "").met() == ""


@pytest.fixture
def no_run(monkeypatch):
    """bench.run_bench replaced by a failure: an error must come before the benchmark would start."""
    def run_bench(**_kw):
        raise AssertionError("the benchmark ran")

    monkeypatch.setattr(bench, "run_bench", run_bench)


@pytest.mark.parametrize("seed", ["-1", "x", "1.5"])
def test_bad_seed_is_one_line_exit_2(capsys, no_run, seed):
    with pytest.raises(SystemExit) as exc:
        cli.main(["bench", "--quick", "--seed", seed])
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--seed: expected an integer >= 0" in err


@pytest.mark.parametrize("where", ["dir", "proc", "under-a-file"])
def test_unwritable_json_fails_before_the_benchmark(tmp_path, capsys, no_run, where):
    (tmp_path / "a_file").write_text("x")
    path = {"dir": tmp_path, "proc": "/proc/x.json", "under-a-file": tmp_path / "a_file" / "sub" / "b.json"}[where]
    before = sorted(tmp_path.rglob("*"))
    assert cli.main(["bench", "--quick", "--json", str(path)]) == 2
    captured = capsys.readouterr()
    assert captured.out == ""  # no table: nothing ran
    assert captured.err.count("\n") == 1 and captured.err.startswith("tmc-mujoco: error: ")
    assert str(path) in captured.err and ".tmp" not in captured.err
    assert sorted(tmp_path.rglob("*")) == before


def test_a_failing_run_leaves_no_json(tmp_path, capsys, monkeypatch):
    def run_bench(**_kw):
        assert [p.name for p in tmp_path.iterdir()][0].startswith(".out.json.")  # the output is open meanwhile
        raise TmcError("boom")

    monkeypatch.setattr(bench, "run_bench", run_bench)
    assert cli.main(["bench", "--quick", "--json", str(tmp_path / "out.json")]) == 2
    assert capsys.readouterr().err == "tmc-mujoco: error: boom\n"
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("seed", [-1, 1.5, True])
def test_the_app_names_the_parameter_not_the_flag(tmp_path, no_run, seed):
    """The library checks its own arguments in its own words; ``--seed`` is the command line's (above)."""
    from tmc_mujoco.errors import InvalidParameter

    with pytest.raises(InvalidParameter, match=r"^seed must be an integer >= 0, got ") as exc:
        bench.bench(tmp_path / "b.json", quick=True, seed=seed)
    assert "--" not in str(exc.value)
    assert list(tmp_path.iterdir()) == []  # refused before the output was opened
