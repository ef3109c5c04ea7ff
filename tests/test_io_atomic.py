"""Atomic writes: a temporary beside the target, renamed on success, removed on failure."""

from __future__ import annotations

import errno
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


# --------------------------------------------------------------------------- durability


class _Calls:
    """Records the real fsync and rename calls (as the paths they act on), in order; the calls still happen."""

    def __init__(self, monkeypatch: pytest.MonkeyPatch) -> None:
        self.events: list[tuple[str, str]] = []
        real_fsync, real_replace = os.fsync, os.replace

        def fsync(fd: int) -> None:
            self.events.append(("fsync", os.readlink(f"/proc/self/fd/{fd}")))
            real_fsync(fd)

        def replace(src, dst) -> None:  # noqa: ANN001
            self.events.append(("replace", f"{src} -> {dst}"))
            real_replace(src, dst)

        monkeypatch.setattr(os, "fsync", fsync)
        monkeypatch.setattr(os, "replace", replace)


@pytest.mark.skipif(not Path("/proc/self/fd").is_dir(), reason="needs /proc to name the fsynced files")
def test_file_is_fsynced_before_the_rename_and_the_folder_after(tmp_path: Path,
                                                                monkeypatch: pytest.MonkeyPatch) -> None:
    target = tmp_path / "new" / "deeper" / "table.csv"
    calls = _Calls(monkeypatch)
    with atomic.atomic_path(target) as tmp:
        tmp.write_text("a\n")
    folder, new, root = str(target.parent), str(target.parent.parent), str(tmp_path)
    assert calls.events == [
        ("fsync", str(tmp)),  # the data reaches the disk under the temporary name
        ("replace", f"{tmp} -> {target}"),  # then it takes the final name
        ("fsync", folder),  # and the rename is made durable
        ("fsync", new),  # as are the entries of the folders it created
        ("fsync", root),
    ]


def test_stale_temporaries_of_the_target_are_removed(tmp_path: Path) -> None:
    """A writer killed by SIGKILL leaves its temporary; the next write of the same target removes it."""
    target = tmp_path / "trials.parquet"
    stale = tmp_path / ".trials.k3j_9x2a.tmp.parquet"
    stale.write_bytes(b"PAR1 half")
    others = [tmp_path / ".summary.k3j_9x2a.tmp.parquet",  # another target's: that job may still run
              tmp_path / ".trials.k3j_9x2a.tmp.csv",  # another suffix, another target
              tmp_path / ".trials.parquet.user-note"]
    for o in others:
        o.write_text("keep")
    atomic.write_bytes(target, b"PAR1 full")
    assert target.read_bytes() == b"PAR1 full"
    assert not stale.exists()
    assert all(o.read_text() == "keep" for o in others)


def test_os_error_while_writing_names_the_target_not_the_temporary(tmp_path: Path) -> None:
    target = tmp_path / "out.bin"
    with pytest.raises(OSError) as info:
        with atomic.atomic_path(target) as tmp:
            raise OSError(5, "Input/output error")  # as a write() fails: no file name
    assert info.value.filename == str(target) and info.value.errno == 5
    assert str(info.value) == f"[Errno 5] Input/output error: '{target}'"
    assert list(tmp_path.iterdir()) == []


def test_a_deliberate_refusal_is_not_a_write_failure(tmp_path: Path) -> None:
    from carefulness.errors import StageError

    with pytest.raises(StageError, match="nothing to write"):
        with atomic.atomic_path(tmp_path / "x.csv"):
            raise StageError("nothing to write")


# --------------------------------------------------------------------------- a full disk


@pytest.fixture()
def full_disk(tmp_path: Path):
    from _tmpfs import fill, small_tmpfs

    with small_tmpfs(tmp_path / "disk", "256k") as disk:
        fill(disk)
        yield disk


def test_full_disk_plain_write_is_enospc_naming_the_target(full_disk: Path) -> None:
    target = full_disk / "sub" / "notes.md"
    with pytest.raises(OSError) as info:
        atomic.write_text(target, "x" * 100_000)
    assert info.value.errno == errno.ENOSPC and info.value.filename == str(target)
    assert sorted(p.name for p in full_disk.iterdir()) == ["filler", "sub"] and list(target.parent.iterdir()) == []


def test_full_disk_polars_parquet_is_enospc_naming_the_target(full_disk: Path) -> None:
    """polars raises ComputeError('... No space left on device (os error 28)'); the caller sees ENOSPC and the file."""
    import numpy as np
    import polars as pl

    from carefulness.io.tables import write_parquet

    target = full_disk / "trials.parquet"
    with pytest.raises(OSError) as info:
        write_parquet(pl.DataFrame({"x": np.arange(200_000, dtype=float)}), target)
    assert info.value.errno == errno.ENOSPC and info.value.filename == str(target)
    assert type(info.value.__cause__).__name__ == "ComputeError"
    assert sorted(p.name for p in full_disk.iterdir()) == ["filler"]


def test_full_disk_rerun_recording_is_enospc_naming_the_target(full_disk: Path) -> None:
    """Rerun's writer thread fails with 'File-writer thread shut down prematurely', not naming the disk."""
    import numpy as np
    import rerun as rr

    target = full_disk / "trial.rrd"
    with pytest.raises(OSError) as info:
        with atomic.atomic_path(target) as tmp:
            rec = rr.RecordingStream("carefulness:test", recording_id="full-disk")
            rec.save(tmp)
            for i in range(200):
                rec.log("points", rr.Points3D(np.full((100, 3), float(i))))
            rec.flush()
    assert info.value.errno == errno.ENOSPC and info.value.filename == str(target)
    assert sorted(p.name for p in full_disk.iterdir()) == ["filler"]


def test_disk_full_reads_the_exception_chain_and_the_free_space(tmp_path: Path) -> None:
    assert atomic.disk_full(OSError(errno.ENOSPC, "No space left on device"), tmp_path)
    wrapped = RuntimeError("writer failed")
    wrapped.__cause__ = OSError(errno.EDQUOT, "Disk quota exceeded")
    assert atomic.disk_full(wrapped, tmp_path)
    assert atomic.disk_full(ValueError("IO error: No space left on device (os error 28)"), tmp_path)
    assert not atomic.disk_full(ValueError("bad value"), tmp_path)  # tmp_path has room
