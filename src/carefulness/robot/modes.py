"""The robot's two handling modes, careful and not careful: controller gains, weights and motion time scale.

The classifier's label picks the mode (paper Sec. IV): *careful* tracks the
tool's full pose (the gripper held at its upright grasp orientation, so a full
cup does not spill) with lower gains and slower motions; *not careful* tracks
the position only, with higher gains, and its motions are faster, so the cup
may tilt and spill.

The values live in ``workflow/config.yaml`` under ``robot.modes.careful`` and
``robot.modes.not_careful`` (checked by ``workflow/schemas/config.schema.yaml``);
:func:`modes_from_config` reads them. :data:`CAREFUL` and :data:`NOT_CAREFUL`
are the same values as library defaults for tests and benchmarks; a test
checks that they equal the config file's (one source of truth).

Units: ``kp_*`` [1/s^2], ``kd_*`` [1/s], weights as in the objective of
:mod:`carefulness.robot.qp.controller` (squared accelerations in m/s^2 and
rad/s^2, squared torques in N m), ``duration_scale`` dimensionless. No I/O.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, fields
from typing import Any

from carefulness.errors import ConfigError, RobotModelError

__all__ = ["CAREFUL", "MODE_NAMES", "NOT_CAREFUL", "ModeParams", "modes_from_config", "section_values"]

#: The modes the robot knows, by the classifier's labels.
MODE_NAMES: tuple[str, ...] = ("careful", "not_careful")


@dataclass(frozen=True)
class ModeParams:
    """Gains and weights of one handling mode (SI units).

    ``kp_*`` [1/s^2], ``kd_*`` [1/s] (None: critically damped, ``2 sqrt(kp)``)
    of the tool's position (``pos``), orientation (``rot``) and the joint
    posture (``posture``); ``w_pos``, ``w_rot``, ``w_posture``, ``w_tau``:
    objective weights of the position and orientation task, the posture task
    and the torques; ``hold_orientation`` adds the 3 rotational rows to the
    task; ``duration_scale`` stretches the task layer's motion durations.
    Where the orientation is free, the rotational rows only damp the tool's
    angular velocity, ``wdd* = -kd_rot_free w`` (``kd_rot_free`` [1/s]), with
    weight ``w_rot_free`` (0 disables them): the orientation may drift (the
    cup tilts) but its rate stays bounded.

    The defaults are the careful mode's values (:data:`CAREFUL`).
    """

    name: str = "careful"
    kp_pos: float = 100.0
    kd_pos: float | None = None
    kp_rot: float = 100.0
    kd_rot: float | None = None
    hold_orientation: bool = True
    w_pos: float = 1.0
    w_rot: float = 1.0
    w_posture: float = 1e-3
    kp_posture: float = 10.0
    kd_posture: float | None = None
    w_tau: float = 1e-7
    duration_scale: float = 1.4
    w_rot_free: float = 0.0
    kd_rot_free: float = 0.0

    def __post_init__(self) -> None:
        for k in ("kp_pos", "kp_rot", "w_pos", "w_rot", "w_posture", "kp_posture", "w_tau", "duration_scale",
                  "w_rot_free", "kd_rot_free"):
            v = getattr(self, k)
            if not math.isfinite(v) or v < 0:
                raise RobotModelError(f"ModeParams.{k} must be a finite non-negative number, got {v!r}")
        for k in ("kd_pos", "kd_rot", "kd_posture"):
            v = getattr(self, k)
            if v is not None and (not math.isfinite(v) or v < 0):
                raise RobotModelError(f"ModeParams.{k} must be None or a finite non-negative number, got {v!r}")

    def kd(self, which: str) -> float:
        """Damping gain [1/s] for ``which`` in {"pos", "rot", "posture"} (critically damped if unset)."""
        kd = getattr(self, f"kd_{which}")
        return float(kd) if kd is not None else 2.0 * math.sqrt(getattr(self, f"kp_{which}"))


#: The careful mode (library default; the workflow reads ``robot.modes.careful``).
CAREFUL = ModeParams()
#: The not-careful mode (library default; the workflow reads ``robot.modes.not_careful``).
NOT_CAREFUL = ModeParams(
    name="not_careful", kp_pos=400.0, kp_rot=100.0, hold_orientation=False, duration_scale=1.0,
    w_rot_free=0.05, kd_rot_free=10.0,
)


def section_values(cls: type, section: Any, where: str, *, skip: tuple[str, ...] = ()) -> dict[str, Any]:
    """The fields of the dataclass ``cls`` read from the config mapping ``section`` at key ``where``.

    Every field but ``skip`` must be present and nothing else: a ``float``
    field takes a number (an int becomes a float; a bool is refused), a
    ``float | None`` field a number or null, a ``bool`` field true or false,
    an ``int`` field an integer. Raises :class:`ConfigError` naming the key.
    """
    if not isinstance(section, Mapping):
        raise ConfigError(f"config key {where!r} must be a mapping (see workflow/config.yaml)")
    wanted = [f for f in fields(cls) if f.name not in skip]
    names = {f.name for f in wanted}
    missing = [f.name for f in wanted if f.name not in section]
    unknown = sorted(str(k) for k in section if k not in names)
    if missing:
        raise ConfigError(f"config keys missing under {where!r}: {', '.join(missing)} (see workflow/config.yaml)")
    if unknown:
        raise ConfigError(f"unknown config keys under {where!r}: {', '.join(unknown)}; expected {sorted(names)}")
    out: dict[str, Any] = {}
    for f in wanted:
        v, kind = section[f.name], str(f.type)
        if kind == "bool" and isinstance(v, bool):
            out[f.name] = v
        elif kind == "int" and isinstance(v, int) and not isinstance(v, bool):
            out[f.name] = v
        elif kind in ("float", "float | None") and isinstance(v, (int, float)) and not isinstance(v, bool):
            out[f.name] = float(v)
        elif kind == "float | None" and v is None:
            out[f.name] = None
        else:
            want = {"bool": "true or false", "int": "an integer", "float": "a number",
                    "float | None": "a number or null"}.get(kind, kind)
            raise ConfigError(f"config key {where}.{f.name} must be {want}, got {v!r}")
    return out


def modes_from_config(robot_cfg: Mapping[str, Any]) -> dict[str, ModeParams]:
    """The handling modes of the config's ``robot`` section: ``{"careful": ..., "not_careful": ...}``.

    ``robot_cfg`` is the ``robot:`` mapping of ``workflow/config.yaml``; its
    ``modes.<name>`` holds every field of :class:`ModeParams` but ``name``
    (the key is the name). Raises :class:`ConfigError` naming the key when a
    mode or a field is missing, unknown or of the wrong type or range.
    """
    if not isinstance(robot_cfg, Mapping) or "modes" not in robot_cfg:
        raise ConfigError("config key 'robot.modes' is missing (see workflow/config.yaml)")
    modes = robot_cfg["modes"]
    if not isinstance(modes, Mapping):
        raise ConfigError("config key 'robot.modes' must be a mapping of mode names")
    missing = [n for n in MODE_NAMES if n not in modes]
    unknown = sorted(str(n) for n in modes if n not in MODE_NAMES)
    if missing or unknown:
        raise ConfigError(f"robot.modes must hold exactly {list(MODE_NAMES)}; missing {missing}, unknown {unknown}")
    out: dict[str, ModeParams] = {}
    for name in MODE_NAMES:
        where = f"robot.modes.{name}"
        values = section_values(ModeParams, modes[name], where, skip=("name",))
        try:
            out[name] = ModeParams(name=name, **values)
        except RobotModelError as exc:
            raise ConfigError(f"{where}: {exc.reason}") from None
    return out
