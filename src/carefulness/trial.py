"""The `Trial`: one recorded motion of one participant, in SI units.

A trial is identified by ``(participant, object, condition, trial)``, the four
levels of the ``logs/<participant>/<object>/<condition>/<trial>.<ext>`` layout.
Samples are stored as they were captured (after unit conversion only): time in
seconds, position in metres in the capture system's global frame, orientation
as unit quaternions ``(x, y, z, w)`` where the source has one. Untracked
samples are NaN. Nothing here smooths, segments or resamples; that is
:mod:`carefulness.kinematics`.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

#: The two classifier labels, in the order of the models (empty cup = not careful,
#: cup 90 % full of water = careful). Which condition folder carries which label
#: is data: the ``conditions`` table of workflow/config.yaml (:mod:`carefulness.config`).
LABELS: tuple[str, str] = ("not_careful", "careful")


@dataclass(frozen=True)
class TrialId:
    """Identity of a trial, as in the ``logs/`` layout."""

    participant: str
    object: str
    condition: str
    trial: str

    @property
    def key(self) -> str:
        """``participant/object/condition/trial``: the trial's path stem under results/."""
        return f"{self.participant}/{self.object}/{self.condition}/{self.trial}"


@dataclass(eq=False)
class Trial:
    """One trial's raw samples in SI units.

    Attributes:
        id: the trial's identity.
        t: capture time of each sample [s], shape (N,), strictly increasing.
        position: tracked point [m], shape (N, 3), global capture frame; NaN
            rows are untracked frames.
        orientation: unit quaternion (x, y, z, w) per sample, shape (N, 4), or
            None when the source has no orientation (markers, legacy CSV).
        frame: capture frame index per sample, shape (N,), int64.
        rate_hz: nominal capture rate [Hz].
        body: name of the tracked rigid body or marker.
        source_format: reader that produced it, e.g. ``motive-csv`` (see io).
        source_path: the file it was read from, as given to the reader.
        source_sha256: SHA-256 of the source file's bytes (hex).
        length_unit: the source's length unit before conversion (``m``, ``mm``).
        task: ``handover`` or ``pick-place`` (from logs/participants.tsv), or "".
        synthetic: True when the source is the bundled virtual cohort.
        meta: extra string facts from the source header (take name, ...).
        label: the classifier label of the trial's condition (``careful``,
            ``not_careful``), or None for a known but unlabelled condition
            (``half``), from the config's conditions table.
    """

    id: TrialId
    t: np.ndarray
    position: np.ndarray
    orientation: np.ndarray | None
    frame: np.ndarray
    rate_hz: float
    body: str
    source_format: str
    source_path: str = ""
    source_sha256: str = ""
    length_unit: str = "m"
    task: str = ""
    synthetic: bool = False
    meta: dict[str, str] = field(default_factory=dict)
    label: str | None = None

    def __post_init__(self) -> None:
        self.t = np.ascontiguousarray(self.t, dtype=np.float64)
        self.position = np.ascontiguousarray(self.position, dtype=np.float64)
        self.frame = np.ascontiguousarray(self.frame, dtype=np.int64)
        if self.orientation is not None:
            self.orientation = np.ascontiguousarray(self.orientation, dtype=np.float64)
        n = self.t.shape[0]
        if self.t.ndim != 1 or self.position.shape != (n, 3) or self.frame.shape != (n,):
            raise ValueError(
                f"Trial {self.id.key}: inconsistent shapes t{self.t.shape} "
                f"position{self.position.shape} frame{self.frame.shape}"
            )
        if self.orientation is not None and self.orientation.shape != (n, 4):
            raise ValueError(f"Trial {self.id.key}: orientation shape {self.orientation.shape} != ({n}, 4)")
        if self.label is not None and self.label not in LABELS:
            raise ValueError(f"Trial {self.id.key}: label {self.label!r} is not one of {LABELS}")

    @property
    def n_samples(self) -> int:
        return int(self.t.shape[0])

    @property
    def valid(self) -> np.ndarray:
        """Boolean mask of tracked samples (all position coordinates finite)."""
        return np.isfinite(self.position).all(axis=1)

    def with_(self, **changes: Any) -> "Trial":
        """A copy with some fields replaced."""
        return replace(self, **changes)

    def metadata(self) -> dict[str, str]:
        """Flat string metadata (identity, label, units, rate, source), as stored in MCAP."""
        out = {
            "participant": self.id.participant,
            "object": self.id.object,
            "condition": self.id.condition,
            "trial": self.id.trial,
            "label": self.label or "",
            "task": self.task,
            "body": self.body,
            "rate_hz": repr(float(self.rate_hz)),
            "length_unit_source": self.length_unit,
            "length_unit": "m",
            "time_unit": "s",
            "orientation": "quaternion_xyzw" if self.orientation is not None else "none",
            "source_format": self.source_format,
            "source_path": self.source_path,
            "source_sha256": self.source_sha256,
            "synthetic": "true" if self.synthetic else "false",
            "n_samples": str(self.n_samples),
        }
        for k, v in self.meta.items():
            out[f"meta.{k}"] = str(v)
        return out

    def __eq__(self, other: object) -> bool:
        """Bit-for-bit equality of every field (NaN equals NaN at the same place)."""
        if not isinstance(other, Trial):
            return NotImplemented

        def same(a: np.ndarray | None, b: np.ndarray | None) -> bool:
            if a is None or b is None:
                return a is None and b is None
            return a.dtype == b.dtype and a.shape == b.shape and a.tobytes() == b.tobytes()

        return (
            self.id == other.id
            and same(self.t, other.t)
            and same(self.position, other.position)
            and same(self.orientation, other.orientation)
            and same(self.frame, other.frame)
            and float(self.rate_hz) == float(other.rate_hz)
            and self.body == other.body
            and self.source_format == other.source_format
            and self.source_path == other.source_path
            and self.source_sha256 == other.source_sha256
            and self.length_unit == other.length_unit
            and self.task == other.task
            and self.synthetic == other.synthetic
            and self.meta == other.meta
            and self.label == other.label
        )
