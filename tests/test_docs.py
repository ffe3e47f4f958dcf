"""The docs site builds with every warning an error (``mkdocs build --strict``: a page missing from the nav, a broken
link, a docstring mkdocstrings cannot read), its controller example runs as written, and the README stays short."""

import os
import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PAGES = ["getting-started", "python-api", "controller", "method", "scenarios", "recordings", "paths", "robustness",
         "benchmarks", "api", "limits", "development", "third-order", "mutation"]


def test_docs_site_builds_strict(tmp_path):
    proc = subprocess.run([sys.executable, "-m", "mkdocs", "build", "--strict", "-q", "-d", str(tmp_path / "site")],
                          cwd=ROOT, capture_output=True, text=True, timeout=300,
                          env=os.environ | {"MUJOCO_GL": "egl"})
    assert proc.returncode == 0, proc.stderr[-3000:]
    for page in PAGES:
        assert (tmp_path / "site" / page / "index.html").is_file(), page
    api = (tmp_path / "site" / "api" / "index.html").read_text()
    for name in ("make_controller", "identify_axes", "from_physical", "acceleration_at", "plan_synchronized",
                 "write_rrd", "run_metrics", "load_scenario"):
        assert name in api, name


def test_build_output_is_ignored_by_git():
    ignored = (ROOT / ".gitignore").read_text().split()
    assert "site/" in ignored and "docs/api/" in ignored


def test_controller_example_runs_as_written(tmp_path):
    block = re.findall(r"```python\n(.*?)```", (ROOT / "docs" / "controller.md").read_text(), re.S)[1]
    proc = subprocess.run([sys.executable, "-c", block], cwd=tmp_path, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    # T* of the re-targeted move, from the state at tick 400, and the arrival within a tick of it
    t_star, arrived = map(float, re.findall(r"([\d.]+) s", proc.stdout)[:2])
    assert 0.0 <= arrived - t_star <= 0.001 + 1e-12, proc.stdout


def test_readme_is_at_most_300_lines_and_links_every_page():
    text = (ROOT / "README.md").read_text()
    assert len(text.splitlines()) <= 300
    for page in PAGES:
        assert f"(docs/{page}.md)" in text, page
    for section in ("## On a fresh machine", "## Outcomes and exit codes"):
        assert section in text, section


def test_readme_exit_codes_are_the_cli_docstring():
    from tmc_mujoco import cli

    table = (ROOT / "README.md").read_text().split("## Outcomes and exit codes", 1)[1].split("\n## ", 1)[0]
    codes = re.findall(r"^\| (\d+(?:\+N)?) \|", table, re.M)
    assert codes == ["0", "1", "2", "3", "4", "130", "128+N"]
    doc = cli.__doc__
    for code in ("0 done", "1 sweep", "2 bad input", "3 the run failed", "4 simulate, move", "130 interrupted",
                 "128+N"):
        assert code in doc, code


def test_every_per_axis_entity_of_the_recording_is_in_the_entity_table():
    from tmc_mujoco.viz import entities

    doc_paths = re.findall(r"^``((?:plots|phase)/\{axis\}/[^`|]+?)(?: \||``)", entities.__doc__, re.M)
    assert "plots/{axis}/v_max/upper" in doc_paths and "phase/{axis}/v_max" in doc_paths
    table = (ROOT / "docs" / "recordings.md").read_text()
    for path in doc_paths:
        assert f"`{path.strip()}" in table, path
