"""Tests of the Monte-Carlo sweep (tmc_mujoco.apps.sweep): SPEC validation, seeding, executors, failures."""

from __future__ import annotations

import importlib
import math

import distributed
import numpy as np
import pandas as pd
import pyarrow  # noqa: F401 - Parquet output; in the sweep extra
import pytest

from tmc_mujoco import cli, scenario
from tmc_mujoco.apps import sweep
from tmc_mujoco.errors import ScenarioError
from tmc_mujoco.sim.run import run as tmc_run

# Short single-axis cases: the gantry x axis (T* < 0.5 s for these ranges), 0.6 s simulated each.
SMALL = """
base = "gantry"
n_cases = 4
seed = 11
duration = 0.6
[axes.x]
position = [-0.05, 0.05]
velocity = [-0.05, 0.05]
target = [-0.1, 0.1]
[mismatch]
a = [0.9, 1.1]
b = [0.98, 1.02]
[disturbance]
amplitude = [-2.0, 2.0]
start = [0.05, 0.2]
duration = [0.01, 0.02]
"""


def _spec_file(tmp_path, text=SMALL, name="small.toml"):
    p = tmp_path / name
    p.write_text(text)
    return p


def _key(rows):
    """Rows without anything that may differ between executors (nothing, by design): all columns."""
    return [tuple((k, r[k]) for k in sweep.COLUMNS) for r in rows]


def test_case_seed_is_the_documented_seed_sequence_draw():
    # The contract in the module docstring: SeedSequence([seed, k]).generate_state(1, uint64)[0] >> 1.
    for seed, k in ((11, 0), (11, 3), (0, 0), (20240611, 199), (2**40, 7)):
        expected = int(np.random.SeedSequence([seed, k]).generate_state(1, np.uint64)[0]) >> 1
        assert sweep.case_seed(seed, k) == expected
    seeds = [sweep.case_seed(11, k) for k in range(1000)]
    assert len(set(seeds)) == 1000 and all(0 <= x < 2**63 for x in seeds)
    assert sweep.case_seed(11, 3) != sweep.case_seed(12, 3)


def test_case_parameters_are_the_documented_draws(tmp_path):
    """Draw order: per swept axis position, velocity, target; then mismatch a, b; then amplitude, start, duration."""
    spec = sweep.load_spec(_spec_file(tmp_path))
    for k in (0, 3):
        rng = np.random.default_rng(sweep.case_seed(11, k))
        x0, v0, tgt = rng.uniform(-0.05, 0.05), rng.uniform(-0.05, 0.05), rng.uniform(-0.1, 0.1)
        ma, mb = rng.uniform(0.9, 1.1), rng.uniform(0.98, 1.02)
        amp, start, dur = rng.uniform(-2.0, 2.0), rng.uniform(0.05, 0.2), rng.uniform(0.01, 0.02)
        assert sweep.case_parameters(spec, k) == {
            "axes": {"x": {"x0": x0, "v0": v0, "target": tgt}}, "mismatch_a": ma, "mismatch_b": mb,
            "disturbances": {"x": {"amplitude": amp, "start": start, "stop": start + dur}}}


def test_rows_do_not_depend_on_order_or_worker_count(tmp_path):
    spec = sweep.load_spec(_spec_file(tmp_path))
    serial = [r for k in range(spec.n_cases) for r in sweep.run_case(spec, k)]
    with sweep.process_pool(2) as pool:
        backwards = sweep.run_sweep(spec, executor=pool, workers=2, progress=False, cases=[3, 2, 1, 0])
        alone = sweep.run_sweep(spec, executor=pool, workers=2, progress=False, cases=[2])
    one = sweep.run_sweep(spec, workers=1, progress=False)
    assert _key(backwards.rows) == _key(serial)  # submitted in reverse, sorted back: the same rows, bit for bit
    assert _key(one.rows) == _key(serial)
    assert _key(alone.rows) == _key(serial[2:3])  # case 2 alone is case 2 of the whole sweep
    assert len({r["arrival"] for r in serial}) == 4  # the cases do differ


def test_in_process_pool_and_dask_give_the_same_rows(tmp_path):
    spec = sweep.load_spec(_spec_file(tmp_path))
    serial = [r for k in range(spec.n_cases) for r in sweep.run_case(spec, k)]
    assert [r["status"] for r in serial] == ["ok"] * 4
    for r in serial:
        assert r["arrival_minus_T_star"] == pytest.approx(r["arrival"] - r["T_star"])
        # Not "< duration" (0.6 s, which any arrival inside the run meets): the exact law under <= 10 % / 2 %
        # model error and a +-2 N load arrives within 10 % of T* (measured: <= 6.3 %) plus two 1 ms ticks, at rest.
        assert -1e-9 <= r["arrival_minus_T_star"] <= 0.1 * r["T_star"] + 0.002
        assert abs(r["final_pos_error"]) <= 1e-9

    pool = sweep.run_sweep(spec, workers=2, progress=False)
    assert _key(pool.rows) == _key(serial)

    with distributed.LocalCluster(n_workers=1, threads_per_worker=2, processes=True, host="127.0.0.1",
                                  dashboard_address=None) as cluster:
        dask = sweep.run_sweep(spec, scheduler=cluster.scheduler_address, progress=False)
        assert dask.executor.startswith("dask")
        assert _key(dask.rows) == _key(serial)
        # The CLI path, Parquet output, read back.
        out = tmp_path / "cases.parquet"
        assert cli.main(["sweep", str(tmp_path / "small.toml"), "--scheduler", cluster.scheduler_address,
                         "--out", str(out), "--no-progress"]) == 0
    df = pd.read_parquet(out)
    assert list(df.columns) == list(sweep.COLUMNS)
    assert df["arrival"].tolist() == [r["arrival"] for r in serial]
    assert df["final_pos_error"].tolist() == [r["final_pos_error"] for r in serial]


def test_cli_summary_csv_and_reproduction(tmp_path, capsys):
    spec_path = _spec_file(tmp_path)
    out = tmp_path / "res.csv"
    assert cli.main(["sweep", str(spec_path), "--workers", "1", "--out", str(out), "--no-progress"]) == 0
    text = capsys.readouterr().out
    assert "arrival - T* [ms]" in text and "worst case: case" in text
    repro = next(line for line in text.splitlines() if line.startswith("reproduce:"))
    argv = repro.split()[2:]
    assert argv[:2] == ["sweep", str(spec_path)] and argv[2] == "--case"
    worst = int(argv[3])
    lines = out.read_text().splitlines()
    assert lines[0].split(",") == list(sweep.COLUMNS) and len(lines) == 5
    rrd = tmp_path / "case.rrd"
    assert cli.main([*argv[:4], "--rrd", str(rrd)]) == 0
    case_out = capsys.readouterr().out
    assert f"case {worst} seed {sweep.case_seed(11, worst)}" in case_out
    assert rrd.stat().st_size > 0


@pytest.mark.parametrize(("edit", "key"), [
    ("n_casez = 3", "n_casez: unknown key"),
    ("n_cases = 0", "n_cases: expected an integer >= 1"),
    ("n_cases = 1000001", "n_cases: expected an integer <= 1000000, got 1000001"),
    ("n_cases = 1000000000000", "n_cases: expected an integer <= 1000000, got 1000000000000"),
    # 1e300 s and 1e6 s at the gantry's 1 ms period: 1e303 and 1e9 ticks, beyond scenario.MAX_TICKS (1e8)
    ("duration = 1e300", "duration: 1e+300 s"),
    ("duration = 1e6", "duration: 1000000.0 s"),
    ("duration = 0.0", "duration: expected a number > 0"),
    ("seed = 1.5", "seed: expected an integer"),
    ("controller = 'nope'", "controller: unknown controller 'nope'"),
    ("base = 'nowhere'", "base: no scenario file"),
    ("[axes.q]\nposition = 0.0\ntarget = 0.0", "axes.q: unknown axis 'q'"),
    ("[axes.x]\nposition = [0.2, 0.1]\ntarget = 0.0", "axes.x.position: expected lo <= hi"),
    ("[axes.x]\nposition = [-0.9, 0.1]\ntarget = 0.0", "axes.x.position: range [-0.9, 0.1] m is outside joint"),
    ("[axes.x]\nposition = 0.0\ntarget = 'far'", "axes.x.target: expected a number"),
    ("[axes.x]\nposition = 0.0", "axes.x.target: missing (required)"),
    ("[axes.x]\nposition = 0.0\ntarget = 0.0\nspeed = 1", "axes.x.speed: unknown key"),
    ("[axes.x]\nposition = 0.0\ntarget = 0.0\n[mismatch]\nb = [-1.0, 1.0]", "mismatch.b: the range"),
    ("[axes.x]\nposition = 0.0\ntarget = 0.0\n[disturbance]\namplitude = 1.0\nstart = 0.0\nduration = 0.0",
     "disturbance.duration: expected a number > 0"),
    ("[axes.x]\nposition = 0.0\ntarget = 0.0\n[disturbance]\naxes = ['y']\namplitude = 1.0\nstart = 0.0\n"
     "duration = 0.1", "disturbance.axes: unknown or unswept axis 'y'"),
])
def test_bad_spec_is_one_line_naming_the_key_exit_2(tmp_path, capsys, edit, key):
    base = {"base": "base = 'gantry'", "n_cases": "n_cases = 2", "seed": "seed = 1"}
    top = [v for k, v in base.items() if not edit.startswith(k)]
    lines = top + ([] if edit.startswith("[") else [edit])
    axes = edit if edit.startswith("[") else "[axes.x]\nposition = 0.0\ntarget = 0.0"
    p = _spec_file(tmp_path, "\n".join(lines) + "\n" + axes + "\n", "bad.toml")
    assert cli.main(["sweep", str(p), "--no-progress"]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err
    assert err.startswith(f"tmc-mujoco: error: {p}: ")
    assert key in err


def test_duration_bound_is_the_scenario_limit(tmp_path, capsys):
    """Just under / just over scenario.MAX_TICKS ticks of the gantry's 1 ms period (the bound is not re-typed here)."""
    period = 0.001
    ok = f"base = 'gantry'\nn_cases = 1\nseed = 0\nduration = {scenario.MAX_TICKS * period * 0.999!r}\n"
    ok += "[axes.x]\nposition = 0.0\ntarget = 0.0\n"
    assert sweep.load_spec(_spec_file(tmp_path, ok, "ok.toml")).duration == scenario.MAX_TICKS * period * 0.999
    bad = ok.replace(repr(scenario.MAX_TICKS * period * 0.999), repr(scenario.MAX_TICKS * period * 1.001))
    with pytest.raises(ScenarioError, match=r"bad.toml: duration: "):
        sweep.load_spec(_spec_file(tmp_path, bad, "bad.toml"))


def test_not_utf8_spec_is_one_line(tmp_path, capsys):
    p = tmp_path / "bin.toml"
    p.write_bytes(b"base = '\xff\xfe'\n")
    assert cli.main(["sweep", str(p)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and f"{p}: not a UTF-8 text file" in err


ALL_SHORT = """
base = "gantry"
n_cases = 3
seed = 5
duration = 0.05
[axes.x]
position = [-0.3, -0.2]
target = [0.2, 0.3]
"""  # at least 0.4 m from rest on the gantry x axis in 0.05 s: no case can arrive (see below)


def test_every_case_failing_exits_1_after_writing_the_results(tmp_path, capsys):
    out = tmp_path / "res.csv"
    assert cli.main(["sweep", str(_spec_file(tmp_path, ALL_SHORT, "short.toml")), "--workers", "1", "--out",
                     str(out), "--no-progress"]) == 1
    captured = capsys.readouterr()
    assert "rows: ok 0, not_arrived 3" in captured.out and f"results: {out}" in captured.out
    assert captured.err == f"tmc-mujoco: error: every one of the 3 cases failed (not_arrived); results in {out}\n"
    df = pd.read_csv(out)
    assert df["case"].tolist() == [0, 1, 2] and set(df["status"]) == {"not_arrived"}
    # The x axis accelerates at most b u_max = 0.0475 x 60 = 2.85 m/s^2 (and its drag only slows it): 0.4 m from rest
    # to rest takes at least 2 sqrt(0.4 / 2.85) = 0.749 s, 15 times the simulated 0.05 s.
    assert (df["T_star"] >= 2 * math.sqrt(0.4 / 2.85)).all()


@pytest.fixture
def no_sweep(monkeypatch):
    """Running any case is a test failure: output errors must come first."""
    def fail(*_a, **_kw):
        raise AssertionError("a case ran")

    monkeypatch.setattr(sweep, "run_sweep", fail)
    monkeypatch.setattr("tmc_mujoco.apps.sweep.output.run_sweep", fail)  # where the CLI's sweep_to_file finds it
    monkeypatch.setattr("tmc_mujoco.sim.run.run", fail)


@pytest.mark.parametrize(("out", "message"), [
    ("DIR", "--out must end in .csv or .parquet, got 'DIR'"),
    ("res.txt", "--out must end in .csv or .parquet, got 'res.txt'"),
    ("adir.csv", "cannot write 'adir.csv': Is a directory"),
    ("afile/sub/res.csv", "cannot write 'afile/sub/res.csv': Not a directory"),
    ("/proc/x.csv", "cannot write '/proc/x.csv'"),
])
def test_bad_out_fails_before_any_case(tmp_path, capsys, monkeypatch, no_sweep, out, message):
    spec = _spec_file(tmp_path)
    monkeypatch.chdir(tmp_path)
    (tmp_path / "adir.csv").mkdir()
    (tmp_path / "afile").write_text("x")
    before = sorted(tmp_path.rglob("*"))
    assert cli.main(["sweep", str(spec), "--out", out, "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith(f"tmc-mujoco: error: {message}")
    assert sorted(tmp_path.rglob("*")) == before


def test_bad_case_rrd_fails_before_the_case_runs(tmp_path, capsys, no_sweep):
    assert cli.main(["sweep", str(_spec_file(tmp_path)), "--case", "0", "--rrd", "/proc/x.rrd"]) == 2
    assert capsys.readouterr().err.startswith("tmc-mujoco: error: cannot write '/proc/x.rrd'")


def test_missing_spec_and_malformed_toml(tmp_path, capsys):
    assert cli.main(["sweep", str(tmp_path / "none.toml")]) == 2
    assert "cannot read sweep spec" in capsys.readouterr().err
    p = _spec_file(tmp_path, "base = \n", "broken.toml")
    with pytest.raises(ScenarioError, match="malformed TOML"):
        sweep.load_spec(p)


def test_failing_cases_report_their_seed_and_keep_the_others(tmp_path):
    # The paper axis (a = 1) reaches its target only from |x2| < 6 m/s: the cases drawn above fail in the run.
    spec_path = _spec_file(tmp_path, """
base = "paper"
n_cases = 6
seed = 2
duration = 1.5
[axes.x]
position = [-0.5, 0.5]
velocity = [-1.0, 9.0]
target = [-0.5, 0.5]
""", "paper_sweep.toml")
    spec = sweep.load_spec(spec_path)
    expected_bad = {k for k in range(6) if sweep.case_parameters(spec, k)["axes"]["x"]["v0"] >= 6.0}
    assert 0 < len(expected_bad) < 6  # the seed gives a mix
    res = sweep.run_sweep(spec, workers=2, progress=False)
    assert sorted(r["case"] for r in res.rows) == list(range(6))
    for r in res.rows:
        if r["case"] in expected_bad:
            assert r["status"] == "error" and "feasible band" in r["error"]
            assert r["case_seed"] == sweep.case_seed(2, r["case"])
        else:
            assert r["status"] in ("ok", "not_arrived") and math.isfinite(r["T_star"])
    text = sweep.summary_text(res, "paper_sweep.toml", None)
    first = min(expected_bad)
    assert f"case {first} seed {sweep.case_seed(2, first)} axis -: error" in text
    assert f"reproduce first failure: tmc-mujoco sweep paper_sweep.toml --case {first}" in text
    # A mix of ok and failed cases is a result: exit 0 (only "every case failed" is exit 1).
    assert cli.main(["sweep", str(spec_path), "--workers", "1", "--out", str(tmp_path / "mix.csv"),
                     "--no-progress"]) == 0
    assert len(pd.read_csv(tmp_path / "mix.csv")) == 6


def test_worker_crash_reports_the_case_and_keeps_the_others(tmp_path, monkeypatch):
    spec = sweep.load_spec(_spec_file(tmp_path))
    monkeypatch.setenv(sweep.CRASH_ENV, "1")
    res = sweep.run_sweep(spec, workers=2, progress=False)
    by_case = {r["case"]: r for r in res.rows}
    assert sorted(by_case) == [0, 1, 2, 3]
    assert by_case[1]["status"] == "crashed" and by_case[1]["case_seed"] == sweep.case_seed(11, 1)
    assert "BrokenProcessPool" in by_case[1]["error"]
    assert all(by_case[k]["status"] == "ok" for k in (0, 2, 3))


def test_bundled_gantry_spec_loads():
    spec = sweep.load_spec(sweep.resolve_spec("gantry"))
    assert spec.axis_names == ("x", "y", "z") and spec.n_cases >= 100
    scenario, p = sweep.case_scenario(spec, 0)
    assert set(scenario.axes) == {"x", "y", "z"} and len(scenario.disturbances) == 3


def test_forkserver_preload_names_importable_modules():
    """A preload name that does not import is skipped silently by multiprocessing: every worker would then import
    the package itself, once per process."""
    for name in sweep.PRELOAD:
        importlib.import_module(name)
    assert sweep.run_cases.__module__ in sweep.PRELOAD  # the task function's module is loaded before the fork


@pytest.mark.parametrize(("argv", "message"), [
    (["--case", "4"], "--case must be in [0, 3], got 4"),
    (["--case", "-1"], "--case must be in [0, 3], got -1"),
    (["--workers", "0"], "--workers must be >= 1, got 0"),
    (["--rrd", "x.rrd"], "--rrd writes the recording of one case: give --case K too"),
])
def test_bad_flags_are_named_by_the_cli(tmp_path, capsys, no_sweep, argv, message):
    assert cli.main(["sweep", str(_spec_file(tmp_path)), *argv, "--no-progress"]) == 2
    assert capsys.readouterr().err == f"tmc-mujoco: error: {message}\n"


def test_library_names_its_parameters_not_flags(tmp_path):
    spec = sweep.load_spec(_spec_file(tmp_path))
    with pytest.raises(ValueError, match=r"^case must be in \[0, 3\], got 4$"):
        sweep.replay_case(spec, 4)
    with pytest.raises(ValueError, match=r"^path must end in \.csv or \.parquet, got '.*/r\.txt'$"):
        sweep.write_rows([], tmp_path / "r.txt")
    with pytest.raises(ValueError, match=r"^workers must be >= 1, got 0$"):
        sweep.run_sweep(spec, workers=0, progress=False)


def test_every_case_runs_the_base_scenarios_machine_with_its_caps(tmp_path):
    """The bundled gantry caps x at 0.25 m/s and y at 0.3 m/s (scenarios/gantry.toml): every case, swept axis or
    held one, keeps them (before, the cases were built without them and ran an uncapped machine). The recorded
    speed says so too."""
    base = scenario.load(scenario.resolve("gantry"))
    spec = sweep.load_spec(_spec_file(tmp_path))
    for k in range(spec.n_cases):
        sc, _ = sweep.case_scenario(spec, k)
        assert {n: a.v_max for n, a in sc.axes.items()} == {n: a.v_max for n, a in base.axes.items()}
    assert base.axes["x"].v_max == 0.25 and base.axes["y"].v_max == 0.3 and math.isinf(base.axes["z"].v_max)
    far = SMALL.replace("target = [-0.1, 0.1]", "target = [0.3, 0.35]").replace("duration = 0.6", "duration = 2.5")
    sc, _ = sweep.case_scenario(sweep.load_spec(_spec_file(tmp_path, far, "far.toml")), 0)
    speed = np.abs(tmc_run(sc).axes["x"].velocity)
    # at the cap, to the case's model error (a x 0.9 ... 1.1 inside the controller: 0.03 % over, measured); uncapped,
    # this move peaks at 0.99 m/s
    assert 0.2499 < speed.max() <= 0.25 * 1.001
