"""The one atomic-write helper: rename on success, nothing on failure, umask permissions."""

from __future__ import annotations

import os
import stat
from collections.abc import Iterator
from pathlib import Path

import pytest

from terratrac.errors import InputError
from terratrac.io import open_writer
from terratrac.io.atomic import AtomicFile, atomic_path, write_text


class BoomError(Exception):
    pass


def _write_then_fail(target: Path) -> None:
    with atomic_path(target) as tmp:
        tmp.write_text("half")
        raise BoomError


@pytest.fixture
def umask_027() -> Iterator[int]:
    old = os.umask(0o027)
    try:
        yield 0o027
    finally:
        os.umask(old)


def test_the_file_appears_only_when_the_block_ends(tmp_path: Path) -> None:
    target = tmp_path / "out.txt"
    with atomic_path(target) as tmp:
        tmp.write_text("new")
        assert tmp.parent == tmp_path
        assert tmp.name.startswith(".out.txt.")  # hidden, beside the target
        assert tmp.suffix == ".txt"
        assert not target.exists()
    assert target.read_text() == "new"
    assert list(tmp_path.iterdir()) == [target]


def test_an_exception_leaves_the_old_file_and_no_temporary(tmp_path: Path) -> None:
    target = tmp_path / "out.txt"
    target.write_text("old")
    with pytest.raises(BoomError):
        _write_then_fail(target)
    assert target.read_text() == "old"
    assert list(tmp_path.iterdir()) == [target]


def test_permissions_follow_the_umask(tmp_path: Path, umask_027: int) -> None:
    # mkstemp creates 0o600; a new file under umask 027 is 0o666 & ~0o027 = 0o640
    write_text(tmp_path / "a.txt", "x")
    with open_writer(tmp_path / "b.csv", ["x"]) as out:
        out.write({"x": [1.0]})
    for name in ("a.txt", "b.csv"):
        assert stat.S_IMODE((tmp_path / name).stat().st_mode) == 0o666 & ~umask_027, name


def test_missing_directory_and_directory_target_are_refused(tmp_path: Path) -> None:
    with pytest.raises(InputError, match="does not exist"):
        AtomicFile(tmp_path / "missing" / "x.txt")
    with pytest.raises(InputError, match="is a directory"):
        AtomicFile(tmp_path)
    assert list(tmp_path.iterdir()) == []


def test_suffix_of_the_temporary_file(tmp_path: Path) -> None:
    target = AtomicFile(tmp_path / "log.parquet", suffix=".tmp")
    assert target.tmp.suffix == ".tmp"
    target.abort()
    assert list(tmp_path.iterdir()) == []
