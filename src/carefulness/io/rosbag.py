"""ROS 2 bags (rosbag2, MCAP or SQLite3 storage) of motion capture, read with ``rosbags`` (no ROS install).

Labs that record through ROS 2 (mocap4ros2, vrpn or OptiTrack drivers) keep
rosbag2 recordings. One trial is one bag's storage file at
``logs/<participant>/<object>/<condition>/<trial>.mcap`` (the default storage
since ROS 2 Iron) or ``<trial>.db3`` (SQLite3): a bag folder as ``ros2 bag
record`` writes it holds that file (``<name>_0.mcap`` / ``.db3``) beside a
``metadata.yaml``, which is not needed (the storage file names its topics and
types). Told apart from other files by content (:mod:`carefulness.io.sniff`).

What is read, in this order of choice:

* ``ros_topic`` given (the task's ``ros_topic`` in the config): that topic,
  of ``geometry_msgs/msg/PoseStamped`` or ``geometry_msgs/msg/TransformStamped``;
* else the ``tf2_msgs/msg/TFMessage`` transforms on ``/tf`` (and
  ``/tf_static``) whose ``child_frame_id`` is ``body``.

Times come from the messages' header stamps [s] (the bag's receive time where
a stamp is zero), made relative to the first sample; the first stamp [ns since
the Unix epoch] is kept as ``meta.capture_start_ns`` (the MCAP trial log's
start time). Positions are metres (ROS convention, REP 103), quaternions
``(x, y, z, w)``. The rate is the median sample interval's inverse. The frame
index is the sample's position in the bag. The samples then go through the
same checks as every reader (:func:`carefulness.io.validate.check_samples`).
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

import numpy as np

from carefulness.errors import LogFormatError
from carefulness.io.validate import Samples

__all__ = ["POSE_TYPES", "TF_TOPICS", "parse_rosbag"]

#: Message types a ``ros_topic`` may carry.
POSE_TYPES = ("geometry_msgs/msg/PoseStamped", "geometry_msgs/msg/TransformStamped")
#: Topics of ``tf2_msgs/msg/TFMessage`` searched for the child frame ``body``.
TF_TOPICS = ("/tf", "/tf_static")
_TF_TYPE = "tf2_msgs/msg/TFMessage"
_SUFFIX = {"rosbag2-mcap": ".mcap", "rosbag2-sqlite3": ".db3"}


def _stamp_ns(header: object, fallback: int) -> int:
    stamp = header.stamp  # type: ignore[attr-defined]
    ns = int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)
    return ns if ns > 0 else fallback


def parse_rosbag(data: bytes, path: str | Path, *, body: str, fmt: str, ros_topic: str | None = None) -> Samples:
    """A bag's storage file (its bytes, format ``rosbag2-mcap`` or ``rosbag2-sqlite3``) -> unvalidated samples.

    Args:
        data: the file's bytes (what was hashed).
        path: the file, for messages.
        body: the tracked body: the ``/tf`` child frame to read (and the
            samples' body name).
        fmt: the sniffed format.
        ros_topic: read this PoseStamped / TransformStamped topic instead of ``/tf``.

    Raises:
        LogFormatError: not a readable bag, no such topic or frame, a topic of
            another type, no messages.
    """
    from rosbags.rosbag2 import Reader
    from rosbags.typesys import Stores, get_typestore

    store = get_typestore(Stores.ROS2_HUMBLE)
    # rosbags picks the storage by suffix and reads files: read the very bytes hashed, from a private copy.
    fd, tmp = tempfile.mkstemp(prefix=".bag.", suffix=_SUFFIX[fmt])
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
        try:
            reader = Reader(Path(tmp))
            reader.open()
        except Exception as exc:  # noqa: BLE001 - every failure of a foreign file is a format error
            raise LogFormatError(path, f"not a readable ROS 2 bag ({type(exc).__name__}: {exc}); "
                                 "a truncated or corrupt recording?") from None
        try:
            return _read(reader, store, path, body=body, ros_topic=ros_topic, fmt=fmt)
        finally:
            reader.close()
    finally:
        os.unlink(tmp)


def _read(reader: object, store: object, path: str | Path, *, body: str, ros_topic: str | None,
          fmt: str) -> Samples:
    connections = list(reader.connections)  # type: ignore[attr-defined]
    topics = {c.topic: c.msgtype for c in connections}
    listing = ", ".join(f"{t} ({m})" for t, m in sorted(topics.items())) or "none"
    if ros_topic:
        if ros_topic not in topics:
            raise LogFormatError(path, f"no topic {ros_topic!r} in the bag (the config's ros_topic); its topics: "
                                 f"{listing}")
        if topics[ros_topic] not in POSE_TYPES:
            raise LogFormatError(path, f"topic {ros_topic!r} is {topics[ros_topic]}, not one of "
                                 f"{', '.join(POSE_TYPES)}")
        wanted = [c for c in connections if c.topic == ros_topic]
    else:
        wanted = [c for c in connections if c.topic in TF_TOPICS and c.msgtype == _TF_TYPE]
        if not wanted:
            raise LogFormatError(path, f"no /tf topic (tf2_msgs/msg/TFMessage) in the bag and no ros_topic set "
                                 f"for the task; its topics: {listing}")
    stamps: list[int] = []
    rows: list[tuple[float, float, float, float, float, float, float]] = []
    frames_seen: set[str] = set()
    try:
        for conn, bag_ns, raw in reader.messages(connections=wanted):  # type: ignore[attr-defined]
            msg = store.deserialize_cdr(raw, conn.msgtype)  # type: ignore[attr-defined]
            if conn.msgtype == _TF_TYPE:
                for tr in msg.transforms:
                    frames_seen.add(tr.child_frame_id)
                    if tr.child_frame_id == body:
                        _add(stamps, rows, _stamp_ns(tr.header, bag_ns), tr.transform.translation,
                             tr.transform.rotation)
            elif conn.msgtype == "geometry_msgs/msg/PoseStamped":
                _add(stamps, rows, _stamp_ns(msg.header, bag_ns), msg.pose.position, msg.pose.orientation)
            else:
                _add(stamps, rows, _stamp_ns(msg.header, bag_ns), msg.transform.translation, msg.transform.rotation)
    except LogFormatError:
        raise
    except Exception as exc:  # noqa: BLE001
        raise LogFormatError(path, f"cannot decode the bag's messages ({type(exc).__name__}: {exc}); "
                             "a truncated or corrupt recording?") from None
    where = f"topic {ros_topic!r}" if ros_topic else f"/tf child frame {body!r}"
    if not rows:
        if ros_topic:
            raise LogFormatError(path, f"{where} has no messages")
        seen = ", ".join(sorted(frames_seen)) or "none"
        raise LogFormatError(path, f"no transforms of {where} in the bag (child frames present: {seen}); set the "
                             "task's body to one of them, or ros_topic to a pose topic")
    order = np.argsort(np.array(stamps, dtype=np.int64), kind="stable")
    ns = np.array(stamps, dtype=np.int64)[order]
    values = np.array(rows, dtype=np.float64)[order]
    t = (ns - ns[0]) / 1e9
    dt = np.diff(t)
    positive = dt[dt > 0]
    rate = float(1.0 / np.median(positive)) if positive.size else 0.0
    return Samples(
        t=t, position=values[:, :3].copy(), orientation=values[:, 3:].copy(),
        frame=np.arange(t.shape[0], dtype=np.int64), rate_hz=rate, body=body, source_format=fmt,
        length_unit="m",
        meta={"capture_start_ns": str(int(ns[0])), "ros_source": ros_topic or "/tf",
              "ros_message_type": wanted[0].msgtype},
    )


def _add(stamps: list[int], rows: list[tuple[float, ...]], ns: int, p: object, q: object) -> None:
    stamps.append(ns)
    rows.append((float(p.x), float(p.y), float(p.z),  # type: ignore[attr-defined]
                 float(q.x), float(q.y), float(q.z), float(q.w)))  # type: ignore[attr-defined]
