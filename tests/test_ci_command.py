"""The README's fresh-machine test command is the one CI runs, word for word, and it cannot reuse an environment."""

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _readme_commands():
    text = (ROOT / "README.md").read_text()
    section = text.split("## On a fresh machine", 1)[1].split("\n## ", 1)[0]
    return re.findall(r"```bash\n(.+?)\n```", section, flags=re.S)


def test_ci_runs_the_readme_test_command_verbatim():
    commands = _readme_commands()
    assert len(commands) == 2, commands
    test_command = commands[1]
    assert "pytest" in test_command
    ci_lines = (ROOT / ".ci" / "run").read_text().splitlines()
    assert test_command in ci_lines


def test_the_test_command_makes_a_new_environment_with_the_pinned_versions():
    test_command = _readme_commands()[1]
    assert "mktemp -d" in test_command and ".venv" not in test_command
    assert "-c constraints.txt" in test_command
    pinned = {line.split("==")[0].lower() for line in (ROOT / "constraints.txt").read_text().splitlines()
              if line and not line.startswith("#")}
    # what the core and the test extra name must be pinned, or CI's versions drift
    for name in ("mujoco", "numpy", "rerun-sdk", "scipy", "pytest", "pytest-xdist", "hypothesis"):
        assert name in pinned, name
