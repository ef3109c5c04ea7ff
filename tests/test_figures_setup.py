"""Tests of carefulness.figures.setup: Fig. 7 rendered offscreen by MuJoCo."""

from __future__ import annotations

from carefulness.figures.setup import render_setup


def test_fig7_renders_offscreen(tmp_path):
    """Fig. 7 is a real offscreen MuJoCo rendering (EGL): not blank, same pixels twice."""
    import matplotlib.image as mpimg
    import numpy as np

    render_setup(tmp_path / "a")
    render_setup(tmp_path / "b")
    img = mpimg.imread(tmp_path / "a.png")
    assert img.ndim == 3 and img.shape[0] > 200
    assert float(np.std(img[..., :3])) > 0.05  # a scene, not a blank frame
    assert (tmp_path / "a.png").read_bytes() == (tmp_path / "b.png").read_bytes()

