"""A plain rclpy process that publishes hostile raw CDR bytes on a graph's input topics
(``python test/cdr_fuzzer.py EXAMPLES [TOPIC[=READERS]...] [--ros-args -r FROM:=TO]``:
every topic of :func:`valid_samples`, or those named, remapped as a node's are; used by
test_fuzz_cdr.py). Each topic's fuzz starts once its writer has matched READERS readers
(default 1): the readers are volatile, so one matched late would miss the samples sent
before (the power monitor, discovered after the probe's reader on a loaded machine, once
heard none of them). A topic without a reader stops it (``attitude_estimate`` has one
only in a graph whose controller steers on an estimate): name the topics the graph reads.

Hypothesis draws each sample from a valid serialisation
(:func:`rclpy.serialization.serialize_message` of a message such as the topic's owner
sends): random bytes, random bytes after a valid encapsulation header, truncations,
over-long samples, a 32-bit word (a length prefix, a count or a number) overwritten with
a huge or boundary value, and bit flips. ``Publisher.publish(bytes)`` hands them to
``rmw_publish_serialized_message`` as they are.

It runs in a process of its own: Fast DDS delivers a sample to the readers of the
writer's own process inside ``publish``, which then raises when they cannot deserialise
it, so a fuzzer beside the test's probe stopped at its first bad ``energy`` sample.
Prints ``{topic: {"sent": N, "refused_by_writer": M}}`` as JSON on its last line, each
topic by the name it resolved to (``/imu`` for ``attitude_estimate`` remapped as the
scenario's estimator remaps the controller's).
"""

import json
import struct
import sys
import time

import rclpy
from action_msgs.msg import GoalInfo, GoalStatus, GoalStatusArray
from builtin_interfaces.msg import Time
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from rclpy._rclpy_pybind11 import RCLError
from rclpy.duration import Duration
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rclpy.serialization import serialize_message
from rclpy.utilities import remove_ros_args
from rosgraph_msgs.msg import Clock
from std_msgs.msg import Header

from sail_core.observation import initial_observation
from sail_core.params import SailParameters
from sail_msgs.msg import AppliedReflectivity, EnergyReport, ReflectivityCommand, SailState
from sail_ros_common import conversions as cv

BATCH = 10                       # samples sent before waiting for the readers' acks
ACK_TIMEOUT_S = 10.0
READER_TIMEOUT_S = 20.0
# 32-bit words a hostile length prefix (or count, or number) takes: the largest, one
# past a signed int, a million, zero, and one.
HUGE_WORDS = (0xFFFFFFFF, 0x80000000, 0x7FFFFFFF, 1_000_000, 0, 1)


def valid_samples() -> dict:
    """``{topic: valid message}``: what each topic's owner sends (the shapes, not the
    values, matter: the mutations start from these bytes)."""
    head = Header(stamp=Time(sec=3, nanosec=500_000_000))
    despun = Header(stamp=head.stamp, frame_id="despun")
    state = SailState(header=Header(stamp=head.stamp, frame_id="inertial"), model="paper",
                      spin_rate_rad_s=0.2)
    state.q_despun_to_inertial.w = 1.0
    # The plant's body IMU at time 0, as a lockstep plant that waits for a goal's first
    # command sends it: its stamp is the one a controller between goals believes (3.5 s
    # would be refused as from the future, and so would almost every mutation of it).
    estimate = cv.imu_msg(initial_observation(SailParameters(), "paper"), 0.0, 0.0)
    return {
        "reflectivity_cmd": ReflectivityCommand(
            header=despun, width_rad=3.14, reflectivity_inside=0.4,
            reflectivity_outside=0.9, source="/controller"),
        "sail_state": state,
        "reflectivity_applied": AppliedReflectivity(
            header=despun, width_rad=3.14, reflectivity_inside=0.4, reflectivity_outside=0.9,
            source="/controller", switched_area_m2=2500.0, period_s=0.5,
            plant_run_id="f00dfeed"),
        "energy": EnergyReport(header=head, power_w=17500.0, energy_j=8750.0,
                               turn_energy_j=8750.0, switched_area_m2=2500.0,
                               power_budget_w=1e6),
        "/clock": Clock(clock=head.stamp),
        "sail_description": cv.description_msg(SailParameters(), "paper", False, "lockstep",
                                               0.5, 0.0, "f00dfeed"),
        "reorient/_action/status": GoalStatusArray(status_list=[
            GoalStatus(goal_info=GoalInfo(stamp=head.stamp), status=GoalStatus.STATUS_EXECUTING)
            for _ in range(2)]),
        "attitude_estimate": estimate,
    }


def overwrite_word(valid: bytes, index: int, word: int) -> bytes:
    """``valid`` with its 32-bit word ``index`` (after the 4-byte encapsulation header,
    where CDR aligns lengths and counts) set to ``word``."""
    at = 4 + 4 * index
    return valid[:at] + struct.pack("<I", word) + valid[at + 4:]


def flip_bits(valid: bytes, flips) -> bytes:
    out = bytearray(valid)
    for at, bit in flips:
        out[at] ^= 1 << bit
    return bytes(out)


def hostile_bytes(valid: bytes):
    """The strategy of samples drawn from ``valid``. Never empty: an empty sample stops
    its writer's stream at the reader (the writer's later samples never arrive, another
    writer's do), which would end the fuzz, not the node."""
    n = len(valid)
    return st.one_of(
        st.binary(min_size=1, max_size=2 * n),
        st.binary(max_size=2 * n).map(lambda tail: valid[:4] + tail),
        st.integers(1, n - 1).map(lambda k: valid[:k]),
        st.binary(min_size=1, max_size=4 * n).map(lambda tail: valid + tail),
        st.tuples(st.integers(0, (n - 4) // 4 - 1), st.sampled_from(HUGE_WORDS)).map(
            lambda iw: overwrite_word(valid, *iw)),
        st.lists(st.tuples(st.integers(4, n - 1), st.integers(0, 7)), min_size=1,
                 max_size=8).map(lambda flips: flip_bits(valid, flips)),
    )


def fuzz_topic(node, topic: str, message, examples: int, readers: int = 1) -> tuple:
    """Publish ``examples`` hostile samples of ``message``'s type on ``topic``, BATCH at a
    time, each batch acked by every reader, once ``readers`` readers are matched; return
    the topic's resolved name and how many were sent and how many the writer refused.
    The writer is reliable and transient local, so that it matches every reader (a
    latched one too)."""
    publisher = node.create_publisher(type(message), topic, QoSProfile(
        depth=BATCH, reliability=ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.TRANSIENT_LOCAL))
    end = time.monotonic() + READER_TIMEOUT_S
    while publisher.get_subscription_count() < readers:
        if time.monotonic() > end:
            raise SystemExit(f"{publisher.get_subscription_count()} readers of {topic} "
                             f"matched after {READER_TIMEOUT_S} s, not {readers}")
        time.sleep(0.05)
    acked = Duration(nanoseconds=round(ACK_TIMEOUT_S * 1e9))
    sent, refused = [], []

    @settings(max_examples=examples, derandomize=True, database=None, deadline=None,
              suppress_health_check=list(HealthCheck))
    @given(hostile_bytes(serialize_message(message)))
    def send(sample):
        try:
            publisher.publish(sample)
        except RCLError:
            # The writer refuses a sample longer than a bounded type's largest ("cannot
            # publish data"): such a sample never reaches a reader.
            refused.append(len(sample))
            return
        sent.append(len(sample))
        if len(sent) % BATCH == 0 and not publisher.wait_for_all_acked(acked):
            raise SystemExit(f"{topic}: the readers did not ack a batch in {ACK_TIMEOUT_S} s")

    send()
    publisher.wait_for_all_acked(acked)
    name = publisher.topic_name
    node.destroy_publisher(publisher)
    return name, {"sent": len(sent), "refused_by_writer": len(refused)}


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    ours = remove_ros_args(["cdr_fuzzer", *argv])[1:]
    examples = int(ours[0])
    topics = [arg.partition("=") for arg in ours[1:] or list(valid_samples())]
    rclpy.init(args=["cdr_fuzzer", *argv])
    node = rclpy.create_node("fuzzer")
    try:
        sent = dict(fuzz_topic(node, topic, valid_samples()[topic], examples,
                               int(readers or 1)) for topic, _, readers in topics)
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    print(json.dumps(sent))
    return 0


if __name__ == "__main__":
    sys.exit(main())
