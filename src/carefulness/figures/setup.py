"""Fig. 7: the simulated pick-and-place setup, rendered offscreen by MuJoCo."""

from __future__ import annotations

from pathlib import Path

from carefulness.figures.style import pyplot, save

__all__ = ["render_setup"]


def render_setup(stem: str | Path, width: int = 640, height: int = 480) -> None:
    """Fig. 7: an offscreen MuJoCo rendering of the simulated pick-and-place setup (full cup).

    Uses ``MUJOCO_GL`` (default ``egl``; ``osmesa`` where there is no EGL).
    """
    import os

    os.environ.setdefault("MUJOCO_GL", "egl")
    import mujoco

    from carefulness.robot.liquid import LiquidParams
    from carefulness.robot.scene import build_scene

    scene = build_scene(liquid=LiquidParams(fill_fraction=0.9))
    m = scene.model
    d = mujoco.MjData(m)
    scene.reset(d)
    mujoco.mj_forward(m, d)
    renderer = mujoco.Renderer(m, height, width)
    cam = mujoco.MjvCamera()
    cam.lookat[:] = [0.6, 0.05, 0.45]
    cam.distance, cam.azimuth, cam.elevation = 1.9, 215.0, -25.0
    renderer.update_scene(d, cam)
    img = renderer.render()
    renderer.close()
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(width / 150, height / 150))
    ax.imshow(img)
    ax.axis("off")
    ax.set_title("Fig. 7: the simulated setup: iiwa 14 + Robotiq 2F-85, cup on the table, place spot on the shelf",
                 fontsize=7)
    save(fig, stem, formats=("png",))


