"""Numbers of the other type in a node's parameters: an integer where a float is meant
(``film_radius_m: 40``) and a whole float where an integer is, taken as the number they
say at declaration (parameter files, ``-p``) and when set at run time. rclpy alone
refuses both ("expecting type 'DOUBLE'"), which killed the plant at start-up.

A plain rclpy node in its own context, no graph."""

import pytest
import rclpy
from rclpy.exceptions import InvalidParameterTypeException, InvalidParameterValueException
from rclpy.parameter import Parameter

from sail_core.params import ParameterError
from sail_ros_common.parameters import declare_node_parameters, declare_sail_parameters

SPECS = [("timeout_s", 0.5, "a float", (0.0, 10.0)), ("every", 10, "an int", (1, 100)),
         ("flag", False, "a bool", None)]


@pytest.fixture
def node_with():
    contexts, nodes = [], []

    def make(**overrides):
        context = rclpy.Context()
        rclpy.init(context=context)
        node = rclpy.create_node("types", context=context, parameter_overrides=[
            Parameter(k, value=v) for k, v in overrides.items()])
        contexts.append(context)
        nodes.append(node)
        return node

    yield make
    for node, context in zip(nodes, contexts):
        node.destroy_node()
        rclpy.shutdown(context=context)


def test_an_integer_is_the_float_it_says_in_the_sail_parameters(node_with):
    node = node_with(film_radius_m=40, panel_count=36.0)
    params = declare_sail_parameters(node)
    assert params.film_radius_m == 40.0 and isinstance(params.film_radius_m, float)
    assert params.panel_count == 36 and isinstance(params.panel_count, int)
    # The parameter service says what the node uses: a double, 40.0.
    assert node.get_parameter("film_radius_m").type_ == Parameter.Type.DOUBLE


def test_node_parameters_take_numbers_of_the_other_type_and_check_the_range(node_with):
    values = declare_node_parameters(node_with(timeout_s=3, every=20.0), SPECS)
    assert values == {"timeout_s": 3.0, "every": 20, "flag": False}
    assert isinstance(values["timeout_s"], float) and isinstance(values["every"], int)
    # The range holds for the number it became (rclpy's descriptor range says so first).
    with pytest.raises((ParameterError, InvalidParameterValueException), match="timeout_s"):
        declare_node_parameters(node_with(timeout_s=11), SPECS)


@pytest.mark.parametrize("override", [{"every": 2.5}, {"flag": 1}, {"timeout_s": "3"}])
def test_what_is_not_the_same_number_is_still_refused(node_with, override):
    """A fractional float for an integer, 1 for a flag, text for a number."""
    with pytest.raises(InvalidParameterTypeException):
        declare_node_parameters(node_with(**override), SPECS)


def test_a_run_time_set_takes_an_integer_for_a_float(node_with):
    node = node_with()
    applied = []
    declare_node_parameters(node, SPECS, settable=("timeout_s",), on_set=applied.append)
    result, = node.set_parameters([Parameter("timeout_s", value=2)])
    assert result.successful, result.reason
    assert applied == [{"timeout_s": 2.0}] and node.get_parameter("timeout_s").value == 2.0
    result, = node.set_parameters([Parameter("timeout_s", value=20)])
    assert not result.successful and "timeout_s" in result.reason    # the range still holds
