"""Test-wide settings: headless MuJoCo rendering (EGL) before any test imports mujoco; shared session fixtures."""

import os

import pytest

os.environ.setdefault("MUJOCO_GL", "egl")


@pytest.fixture(scope="session")
def tiny_folds(tmp_path_factory):
    """A tiny cohort (tests/_cohort.py) through ingest, kinematics, fold data and selection + models of the paper's
    fold and lopo-p03: shared by the models and replay tests (built once per test process)."""
    from _cohort import fit_folds

    return fit_folds(tmp_path_factory.mktemp("tiny_folds"))
