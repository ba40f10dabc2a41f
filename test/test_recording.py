"""Graph tier: `./sail run` records every topic to MCAP and draws its plots from it.

One short closed-loop turn (the 3-D model with the flywheel, 0.1 rad, 2 s periods: 358
periods, about 6 s of wall time) runs through ``run_scenario.main`` exactly as
``./sail run`` does. The recording is then read back with mcap-ros2-support's reader,
which decodes from the schemas in the file and knows nothing of sail_msgs, and checked
against the run's result (the controller's Reorient result over DDS, in summary.json).
"""

import json
import math
import warnings
from pathlib import Path

import numpy as np
import pytest
import yaml
from mcap.reader import make_reader

with warnings.catch_warnings():
    # mcap-ros2-support 0.6 marks its reader module deprecated (with ROS 1's text);
    # read_ros2_messages is still the reader the issue names.
    warnings.simplefilter("ignore", DeprecationWarning)
    from mcap_ros2.reader import read_ros2_messages

from sail_bringup import run_scenario
from sail_core.params import SailParameters
from sail_tools import plots, replay

NS = 1_000_000_000
PERIOD_S = 2.0
SCENARIO = {
    "name": "recording_check", "model": "multibody", "with_flywheel": True,
    "control_period_s": PERIOD_S,
    "goal": {"target": "turn_angle", "turn_angle_rad": 0.1, "strategy": "closed_loop",
             "sector_angle_rad": "pi"},
}
FEEDBACK_EVERY = 10        # controller parameter feedback_every (default)
FILM_SHAPE_EVERY = 10      # plant parameter film_shape_every (default)
# Every topic the graph publishes (README diagram) plus the nodes' own standard ones.
GRAPH_TOPICS = {"/sail_state", "/sail_description", "/imu", "/film_shape", "/reflectivity_cmd",
                "/reflectivity_applied", "/energy", "/clock", "/diagnostics",
                "/reorient/_action/feedback", "/reorient/_action/status", "/rosout",
                "/parameter_events"}
EXACT_REL = 1e-12          # sums of the same float64 values, in the same order
AREA_SUM_REL = 1e-9        # our plain sum against the monitor's compensated sum


def t_ns(stamp) -> int:
    return stamp.sec * NS + stamp.nanosec


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    base = tmp_path_factory.mktemp("recording")
    scenario = base / "recording_check.yaml"
    scenario.write_text(yaml.safe_dump(SCENARIO))
    out = base / "run"
    code = run_scenario.main([str(scenario), "--quiet", "--output", str(out)])
    summary = json.loads((out / "summary.json").read_text())
    assert code == 0, summary
    return summary


@pytest.fixture(scope="module")
def messages(recorded):
    """{topic: [(log_time_ns, decoded)]}, by mcap-ros2-support's reader alone. The action
    feedback is left out: its type name has an '_' (Reorient_FeedbackMessage), which the
    reader's vendored rosidl parser refuses (checked in test_feedback_...)."""
    out = {}
    topics = sorted(GRAPH_TOPICS - {"/reorient/_action/feedback"})
    for m in read_ros2_messages(recorded["recording"], topics=topics):
        out.setdefault(m.channel.topic, []).append((m.log_time_ns, m.ros_msg))
    return out


def turn_window(recorded):
    return 0, round(recorded["turn_time_s"] * NS)


def test_the_file_follows_the_ros2_profile_with_embedded_schemas(recorded):
    path = Path(recorded["recording"])
    assert path.parent == Path(recorded["run_dir"]) and path.name == "recording.mcap"
    with open(path, "rb") as f:
        reader = make_reader(f)
        header, summary = reader.get_header(), reader.get_summary()
    assert header.profile == "ros2"
    topics = {c.topic: c for c in summary.channels.values()}
    assert set(topics) == GRAPH_TOPICS
    for channel in topics.values():
        schema = summary.schemas[channel.schema_id]
        assert channel.message_encoding == "cdr"
        assert schema.encoding == "ros2msg"
        assert yaml.safe_load(channel.metadata["offered_qos_profiles"])   # rosbag2 needs it
    state = summary.schemas[topics["/sail_state"].schema_id]
    assert state.name == "sail_msgs/msg/SailState"
    text = state.data.decode()
    # Every nested type is embedded, in rosbag2's layout.
    for dep in ("std_msgs/msg/Header", "builtin_interfaces/msg/Time",
                "geometry_msgs/msg/Quaternion", "geometry_msgs/msg/Vector3"):
        assert f"{'=' * 80}\nMSG: {dep}\n" in text
    assert text.startswith((Path(__file__).parents[1] / "src/sail_msgs/msg/SailState.msg")
                           .read_text().rstrip("\n"))


def test_counts_and_values_match_the_runs_result(recorded, messages):
    start, end = turn_window(recorded)
    period = round(PERIOD_S * NS)
    periods = (end - start) // period
    assert periods * period == end - start and periods > 50

    # The plant's echo: one report per period of the turn, whose area x time books the
    # energy the controller reported (eq 21: w_s x area x period).
    applied = [m for _, m in messages["/reflectivity_applied"] if t_ns(m.header.stamp) < end]
    assert [t_ns(m.header.stamp) for m in applied] == list(range(start, end, period))
    w_s = SailParameters().switching_power_w_m2
    energy = w_s * sum(m.switched_area_m2 * m.period_s for m in applied)
    assert energy == pytest.approx(recorded["energy_j"], rel=AREA_SUM_REL)
    assert energy > 1e6          # the sector was on: a real turn, not an empty file

    # The power monitor's books at the end instant are the result's energy.
    books = {t_ns(m.header.stamp): m.turn_energy_j for _, m in messages["/energy"]}
    assert books[end] == pytest.approx(recorded["energy_j"], rel=EXACT_REL)

    # One command per period, plus the uniform film commanded at the end.
    cmds = [t_ns(m.header.stamp) for _, m in messages["/reflectivity_cmd"]
            if t_ns(m.header.stamp) <= end]
    assert cmds == list(range(start, end + period, period))

    # Every state of the turn, once each (a state re-published before the first command
    # has the stamp 0); the final rate is the result's.
    states = {t_ns(m.header.stamp): m for _, m in messages["/sail_state"]}
    assert set(range(start, end + period, period)) <= set(states)
    final = states[end]
    rate = math.hypot(final.omega_despun_rad_s.x, final.omega_despun_rad_s.y)
    assert rate == pytest.approx(recorded["final_rate_rad_s"], rel=1e-9)
    assert final.turned_angle_rad == pytest.approx(SCENARIO["goal"]["turn_angle_rad"],
                                                 abs=0.01)    # closed-loop arrival tolerance, rad
    assert final.model == "multibody" and final.has_flywheel

    # The film shape (latched) every FILM_SHAPE_EVERY periods; the clock every period
    # from the first step on (its t = 0 tick is volatile and may precede the recorder).
    film = {t_ns(m.header.stamp) for _, m in messages["/film_shape"]}
    assert set(range(start, end, FILM_SHAPE_EVERY * period)) <= film
    clock = {t_ns(m.clock) for _, m in messages["/clock"]}
    assert set(range(start + period, end + period, period)) <= clock


def test_log_time_is_the_simulated_stamp(recorded, messages):
    for topic in ("/sail_state", "/energy", "/reflectivity_applied", "/imu"):
        assert all(log == t_ns(m.header.stamp) for log, m in messages[topic]), topic
    assert all(log == t_ns(m.clock) for log, m in messages["/clock"])


def test_feedback_decodes_with_the_underscore_fallback(recorded):
    start, end = turn_window(recorded)
    period = round(PERIOD_S * NS)
    with pytest.raises(Exception, match="Reorient_FeedbackMessage"):
        next(iter(read_ros2_messages(recorded["recording"],
                                     topics=["/reorient/_action/feedback"])))
    fb = [m.feedback for _, _, m in replay.read_messages(
        recorded["recording"], ["/reorient/_action/feedback"])]
    # The controller sends feedback after every FEEDBACK_EVERY-th command.
    n = (end - start) // period // FEEDBACK_EVERY
    assert [t_ns(f.time_elapsed) for f in fb] == \
        [(FEEDBACK_EVERY * k - 1) * period for k in range(1, n + 1)]
    assert all(f.remaining_error_rad >= 0 and f.energy_j >= 0 for f in fb)


def test_replay_summary_matches_the_file(recorded, capsys):
    assert replay.main([recorded["recording"], "--json"]) == 0
    s = json.loads(capsys.readouterr().out)
    assert set(s["topics"]) == GRAPH_TOPICS
    assert s["topics"]["/sail_state"]["type"] == "sail_msgs/msg/SailState"
    assert s["turn"]["model"] == "multibody"
    assert s["turn"]["energy_j"] >= recorded["energy_j"]        # books go on after the end


def test_the_run_draws_every_plot_from_its_recording(recorded):
    names = [Path(p).name for p in recorded["plots"]]
    assert names == [f"{n}.png" for n in ("angles", "spin_rate", "momentum",
                                          "power_energy", "film", "commands")]
    import matplotlib.image as mpimg
    for p in recorded["plots"]:
        assert Path(p).parent == Path(recorded["run_dir"]) / "plots"
        with open(p, "rb") as f:
            assert f.read(8) == b"\x89PNG\r\n\x1a\n"
        image = mpimg.imread(p)
        assert image.shape[0] >= 300 and image.shape[1] >= 600    # a drawn figure
        assert np.ptp(image[..., :3]) > 0.5                      # not a blank canvas
    data = plots.load_series(recorded["recording"])
    assert data["state"]["t_s"][0] == 0.0
    assert data["energy"]["turn_energy_j"][-1] >= recorded["energy_j"]
