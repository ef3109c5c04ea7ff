"""Ingest speed benchmark: :func:`carefulness.io.read_trial` against ``polars.read_csv`` alone.

A synthetic Motive 1.23 CSV (several rigid bodies with their markers, plus
loose markers, 120 Hz) of about the requested size is written to a temporary
folder; both readers are timed on it (median of ``repeats`` runs, after one
warm-up run each).
"""

from __future__ import annotations

import os
import platform
import statistics
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

RATE_HZ = 120.0


def motive_csv(n_frames: int, *, rigid_bodies: tuple[str, ...] = ("wrist", "cup", "table", "head"),
               markers_per_body: int = 3, loose_markers: int = 10, unit: str = "Meters",
               labelled: bool = True, seed: int = 0, untracked_every: int = 0,
               take_name: str = "Take 2024-05-01 10.00.00 AM") -> bytes:
    """Bytes of a synthetic Motive CSV export (format 1.23 if ``labelled`` else 1.21 style).

    Each rigid body moves on a smooth random path (metres, or millimetres
    with ``unit="Millimeters"``) with a unit quaternion; ``untracked_every``
    > 0 blanks every n-th frame of the first body (empty fields).
    """
    rng = np.random.default_rng(seed)
    scale = {"Meters": 1.0, "Millimeters": 1000.0, "Centimeters": 100.0}.get(unit, 1.0)
    t = np.arange(n_frames) / RATE_HZ
    cols_type, cols_name, cols_id, cols_kind, cols_axis, blocks = [], [], [], [], [], []

    def add(kind_type: str, name: str, ident: str, kinds: list[tuple[str, str]], data: np.ndarray) -> None:
        for k, a in kinds:
            cols_type.append(kind_type)
            cols_name.append(name)
            cols_id.append(ident)
            cols_kind.append(k)
            cols_axis.append(a)
        blocks.append(data)

    for b, name in enumerate(rigid_bodies):
        phase = rng.uniform(0, 2 * np.pi, 3)
        pos = 0.3 * np.sin(0.5 * t[:, None] + phase) + rng.uniform(-1, 1, 3)
        ang = 0.4 * np.sin(0.3 * t + phase[0])
        quat = np.column_stack([np.zeros_like(t), np.sin(ang / 2), np.zeros_like(t), np.cos(ang / 2)])
        err = rng.uniform(0, 0.001, (n_frames, 1))
        add("Rigid Body", name, str(b + 1),
            [("Rotation", a) for a in "XYZW"] + [("Position", a) for a in "XYZ"] + [("Mean Marker Error", "")],
            np.column_stack([quat, pos * scale, err * scale]))
        for m in range(markers_per_body):
            mpos = pos + rng.uniform(-0.05, 0.05, 3)
            add("Rigid Body Marker", f"{name}_{m + 1}", f"{b + 1}-{m}",
                [("Position", a) for a in "XYZ"] + [("Marker Quality", "")],
                np.column_stack([mpos * scale, rng.uniform(0.9, 1, (n_frames, 1))]))
    for m in range(loose_markers):
        add("Marker", f"Unlabeled:{1000 + m}", f"U{m}", [("Position", a) for a in "XYZ"],
            rng.uniform(-2, 2, (n_frames, 3)) * scale)
    values = np.column_stack(blocks)
    return _assemble(t, values, cols_type, cols_name, cols_id, cols_kind, cols_axis, unit=unit,
                     labelled=labelled, untracked_every=untracked_every, n_first=8 if rigid_bodies else 0,
                     take_name=take_name)


def _assemble(t: np.ndarray, values: np.ndarray, types: list[str], names: list[str], ids: list[str],
              kinds: list[str], axes: list[str], *, unit: str, labelled: bool, untracked_every: int,
              n_first: int, take_name: str) -> bytes:
    n = t.shape[0]
    version = "1.23" if labelled else "1.21"
    info = (f"Format Version,{version},Take Name,{take_name},Capture Frame Rate,{RATE_HZ:.6f},"
            f"Export Frame Rate,{RATE_HZ:.6f},Capture Start Time,2024-05-01 10.00.00.000 AM,"
            f"Total Frames in Take,{n},Total Exported Frames,{n},Rotation Type,Quaternion,"
            f"Length Units,{unit},Coordinate Space,Global")

    def row(label: str, cells: list[str]) -> str:
        return ("," + label + "," if labelled and label else ",,") + ",".join(cells)

    header = [info, "", row("Type", types), row("Name", names), row("ID", [f'"{i}"' for i in ids]),
              row("", kinds), "Frame,Time (Seconds)," + ",".join(axes)]
    text = np.char.mod("%.6f", values)
    if untracked_every > 0:
        text[::untracked_every, :n_first] = ""
    frames = np.char.mod("%d", np.arange(n))
    times = np.char.mod("%.6f", t)
    body = "\r\n".join(",".join((f, s, *r)) for f, s, r in zip(frames, times, text.tolist()))
    return ("\r\n".join(header) + "\r\n" + body + "\r\n").encode("utf-8")


def _median_time(fn: Any, repeats: int) -> float:
    fn()
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def run(size_mb: float = 20, repeats: int = 5, seed: int = 0) -> dict[str, Any]:
    """Time :func:`read_trial` and ``polars.read_csv`` on a synthetic Motive CSV of about ``size_mb`` MB.

    Returns:
        dict with the file size [MB = 10^6 bytes], frames, columns, median
        seconds and MB/s of each reader, ``ratio`` (read_trial time /
        polars time), and machine info (cpu count, platform, versions).
    """
    import polars as pl

    from carefulness.io import read_trial
    from carefulness.trial import TrialId

    probe = motive_csv(120, seed=seed)
    n_frames = max(240, int(size_mb * 1e6 / (len(probe) / 120)))
    data = motive_csv(n_frames, seed=seed, untracked_every=97)
    ident = TrialId("bench", "cup", "full", "1")
    with tempfile.TemporaryDirectory(prefix="carefulness-bench-") as tmp:
        path = Path(tmp) / "take.csv"
        path.write_bytes(data)
        header_lines = 7

        def ours() -> None:
            read_trial(path, body="wrist", identity=ident, max_file_mb=max(64.0, 2 * size_mb))

        def polars_only() -> None:
            pl.read_csv(path, has_header=False, skip_lines=header_lines)

        t_ours = _median_time(ours, repeats)
        t_polars = _median_time(polars_only, repeats)
        n_cols = pl.read_csv(path, has_header=False, skip_lines=header_lines, n_rows=1).width
    mb = len(data) / 1e6
    return {
        "file_mb": round(mb, 3),
        "frames": n_frames,
        "columns": n_cols,
        "repeats": repeats,
        "read_trial_s": t_ours,
        "polars_read_csv_s": t_polars,
        "read_trial_mb_per_s": mb / t_ours,
        "polars_mb_per_s": mb / t_polars,
        "ratio": t_ours / t_polars,
        "machine": {
            "cpu_count": os.cpu_count(),
            "affinity": len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else None,
            "polars_threads": pl.thread_pool_size(),
            "platform": platform.platform(),
            "python": platform.python_version(),
            "numpy": np.__version__,
            "polars": pl.__version__,
        },
    }
