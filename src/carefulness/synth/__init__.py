"""The SYNTHETIC demo cohort: virtual participants' recordings in the lab's formats, byte for byte from a seed.

``generate(out_dir, seed=SEED)`` writes the whole cohort (the bundled ``logs/``
is ``generate("logs")``; the command line is ``carefulness synth``). Modules:

* :mod:`~carefulness.synth.cohort`: the virtual participants, the plan of files, hard cases,
  expected rejects, the ground-truth table, ``participants.tsv`` and ``README.md``; ``generate``.
* :mod:`~carefulness.synth.motion`: the reach model and the simulation of one trial [m, s].
* :mod:`~carefulness.synth.defects`: what damages a file (dropouts, glitches, frozen samples, gaps,
  lost rows, truncation).
* :mod:`~carefulness.synth.writers`: the bytes of Motive CSV, legacy CSV and C3D files.

``carefulness.synth.cohort`` is the module; the ground truth of every file
without writing any is :func:`ground_truth`.
"""

from __future__ import annotations

from carefulness.synth.easy import (
    EXPECTED_REJECTS,
    HARD_CASES,
    PARTICIPANTS,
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
    "HARD_CASES",
    "PARTICIPANTS",
    "SEED",
    "FileSpec",
    "TrialTruth",
    "generate",
    "ground_truth",
    "plan",
    "write_file",
]
