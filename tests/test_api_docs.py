"""The API reference builds from the docstrings with pdoc, every warning an error (a docstring that names a member
that does not exist, a module that does not import): `python -m pdoc --docformat google -o DIR` on the layers."""

import os
import subprocess
import sys

MODULES = ["tmc_mujoco.core", "tmc_mujoco.control", "tmc_mujoco.sim", "tmc_mujoco.viz", "tmc_mujoco.apps",
           "tmc_mujoco.scenario", "tmc_mujoco.result", "tmc_mujoco.metrics", "tmc_mujoco.summary",
           "tmc_mujoco.errors", "tmc_mujoco.atomic", "tmc_mujoco.export"]


def test_api_reference_builds_without_warnings(tmp_path):
    # MuJoCo probes its GL backends with a subprocess on import; pdoc forbids that unless allowed.
    env = os.environ | {"MUJOCO_GL": "egl", "PDOC_ALLOW_EXEC": "1"}
    proc = subprocess.run([sys.executable, "-W", "error::UserWarning", "-m", "pdoc", "--docformat", "google",
                           "-o", str(tmp_path), *MODULES], capture_output=True, text=True, env=env, timeout=300)
    assert proc.returncode == 0, proc.stderr[-2000:]
    pages = {p.relative_to(tmp_path).as_posix() for p in tmp_path.rglob("*.html")}
    for page in ("tmc_mujoco/core/axis.html", "tmc_mujoco/core/planner.html", "tmc_mujoco/control.html",
                 "tmc_mujoco/sim/run.html", "tmc_mujoco/viz/recording.html", "tmc_mujoco/scenario.html"):
        assert page in pages
    assert "AxisModel" in (tmp_path / "tmc_mujoco/core/axis.html").read_text()
    assert "ExactSampled" in (tmp_path / "tmc_mujoco/control.html").read_text()  # the package lists its classes
