"""Property tests of the input validators (sail_ros_common.validation, the parameter
checks and the checkpoint reader): at least 1000 generated inputs each, hostile ones
mixed with good ones.

The property, for every input: the validator either returns values that an
independent oracle (plain math below) finds valid, or raises its documented refusal
with a reason and a message; it never crashes with anything else, and never lets an
invalid value through. Each test counts its examples and asserts all 1000 ran.
Examples are derandomised, so CI is reproducible.
"""

import json
import math

import pytest
from builtin_interfaces.msg import Time
from geometry_msgs.msg import Quaternion, Vector3
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from sensor_msgs.msg import Imu

from sail_core.params import ParameterError, SailParameters
from sail_core.refusals import REASONS, Refused
from sail_msgs.msg import AppliedReflectivity, EnergyReport, ReflectivityCommand, SailState
from sail_ros_common import checkpoint, validation
from sail_ros_common.parameters import check_node_parameter

EXAMPLES = 1000
PROPERTY = settings(max_examples=EXAMPLES, deadline=None, derandomize=True, database=None,
                    suppress_health_check=list(HealthCheck))
NS = 1_000_000_000
TWO_PI = 2.0 * math.pi
SPECIAL = [math.nan, math.inf, -math.inf, 0.0, -0.0, 1e308, -1e308, 5e-324, 1.0, -1.0]


NOW_S = 500          # the receiver's simulated time in the stamp tests, s


def stamp():
    """Mostly near NOW_S; otherwise anything a wire message can carry (int32 seconds,
    uint32 nanoseconds)."""
    now = st.just(Time(sec=NOW_S, nanosec=0))
    near = st.builds(Time, sec=st.integers(NOW_S - 3, NOW_S + 3),
                     nanosec=st.one_of(st.just(0), st.integers(0, NS - 1)))
    wild = st.builds(Time, sec=st.integers(-2**31, 2**31 - 1),
                     nanosec=st.one_of(st.integers(0, NS - 1), st.integers(0, 2**32 - 1)))
    return st.one_of(now, now, now, now, near, wild)


def frame_id(good):
    """Mostly the right frame; otherwise a wrong one or any text."""
    return st.one_of(*[st.just(good)] * 6,
                     st.sampled_from(["despun", "body", "inertial", "", "Despun"]),
                     st.text(max_size=6))


def number(lo=-10.0, hi=10.0):
    """Mostly plausible values (some outside the allowed range), and every hostile
    kind of float."""
    return st.one_of(*[st.floats(lo, hi)] * 12, st.sampled_from(SPECIAL),
                     st.floats(allow_nan=True, allow_infinity=True))


def counted(test):
    """Run the @given ``test`` (it appends True for an accepted input, False for a
    refused one) and assert it saw EXAMPLES inputs, both kinds among them."""
    seen = []

    def run():
        seen.clear()
        test(seen)
        accepted = sum(seen)
        assert len(seen) >= EXAMPLES, f"only {len(seen)} examples"
        # Both paths exercised: a validator that refused (or passed) everything
        # would prove nothing.
        assert 0.01 * len(seen) <= accepted <= 0.99 * len(seen), (accepted, len(seen))
    run.__name__ = test.__name__
    return run


def judged(seen, validator, *args):
    """``validator(*args)``, or None if it refused with a documented reason and a
    message; marks the outcome in ``seen`` (True accepted, False refused)."""
    try:
        values = validator(*args)
    except Refused as exc:
        assert exc.reason in REASONS and str(exc)
        seen.append(False)
        return None
    seen.append(True)
    return values


def t_ns(t):
    return t.sec * NS + t.nanosec


def finite(*values):
    return all(isinstance(v, float) and math.isfinite(v) for v in values)


# -- reflectivity_cmd (the plant) ----------------------------------------------------
@PROPERTY
@given(center=number(-10, 10), width=number(0, 7), inside=number(-0.5, 1.5),
       outside=number(-0.5, 1.5), header_stamp=stamp(),
       until=st.one_of(st.just(Time()), stamp()), frame=frame_id("despun"),
       now_s=st.just(NOW_S), ahead_s=st.integers(0, 2), behind_s=st.integers(0, 2),
       next_at=st.one_of(st.just(Time()), stamp()))
def _reflectivity_command(seen, center, width, inside, outside, header_stamp, until, frame,
                          now_s, ahead_s, behind_s, next_at):
    msg = ReflectivityCommand(center_azimuth_rad=center, width_rad=width,
                              reflectivity_inside=inside, reflectivity_outside=outside,
                              valid_until=until, next_command_at=next_at)
    msg.header.stamp, msg.header.frame_id = header_stamp, frame
    now, ahead, behind = now_s * NS, ahead_s * NS, behind_s * NS
    got = judged(seen, validation.reflectivity_command, msg, now, ahead, behind)
    if got is None:
        return
    pattern, t, valid_until, next_ns = got
    # Accepted: the oracle.
    assert frame == "despun"
    assert finite(pattern.center_azimuth_rad, pattern.width_rad,
                  pattern.reflectivity_inside, pattern.reflectivity_outside)
    assert 0.0 <= pattern.width_rad <= TWO_PI
    assert 0.0 <= pattern.reflectivity_inside <= 1.0 and 0.0 <= pattern.reflectivity_outside <= 1.0
    assert header_stamp.nanosec < NS and t == t_ns(header_stamp)
    assert now - behind <= t <= now + ahead
    assert valid_until == 0 or valid_until >= t
    assert next_ns == 0 or next_ns > t           # a schedule ends after it begins


test_reflectivity_command_validator = counted(_reflectivity_command)


# -- reflectivity_applied (the power monitor) ----------------------------------------
@PROPERTY
@given(period=number(-1, 2e6), area=number(-10, 100), header_stamp=stamp(),
       frame=frame_id("despun"))
def _applied_period(seen, period, area, header_stamp, frame):
    msg = AppliedReflectivity(period_s=period, switched_area_m2=area)
    msg.header.stamp, msg.header.frame_id = header_stamp, frame
    got = judged(seen, validation.applied_period, msg)
    if got is None:
        return
    start, period_s, area_m2 = got
    assert frame == "despun" and start == t_ns(header_stamp) and header_stamp.nanosec < NS
    # An interval of a schedule: at most 1000 periods of the longest, 1000 s.
    assert finite(period_s, area_m2) and 0.0 < period_s <= 1e6 and area_m2 >= 0.0


test_applied_period_validator = counted(_applied_period)


@pytest.mark.parametrize("chars", [256, 256 * 1024])
def test_a_name_past_its_bound_is_refused_without_quoting_it(chars):
    """Issue 15: a 256 kB command ``source`` was accepted and kept 5000 periods deep by
    the plant (about 1.3 GB). Names are bounded at MAX_NAME_CHARS (255, ROS 2's longest
    topic name); the refusal names the length and does not carry the string."""
    long_name = "/" + "x" * (chars - 1)
    ok = "/" + "x" * (validation.MAX_NAME_CHARS - 1)
    command = ReflectivityCommand(width_rad=1.0, reflectivity_inside=0.0,
                                  reflectivity_outside=0.9, source=ok)
    command.header.frame_id = "despun"
    assert validation.reflectivity_command(command, 0, 0, 0)[1] == 0
    applied = AppliedReflectivity(period_s=0.1, switched_area_m2=1.0, source=ok,
                                  plant_run_id=ok)
    applied.header.frame_id = "despun"
    assert validation.applied_period(applied)[1] == 0.1
    state = SailState(model=long_name)
    state.header.frame_id = "inertial"
    command.source = long_name
    applied_run = AppliedReflectivity(period_s=0.1, plant_run_id=long_name)
    applied_run.header.frame_id = "despun"
    for field, check in (("source", lambda: validation.reflectivity_command(command, 0, 0, 0)),
                         ("plant_run_id", lambda: validation.applied_period(applied_run)),
                         ("model", lambda: validation.sail_state(state, 0, 0, 0))):
        with pytest.raises(Refused) as refused:
            check()
        assert refused.value.reason == "length"
        assert str(refused.value) == f"{field} has {chars} characters: at most 255"


# -- sail_state (the controller) -----------------------------------------------------
def quaternion():
    unit = st.tuples(*[st.floats(-1, 1)] * 4).filter(lambda q: sum(c * c for c in q) > 1e-3) \
        .map(lambda q: tuple(c / math.sqrt(sum(x * x for x in q)) for c in q))
    raw = st.tuples(*[number(-2, 2)] * 4)
    return st.one_of(unit, unit, unit, raw).map(
        lambda q: Quaternion(x=q[0], y=q[1], z=q[2], w=q[3]))


def vector(lo=-10, hi=10):
    return st.tuples(*[number(lo, hi)] * 3).map(lambda v: Vector3(x=v[0], y=v[1], z=v[2]))


@PROPERTY
@given(q=quaternion(), w=vector(), h=vector(-1e4, 1e4), spin=number(-1, 1),
       phase=number(-1, 7), sun=number(-1, 4), turn=number(-1, 4), header_stamp=stamp(),
       frame=frame_id("inertial"), now_s=st.just(NOW_S))
def _sail_state(seen, q, w, h, spin, phase, sun, turn, header_stamp, frame, now_s):
    msg = SailState(q_despun_to_inertial=q, omega_despun_rad_s=w, momentum_total_n_m_s=h,
                    momentum_hub_film_n_m_s=h, spin_rate_rad_s=spin, spin_phase_rad=phase,
                    sun_angle_rad=sun, turned_angle_rad=turn)
    msg.header.stamp, msg.header.frame_id = header_stamp, frame
    got = judged(seen, validation.sail_state, msg, now_s * NS, 2 * NS, 2 * NS)
    if got is None:
        return
    t = got
    assert frame == "inertial" and abs(t - now_s * NS) <= 2 * NS
    norm = math.sqrt(q.x ** 2 + q.y ** 2 + q.z ** 2 + q.w ** 2)
    assert abs(norm - 1.0) <= validation.UNIT_QUATERNION_TOL
    assert finite(w.x, w.y, w.z, h.x, h.y, h.z, spin, phase, sun, turn)
    assert 0.0 <= phase <= TWO_PI and 0.0 <= sun <= math.pi and 0.0 <= turn <= math.pi


test_sail_state_validator = counted(_sail_state)


# -- attitude estimate (the controller) ----------------------------------------------
@PROPERTY
@given(q=quaternion(), w=vector(-1, 1), cov=st.lists(number(-1, 1), min_size=9, max_size=9),
       header_stamp=stamp(), frame=frame_id("despun"), now_s=st.just(NOW_S))
def _imu_estimate(seen, q, w, cov, header_stamp, frame, now_s):
    msg = Imu(orientation=q, angular_velocity=w, orientation_covariance=cov,
              angular_velocity_covariance=cov)
    msg.header.stamp, msg.header.frame_id = header_stamp, frame
    if judged(seen, validation.imu_estimate, msg, now_s * NS, 2 * NS, 2 * NS) is None:
        return
    assert frame in ("despun", "body")
    assert abs(math.sqrt(q.x ** 2 + q.y ** 2 + q.z ** 2 + q.w ** 2) - 1.0) \
        <= validation.UNIT_QUATERNION_TOL
    assert finite(w.x, w.y, w.z, *cov)


test_imu_estimate_validator = counted(_imu_estimate)


def test_array_validator_refuses_the_wrong_length():
    # Fixed-size message arrays cannot arrive with the wrong length; the variable-size
    # ones that the validators take (lists) are checked.
    with pytest.raises(Refused) as exc:
        validation.array("deflection_m", [0.0] * 8, 9)
    assert exc.value.reason == "length" and "8 elements" in str(exc.value)


# -- energy reports (the controller) -------------------------------------------------
@PROPERTY
@given(energy=number(-1, 1e7), power=number(-1, 1e4), turn=number(-1, 1e7),
       header_stamp=stamp(), period=number(-1, 2e6))
def _energy_report(seen, energy, power, turn, header_stamp, period):
    msg = EnergyReport(energy_j=energy, power_w=power, turn_energy_j=turn, period_s=period)
    msg.header.stamp = header_stamp
    got = judged(seen, validation.energy_report, msg)
    if got is None:
        return
    t, e, p, period_ns = got
    assert finite(e, p, turn) and e >= 0.0 and p >= 0.0 and turn >= 0.0
    assert 0.0 <= period <= 1e6 and period_ns == round(period * 1e9)
    assert t == t_ns(header_stamp) and header_stamp.nanosec < NS


test_energy_report_validator = counted(_energy_report)


# -- the sail parameters (YAML, ROS parameters, the CLI) -----------------------------
SPECS = {spec.name: spec for spec in SailParameters.specs()}


@PROPERTY
@given(values=st.dictionaries(
    st.one_of(st.sampled_from(sorted(SPECS)), st.text(max_size=5)),
    st.one_of(number(-10, 100), st.integers(-10, 10), st.booleans(), st.text(max_size=3)),
    max_size=4))
def _sail_parameters(seen, values):
    try:
        params = SailParameters.from_mapping(values)
    except ParameterError as exc:
        assert str(exc)
        seen.append(False)
        return
    seen.append(True)
    for name, spec in SPECS.items():
        v = getattr(params, name)
        assert not isinstance(v, bool) and isinstance(v, (int, float)) and math.isfinite(v)
        assert spec.lo <= v <= spec.hi, (name, v)
    assert params.film_radius_m > params.hub_radius_m
    assert params.reflectivity_low <= params.reflectivity_high


test_sail_parameter_validator = counted(_sail_parameters)


@PROPERTY
@given(value=st.one_of(number(-5, 5), st.integers(-10, 10), st.text(max_size=4)),
       allowed=st.sampled_from([(0.0, 1.0), (1e-3, 1e6), ("lockstep", "realtime")]))
def _node_parameter(seen, value, allowed):
    try:
        check_node_parameter("p", value, allowed)
    except (ParameterError, TypeError) as exc:
        # TypeError: a string against a number range (rclpy's typed parameters
        # already refuse that before the check).
        assert str(exc)
        seen.append(False)
        return
    seen.append(True)
    if isinstance(allowed[0], str):
        assert value in allowed
    else:
        assert allowed[0] <= value <= allowed[1]      # NaN never compares true


test_node_parameter_validator = counted(_node_parameter)


# -- checkpoint files ------------------------------------------------------------------
@PROPERTY
@given(text=st.one_of(
    st.text(max_size=40),
    st.builds(json.dumps, st.recursive(
        st.one_of(st.none(), st.booleans(), st.integers(), st.floats(allow_nan=False),
                  st.text(max_size=5)),
        lambda inner: st.one_of(st.lists(inner, max_size=3),
                                st.dictionaries(st.sampled_from(
                                    ["kind", "version", "payload", "x"]), inner, max_size=4)),
        max_leaves=8)),
    st.just('{"kind": "k", "version": 1, "payload": {"a": 1}}')))
def _checkpoint_reader(seen, tmp_path_factory, text):
    path = tmp_path_factory / "ckpt.json"
    path.write_text(text)
    try:
        payload = checkpoint.read(path, "k")
    except ValueError as exc:
        assert str(path) in str(exc)
        seen.append(False)
        return
    seen.append(payload is not None)
    assert isinstance(payload, dict)
    assert json.loads(text)["kind"] == "k" and json.loads(text)["version"] == 1


def test_checkpoint_reader(tmp_path):
    seen = []
    _checkpoint_reader(seen, tmp_path)
    assert len(seen) >= EXAMPLES and 0 < sum(seen) < len(seen)


def test_checkpoint_write_is_atomic_and_read_back(tmp_path):
    path = tmp_path / "sub" / "books.json"
    assert checkpoint.read(path, "k") is None
    checkpoint.write(path, "k", {"energy_j": 1.5})
    assert checkpoint.read(path, "k") == {"energy_j": 1.5}
    assert [p.name for p in path.parent.iterdir()] == ["books.json"]   # no temp left
    with pytest.raises(ValueError, match="not a version-1 'other'"):
        checkpoint.read(path, "other")


def test_stamp_window_without_a_past_bound():
    # Reports may lag without limit (behind None) but never lead by more than allowed.
    assert validation.stamp_within("t", 0, 10 * NS, NS, None) == 0
    with pytest.raises(Refused) as exc:
        validation.stamp_within("t", 12 * NS, 10 * NS, NS, None)
    assert exc.value.reason == "stamp_future"
