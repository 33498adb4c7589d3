"""Atomic writes leave either the old file or the new one, never a partial file."""

from __future__ import annotations

import pytest

from trispec.atomic import atomic_open, atomic_write_text


def test_replaces_on_success(tmp_path):
    p = tmp_path / "a" / "x.txt"
    atomic_write_text(p, "one")
    atomic_write_text(p, "two")
    assert p.read_text() == "two"
    assert [q.name for q in p.parent.iterdir()] == ["x.txt"]


def test_error_keeps_old_file_and_leaves_no_temp(tmp_path):
    p = tmp_path / "x.txt"
    atomic_write_text(p, "old")
    with pytest.raises(RuntimeError):
        with atomic_open(p) as fh:
            fh.write("half")
            raise RuntimeError("killed")
    assert p.read_text() == "old"
    assert [q.name for q in tmp_path.iterdir()] == ["x.txt"]


def test_read_mode_refused(tmp_path):
    with pytest.raises(ValueError, match="writes only"):
        with atomic_open(tmp_path / "x", "r"):
            pass


def test_outputs_get_ordinary_permissions(tmp_path):
    import os
    import stat

    p = tmp_path / "x.txt"
    atomic_write_text(p, "x")
    umask = os.umask(0)
    os.umask(umask)
    assert stat.S_IMODE(p.stat().st_mode) == 0o666 & ~umask
