"""Graph tier, issue 15: raw CDR bytes on every input topic of every node kill no node
and cost the next turn's books nothing.

A plain rclpy process (``cdr_fuzzer.py``: hypothesis, mutations of valid serialisations)
publishes serialized bytes (``Publisher.publish(bytes)``) on each topic a node of the
scenario's graph reads: ``reflectivity_cmd`` (plant), ``sail_state``, ``energy``,
``sail_description`` (controller), ``reflectivity_applied``, the action's goal status
(power monitor), ``/clock`` (all three). What the graph does: a sample the rmw cannot
deserialise is dropped in the reader (rclpy's take returns nothing, the executor goes
on); one that deserialises is a message like any other and goes to the node's
validators. Asserted after the fuzz: every node process alive, no callback fault on any
node (a validator that raised would be one), each node refused some of it, and a turn
then ends NONE with the clean run's energy.

``attitude_estimate`` (sensor_msgs/Imu, read only by a controller given an estimator) is
fuzzed in a graph of its own: the scenario's ``estimator`` (the controller steers on the
plant's body IMU, ``imu`` remapped onto its ``attitude_estimate``; the fuzzer's writer is
remapped so too), that topic alone, 150 samples drawn from the plant's IMU sample at
0 s, the time of an idle lockstep graph. Asserted the same of the controller. It found a
defect: mutated estimates that passed validation (a spin rate's exponent flipped, an
orientation sign) stayed in the controller's buffer, the next goal's first state paired
with one and the 0.5 rad turn ran past 14 000 s instead of 718 s; now an estimate heard
while its topic has a second writer (or up to 1 s after) is refused ``second_source``
and those kept are dropped (test_goal_trust.py::test_estimates_heard_beside_a_second_
writer_never_steer_a_goal).

Not fuzzed: the Reorient goal service (a service request travels on a DDS topic
``rq/...Request`` that an rclpy publisher cannot name: its topics are ``rt/...``).

References, for each graph: the same turn in the same graph without the fuzz (two runs of
one turn agree within 0.1 %, test_faults.py's ENERGY_REL; the estimator's IMU is
noise-free, so its runs repeat as the truth's do), and eq (21) over the plant's own
applied reports (1e-9: the monitor's compensated sum against a plain sum).
"""

import json
import subprocess
import sys
from pathlib import Path

import pytest

from fault_helpers import FaultGraph
from sail_msgs.action import Reorient

W_S = 7.0                        # the paper's switching_power_w_m2, W/m^2
CLEAN_REL = 1e-3                 # two runs of one turn agree to 0.1 % (test_faults.py)
BOOKS_REL = 1e-9                 # the monitor's compensated sum against a plain sum
EXAMPLES = 150                   # samples per topic: 7 topics, ~1000 samples, then 150
                                 # on the estimate
FUZZ_TIMEOUT_S = 300.0           # a hung fuzzer fails the test (acks are waited 10 s)
FUZZER = Path(__file__).with_name("cdr_fuzzer.py")
NODES = ("sail/plant", "sail/controller", "sail/power_monitor")
MONITOR = "sail/power_monitor"
TURN = {
    "name": "fuzz_turn", "model": "paper", "with_flywheel": False, "control_period_s": 0.5,
    "goal": {"target": "turn_angle", "turn_angle_rad": 0.5, "strategy": "closed_loop",
             "sector_angle_rad": "pi"},
}
# The turn steered on the plant's body IMU (noise-free: runs repeat as the truth's do).
ESTIMATOR_TURN = {**TURN, "name": "fuzz_estimate_turn", "estimator": True}
# The first test's topics, each with the graph's nodes that read it (the performance
# page's table): all the fuzzer knows but the estimate, which its graph's controller
# does not read (a topic without a reader would stop the fuzzer).
READERS = {"reflectivity_cmd": {"plant"}, "sail_state": {"controller"},
           "reflectivity_applied": {"power_monitor"}, "energy": {"controller"},
           "/clock": {"plant", "controller", "power_monitor"},
           "sail_description": {"controller", "power_monitor"},
           "reorient/_action/status": {"power_monitor"}}
READER_TIMEOUT_S = 30.0


def clean_result(scenario: dict, run_dir):
    """The scenario's turn with nothing attacking it: the reference result."""
    with FaultGraph(dict(scenario), run_dir) as fg:
        result = fg.result(fg.send_goal())
    assert result.error_code == Reorient.Result.NONE, result.error_msg
    return result


@pytest.fixture(scope="module")
def clean_turn(tmp_path_factory):
    return clean_result(TURN, tmp_path_factory.mktemp("clean"))


@pytest.fixture(scope="module")
def clean_estimate_turn(tmp_path_factory):
    return clean_result(ESTIMATOR_TURN, tmp_path_factory.mktemp("clean_estimate"))


def fuzz(fg: FaultGraph, run_dir: Path, readers: dict, ros_args=()) -> dict:
    """Run the fuzzer against ``fg``'s graph on each topic of ``readers`` (``{topic as
    the fuzzer names it: (topic as the probe sees it, {nodes that read it})}``), each
    once the probe has discovered those nodes' readers and the fuzzer's writer has
    matched one of each node the probe sees read it (its own included); return what it sent
    per topic, once its writers have left discovery (one writer per topic again: the
    graph's own)."""
    def discovered(seen_as, nodes):
        info = fg.node.get_subscriptions_info_by_topic(seen_as)
        return info if nodes <= {i.node_name for i in info} else None

    # As many readers as nodes read it: the probe's discovery may still list the readers
    # of an earlier graph's nodes of the same names (their participants gone, not yet
    # expired), which no new writer matches (a fresh-clone CI: "2 readers of
    # reorient/_action/status matched after 20.0 s, not 5").
    counts = {topic: len({(i.node_namespace, i.node_name) for i in fg.spin_until(
                  lambda: discovered(seen_as, nodes), READER_TIMEOUT_S,
                  f"the readers of {seen_as}: {sorted(nodes)}")})
              for topic, (seen_as, nodes) in readers.items()}
    args = [f"{t}={n}" for t, n in counts.items()] + list(ros_args)
    # Its output goes to files: rcl's error messages could fill a pipe read only at the
    # end, and the fuzzer would block.
    out, err = run_dir / "fuzzer.out", run_dir / "fuzzer.err"
    with open(out, "w") as stdout, open(err, "w") as stderr:
        fuzzer = subprocess.Popen([sys.executable, str(FUZZER), str(EXAMPLES), *args],
                                  stdout=stdout, stderr=stderr)
        try:
            fg.spin_until(lambda: fuzzer.poll() is not None, FUZZ_TIMEOUT_S, "the fuzzer")
        finally:
            if fuzzer.poll() is None:
                fuzzer.kill()
                fuzzer.wait()
    assert fuzzer.returncode == 0, err.read_text()[-3000:]
    sent = json.loads(out.read_text().strip().splitlines()[-1])
    fg.graph.check()                        # raises NodeDied naming the node and its log
    fg.spin_until(lambda: all(
        len(fg.node.get_publishers_info_by_topic(t)) <= 1 for t in sent), 30.0,
        "the fuzz writers to leave discovery")
    # Every example was drawn; all but those the writer refused reached the readers
    # (a bounded type's writer refuses an over-long sample), most of them on each topic.
    assert all(n["sent"] + n["refused_by_writer"] == EXAMPLES for n in sent.values()), sent
    assert all(n["sent"] >= EXAMPLES // 2 for n in sent.values()), sent
    return sent


def test_raw_cdr_bytes_on_every_input_topic_kill_no_node_and_cost_the_books_nothing(
        tmp_path, clean_turn):
    with FaultGraph(dict(TURN), tmp_path / "fuzz") as fg:
        fuzz(fg, tmp_path, {t: (t, nodes) for t, nodes in READERS.items()})
        # The turn once the monitor and the controller have read the plant's own
        # announcement again. A mutated one believed meanwhile (open: ci50, the threat
        # model's raw-CDR row) refuses the plant's reports, which are not sent again: with
        # the closed loop's schedules a turn begun at once lost 423.5 s of its books and
        # ended NO_ENERGY.
        plant_run = fg.spin_until(lambda: fg.value("sail/plant", "plant_run_id"), 10.0,
                                  "the plant's status")
        fg.spin_until(lambda: fg.value(MONITOR, "plant_announced") == plant_run
                      and fg.value("sail/controller", "plant_run_id") == plant_run, 20.0,
                      "the plant's announcement to be read again")
        fg.applied.clear()
        result = fg.result(fg.send_goal())
        fg.graph.check()
        fg.spin_until(lambda: all(n in fg.diagnostics for n in NODES), 10.0,
                      "every node's status")
        faults = {n: fg.value(n, "callback_faults") for n in NODES}
        refused = {n: int(fg.value(n, "refused_total")) for n in NODES}
        plant_runs = {m.plant_run_id for m in fg.applied.values()}
        fg.wait_books_settled(result)
        reference = fg.applied_energy_j(W_S)
        codes = fg.graph.stop()
    assert codes == dict.fromkeys(codes, 0), codes
    assert faults == dict.fromkeys(NODES, "0"), faults
    # The fuzz reached each node's validators: samples that deserialised were judged (a
    # run refuses ~80 commands at the plant, ~160 inputs at the controller, ~10 reports
    # at the monitor, and /clock at each).
    assert all(n > 0 for n in refused.values()), refused
    assert result.error_code == Reorient.Result.NONE, result.error_msg
    assert len(plant_runs) == 1, plant_runs
    assert result.energy_j == pytest.approx(clean_turn.energy_j, rel=CLEAN_REL)
    assert result.energy_j == pytest.approx(reference, rel=BOOKS_REL)


def test_raw_cdr_bytes_on_the_attitude_estimate_kill_no_controller_and_steer_no_turn(
        tmp_path, clean_estimate_turn):
    """The controller that steers on an estimate (the plant's body IMU, remapped onto
    its ``attitude_estimate`` as the scenario's ``estimator`` does), fuzzed on that topic
    alone (the others are the first test's) while it waits for a goal."""
    controller = "sail/controller"
    with FaultGraph(dict(ESTIMATOR_TURN), tmp_path / "fuzz") as fg:
        sent = fuzz(fg, tmp_path, {"attitude_estimate": ("/imu", {"controller"})},
                    ["--ros-args", "-r", "attitude_estimate:=imu"])
        fg.applied.clear()
        result = fg.result(fg.send_goal())
        fg.graph.check()
        fg.spin_until(lambda: controller in fg.diagnostics, 10.0, "the controller's status")
        fault = fg.value(controller, "callback_faults")
        refused = int(fg.value(controller, "refused_total"))
        second_source = int(fg.value(controller, "refused_second_source"))
        plant_runs = {m.plant_run_id for m in fg.applied.values()}
        fg.wait_books_settled(result)
        reference = fg.applied_energy_j(W_S)
        codes = fg.graph.stop()
    print(f"attitude_estimate fuzz: {sent}, the controller refused {refused}, "
          f"{second_source} of them beside the fuzzer's writer")
    assert list(sent) == ["/imu"], sent
    assert codes == dict.fromkeys(codes, 0), codes
    assert fault == "0", fault
    # The validators refused some (~60 in a run: stamps from the future, orientations not
    # of unit length, frames, NaN; each sample is read by two subscriptions), and the
    # valid estimates among the mutations were heard beside the fuzzer's writer and
    # refused so (~170): the fuzz reached past the validators, where it found the defect.
    assert refused > second_source > 0, (refused, second_source)
    assert result.error_code == Reorient.Result.NONE, result.error_msg
    assert len(plant_runs) == 1, plant_runs
    # The references: the same graph's turn without the fuzz (clean_estimate_turn), and
    # eq (21) over what the plant reported applying in this turn.
    assert result.energy_j == pytest.approx(clean_estimate_turn.energy_j, rel=CLEAN_REL)
    assert result.energy_j == pytest.approx(reference, rel=BOOKS_REL)
