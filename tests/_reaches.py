"""Generated reach recordings shared by the kinematics tests: minimum-jerk motions with marker noise (no file I/O)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from carefulness.kinematics import KinematicsParams
from carefulness.trial import Trial, TrialId

RATE = 120.0

#: Values of workflow/config.yaml (checked against it in test_from_config).
PARAMS = KinematicsParams(
    target="final",
    rate_hz=120.0,
    glitch_jump_m=0.05,
    frozen_frames=6,
    savgol_window_s=0.1,
    savgol_order=3,
    onset_speed=0.05,
    offset_speed=0.03,
    min_duration_s=0.2,
    max_gap_s=0.25,
    min_reach_m=0.02,
)


# --------------------------------------------------------------------------
# generated recordings
# --------------------------------------------------------------------------


@dataclass(frozen=True)
class Reach:
    """A minimum-jerk straight-line movement by `delta` [m] from t0 [s] over T [s]."""

    t0: float
    T: float
    delta: tuple[float, float, float]

    def onset_offset(self, onset_speed: float, offset_speed: float) -> tuple[float, float]:
        """Analytic times [s] where the speed first reaches onset_speed and,
        after the peak, falls under offset_speed."""
        d = float(np.linalg.norm(self.delta))

        def tau(v: float) -> float:
            # speed = d/T * 30 tau^2 (1 - tau)^2  ->  tau (1 - tau) = sqrt(v T / (30 d))
            c = np.sqrt(v * self.T / (30.0 * d))
            return float((1.0 - np.sqrt(1.0 - 4.0 * c)) / 2.0)

        return self.t0 + tau(onset_speed) * self.T, self.t0 + (1.0 - tau(offset_speed)) * self.T


def min_jerk(t: np.ndarray, reaches: list[Reach], start=(0.1, 0.2, 1.0)) -> tuple[np.ndarray, np.ndarray]:
    """Analytic position [m] and velocity [m/s] of a sum of minimum-jerk reaches."""
    p = np.tile(np.asarray(start, float), (t.size, 1))
    v = np.zeros_like(p)
    for r in reaches:
        tau = np.clip((t - r.t0) / r.T, 0.0, 1.0)
        s = 10 * tau**3 - 15 * tau**4 + 6 * tau**5
        ds = (30 * tau**2 - 60 * tau**3 + 30 * tau**4) / r.T
        p += s[:, None] * np.asarray(r.delta)
        v += ds[:, None] * np.asarray(r.delta)
    return p, v


def make_trial(
    t: np.ndarray,
    position: np.ndarray,
    *,
    participant: str = "p01",
    condition: str = "full",
    trial: str = "1",
    rate_hz: float = RATE,
) -> Trial:
    return Trial(
        id=TrialId(participant, "red-cup", condition, trial),
        label={"full": "careful", "empty": "not_careful"}.get(condition),
        t=t,
        position=position,
        orientation=None,
        frame=np.arange(t.size),
        rate_hz=rate_hz,
        body="wrist",
        source_format="test",
        task="handover",
        synthetic=True,
    )


def recording(
    reaches: list[Reach], duration: float, *, noise: float = 2e-4, seed: int = 0, t_start: float = 0.0
) -> tuple[Trial, np.ndarray, np.ndarray]:
    """A trial at 120 Hz with Gaussian marker noise [m], and its analytic position and velocity."""
    n = int(round(duration * RATE))
    t = t_start + np.arange(n) / RATE
    p, v = min_jerk(t, reaches)
    noisy = p + np.random.default_rng(seed).normal(0.0, noise, p.shape)
    return make_trial(t, noisy), p, v


ONE = Reach(t0=1.5, T=1.0, delta=(0.4, 0.1, 0.05))


# --------------------------------------------------------------------------
# labelled 3-D motions of a virtual cohort (classifier tests)
# --------------------------------------------------------------------------


@dataclass(frozen=True)
class Motion:
    """One observed reach from its onset: times [s] since the recording's start, positions [m] (Z up), velocities
    [m/s], speeds [m/s], and the target point [m] it heads for."""

    t: np.ndarray
    position: np.ndarray
    velocity: np.ndarray
    speed: np.ndarray
    target: np.ndarray

    @property
    def x(self) -> np.ndarray:
        return np.linalg.norm(self.position - self.target, axis=1)

    @property
    def xdot(self) -> np.ndarray:
        d = self.position - self.target
        x = np.linalg.norm(d, axis=1)
        return np.einsum("ij,ij->i", d, self.velocity) / np.maximum(x, 1e-9)


def person_motion(rng: np.random.Generator, careful: bool, tempo: float, lift: float, *,
                  effect: float = 1.35, noise: float = 1e-4) -> Motion:
    """A minimum-jerk reach of a person with their own ``tempo`` (speed factor) and ``lift`` [m]: careful reaches
    last ``effect`` times longer and lift twice as high. Observed from 5 % to 95 % of the movement, 120 Hz."""
    T = (0.8 * (effect if careful else 1.0) / tempo) * float(np.exp(rng.normal(0.0, 0.04)))
    dz = lift * (2.0 if careful else 1.0) * float(np.exp(rng.normal(0.0, 0.05)))
    delta = (0.35 + rng.normal(0.0, 0.01), 0.05, dz)
    t0 = 0.15 + float(rng.uniform(0.0, 0.1))
    t = np.arange(int(round((t0 + 0.05 * T) * RATE)), int(round((t0 + 0.95 * T) * RATE))) / RATE
    p, v = min_jerk(t, [Reach(t0=t0, T=T, delta=delta)])
    p = p + rng.normal(0.0, noise, p.shape)
    end, _ = min_jerk(np.array([t0 + 2 * T]), [Reach(t0=t0, T=T, delta=delta)])
    return Motion(t=t, position=p, velocity=v, speed=np.linalg.norm(v, axis=1), target=end[0])
