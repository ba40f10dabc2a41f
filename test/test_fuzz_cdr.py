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

Not fuzzed: the Reorient goal service (a service request travels on a DDS topic
``rq/...Request`` that an rclpy publisher cannot name: its topics are ``rt/...``), and
``attitude_estimate`` (read only by a controller given an estimator).

References: the same turn without the fuzz (two runs of one turn agree within 0.1 %,
test_faults.py's ENERGY_REL), and eq (21) over the plant's own applied reports.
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
EXAMPLES = 150                   # samples per topic: 7 topics, ~1000 samples in all
FUZZ_TIMEOUT_S = 300.0           # a hung fuzzer fails the test (acks are waited 10 s)
FUZZER = Path(__file__).with_name("cdr_fuzzer.py")
NODES = ("sail/plant", "sail/controller", "sail/power_monitor")
TURN = {
    "name": "fuzz_turn", "model": "paper", "with_flywheel": False, "control_period_s": 0.5,
    "goal": {"target": "turn_angle", "turn_angle_rad": 0.5, "strategy": "closed_loop",
             "sector_angle_rad": "pi"},
}


@pytest.fixture(scope="module")
def clean_turn(tmp_path_factory):
    """The turn with nothing attacking it: the reference result."""
    with FaultGraph(dict(TURN), tmp_path_factory.mktemp("clean")) as fg:
        result = fg.result(fg.send_goal())
    assert result.error_code == Reorient.Result.NONE, result.error_msg
    return result


def test_raw_cdr_bytes_on_every_input_topic_kill_no_node_and_cost_the_books_nothing(
        tmp_path, clean_turn):
    with FaultGraph(dict(TURN), tmp_path / "fuzz") as fg:
        # Its output goes to files: rcl's error messages could fill a pipe read only at
        # the end, and the fuzzer would block.
        out, err = tmp_path / "fuzzer.out", tmp_path / "fuzzer.err"
        with open(out, "w") as stdout, open(err, "w") as stderr:
            fuzzer = subprocess.Popen([sys.executable, str(FUZZER), str(EXAMPLES)],
                                      stdout=stdout, stderr=stderr)
            try:
                fg.spin_until(lambda: fuzzer.poll() is not None, FUZZ_TIMEOUT_S, "the fuzzer")
            finally:
                if fuzzer.poll() is None:
                    fuzzer.kill()
                    fuzzer.wait()
        assert fuzzer.returncode == 0, err.read_text()[-3000:]
        sent = json.loads(out.read_text().strip().splitlines()[-1])
        fg.graph.check()                    # raises NodeDied naming the node and its log
        # The fuzzer's writers are gone once discovery shows one writer per topic again.
        fg.spin_until(lambda: all(
            len(fg.node.get_publishers_info_by_topic(t)) <= 1 for t in sent), 30.0,
            "the fuzz writers to leave discovery")
        fg.applied.clear()
        result = fg.result(fg.send_goal())
        fg.graph.check()
        fg.spin_until(lambda: all(n in fg.diagnostics for n in NODES), 10.0,
                      "every node's status")
        faults = {n: fg.value(n, "callback_faults") for n in NODES}
        refused = {n: int(fg.value(n, "refused_total")) for n in NODES}
        plant_runs = {m.plant_run_id for m in fg.applied.values()}
        reference = fg.applied_energy_j(W_S)
        codes = fg.graph.stop()
    # Every example was drawn; all but those the writer refused reached the readers
    # (a bounded type's writer refuses an over-long sample), most of them on each topic.
    assert all(n["sent"] + n["refused_by_writer"] == EXAMPLES for n in sent.values()), sent
    assert all(n["sent"] >= EXAMPLES // 2 for n in sent.values()), sent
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
