"""Graph tier: `./sail run` writes a bag directory that the ecosystem's own readers open,
and draws its plots from it.

One short closed-loop turn (the 3-D model with the flywheel, 0.1 rad, 2 s periods: 358
periods, about 6 s of wall time) runs through ``run_scenario.main`` exactly as
``./sail run`` does. Its recording is then decoded, every message of it, by readers that
know nothing of our packages and decode from the schemas in the file alone:

- Foxglove's TypeScript libraries (``@mcap/core``, ``@foxglove/rosmsg`` with
  ``ros2: true``, ``@foxglove/rosmsg2-serialization``), as the Foxglove app does
  (``test/foxglove_decode.mjs``, run by Node.js);
- ``rosbags``, from the bag directory (``metadata.yaml``) and from the bare MCAP file;

and what each decodes is checked against the run's result (the controller's Reorient
result over DDS, in summary.json) and the eq (21) books.
"""

import dataclasses
import json
import math
import re
import subprocess
import warnings
from pathlib import Path

import numpy as np
import pytest
import yaml
from mcap.reader import make_reader

with warnings.catch_warnings():
    # mcap-ros2-support 0.6 marks its reader module deprecated (with ROS 1's text).
    warnings.simplefilter("ignore", DeprecationWarning)
    from mcap_ros2.reader import read_ros2_messages

from sail_bringup import run_scenario
from sail_core import attitude
from sail_core.params import SailParameters
from sail_ros_common import qos
from sail_tools import plots, replay

ROOT = Path(__file__).resolve().parents[1]
NS = 1_000_000_000
PERIOD_S = 2.0
SCENARIO = {
    "name": "recording_check", "model": "multibody", "with_flywheel": True,
    "control_period_s": PERIOD_S,
    "goal": {"target": "turn_angle", "turn_angle_rad": 0.1, "strategy": "closed_loop",
             "sector_angle_rad": "pi"},
    # /tf every other state, and at each array (10 s: every other one off the 4 s grid);
    # 4 rad a step at the spin's 1 rad/s, past what a viewer interpolates right (the node
    # warns), but what a rate through the scenario's markers: section does is the point.
    "markers": {"tf_period_s": 4.0},
    # A rendezvous every period (the controller's max_schedule_s 0): the counts below are
    # one state, command and applied report a period.
    "controller": {"max_schedule_s": 0.0},
}
FEEDBACK_EVERY = 10        # controller parameter feedback_every (default)
FILM_SHAPE_EVERY = 10      # plant parameter film_shape_every (default)
IMU_EVERY = 10             # plant imu_every in a run without an estimator
#                            (sail_bringup.scenario.IMU_TELEMETRY_EVERY)
# Every topic the graph publishes (README diagram) plus the nodes' own standard ones.
GRAPH_TOPICS = {"/sail_state", "/sail_description", "/imu", "/film_shape", "/reflectivity_cmd",
                "/reflectivity_applied", "/energy", "/energy_session", "/clock", "/diagnostics",
                "/reorient/_action/feedback", "/reorient/_action/status", "/rosout",
                "/parameter_events", "/sail_markers", "/tf"}
MARKERS_PERIOD_S = 10.0    # markers node parameter markers_period_s (config/markers.yaml)
TF_PERIOD_S = SCENARIO["markers"]["tf_period_s"]
EXACT_REL = 1e-12          # sums of the same float64 values, in the same order
AREA_SUM_REL = 1e-9        # our plain sum against the monitor's compensated sum
QOS_POLICIES = {"history": {"keep_last", "keep_all", "system_default", "unknown"},
                "reliability": {"reliable", "best_effort", "system_default", "unknown"},
                "durability": {"volatile", "transient_local", "system_default", "unknown"},
                "liveliness": {"automatic", "manual_by_topic", "system_default", "unknown"}}


def t_ns(stamp) -> int:
    return stamp["sec"] * NS + stamp["nanosec"]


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
def mcap_summary(recorded):
    with open(recorded["recording"], "rb") as f:
        reader = make_reader(f)
        return reader.get_header(), reader.get_summary()


@pytest.fixture(scope="module")
def foxglove(recorded, tmp_path_factory):
    """What Foxglove's libraries decode: {"channels": {...}, "messages": {topic: [...]}}."""
    out = tmp_path_factory.mktemp("foxglove") / "decoded.json"
    done = subprocess.run(["node", str(ROOT / "test" / "foxglove_decode.mjs"),
                           recorded["recording"], str(out)], cwd=ROOT,
                          capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    return json.loads(out.read_text())


def _plain(value):
    """A rosbags message as the dicts and lists Foxglove's reader gives."""
    if dataclasses.is_dataclass(value):
        return {f.name: _plain(getattr(value, f.name)) for f in dataclasses.fields(value)}
    if isinstance(value, (list, tuple, np.ndarray)):
        return [_plain(v) for v in value]
    return value.item() if isinstance(value, np.generic) else value


def _rosbags_decode(path):
    from rosbags.highlevel import AnyReader

    out, counts = {}, {}
    with AnyReader([Path(path)]) as reader:
        for connection in reader.connections:
            counts[connection.topic] = connection.msgcount
        for connection, log_time, raw in reader.messages():
            decoded = _plain(reader.deserialize(raw, connection.msgtype))
            out.setdefault(connection.topic, []).append((log_time, decoded))
    return out, counts


@pytest.fixture(scope="module", params=["foxglove", "rosbags_bag_dir", "rosbags_file"])
def decoded(request, recorded, foxglove):
    """``{topic: [(log_time_ns, message as dicts)]}`` as each reader decodes the run."""
    if request.param == "foxglove":
        return {topic: [(int(t), m) for t, m in msgs]
                for topic, msgs in foxglove["messages"].items()}
    path = recorded["run_dir"] if request.param == "rosbags_bag_dir" else recorded["recording"]
    return _rosbags_decode(path)[0]


def turn_window(recorded):
    return 0, round(recorded["turn_time_s"] * NS)


def test_the_run_folder_is_a_bag_directory_in_rosbag2s_layout(recorded, mcap_summary):
    header, summary = mcap_summary
    assert header.profile == "ros2"
    topics = {c.topic: c for c in summary.channels.values()}
    assert set(topics) == GRAPH_TOPICS
    meta = yaml.safe_load((Path(recorded["run_dir"]) / "metadata.yaml").read_text())
    info = meta["rosbag2_bagfile_information"]
    assert (info["version"], info["storage_identifier"], info["ros_distro"]) == \
        (9, "mcap", "jazzy")
    assert info["relative_file_paths"] == ["recording.mcap"]
    # metadata.yaml says what the MCAP holds: its channels, types and counts.
    counts = summary.statistics.channel_message_counts
    listed = {t["topic_metadata"]["name"]: t for t in info["topics_with_message_count"]}
    assert set(listed) == GRAPH_TOPICS
    for topic, channel in topics.items():
        entry = listed[topic]
        assert entry["message_count"] == counts.get(channel.id, 0), topic
        assert entry["topic_metadata"]["type"] == summary.schemas[channel.schema_id].name
        assert entry["topic_metadata"]["serialization_format"] == channel.message_encoding \
            == "cdr"
        assert entry["topic_metadata"]["offered_qos_profiles"] == \
            channel.metadata["offered_qos_profiles"]
        assert re.fullmatch(r"RIHS01_[0-9a-f]{64}",
                            entry["topic_metadata"]["type_description_hash"]), topic
    assert info["message_count"] == sum(counts.values()) == summary.statistics.message_count
    assert info["files"][0]["message_count"] == info["message_count"]
    assert info["duration"]["nanoseconds"] == (summary.statistics.message_end_time
                                               - summary.statistics.message_start_time)
    assert [m.name for m in summary.metadata_indexes] == ["rosbag2"]


def test_offered_qos_is_in_jazzys_form_and_names_the_publishers_profiles(mcap_summary):
    _header, summary = mcap_summary
    topics = {c.topic: c for c in summary.channels.values()}
    for topic, channel in topics.items():
        profiles = yaml.safe_load(channel.metadata["offered_qos_profiles"])
        assert profiles, topic
        for p in profiles:
            for key, allowed in QOS_POLICIES.items():
                assert p[key] in allowed, (topic, key, p[key])
            for key in ("deadline", "lifespan", "liveliness_lease_duration"):
                assert set(p[key]) == {"sec", "nsec"} and 0 <= p[key]["nsec"] < NS
    # The plant's latched state: sail_ros_common.qos.LATCHED, as its one publisher offers.
    (state,) = yaml.safe_load(topics["/sail_state"].metadata["offered_qos_profiles"])
    assert state["reliability"] == qos.LATCHED.reliability.name.lower() == "reliable"
    assert state["durability"] == qos.LATCHED.durability.name.lower() == "transient_local"
    # Unset durations are RMW_DURATION_INFINITE (2^63 - 1 ns) as rosbag2 writes it.
    assert state["deadline"]["sec"] * NS + state["deadline"]["nsec"] == 2**63 - 1


def test_schemas_name_their_nested_types_as_the_fields_do(mcap_summary):
    """rosbag2 Jazzy writes ``MSG: std_msgs/Header`` for a field ``std_msgs/Header
    header``; ``MSG: std_msgs/msg/Header`` is what made Foxglove fail on 9 topics."""
    _header, summary = mcap_summary
    separator = "\n" + "=" * 80 + "\nMSG: "
    for schema in summary.schemas.values():
        assert schema.encoding == "ros2msg"
        blocks = schema.data.decode().split(separator)
        names = [b.split("\n", 1)[0] for b in blocks[1:]]
        assert len(names) == len(set(names)), schema.name
        for name in names:
            assert re.fullmatch(r"[a-z0-9_]+/(action/)?[A-Za-z0-9_]+", name), (schema.name, name)
    state = next(s for s in summary.schemas.values() if s.name == "sail_msgs/msg/SailState")
    own = (ROOT / "src/sail_msgs/msg/SailState.msg").read_text()
    assert state.data.decode().startswith(own + separator)


def test_foxglove_decodes_every_message(recorded, foxglove, mcap_summary):
    _header, summary = mcap_summary
    counts = summary.statistics.channel_message_counts
    by_topic = {c.topic: counts.get(c.id, 0) for c in summary.channels.values()}
    assert foxglove["profile"] == "ros2"
    assert set(foxglove["channels"]) == GRAPH_TOPICS
    for topic, channel in foxglove["channels"].items():
        assert channel["errors"] == [], (topic, channel["schema"], channel["errors"])
        assert channel["count"] == by_topic[topic], topic
    assert sum(c["count"] for c in foxglove["channels"].values()) == \
        summary.statistics.message_count


def test_rosbags_decodes_every_message_from_the_bag_and_the_file(recorded, mcap_summary):
    _header, summary = mcap_summary
    counts = summary.statistics.channel_message_counts
    by_topic = {c.topic: counts.get(c.id, 0) for c in summary.channels.values()}
    for path in (recorded["run_dir"], recorded["recording"]):
        messages, listed = _rosbags_decode(path)
        assert listed == by_topic, path
        assert {t: len(m) for t, m in messages.items()} == \
            {t: n for t, n in by_topic.items() if n}, path


def test_counts_and_values_match_the_runs_result(recorded, decoded):
    start, end = turn_window(recorded)
    period = round(PERIOD_S * NS)
    periods = (end - start) // period
    assert periods * period == end - start and periods > 50

    # The plant's echo: one report per period of the turn, whose area x time books the
    # energy the controller reported (eq 21: w_s x area x period).
    applied = [m for _, m in decoded["/reflectivity_applied"] if t_ns(m["header"]["stamp"]) < end]
    assert [t_ns(m["header"]["stamp"]) for m in applied] == list(range(start, end, period))
    w_s = SailParameters().switching_power_w_m2
    energy = w_s * sum(m["switched_area_m2"] * m["period_s"] for m in applied)
    assert energy == pytest.approx(recorded["energy_j"], rel=AREA_SUM_REL)
    assert energy > 1e6          # the sector was on: a real turn, not an empty file

    # The power monitor's books at the end instant are the result's energy.
    books = {t_ns(m["header"]["stamp"]): m["turn_energy_j"] for _, m in decoded["/energy"]}
    assert books[end] == pytest.approx(recorded["energy_j"], rel=EXACT_REL)

    # One command per period, plus the uniform film commanded at the end. A command may
    # be sent again for the state the plant published again while it waited for it
    # (lockstep_timeout_s: a fresh-clone CI recorded the first one twice): the same
    # command, never a second one for a period.
    sent = [(t_ns(m["header"]["stamp"]), m) for _, m in decoded["/reflectivity_cmd"]
            if t_ns(m["header"]["stamp"]) <= end]
    by_stamp = {}
    for stamp, m in sent:
        assert by_stamp.setdefault(stamp, m) == m, stamp
    assert sorted(by_stamp) == list(range(start, end + period, period))

    # Every state of the turn, once each (a state re-published before the first command
    # has the stamp 0); the final rate is the result's.
    states = {t_ns(m["header"]["stamp"]): m for _, m in decoded["/sail_state"]}
    assert set(range(start, end + period, period)) <= set(states)
    final = states[end]
    rate = math.hypot(final["omega_despun_rad_s"]["x"], final["omega_despun_rad_s"]["y"])
    assert rate == pytest.approx(recorded["final_rate_rad_s"], rel=1e-9)
    assert final["turned_angle_rad"] == pytest.approx(SCENARIO["goal"]["turn_angle_rad"],
                                                      abs=0.01)   # closed-loop arrival, rad
    assert final["model"] == "multibody" and final["has_flywheel"]

    # The film shape (latched) every FILM_SHAPE_EVERY periods; the clock every period
    # from the first step on (its t = 0 tick is volatile and may precede the recorder).
    film = {t_ns(m["header"]["stamp"]) for _, m in decoded["/film_shape"]}
    assert set(range(start, end, FILM_SHAPE_EVERY * period)) <= film
    clock = {t_ns(m["clock"]) for _, m in decoded["/clock"]}
    assert set(range(start + period, end + period, period)) <= clock
    # The IMU is telemetry here (nothing steers on it): every IMU_EVERY periods from the
    # first to the end (t = 0 may come again while the plant waits for the first command).
    imu = sorted({t_ns(m["header"]["stamp"]) for _, m in decoded["/imu"]})
    assert imu and imu[0] <= IMU_EVERY * period
    assert imu == list(range(imu[0], imu[-1] + 1, IMU_EVERY * period))
    assert imu[0] % (IMU_EVERY * period) == 0
    assert imu[-1] > end - IMU_EVERY * period

    # The action's feedback after every FEEDBACK_EVERY-th command, and its status: the
    # goal succeeded (action_msgs/GoalStatus STATUS_SUCCEEDED = 4).
    fb = [m["feedback"] for _, m in decoded["/reorient/_action/feedback"]]
    n = (end - start) // period // FEEDBACK_EVERY
    assert [t_ns(f["time_elapsed"]) for f in fb] == \
        [(FEEDBACK_EVERY * k - 1) * period for k in range(1, n + 1)]
    assert fb[-1]["energy_j"] <= recorded["energy_j"] and fb[-1]["remaining_error_rad"] >= 0
    last_status = decoded["/reorient/_action/status"][-1][1]["status_list"]
    assert [s["status"] for s in last_status] == [4]


def test_log_time_is_the_simulated_stamp(recorded, decoded):
    for topic in ("/sail_state", "/energy", "/reflectivity_applied", "/imu"):
        assert all(log == t_ns(m["header"]["stamp"]) for log, m in decoded[topic]), topic
    assert all(log == t_ns(m["clock"]) for log, m in decoded["/clock"])


def test_mcap_ros2_support_reads_the_feedback_with_the_underscore_fallback(recorded):
    """mcap-ros2-support 0.6's parser refuses ``_`` in a type name, which rosidl gives
    every action type; ``./sail replay`` and the plots read it with the fallback of
    :func:`sail_tools.recording.decoder_factory`."""
    with pytest.raises(Exception, match="Reorient_FeedbackMessage"):
        next(iter(read_ros2_messages(recorded["recording"],
                                     topics=["/reorient/_action/feedback"])))
    fb = [m.feedback for _, _, m in replay.read_messages(
        recorded["recording"], ["/reorient/_action/feedback"])]
    assert len(fb) == (round(recorded["turn_time_s"] / PERIOD_S)) // FEEDBACK_EVERY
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


def _vec(p) -> np.ndarray:
    return np.array([p["x"], p["y"], p["z"]])


def _quat(q) -> np.ndarray:
    return np.array([q["x"], q["y"], q["z"], q["w"]])


def test_the_markers_show_the_film_and_the_axes_of_each_state(recorded, decoded):
    """Each marker array against the state and the held pattern of its stamp: the
    low-reflectivity panels are the sector's (floor(lambda/Delta) or one more, centred on
    the commanded azimuth within a panel: the quantisation rule of
    sail_dynamics.core.switching), the spin axis is z_B of the state's attitude, the /tf
    carries the attitude and the spin phase, and the target axis is where the closed
    loop arrived."""
    params = SailParameters()
    delta = 2 * math.pi / params.panel_count
    states = {t_ns(m["header"]["stamp"]): m for _, m in decoded["/sail_state"]}
    applied = {t_ns(m["header"]["stamp"]): m for _, m in decoded["/reflectivity_applied"]}
    arrays = [m["markers"] for _, m in decoded["/sail_markers"]]
    stamps = [t_ns(a[0]["header"]["stamp"]) for a in arrays]
    period = round(MARKERS_PERIOD_S * NS)
    assert stamps == list(range(0, stamps[-1] + 1, period))
    assert stamps[-1] >= round(recorded["turn_time_s"] * NS) - period
    sector_seen = 0
    for stamp, markers in zip(stamps, arrays):
        by_ns = {m["ns"]: m for m in markers}
        assert {m["header"]["frame_id"] for m in markers} == {"inertial", "despun", "body"}
        state, held = states[stamp], applied[stamp]
        film = by_ns["film"]
        assert film["header"]["frame_id"] == "despun" and film["type"] == 11  # TRIANGLE_LIST
        points = np.array([[q["x"], q["y"], q["z"]] for q in film["points"]])
        colours = np.array([[c["r"], c["g"], c["b"]] for c in film["colors"]])
        assert len(points) == 6 * params.panel_count
        radii = np.hypot(points[:, 0], points[:, 1])
        assert np.allclose(radii.min(), params.hub_radius_m) and \
            np.allclose(radii.max(), params.film_radius_m)
        # A panel is low when its colour is the darker of the two drawn.
        panel_colour = colours[::6].sum(axis=1)
        low = panel_colour < panel_colour.max() - 1e-9
        if held["width_rad"] > 0 and held["reflectivity_inside"] < held["reflectivity_outside"]:
            sector_seen += 1
            n = int(low.sum())
            assert math.floor(held["width_rad"] / delta) <= n <= \
                math.floor(held["width_rad"] / delta) + 1
            centre = points.reshape(-1, 6, 3)[low].mean(axis=(0, 1))
            off = math.remainder(math.atan2(centre[1], centre[0])
                                 - held["center_azimuth_rad"], 2 * math.pi)
            assert abs(off) <= delta, (stamp, off)
        else:
            assert not low.any()
        z_b = attitude.rotate(_quat(state["q_despun_to_inertial"]), [0.0, 0.0, 1.0])
        arrow = by_ns["spin_axis"]["points"]
        direction = _vec(arrow[1]) - _vec(arrow[0])
        assert np.allclose(direction / np.linalg.norm(direction), z_b, atol=1e-12)
    assert sector_seen > 3
    # /tf every TF_PERIOD_S and at each array's stamp, nothing else, from the first the
    # recorder heard (volatile: it may have matched the markers node's writer after the
    # first state, which a waiting plant publishes again) to the last array; inertial ->
    # despun is the attitude, despun -> body the spin phase.
    transformed = {t_ns(tf["transforms"][0]["header"]["stamp"]) for _, tf in decoded["/tf"]}
    first, tf_ns = min(transformed), round(TF_PERIOD_S * NS)
    assert first <= tf_ns
    window = range(first, stamps[-1] + 1)
    assert {t for t in transformed if t in window} == \
        {t for t in range(0, stamps[-1] + 1, tf_ns) if t in window} | \
        {t for t in stamps if t in window}
    assert any(t % tf_ns for t in stamps if t in window)
    for _, tf in decoded["/tf"]:
        first, second = tf["transforms"]
        stamp = t_ns(first["header"]["stamp"])
        state = states[stamp]
        assert (first["header"]["frame_id"], first["child_frame_id"]) == ("inertial", "despun")
        assert (second["header"]["frame_id"], second["child_frame_id"]) == ("despun", "body")
        assert np.allclose(_quat(first["transform"]["rotation"]),
                           attitude.normalize(_quat(state["q_despun_to_inertial"])), atol=1e-15)
        q = _quat(second["transform"]["rotation"])
        assert abs(math.remainder(2 * math.atan2(q[2], q[3]) - state["spin_phase_rad"],
                                  2 * math.pi)) < 1e-12
    # The target axis drawn is where the closed loop took z_B (its arrival tolerance).
    end = states[round(recorded["turn_time_s"] * NS)]
    target = by_ns["target_axis"]["points"]
    target = _vec(target[1]) / np.linalg.norm(_vec(target[1]))
    z_end = attitude.rotate(_quat(end["q_despun_to_inertial"]), [0.0, 0.0, 1.0])
    assert math.acos(min(1.0, float(np.dot(target, z_end)))) < 0.01


def _field(message, path):
    for name in path:
        message = message[name]
    return message


def test_the_foxglove_layout_plots_fields_the_recording_holds(foxglove):
    """Every topic and message path of docs/foxglove/sail.json is in the recording and
    resolves to numbers (as Foxglove's Plot panel reads them), and the 3D panel shows
    the markers in the inertial frame."""
    layout = json.loads((ROOT / "docs" / "foxglove" / "sail.json").read_text())
    panels = layout["configById"]
    kinds = {key.split("!")[0] for key in panels}
    assert {"3D", "Plot", "DiagnosticSummary"} <= kinds
    three_d = next(v for k, v in panels.items() if k.startswith("3D!"))
    assert set(three_d["topics"]) <= set(foxglove["channels"])
    assert three_d["followTf"] == "inertial"
    plotted = [p["value"] for k, v in panels.items() if k.startswith("Plot!") for p in v["paths"]]
    assert len(plotted) >= 8
    for value in plotted:
        topic, *path = value.split(".")
        assert foxglove["channels"][topic]["count"] > 0, value
        numbers = [_field(m, path) for _, m in foxglove["messages"][topic]]
        assert all(isinstance(x, (int, float)) for x in numbers), value
    diagnostics = next(v for k, v in panels.items() if k.startswith("DiagnosticSummary!"))
    assert diagnostics["topicToRender"] in foxglove["channels"]
    # Every panel named in the layout tree is configured, and every configured one shown.
    def leaves(node):
        return [node] if isinstance(node, str) else leaves(node["first"]) + leaves(node["second"])
    assert sorted(leaves(layout["layout"])) == sorted(panels)
