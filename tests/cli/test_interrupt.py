"""Ctrl-C anywhere after the interpreter's own start-up: ``tmc-mujoco: interrupted``, exit 130, no traceback, no
output left behind."""

from __future__ import annotations

import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from tmc_mujoco.resources import bundled_scenarios

SCRIPT = Path(sys.executable).with_name("tmc-mujoco")

# SIGINT sent to itself the moment a module is first imported: at a known point, however loaded the machine is
INTERRUPT_AT_IMPORT = """
import importlib.abc, os, signal, sys

class Interrupt(importlib.abc.MetaPathFinder):
    def find_spec(self, name, path, target=None):
        if name == sys.argv[1]:
            os.kill(os.getpid(), signal.SIGINT)
        return None

sys.meta_path.insert(0, Interrupt())
from tmc_mujoco.cli import main
sys.exit(main(sys.argv[2:]))
"""


def _simulate_args(tmp_path: Path) -> list[str]:
    return ["simulate", "--no-rrd", "--summary", str(tmp_path / "s.json"), "--no-progress"]


def _assert_interrupted(proc: subprocess.CompletedProcess, tmp_path: Path) -> None:
    assert "Traceback" not in proc.stderr, proc.stderr
    assert proc.stderr.strip().splitlines()[-1:] == ["tmc-mujoco: interrupted"], proc.stderr
    assert proc.returncode == 130
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("module", [
    "numpy",                     # the parser's sub-commands load the planner: once during `import tmc_mujoco`
    "tmc_mujoco.apps.move",      # building the parser
    "tmc_mujoco.scenario",       # reading the scenario
    "mujoco",                    # loading the simulator
    "tmc_mujoco.summary",        # after the run, before the summary is written
])
def test_sigint_during_an_import_is_an_interrupt(module, tmp_path):
    proc = subprocess.run([sys.executable, "-c", INTERRUPT_AT_IMPORT, module, *_simulate_args(tmp_path)],
                          capture_output=True, text=True, timeout=120, cwd=tmp_path)
    _assert_interrupted(proc, tmp_path)


def _wait_for_numpy(pid: int, timeout: float = 60.0) -> None:
    """Until the process has mapped numpy's core library: it is loaded inside main(), so the interpreter's own
    start-up (where Python, not the program, handles SIGINT) is over, however loaded the machine is."""
    maps, end = Path(f"/proc/{pid}/maps"), time.monotonic() + timeout
    while "_multiarray_umath" not in maps.read_text():
        assert time.monotonic() < end, "numpy never loaded"
        time.sleep(0.002)


@pytest.mark.skipif(not SCRIPT.exists() or not Path("/proc/self/maps").exists(),
                    reason="needs the console script next to this interpreter and /proc")
@pytest.mark.parametrize("delay", [0.0, 0.1, 0.3, 0.6])
def test_sigint_after_a_delay_to_the_console_script(delay, tmp_path, tmp_path_factory):
    # The gantry demo stretched to 120 s of simulated time (the moves end by 12 s, then it holds): ~6 s of wall time
    # on a quiet machine, so each delay lands in the parsing or the run, never after it (the 12 s demo alone takes
    # ~0.9 s, and a late signal found it finished and its summary written).
    scenario = tmp_path_factory.mktemp("scenario") / "long.toml"
    scenario.write_text(bundled_scenarios()["gantry"].read_text().replace("duration = 12.0 ", "duration = 120.0 "))
    assert "duration = 120.0" in scenario.read_text()
    proc = subprocess.Popen([str(SCRIPT), *_simulate_args(tmp_path), str(scenario)], cwd=tmp_path, text=True,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    _wait_for_numpy(proc.pid)
    time.sleep(delay)
    proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=120)
    _assert_interrupted(subprocess.CompletedProcess(proc.args, proc.returncode, out, err), tmp_path)


def test_an_extension_interrupted_while_it_initialises_is_an_interrupt(monkeypatch, capsys):
    # seen with SIGINT during `import mujoco`: its module init turns the KeyboardInterrupt into an ImportError
    import tmc_mujoco.cli.plan as plan_cli

    def interrupted_import(_args):
        try:
            raise KeyboardInterrupt
        except KeyboardInterrupt as exc:
            raise ImportError("initialization failed") from exc

    monkeypatch.setattr(plan_cli, "_plan", interrupted_import)
    from tmc_mujoco.cli import main

    assert main(["plan", "--a", "0", "--b", "1", "--u-max", "1", "--x0", "1", "0"]) == 130
    assert capsys.readouterr().err == "tmc-mujoco: interrupted\n"


def test_an_import_error_of_another_cause_is_not_hidden(monkeypatch):
    import tmc_mujoco.cli.plan as plan_cli

    monkeypatch.setattr(plan_cli, "_plan", lambda _args: (_ for _ in ()).throw(ImportError("no module named x")))
    from tmc_mujoco.cli import main

    with pytest.raises(ImportError, match="no module named x"):
        main(["plan", "--a", "0", "--b", "1", "--u-max", "1", "--x0", "1", "0"])


def test_an_interrupt_python_could_not_raise_is_raised_again(monkeypatch, capsys):
    # seen with SIGINT inside an import's module-lock callback: "Exception ignored in ...", and the run went on
    import gc
    import weakref

    import tmc_mujoco.cli.plan as plan_cli

    def raise_in_a_callback(_args):
        class Thing:
            pass

        def callback(_ref):
            raise KeyboardInterrupt

        thing = Thing()
        ref = weakref.ref(thing, callback)
        del thing
        gc.collect()
        for _ in range(10**7):  # the interrupt arrives at the next check of the interpreter's eval loop
            pass
        return ref and 0

    monkeypatch.setattr(plan_cli, "_plan", raise_in_a_callback)
    from tmc_mujoco.cli import main

    assert main(["plan", "--a", "0", "--b", "1", "--u-max", "1", "--x0", "1", "0"]) == 130
    assert capsys.readouterr().err == "tmc-mujoco: interrupted\n"
