"""What every command shares: --version, no abbreviated flags, plain-text help, the table's units and legend, every
scenario option documented, progress only on a terminal."""

from __future__ import annotations

import importlib.metadata
import io
import re
import sys
from pathlib import Path

import pytest

import tmc_mujoco as tmc
from tmc_mujoco.cli import build_parser, main
from tmc_mujoco.control import CONTROLLERS
from tmc_mujoco.progress import bar

ROOT = Path(__file__).resolve().parents[2]
COMMANDS = ("plan", "simulate", "move", "reproduce", "bench", "sweep")


def test_version_is_the_installed_distribution(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["--version"])
    assert exc.value.code == 0
    assert capsys.readouterr().out == f"tmc-mujoco {importlib.metadata.version('tmc_mujoco')}\n"
    assert tmc.__version__ == importlib.metadata.version("tmc_mujoco")


@pytest.mark.parametrize(("argv", "flag"), [
    (["simulate", "--no"], "--no"),  # would have been --no-rrd
    (["simulate", "--sum", "x.json"], "--sum"),
    (["move", "0", "0", "0", "--from", "0", "0", "0", "--no-r"], "--no-r"),
    (["plan", "--a", "1", "--b", "1", "--u-max", "1", "--x0", "0", "0", "--tar", "1"], "--tar"),
])
def test_abbreviated_flags_are_refused(argv, flag, capsys):
    with pytest.raises(SystemExit) as exc:
        main(argv)
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "unrecognized arguments" in err and flag in err


def _helps():
    parser = build_parser()
    sub = next(a for a in parser._actions if a.dest == "command")
    yield "tmc-mujoco", parser.format_help()
    for name in COMMANDS:
        yield name, sub.choices[name].format_help()


@pytest.mark.parametrize(("name", "text"), list(_helps()))
def test_help_is_plain_text(name, text):
    assert "`" not in text, name
    assert not re.search(r":(func|mod|class|meth|data):", text), name


def test_every_parser_refuses_abbreviations():
    parser = build_parser()
    sub = next(a for a in parser._actions if a.dest == "command")
    assert parser.allow_abbrev is False
    assert all(sub.choices[name].allow_abbrev is False for name in COMMANDS)


def test_every_declared_option_is_in_the_docs_table():
    readme = (ROOT / "docs" / "scenarios.md").read_text()
    table = readme[readme.index("<!-- options:begin -->"): readme.index("<!-- options:end -->")]
    keys = {key for cls in CONTROLLERS.values() for key in cls.options}
    assert keys, "no options declared"
    for key in sorted(keys):
        row = next((line for line in table.splitlines() if line.startswith(f"| `{key}` |")), None)
        assert row is not None, f"[options] key {key!r} is not in the options table of docs/scenarios.md"
        for name, cls in CONTROLLERS.items():
            if key in cls.options:
                assert f"`{name}`" in row, (key, name)


def test_docs_options_table_is_the_generated_one():
    sys.path.insert(0, str(ROOT / "scripts"))
    try:
        import options_table
    finally:
        sys.path.pop(0)
    assert options_table.main(["--check"]) == 0, "run python scripts/options_table.py"


def test_simulate_table_has_units_and_a_legend(capsys, tmp_path):
    assert main(["simulate", "--scenario", "sync_demo", "--no-rrd", "--summary", str(tmp_path / "s.json"),
                 "--mode", "batched"]) == 0
    lines = capsys.readouterr().out.splitlines()
    head = lines[1].split()
    for column in ("t_start [s]", "target [m]", "planned [s]", "arrival [s]", "arr-plan [ticks]", "final error [m]"):
        assert column in lines[1], column
    assert "T*" not in lines[1]  # in a synchronized run the planned arrival is T_sync, not T*
    assert head[0] == "axis" and head[-1] == "switches"
    legend = "\n".join(lines)
    assert "T_sync in a synchronized run" in legend and "sign changes of u before arrival (+ after)" in legend


class _Terminal(io.StringIO):
    def isatty(self):
        return True


@pytest.mark.parametrize(("stream", "enabled", "shown"), [
    (_Terminal(), True, True), (_Terminal(), False, False), (io.StringIO(), True, False),
])
def test_progress_only_on_a_terminal_and_when_enabled(stream, enabled, shown):
    with bar(3, "frames", enabled=enabled, stream=stream) as b:
        for _ in range(3):
            b.update()
    assert ("frames" in stream.getvalue()) is shown


def test_the_mode_choices_are_the_simulations():
    # The CLI cannot import sim/ (MuJoCo) to build its parser; the two lists must still agree.
    from tmc_mujoco.cli.common import MODES as CLI_MODES
    from tmc_mujoco.sim.run import MODES

    assert CLI_MODES == MODES
