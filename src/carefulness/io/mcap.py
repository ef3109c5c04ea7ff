"""A :class:`~carefulness.trial.Trial` to and from MCAP, losslessly.

One trial is one ``.mcap`` file (``results/mcap/<participant>/<object>/<condition>/<trial>.mcap``).
The layout below is a contract that other tools read; change it only together
with :data:`FORMAT_VERSION`.

File layout (format ``carefulness.mcaplog``, version 2)
-------------------------------------------------------

Header: profile ``""``, library ``carefulness.mcaplog/2 mcap-python/<version>``.

Times. Every message's ``log_time = publish_time`` = its ``timestamp`` =
``epoch_ns + round((t_s - min(t_s[0], 0)) * 1e9)`` [ns since the Unix epoch],
where ``t_s`` is the trial's capture time [s] and ``epoch_ns``
(``time_epoch_ns`` in the format metadata) the capture's start:

* Motive exports: ``Capture Start Time`` (``meta.capture_start_time``, e.g.
  ``2020-10-26 09.07.41.137 AM``), read as UTC (the export states no zone);
* ROS 2 bags: the first message's header stamp (``meta.capture_start_ns``);
* otherwise (legacy CSV, C3D) :data:`DEFAULT_EPOCH_NS`, 2000-01-01T00:00:00Z,
  a documented stand-in, so viewers show a date that is plainly not a real one
  rather than 1970-01-01.

Channels, message encoding ``protobuf``, Foxglove's well-known schemas
(encoding ``protobuf``, data = serialized ``FileDescriptorSet``), messages in
time order (stable for equal times):

* ``/mocap/pose`` (:data:`POSE_TOPIC`), ``foxglove.PoseInFrame``: one message
  per sample, untracked samples included; ``frame_id = "mocap"`` (the capture
  system's global frame); ``pose.position`` [m], NaN when untracked;
  ``pose.orientation`` the unit quaternion ``(x, y, z, w)``, for sources
  without orientation (markers, legacy CSV) the identity, and the metadata
  says ``orientation = none``. Channel metadata: ``body``, ``position_unit =
  m``, ``orientation``. This is the contract channel, checked against the
  samples attachment on reading.
* ``/tf`` (:data:`TF_TOPIC`), ``foxglove.FrameTransform``: parent ``mocap``,
  child the tracked body's name, per tracked sample (untracked ones are left
  out, so the last known pose holds).
* ``/mocap/point`` (:data:`POINT_TOPIC`), ``foxglove.PointCloud``: the tracked
  point (one float32 ``x, y, z`` point in ``mocap``) per tracked sample.
* ``/mocap/path`` (:data:`PATH_TOPIC`), ``foxglove.PointCloud``: the whole
  tracked path, one message at the first sample's time.

What the viewers make of them: Rerun's MCAP importer (0.41) turns the
``PoseInFrame`` into ``InstancePoses3D`` plus ``CoordinateFrame`` (which poses
nothing by itself), the ``FrameTransform`` into ``Transform3D`` with parent and
child frames, and each ``PointCloud`` into ``Points3D``; so its default view is
a 3D view with the path and the moving point, on a timestamp timeline starting
at the capture's start. Foxglove's 3D panel shows the pose, the body's frame
(from ``/tf``) and both point clouds. The recording is named after the file;
``carefulness view FILE.mcap`` opens it in Rerun under the trial's application
id (``carefulness:<participant>:<object>:<condition>:<trial>``).

Files of version 1 (a single ``/mocap/pose`` channel, times from 0) are read too.

Messages are chunked and zstd-compressed (lz4, else none, when zstd is not
installed). Nothing depends on the wall clock: the same trial gives a
byte-identical file.

Metadata records:

* ``carefulness.trial`` (:data:`TRIAL_METADATA`): exactly
  :meth:`Trial.metadata() <carefulness.trial.Trial.metadata>` (identity, label,
  task, body, ``rate_hz`` as ``repr(float)``, units, ``orientation``, source
  format, path and SHA-256, ``synthetic``, ``n_samples``, ``meta.<key>``).
* ``carefulness.format`` (:data:`FORMAT_METADATA`): ``format``,
  ``format_version``, ``pose_topic``, ``pose_schema``, ``frame_id``,
  ``time_ns``, ``samples_attachment``, ``samples_layout``, ``raw_attachment``
  (name, or ``""`` when no raw file is attached), ``raw_media_type``.

Attachments (``log_time = create_time`` = time of the first sample [ns], 0 if none):

* ``carefulness.samples`` (:data:`SAMPLES_ATTACHMENT`), media type
  ``application/octet-stream``: the exact sample arrays, no header, C order,
  little-endian, concatenated: ``t`` float64[n] [s], ``frame`` int64[n],
  ``position`` float64[n, 3] [m], then, only when ``orientation`` is
  ``quaternion_xyzw``, ``orientation`` float64[n, 4] (x, y, z, w); ``n`` is the
  metadata's ``n_samples``. This is what :func:`read_trial` returns (float64
  bits, NaN payloads included); the pose channel is checked against it.
* the original source file, named as the source file (e.g. ``3_right.csv``),
  media type ``text/csv`` (``.csv``, ``.tsv``, ``.txt``) or
  ``application/octet-stream`` (``.c3d`` and others): the input, byte for byte
  (its SHA-256 is the metadata's ``source_sha256``).
"""

from __future__ import annotations

import contextlib
import datetime as _dt
import hashlib
import struct
from collections.abc import Iterator, Mapping
from pathlib import Path, PurePath
from typing import Any

import numpy as np
from foxglove_schemas_protobuf.FrameTransform_pb2 import FrameTransform
from foxglove_schemas_protobuf.PackedElementField_pb2 import PackedElementField
from foxglove_schemas_protobuf.PointCloud_pb2 import PointCloud
from foxglove_schemas_protobuf.PoseInFrame_pb2 import PoseInFrame
from mcap import __version__ as _mcap_version
from mcap.exceptions import McapError
from mcap.reader import make_reader
from mcap.writer import CompressionType, Writer
from mcap_protobuf.schema import build_file_descriptor_set

from carefulness.errors import CarefulnessError, McapFormatError
from carefulness.io.atomic import atomic_path
from carefulness.trial import LABELS, Trial, TrialId

__all__ = [
    "FORMAT",
    "FORMAT_METADATA",
    "FORMAT_VERSION",
    "DEFAULT_EPOCH_NS",
    "FRAME_ID",
    "PATH_TOPIC",
    "POINT_TOPIC",
    "POSE_TOPIC",
    "TF_TOPIC",
    "SAMPLES_ATTACHMENT",
    "TRIAL_METADATA",
    "epoch_ns",
    "export_samples",
    "read_attachment",
    "read_format",
    "read_metadata",
    "read_trial",
    "write_trial",
]

FORMAT = "carefulness.mcaplog"
FORMAT_VERSION = "2"
#: Versions :func:`read_trial` reads.
READ_VERSIONS = ("1", "2")
POSE_TOPIC = "/mocap/pose"
TF_TOPIC = "/tf"
POINT_TOPIC = "/mocap/point"
PATH_TOPIC = "/mocap/path"
#: The stand-in capture start where a source states none: 2000-01-01T00:00:00Z [ns since the Unix epoch].
DEFAULT_EPOCH_NS = 946_684_800 * 1_000_000_000
POSE_SCHEMA = "foxglove.PoseInFrame"
FRAME_ID = "mocap"
TRIAL_METADATA = "carefulness.trial"
FORMAT_METADATA = "carefulness.format"
SAMPLES_ATTACHMENT = "carefulness.samples"
SAMPLES_LAYOUT = "t:<f8[n];frame:<i8[n];position:<f8[n,3];orientation:<f8[n,4] if orientation=quaternion_xyzw"
TIME_NS = "log_time=publish_time=timestamp=time_epoch_ns+round((t_s-min(t_s[0],0))*1e9)"
LIBRARY = f"{FORMAT}/{FORMAT_VERSION} mcap-python/{_mcap_version}"

_TEXT_SUFFIXES = {".csv", ".tsv", ".txt"}
_MAX_T_S = (2**63 - 1) / 1e9  # log_time is an unsigned 64-bit ns count; keep int64-safe


def _compression() -> CompressionType:
    """zstd if installed, else lz4, else none."""
    try:
        import zstandard  # noqa: F401

        return CompressionType.ZSTD
    except ImportError:
        pass
    try:
        import lz4  # noqa: F401

        return CompressionType.LZ4
    except ImportError:
        return CompressionType.NONE


def _media_type(name: str) -> str:
    return "text/csv" if PurePath(name).suffix.lower() in _TEXT_SUFFIXES else "application/octet-stream"


def _time_ns(t: np.ndarray) -> np.ndarray:
    """Sample times [s] -> MCAP times [ns] (int64), ``round((t - min(t0, 0)) * 1e9)``.

    MCAP times are unsigned; a capture clock that starts before zero (legacy
    exports whose first stamp is a hair below 0) is shifted so its first
    sample is at 0. The exact times are in the samples attachment either way.
    """
    if t.size == 0:
        return np.zeros(0, dtype=np.int64)
    if not np.isfinite(t).all():
        raise ValueError("sample times must be finite to be MCAP log times")
    offset = min(float(t.min()), 0.0)
    if t.max() - offset > _MAX_T_S:
        raise ValueError("sample times must span less than 9.2e9 s to be MCAP log times")
    return np.rint((t - offset) * 1e9).astype(np.int64)


def epoch_ns(trial: Trial) -> int:
    """The capture's start [ns since the Unix epoch] that MCAP log times count from (see the module docstring).

    ``meta.capture_start_ns`` (ROS 2 bags), else Motive's ``Capture Start
    Time`` (``meta.capture_start_time``, read as UTC), else
    :data:`DEFAULT_EPOCH_NS`. A value that does not parse falls back to the
    default: the start time is for viewers, the samples' own times are exact.
    """
    meta = trial.meta
    raw = meta.get("capture_start_ns", "")
    if raw.strip().isdigit() and 0 < int(raw) < 2**62:
        return int(raw)
    text = meta.get("capture_start_time", "").strip()
    for fmt in ("%Y-%m-%d %I.%M.%S.%f %p", "%Y-%m-%d %H.%M.%S.%f", "%Y-%m-%d %I.%M.%S %p"):
        try:
            when = _dt.datetime.strptime(text, fmt).replace(tzinfo=_dt.timezone.utc)
        except ValueError:
            continue
        seconds = int(when.timestamp())
        if seconds > 0:
            return seconds * 1_000_000_000 + when.microsecond * 1000
    return DEFAULT_EPOCH_NS


def _samples_bytes(trial: Trial) -> bytes:
    parts = [trial.t.astype("<f8"), trial.frame.astype("<i8"), trial.position.astype("<f8")]
    if trial.orientation is not None:
        parts.append(trial.orientation.astype("<f8"))
    return b"".join(np.ascontiguousarray(p).tobytes() for p in parts)


def write_trial(
    trial: Trial,
    path: str | Path,
    raw: bytes | None = None,
    raw_name: str | None = None,
) -> None:
    """Write ``trial`` to ``path`` as one MCAP file (layout in the module docstring), atomically.

    Args:
        trial: the trial; times [s] must be finite and >= 0 (they become MCAP
            log times in ns).
        path: the ``.mcap`` file to write; parent folders are created.
        raw: the source file's bytes, attached verbatim; None attaches nothing.
            When ``trial.source_sha256`` is set it must match ``raw``.
        raw_name: attachment name; default the file name of ``trial.source_path``
            (or ``source`` when that is empty).

    Raises:
        ValueError: times not representable, raw bytes not matching the
            trial's SHA-256, or a raw name clashing with the samples attachment.
    """
    epoch = epoch_ns(trial)
    ns = _time_ns(trial.t) + epoch
    order = np.argsort(ns, kind="stable")
    if raw is not None:
        raw = bytes(raw)
        if raw_name is None:
            raw_name = PurePath(trial.source_path).name or "source"
        if raw_name == SAMPLES_ATTACHMENT:
            raise ValueError(f"raw attachment name {raw_name!r} is reserved")
        if trial.source_sha256 and hashlib.sha256(raw).hexdigest() != trial.source_sha256.lower():
            raise ValueError(f"Trial {trial.id.key}: raw bytes do not match source_sha256")
    orientation_kind = "quaternion_xyzw" if trial.orientation is not None else "none"
    start_ns = int(ns[order[0]]) if ns.size else epoch

    with atomic_path(path) as tmp, open(tmp, "wb") as stream:
        writer = Writer(stream, compression=_compression())
        writer.start(profile="", library=LIBRARY)
        schema_id = writer.register_schema(
            name=POSE_SCHEMA,
            encoding="protobuf",
            data=build_file_descriptor_set(PoseInFrame).SerializeToString(deterministic=True),
        )
        channel_id = writer.register_channel(
            topic=POSE_TOPIC,
            message_encoding="protobuf",
            schema_id=schema_id,
            metadata={"body": trial.body, "position_unit": "m", "orientation": orientation_kind},
        )
        viewer = _ViewerChannels(writer, trial.body)
        msg = PoseInFrame(frame_id=FRAME_ID)
        pos, quat = msg.pose.position, msg.pose.orientation
        quat.x, quat.y, quat.z, quat.w = 0.0, 0.0, 0.0, 1.0
        positions = trial.position.tolist()
        orientations = trial.orientation.tolist() if trial.orientation is not None else None
        for seq, i in enumerate(order.tolist()):
            stamp = int(ns[i])
            msg.timestamp.seconds, msg.timestamp.nanos = divmod(stamp, 1_000_000_000)
            pos.x, pos.y, pos.z = positions[i]
            if orientations is not None:
                quat.x, quat.y, quat.z, quat.w = orientations[i]
            if seq == 0:
                viewer.path(stamp, trial.position[order])
            writer.add_message(
                channel_id=channel_id,
                log_time=stamp,
                publish_time=stamp,
                data=msg.SerializeToString(deterministic=True),
                sequence=seq,
            )
            viewer.sample(stamp, positions[i], orientations[i] if orientations is not None else None)
        writer.add_metadata(TRIAL_METADATA, trial.metadata())
        writer.add_metadata(
            FORMAT_METADATA,
            {
                "format": FORMAT,
                "format_version": FORMAT_VERSION,
                "pose_topic": POSE_TOPIC,
                "pose_schema": POSE_SCHEMA,
                "frame_id": FRAME_ID,
                "time_ns": TIME_NS,
                "time_epoch_ns": str(epoch),
                "recording_name": trial.id.key,
                "viewer_topics": f"{TF_TOPIC},{POINT_TOPIC},{PATH_TOPIC}",
                "samples_attachment": SAMPLES_ATTACHMENT,
                "samples_layout": SAMPLES_LAYOUT,
                "raw_attachment": raw_name if raw is not None else "",
                "raw_media_type": _media_type(raw_name) if raw is not None else "",
            },
        )
        writer.add_attachment(
            create_time=start_ns,
            log_time=start_ns,
            name=SAMPLES_ATTACHMENT,
            media_type="application/octet-stream",
            data=_samples_bytes(trial),
        )
        if raw is not None:
            assert raw_name is not None
            writer.add_attachment(
                create_time=start_ns, log_time=start_ns, name=raw_name, media_type=_media_type(raw_name), data=raw
            )
        writer.finish()


class _ViewerChannels:
    """The channels for viewers beside the pose channel: ``/tf``, ``/mocap/point``, ``/mocap/path`` (tracked samples)."""

    def __init__(self, writer: Writer, body: str) -> None:
        self._writer = writer
        self._body = body or "body"
        ids = {}
        for cls in (FrameTransform, PointCloud):
            ids[cls] = writer.register_schema(
                name=cls.DESCRIPTOR.full_name, encoding="protobuf",
                data=build_file_descriptor_set(cls).SerializeToString(deterministic=True))
        meta = {"body": body, "position_unit": "m"}
        self._tf = writer.register_channel(topic=TF_TOPIC, message_encoding="protobuf", schema_id=ids[FrameTransform],
                                           metadata=meta)
        self._point = writer.register_channel(topic=POINT_TOPIC, message_encoding="protobuf",
                                              schema_id=ids[PointCloud], metadata=meta)
        self._path = writer.register_channel(topic=PATH_TOPIC, message_encoding="protobuf", schema_id=ids[PointCloud],
                                             metadata=meta)
        self._fields = [PackedElementField(name=n, offset=4 * k, type=PackedElementField.FLOAT32)
                        for k, n in enumerate("xyz")]
        self._seq = {self._tf: 0, self._point: 0, self._path: 0}

    def _add(self, channel: int, stamp: int, data: bytes) -> None:
        self._writer.add_message(channel_id=channel, log_time=stamp, publish_time=stamp, data=data,
                                 sequence=self._seq[channel])
        self._seq[channel] += 1

    def _cloud(self, stamp: int, points: np.ndarray) -> bytes:
        msg = PointCloud(frame_id=FRAME_ID, point_stride=12, fields=self._fields,
                         data=np.ascontiguousarray(points, dtype="<f4").tobytes())
        msg.timestamp.seconds, msg.timestamp.nanos = divmod(stamp, 1_000_000_000)
        msg.pose.position.SetInParent()  # the identity pose, explicitly (Rerun needs the translation present)
        msg.pose.orientation.w = 1.0
        return msg.SerializeToString(deterministic=True)

    def path(self, stamp: int, positions: np.ndarray) -> None:
        tracked = positions[np.isfinite(positions).all(axis=1)]
        if tracked.shape[0]:
            self._add(self._path, stamp, self._cloud(stamp, tracked))

    def sample(self, stamp: int, position: list[float], quat: list[float] | None) -> None:
        if not all(np.isfinite(position)):
            return
        tf = FrameTransform(parent_frame_id=FRAME_ID, child_frame_id=self._body)
        tf.timestamp.seconds, tf.timestamp.nanos = divmod(stamp, 1_000_000_000)
        tf.translation.x, tf.translation.y, tf.translation.z = position
        q = quat if quat is not None and all(np.isfinite(quat)) else (0.0, 0.0, 0.0, 1.0)
        tf.rotation.x, tf.rotation.y, tf.rotation.z, tf.rotation.w = q
        self._add(self._tf, stamp, tf.SerializeToString(deterministic=True))
        self._add(self._point, stamp, self._cloud(stamp, np.array([position])))


MAGIC = b"\x89MCAP0\r\n"


@contextlib.contextmanager
def _reader(path: str | Path) -> Iterator[Any]:
    """An MCAP reader over ``path``; anything that is not a whole MCAP file is a McapFormatError.

    A missing or unreadable file raises the ``OSError`` (it names the file).
    """
    with open(path, "rb") as f:
        head = f.read(len(MAGIC))
        if not head:
            raise McapFormatError(path, "empty file (0 bytes), not an MCAP trial log; rerun the ingest that wrote it")
        if head != MAGIC:
            raise McapFormatError(path, f"not an MCAP file (it starts with {head[:8]!r}, not the MCAP magic)")
        f.seek(0)
        try:
            yield make_reader(f)
        except (McapError, struct.error, EOFError) as exc:
            detail = str(exc) or type(exc).__name__
            raise McapFormatError(path, f"truncated or corrupt MCAP file ({detail}); rerun the ingest that wrote it") from None


def _metadata_records(path: str | Path) -> dict[str, dict[str, str]]:
    with _reader(path) as reader:
        return {m.name: dict(m.metadata) for m in reader.iter_metadata()}


def _attachments(path: str | Path) -> dict[str, bytes]:
    with _reader(path) as reader:
        return {a.name: bytes(a.data) for a in reader.iter_attachments()}


def read_metadata(path: str | Path) -> dict[str, str]:
    """The ``carefulness.trial`` metadata record (:meth:`Trial.metadata`) of an .mcap file."""
    records = _metadata_records(path)
    if TRIAL_METADATA not in records:
        raise McapFormatError(path, f"no {TRIAL_METADATA!r} metadata record")
    return records[TRIAL_METADATA]


def read_format(path: str | Path) -> dict[str, str]:
    """The ``carefulness.format`` metadata record of an .mcap file (layout facts, attachment names)."""
    records = _metadata_records(path)
    fmt = records.get(FORMAT_METADATA)
    if fmt is None or fmt.get("format") != FORMAT:
        raise McapFormatError(path, f"not a {FORMAT} file (no {FORMAT_METADATA!r} metadata record)")
    if fmt.get("format_version") not in READ_VERSIONS:
        raise McapFormatError(path, f"unsupported {FORMAT} version {fmt.get('format_version')!r}")
    return fmt


def read_attachment(path: str | Path) -> tuple[str, bytes]:
    """``(name, bytes)`` of the original source file attached to an .mcap file.

    Raises:
        LookupError: the file has no raw source attached.
        McapFormatError: the bytes do not match the metadata's ``source_sha256``.
    """
    fmt = read_format(path)
    name = fmt.get("raw_attachment", "")
    if not name:
        raise LookupError(f"{path}: no raw source file attached")
    attachments = _attachments(path)
    if name not in attachments:
        raise McapFormatError(path, f"attachment {name!r} named in {FORMAT_METADATA} is missing")
    data = attachments[name]
    sha = read_metadata(path).get("source_sha256", "")
    if sha and hashlib.sha256(data).hexdigest() != sha.lower():
        raise McapFormatError(path, f"attachment {name!r} does not match source_sha256")
    return name, data


def _trial_from(meta: Mapping[str, str], samples: bytes, where: str) -> Trial:
    try:
        n = int(meta["n_samples"])
        kind = meta["orientation"]
        ident = TrialId(meta["participant"], meta["object"], meta["condition"], meta["trial"])
        rate_hz = float(meta["rate_hz"])
        fields = {
            k: meta[k]
            for k in ("body", "source_format", "source_path", "source_sha256", "task", "length_unit_source")
        }
        synthetic = {"true": True, "false": False}[meta["synthetic"]]
        label = meta.get("label") or None
    except (KeyError, ValueError) as exc:
        raise McapFormatError(where, f"bad {TRIAL_METADATA} metadata: {exc!r}") from exc
    if kind not in ("quaternion_xyzw", "none"):
        raise McapFormatError(where, f"unknown orientation kind {kind!r}")
    if label is not None and label not in LABELS:
        raise McapFormatError(where, f"unknown label {label!r} in the {TRIAL_METADATA} metadata")
    width = 8 + 8 + 24 + (32 if kind != "none" else 0)
    if n < 0 or len(samples) != n * width:
        raise McapFormatError(where, f"{SAMPLES_ATTACHMENT} holds {len(samples)} bytes, expected {n} x {width}")
    buf = memoryview(samples)
    t = np.frombuffer(buf[: 8 * n], dtype="<f8").astype(np.float64)
    frame = np.frombuffer(buf[8 * n : 16 * n], dtype="<i8").astype(np.int64)
    position = np.frombuffer(buf[16 * n : 40 * n], dtype="<f8").astype(np.float64).reshape(n, 3)
    orientation = None
    if kind != "none":
        orientation = np.frombuffer(buf[40 * n :], dtype="<f8").astype(np.float64).reshape(n, 4)
    trial = Trial(
        id=ident,
        t=t,
        position=position,
        orientation=orientation,
        frame=frame,
        rate_hz=rate_hz,
        body=fields["body"],
        source_format=fields["source_format"],
        source_path=fields["source_path"],
        source_sha256=fields["source_sha256"],
        length_unit=fields["length_unit_source"],
        task=fields["task"],
        synthetic=synthetic,
        meta={k[len("meta.") :]: v for k, v in meta.items() if k.startswith("meta.")},
        label=label,
    )
    # Keys present on both sides must agree (e.g. label vs condition, n_samples); keys only on one
    # side are tolerated so that files stay readable when Trial.metadata() gains or drops a fact.
    derived = trial.metadata()
    bad = sorted(k for k in derived.keys() & meta.keys() if derived[k] != meta[k])
    if bad:
        raise McapFormatError(where, f"{TRIAL_METADATA} metadata inconsistent in {bad}")
    return trial


def _check_poses(path: str | Path, trial: Trial, epoch: int = 0) -> None:
    """Check the pose channel against the exact samples (times in ns from ``epoch``, positions, orientations)."""
    ns = _time_ns(trial.t) + epoch
    order = np.argsort(ns, kind="stable")
    n = trial.n_samples
    got_ns = np.empty(n, dtype=np.int64)
    got = np.empty((n, 7), dtype=np.float64)
    k = 0
    msg = PoseInFrame()
    with _reader(path) as reader:
        for schema, channel, message in reader.iter_messages(topics=[POSE_TOPIC], log_time_order=True):
            if schema is None or schema.name != POSE_SCHEMA or channel.message_encoding != "protobuf":
                raise McapFormatError(path, f"{POSE_TOPIC} is not {POSE_SCHEMA} in protobuf")
            if k >= n:
                raise McapFormatError(path, f"more pose messages than the {n} samples")
            msg.ParseFromString(message.data)
            stamp = msg.timestamp.seconds * 1_000_000_000 + msg.timestamp.nanos
            if msg.frame_id != FRAME_ID or message.log_time != stamp or message.publish_time != stamp:
                raise McapFormatError(path, f"pose message {k} has frame {msg.frame_id!r} or inconsistent times")
            p, q = msg.pose.position, msg.pose.orientation
            got_ns[k] = stamp
            got[k] = (p.x, p.y, p.z, q.x, q.y, q.z, q.w)
            k += 1
    if k != n:
        raise McapFormatError(path, f"{k} pose messages for {n} samples")
    if trial.orientation is not None:
        quat = trial.orientation[order]
    else:
        quat = np.broadcast_to(np.array([0.0, 0.0, 0.0, 1.0]), (n, 4))
    want = np.concatenate([trial.position[order], quat], axis=1)
    if not (np.array_equal(got_ns, ns[order]) and np.array_equal(got, want, equal_nan=True)):
        raise McapFormatError(path, f"the pose channel disagrees with {SAMPLES_ATTACHMENT}")


def read_trial(path: str | Path, verify: bool = True) -> Trial:
    """Read the trial written by :func:`write_trial`, equal bit for bit to the one written.

    The samples come from the ``carefulness.samples`` attachment, the other
    fields from the ``carefulness.trial`` metadata.

    Args:
        path: the ``.mcap`` file.
        verify: also decode the pose channel and check it against the samples
            (times to the ns, positions and orientations exactly, NaN at the
            same places).

    Raises:
        McapFormatError: not a carefulness trial log, or inconsistent.
    """
    fmt = read_format(path)
    meta = read_metadata(path)
    attachments = _attachments(path)
    if SAMPLES_ATTACHMENT not in attachments:
        raise McapFormatError(path, f"no {SAMPLES_ATTACHMENT!r} attachment")
    trial = _trial_from(meta, attachments[SAMPLES_ATTACHMENT], str(path))
    if verify:
        try:
            epoch = fmt.get("time_epoch_ns", "0")
            if not epoch.isdigit():
                raise McapFormatError(path, f"bad time_epoch_ns {epoch!r} in {FORMAT_METADATA}")
            _check_poses(path, trial, int(epoch))
        except ValueError as exc:
            if isinstance(exc, McapFormatError):
                raise
            raise McapFormatError(path, f"{exc}") from exc
    return trial


def export_samples(path_mcap: str | Path, out_path: str | Path) -> None:
    """Write a trial's samples in SI units to ``.csv`` or ``.parquet`` (by extension), atomically.

    Columns: ``t_s`` [s], ``frame`` (capture frame index), ``x_m``, ``y_m``,
    ``z_m`` [m] in the capture frame (NaN when untracked), and, when the trial
    has an orientation, ``qx``, ``qy``, ``qz``, ``qw`` (unit quaternion).
    """
    import polars as pl

    out_path = Path(out_path)
    suffix = out_path.suffix.lower()
    if suffix not in (".csv", ".parquet"):
        raise CarefulnessError("the export must end in .csv or .parquet", path=out_path)
    trial = read_trial(path_mcap)
    columns: dict[str, np.ndarray] = {
        "t_s": trial.t,
        "frame": trial.frame,
        "x_m": trial.position[:, 0],
        "y_m": trial.position[:, 1],
        "z_m": trial.position[:, 2],
    }
    if trial.orientation is not None:
        for j, name in enumerate(("qx", "qy", "qz", "qw")):
            columns[name] = trial.orientation[:, j]
    df = pl.DataFrame({k: pl.Series(k, np.ascontiguousarray(v)) for k, v in columns.items()})
    with atomic_path(out_path) as tmp:
        if suffix == ".csv":
            df.write_csv(tmp)
        else:
            df.write_parquet(tmp, statistics=True)
