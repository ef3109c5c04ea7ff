"""Features of a motion: whole-trial figures of a reach, and the cut statistics of its recording.

Definitions follow the aggregate figures of real handover captures (units SI):

* ``recording_length_s``: the cleaned recording, first to last sample [s];
* ``duration_s``: the main movement (the reach), onset to offset [s];
* ``peak_speed``: the reach's peak speed [m/s];
* ``first_speed``: speed at the recording's first sample [m/s];
* ``mean_speed``: the reach's path length over its duration [m/s];
* ``peak_deceleration``: the largest rate of fall of the speed during the
  reach [m/s^2] (its derivative by a quadratic Savitzky-Golay filter over 0.1 s);
* ``z_excursion``: the reach's vertical range, max z - min z [m] (capture frame, Z up);
* ``straight_reach``: the reach's straight-line length, |end - start| [m];
* ``path_chord``: path length over straight-line length (1 = straight);

and, per recording, the cut statistics: ``started_moving`` (speed over
0.05 m/s at the first sample), ``peak_early`` (the reach's peak speed in the
first 10 % of the recording), ``still_moving`` (speed over 0.05 m/s at the
last sample), ``moves_away`` (more than 2 cm from the stop point after the
stop), ``second_movement`` (over 0.1 m/s after the stop), ``fastest_late``
(the recording's fastest sample in its last 10 %). Numeric only; no I/O.
"""

from __future__ import annotations

import numpy as np

from scipy.signal import savgol_filter

from carefulness.kinematics import Segment, savgol_window

__all__ = ["CUT_STATISTICS", "TRIAL_FEATURES", "cut_statistics", "trial_features"]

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
        "z_excursion": float(seg.position[:, 2].max() - seg.position[:, 2].min()),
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
