"""The hub-tilt law (sail_controller.core.tilt_law) on sails that are not its model: the
Monte Carlo cases of ``scenarios/closed_loop_paper_flywheel.yaml`` (1 rad) that it could
not fly before. Reference numbers: the dispersions of the cases themselves (the rate
scale k is the controller's I_sail over the case's), the campaign's success rule (twice
the tolerances), and the times measured on this branch (the nominal sail arrives in
456 s)."""

import math

import pytest
from campaigns import paper_flywheel_campaign

from sail_core.params import SailParameters
from sail_tools import montecarlo

RATE_SCALE_REL = 1e-3
"""The law's k against the case's I_sail ratio: measured within 1e-4 on seed 1's cases."""
TIME_REL = 0.05
"""A dispersed case's time against the nominal's 456 s: the dispersed sails of seed 1
arrive in 442-536 s."""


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
    row, law, d = _flown(monkeypatch, paper_flywheel_campaign(0, 1500.0), 0, latency_periods=0)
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
    row, law, d = _flown(monkeypatch, paper_flywheel_campaign(1, 1500.0), index)
    assert row["success"], row
    assert row["time_s"] == pytest.approx(456.0, rel=TIME_REL)
    truth = SailParameters().sail_inertia_kg_m2 / d["sail_inertia_kg_m2"]
    assert law.rate_scale == pytest.approx(truth, rel=RATE_SCALE_REL)


@pytest.mark.parametrize("index, late", [(3, 1), (29, 3)])
def test_a_late_film_is_found_and_the_law_decides_ahead_of_it(monkeypatch, index, late):
    """Seed 1's case 3 (1 period late, I_sail 7.3 % under the model) still failed with
    the rate scale alone: the brake that its law commanded began a period late, the sail
    rested 1.07e-3 rad past the target (the law's tolerance 1e-3) and was not done at
    3000 s; case 29 (3 periods late) rested 0.091 rad past before either. The law now
    finds the latency from w's second differences and decides from the state that its
    command will start from: both arrive (measured 459 s and 454 s)."""
    row, law, d = _flown(monkeypatch, paper_flywheel_campaign(1, 1500.0), index)
    assert d["latency_periods"] == late
    assert row["success"], row
    assert row["time_s"] == pytest.approx(456.0, rel=TIME_REL)
    assert law.latency_periods == late


def test_the_papers_model_has_no_way_back_past_the_target():
    """Why the law has no second segment about the reversed axis: on the paper's
    with-flywheel model a hub tilt theta1 < 0 does not turn the sail back. The sail
    angle vartheta only grows (omega_sail = L_sail / I_sail >= 0, eq 25), and at
    theta1 < 0 the attitude J (38) reads it mirrored (eq 31's ON flipped): the turn
    about -y_N reads -vartheta, and more of it as vartheta grows (measured to 4e-7)."""
    from sail_controller.core.tilt_law import HubTiltTurn
    from sail_dynamics.core.models import make_plant
    from sail_dynamics.core.paper_models import PaperFlywheelState
    from sail_tools.closed_loop import starting_observation

    params = SailParameters()
    plant = make_plant("paper", params, True)
    law = HubTiltTurn(params, starting_observation(plant), 1.0, math.pi, 1.0)

    def turned(tilt_rad, sail_angle_rad):
        state = PaperFlywheelState(0.0, tilt_rad, 0.0, sail_angle_rad,
                                   params.spin_rate_rad_s, 0.0)
        obs = plant.observe(state, 0.0, plant.film_shape(state, law.patterns[0])[1])
        return law.progress_rad(obs.spin_axis)

    assert turned(1e-3, 1.02) == pytest.approx(1.02, abs=1e-6)
    assert turned(-1e-3, 1.02) == pytest.approx(-1.02, abs=1e-6)     # the mirror
    assert turned(-1e-3, 1.05) == pytest.approx(-1.05, abs=1e-6)     # and on away
