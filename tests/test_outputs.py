"""Outputs never destroy data: streams are written in place, conflicting paths are refused before anything runs,
leftovers of killed runs are removed. Checked on the file system itself."""

import os
import stat
import subprocess
import sys
import threading

import pytest

from tmc_mujoco.atomic import atomic_path, check_outputs, is_stream, remove_stale_temporaries, staged
from tmc_mujoco.errors import OutputConflict


def _dead_pid() -> int:
    proc = subprocess.Popen([sys.executable, "-c", "pass"])
    proc.wait()
    return proc.pid


def test_fifo_is_written_in_place_and_stays_a_fifo(tmp_path):
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    got = []
    reader = threading.Thread(target=lambda: got.append(fifo.read_text()))
    reader.start()
    with atomic_path(fifo) as p:
        assert p == fifo
        p.write_text("through the pipe\n")
    reader.join(10)
    assert got == ["through the pipe\n"]
    assert stat.S_ISFIFO(os.stat(fifo).st_mode)
    assert sorted(x.name for x in tmp_path.iterdir()) == ["pipe"]


def test_symlink_to_a_character_device_is_not_replaced(tmp_path):
    link = tmp_path / "null"
    link.symlink_to("/dev/null")
    assert is_stream(link)
    with staged(link, tmp_path / "file.json") as (a, b):
        a.write_text("gone\n")
        b.write_text("{}\n")
    assert link.is_symlink() and os.readlink(link) == "/dev/null"
    assert stat.S_ISCHR(os.stat("/dev/null").st_mode)
    assert (tmp_path / "file.json").read_text() == "{}\n"


def test_regular_files_folders_and_missing_paths_are_not_streams(tmp_path):
    (tmp_path / "f").write_text("x")
    assert not is_stream(tmp_path / "f")
    assert not is_stream(tmp_path)
    assert not is_stream(tmp_path / "missing")


def test_stale_temporaries_of_dead_processes_are_removed_live_ones_kept(tmp_path):
    dead = tmp_path / f".out.rrd.{_dead_pid()}-0123456789ab.tmp"
    live = tmp_path / f".out.rrd.{os.getpid()}-0123456789ab.tmp"
    other = tmp_path / ".someone-else.tmp"
    for p in (dead, live, other):
        p.write_text("")
    assert remove_stale_temporaries(tmp_path) == [dead]
    assert not dead.exists() and live.exists() and other.exists()
    dead2 = tmp_path / f".s.json.{_dead_pid()}-abcdefabcdef.tmp"
    dead2.write_text("")
    with atomic_path(tmp_path / "s.json") as p:  # writing into the folder cleans it
        p.write_text("{}")
    assert not dead2.exists()


def test_same_file_twice_is_refused(tmp_path):
    with pytest.raises(OutputConflict, match=r"--summary '.*o.x' is also the --rrd output"):
        check_outputs({"--rrd": tmp_path / "o.x", "--summary": tmp_path / "sub" / ".." / "o.x"})


def test_existing_file_through_a_symlink_is_the_same_file(tmp_path):
    (tmp_path / "real.json").write_text("keep")
    (tmp_path / "alias.json").symlink_to(tmp_path / "real.json")
    with pytest.raises(OutputConflict, match="is also the a output"):
        check_outputs({"a": tmp_path / "real.json", "b": tmp_path / "alias.json"})


def test_an_input_as_output_is_refused(tmp_path):
    spec = tmp_path / "scenario.toml"
    spec.write_text("x")
    with pytest.raises(OutputConflict, match=r"--summary '.*scenario.toml' is the scenario it reads"):
        check_outputs({"--rrd": None, "--summary": spec}, {"scenario": spec})


def test_stdout_at_most_once_and_streams_may_repeat(tmp_path):
    check_outputs({"a": "-", "b": tmp_path / "x"})
    check_outputs({"a": "/dev/null", "b": "/dev/null"})
    with pytest.raises(OutputConflict, match="a and b both write to standard output"):
        check_outputs({"a": "-", "b": "-"})
