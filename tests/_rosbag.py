"""ROS 2 bags for the tests, written with rosbags' own writer (both storage formats)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore

STORE = get_typestore(Stores.ROS2_HUMBLE)
T = STORE.types
START_NS = 1_700_000_000_000_000_000
STORAGES = {"mcap": StoragePlugin.MCAP, "db3": StoragePlugin.SQLITE3}


def _header(ns: int, frame: str = "world"):
    return T["std_msgs/msg/Header"](T["builtin_interfaces/msg/Time"](ns // 10**9, ns % 10**9), frame)


def _pose(p, q):
    return (T["geometry_msgs/msg/Point"](*map(float, p)), T["geometry_msgs/msg/Quaternion"](*map(float, q)))


def motion(n: int = 120, rate: float = 120.0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A reach: times [s], positions [m], unit quaternions (x, y, z, w)."""
    t = np.arange(n) / rate
    s = 0.5 - 0.5 * np.cos(np.pi * t / t[-1])
    pos = np.stack([0.2 + 0.4 * s, -0.1 + 0.1 * s, 0.9 + 0.05 * np.sin(np.pi * s)], axis=1)
    ang = 0.3 * s
    quat = np.stack([np.zeros(n), np.zeros(n), np.sin(ang / 2), np.cos(ang / 2)], axis=1)
    return t, pos, quat


def write_bag(folder: Path, storage: str, kind: str, *, n: int = 120, topic: str = "/mocap/wrist/pose",
              body: str = "wrist", motion_=None) -> Path:
    """A bag with ``kind`` messages (pose / transform / tf), a distractor topic; returns its storage file."""
    t, pos, quat = motion_ if motion_ is not None else motion(n)
    with Writer(folder, version=9, storage_plugin=STORAGES[storage]) as w:
        if kind == "pose":
            conn = w.add_connection(topic, "geometry_msgs/msg/PoseStamped", typestore=STORE)
        elif kind == "transform":
            conn = w.add_connection(topic, "geometry_msgs/msg/TransformStamped", typestore=STORE)
        else:
            conn = w.add_connection("/tf", "tf2_msgs/msg/TFMessage", typestore=STORE)
        other = w.add_connection("/chatter", "std_msgs/msg/String", typestore=STORE)
        w.write(other, START_NS, STORE.serialize_cdr(T["std_msgs/msg/String"]("hello"), "std_msgs/msg/String"))
        for ti, p, q in zip(t, pos, quat):
            ns = START_NS + int(round(ti * 1e9))
            point, rot = _pose(p, q)
            if kind == "pose":
                msg = T["geometry_msgs/msg/PoseStamped"](_header(ns), T["geometry_msgs/msg/Pose"](point, rot))
            else:
                tr = T["geometry_msgs/msg/Transform"](T["geometry_msgs/msg/Vector3"](point.x, point.y, point.z), rot)
                stamped = T["geometry_msgs/msg/TransformStamped"](_header(ns), body, tr)
                if kind == "transform":
                    msg = stamped
                else:  # the tracked body and another frame in each /tf message
                    decoy = T["geometry_msgs/msg/TransformStamped"](_header(ns), "table", tr)
                    msg = T["tf2_msgs/msg/TFMessage"]([decoy, stamped])
            w.write(conn, ns + 500_000, STORE.serialize_cdr(msg, conn.msgtype))
    (storage_file,) = [p for p in folder.iterdir() if p.suffix in (".mcap", ".db3")]
    return storage_file
