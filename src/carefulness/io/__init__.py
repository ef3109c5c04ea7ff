"""Log readers: OptiTrack Motive CSV, the legacy per-trial CSV layouts, C3D, and ROS 2 bags (MCAP or SQLite3).

One entry point, :func:`read_trial`, sniffs a file's format by content, reads
the tracked body in SI units (metres, seconds; NaN for untracked frames;
quaternions ``(x, y, z, w)`` where the source has them), validates the samples
and returns a :class:`~carefulness.trial.Trial`. Every problem with a file's
content is a :class:`LogFormatError` naming the file, the line and the reason.
"""

from __future__ import annotations

import hashlib
import os
import stat
import threading
from pathlib import Path
from typing import TYPE_CHECKING

from carefulness.errors import LogFormatError
from carefulness.io.layout import check_layout, discover_trials, identity_from_path, read_participants
from carefulness.io.sniff import sniff_bytes, sniff_format
from carefulness.trial import Trial, TrialId

if TYPE_CHECKING:
    from carefulness.io.validate import Plausibility

__all__ = [
    "FORMATS",
    "LogFormatError",
    "check_layout",
    "discover_trials",
    "identity_from_path",
    "read_participants",
    "read_samples",
    "read_trial",
    "sniff_format",
]

#: Formats :func:`read_trial` reads (values of ``Trial.source_format``).
FORMATS = ("motive-csv", "legacy-csv", "c3d", "rosbag2-mcap", "rosbag2-sqlite3")
MB = 1_000_000


def _read_bounded(path: Path, max_file_mb: float) -> bytes:
    """The file's bytes, refusing non-regular and over-large files before reading."""
    try:
        st = os.stat(path)
    except OSError as exc:
        raise LogFormatError(path, f"cannot open the file ({exc.strerror or exc})") from None
    if not stat.S_ISREG(st.st_mode):
        raise LogFormatError(path, "not a regular file")
    if st.st_size > max_file_mb * MB:
        raise LogFormatError(
            path,
            f"file is {st.st_size / MB:.1f} MB, larger than max_file_mb = {max_file_mb:g} MB; no single trial "
            "is that large (is it a whole session? split it, or raise ingest.max_file_mb)",
        )
    if st.st_size == 0:
        raise LogFormatError(path, "file is empty")
    try:
        with open(path, "rb") as fh:
            data = fh.read(min(st.st_size, int(max_file_mb * MB)) + 1)
    except OSError as exc:
        raise LogFormatError(path, f"cannot read the file ({exc.strerror or exc})") from None
    if len(data) > max_file_mb * MB:
        raise LogFormatError(path, f"file grew past max_file_mb = {max_file_mb:g} MB while being read")
    return data


class _Sha256(threading.Thread):
    """SHA-256 of some bytes, computed in a background thread (hashlib releases the GIL)."""

    def __init__(self, data: bytes) -> None:
        super().__init__(daemon=True)
        self._data = data
        self._hex = ""
        self.start()

    def run(self) -> None:
        self._hex = hashlib.sha256(self._data).hexdigest()

    def hexdigest(self) -> str:
        self.join()
        return self._hex


def read_samples(
    path: str | Path, data: bytes, *, body: str, rate_hz: float | None = None, legacy_frame_column: str = "ticks",
    ros_topic: str | None = None,
):
    """Sniff and parse a file's bytes into unvalidated :class:`~carefulness.io.validate.Samples`."""
    fmt = sniff_bytes(data[:4096], path)
    if fmt.startswith("rosbag2-"):
        from carefulness.io.rosbag import parse_rosbag

        return parse_rosbag(data, path, body=body, fmt=fmt, ros_topic=ros_topic)
    if fmt == "motive-csv":
        from carefulness.io.motive import parse_motive

        return parse_motive(data, path, body=body)
    if fmt == "legacy-csv":
        from carefulness.io.legacy import parse_legacy

        return parse_legacy(data, path, body=body, rate_hz=rate_hz, frame_column=legacy_frame_column)
    from carefulness.io.c3d import parse_c3d

    return parse_c3d(data, path, body=body)


def read_trial(
    path: str | Path,
    *,
    body: str,
    identity: TrialId,
    task: str = "",
    synthetic: bool = False,
    rate_hz: float | None = None,
    max_gap_s: float = 0.25,
    min_samples: int = 24,
    max_file_mb: float = 64,
    legacy_frame_column: str = "ticks",
    label: str | None = None,
    plausibility: Plausibility | None = None,
    ros_topic: str | None = None,
) -> Trial:
    """Read, convert and validate one trial's log.

    Args:
        path: the log file (Motive CSV, legacy CSV, C3D or a ROS 2 bag; told apart by content).
        body: the tracked rigid body (Motive; else a marker of that exact
            name) or marker label (C3D). Legacy files hold one point; it is
            recorded under this name.
        identity: the trial's identity (see :func:`identity_from_path`).
        task: ``handover`` or ``pick-place`` (from participants.tsv), or "".
        synthetic: True for the bundled virtual cohort.
        rate_hz: capture rate [Hz] for files that do not state it (legacy
            ``frame,x,y,z``: default 120 Hz; legacy ``t,x,y,z``: default
            estimated). Motive and C3D files use the rate in their header.
        max_gap_s: longest run of untracked frames between tracked ones [s].
        min_samples: fewest tracked samples that make a trial.
        max_file_mb: refuse larger files [MB = 10^6 bytes], checked before reading.
        label: the classifier label of the trial's condition (from the
            config's conditions table), or None for an unlabelled condition.
        legacy_frame_column: how a legacy ``frame,x,y,z`` file's first column
            is read: ``ticks`` (logger ticks; the tracked rows are consecutive
            samples; the paper's recordings) or ``capture`` (capture frames).
        plausibility: the limits of what a human arm in a capture volume can
            do (positions, speed, acceleration; the config's ``ingest``
            section, ``carefulness.pipeline.ingest.plausibility_limits``); None skips that check.
        ros_topic: ROS 2 bags: the PoseStamped / TransformStamped topic to
            read (the task's ``ros_topic``); None reads the ``/tf`` child frame ``body``.

    Returns:
        The trial, with ``source_path`` as given and ``source_sha256`` of the
        file's bytes.

    Raises:
        LogFormatError: for any problem with the file or its content.
    """
    from carefulness.io.validate import check_plausible, check_samples

    path_str = str(path)
    data = _read_bounded(Path(path), max_file_mb)
    digest = _Sha256(data)  # hashes on another core while the file is parsed
    s = read_samples(path_str, data, body=body, rate_hz=rate_hz, legacy_frame_column=legacy_frame_column,
                     ros_topic=ros_topic)
    check_samples(s, path_str, max_gap_s=max_gap_s, min_samples=min_samples)
    if plausibility is not None:
        check_plausible(s, path_str, plausibility)
    return Trial(
        id=identity, t=s.t, position=s.position, orientation=s.orientation, frame=s.frame, rate_hz=s.rate_hz,
        body=s.body, source_format=s.source_format, source_path=path_str,
        source_sha256=digest.hexdigest(), length_unit=s.length_unit, task=task,
        synthetic=synthetic, meta=dict(sorted(s.meta.items())), label=label,
    )
