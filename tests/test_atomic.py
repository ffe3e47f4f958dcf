"""Outputs appear whole or not at all: failures injected inside ``atomic_path`` and ``staged`` blocks.

Kills the mutation "atomic_path writes in place" (no temporary file, no rename): a block that writes part of an
output and then fails must leave an existing file byte-for-byte as it was and create no new file.
"""

from __future__ import annotations

import os

import pytest

from tmc_mujoco.atomic import atomic_path, staged, write_text

OLD = b"old contents \x00\xff of p1, kept byte for byte\n" * 50


class Injected(RuntimeError):
    pass


def _listing(folder):
    return sorted(os.listdir(folder))


def test_staged_failure_after_a_partial_write_leaves_the_old_file_and_no_new_one(tmp_path):
    p1, p2 = tmp_path / "summary.json", tmp_path / "run.rrd"
    p1.write_bytes(OLD)
    before = _listing(tmp_path)
    with pytest.raises(Injected):
        with staged(p1, None, p2) as (t1, none, t2):
            assert none is None
            with open(t1, "wb") as f:  # p1's output half written ...
                f.write(b'{"partial": ')
            raise Injected("the run failed after writing part of the first output")
    assert p1.read_bytes() == OLD
    assert not p2.exists()
    assert _listing(tmp_path) == before  # no temporary left behind either


def test_staged_failure_after_every_output_was_written_whole(tmp_path):
    p1, p2 = tmp_path / "a.txt", tmp_path / "b.txt"
    p1.write_bytes(OLD)
    with pytest.raises(Injected):
        with staged(p1, p2) as (t1, t2):
            t1.write_bytes(b"new a")
            t2.write_bytes(b"new b")
            raise Injected
    assert p1.read_bytes() == OLD and not p2.exists()
    assert _listing(tmp_path) == ["a.txt"]


def test_staged_success_renames_every_output_into_place(tmp_path):
    p1, p2 = tmp_path / "a.txt", tmp_path / "sub" / "b.txt"
    p1.write_bytes(OLD)
    with staged(p1, p2) as (t1, t2):
        # the temporaries are not the targets, and nothing is visible at the targets before the block ends
        assert t1 != p1 and t2 != p2 and t1.parent == p1.parent and t2.parent == p2.parent
        t1.write_bytes(b"new a")
        t2.write_bytes(b"new b")
        assert p1.read_bytes() == OLD and not p2.exists()
    assert p1.read_bytes() == b"new a" and p2.read_bytes() == b"new b"
    assert _listing(tmp_path) == ["a.txt", "sub"] and _listing(tmp_path / "sub") == ["b.txt"]


def test_single_atomic_path_block_that_raises_after_writing(tmp_path):
    old, new = tmp_path / "old.txt", tmp_path / "new.txt"
    old.write_bytes(OLD)
    for target in (old, new):
        with pytest.raises(Injected):
            with atomic_path(target) as tmp:
                tmp.write_bytes(b"replacement that must never appear")
                raise Injected
    assert old.read_bytes() == OLD
    assert not new.exists()
    assert _listing(tmp_path) == ["old.txt"]


def test_failed_output_in_a_new_folder_removes_the_folders_it_created(tmp_path):
    target = tmp_path / "x" / "y" / "out.txt"
    with pytest.raises(Injected):
        with atomic_path(target) as tmp:
            tmp.write_text("partial")
            raise Injected
    assert _listing(tmp_path) == []


def test_write_text_replaces_whole(tmp_path):
    p = tmp_path / "t.txt"
    p.write_bytes(OLD)
    assert write_text(p, "fresh\n") == p
    assert p.read_text() == "fresh\n" and _listing(tmp_path) == ["t.txt"]
