"""Classifier inputs from generated reaches (tests/_reaches.py): a virtual cohort of TrialInputs and SEDS models.

People differ (their tempo and lift) more than the conditions do, as in real captures; within a person careful
(full cup) reaches are slower and lifted higher. No file I/O.
"""

from __future__ import annotations

import numpy as np

from _reaches import Motion, person_motion
from carefulness.ds import SEDS
from carefulness.pipeline.classify import TrialInput
from carefulness.trial import LABELS

NC, C = LABELS
DT = 1.0 / 120.0


def trial_input(m: Motion, participant: str, label: str | None, trial: str, *, obj: str = "red-cup",
                step0: int = 0) -> TrialInput:
    condition = {C: "full", NC: "empty", None: "half"}[label]
    return TrialInput(key=(participant, obj, condition, trial), label=label, task="handover", t=m.t, x=m.x,
                      xdot=m.xdot, position=m.position, speed=m.speed, step0=step0)


def cohort(people: dict[str, tuple[float, float]], n_per_label: int, seed: int, *,
           effect: float = 1.35) -> list[TrialInput]:
    """``people``: participant -> (tempo, lift [m]). ``n_per_label`` trials of each label per participant."""
    rng = np.random.default_rng(seed)
    out = []
    for p, (tempo, lift) in sorted(people.items()):
        for i in range(n_per_label):
            for label in LABELS:
                m = person_motion(rng, label == C, tempo, lift, effect=effect)
                out.append(trial_input(m, p, label, f"{label[0]}{i}"))
    return out


def fit_models(trials: list[TrialInput], n_components: int = 2, seed: int = 0, every: int = 4) -> list[SEDS]:
    """One SEDS model per label (LABELS order) on every ``every``-th (x, xdot) sample of the labelled trials."""
    models = []
    for label in LABELS:
        xs = np.concatenate([t.x[::every] for t in trials if t.label == label])
        xds = np.concatenate([t.xdot[::every] for t in trials if t.label == label])
        models.append(SEDS(n_components=n_components, random_state=seed).fit(xs[:, None], xds[:, None]))
    return models
