"""robot/calibration.py: the liquid proxy spills where water does."""

import math

from carefulness.robot.calibration import static_spill_tilt
from carefulness.robot.liquid import LiquidParams


def test_static_spill_tilt_is_near_water_at_90_percent():
    # Water at 90 % fill in this cup spills at atan(9.4 mm / 35 mm) ~ 15 deg held still.
    tilt = static_spill_tilt(LiquidParams(), step_deg=1.0, hold_s=0.2, max_deg=30.0)
    assert 12.0 <= tilt <= 20.0, tilt
    assert static_spill_tilt(LiquidParams(fill_fraction=0.0)) == math.inf  # an empty cup never spills
