"""Atomic writes (hexapod_envs/files.py): a reader sees the old file or the new one, never half;
bounded reads: no file makes its reader allocate more than its format allows."""

import json
import os

import numpy as np
import pytest
from memory import peak_memory
from npy_files import npy, npy_claiming, npz_with

from hexapod_envs.files import MAX_JSON_DEPTH, read_json, read_npz, regular_file, write_atomically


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


HEADER = npy(np.array(json.dumps({"format": "x"})))


def read_q(path, shape=(3, 2)):
    with read_npz(path, "meta", "an x file") as (meta, entries):
        return meta, entries.read("q", shape, np.dtype(np.float64))


def test_an_npz_reads_the_entries_asked_for(tmp_path):
    np.savez(tmp_path / "x.npz", meta=np.array(json.dumps({"format": "x"})), q=np.ones((3, 2)))
    meta, q = read_q(tmp_path / "x.npz")
    assert meta == {"format": "x"} and np.array_equal(q, np.ones((3, 2))) and q.flags.writeable


def test_an_entry_the_format_does_not_define_is_never_inflated(tmp_path):
    path = tmp_path / "x.npz"
    extra = npy(np.zeros(2**23))  # 64 MiB, deflated to some 64 KiB
    npz_with(path, {"meta": HEADER, "q": npy(np.ones((3, 2))), "junk": extra})
    assert path.stat().st_size < 2**20
    with peak_memory() as peak:
        read_q(path)
    assert peak.bytes < 2**20


@pytest.mark.parametrize(
    ("member", "found"),
    [
        (npy_claiming((2**29,)), r"shape \(536870912,\) of float64"),  # 4 GiB declared
        (npy_claiming((2, 3)), r"shape \(2, 3\) of float64"),
        (npy(np.ones((3, 2), np.float32)), r"shape \(3, 2\) of float32"),
        (npy(np.ones((3, 2), ">f8")), r"shape \(3, 2\) of >f8"),
    ],
)
def test_an_entry_is_checked_before_it_is_inflated(tmp_path, member, found):
    path = tmp_path / "x.npz"
    npz_with(path, {"meta": HEADER, "q": member})
    message = rf"x\.npz: not an x file \(entry 'q': expected shape \(3, 2\) of float64, got {found}"
    with peak_memory() as peak, pytest.raises(ValueError, match=message):
        read_q(path)
    assert peak.bytes < 2**20


def test_a_truncated_entry_and_a_huge_header_name_the_file(tmp_path):
    path = tmp_path / "x.npz"
    npz_with(path, {"meta": HEADER, "q": npy(np.ones((3, 2)))[:-8]})
    with pytest.raises(ValueError, match=r"x\.npz: not an x file \(entry 'q' is truncated"):
        read_q(path)
    npz_with(path, {"meta": npy_claiming((), "<U100000000")})  # 400 MB of header declared
    with pytest.raises(ValueError, match=r"x\.npz: not an x file \(its meta has 400000000 bytes"):
        read_q(path)


@pytest.mark.parametrize("read", [lambda p: read_json(p, "a y file"), read_q])
def test_only_regular_files_within_their_bound_are_read(tmp_path, read):
    with pytest.raises(ValueError, match=r"^/dev/zero: not a regular file, expected"):
        read("/dev/zero")
    with pytest.raises(IsADirectoryError, match=rf"^{tmp_path}: is a directory"):
        read(tmp_path)
    (tmp_path / "link").symlink_to(tmp_path / "gone.json")
    with pytest.raises(FileNotFoundError, match=r"link: no such file \(a link to .*gone\.json\)"):
        read(tmp_path / "link")
    big = tmp_path / "big"
    big.write_bytes(b"0" * 101)
    with pytest.raises(ValueError, match=r"big: 101 bytes, more than a z file may have \(100 b"):
        regular_file(big, "a z file", 100)


@pytest.mark.parametrize(
    ("text", "why"),
    [
        ("[" * (MAX_JSON_DEPTH + 1) + "]" * (MAX_JSON_DEPTH + 1), "nested more than 64 deep"),
        ("[" * 100_000, "nested more than 64 deep"),
        ('{"a": ' + "9" * 5000 + "}", "Exceeds the limit"),
        ("\xff", "utf-8"),
    ],
)
def test_a_json_file_that_cannot_be_read_names_itself(tmp_path, text, why):
    path = tmp_path / "c.json"
    path.write_bytes(text.encode("latin-1"))
    with pytest.raises(ValueError, match=rf"^{path}: not a y file \(not JSON: .*{why}"):
        read_json(path, "a y file")


def test_brackets_inside_strings_are_not_nesting(tmp_path):
    path = tmp_path / "c.json"
    value = {"text": "[" * 1000 + '\\"{' * 100, "deep": [[[[1]]]]}
    path.write_text(json.dumps(value))
    assert read_json(path, "a y file") == value
