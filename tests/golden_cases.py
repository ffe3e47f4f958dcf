"""The bundled runs whose outputs are stored in tests/apps/golden/, and how to reduce an output to what must not
change (machine-dependent values out: timings and absolute paths). The stored files are compared as data
(tests/golden_compare.py), not as text."""

from __future__ import annotations

import contextlib
import io
import json
import tempfile
from pathlib import Path

from tmc_mujoco.cli import main

_TIMING_KEYS = {"runtime"}


def _strip(value):
    if isinstance(value, dict):
        return {k: ("<path>" if k == "model" else _strip(v)) for k, v in value.items()
                if k not in _TIMING_KEYS and not k.endswith("_ns")}
    if isinstance(value, list):
        return [_strip(v) for v in value]
    return value


def _json(path: Path):
    return _strip(json.loads(path.read_text()))


def dump(data) -> str:
    """The stored form of a case's output."""
    return json.dumps(data, indent=1, sort_keys=True) + "\n"


def _run(argv) -> str:
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        assert main(argv) == 0
    return out.getvalue()


def produce(name: str):
    """The case's output, parsed and stripped of what differs between runs."""
    with tempfile.TemporaryDirectory() as tmp:
        t = Path(tmp)
        argv, reader = CASES[name]
        _run([a.replace("{tmp}", tmp) for a in argv])
        return reader(t)


CASES = {
    "simulate_gantry": (["simulate", "--scenario", "gantry", "--no-rrd", "--summary", "{tmp}/s.json"],
                        lambda t: _json(t / "s.json")),
    "simulate_paper": (["simulate", "--scenario", "paper", "--no-rrd", "--summary", "{tmp}/s.json"],
                       lambda t: _json(t / "s.json")),
    "simulate_sync_demo": (["simulate", "--scenario", "sync_demo", "--no-rrd", "--summary", "{tmp}/s.json",
                            "--mode", "batched"], lambda t: _json(t / "s.json")),
    "move": (["move", "0.3", "-0.2", "0.1", "--from", "0.05", "0", "0.02", "--no-rrd", "--summary", "{tmp}/m.json"],
             lambda t: _json(t / "m.json")),
    "reproduce": (["reproduce", "--out", "{tmp}/rep", "--no-rrd", "--horizon", "9"],
                  lambda t: _json(t / "rep" / "report.json")),
}


def sweep_case_table() -> str:
    return _run(["sweep", "gantry", "--case", "3"])
