"""Outputs never destroy data: streams are written in place, conflicting paths are refused before anything runs,
leftovers of killed runs are removed. Checked on the file system itself (temporaries: tests/test_temporaries.py)."""

import os
import stat
import sys
import threading

import numpy as np
import pytest

from tmc_mujoco.atomic import atomic_path, check_outputs, is_stream, staged, write_text
from tmc_mujoco.errors import InvalidParameter, OutputConflict
from tmc_mujoco.export import write_table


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


def test_trailing_slash_on_an_existing_file_is_refused_and_the_file_kept(tmp_path):
    notes = tmp_path / "notes.txt"
    notes.write_text("my notes")
    with pytest.raises(InvalidParameter, match=r"--summary '.*notes.txt/': a trailing '/' names a folder "
                                               r"\('.*notes.txt' is a file\)"):
        check_outputs({"--summary": f"{notes}/"})
    with pytest.raises(NotADirectoryError):
        with atomic_path(f"{notes}/") as tmp:
            tmp.write_text("{}")
    assert notes.read_text() == "my notes" and os.listdir(tmp_path) == ["notes.txt"]


def test_trailing_slash_on_a_missing_path_is_refused_and_nothing_made(tmp_path):
    with pytest.raises(InvalidParameter, match=r"--rrd '.*new/': a trailing '/' names a folder"):
        check_outputs({"--rrd": f"{tmp_path}/new/"})
    with pytest.raises(IsADirectoryError):
        with atomic_path(f"{tmp_path}/new/") as tmp:
            tmp.write_text("{}")
    assert os.listdir(tmp_path) == []


def test_a_symlinked_output_is_written_through_and_stays_a_link(tmp_path):
    (tmp_path / "data").mkdir()
    target = tmp_path / "data" / "latest.json"
    target.write_text("old")
    os.chmod(target, 0o600)
    link = tmp_path / "latest.json"
    link.symlink_to(os.path.join("data", "latest.json"))  # relative, as ln -s makes them
    write_text(link, "new\n")
    assert link.is_symlink() and os.readlink(link) == os.path.join("data", "latest.json")
    assert target.read_text() == "new\n"
    assert stat.S_IMODE(os.stat(target).st_mode) == 0o600  # a private file stays private
    assert os.listdir(tmp_path / "data") == ["latest.json"]  # the temporary was beside the target, and is gone


def test_a_dangling_symlink_creates_its_target_but_no_folder(tmp_path):
    link = tmp_path / "out.json"
    link.symlink_to(tmp_path / "made.json")
    write_text(link, "{}\n")
    assert link.is_symlink() and (tmp_path / "made.json").read_text() == "{}\n"
    nowhere = tmp_path / "nowhere.json"
    nowhere.symlink_to(tmp_path / "missing" / "x.json")
    with pytest.raises(FileNotFoundError, match="nowhere.json"):
        write_text(nowhere, "{}\n")
    assert not (tmp_path / "missing").exists()


def test_an_output_linked_to_an_input_is_refused(tmp_path):
    model = tmp_path / "model.xml"
    model.write_text("<mujoco/>")
    (tmp_path / "s.json").symlink_to(model)
    with pytest.raises(OutputConflict, match=r"--summary '.*s.json' is the model it reads"):
        check_outputs({"--summary": tmp_path / "s.json"}, {"model": model})


_WATCHED: dict = {}


def _audit(event, args):
    if event == "open" and _WATCHED and str(args[0]) in _WATCHED:
        _WATCHED[str(args[0])].append(args[1])


def _watch_opens(path) -> list:
    """The modes of every later Python-level open of ``path`` (builtins, io, numpy's own), via the audit hook."""
    if not _WATCHED.get("_hooked"):
        sys.addaudithook(_audit)  # cannot be removed again; it looks only at the paths being watched
        _WATCHED["_hooked"] = []
    _WATCHED[str(path)] = []
    return _WATCHED[str(path)]


def test_a_csv_table_reaches_a_fifo_reader_whole_through_one_open(tmp_path):
    columns = {"time": np.array([0.0, 0.5, 1.0]), "x.position": np.array([1.0, 0.25, 0.0])}
    write_table(columns, tmp_path / "file.csv")
    fifo = tmp_path / "t.csv"
    os.mkfifo(fifo)
    opened = _watch_opens(fifo)
    got = []
    reader = threading.Thread(target=lambda: got.append(fifo.read_text()), daemon=True)
    writer = threading.Thread(target=lambda: write_table(columns, fifo, "csv"), daemon=True)
    reader.start()
    writer.start()
    reader.join(10)
    writer.join(10)
    hung = writer.is_alive()
    if hung:  # a second open waits for a reader that is gone: give it one so the thread ends
        with open(fifo, "rb"):
            pass
    # A reader like cat sees end-of-file when a first writer closes; whether a second open comes before it reads
    # is a race, so count the opens for writing too.
    assert [m for m in opened if m and "r" not in m] == ["w"]
    assert not hung and got == [(tmp_path / "file.csv").read_text()]
    assert got[0].startswith("time,x.position\n0,1\n")
