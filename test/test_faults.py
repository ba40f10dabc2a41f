"""Graph tier, fault injection: real node processes killed, restarted, stalled, fed
hostile messages, given a second command source and a lossy command link.

Each test names the fault; the README's "When things go wrong" tabulates them. The
references: the
energy the plant reported applying (eq 21 summed over ``reflectivity_applied``), the
uncrashed run of the same scenario, and the plant's own safe pattern (zero switched
area).
"""

import math
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest
import rclpy
from builtin_interfaces.msg import Time
from rclpy.qos import QoSProfile, ReliabilityPolicy

from fault_helpers import FaultGraph
from graph_helpers import assert_every_status_ok
from sail_bringup.paths import scenarios_dir
from sail_bringup.run_scenario import Progress, run
from sail_bringup.scenario import load_scenario
from sail_controller.core.goals import Goal
from sail_controller.nodes.controller_node import ControllerNode
from sail_core.params import SailParameters
from sail_dynamics.core.models import make_plant
from sail_dynamics.nodes.plant_node import PlantNode
from sail_msgs.action import Reorient
from sail_msgs.msg import ReflectivityCommand, SailState
from sail_ros_common import conversions as cv
from sail_tools.closed_loop import fly_goal

W_S = 7.0                        # the paper's switching_power_w_m2, W/m^2
ENERGY_REL = 1e-3                # a crash costs no energy: within 0.1 % of the clean run
MISSED = 20                      # periods the plant applies while the power monitor is dead

# A closed-loop turn of the paper model: 0.5 rad, 0.5 s periods (~500 periods, a few
# seconds of wall time), so that a fault can land in the middle of it: a rendezvous every
# period (the controller's max_schedule_s 0; its schedules fly the turn in ~40, in a
# fraction of a second).
TURN = {
    "name": "fault_turn", "model": "paper", "with_flywheel": False, "control_period_s": 0.5,
    "goal": {"target": "turn_angle", "turn_angle_rad": 0.5, "strategy": "closed_loop",
             "sector_angle_rad": "pi"},
    "controller": {"max_schedule_s": 0.0},
}


def scenario(**sections):
    """TURN with ``sections`` merged into its own."""
    sc = {k: (dict(v) if isinstance(v, dict) else v) for k, v in TURN.items()}
    for key, value in sections.items():
        sc[key] = {**sc.get(key, {}), **value} if isinstance(value, dict) else value
    return sc


def applied_times(fg, run_id=None):
    return sorted(t for (run, t) in fg.applied if run_id in (None, run))


def test_power_monitor_kill_9_and_restart_loses_no_energy(tmp_path):
    # Reference run, no crash.
    with FaultGraph(scenario(), tmp_path / "clean") as fg:
        clean = fg.result(fg.send_goal())
    assert clean.error_code == Reorient.Result.NONE, clean.error_msg

    ckpt = tmp_path / "crash" / "books.json"
    crashed = {}

    with FaultGraph(scenario(power_monitor={"checkpoint_path": str(ckpt),
                                            "checkpoint_every_s": 0.2}),
                    tmp_path / "crash") as fg:
        handle = fg.send_goal()

        def crash_mid_turn():
            if not crashed and len(fg.applied) > 150:
                fg.graph.kill("power_monitor")             # kill -9
                crashed["at_period"] = len(fg.applied)
                # The plant runs on meanwhile: wait for periods, not for wall time (the
                # books must come back whole however many the dead monitor missed).
                fg.spin_until(lambda: len(fg.applied) >= crashed["at_period"] + MISSED,
                              30.0, "the plant to run on while the monitor is dead")
                fg.graph.restart("power_monitor")
        result = fg.result(handle, during=crash_mid_turn)
        fg.spin_until(lambda: fg.value("sail/power_monitor", "resumed") not in (None, "no"),
                      20.0, "the restarted monitor's diagnostics")
        replayed = int(fg.value("sail/power_monitor", "periods_replayed"))
        gap = float(fg.value("sail/power_monitor", "gap_s"))
        fg.wait_books_settled(result)
        reference = fg.applied_energy_j(W_S)
    assert crashed, "the crash did not land mid-turn"
    assert result.error_code == Reorient.Result.NONE, result.error_msg
    # Reference 1: the uncrashed run (lockstep: the same history).
    assert result.energy_j == pytest.approx(clean.energy_j, rel=ENERGY_REL)
    # Reference 2: eq (21) over what the plant reported applying in this run.
    assert result.energy_j == pytest.approx(reference, rel=1e-9)
    assert gap == 0.0 and replayed > 0     # history replayed, nothing booked twice


def test_controller_kill_9_leaves_the_plant_safe_and_a_restart_serves_a_new_goal(tmp_path):
    sc = scenario(plant={"command_timeout_s": 2.0, "lockstep_timeout_s": 0.05})
    with FaultGraph(sc, tmp_path) as fg:
        handle = fg.send_goal()
        fg.spin_until(lambda: len(fg.applied) > 100, 30.0, "the turn to be under way")
        # First a stall, as load makes one (a burner round: the watchdog tripped at 31 s
        # and the turn resumed at 34.5 s, before the kill): the controller stopped until
        # the plant's hold policy has run past command_timeout_s and its watchdog says so
        # (a fixed 0.5 s stop raced the turn's end on a fast machine: CI on 25a0f29); the
        # commands resume it.
        controller = fg.graph.procs["controller"]
        os.kill(controller.pid, signal.SIGSTOP)
        try:
            fg.spin_until(lambda: fg.value("sail/plant", "watchdog") == "safe pattern", 30.0,
                          "the plant's watchdog to trip while the controller is stopped")
        finally:
            os.kill(controller.pid, signal.SIGCONT)

        def resumed_after_a_trip():
            safe = [m.source == "" for m in (fg.applied[k] for k in sorted(fg.applied))]
            return True in safe and False in safe[safe.index(True):]
        fg.spin_until(resumed_after_a_trip, 30.0, "the turn to resume after the stall")
        fg.graph.kill("controller")
        killed_at = max(applied_times(fg))
        # The plant's hold policy runs on, and the watchdog takes it to the safe pattern.
        fg.spin_until(lambda: fg.value("sail/plant", "watchdog") == "safe pattern", 30.0,
                      "the plant's watchdog")
        fg.spin_until(lambda: max(applied_times(fg)) > killed_at + 5 * 10**9, 30.0,
                      "periods after the watchdog")
        periods = [fg.applied[k] for k in sorted(fg.applied)]
        safe = [m.switched_area_m2 == 0.0 and m.source == "" for m in periods]
        assert safe[-1], "the safe pattern must hold once the watchdog trips"
        # The safe periods after the last commanded one. Not the first safe period of
        # the run: a controller stalled by load for 4 periods (2 s of simulated time at
        # lockstep_timeout_s = 0.05 s: 0.2 s of wall time) trips the watchdog too, and
        # its next command resumes the turn (a burner round: safe from 31 s, resumed at
        # 34.5 s, killed at 49 s).
        first_safe = len(safe) - safe[::-1].index(False)
        t_safe = periods[first_safe].header.stamp.sec * 10**9 \
            + periods[first_safe].header.stamp.nanosec
        # It trips in the first period that starts more than command_timeout_s = 2 s after
        # the last command (stamped one period before the plant's commanded_to_s: on the
        # 0.5 s grid, exactly 2 s after commanded_to_s), and holds from then to the last
        # period heard, more than 5 s after the kill. That command came before the kill,
        # at most a few periods after the last one this probe had seen (not after it: the
        # plant may have run hold-policy periods, and tripped, while a loaded controller
        # lagged before the kill landed; a burner round: last command 50.5 s, the probe's
        # last period 55 s).
        commanded_to_ns = round(float(fg.value("sail/plant", "commanded_to_s")) * 1e9)
        assert t_safe == commanded_to_ns + 2 * 10**9
        assert t_safe <= killed_at + 2 * 10**9 + 5 * 5 * 10**8
        # The goal of the dead controller: the launcher reports its death; the client
        # ends it with ABORTED rather than wait for ever.
        # The goal of the dead controller ends ABORTED on the client's side, once DDS
        # has noticed the server is gone (its participant lease).
        abandoned = fg.result(handle, timeout_s=60.0)
        assert abandoned.error_code == Reorient.Result.ABORTED
        assert "left the graph" in abandoned.error_msg
        fg.graph.restart("controller")
        result = fg.result(fg.send_goal())
    assert result.error_code == Reorient.Result.NONE, result.error_msg
    assert result.final_error_rad < 0.01        # closed-loop arrival tolerance, rad


def pids_of(executable: str, run_dir) -> list:
    """The processes running ``executable`` (a path's tail) for ``run_dir``."""
    found = []
    for entry in Path("/proc").iterdir():
        try:
            cmdline = (entry / "cmdline").read_bytes().replace(b"\0", b" ").decode()
        except (OSError, ValueError):
            continue
        if executable in cmdline and str(run_dir) in cmdline:
            found.append(int(entry.name))
    return found


def test_a_controller_stopped_again_and_again_leaves_the_schedules_turn_exact(tmp_path):
    """A GNC process that the machine stalls now and then (here SIGSTOP 80 ms of every
    130 ms: far less than the plant's lockstep_timeout_s, 2 s), in the graph `./sail run`
    flies (recorder and markers on). The plant must wait for it: on main, rclpy's
    EventsExecutor ran the plant's lockstep timer 10-80 ms after the step that reset it,
    the plant stepped periods by its hold policy, its watchdog held the safe pattern
    inside the controller's schedules, and the Table 1 turn ended NONE with 4113-4465 kJ
    instead of 4469 kJ (5 of 6 runs; in a burner round, test_graph_turns' Table 1 turn,
    3 runs of 3). Reference: the every-period loop of the same law on the same plant
    core (turn time and final error to the bit, energy to the books' rounding, as
    test_graph_turns::test_table1_pi_through_the_graph_matches_the_paper_core), and
    every node's status OK at the end (the plant's is WARN while its watchdog holds)."""
    sc = load_scenario(scenarios_dir() / "table1_pi.yaml")
    run_dir = tmp_path / sc.name
    stop = threading.Event()

    def stall():
        while not stop.wait(0.05):
            for pid in pids_of("sail_controller/controller", run_dir):
                try:
                    os.kill(pid, signal.SIGSTOP)
                    time.sleep(0.08)
                finally:
                    os.kill(pid, signal.SIGCONT)
    staller = threading.Thread(target=stall, daemon=True)
    staller.start()
    # And a loaded machine, as the burner rounds make it: processes that burn a core each
    # (SAIL_TEST_BURNERS, 2 by default). Main's plant waited right here with 0 or 2 (3
    # runs of 3 each), and failed 2 runs of 3 with 8; the fix passed 3 of 3 with 8.
    burners = [subprocess.Popen([sys.executable, "-c", "while True: pass"])
               for _ in range(int(os.environ.get("SAIL_TEST_BURNERS", "2")))]
    try:
        got = run(sc, run_dir, Progress(enabled=False), record=True)
    finally:
        stop.set()
        staller.join()
        for burner in burners:
            burner.kill()
            burner.wait()
    every = fly_goal(make_plant("paper", SailParameters.from_mapping(sc.parameters), False),
                     Goal(**sc.goal_fields()), sc.control_period_s)
    assert got["error"] == "NONE", got["error_msg"]
    assert_every_status_ok(got)
    assert got["turn_time_s"] == pytest.approx(every.time_s, abs=1e-9)
    assert got["final_error_rad"] == every.final_error_rad
    assert got["energy_j"] == pytest.approx(every.energy_j, rel=1e-9)


def test_a_lockstep_timer_callback_that_comes_early_steps_nothing():
    """The contract under the test above, deterministic: the plant's lockstep timeout
    callback, run right after a step (as rclpy's EventsExecutor ran it, 10-80 ms into a
    2 s wait), steps nothing and is counted; run once lockstep_timeout_s has passed, it
    steps the period by the hold policy. On main it stepped at once."""
    rclpy.init(args=["--ros-args", "-p", "lockstep_timeout_s:=0.2",
                     "-p", "control_period_s:=0.1"])
    try:
        node = PlantNode()
        sail = node.sails[0]
        sail.on_command(command(0))                    # period 0 commanded: stepped
        assert node.time_ns == 100_000_000
        node.on_late()                                 # early: 0.2 s have not passed
        assert (node.time_ns, sail.arbiter.periods_by_hold_policy) == (100_000_000, 0)
        assert node.early_timeouts == 1
        time.sleep(0.25)
        node.on_late()                                 # the wait is over
        assert (node.time_ns, sail.arbiter.periods_by_hold_policy) == (200_000_000, 1)
        node.destroy_node()
    finally:
        rclpy.shutdown()


def test_a_realtime_plant_never_steps_ahead_of_the_wall():
    """realtime mode steps a period on each call of its timer (control_period_s /
    speed_factor of wall time); rclpy's EventsExecutor released queued timer events in
    bursts on a loaded machine (the lockstep test above). A burst must not step the
    simulation ahead of speed_factor times the wall time: no more steps than periods of
    the timer have passed. On main every call stepped."""
    rclpy.init(args=["--ros-args", "-p", "mode:=realtime", "-p", "speed_factor:=1.0",
                     "-p", "control_period_s:=0.1"])
    try:
        node = PlantNode()
        now_ns = [node.wall_ns()]
        node.wall_ns = lambda: now_ns[0]              # the node's steady time, set here
        for _ in range(5):
            node.timer.callback()                       # a burst at the start
        assert node.time_ns == 0 and node.early_timer_calls == 5
        now_ns[0] += 100_000_000                        # one period of wall time
        for _ in range(5):
            node.timer.callback()                       # a burst in the first period
        assert node.time_ns == 100_000_000 and node.early_timer_calls == 9
        now_ns[0] += 100_000_000
        node.timer.callback()
        assert node.time_ns == 200_000_000
        node.destroy_node()
    finally:
        rclpy.shutdown()


def test_a_state_that_comes_before_the_plants_description_is_handled_when_it_comes():
    """The plant's state and its latched sail_description reach the controller on two
    topics, in either order. A state taken before the description was dropped, and a
    lockstep plant, waiting on it, published it again only after lockstep_timeout_s:
    ``./sail run table1_pi --no-record`` stalled 2 s in 4 runs of 5 (rtf ~340 instead of
    ~3400; in 2 of 5 on the main before this stop). The controller now handles that
    state when the description comes. The plant's own messages, handed over by hand in
    that order."""
    rclpy.init(args=["--ros-args", "-p", "use_sim_time:=true"])
    try:
        plant = PlantNode()
        sail = plant.sails[0]
        sent = []
        sail.pub_state.publish = sent.append
        plant.publish_state()
        state = sent[-1]
        description = cv.description_msg(
            sail.plant.params, sail.plant.name, sail.plant.has_flywheel, "lockstep",
            sail.cfg["control_period_s"], 0.0, sail.run_id, sail.cfg["max_schedule_s"])
        controller = ControllerNode()
        controller.on_state(state)                      # before the description: waits
        assert controller.states == 0 and controller.last_state is None
        controller.on_description(description)
        assert controller.states == 1 and controller.last_state is state
        controller.on_description(description)          # read again: nothing more
        assert controller.states == 1
        controller.destroy_node()
        plant.destroy_node()
    finally:
        rclpy.shutdown()


def test_plant_kill_9_and_restart_aborts_the_goal_and_keeps_the_books(tmp_path):
    sc = scenario(plant={"lockstep_timeout_s": 0.05})
    with FaultGraph(sc, tmp_path) as fg:
        handle = fg.send_goal()
        fg.spin_until(lambda: len(fg.applied) > 100, 30.0, "the turn to be under way")
        fg.graph.kill("plant")
        first_run = next(iter(fg.applied))[0]
        fg.graph.restart("plant")
        result = fg.result(handle, timeout_s=60.0)
        assert result.error_code == Reorient.Result.ABORTED
        assert "went back" in result.error_msg
        second = fg.result(fg.send_goal())
        assert second.error_code == Reorient.Result.NONE, second.error_msg
        runs = {run for run, _ in fg.applied}
        fg.spin_until(lambda: fg.value("sail/power_monitor", "plant_runs") == "2", 20.0,
                      "the monitor to see the second plant run")
        fg.spin_for(0.5)
        last = fg.reports[-1]
        upto_ns = last.header.stamp.sec * 10**9 + last.header.stamp.nanosec
        # The first run's reports as the probe has them now, not at the kill: a probe
        # that lagged then still had periods the plant had published (and the monitor
        # booked) on their way (it was 38 periods behind in one run).
        booked_before = fg.applied_energy_j(W_S, first_run)
    second_run = (runs - {first_run}).pop()
    assert len(runs) == 2
    # Conservation of the books across the restart: the monitor's total is the first
    # run's energy plus the second's up to its last report. The probe and the monitor
    # may disagree on the first run's very last period (the plant died publishing it).
    reference = booked_before + fg.applied_energy_j(W_S, second_run, before_ns=upto_ns)
    one_period = max(W_S * m.switched_area_m2 * m.period_s for m in fg.applied.values())
    assert abs(last.energy_j - reference) <= one_period + 1e-9 * reference
    assert last.energy_j > booked_before + second.energy_j - one_period


def command(stamp_ns, **fields):
    msg = ReflectivityCommand()
    msg.header.stamp = Time(sec=stamp_ns // 10**9, nanosec=stamp_ns % 10**9)
    msg.header.frame_id = fields.pop("frame_id", "despun")
    msg.center_azimuth_rad = 0.0
    msg.width_rad = math.pi
    msg.reflectivity_inside = 0.0
    msg.reflectivity_outside = 0.9
    msg.source = "/fault_probe"
    for k, v in fields.items():
        setattr(msg, k, v)
    return msg


def test_hostile_commands_are_refused_counted_and_never_applied(tmp_path):
    with FaultGraph(scenario(), tmp_path, nodes=("plant",)) as fg:
        pub = fg.node.create_publisher(ReflectivityCommand, "reflectivity_cmd",
                                       QoSProfile(depth=50,
                                                  reliability=ReliabilityPolicy.RELIABLE))
        fg.spin_until(lambda: pub.get_subscription_count() > 0, 20.0, "the plant")
        hostile = [
            (command(0, width_rad=float("nan")), "not_finite"),
            (command(0, reflectivity_inside=float("inf")), "not_finite"),
            (command(0, width_rad=7.0), "out_of_range"),
            (command(0, reflectivity_outside=-0.1), "out_of_range"),
            (command(0, frame_id="body"), "frame"),
            (command(10**15), "stamp_future"),
            (command(0, valid_until=Time(sec=0, nanosec=0)), None),   # valid: applied
        ]
        for msg, _ in hostile[:-1]:
            pub.publish(msg)
        fg.spin_until(lambda: fg.value("sail/plant", "refused_total") == str(len(hostile) - 1),
                      20.0, "the refusals to be counted")
        assert fg.applied == {}     # lockstep: nothing refused moved the plant
        for reason in ("not_finite", "out_of_range", "frame", "stamp_future"):
            expected = sum(1 for _, r in hostile if r == reason)
            assert fg.value("sail/plant", f"refused_{reason}") == str(expected)
        pub.publish(hostile[-1][0])
        fg.spin_until(lambda: any(t == 0 for _, t in fg.applied), 20.0,
                      "the valid command to be applied")
        applied = next(iter(fg.applied.values()))
        assert applied.width_rad == math.pi and applied.switched_area_m2 > 0.0


def test_a_second_command_writer_holds_the_plant_safe_until_it_leaves(tmp_path):
    # Before issue 15 the plant refused the rogue's source and said ERROR, but went on
    # applying the first source's commands while two nodes wrote reflectivity_cmd. No
    # hold-policy steps here (a 60 s lockstep timeout): every period is one commanded.
    # (No controller runs; a scenario's state timeout must still exceed the lockstep's.)
    sc = scenario(plant={"lockstep_timeout_s": 60.0}, controller={"state_timeout_s": 61.0})
    with FaultGraph(sc, tmp_path, nodes=("plant",)) as fg:
        qos = QoSProfile(depth=50, reliability=ReliabilityPolicy.RELIABLE)
        first = fg.node.create_publisher(ReflectivityCommand, "reflectivity_cmd", qos)
        fg.spin_until(lambda: first.get_subscription_count() > 0, 20.0, "the plant")
        k = 0

        def periods(n):
            nonlocal k
            for _ in range(n):
                first.publish(command(k * 5 * 10**8))
                fg.spin_until(lambda: len(fg.applied) > k, 20.0, f"period {k}")
                k += 1
            return [fg.applied[key] for key in sorted(fg.applied)][-n:]

        def plant_status():
            return fg.diagnostics.get("sail/plant")

        alone = periods(4)
        rogue_node = rclpy.create_node("rogue", context=fg.context)
        fg.executor.add_node(rogue_node)
        rogue = rogue_node.create_publisher(ReflectivityCommand, "reflectivity_cmd", qos)
        fg.spin_until(lambda: plant_status() and plant_status().level == b"\x02"
                      and "/rogue" in plant_status().message, 20.0, "the ERROR diagnostic")
        message = plant_status().message
        assert "/fault_probe" in message and "/rogue" in message
        msg = command(k * 5 * 10**8)
        msg.source = "/rogue"
        rogue.publish(msg)                        # a second source, same instant
        fg.spin_until(lambda: fg.value("sail/plant", "refused_second_source") == "1", 20.0,
                      "the rogue's command refused")
        contested = periods(4)
        fg.executor.remove_node(rogue_node)
        rogue_node.destroy_node()
        fg.spin_until(lambda: plant_status().level != b"\x02", 20.0,
                      "the plant to see one writer again")
        resumed = periods(4)
    # The probe's pattern switches half the film (switched area > 0); the safe pattern
    # is the uniform film (area 0, source "").
    assert [(m.source, m.switched_area_m2 > 0.0) for m in alone] == [("/fault_probe", True)] * 4
    assert [(m.source, m.switched_area_m2) for m in contested] == [("", 0.0)] * 4
    assert [(m.source, m.switched_area_m2 > 0.0) for m in resumed] == [("/fault_probe", True)] * 4
    assert "writers on /reflectivity_cmd" in message


def test_command_watchdog_holds_the_safe_pattern_and_resumes(tmp_path):
    sc = scenario(plant={"command_timeout_s": 1.0, "lockstep_timeout_s": 0.05})
    with FaultGraph(sc, tmp_path, nodes=("plant",)) as fg:
        pub = fg.node.create_publisher(ReflectivityCommand, "reflectivity_cmd",
                                       QoSProfile(depth=50,
                                                  reliability=ReliabilityPolicy.RELIABLE))
        fg.spin_until(lambda: pub.get_subscription_count() > 0, 20.0, "the plant")
        pub.publish(command(0))
        # No more commands: the hold policy repeats it, then the watchdog trips at 1 s.
        fg.spin_until(lambda: len(fg.applied) >= 6, 20.0, "hold-policy periods")
        areas = [fg.applied[k].switched_area_m2 for k in sorted(fg.applied)]
        assert all(a > 0 for a in areas[:3]) and all(a == 0.0 for a in areas[3:6])
        assert fg.value("sail/plant", "watchdog") == "safe pattern"
        # The resume: the command of the plant's current period. A lockstep plant waits
        # lockstep_timeout_s (50 ms of wall time) for it, then steps on the hold policy,
        # so on a loaded machine the command can miss its period: it is then refused as
        # past (counted), and the next period's is sent, as a controller does at each
        # state. The first one accepted must be applied, never the safe pattern.
        run = next(iter(fg.applied))[0]
        for _ in range(50):
            t_last = max(t for r, t in fg.applied if r == run)
            now = t_last + round(fg.applied[(run, t_last)].period_s * 1e9)
            missed = int(fg.value("sail/plant", "refused_stamp_past") or 0)
            pub.publish(command(now))
            applied = fg.spin_until(lambda: fg.applied.get((run, now)), 20.0,
                                    "the period of the command after the silence")
            if applied.source == "/fault_probe":
                break
            # Held as the safe pattern: only because the command came too late.
            fg.spin_until(lambda: int(fg.value("sail/plant", "refused_stamp_past") or 0)
                          > missed, 20.0, "the late command to be refused")
        else:
            raise AssertionError("50 commands in a row missed their period")
        assert applied.switched_area_m2 > 0.0
        fg.spin_until(lambda: fg.value("sail/plant", "watchdog") == "ok", 20.0,
                      "the watchdog to clear")


def test_a_stalled_plant_clock_ends_the_goal_and_the_graph_recovers(tmp_path):
    # An idle lockstep plant publishes its state again every lockstep_timeout_s (2 s by
    # default), and a goal sent to it waits for that state: the controller's
    # state_timeout_s must be longer, or the second goal below timed out before its
    # first state whenever it came just after one (fresh-clone CI: NO_STATE "stalled at
    # 25.500 s"; helper C: 3 of 11).
    sc = scenario(controller={"state_timeout_s": 1.5}, plant={"lockstep_timeout_s": 0.5})
    with FaultGraph(sc, tmp_path) as fg:
        states = []
        fg.node.create_subscription(SailState, "sail_state", states.append, 10)
        handle = fg.send_goal()
        fg.spin_until(lambda: len(fg.applied) > 50, 30.0, "the turn to be under way")
        plant = fg.graph.procs["plant"]
        os.kill(plant.pid, signal.SIGSTOP)      # simulated time stops
        try:
            t0 = time.monotonic()
            result = fg.result(handle, timeout_s=30.0)
            stalled_s = time.monotonic() - t0
        finally:
            os.kill(plant.pid, signal.SIGCONT)
        # NO_STATE: the input it needs stopped (Reorient.action), named in the message.
        assert result.error_code == Reorient.Result.NO_STATE
        assert "no sail state" in result.error_msg and "stalled" in result.error_msg
        assert stalled_s < 1.5 + 2.0 + 1.0      # the timeout, the check period, slack
        # The second goal goes to a live plant: one that publishes its states again (a
        # goal sent as it woke, its backlog of the stop still being worked through, saw
        # no state for 2.5 s in a loaded fresh-clone CI: NO_STATE).
        heard = len(states)
        fg.spin_until(lambda: len(states) >= heard + 2, 20.0, "the plant's states again")
        again = fg.result(fg.send_goal())
    assert again.error_code == Reorient.Result.NONE, again.error_msg


def test_a_lossy_command_link_still_completes_with_exact_books(tmp_path):
    # The controller's commands pass through a relay that drops every third one; the
    # lockstep plant's hold policy covers the lost periods.
    sc = scenario(plant={"lockstep_timeout_s": 0.05})
    with FaultGraph(sc, tmp_path, nodes=("plant", "power_monitor")) as fg:
        with fg.controller_through_relay(lambda msg, k: (k + 1) % 3):
            result = fg.result(fg.send_goal(), timeout_s=120.0)
            fg.wait_books_settled(result)
            held = int(fg.value("sail/plant", "periods_by_hold_policy") or 0)
            total = float(fg.value("sail/power_monitor", "energy_j"))
    assert result.error_code == Reorient.Result.NONE, result.error_msg
    assert held > 0                                   # commands really were lost
    # The books are those of what was applied, lost commands or not.
    assert total == pytest.approx(fg.applied_energy_j(W_S), rel=1e-9)
