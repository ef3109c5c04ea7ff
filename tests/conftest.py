"""Test-wide settings: headless MuJoCo rendering (EGL) before any test imports mujoco."""

import os

os.environ.setdefault("MUJOCO_GL", "egl")
