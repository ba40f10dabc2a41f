"""The film between the decided pattern and the held one (sail_dynamics.core.film_actuator):
a latency of L periods and a two-state film. References: the decided patterns themselves
(held L periods later, exactly) and the film's own two levels."""

import math

import pytest

from sail_core.pattern import ReflectivityPattern
from sail_dynamics.core.film_actuator import FilmActuator, two_state

SAFE = ReflectivityPattern.uniform(0.8)


def sector(center_rad, inside=0.1, outside=0.8):
    return ReflectivityPattern(center_rad, math.pi, inside, outside)


def test_without_latency_or_levels_the_film_holds_what_was_decided():
    film = FilmActuator(SAFE, 0.8, 0.1)
    for k in range(5):
        assert film.hold(sector(0.1 * k), "/c") == (sector(0.1 * k), "/c")


@pytest.mark.parametrize("latency", [1, 3])
def test_a_decided_pattern_is_held_latency_periods_later_the_safe_film_before(latency):
    film = FilmActuator(SAFE, 0.8, 0.1, latency_periods=latency)
    held = [film.hold(sector(0.1 * k), "/c") for k in range(8)]
    assert held[:latency] == [(SAFE, "")] * latency
    assert held[latency:] == [(sector(0.1 * k), "/c") for k in range(8 - latency)]


def test_a_two_state_film_reflects_its_own_levels_whatever_the_command_says():
    # The controller's model: 0.8/0.1; the film: 0.83/0.12 (midpoint 0.475).
    film = FilmActuator(SAFE, 0.83, 0.12, levels="two_state")
    assert film.hold(sector(1.0), "/c") == (sector(1.0, 0.12, 0.83), "/c")
    assert film.hold(SAFE, "")[0] == ReflectivityPattern.uniform(0.83)
    # The midpoint itself is unswitched; just below it, switched.
    assert two_state(sector(0.0, 0.475, 0.4749), 0.83, 0.12) == sector(0.0, 0.83, 0.12)


def test_latency_and_levels_together_delay_then_map():
    film = FilmActuator(SAFE, 0.83, 0.12, latency_periods=1, levels="two_state")
    assert film.hold(sector(0.5), "/c") == (ReflectivityPattern.uniform(0.83), "")
    assert film.hold(SAFE, "") == (sector(0.5, 0.12, 0.83), "/c")


@pytest.mark.parametrize("kwargs, named", [
    ({"latency_periods": -1}, "latency_periods = -1"),
    ({"latency_periods": 1.5}, "latency_periods = 1.5"),
    ({"latency_periods": True}, "latency_periods = True"),
    ({"levels": "twostate"}, "levels = 'twostate': must be one of commanded, two_state"),
])
def test_bad_settings_are_refused_by_name(kwargs, named):
    with pytest.raises(ValueError, match=named.replace("(", r"\(")):
        FilmActuator(SAFE, 0.8, 0.1, **kwargs)


def test_a_two_state_film_needs_two_levels():
    with pytest.raises(ValueError, match="reflectivity_low = 0.8 must lie below"):
        FilmActuator(SAFE, 0.8, 0.8, levels="two_state")
