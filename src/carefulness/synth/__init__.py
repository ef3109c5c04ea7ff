"""The SYNTHETIC demo cohort: virtual participants' recordings in the lab's formats, byte for byte from a seed.

``generate(out_dir, seed=SEED)`` writes the whole cohort (the bundled ``logs/``
is ``generate("logs")``; the command line is ``carefulness synth``), calibrated
to aggregate figures of real handover captures; ``generate(out_dir, seed,
profile="easy")`` writes the easy cohort of earlier versions instead. Modules:

* :mod:`~carefulness.synth.cohort`: the virtual participants, the plan of files (format, cut
  class, rejects), the ground-truth table, ``participants.tsv`` and ``README.md``; ``generate``.
* :mod:`~carefulness.synth.recording`: one recording cut like the real ones: the underlying
  motion of a trial and where the logger cut it [m, s].
* :mod:`~carefulness.synth.calibration`: the real captures' figures measured on the cohort, with
  the bands they must land in (the generator's self-check).
* :mod:`~carefulness.synth.defects`: what damages a file (dropouts, glitches, frozen samples,
  damaged and tiny files, truncation, a renamed body).
* :mod:`~carefulness.synth.writers`: the bytes of Motive CSV, both legacy CSV layouts and C3D.
* :mod:`~carefulness.synth.motion`: shared primitives (seeded streams, moves, quaternions) and the
  easy profile's reach model; :mod:`~carefulness.synth.easy`: the easy profile's cohort.

The ground truth of every file without writing any is :func:`ground_truth`.
"""

from __future__ import annotations

from carefulness.synth.cohort import (
    EXPECTED_REJECTS,
    PARTICIPANTS,
    REJECTS,
    SEED,
    FileSpec,
    TrialTruth,
    generate,
    ground_truth,
    plan,
    write_file,
)

__all__ = [
    "EXPECTED_REJECTS",
    "PARTICIPANTS",
    "REJECTS",
    "SEED",
    "FileSpec",
    "TrialTruth",
    "generate",
    "ground_truth",
    "plan",
    "write_file",
]
