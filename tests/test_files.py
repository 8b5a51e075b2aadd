"""Atomic writes (hexapod_envs/files.py): a reader sees the old file or the new one, never half."""

import os

import pytest

from hexapod_envs.files import write_atomically


def test_write_replaces_and_keeps_a_normal_mode(tmp_path):
    path = tmp_path / "sub" / "out.txt"
    write_atomically(path, lambda f: f.write(b"old"))
    write_atomically(path, lambda f: f.write(b"new"))
    assert path.read_bytes() == b"new"
    mask = os.umask(0)
    os.umask(mask)
    assert path.stat().st_mode & 0o777 == 0o666 & ~mask
    assert [p.name for p in path.parent.iterdir()] == ["out.txt"]


def test_a_failed_write_leaves_the_old_file_and_no_temporary(tmp_path):
    path = tmp_path / "out.txt"
    write_atomically(path, lambda f: f.write(b"old"))

    def fail(file):
        file.write(b"half")
        raise RuntimeError("interrupted")

    with pytest.raises(RuntimeError):
        write_atomically(path, fail)
    assert path.read_bytes() == b"old"
    assert [p.name for p in tmp_path.iterdir()] == ["out.txt"]
