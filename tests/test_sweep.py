"""Tests of the Monte-Carlo sweep (tmc_mujoco.sweep): SPEC validation, seeding, executors, failures."""

from __future__ import annotations

import math

import pytest

from tmc_mujoco import cli, sweep
from tmc_mujoco.errors import ScenarioError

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


def test_case_seed_depends_only_on_seed_and_index(tmp_path):
    spec = sweep.load_spec(_spec_file(tmp_path))
    assert sweep.case_seed(11, 3) == sweep.case_seed(11, 3)
    assert len({sweep.case_seed(11, k) for k in range(100)}) == 100
    assert 0 <= sweep.case_seed(11, 0) < 2**63
    p3 = sweep.case_parameters(spec, 3)
    assert p3 == sweep.case_parameters(spec, 3)
    assert p3 != sweep.case_parameters(spec, 2)
    q = p3["axes"]["x"]
    assert -0.05 <= q["x0"] <= 0.05 and -0.1 <= q["target"] <= 0.1
    d = p3["disturbances"]["x"]
    assert 0.01 <= d["stop"] - d["start"] <= 0.02


def test_in_process_pool_and_dask_give_the_same_rows(tmp_path):
    distributed = pytest.importorskip("distributed")
    spec = sweep.load_spec(_spec_file(tmp_path))
    serial = [r for k in range(spec.n_cases) for r in sweep.run_case(spec, k)]
    assert [r["status"] for r in serial] == ["ok"] * 4
    for r in serial:
        assert r["arrival_minus_T_star"] == pytest.approx(r["arrival"] - r["T_star"])
        assert -1e-9 <= r["arrival_minus_T_star"] < 0.6

    pool = sweep.run_sweep(spec, workers=2, progress=False)
    assert _key(pool.rows) == _key(serial)

    with distributed.LocalCluster(n_workers=1, threads_per_worker=2, processes=True, host="127.0.0.1",
                                  dashboard_address=None) as cluster:
        dask = sweep.run_sweep(spec, scheduler=cluster.scheduler_address, progress=False)
        assert dask.executor.startswith("dask")
        assert _key(dask.rows) == _key(serial)
        # The CLI path, Parquet output, read back.
        pd = pytest.importorskip("pandas")
        pytest.importorskip("pyarrow")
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


def test_missing_spec_and_malformed_toml(tmp_path, capsys):
    assert cli.main(["sweep", str(tmp_path / "none.toml")]) == 2
    assert "cannot read sweep spec" in capsys.readouterr().err
    p = _spec_file(tmp_path, "base = \n", "broken.toml")
    with pytest.raises(ScenarioError, match="malformed TOML"):
        sweep.load_spec(p)


def test_failing_cases_report_their_seed_and_keep_the_others(tmp_path):
    # The paper axis (a = 1) reaches its target only from |x2| < 6 m/s: the cases drawn above fail in the run.
    spec = sweep.load_spec(_spec_file(tmp_path, """
base = "paper"
n_cases = 6
seed = 2
duration = 1.5
[axes.x]
position = [-0.5, 0.5]
velocity = [-1.0, 9.0]
target = [-0.5, 0.5]
""", "paper_sweep.toml"))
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
