"""Graph tier, issue 15: no callback kills a node; the recorder and the books survive.

Real node processes, attacked from a plain rclpy probe and from the disk:

- a rogue ``/clock`` (a negative time, times that jump back) during a turn;
- a second estimator on a controller's ``attitude_estimate`` during a turn;
- a negatively stamped message, which MCAP cannot log as it is;
- the recorder killed with SIGKILL mid-run, and its disk full (ENOSPC);
- the power monitor's checkpoint on a read-only and on a full disk;
- a callback that raises, in a :class:`GuardedNode`;
- SIGINT to a node that publishes reliably: its readers get its last samples.

The references: the same turn without the attack (two runs of one turn agree within
0.1 %), eq (21) summed exactly over what the plant reported applying in the attacked
run, and the file's own readers (mcap's, and rosbags' from the bag directory).

The disk faults need a small tmpfs (``mount -t tmpfs``): they are skipped, with the
reason, when the tests do not run as root.
"""

import contextlib
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import Quaternion
from mcap.reader import make_reader
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Imu
from std_msgs.msg import Float64, Header, Int64

from fault_helpers import FaultGraph
from sail_msgs.action import Reorient
from sail_msgs.msg import SailState
from sail_ros_common.diagnostics import Diagnostics
from sail_ros_common.guarded_node import GuardedNode

W_S = 7.0                        # the paper's switching_power_w_m2, W/m^2
CLEAN_REL = 1e-3                 # two runs of one turn agree to 0.1 % (test_faults.py's
                                 # ENERGY_REL); a period lost of ~500 costs 0.2 %
BOOKS_REL = 1e-9                 # the monitor's compensated sum against a plain sum
NS = 1_000_000_000
NODES = ("sail/plant", "sail/controller", "sail/power_monitor")

# A closed-loop turn of the paper model: 0.5 rad in 0.5 s periods (~500 periods, a few
# seconds of wall time), so that an attack can land in the middle of it: a rendezvous
# every period (the controller's max_schedule_s 0; its schedules fly it in ~40).
TURN = {
    "name": "node_fault_turn", "model": "paper", "with_flywheel": False,
    "control_period_s": 0.5,
    "goal": {"target": "turn_angle", "turn_angle_rad": 0.5, "strategy": "closed_loop",
             "sector_angle_rad": "pi"},
    "controller": {"max_schedule_s": 0.0},
}


def scenario(**sections):
    return {**{k: (dict(v) if isinstance(v, dict) else v) for k, v in TURN.items()},
            **sections}


@pytest.fixture(scope="module")
def clean_turn(tmp_path_factory):
    """The turn with nothing attacking it: the reference result."""
    with FaultGraph(scenario(), tmp_path_factory.mktemp("clean")) as fg:
        result = fg.result(fg.send_goal())
    assert result.error_code == Reorient.Result.NONE, result.error_msg
    return result


def read_mcap(path: Path) -> list:
    """(topic, log time) of every message, read by mcap's own reader."""
    with open(path, "rb") as f:
        return [(channel.topic, message.log_time)
                for _, channel, message in make_reader(f).iter_messages(log_time_order=False)]


def read_rosbags(bag_dir: Path) -> dict:
    """{topic: messages decoded} of a bag directory (metadata.yaml), read by rosbags."""
    from rosbags.highlevel import AnyReader

    counts = {}
    with AnyReader([bag_dir]) as reader:
        for connection, _, raw in reader.messages():
            reader.deserialize(raw, connection.msgtype)
            counts[connection.topic] = counts.get(connection.topic, 0) + 1
    return counts


@contextlib.contextmanager
def tmpfs(path: Path, size: str, read_only: bool = False):
    """A tmpfs of ``size`` mounted at ``path`` (root only: else the test is skipped)."""
    if os.geteuid() != 0:
        pytest.skip("a small tmpfs for disk faults needs root (mount -t tmpfs); chmod "
                    "does not stop root either")
    path.mkdir(parents=True, exist_ok=True)
    options = f"size={size}" + (",ro" if read_only else "")
    done = subprocess.run(["mount", "-t", "tmpfs", "-o", options, "tmpfs", str(path)],
                          capture_output=True, text=True)
    if done.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs: {done.stderr.strip()}")
    try:
        yield path
    finally:
        subprocess.run(["umount", "-l", str(path)], check=False)


# -- /clock -------------------------------------------------------------------------
@pytest.mark.parametrize("attack", ["negative", "back"])
def test_a_rogue_clock_kills_no_node_and_costs_the_books_nothing(tmp_path, attack):
    """``negative``: /clock at -1 s (rclpy's time source raised: every node died) and a
    message stamped -5 s (the recorder died on it; it is sent on a topic of its own, as
    a command from a second writer would change what the plant does);
    ``back``: /clock 20 s behind the plant's (the monitor refused real periods as 'from
    the future', and the goal still ended NONE). The rogue joins mid-turn: /clock has
    one owner, so the goal ends CONTESTED naming it (issue 15); the attack goes on after,
    and no node dies, every node refuses it, and the books hold every period the plant
    applied."""
    recording = tmp_path / "rogue" / "recording.mcap"
    sent, rogue = [], []
    recorded = []       # the -5 s states sent while the recorder's reader was matched
    with FaultGraph(scenario(), tmp_path / "rogue",
                    recorder_args=["--output", str(recording)]) as fg:
        stamped = fg.node.create_publisher(SailState, "rogue_state", 10)
        handle = fg.send_goal()

        def attack_now():
            # Every 50 ms of wall time from the 20th period on.
            if len(fg.applied) < 20 or (sent and time.monotonic() - sent[-1] < 0.05):
                return
            if not rogue:
                rogue.append(fg.node.create_publisher(Clock, "/clock", QoSProfile(
                    depth=10, reliability=ReliabilityPolicy.RELIABLE)))
            sent.append(time.monotonic())
            if attack == "negative":
                rogue[0].publish(Clock(clock=Time(sec=-1, nanosec=0)))
                if stamped.get_subscription_count() > 0:
                    recorded.append(sent[-1])
                stamped.publish(SailState(header=Header(stamp=Time(sec=-5, nanosec=0))))
            else:
                back_ns = max(0, max(t for _, t in fg.applied) - 20 * NS)
                rogue[0].publish(Clock(clock=Time(sec=back_ns // NS, nanosec=back_ns % NS)))
        result = fg.result(handle, during=attack_now)
        # The /clock readers: the plant, the monitor and the controller (their time
        # sources) and the recorder; each must have refused some of it.
        fg.spin_until(lambda: attack_now() or (
            len(sent) > 10 and rogue[0].get_subscription_count() >= 4
            and (attack != "negative" or len(recorded) >= 5)
            and all(int(fg.value(n, "clock_refused") or 0) > 0 for n in NODES)),
            20.0, "every node's count of refused /clock messages")
        fg.graph.check()          # raises if any node process has exited
        if attack == "negative":
            fg.spin_until(lambda: int(fg.value("sail/recorder", "stamps_replaced") or 0) > 0,
                          10.0, "the recorder's count of stamps it could not log")
        # The books: no real period lost to the rogue. Reference (exact), eq (21) over
        # what the plant reported applying in this run.
        fg.spin_until(lambda: fg.reports and fg.reports[-1].energy_j == pytest.approx(
            fg.applied_energy_j(W_S), rel=BOOKS_REL), 20.0, "the books of every period")
        codes = fg.graph.stop()
    assert codes == dict.fromkeys(codes, 0), codes
    assert result.error_code == Reorient.Result.CONTESTED, result.error_msg
    assert "writers on /clock" in result.error_msg and "/fault_probe" in result.error_msg
    # The recorder kept every message, the hostile ones at a loggable time.
    messages = read_mcap(recording)
    assert all(log_time >= 0 for _, log_time in messages)
    if attack == "negative":
        # Reliable from the match on: every one sent once the recorder's reader had
        # matched (those before it are the discovery's; fresh-clone CI under load: 6 of
        # 16 sent before the recorder had found the new topic).
        assert sum(1 for topic, _ in messages if topic == "/rogue_state") >= len(recorded)
    assert read_rosbags(recording.parent)["/clock"] > 0


# -- attitude_estimate ------------------------------------------------------------------
def test_a_second_estimator_joining_mid_turn_ends_the_goal_contested(tmp_path):
    """A controller that steers on an estimate (the scenario's ``estimator``: the plant's
    body IMU, ``imu`` remapped onto the controller's ``attitude_estimate``) while a
    foreign estimator, a plain rclpy publisher, joins the topic mid-turn with
    well-formed samples (the plant's own, its orientation replaced by the identity: an
    estimate that says the sail never turned). The estimate has one owner: the goal
    ends CONTESTED naming the topic and the foreign node, never NONE steered on the
    forged samples, and no node dies."""
    sent, forger, heard = [], [], []
    with FaultGraph(scenario(estimator=True), tmp_path / "estimate") as fg:
        fg.node.create_subscription(Imu, "/imu", heard.append, 10)
        handle = fg.send_goal()

        def forge_now():
            # Every 50 ms of wall time from the plant's 20th period on.
            if len(fg.applied) < 20 or not heard or (
                    sent and time.monotonic() - sent[-1] < 0.05):
                return
            if not forger:
                forger.append(fg.node.create_publisher(Imu, "/imu", QoSProfile(
                    depth=10, reliability=ReliabilityPolicy.RELIABLE)))
            sample = heard[-1]
            sample.orientation = Quaternion(x=0.0, y=0.0, z=0.0, w=1.0)
            sent.append(time.monotonic())
            forger[0].publish(sample)
        result = fg.result(handle, during=forge_now)
        fg.graph.check()          # raises if any node process has exited
        codes = fg.graph.stop()
    assert sent, "the forger never published"
    assert codes == dict.fromkeys(codes, 0), codes
    assert result.error_code == Reorient.Result.CONTESTED, result.error_msg
    assert "writers on /imu" in result.error_msg and "/fault_probe" in result.error_msg


# -- the recorder -----------------------------------------------------------------------
def test_the_recorder_killed_mid_run_leaves_a_file_readable_to_its_last_chunk(tmp_path):
    recording = tmp_path / "run" / "recording.mcap"
    killed = {}
    with FaultGraph(scenario(), tmp_path / "run",
                    recorder_args=["--output", str(recording), "--flush-every-s", "0.2"]) as fg:
        handle = fg.send_goal()

        def received():
            return int(fg.value("sail/recorder", "messages") or 0)

        def kill_mid_turn():
            # The recorder's status says how many messages it has taken; one it publishes
            # later (1 s of its wall time on: STATUS_EVERY_S) comes after a flush (every
            # 0.2 s), so the file then holds at least the first count. A contract on the
            # recorder's own counts, not on how fast it keeps up.
            if "taken" not in killed and received() >= 1000:
                killed["taken"] = received()
            if "taken" in killed and "at_ns" not in killed and received() > killed["taken"]:
                killed["at_ns"] = max(t for _, t in fg.applied)
                fg.graph.kill("recorder")               # SIGKILL
        result = fg.result(handle, during=kill_mid_turn)
    assert "at_ns" in killed, "the kill did not land mid-turn"
    assert result.error_code == Reorient.Result.NONE, result.error_msg   # the turn went on
    messages = read_mcap(recording)
    assert len(messages) >= killed["taken"]
    counts = read_rosbags(recording.parent)
    assert sum(counts.values()) >= killed["taken"]
    assert counts["/sail_state"] > 0 and counts["/reflectivity_applied"] > 0


def test_a_full_disk_stops_the_recording_with_an_error_and_the_turn_goes_on(tmp_path):
    with tmpfs(tmp_path / "small", "64k") as disk:
        recording = disk / "recording.mcap"
        with FaultGraph(scenario(), tmp_path / "run",
                        recorder_args=["--output", str(recording),
                                       "--flush-every-s", "0.2"]) as fg:
            result = fg.result(fg.send_goal())
            fg.spin_until(lambda: fg.value("sail/recorder", "recording") == "no", 10.0,
                          "the recorder to say it stopped")
            status = fg.diagnostics["sail/recorder"]
            fg.graph.check()
            codes = fg.graph.stop()
        assert result.error_code == Reorient.Result.NONE, result.error_msg
        assert status.level == b"\x02"
        assert "No space left on device" in status.message and str(recording) in status.message
        assert codes["recorder"] == 1 and all(c == 0 for n, c in codes.items() if n != "recorder")
        # What was written is readable up to its last chunk, by both readers.
        messages = read_mcap(recording)
        assert all(log_time >= 0 for _, log_time in messages)
        read_rosbags(disk)


# -- the books on disk ------------------------------------------------------------------
@pytest.mark.parametrize("fault", ["read_only", "full"])
def test_a_checkpoint_disk_fault_is_an_error_and_the_books_go_on(tmp_path, fault, clean_turn):
    with tmpfs(tmp_path / "books", "64k", read_only=fault == "read_only") as disk:
        filler = disk / "filler"
        if fault == "full":
            with open(filler, "wb") as f, contextlib.suppress(OSError):
                f.write(b"\0" * 1024 * 1024)
        path = disk / "books.json"
        sc = scenario(power_monitor={"checkpoint_path": str(path), "checkpoint_every_s": 0.2})
        with FaultGraph(sc, tmp_path / "run") as fg:
            result = fg.result(fg.send_goal())
            fg.spin_until(lambda: int(fg.value("sail/power_monitor", "checkpoint_failures")
                                      or 0) > 1, 10.0, "the monitor to retry its checkpoint")
            status = fg.diagnostics["sail/power_monitor"]
            fg.wait_books_settled(result)
            reference = fg.applied_energy_j(W_S)
            if fault == "full":
                filler.unlink()                       # room again: the retry succeeds
                fg.spin_until(lambda: fg.value("sail/power_monitor", "checkpoint_failures")
                              and fg.diagnostics["sail/power_monitor"].level == b"\x00", 10.0,
                              "the checkpoint to be written again")
                assert path.exists()
            fg.graph.check()
        assert status.level == b"\x02" and "cannot write the checkpoint" in status.message
        assert result.error_code == Reorient.Result.NONE, result.error_msg
        assert math.isfinite(result.energy_j)
        assert result.energy_j == pytest.approx(clean_turn.energy_j, rel=CLEAN_REL)
        assert result.energy_j == pytest.approx(reference, rel=BOOKS_REL)
        assert not [p.name for p in disk.iterdir() if p.name.endswith(".tmp")]


# -- any callback -----------------------------------------------------------------------
class Fragile(GuardedNode):
    """A node whose subscription divides by what it hears and whose timer fails once."""

    def __init__(self, context):
        super().__init__("fragile", context=context)
        self.heard = []
        self.diagnostics = Diagnostics(self, "fragile", "test")
        self.create_subscription(Float64, "fragile_in", self.on_value, 10)
        self.ticks = 0
        self.create_timer(0.05, self.on_tick)

    def on_value(self, msg):
        self.heard.append(1.0 / msg.data)
        self.diagnostics.publish(Time(), 0, "ok", [("heard", len(self.heard))], periodic=True)

    def on_tick(self):
        self.ticks += 1
        if self.ticks == 1:
            raise RuntimeError("first tick")


def test_a_not_early_timer_never_takes_more_calls_than_periods_have_passed(probe):
    """The controller's and the power monitor's once-a-second timers count their calls as
    wall seconds (the announcement's reading window, READING_TICKS), and a realtime
    plant steps a period on each call; rclpy's EventsExecutor released queued timer
    events in bursts on a loaded machine (docs/performance.md). A ``not_early`` timer
    takes no more calls than periods of steady time have passed since it was made, and
    counts the others (``timer_calls_early`` on /diagnostics); a plain timer takes
    every call."""
    node = GuardedNode("early", context=probe.context)
    now_ns = [10**12]
    node.wall_ns = lambda: now_ns[0]                    # the node's steady time, set here
    calls = []
    try:
        timer = node.create_timer(0.2, lambda: calls.append("not_early"), not_early=True,
                                  clock=node.steady)
        timer.callback()                                # before its first period ends
        assert calls == [] and node.early_timer_calls == 1
        now_ns[0] += 200_000_000
        timer.callback()
        now_ns[0] += 50_000_000
        timer.callback()                                # a burst: the period has had one
        assert calls == ["not_early"] and node.early_timer_calls == 2
        now_ns[0] += 150_000_000
        timer.callback()                                # the next period
        assert calls == ["not_early"] * 2
        plain = node.create_timer(0.2, lambda: calls.append("plain"))
        plain.callback()
        plain.callback()
        assert calls == ["not_early"] * 2 + ["plain"] * 2 and node.early_timer_calls == 2
        values = dict(node.health.overlay(0, "ok", [], node.wall_ns())[2])
        assert values["timer_calls_early"] == "2"
        with pytest.raises(ValueError, match="steady clock"):
            node.create_timer(0.2, lambda: None, not_early=True)
    finally:
        node.destroy_node()


def test_a_callback_that_raises_is_counted_at_error_and_the_node_goes_on(probe):
    node = Fragile(probe.context)
    executor = probe.executor_for_test
    executor.add_node(node)
    statuses = []
    probe.create_subscription(DiagnosticArray, "/diagnostics",
                              lambda m: statuses.extend(s for s in m.status
                                                        if s.name == "sail/fragile"), 10)
    pub = probe.create_publisher(Float64, "fragile_in", 10)

    def spin_until(predicate, what):
        end = time.monotonic() + 10.0
        while time.monotonic() < end and not predicate():
            executor.spin_once(timeout_sec=0.02)
        assert predicate(), what
    try:
        spin_until(lambda: node.ticks >= 3, "the timer to go on after it raised")
        spin_until(lambda: pub.get_subscription_count() and probe.count_publishers(
            "/diagnostics"), "the fragile node")
        pub.publish(Float64(data=0.0))                  # ZeroDivisionError in the callback
        spin_until(lambda: node.health.callback_faults == 2, "the second fault")
        pub.publish(Float64(data=4.0))
        spin_until(lambda: node.heard == [0.25], "the next message to be handled")
        spin_until(lambda: statuses and dict((kv.key, kv.value) for kv in statuses[-1].values)
                   .get("heard") == "1", "the status after the next message")
    finally:
        executor.remove_node(node)
        node.destroy_node()
    last = statuses[-1]
    values = {kv.key: kv.value for kv in last.values}
    assert last.level == b"\x02" and "subscription fragile_in raised ZeroDivisionError" \
        in last.message
    assert values["callback_faults"] == "2"


# -- the stop -----------------------------------------------------------------------
CHATTER = """
import sys
from std_msgs.msg import Int64
from sail_ros_common import qos
from sail_ros_common.guarded_node import GuardedNode
from sail_ros_common.node import run

class Chatter(GuardedNode):
    def __init__(self):
        super().__init__("chatter")
        self.pub = self.create_publisher(Int64, "chatter", qos.books_writer())
        self.n = 0
        self.create_timer(0.001, self.tick)

    def tick(self):
        self.n += 1
        self.pub.publish(Int64(data=self.n))

    def destroy_node(self):
        print(f"last {self.n}", flush=True)
        super().destroy_node()

sys.exit(run(Chatter, "chatter"))
"""


def test_sigint_stops_a_node_after_its_readers_have_its_last_samples(probe, tmp_path):
    """A node publishing reliably at 1 kHz is stopped with SIGINT (as the launcher stops
    the graph): it exits 0 and a reliable reader has every sample up to its last."""
    from rclpy.qos import DurabilityPolicy, HistoryPolicy

    heard = []
    probe.create_subscription(Int64, "chatter", lambda m: heard.append(m.data), QoSProfile(
        history=HistoryPolicy.KEEP_ALL, reliability=ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.VOLATILE))
    executor = probe.executor_for_test
    script = tmp_path / "chatter.py"
    script.write_text(CHATTER)
    proc = subprocess.Popen([sys.executable, str(script)], stdout=subprocess.PIPE, text=True)
    try:
        end = time.monotonic() + 20.0
        while len(heard) < 500 and time.monotonic() < end:
            executor.spin_once(timeout_sec=0.02)
        assert len(heard) >= 500, "the chatter was not heard"
        proc.send_signal(signal.SIGINT)
        while proc.poll() is None and time.monotonic() < end + 10.0:
            executor.spin_once(timeout_sec=0.01)
        out, _ = proc.communicate(timeout=10.0)
        last = int(out.split()[-1])
        # What the node's writer had acknowledged before it exited is in this reader's
        # history: take it all. A spin takes one sample; a count of 50 spins left 84 of
        # them untaken beside two CPU burners (5020 heard of 5104), none lost. A sample
        # lost never comes, and the deadline ends the wait.
        deadline = time.monotonic() + 10.0
        while heard[-1] < last and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.01)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 0
    assert heard[-1] == last and heard == list(range(heard[0], last + 1))
