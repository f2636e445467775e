"""Atomic writes that never overwrite without force; strict text reading."""

from __future__ import annotations

from pathlib import Path

import pytest

from zenomission.errors import InputError, OutputExistsError
from zenomission.fileio import read_text, write_atomic


def test_write_new_file_and_refuse_to_overwrite(tmp_path: Path) -> None:
    target = tmp_path / "out.txt"
    write_atomic(target, "one\n")
    assert target.read_text() == "one\n"
    with pytest.raises(OutputExistsError, match="--force"):
        write_atomic(target, "two\n")
    assert target.read_text() == "one\n"
    write_atomic(target, "two\n", force=True)
    assert target.read_text() == "two\n"
    assert [p.name for p in tmp_path.iterdir()] == ["out.txt"]  # no temp file left
    import os
    import stat

    umask = os.umask(0)
    os.umask(umask)
    assert stat.S_IMODE(target.stat().st_mode) == 0o666 & ~umask  # as open() would make it


def test_missing_folder_is_an_input_error(tmp_path: Path) -> None:
    with pytest.raises(InputError, match="does not exist"):
        write_atomic(tmp_path / "nope" / "out.txt", "x")


def test_read_text_refuses_binary_and_bad_utf8(tmp_path: Path) -> None:
    (tmp_path / "b").write_bytes(b"abc\x00def")
    with pytest.raises(InputError, match="binary"):
        read_text(tmp_path / "b")
    (tmp_path / "u").write_bytes(b"ok\nline\xff\n")
    with pytest.raises(InputError, match=":2: is not UTF-8"):
        read_text(tmp_path / "u")
    (tmp_path / "bom").write_bytes(b"\xef\xbb\xbfr: 3\n")
    assert read_text(tmp_path / "bom") == "r: 3\n"
