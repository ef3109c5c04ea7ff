"""Features of a motion: whole-trial figures of a reach, and the cut statistics of its recording.

Definitions follow the aggregate figures of real handover captures (units SI):

* ``recording_length_s``: the cleaned recording, first to last sample [s];
* ``duration_s``: the main movement (the reach), onset to offset [s];
* ``peak_speed``: the reach's peak speed [m/s];
* ``first_speed``: speed at the recording's first sample [m/s];
* ``mean_speed``: the reach's path length over its duration [m/s];
* ``peak_deceleration``: the largest rate of fall of the speed during the
  reach [m/s^2] (its derivative by a quadratic Savitzky-Golay filter over 0.1 s);
* ``z_excursion``: the recording's vertical range, max z - min z [m] (capture frame, Z up);
* ``straight_reach``: the reach's straight-line length, |end - start| [m];
* ``path_chord``: path length over straight-line length (1 = straight);

and, per recording, the cut statistics: ``started_moving`` (speed over
0.05 m/s at the first sample), ``peak_early`` (the reach's peak speed in the
first 10 % of the recording), ``still_moving`` (speed over 0.05 m/s at the
last sample), ``moves_away`` (more than 2 cm from the stop point after the
stop), ``second_movement`` (over 0.1 m/s after the stop), ``fastest_late``
(the recording's fastest sample in its last 10 %).

Then, for classifiers that transfer to new people, the *causal prefix
features* of a 3-D motion (:func:`prefix_features`, and the same one step at a
time, :class:`PrefixAccumulator`): at each step, figures of the motion
observed so far only. Numeric only; no I/O.
"""

from __future__ import annotations

import numpy as np

from scipy.signal import savgol_filter

from carefulness.kinematics import Segment, savgol_window

__all__ = [
    "CUT_STATISTICS", "PREFIX_FEATURES", "TRIAL_FEATURES", "PrefixAccumulator", "cut_statistics", "prefix_features",
    "trial_features",
]

#: Whole-trial feature names (:func:`trial_features`), in table order.
TRIAL_FEATURES: tuple[str, ...] = (
    "recording_length_s", "duration_s", "peak_speed", "first_speed", "mean_speed",
    "peak_deceleration", "z_excursion", "straight_reach", "path_chord",
)
#: Cut statistic names (:func:`cut_statistics`), in table order.
CUT_STATISTICS: tuple[str, ...] = (
    "started_moving", "peak_early", "still_moving", "moves_away", "second_movement", "fastest_late",
)

MOVING_M_S = 0.05  # "moving" [m/s]
AWAY_M = 0.02  # "moves away again" [m]
SECOND_M_S = 0.1  # "a second movement" [m/s]


DECELERATION_WINDOW_S = 0.1  # Savitzky-Golay window of the speed's rate of change [s]


def _speed_rate(speed: np.ndarray, rate_hz: float) -> np.ndarray:
    """d(speed)/dt [m/s^2]: a quadratic Savitzky-Golay derivative over ``DECELERATION_WINDOW_S``."""
    w = savgol_window(DECELERATION_WINDOW_S, rate_hz, 2)
    if speed.size < w:
        return np.gradient(speed, 1.0 / rate_hz) if speed.size > 1 else np.zeros(1)
    return savgol_filter(speed, w, 2, deriv=1, delta=1.0 / rate_hz, mode="interp")


def trial_features(seg: Segment) -> dict[str, float]:
    """The whole-trial features of one reach (names in :data:`TRIAL_FEATURES`)."""
    steps = np.linalg.norm(np.diff(seg.position, axis=0), axis=1)
    path = float(steps.sum())
    chord = float(np.linalg.norm(seg.position[-1] - seg.position[0]))
    dspeed = _speed_rate(seg.speed, seg.rate_hz)
    return {
        "recording_length_s": float(seg.recording_duration_s),
        "duration_s": float(seg.duration_s),
        "peak_speed": float(seg.speed.max()),
        "first_speed": float(seg.first_speed),
        "mean_speed": path / seg.duration_s if seg.duration_s > 0 else 0.0,
        "peak_deceleration": float(max(0.0, -float(dspeed.min()))),
        "z_excursion": float(seg.recording_z_range),
        "straight_reach": chord,
        "path_chord": path / chord if chord > 1e-9 else 1.0,
    }


def cut_statistics(seg: Segment) -> dict[str, bool]:
    """How the recording is cut around the reach (names in :data:`CUT_STATISTICS`)."""
    return {
        "started_moving": bool(seg.first_speed > MOVING_M_S),
        "peak_early": bool(seg.peak_time_frac < 0.1),
        "still_moving": bool(seg.last_speed > MOVING_M_S),
        "moves_away": bool(seg.after_stop_excursion > AWAY_M),
        "second_movement": bool(seg.after_stop_peak_speed > SECOND_M_S),
        "fastest_late": bool(seg.fastest_time_frac >= 0.9),
    }


# --------------------------------------------------------------------------
# causal prefix features of a motion in 3-D
# --------------------------------------------------------------------------

#: Columns of :func:`prefix_features` (natural logs of the positive figures:
#: people differ by factors, not by amounts).
PREFIX_FEATURES: tuple[str, ...] = (
    "log_elapsed", "log_first_speed", "log_peak_speed", "log_mean_speed", "log_peak_deceleration",
    "log_z_range", "log_travel", "speed",
)
_FLOOR = {"elapsed": 1e-2, "speed": 1e-3, "deceleration": 1e-2, "length": 1e-3}
#: Lag of the speed difference behind the peak deceleration [s].
DECELERATION_LAG_S = 0.05


def prefix_features(t: np.ndarray, position: np.ndarray, speed: np.ndarray, rate_hz: float) -> np.ndarray:
    """Features of the motion observed up to each step, (T, len(PREFIX_FEATURES)); row k uses steps 0..k only.

    Inputs are one trial's causal stream from its onset (times [s] since the
    recording's first sample, positions [m], speeds [m/s], capture frame, Z up).
    Columns: the time elapsed since the recording's start [s]; the speed at
    the first step; the peak and mean speed so far [m/s]; the peak
    deceleration so far, the largest fall of the speed over
    ``DECELERATION_LAG_S`` [m/s^2]; the vertical range so far [m]; the path
    travelled so far [m] (all as natural logs, floored); and the current speed
    [m/s].
    """
    t = np.asarray(t, float)
    position = np.asarray(position, float)
    speed = np.asarray(speed, float)
    n = t.size
    if n == 0:
        return np.zeros((0, len(PREFIX_FEATURES)))
    lag = max(1, int(round(DECELERATION_LAG_S * rate_hz)))
    drop = np.zeros(n)
    if n > lag:
        drop[lag:] = (speed[:-lag] - speed[lag:]) / (lag / rate_hz)
    steps = np.zeros(n)
    steps[1:] = np.linalg.norm(np.diff(position, axis=0), axis=1)
    z = position[:, 2]
    return np.column_stack([
        np.log(np.maximum(t, _FLOOR["elapsed"])),
        np.full(n, np.log(max(speed[0], _FLOOR["speed"]))),
        np.log(np.maximum(np.maximum.accumulate(speed), _FLOOR["speed"])),
        np.log(np.maximum(np.cumsum(speed) / np.arange(1, n + 1), _FLOOR["speed"])),
        np.log(np.maximum(np.maximum.accumulate(drop), _FLOOR["deceleration"])),
        np.log(np.maximum(np.maximum.accumulate(z) - np.minimum.accumulate(z), _FLOOR["length"])),
        np.log(np.maximum(np.cumsum(steps), _FLOOR["length"])),
        speed,
    ])


class PrefixAccumulator:
    """:func:`prefix_features` one step at a time (the streaming face; same numbers as the batch).

    Args:
        rate_hz: the stream's rate [Hz] (for the deceleration lag).
    """

    def __init__(self, rate_hz: float) -> None:
        self.rate_hz = float(rate_hz)
        self.lag = max(1, int(round(DECELERATION_LAG_S * rate_hz)))
        self.reset()

    def reset(self) -> None:
        """Before the first step."""
        self.n = 0
        self._speeds: list[float] = []
        self._first = 0.0
        self._peak = 0.0
        self._sum = 0.0
        self._drop = 0.0
        self._zmin = np.inf
        self._zmax = -np.inf
        self._travel = 0.0
        self._last: np.ndarray | None = None

    def step(self, t: float, position: np.ndarray, speed: float) -> np.ndarray:
        """Add one step (time [s] since the recording's start, position [m], speed [m/s]); return its feature row."""
        if self.n == 0:
            self._first = speed
            self._peak = speed
        self._peak = max(self._peak, speed)
        self._sum += speed
        self._speeds.append(speed)
        if self.n >= self.lag:
            self._drop = max(self._drop, (self._speeds[-1 - self.lag] - speed) / (self.lag / self.rate_hz))
        z = float(position[2])
        self._zmin, self._zmax = min(self._zmin, z), max(self._zmax, z)
        if self._last is not None:
            self._travel += float(np.linalg.norm(position - self._last))
        self._last = np.array(position, float)
        self.n += 1
        return np.array([
            np.log(max(t, _FLOOR["elapsed"])),
            np.log(max(self._first, _FLOOR["speed"])),
            np.log(max(self._peak, _FLOOR["speed"])),
            np.log(max(self._sum / self.n, _FLOOR["speed"])),
            np.log(max(self._drop, _FLOOR["deceleration"])),
            np.log(max(self._zmax - self._zmin, _FLOOR["length"])),
            np.log(max(self._travel, _FLOOR["length"])),
            speed,
        ])
