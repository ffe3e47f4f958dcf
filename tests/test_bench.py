"""The benchmark (tmc_mujoco.bench) in --quick mode: every row printed, the JSON schema; no timing assertions."""

from __future__ import annotations

import json

from tmc_mujoco import bench, cli
from tmc_mujoco.control import CONTROLLERS


def test_quick_bench_prints_every_row_and_writes_the_json(tmp_path, capsys):
    out = tmp_path / "bench.json"
    assert cli.main(["bench", "--quick", "--json", str(out)]) == 0
    text = capsys.readouterr().out
    for label in ("plan() median latency", "min_time, paper axis", "gantry demo sim.run", "per step: bare mj_step",
                  "per step: mj_step + no-op Python mjcb_control", "CasADi OCP"):
        assert label in text, label
    for name in CONTROLLERS:
        assert f"controller {name} per tick" in text, name
    assert text.startswith("machine: ")
    data = json.loads(out.read_text())
    for key, kind in (("plan_latency_us", float), ("min_time_states_per_s", float), ("min_time_vs_log1p", float),
                      ("controller_us", dict), ("sim_overhead_ratio", float)):
        assert isinstance(data[key], kind), key
    assert set(data["controller_us"]) <= set(CONTROLLERS) and "exact" in data["controller_us"]
    assert data["sweep_scaling_2v1"] is None  # not measured in --quick mode
    cas = data["casadi"]
    assert cas is None or {"cases", "worst_gap", "speed_ratio"} <= set(cas)
    if cas is not None and cas["cases"]:
        assert cas["worst_gap"] >= -1e-6  # ours <= theirs + 1e-6: correctness, not timing
    assert data["quick"] is True and data["machine"]["nproc"] >= 1


def test_sim_modes_default_without_a_mode_keyword():
    modes = bench.sim_modes()
    assert modes and all(m is None or isinstance(m, str) for m in modes)


def test_goal_check_of_a_row():
    assert bench.Row("x", 10.0, "µs", 0.5, "", "<= 20µs").met() == "yes"
    assert bench.Row("x", 1.0, "s", 2.0, "", "<= 1.2x").met() == "NO"
    assert bench.Row("x", 3.0, "cases/s", 1.9, "", ">= 1.8x").met() == "yes"
    assert bench.Row("x", None, "").met() == ""
