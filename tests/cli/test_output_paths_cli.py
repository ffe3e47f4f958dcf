"""Every output path of every sub-command is checked against every file the run reads and refused in one line,
exit 2, before anything runs and with nothing written; a trailing '/' on an output is refused the same way."""

from __future__ import annotations

import os
import re
from pathlib import Path

import pytest

from tmc_mujoco.cli import main
from tmc_mujoco.resources import bundled_scenarios, models_dir


def _files(folder: Path) -> dict[str, bytes]:
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


def test_the_scenario_reads_the_model_beside_it(inputs):
    assert re.search(r'(?m)^model = "model.xml"', (inputs / "base.toml").read_text())


@pytest.fixture
def inputs(tmp_path, monkeypatch):
    """A scenario with a model of its own, and a two-case sweep SPEC on it, in the working directory."""
    (tmp_path / "model.xml").write_bytes((models_dir() / "cartesian3.xml").read_bytes())
    gantry = bundled_scenarios()["gantry"].read_text()
    (tmp_path / "base.toml").write_text(re.sub(r'(?m)^model = "[^"]*"', 'model = "model.xml"', gantry))
    (tmp_path / "spec.toml").write_text('base = "base.toml"\nn_cases = 2\nseed = 1\nduration = 2.5\n\n'
                                        "[axes.x]\nposition = [-0.1, 0.1]\nvelocity = [0, 0]\ntarget = [0, 0]\n")
    (tmp_path / "notes.txt").write_text("my notes")
    (tmp_path / "t.csv").symlink_to("model.xml")  # written through, it would replace the model
    monkeypatch.chdir(tmp_path)
    return tmp_path


@pytest.mark.parametrize(("argv", "message"), [
    (["sweep", "spec.toml", "--case", "0", "--rrd", "spec.toml"], "--rrd 'spec.toml' is the sweep spec it reads"),
    (["sweep", "spec.toml", "--case", "0", "--rrd", "base.toml"], "--rrd 'base.toml' is the base scenario it reads"),
    (["sweep", "spec.toml", "--case", "0", "--rrd", "model.xml"], "--rrd 'model.xml' is the model it reads"),
    (["sweep", "spec.toml", "--out", "spec.toml"], "--out 'spec.toml' is the sweep spec it reads"),
    (["sweep", "spec.toml", "--out", "./base.toml"], "--out 'base.toml' is the base scenario it reads"),
    (["simulate", "base.toml", "--no-rrd", "--trajectory", "t.csv"], "--trajectory 't.csv' is the model it reads"),
    (["simulate", "base.toml", "--no-rrd", "--plot", "base.toml"], "--plot 'base.toml' is the scenario it reads"),
    (["simulate", "base.toml", "--summary", "notes.txt/"],
     "--summary 'notes.txt/': a trailing '/' names a folder ('notes.txt' is a file)"),
    (["move", "0.1", "0", "0", "--rrd", "new/", "--no-progress"],
     "--rrd 'new/': a trailing '/' names a folder ('new' does not exist)"),
    (["sweep", "spec.toml", "--out", "notes.txt/"], "--out 'notes.txt/': a trailing '/' names a folder"),
    (["plan", "--a", "0", "--b", "1", "--u-max", "1", "--x0", "1", "0", "--trajectory", "notes.txt/"],
     "--trajectory 'notes.txt/': a trailing '/' names a folder ('notes.txt' is a file)"),
])
def test_an_output_that_is_an_input_or_a_folder_is_one_line_exit_2_nothing_written(inputs, capsys, argv, message):
    before = _files(inputs)
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and message in err, err
    assert _files(inputs) == before and not (inputs / "out").exists() and not (inputs / "new").exists()


def _no_run(*_args, **_kwargs):
    raise AssertionError("ran although an output was the file it reads")


def test_bench_json_linked_to_a_bundled_model_is_refused_before_timing(inputs, capsys, monkeypatch):
    import tmc_mujoco.apps.bench as app

    monkeypatch.setattr(app, "run_bench", _no_run)
    model = models_dir() / "cartesian3.xml"
    before = model.read_bytes()
    os.symlink(model, inputs / "figures.json")  # written through, it would replace the model
    assert main(["bench", "--json", "figures.json", "--no-progress"]) == 2
    assert "--json 'figures.json' is the bundled model cartesian3.xml it reads" in capsys.readouterr().err
    assert model.read_bytes() == before


def test_reproduce_report_linked_to_its_model_is_refused_before_any_run(inputs, capsys, monkeypatch):
    pytest.importorskip("control")
    import tmc_mujoco.apps.reproduce.report as report

    monkeypatch.setattr(report, "_run_studies", _no_run)
    model = models_dir() / "paper_axis.xml"
    before = model.read_bytes()
    (inputs / "rep").mkdir()
    os.symlink(model, inputs / "rep" / "report.md")
    assert main(["reproduce", "--out", "rep", "--no-figures", "--no-progress"]) == 2
    assert "report.md 'rep/report.md' is the model it reads" in capsys.readouterr().err
    assert model.read_bytes() == before
