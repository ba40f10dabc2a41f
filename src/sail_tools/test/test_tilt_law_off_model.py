"""The hub-tilt law (sail_controller.core.tilt_law) on sails that are not its model: the
Monte Carlo cases of ``scenarios/closed_loop_paper_flywheel.yaml`` (1 rad) that it could
not fly before. Reference numbers: the dispersions of the cases themselves (the rate
scale k is the controller's I_sail over the case's), the campaign's success rule (twice
the tolerances), and the times measured on this branch (the nominal sail arrives in
456 s)."""

import math

import pytest

from sail_controller.core.reorient_action import Strategy, Target
from sail_core.params import SailParameters
from sail_tools import montecarlo

RATE_SCALE_REL = 1e-3
"""The law's k against the case's I_sail ratio: measured within 1e-4 on seed 1's cases."""
TIME_REL = 0.05
"""A dispersed case's time against the nominal's 456 s: the dispersed sails of seed 1
arrive in 442-536 s."""


def _campaign(seed: int, max_turn_s: float) -> montecarlo.Campaign:
    return montecarlo.Campaign(
        "paper", True, {"target_type": int(Target.TURN_ANGLE),
                        "strategy": int(Strategy.CLOSED_LOOP),
                        "target_turn_angle_rad": 1.0, "sector_angle_rad": math.pi},
        1.0, {}, 1e-3, 1e-5, seed=seed, max_turn_s=max_turn_s)


def _flown(monkeypatch, campaign, index, **dispersions):
    """Case ``index`` flown with ``dispersions`` replaced; (its row, the law)."""
    import sail_controller.core.tilt_law as tilt

    laws = []
    init = tilt.HubTiltTurn.__init__

    def recorded(law, *args, **kwargs):
        init(law, *args, **kwargs)
        laws.append(law)

    monkeypatch.setattr(tilt.HubTiltTurn, "__init__", recorded)
    d = {**montecarlo.dispersed_case(campaign, index), **dispersions}
    return montecarlo.run_case(campaign, index, d), laws[-1], d


def test_a_lighter_sail_turns_at_its_own_rate_and_arrives(monkeypatch):
    """Case 0 of seed 0 without its latency (I_sail 4.6 % under the controller's): the
    law took the sail's rate for |H_total| / I_sail of the model, braked late, passed
    the target by 0.0214 rad and rested there, not done at 1500 s. The law now measures
    the scale k of the sail's turn to its rate w and flies its stop with it: it arrives
    near the nominal's 456 s (measured 453 s), k within RATE_SCALE_REL of the truth."""
    row, law, d = _flown(monkeypatch, _campaign(0, 1500.0), 0, latency_periods=0)
    assert row["success"], row
    assert row["time_s"] == pytest.approx(456.0, rel=TIME_REL)
    truth = SailParameters().sail_inertia_kg_m2 / d["sail_inertia_kg_m2"]
    assert truth == pytest.approx(1.0483, abs=1e-4)                   # 4.6 % lighter
    assert law.rate_scale == pytest.approx(truth, rel=RATE_SCALE_REL)


@pytest.mark.parametrize("index", [42, 75])
def test_the_lightest_sails_of_a_campaign_arrive(monkeypatch, index):
    """Seed 1's cases 42 (I_sail 10.0 % under the model, 2 periods late) and 75 (9.4 %,
    1 period late) rested 0.046 and 2.06 rad from the target at 3000 s: they arrive now
    (measured 447 s and 442 s), k within RATE_SCALE_REL of the truth (1.111, 1.104)."""
    row, law, d = _flown(monkeypatch, _campaign(1, 1500.0), index)
    assert row["success"], row
    assert row["time_s"] == pytest.approx(456.0, rel=TIME_REL)
    truth = SailParameters().sail_inertia_kg_m2 / d["sail_inertia_kg_m2"]
    assert law.rate_scale == pytest.approx(truth, rel=RATE_SCALE_REL)
