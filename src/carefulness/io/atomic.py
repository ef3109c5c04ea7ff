"""Atomic, durable file output: write to a temporary name beside the target, fsync, rename, fsync the folder.

A reader never sees a half-written output, a crash leaves the previous
version (or nothing) in place, and after a power loss a file that has its
final name holds its full contents: the data reaches the disk (``fsync``)
before the rename, and the rename itself is made durable by an ``fsync`` of
the folder.

A failed write names the file the caller asked for, not the temporary: an
``OSError`` raised while writing carries the target path, and a failure on a
full disk is an ``OSError`` with ``errno.ENOSPC`` whatever the library that
was writing raised (polars raises ``ComputeError``, Rerun a ``RuntimeError``
from its writer thread; both only mention the full disk in their text, or
not at all). A temporary left behind by a killed process (SIGKILL, power
loss) is removed by the next successful write of the same target.
"""

from __future__ import annotations

import contextlib
import errno
import os
import re
import tempfile
from collections.abc import Iterator
from pathlib import Path

__all__ = ["FULL_DISK_BYTES", "atomic_path", "disk_full", "fsync_dir", "write_bytes", "write_text"]

#: A write that fails with less than this free on the target's file system [bytes] failed on a full disk.
FULL_DISK_BYTES = 1 << 20

#: Texts by which libraries that wrap the operating system's error report a full disk (or quota).
_FULL_DISK_TEXTS = ("no space left on device", "os error 28", "disk quota exceeded", "os error 122")
_FULL_DISK_ERRNOS = (errno.ENOSPC, errno.EDQUOT)


def fsync_dir(folder: str | Path) -> None:
    """Make a rename or a new file in ``folder`` durable (no-op where folders cannot be opened)."""
    try:
        fd = os.open(folder, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


def _fsync_file(path: Path) -> None:
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def _free_bytes(folder: Path) -> int | None:
    """Bytes this process may still write in ``folder``'s file system (root may use the reserve), or None."""
    try:
        st = os.statvfs(folder)
    except (OSError, AttributeError):
        return None
    blocks = st.f_bfree if hasattr(os, "geteuid") and os.geteuid() == 0 else st.f_bavail
    return int(blocks) * int(st.f_frsize)


def disk_full(exc: BaseException, folder: str | Path) -> bool:
    """Whether ``exc``, raised while writing into ``folder``, means the disk (or the quota) is full.

    True for an ``OSError`` with ``ENOSPC`` / ``EDQUOT`` anywhere in the
    exception's chain, for an error whose text reports a full disk, and for any
    error raised while less than :data:`FULL_DISK_BYTES` are free there (a
    library's writer thread may fail on a full disk without saying why).
    """
    seen: set[int] = set()
    e: BaseException | None = exc
    while e is not None and id(e) not in seen:
        seen.add(id(e))
        if isinstance(e, OSError) and e.errno in _FULL_DISK_ERRNOS:
            return True
        text = str(e).lower()
        if any(t in text for t in _FULL_DISK_TEXTS):
            return True
        e = e.__cause__ or e.__context__
    free = _free_bytes(Path(folder))
    return free is not None and free < FULL_DISK_BYTES


def _target_error(exc: BaseException, path: Path, tmp: Path) -> OSError | None:
    """The error to raise instead of ``exc`` (naming ``path``), or None to re-raise ``exc`` as it is."""
    from carefulness.errors import CarefulnessError

    # KeyboardInterrupt and SystemExit are no write failure; a CarefulnessError is a deliberate refusal.
    if not isinstance(exc, Exception) or isinstance(exc, CarefulnessError):
        return None
    if disk_full(exc, path.parent):
        return OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), str(path))
    if isinstance(exc, OSError) and exc.filename in (None, str(tmp), os.fspath(tmp)):
        return OSError(exc.errno, exc.strerror or str(exc), str(path))
    return None


def _make_folders(folder: Path) -> list[Path]:
    """``mkdir -p folder``; the folders it created, deepest first."""
    missing = []
    f = folder
    while not f.exists() and f != f.parent:
        missing.append(f)
        f = f.parent
    folder.mkdir(parents=True, exist_ok=True)
    return missing


def _stale_temporaries(path: Path) -> list[Path]:
    """Temporaries of ``path`` that an earlier, killed writer left in its folder."""
    pattern = re.compile(rf"^\.{re.escape(path.stem)}\.[A-Za-z0-9_]{{8}}\.tmp{re.escape(path.suffix)}$")
    try:
        return [p for p in path.parent.iterdir() if pattern.match(p.name)]
    except OSError:
        return []


@contextlib.contextmanager
def atomic_path(path: str | Path) -> Iterator[Path]:
    """Yield a temporary path in the target's folder; on success fsync it and rename it onto ``path``.

    The temporary keeps the target's suffix, so libraries that choose a format
    by extension still work. On an exception the temporary is removed; a
    write error is re-raised as an ``OSError`` naming ``path`` (``ENOSPC``
    when the disk is full, see :func:`disk_full`). After the rename, stale
    temporaries of the same target (from a killed writer) are removed; one
    job writes a given target at a time (snakemake's lock sees to that).
    """
    path = Path(path)
    created = _make_folders(path.parent)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.stem}.", suffix=f".tmp{path.suffix}", dir=path.parent)
    os.close(fd)
    tmp_path = Path(tmp)
    try:
        yield tmp_path
        os.chmod(tmp_path, 0o644)
        _fsync_file(tmp_path)
        os.replace(tmp_path, path)
    except BaseException as exc:
        # Judge the failure before the temporary is removed: it holds the space that ran out.
        replacement = _target_error(exc, path, tmp_path)
        tmp_path.unlink(missing_ok=True)
        if replacement is not None:
            raise replacement from exc
        raise
    fsync_dir(path.parent)
    for folder in created:  # a new folder's entry lives in its parent
        fsync_dir(folder.parent)
    for stale in _stale_temporaries(path):
        stale.unlink(missing_ok=True)


def write_bytes(path: str | Path, data: bytes) -> None:
    """Write ``data`` to ``path`` atomically and durably."""
    with atomic_path(path) as tmp:
        tmp.write_bytes(data)


def write_text(path: str | Path, text: str) -> None:
    """Write UTF-8 ``text`` to ``path`` atomically and durably (newline as given)."""
    write_bytes(path, text.encode("utf-8"))
