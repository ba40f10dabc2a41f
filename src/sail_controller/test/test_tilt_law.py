"""The closed loop of the paper's with-flywheel model (sail_controller.core.tilt_law),
core tier, no plant: its model's fastest stop against the closed form at a constant
gain, and its gain and rate estimates against a synthetic triple integrator."""

import math

import pytest

from sail_controller.core import tilt_law
from sail_controller.core.tilt_law import HubTiltTurn
from sail_core.observation import initial_observation
from sail_core.params import SailParameters

PARAMS = SailParameters()
STOP_VS_CLOSED_FORM_REL = 1e-4
"""The law's flight of its stop (BRAKE_STEPS, LAND_STEPS, SWITCH_ITERATIONS) against the
closed form: measured 3e-5."""
GAIN_RAD_S3 = 1.36e-6
"""d2w/dt2 of the pi sector at normal incidence, rad/s^3 (the magnitude the paper's
model has: 0.2654 rad/s per rad of tilt times eq (7)'s 5.13e-6 rad/s^2)."""


def _law():
    start = initial_observation(PARAMS, "paper", has_flywheel=True)
    return HubTiltTurn(PARAMS, start, 0.5, math.pi, 1.0)


def test_the_laws_fastest_stop_is_the_closed_form_at_a_constant_gain(monkeypatch):
    law = _law()
    law.gain_rad_s3 = GAIN_RAD_S3
    monkeypatch.setattr(law, "cos3", lambda phi: 1.0)
    g, m, w = GAIN_RAD_S3, tilt_law.LANDING_MARGIN, 2.0e-3
    # Closed form from (w, 0): -g until the landing curve w = v^2 / (2 m g) (w + v^2/2g
    # keeps under -g, so v^2 = 2 g m w / (1 + m) there), then +m g to rest at w = 0.
    v_s = -math.sqrt(2.0 * g * m * w / (1.0 + m))
    t_a = -v_s / g
    w_s = w - 0.5 * g * t_a ** 2
    t_b = -v_s / (m * g)
    angle = (w * t_a - g * t_a ** 3 / 6.0) + (w_s * t_b + 0.5 * v_s * t_b ** 2
                                               + m * g * t_b ** 3 / 6.0)
    end, w_end = law.stop_angle_rad(w, 0.0, 0.0)
    assert end == pytest.approx(angle, rel=STOP_VS_CLOSED_FORM_REL)
    assert abs(w_end) < STOP_VS_CLOSED_FORM_REL * w        # at rest on w = 0
    # m = 1: the symmetric stop, w sqrt(w / g).
    monkeypatch.setattr(tilt_law, "LANDING_MARGIN", 1.0)
    assert law.stop_angle_rad(w, 0.0, 0.0)[0] == pytest.approx(w * math.sqrt(w / g),
                                                               rel=STOP_VS_CLOSED_FORM_REL)


def test_the_gain_and_the_rate_estimates_recover_a_triple_integrator():
    # w'' = G s with s = u cos^3, held over each 1 s period: the second differences of w
    # give G, and w and the last command give v = dw/dt (exact for such a w).
    law = _law()
    commands = [1.0, 1.0, 0.5, -1.0, -1.0, 0.0, 1.0]
    w, v, t = 0.0, 0.0, 0.0
    for s in commands:
        estimate = law._estimate(t, w)
        assert estimate == pytest.approx(v, abs=1e-15)
        law._history = (law._history + [(t, w, s)])[-2:]
        w, v, t = w + v + 0.5 * GAIN_RAD_S3 * s, v + GAIN_RAD_S3 * s, t + 1.0
    assert law._estimate(t, w) == pytest.approx(v, rel=1e-9)
    assert law.gain_rad_s3 == pytest.approx(GAIN_RAD_S3, rel=1e-9)


def test_the_law_is_refused_for_a_flywheel_that_does_not_cancel_the_spin():
    from sail_controller.core.laws import LawRequest
    from sail_controller.core.reorient_action import ErrorCode, GoalError, Strategy

    params = SailParameters(flywheel_momentum_ratio=0.9)
    start = initial_observation(params, "paper", has_flywheel=True)
    request = LawRequest(params, start, start.spin_axis, 0.5, None, math.pi, 1.0,
                         aim=Strategy.MINIMUM_TIME)
    with pytest.raises(GoalError) as refused:
        tilt_law.hub_tilt_turn(request)
    assert refused.value.code == ErrorCode.INVALID_GOAL
    assert "flywheel_momentum_ratio = 0.9" in str(refused.value)
