"""Recorder definitions, replay errors and the progress display, without a graph.

Messages are built and serialized without a context (rclpy.serialization) and decoded
by mcap-ros2-support from the definition the recorder would embed: that decoder knows
nothing of our packages, so a definition that lacks a nested type or misorders a field
fails here.
"""

import io
import math
from pathlib import Path

import pytest
from builtin_interfaces.msg import Duration
from mcap_ros2._dynamic import generate_dynamic
from rclpy.serialization import serialize_message

from sail_bringup.run_scenario import Progress
from sail_msgs.action import Reorient
from sail_msgs.msg import EnergyReport, FilmShape, SailState
from sail_tools import recorder, recording, replay, ros2msg

NS = 1_000_000_000


def decode(type_name: str, msg):
    return generate_dynamic(type_name, recorder.full_definition(type_name))[type_name](
        serialize_message(msg))


def test_full_definition_embeds_each_nested_type_once_in_rosbag2_layout():
    """rosbag2 Jazzy's LocalMessageDefinitionSource: the file's text, then each nested
    type once, depth first, each type's dependencies sorted, named as its field names it,
    after "\\n" and the two-line delimiter."""
    text = recorder.full_definition("sail_msgs/msg/SailState")
    blocks = text.split("\n" + "=" * 80 + "\n")
    names = [b.splitlines()[0] for b in blocks[1:]]
    assert names == ["MSG: geometry_msgs/Quaternion", "MSG: geometry_msgs/Vector3",
                     "MSG: std_msgs/Header", "MSG: builtin_interfaces/Time"]
    own = Path(__file__).resolve().parents[2] / "sail_msgs" / "msg" / "SailState.msg"
    assert blocks[0] == own.read_text()      # the file as it is, its last newline kept


def test_dependencies_skip_primitives_constants_arrays_and_bounds():
    text = ("uint8 CAUSE_NONE = 0\nfloat64[] radius_m  # m\nstring<=8 name\n"
            "geometry_msgs/Vector3[3] axes\nHeaderless[<=2] local\n# comment only\n")
    assert ros2msg.dependencies("pkg/msg/X", text) == ["geometry_msgs/Vector3", "pkg/Headerless"]
    assert ros2msg.dependencies("pkg/action/A_Feedback", "Local x\n") == ["pkg/action/Local"]


def test_sail_state_round_trips_through_the_embedded_definition():
    msg = SailState(model="multibody", has_flywheel=True, spin_rate_rad_s=0.99,
                    sun_angle_rad=0.25, turned_angle_rad=0.5, film_edge_deflection_m=1.5e-3)
    msg.header.stamp.sec, msg.header.stamp.nanosec = 677, 400_000_000
    msg.q_despun_to_inertial.x, msg.q_despun_to_inertial.w = 0.6, 0.8
    msg.momentum_total_n_m_s.y = -140.0
    got = decode("sail_msgs/msg/SailState", msg)
    assert (got.model, got.has_flywheel) == ("multibody", True)
    assert (got.header.stamp.sec, got.header.stamp.nanosec) == (677, 400_000_000)
    assert (got.q_despun_to_inertial.x, got.q_despun_to_inertial.w) == (0.6, 0.8)
    assert got.momentum_total_n_m_s.y == -140.0 and got.turned_angle_rad == 0.5
    assert recorder.cdr_stamp_ns(serialize_message(msg)) == 677 * NS + 400_000_000


def test_a_marker_arrays_stamp_is_read_from_its_first_marker_without_deserializing():
    """What ``./sail run`` reads of each ``sail_markers`` array (the runner's wait for the
    last one): the first marker's ``header.stamp``, as the message itself holds it."""
    from visualization_msgs.msg import Marker, MarkerArray

    from sail_tools.cdr import FIRST_ELEMENT, cdr_stamp_ns
    first, second = Marker(), Marker()
    first.header.stamp.sec, first.header.stamp.nanosec = 3268, 5
    second.header.stamp.sec = 1
    data = serialize_message(MarkerArray(markers=[first, second]))
    assert cdr_stamp_ns(data, FIRST_ELEMENT) == 3268 * NS + 5
    assert cdr_stamp_ns(serialize_message(MarkerArray()), FIRST_ELEMENT) is None


def test_film_shape_and_energy_arrays_and_constants_decode():
    film = FilmShape(cause=FilmShape.CAUSE_TURN, radius_m=[5.0, 15.0, 25.0],
                     deflection_m=[0.0, 1e-3, 4e-3], deflection_angle_rad=[0.0, 1e-4, 2e-4])
    got = decode("sail_msgs/msg/FilmShape", film)
    assert got.cause == FilmShape.CAUSE_TURN
    assert list(got.deflection_m) == [0.0, 1e-3, 4e-3]
    energy = decode("sail_msgs/msg/EnergyReport", EnergyReport(power_w=6597.3,
                                                               turn_energy_j=4.5e6))
    assert (energy.power_w, energy.turn_energy_j) == (6597.3, 4.5e6)


def test_action_feedback_definition_is_the_goal_id_and_the_feedback_section():
    name = "sail_msgs/action/Reorient_FeedbackMessage"
    text = recorder.full_definition(name)
    assert text.startswith("unique_identifier_msgs/UUID goal_id\nReorient_Feedback feedback\n")
    assert "MSG: sail_msgs/action/Reorient_Feedback\n" in text
    assert recorder.message_class(name) is Reorient.Impl.FeedbackMessage
    msg = Reorient.Impl.FeedbackMessage()
    msg.goal_id.uuid = list(range(16))
    msg.feedback.remaining_error_rad = 0.25
    msg.feedback.phase = Reorient.Feedback.PHASE_COAST
    msg.feedback.time_elapsed = Duration(sec=12, nanosec=5)
    with pytest.raises(Exception, match="invalid message name"):
        generate_dynamic(name, text)         # mcap-ros2-support's parser refuses the '_'
    decoders = generate_dynamic(recording._without_underscores(name),
                                recording._tolerant_text(text))
    got = decoders["sail_msgs/action/ReorientFeedbackMessage"](serialize_message(msg))
    assert list(got.goal_id.uuid) == list(range(16))
    assert (got.feedback.remaining_error_rad, got.feedback.phase) == (0.25,
                                                                  Reorient.Feedback.PHASE_COAST)
    assert (got.feedback.time_elapsed.sec, got.feedback.time_elapsed.nanosec) == (12, 5)


def test_unknown_types_are_named():
    with pytest.raises(recorder.DefinitionError, match="no_such_pkg"):
        recorder.full_definition("no_such_pkg/msg/Thing")
    with pytest.raises(recorder.DefinitionError, match="sail_msgs/msg/Nope"):
        recorder.full_definition("sail_msgs/msg/Nope")


def test_replay_names_a_missing_a_foreign_and_an_unfinished_file(tmp_path, capsys):
    assert replay.main([str(tmp_path / "none.mcap")]) == 2
    assert "none.mcap: no such file" in capsys.readouterr().err
    text = tmp_path / "notes.mcap"
    text.write_text("not a recording")
    assert replay.main([str(text)]) == 2
    assert "not an MCAP file" in capsys.readouterr().err
    # A writer that never finished (a recorder killed by SIGKILL): no summary section.
    from mcap.writer import Writer
    cut = tmp_path / "cut.mcap"
    with open(cut, "wb") as f:
        w = Writer(f)
        w.start(profile="ros2")
        f.flush()
    assert replay.main([str(cut)]) == 2
    assert "cut.mcap" in capsys.readouterr().err


class _Log(io.StringIO):
    def isatty(self):
        return False


def _feedback(t_s: float, error_rad: float) -> Reorient.Feedback:
    fb = Reorient.Feedback(remaining_error_rad=error_rad, power_w=6597.3, phase="accelerate")
    fb.time_elapsed = Duration(sec=int(t_s), nanosec=round((t_s % 1) * 1e9))
    return fb


def test_progress_logs_a_line_at_least_every_tenth_of_the_expected_time():
    # An open-loop turn: theta grows as t^2, so the error's first tenth takes 32 % of
    # the time. Table 1, lambda = pi: 677.3 s (paper core); feedback every 1 s.
    turn_s, log = 677.3, _Log()
    progress = Progress(True, log, expected_time_s=turn_s)
    times = [t for t in range(1, 678)]
    for t in times:
        progress.update(_feedback(t, 1.0 - (t / turn_s) ** 2), 1.0)
    stamps = [float(line.split("t=")[1].split()[0]) for line in log.getvalue().splitlines()]
    gaps = [b - a for a, b in zip([0.0] + stamps, stamps + [turn_s])]
    assert max(gaps) <= 0.1 * turn_s + 1.0      # + one feedback period
    assert 10 <= len(stamps) <= 21               # a tenth of time or of error: no flood
    assert "error= 0.00000 rad" not in log.getvalue().splitlines()[0]


def test_progress_without_an_expected_time_logs_tenths_of_the_error():
    log = _Log()
    progress = Progress(True, log)
    for k in range(101):
        progress.update(_feedback(k, 1.0 - k / 100), 1.0)
    assert len(log.getvalue().splitlines()) == 11      # 0 %, 10 %, ..., 100 %
    assert math.isclose(float(log.getvalue().splitlines()[5].split("error=")[1].split()[0]),
                        0.5)


def test_window_mean_of_a_pulsing_sector_is_its_duty_cycle_power():
    import numpy as np

    from sail_tools.plots import window_mean

    # 1000 periods of 1 s, the sector on every other period at 6597.3 W (Table 1, pi).
    t = np.arange(1001, dtype=float)
    power = np.where(np.arange(1000) % 2 == 0, 6597.3, 0.0)
    energy = np.concatenate([[0.0], np.cumsum(power)])
    centres, mean_w = window_mean(t, energy, windows=100)
    assert len(centres) == 100
    np.testing.assert_allclose(mean_w, 6597.3 / 2, rtol=1e-12)
    np.testing.assert_allclose(centres[:2], [5.0, 15.0])
