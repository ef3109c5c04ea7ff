"""The simulated KUKA iiwa 14 on its own: a recorded demonstration of both handling modes."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from carefulness.cli.common import ConfigOpt, echo, load_config

__all__ = ["app"]

app = typer.Typer(no_args_is_help=True, help="The simulated KUKA iiwa 14 with a Robotiq 2F-85.")


@app.command("demo")
def demo(
    rrd: Annotated[Path, typer.Option("--rrd", help="The Rerun recording to write (.rrd).")],
    config: ConfigOpt = None,
) -> None:
    """One careful and one not-careful pick and place of a full cup, recorded for the Rerun viewer."""
    from carefulness.config import get
    from carefulness.progress import progress
    from carefulness.record import record_robot_runs, robot_track
    from carefulness.robot.modes import modes_from_config
    from carefulness.robot.pick_place import FILL_LEVELS, simulate_pick_place
    from carefulness.robot.trajectory import TaskParams

    robot_cfg = get(load_config(config, None), "robot")
    modes = modes_from_config(robot_cfg)
    task = TaskParams.from_config(robot_cfg)
    runs = {}
    with progress("robot demo", 2) as bar:
        for name in ("careful", "not_careful"):
            res = simulate_pick_place(modes[name], FILL_LEVELS["full"], task_params=task, record_every=20)
            runs[name] = robot_track(res.track)
            bar.advance(f"{name}: spilled {res.spilled_fraction:.2f}")
    record_robot_runs(rrd, runs, application_id="carefulness:robot_demo")
    echo(f"{rrd}")
