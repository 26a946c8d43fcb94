"""Atomic writes: all or nothing, shareable permissions, folders swapped whole."""

from __future__ import annotations

import os
import stat

import pytest

from gcs_planner.fileio import make_temp_dir, swap_dir, write_atomic


def test_write_atomic_gives_umask_permissions_and_no_temporaries(tmp_path):
    old = os.umask(0o022)
    try:
        path = write_atomic(tmp_path / "a.txt", "héllo")
        data = write_atomic(tmp_path / "b.bin", b"\x00\x01")
    finally:
        os.umask(old)
    assert path.read_text(encoding="utf-8") == "héllo" and data.read_bytes() == b"\x00\x01"
    assert stat.S_IMODE(path.stat().st_mode) == 0o644
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.txt", "b.bin"]


def test_failed_write_keeps_the_old_file(tmp_path, monkeypatch):
    target = tmp_path / "a.txt"
    target.write_text("old")
    monkeypatch.setattr("gcs_planner.fileio.os.replace", lambda a, b: (_ for _ in ()).throw(OSError("full")))
    with pytest.raises(OSError, match="full"):
        write_atomic(target, "new")
    assert target.read_text() == "old" and [p.name for p in tmp_path.iterdir()] == ["a.txt"]


def test_swap_dir_replaces_a_folder_whole(tmp_path):
    final = tmp_path / "out"
    final.mkdir()
    (final / "stale.txt").write_text("x")
    old = os.umask(0o022)
    try:
        tmp = make_temp_dir(final)
    finally:
        os.umask(old)
    (tmp / "new.txt").write_text("y")
    swap_dir(tmp, final)
    assert [p.name for p in final.iterdir()] == ["new.txt"]
    assert [p.name for p in tmp_path.iterdir()] == ["out"]
    assert stat.S_IMODE(final.stat().st_mode) == 0o755  # mkdtemp alone would give 0700
