"""``--trajectory`` and ``--plot`` of simulate, move and plan: the files read back equal the run (or the plan's closed
form), a missing extra is one line and exit 2 with nothing written, an unknown suffix is refused before the run."""

from __future__ import annotations

import math
import sys

import numpy as np
import pytest

import tmc_mujoco as tmc
from tmc_mujoco import export
from tmc_mujoco.cli import main
from tmc_mujoco.resources import models_dir

SCENARIO = f"""
name = "short"
model = "{models_dir() / "paper_axis.xml"}"
duration = 3.0
control_period = 0.001
controller = "exact"
[axes.x]
initial = [-3.0, 5.0]
reference = [[0.0, 2.0], [2.8, 2.5]]
"""


@pytest.fixture(scope="module")
def short(tmp_path_factory):
    """The paper's axis from (-3, 5) to 2, then a small step at 2.8 s: the scenario file and its run. The step is
    still under way at the end (so the command exits 4, not arrived, with every output written)."""
    path = tmp_path_factory.mktemp("scen") / "short.toml"
    path.write_text(SCENARIO)
    return path, tmc.run(tmc.load_scenario(str(path)))


def _read(path):
    if path.suffix == ".csv":
        data = np.loadtxt(path, delimiter=",", skiprows=1)
        header = path.read_text().splitlines()[0].split(",")
        return {name: data[:, i] for i, name in enumerate(header)}
    if path.suffix == ".npz":
        with np.load(path) as z:
            return {name: z[name] for name in z.files}
    pd = pytest.importorskip("pandas")
    return {name: col.to_numpy() for name, col in pd.read_parquet(path).items()}


@pytest.mark.parametrize("suffix", [".csv", ".npz", ".parquet"])
def test_simulate_trajectory_reads_back_as_the_run(short, tmp_path, suffix, capsys):
    scenario, result = short
    out = tmp_path / f"t{suffix}"
    assert main(["simulate", str(scenario), "--no-rrd", "--summary", str(tmp_path / "s.json"),
                 "--trajectory", str(out)]) == 4
    assert f"trajectory {out}" in capsys.readouterr().out
    cols = _read(out)
    assert list(cols) == ["time", "x.position", "x.velocity", "x.input", "x.reference", "x.s"]
    tr = result.axes["x"]
    # The CLI's run and the fixture's are separate runs of one deterministic scenario: bitwise equal.
    np.testing.assert_array_equal(cols["time"], result.time)
    for name, values in (("position", tr.position), ("velocity", tr.velocity), ("input", tr.control),
                         ("reference", tr.reference), ("s", tr.switching)):
        np.testing.assert_array_equal(cols[f"x.{name}"], values, err_msg=name)
    # Independent of the run's own bookkeeping: the reference is the scenario's steps, the start its initial state.
    assert cols["time"][0] == 0.0 and cols["x.position"][0] == -3.0 and cols["x.velocity"][0] == 5.0
    np.testing.assert_array_equal(cols["x.reference"], np.where(cols["time"] < 2.8 - 1e-9, 2.0, 2.5))
    model = tr.model
    s = model.switching_function(cols["x.position"], cols["x.velocity"], cols["x.reference"])
    np.testing.assert_allclose(cols["x.s"], s, rtol=0, atol=1e-12)


def _arc(a, acc, x1, x2, t):
    """Closed form of x1' = x2, x2' = a x2 + acc from (x1, x2), a != 0 (written out here, not the package's)."""
    e = np.exp(a * t)
    return x1 + (x2 + acc / a) * (e - 1.0) / a - acc * t / a, (x2 + acc / a) * e - acc / a


@pytest.mark.parametrize("suffix", [".csv", ".npz"])
def test_plan_trajectory_is_the_closed_form(tmp_path, suffix, capsys):
    out = tmp_path / f"p{suffix}"
    assert main(["plan", "--a", "1", "--b", "2", "--u-max", "3", "--x0", "-3", "5", "--target", "2",
                 "--samples", "101", "--trajectory", str(out)]) == 0
    assert "(101 samples)" in capsys.readouterr().out
    cols = _read(out)
    plan = tmc.AxisModel(1.0, 2.0, 3.0).plan((-3.0, 5.0), 2.0)
    t = cols["time"]
    assert t.size == 101 and t[0] == 0.0 and t[-1] == plan.duration
    assert math.isclose(plan.duration, 2.50653, abs_tol=5e-6)  # the README's T*
    first = t < plan.switch_time
    x1, x2 = _arc(1.0, 2.0 * -3.0, -3.0, 5.0, t[first])
    np.testing.assert_allclose(cols["x.position"][first], x1, rtol=0, atol=1e-12)
    np.testing.assert_allclose(cols["x.velocity"][first], x2, rtol=0, atol=1e-12)
    # The final arc, integrated forward from the switch state: it ends on the target at rest.
    sx, sv = plan.switch_state
    x1, x2 = _arc(1.0, 2.0 * 3.0, sx, sv, t[~first] - plan.switch_time)
    np.testing.assert_allclose(cols["x.position"][~first], x1, rtol=0, atol=1e-9)
    np.testing.assert_allclose(cols["x.velocity"][~first], x2, rtol=0, atol=1e-9)
    assert (cols["x.position"][-1], cols["x.velocity"][-1]) == (2.0, 0.0)
    np.testing.assert_array_equal(cols["x.input"], np.where(first, -3.0, np.where(t < plan.duration, 3.0, 0.0)))
    assert np.all(cols["x.reference"] == 2.0)
    np.testing.assert_allclose(cols["x.s"][~first], 0.0, atol=1e-9)  # the final arc is the switching curve


def test_plan_samples_needs_trajectory(capsys):
    assert main(["plan", "--a", "1", "--b", "2", "--u-max", "3", "--x0", "0", "0", "--samples", "5"]) == 2
    assert capsys.readouterr().err == "tmc-mujoco: error: --samples N needs --trajectory PATH\n"


@pytest.mark.parametrize(("flag", "name", "message"), [
    ("--plot", "f.gif", "figure 'f.gif': unknown format '.gif'; formats: .png, .svg, .pdf"),
    ("--trajectory", "t.txt", "trajectory 't.txt': unknown format '.txt'; formats: .csv, .npz, .parquet"),
])
def test_unknown_suffix_is_refused_before_the_run(short, tmp_path, capsys, flag, name, message):
    rrd, summ = tmp_path / "r.rrd", tmp_path / "s.json"
    argv = ["simulate", str(short[0]), "--rrd", str(rrd), "--summary", str(summ), flag, str(tmp_path / name)]
    assert main(argv) == 2
    captured = capsys.readouterr()
    assert captured.err == f"tmc-mujoco: error: {message.replace(name, str(tmp_path / name))}\n"
    assert captured.out == ""  # no table: nothing ran
    assert sorted(p.name for p in tmp_path.iterdir()) == []


@pytest.mark.parametrize(("flag", "name", "hidden", "extra"), [
    ("--plot", "f.png", "matplotlib.figure", "tmc_mujoco[plot]"),
    ("--trajectory", "t.parquet", "pyarrow", "tmc_mujoco[sweep]"),
])
def test_missing_extra_is_one_line_exit_2_nothing_written(short, tmp_path, capsys, monkeypatch, flag, name, hidden,
                                                          extra):
    monkeypatch.setitem(sys.modules, hidden, None)  # import of a None entry raises ImportError
    argv = ["simulate", str(short[0]), "--rrd", str(tmp_path / "r.rrd"), "--summary", str(tmp_path / "s.json"),
            flag, str(tmp_path / name)]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("tmc-mujoco: error: ") and extra in err
    assert list(tmp_path.iterdir()) == []


def test_simulate_plot_png_and_svg(short, tmp_path, capsys):
    pytest.importorskip("matplotlib")
    for suffix, magic in ((".png", b"\x89PNG\r\n\x1a\n"), (".svg", b"<?xml")):
        out = tmp_path / f"f{suffix}"
        assert main(["simulate", str(short[0]), "--no-rrd", "--summary", str(tmp_path / "s.json"),
                     "--plot", str(out)]) == 4
        assert f"figure     {out}" in capsys.readouterr().out
        assert out.read_bytes().startswith(magic)
    # Same run, same bytes: the PNG carries no date or version.
    first = (tmp_path / "f.png").read_bytes()
    main(["simulate", str(short[0]), "--no-rrd", "--summary", str(tmp_path / "s.json"),
          "--plot", str(tmp_path / "f.png")])
    assert (tmp_path / "f.png").read_bytes() == first


def test_figure_draws_the_run_and_its_switching_curves(short):
    pytest.importorskip("matplotlib")
    from tmc_mujoco.viz.figures import run_figure

    _, result = short
    fig = run_figure(result)
    axes = fig.get_axes()
    assert len(axes) == 4  # one axis: phase plane, position, velocity, input
    phase = axes[0]
    tr = result.axes["x"]
    lines = {line.get_label(): line for line in phase.get_lines()}
    np.testing.assert_array_equal(lines["trajectory"].get_xdata(), tr.position)
    np.testing.assert_array_equal(lines["trajectory"].get_ydata(), tr.velocity)
    curves = [ln for ln in phase.get_lines() if ln.get_linestyle() == "--"]
    assert len(curves) == 2 * len(tr.moves)  # both branches per move
    for k, move in enumerate(tr.moves):
        for line in curves[2 * k: 2 * k + 2]:
            x1, x2 = line.get_xdata(), line.get_ydata()
            s = tr.model.switching_function(x1, x2, move.target)
            np.testing.assert_allclose(s, 0.0, atol=1e-9)  # on the curve through (target, 0)
    switch = [ln for ln in phase.get_lines() if ln.get_marker() == "D"]
    assert [tuple(np.r_[ln.get_xdata(), ln.get_ydata()]) for ln in switch] == [m.plan.switch_state for m in tr.moves]
    np.testing.assert_array_equal(axes[3].get_lines()[0].get_ydata(), tr.control)


def test_move_controller_plot_and_trajectory(tmp_path, capsys):
    pytest.importorskip("matplotlib")
    summ, fig, traj = tmp_path / "s.json", tmp_path / "m.png", tmp_path / "m.npz"
    assert main(["move", "0.2", "0.1", "0.1", "--controller", "exact", "--mode", "batched", "--decimate", "5",
                 "--no-rrd", "--summary", str(summ), "--plot", str(fig), "--trajectory", str(traj)]) == 0
    out = capsys.readouterr().out
    assert "controller exact" in out
    import json

    data = json.loads(summ.read_text())
    assert data["controller"] == "exact"
    cols = _read(traj)
    for name, target in zip("xyz", (0.2, 0.1, 0.1), strict=True):
        arrival = data["axes"][name]["moves"][0]["arrival_time"]
        assert abs(arrival - data["t_sync"]) <= 2e-3
        after = cols["time"] >= arrival
        np.testing.assert_allclose(cols[f"{name}.position"][after], target, atol=1e-6)
    assert fig.read_bytes().startswith(b"\x89PNG")
    # the lookup-table law knows no friction, which the bundled gantry has: refused in one line
    assert main(["move", "0.2", "0.1", "0.1", "--controller", "lut", "--no-rrd"]) == 2
    assert capsys.readouterr().err.strip().endswith("coulomb 2.0: use the exact controller")


def test_move_refuses_controllers_that_cannot_synchronize(capsys):
    with pytest.raises(SystemExit) as exc:  # argparse's own refusal
        main(["move", "0.1", "0", "0", "--controller", "lqr", "--no-rrd"])
    assert exc.value.code == 2
    assert "invalid choice: 'lqr' (choose from 'exact', 'lut')" in capsys.readouterr().err
    with pytest.raises(tmc.InvalidParameter, match="cannot make synchronized moves; controllers that can: exact, lut"):
        from tmc_mujoco.apps.move import move_scenario

        move_scenario((0, 0, 0), (0.1, 0, 0), 1.0, "ptos")


def test_table_columns_round_trip_all_formats(short, tmp_path):
    cols = export.run_columns(short[1])
    for suffix in (".csv", ".npz", ".parquet"):
        if suffix == ".parquet":
            pytest.importorskip("pyarrow")
        path = export.write_table(cols, tmp_path / f"c{suffix}")
        back = _read(path)
        assert list(back) == list(cols)
        for k in cols:
            np.testing.assert_array_equal(back[k], cols[k])
