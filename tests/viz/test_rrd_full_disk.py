"""``--rrd`` on a full disk: one line naming the output (ENOSPC), exit 2, nothing left; before, Rerun's "File-writer
thread shut down prematurely" came out as a traceback."""

from __future__ import annotations

import errno
import os
import subprocess

import pytest

from tmc_mujoco import cli


def test_dev_full_is_enospc_one_line_and_no_summary(tmp_path, capsys):
    """/dev/full is a character device (written in place, never replaced): every write to it fails with ENOSPC."""
    if not os.path.exists("/dev/full"):
        pytest.skip("no /dev/full on this system")
    summary = tmp_path / "s.json"
    assert cli.main(["simulate", "--scenario", "paper", "--rrd", "/dev/full", "--summary", str(summary)]) == 2
    # (Rerun's own logger also reports the failed write, on file descriptor 2: capsys sees only Python's stderr.)
    assert capsys.readouterr().err == "tmc-mujoco: error: cannot write '/dev/full': No space left on device\n"
    assert not summary.exists()


@pytest.fixture
def tiny_disk(tmp_path):
    """A 64 KiB tmpfs (root only: skipped where mount is not permitted); unmounted afterwards."""
    d = tmp_path / "tiny"
    d.mkdir()
    r = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=64k", "tmpfs", str(d)], capture_output=True, text=True)
    if r.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs here: {r.stderr.strip() or r.returncode}")
    try:
        yield d
    finally:
        subprocess.run(["umount", str(d)], check=False)


def test_full_disk_mid_recording_is_enospc_and_leaves_nothing(tiny_disk, tmp_path, capsys):
    """The recording (~4.8 MB) fills the 64 KiB disk part way: Rerun's writer thread dies."""
    rrd, summary = tiny_disk / "g.rrd", tmp_path / "s.json"
    assert cli.main(["simulate", "--scenario", "gantry", "--rrd", str(rrd), "--summary", str(summary)]) == 2
    assert capsys.readouterr().err == f"tmc-mujoco: error: cannot write '{rrd}': No space left on device\n"
    assert os.listdir(tiny_disk) == [] and not summary.exists()


def test_write_rrd_raises_oserror_naming_the_path(tiny_disk):
    from tmc_mujoco import load_scenario, run, write_rrd

    result = run(load_scenario("paper"))
    with pytest.raises(OSError) as exc:
        write_rrd(result, tiny_disk / "p.rrd")
    assert exc.value.errno == errno.ENOSPC and exc.value.filename == str(tiny_disk / "p.rrd")
    assert os.listdir(tiny_disk) == []
