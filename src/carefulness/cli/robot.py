"""The simulated KUKA iiwa 14 on its own: a recorded demonstration of both handling modes."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from carefulness.cli.common import ConfigOpt, echo, load_config, simulation_only

__all__ = ["app"]

app = typer.Typer(no_args_is_help=True, help="The simulated KUKA iiwa 14 with a Robotiq 2F-85.")


@app.command("demo")
def demo(
    rrd: Annotated[Path, typer.Option("--rrd", help="The Rerun recording to write (.rrd).")],
    config: ConfigOpt = None,
) -> None:
    """One careful and one not-careful pick and place of a full cup, recorded for the Rerun viewer."""
    simulation_only()
    from carefulness.config import get
    from carefulness.progress import progress
    from carefulness.record import RobotTrack, record_robot_runs
    from carefulness.robot.modes import modes_from_config
    from carefulness.robot.pick_place import demo_runs, timing_from_config
    from carefulness.robot.trajectory import TaskParams

    robot_cfg = get(load_config(config, None), "robot")
    timing = timing_from_config(robot_cfg)
    with progress("robot demo", 1) as bar:
        results = demo_runs(modes_from_config(robot_cfg), TaskParams.from_config(robot_cfg),
                            **timing)
        bar.advance(", ".join(f"{name}: spilled {r.spilled_fraction:.2f}" for name, r in results.items()))
    record_robot_runs(rrd, {name: RobotTrack.from_track(r.track) for name, r in results.items()},
                      application_id="carefulness:robot_demo")
    echo(f"{rrd}")
