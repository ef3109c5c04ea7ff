"""Atomic writes: a temporary beside the target, renamed on success, removed on failure."""

from __future__ import annotations

import os
import stat
from pathlib import Path

import pytest

from carefulness.io import atomic


def _leftovers(folder: Path, target: Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir() if p != target)


def test_write_text_creates_file_and_parents(tmp_path: Path) -> None:
    target = tmp_path / "a" / "b" / "out.md"
    atomic.write_text(target, "héllo\nworld\n")
    assert target.read_bytes() == "héllo\nworld\n".encode("utf-8")
    assert _leftovers(target.parent, target) == []


def test_write_text_keeps_newlines_as_given(tmp_path: Path) -> None:
    target = tmp_path / "crlf.txt"
    atomic.write_text(target, "a\r\nb\n")
    assert target.read_bytes() == b"a\r\nb\n"


def test_write_bytes_replaces_previous_content(tmp_path: Path) -> None:
    target = tmp_path / "x.bin"
    atomic.write_bytes(target, b"old")
    atomic.write_bytes(target, b"new content")
    assert target.read_bytes() == b"new content"
    assert _leftovers(tmp_path, target) == []


def test_output_is_world_readable(tmp_path: Path) -> None:
    # mkstemp creates 0600 files; outputs must not stay private to the writer.
    target = tmp_path / "x.csv"
    atomic.write_text(target, "a\n")
    mode = stat.S_IMODE(target.stat().st_mode)
    assert mode & 0o044 == 0o044


def test_temporary_keeps_suffix_and_is_beside_target(tmp_path: Path) -> None:
    target = tmp_path / "sub" / "table.parquet"
    with atomic.atomic_path(target) as tmp:
        assert tmp.suffix == ".parquet"
        assert tmp.parent == target.parent
        assert tmp != target
        assert tmp.name.startswith(".")  # hidden: globbing readers do not pick it up
        assert not target.exists()  # nothing visible under the target name yet
        tmp.write_bytes(b"PAR1")
    assert target.read_bytes() == b"PAR1"
    assert not tmp.exists()
    assert _leftovers(target.parent, target) == []


def test_exception_removes_temporary_and_keeps_previous(tmp_path: Path) -> None:
    target = tmp_path / "report.csv"
    target.write_text("previous\n")
    seen: list[Path] = []
    with pytest.raises(RuntimeError, match="boom"):
        with atomic.atomic_path(target) as tmp:
            seen.append(tmp)
            tmp.write_text("half-writt")
            raise RuntimeError("boom")
    assert target.read_text() == "previous\n"
    assert not seen[0].exists()
    assert _leftovers(tmp_path, target) == []


def test_exception_without_previous_leaves_nothing(tmp_path: Path) -> None:
    target = tmp_path / "new.json"
    with pytest.raises(ValueError):
        with atomic.atomic_path(target) as tmp:
            tmp.write_text("{")
            raise ValueError("bad")
    assert list(tmp_path.iterdir()) == []


def test_keyboard_interrupt_also_cleans_up(tmp_path: Path) -> None:
    target = tmp_path / "out.txt"
    with pytest.raises(KeyboardInterrupt):
        with atomic.atomic_path(target) as tmp:
            tmp.write_text("x")
            raise KeyboardInterrupt
    assert list(tmp_path.iterdir()) == []


def test_writer_that_removes_temporary_and_fails(tmp_path: Path) -> None:
    """A library that deletes its output before failing must not make cleanup crash."""
    target = tmp_path / "out.txt"
    target.write_text("keep")
    with pytest.raises(OSError):
        with atomic.atomic_path(target) as tmp:
            os.unlink(tmp)
            raise OSError("disk full")
    assert target.read_text() == "keep"
    assert _leftovers(tmp_path, target) == []


def test_two_writes_same_folder_do_not_collide(tmp_path: Path) -> None:
    a, b = tmp_path / "a.txt", tmp_path / "b.txt"
    with atomic.atomic_path(a) as ta, atomic.atomic_path(b) as tb:
        assert ta != tb
        ta.write_text("A")
        tb.write_text("B")
    assert a.read_text() == "A" and b.read_text() == "B"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.txt", "b.txt"]
