"""The public API: every name in ``__all__`` resolves, the import stays light, the README's first Python example runs
as written."""

import re
import subprocess
import sys
from pathlib import Path

import pytest

import tmc_mujoco

README = Path(__file__).resolve().parents[1] / "README.md"


def test_every_public_name_resolves():
    for name in tmc_mujoco.__all__:
        assert getattr(tmc_mujoco, name) is not None, name
    with pytest.raises(AttributeError, match="no attribute 'nope'"):
        _ = tmc_mujoco.nope


def test_import_does_not_load_mujoco_or_rerun():
    code = "import sys, tmc_mujoco; print('mujoco' in sys.modules, 'rerun' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.split() == ["False", "False"]


def test_version_is_the_installed_metadata():
    from importlib.metadata import version

    assert tmc_mujoco.__version__ == version("tmc_mujoco")


def test_readme_first_python_example_runs(tmp_path):
    block = re.search(r"```python\n(.*?)```", README.read_text(), re.S).group(1)
    proc = subprocess.run([sys.executable, "-c", block], cwd=tmp_path, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert (tmp_path / "out" / "paper.rrd").stat().st_size > 0
    first = proc.stdout.splitlines()[0].split()
    # T* of the paper's example from its closed form (see tests/apps/test_reproduce.py): 2.50652513...
    assert float(first[0]) == pytest.approx(2.5065251304613447, abs=1e-9)


def test_every_package_folder_is_installed():
    """pyproject.toml lists the packages by hand (models/, scenarios/ and sweeps/ are mapped into the package):
    a new folder under tmc_mujoco/ that the list misses would be absent from a plain `pip install .`."""
    import tomllib

    root = README.parent
    listed = set(tomllib.loads((root / "pyproject.toml").read_text())["tool"]["setuptools"]["packages"])
    found = {".".join(p.parent.relative_to(root).parts) for p in (root / "tmc_mujoco").rglob("__init__.py")}
    assert found <= listed, sorted(found - listed)
    mapped = {"tmc_mujoco.models", "tmc_mujoco.scenarios", "tmc_mujoco.sweeps"}
    assert listed - mapped <= found, sorted(listed - mapped - found)
