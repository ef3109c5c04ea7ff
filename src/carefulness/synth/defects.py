"""What damages a synthetic file: dropouts, glitches, frozen samples, gaps, lost rows, truncation.

Job: the defects a real capture has (at random per file) and the hard cases a
reader must reject (explicit, by name in the file's ``hard`` cases:
``reject-long-gap``, ``reject-body-renamed``, ``reject-single-row``,
``reject-too-short``, ``reject-truncated``). Motion is made in
:mod:`carefulness.synth.motion`, bytes in :mod:`carefulness.synth.writers`;
the cohort decides which file gets which.

Units: positions in metres, frames at :data:`~carefulness.synth.motion.RATE_HZ`;
a mask is a boolean array over the file's frames, ``True`` where the body is
untracked (an empty field, or a missing row in the legacy ``t,x,y,z`` layout).
Every random number comes from the file's generator passed in, in a fixed order.
"""

from __future__ import annotations

import numpy as np

from carefulness.synth.motion import RATE_HZ, Sampled, Simulation, unit
from carefulness.synth.recording import jump_windows

MAX_GAP_S = 0.25  # the longest gap a reader may interpolate [s]; a rejected file's gap is far longer
LONG_GAP_FRAMES = 96  # reject-long-gap: 0.8 s untracked mid-reach
RENAMED_WRIST = "Rigid Body 1"  # reject-body-renamed: the wrist body left with Motive's default name


def damage_tracked(
    sim: Simulation, body: str, rng: np.random.Generator, *, legacy: bool, hard: tuple[str, ...] = (),
) -> tuple[np.ndarray, list[str]]:
    """Apply random dropouts / glitches / frozen runs (and a ``reject-long-gap``) to the tracked ``body``.

    Glitches and frozen runs change ``sim.bodies[body]`` (on a copy of its arrays);
    dropouts are returned as the untracked mask. Legacy files get defects more often.
    Returns ``(mask, applied)``, ``applied`` naming each defect with its frame index
    (``dropout@k+L``, ``glitch@k``, ``frozen@k+L``, ``gap@k+L``).
    """
    n = sim.t.size
    missing = np.zeros(n, dtype=bool)
    applied: list[str] = []
    pos, q = sim.bodies[body]
    pos, q = pos.copy(), q.copy()
    p_drop, p_glitch, p_frozen = (0.35, 0.2, 0.15) if not legacy else (0.45, 0.3, 0.35)
    if rng.random() < p_drop:
        for _ in range(int(rng.integers(1, 4))):
            L = int(rng.integers(2, 19))
            k = int(rng.integers(0, max(1, n - L)))
            if missing[max(0, k - 40): k + L + 40].any():
                continue
            missing[k: k + L] = True
            applied.append(f"dropout@{k}+{L}")
    if rng.random() < p_glitch:
        for _ in range(int(rng.integers(1, 3))):
            k = int(rng.integers(1, n - 1))
            if missing[k]:
                continue
            jump = unit(rng.normal(0, 1, 3)) * rng.uniform(0.1, 0.4)
            pos[k] += jump
            applied.append(f"glitch@{k}")
    if rng.random() < p_frozen and n > 60:
        L = int(rng.integers(6, 21))
        k = int(rng.integers(1, n - L - 1))
        pos[k + 1: k + 1 + L] = pos[k]
        q[k + 1: k + 1 + L] = q[k]
        applied.append(f"frozen@{k + 1}+{L}")
    if "reject-long-gap" in hard:
        k = int(round((sim.reach.onset_t + 0.2 * sim.reach.duration_s) * RATE_HZ)) - int(sim.frame[0])
        missing[k: k + LONG_GAP_FRAMES] = True
        applied.append(f"gap@{k}+{LONG_GAP_FRAMES}")
    sim.bodies[body] = (pos, q)
    return missing, applied


def brief_dropouts(
    bodies: tuple[str, ...], tracked: str, missing: np.ndarray, rng: np.random.Generator,
) -> dict[str, np.ndarray]:
    """Untracked mask of every exported body: ``missing`` for the tracked one; each other body
    (but the table) drops out once for 2 to 11 frames with probability 1/2."""
    n = missing.size
    lost = {b: (missing if b == tracked else np.zeros(n, bool)) for b in bodies}
    for b in bodies:
        if b != tracked and b != "table" and rng.random() < 0.5:  # the other body drops out too, briefly
            L = int(rng.integers(2, 12))
            k = int(rng.integers(0, n - L))
            lost[b] = lost[b].copy()
            lost[b][k: k + L] = True
    return lost


def export_names(bodies: tuple[str, ...], hard: tuple[str, ...] = ()) -> dict[str, str]:
    """The rigid-body name of each body in the export: its own, but ``reject-body-renamed``
    leaves the wrist as :data:`RENAMED_WRIST`."""
    names = {b: b for b in bodies}
    if "reject-body-renamed" in hard:
        names["wrist"] = RENAMED_WRIST
    return names


def cut_rows(rows: list[str], hard: tuple[str, ...] = (), short_rows: int = 15) -> list[str]:
    """The rows a legacy file keeps: the middle one (``reject-single-row``), the first
    ``short_rows`` (``reject-too-short``), or all."""
    if "reject-single-row" in hard:
        rows = rows[len(rows) // 2: len(rows) // 2 + 1]
    if "reject-too-short" in hard:
        rows = rows[:short_rows]
    return rows


def truncate(data: bytes, hard: tuple[str, ...] = ()) -> bytes:
    """``reject-truncated``: the first 2/5 of the bytes, cut mid-line (no trailing line end or comma),
    as an interrupted copy leaves it; otherwise ``data`` unchanged."""
    if "reject-truncated" in hard:
        cut = len(data) * 2 // 5
        data = data[:cut]
        while data[-1:] in (b"\n", b"\r", b","):
            data = data[:-1]
    return data



# ------------------------------------------------------- the realistic cohort

#: A damaged file (a person rejects it): a single-frame jump of this size [m] after this many frozen samples.
DAMAGE_JUMP_M = (0.14, 0.17)
DAMAGE_FROZEN = (55, 106)
#: Frozen runs in usable files are bridgeable: at most this many samples (0.17 s, under max_gap_s).
FROZEN_USABLE = (3, 20)
GLITCH_M = (0.05, 0.15)  # single-frame marker glitches in usable files [m]


def damage_realistic(
    sim: Sampled, body: str, rng: np.random.Generator, *, dropouts: bool, damaged: bool = False,
) -> tuple[np.ndarray, list[str]]:
    """The defects of the realistic cohort, on the tracked ``body`` (on a copy of its arrays).

    * ``dropouts`` (Motive, C3D): with probability 0.3, one or two runs of 2 to 18 untracked
      frames, returned as the untracked mask (the legacy layouts have none: the real
      ``t,x,y,z`` files have no untracked rows, and the tracked rows of ``frame,x,y,z`` are
      consecutive samples);
    * with probability 0.12 a frozen run of 3 to 20 samples while the point moves, then a jump
      back to the true position (bridgeable);
    * with probability 0.08 a single-frame glitch of 5 to 15 cm;
    * ``damaged``: instead of the above, 55 to 106 frozen samples ending in a 14 to 17 cm
      single-frame jump back (not bridgeable: the file is rejected).

    Returns ``(mask, applied)`` naming each defect with its sample index
    (``dropout@k+L``, ``frozen@k+L``, ``glitch@k``, ``damaged@k+L:<jump cm>``).
    """
    n = sim.t.size
    missing = np.zeros(n, dtype=bool)
    applied: list[str] = []
    pos, q = sim.bodies[body]
    pos, q = pos.copy(), q.copy()
    clean = sim.clean
    if damaged:
        wins = jump_windows(clean, *DAMAGE_JUMP_M, *DAMAGE_FROZEN)
        if not wins:
            raise RuntimeError("no window for a damaged file's frozen run and jump")
        k, L = wins[int(rng.integers(0, len(wins)))]
        pos[k: k + L] = pos[k - 1]
        q[k: k + L] = q[k - 1]
        jump = float(np.linalg.norm(pos[k + L] - pos[k - 1]))
        applied.append(f"damaged@{k}+{L}:{100 * jump:.1f}cm")
        sim.bodies[body] = (pos, q)
        return missing, applied
    if dropouts and rng.random() < 0.3:
        for _ in range(int(rng.integers(1, 3))):
            L = int(rng.integers(2, 19))
            k = int(rng.integers(3, max(4, n - L - 3)))
            if k + L >= n - 2 or missing[max(0, k - 30): k + L + 30].any():
                continue
            missing[k: k + L] = True
            applied.append(f"dropout@{k}+{L}")
    speed = np.linalg.norm(np.gradient(clean, axis=0), axis=1) * RATE_HZ
    if rng.random() < 0.12:
        L = int(rng.integers(FROZEN_USABLE[0], FROZEN_USABLE[1] + 1))
        cand = np.flatnonzero(speed[1: n - L - 1] > 0.1) + 1
        if cand.size:
            k = int(cand[int(rng.integers(0, cand.size))])
            if not missing[k - 1: k + L + 1].any():
                pos[k: k + L] = pos[k - 1]
                q[k: k + L] = q[k - 1]
                applied.append(f"frozen@{k}+{L}")
    if rng.random() < 0.08 and n > 4:
        k = int(rng.integers(2, n - 2))
        if not missing[k]:
            pos[k] += unit(rng.normal(0, 1, 3)) * rng.uniform(*GLITCH_M)
            applied.append(f"glitch@{k}")
    sim.bodies[body] = (pos, q)
    return missing, applied
