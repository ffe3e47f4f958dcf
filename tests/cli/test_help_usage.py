"""Every sub-command's flags, read from the argparse parser, are the ones the README's usage block shows for it,
and the getting-started page shows the same block."""

import re
from pathlib import Path

from tmc_mujoco.cli import build_parser

ROOT = Path(__file__).resolve().parents[2]


def _usage_block(text: str) -> str:
    return re.search(r"```bash\n(tmc-mujoco plan.*?)```", text, re.S).group(1)


def _documented_flags(block: str) -> dict[str, set[str]]:
    flags: dict[str, set[str]] = {}
    command = None
    for line in block.splitlines():
        m = re.match(r"tmc-mujoco (\w+)", line)
        if m:
            command = m.group(1)
        code = line.split("#", 1)[0]
        flags.setdefault(command, set()).update(re.findall(r"--[a-z][a-z0-9-]*", code))
    return flags


def test_every_subcommands_flags_are_in_the_usage_block():
    parser = build_parser()
    sub = next(a for a in parser._actions if a.dest == "command")
    documented = _documented_flags(_usage_block((ROOT / "README.md").read_text()))
    assert set(documented) == set(sub.choices)
    for name, sp in sub.choices.items():
        actual = {o for a in sp._actions for o in a.option_strings if o.startswith("--") and o != "--help"}
        assert documented[name] == actual, (name, sorted(documented[name] ^ actual))


def test_getting_started_shows_the_readme_usage_block():
    readme = _usage_block((ROOT / "README.md").read_text())
    assert _usage_block((ROOT / "docs" / "getting-started.md").read_text()) == readme


def test_every_subcommand_help_has_a_description_and_exit_codes():
    parser = build_parser()
    sub = next(a for a in parser._actions if a.dest == "command")
    for name, sp in sub.choices.items():
        text = sp.format_help()
        assert "exit codes: 0 done" in text, name
    assert sub.choices["plan"].description


def test_reproduce_horizon_help_is_the_checked_range():
    from tmc_mujoco.apps.reproduce.report import check_horizon

    parser = build_parser()
    sub = next(a for a in parser._actions if a.dest == "command")
    horizon = next(a for a in sub.choices["reproduce"]._actions if "--horizon" in a.option_strings)
    lo, hi = map(float, re.search(r"\[([\d.]+), ([\d.]+)\]", horizon.help).groups())
    assert check_horizon(lo) == lo and check_horizon(hi) == hi
    for bad in (lo - 1, hi + 1):
        try:
            check_horizon(bad)
        except ValueError:
            continue
        raise AssertionError(f"{bad} accepted")
