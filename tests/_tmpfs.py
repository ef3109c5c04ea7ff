"""A small tmpfs for full-disk tests: mounted where the machine allows it, else the test is skipped with the reason.

CI runs as root and may mount; a developer's machine usually may not, and
the tests that need a full disk say so in the skip reason.
"""

from __future__ import annotations

import contextlib
import os
import shutil
import subprocess
from collections.abc import Iterator
from pathlib import Path

import pytest


@contextlib.contextmanager
def small_tmpfs(where: Path, size: str) -> Iterator[Path]:
    """Mount a tmpfs of ``size`` (``mount -o size=``, e.g. ``256k``) at ``where``; unmount afterwards."""
    if not hasattr(os, "geteuid") or os.geteuid() != 0:
        pytest.skip("mounting a small tmpfs (a full disk) needs root; CI runs as root")
    mount = shutil.which("mount")
    if mount is None:
        pytest.skip("no mount command on this machine")
    where.mkdir(parents=True, exist_ok=True)
    res = subprocess.run([mount, "-t", "tmpfs", "-o", f"size={size},mode=0777", "tmpfs", str(where)],
                         capture_output=True, text=True)
    if res.returncode != 0:
        pytest.skip(f"this machine does not allow mounting a tmpfs: {res.stderr.strip() or res.returncode}")
    try:
        yield where
    finally:
        subprocess.run(["umount", "-l", str(where)], capture_output=True)


def fill(folder: Path) -> None:
    """Fill the file system of ``folder`` completely (a file ``filler`` takes every free byte)."""
    with open(folder / "filler", "wb", buffering=0) as fh:
        chunk = b"\0" * 4096
        try:
            while fh.write(chunk):
                pass
        except OSError:
            pass
