"""Message tier, issue 15: every string and array a node takes in has a bound, and a
refusal names the field and its bound without quoting a huge value.

Messages are built without an rclpy context. The references: the bounds documented in
the ``.msg`` comments (``validation.MAX_NAME_CHARS``, ``MAX_PARAMETERS``,
``MAX_FILM_SAMPLES``), and the plant's own messages (``conversions.description_msg``,
``conversions.film_shape_msg``), which must pass.
"""

import dataclasses
import math
from array import array
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from sail_core.params import SailParameters
from sail_core.refusals import Refused
from sail_msgs.msg import AppliedReflectivity, FilmShape, ReflectivityCommand, SailState
from sail_ros_common import conversions as cv
from sail_ros_common import validation

MAX_MESSAGE_CHARS = 300          # a refusal is a line of the log and of /diagnostics
HUGE = 10**6                     # elements or characters of a hostile field
MSG_DIR = Path(__file__).parents[2] / "sail_msgs" / "msg"


def description(**fields):
    msg = cv.description_msg(SailParameters(), "paper", False, "lockstep", 0.5, 0.0, "r1")
    for name, value in fields.items():
        setattr(msg, name, value)
    return msg


def refusal(check) -> Refused:
    with pytest.raises(Refused) as refused:
        check()
    assert len(str(refused.value)) <= MAX_MESSAGE_CHARS, str(refused.value)[:400]
    return refused.value


def test_the_plants_description_is_within_its_bounds():
    msg = description()
    assert len(msg.parameter_names) == len(dataclasses.fields(SailParameters))
    assert len(msg.parameter_names) <= validation.MAX_PARAMETERS
    assert validation.sail_description(msg) is None


@pytest.mark.parametrize("case, field, says", [
    # 1e6 copies of one real name: on main the dict they made kept the last value, and
    # the controller kept the whole message as its description.
    ("million_names", "parameter_names", "parameter_names has 1000000 elements: at most 256"),
    ("names_without_values", "parameter_values",
     "parameter_values has 26 elements: must have one per name of parameter_names (27)"),
    ("a_name_twice", "parameter_names", "parameter_names names film_radius_m twice"),
    ("a_huge_name", "parameter_names[0]",
     "parameter_names[0] has 1000000 characters: at most 255"),
    ("a_huge_model", "model", "model has 1000000 characters: at most 255"),
    ("a_huge_mode", "mode", "mode has 1000000 characters: at most 255"),
    ("a_huge_run_id", "plant_run_id", "plant_run_id has 1000000 characters: at most 255"),
    ("zero_period", "control_period_s", "control_period_s = 0.0 s: must be > 0 s"),
    ("nan_speed", "speed_factor", "speed_factor = nan: must be a finite number"),
])
def test_a_description_past_its_bounds_is_refused_naming_the_field(case, field, says):
    good = description()
    names, values = list(good.parameter_names), list(good.parameter_values)
    msg = {
        "million_names": lambda: description(parameter_names=["film_radius_m"] * HUGE,
                                             parameter_values=array("d", [40.0]) * HUGE),
        "names_without_values": lambda: description(parameter_values=values[:-1] + []),
        "a_name_twice": lambda: description(
            parameter_names=names[:-1] + ["film_radius_m"]),
        "a_huge_name": lambda: description(parameter_names=["x" * HUGE] + names[1:]),
        "a_huge_model": lambda: description(model="x" * HUGE),
        "a_huge_mode": lambda: description(mode="x" * HUGE),
        "a_huge_run_id": lambda: description(plant_run_id="x" * HUGE),
        "zero_period": lambda: description(control_period_s=0.0),
        "nan_speed": lambda: description(speed_factor=math.nan),
    }[case]()
    assert len(names) == 27, "the expected messages count SailParameters' 27 fields"
    refused = refusal(lambda: validation.sail_description(msg))
    assert refused.reason in ("length", "out_of_range", "not_finite")
    assert str(refused) == says
    assert str(refused).startswith(field)


@pytest.mark.parametrize("validator, make", [
    ("sail_state", SailState), ("reflectivity_command", ReflectivityCommand),
    ("applied_period", AppliedReflectivity), ("film_shape", FilmShape),
])
def test_a_huge_frame_id_is_refused_without_quoting_it(validator, make):
    """On main a 1 MB frame_id was quoted whole in the refusal, which the node logs and
    keeps as ``refused_last`` on every /diagnostics message it sends."""
    msg = make()
    msg.header.frame_id = "x" * HUGE
    args = (0, 0, 0) if validator in ("sail_state", "reflectivity_command") else ()
    refused = refusal(lambda: getattr(validation, validator)(msg, *args))
    assert refused.reason == "frame"
    assert str(refused).startswith("header.frame_id = a string of 1000000 characters: must "
                                   "be one of ")
    # A short wrong frame is still quoted: it helps the reader.
    msg.header.frame_id = "base_link"
    assert "'base_link'" in str(refusal(lambda: getattr(validation, validator)(msg, *args)))


def film(n: int = 401, **fields) -> FilmShape:
    """The plant's message of a film shape sampled at ``n`` radii, then ``fields`` set."""
    shape = SimpleNamespace(radius_m=np.linspace(5.0, 40.0, n), angle_rad=np.full(n, 1e-4),
                            deflection_m=np.linspace(0.0, 3e-3, n), edge_angle_rad=1e-4,
                            edge_deflection_m=3e-3)
    msg = cv.film_shape_msg(FilmShape.CAUSE_REFLECTIVITY, shape, 2.0, 40.0)
    for name, value in fields.items():
        setattr(msg, name, value)
    return msg


def test_the_plants_film_shape_is_within_its_bounds():
    assert validation.film_shape(film()) == 401
    assert validation.film_shape(film(validation.MAX_FILM_SAMPLES)) == validation.MAX_FILM_SAMPLES


@pytest.mark.parametrize("case, says", [
    ("million_samples", "radius_m has 1000000 elements: at most 10000"),
    ("short_angles", "deflection_angle_rad has 400 elements: must have 401"),
    ("long_offsets", "deflection_m has 402 elements: must have 401"),
    ("radii_not_increasing",
     "radius_m[1] = 5.0 m: must exceed radius_m[0] = 5.0 m (radii increase)"),
    ("nan_radius", "radius_m[3] = nan: must be a finite number"),
    ("nan_edge", "edge_angle_rad = nan: must be a finite number"),
])
def test_a_film_shape_past_its_bounds_is_refused_naming_the_field(case, says):
    msg = {
        "million_samples": lambda: film(radius_m=array("d", [1.0]) * HUGE),
        "short_angles": lambda: film(deflection_angle_rad=[0.0] * 400),
        "long_offsets": lambda: film(deflection_m=[0.0] * 402),
        "radii_not_increasing": lambda: film(radius_m=[5.0] * 401),
        "nan_radius": lambda: film(radius_m=[1.0, 2.0, 3.0, math.nan] + [5.0] * 397),
        "nan_edge": lambda: film(edge_angle_rad=math.nan),
    }[case]()
    assert str(refusal(lambda: validation.film_shape(msg))) == says


def test_every_bound_is_documented_in_its_message():
    """The bound a validator holds is the one the .msg comment states."""
    text = {name: (MSG_DIR / f"{name}.msg").read_text() for name in
            ("SailDescription", "FilmShape", "ReflectivityCommand", "AppliedReflectivity",
             "SailState")}
    assert f"at most {validation.MAX_PARAMETERS} entries" in text["SailDescription"]
    assert f"at most {validation.MAX_FILM_SAMPLES} samples" in text["FilmShape"]
    for name, msg in text.items():
        assert f"at most {validation.MAX_NAME_CHARS} characters" in msg, name
