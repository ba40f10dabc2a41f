"""Campaigns the Monte Carlo tests share (importable: this folder is on the pytest
pythonpath)."""

import math

from sail_controller.core.reorient_action import Strategy, Target
from sail_tools import montecarlo


def paper_flywheel_campaign(seed: int, max_turn_s: float) -> montecarlo.Campaign:
    """scenarios/closed_loop_paper_flywheel.yaml's campaign: 1 rad, the whole sector."""
    return montecarlo.Campaign(
        "paper", True, {"target_type": int(Target.TURN_ANGLE),
                        "strategy": int(Strategy.CLOSED_LOOP),
                        "target_turn_angle_rad": 1.0, "sector_angle_rad": math.pi},
        1.0, {}, 1e-3, 1e-5, seed=seed, max_turn_s=max_turn_s)
