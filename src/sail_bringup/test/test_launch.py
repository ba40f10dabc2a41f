"""The launch files (ros2 launch's YAML frontend, the subset sail_bringup.launch_file
reads) and the launcher's command lines; no processes started here."""

import re

import pytest
from ament_index_python.packages import get_package_share_directory

from sail_bringup import paths
from sail_bringup.launch import NodeSpec
from sail_bringup.launch_file import LaunchFileError, load_launch_file, parse_launch_arguments


def _write(tmp_path, text):
    path = tmp_path / "x.launch.yaml"
    path.write_text(text)
    return path


def test_a_node_with_its_params_remaps_namespace_and_args(tmp_path):
    path = _write(tmp_path, """
launch:
  - arg: {name: where, default: /sensors}
  - node:
      pkg: sail_dynamics
      exec: plant
      name: plant
      namespace: sail
      args: "--flag 'two words'"
      param:
        - from: $(find-pkg-share sail_bringup)/config/plant.yaml
        - {name: model, value: paper}
        - {name: control_period_s, value: 0.5}
      remap:
        - {from: imu, to: $(var where)/imu}
""")
    (spec,) = load_launch_file(path)
    share = get_package_share_directory("sail_bringup")
    assert spec.params_files == [f"{share}/config/plant.yaml"]
    argv = spec.command()
    assert argv[0].endswith("/lib/sail_dynamics/plant")
    assert argv[1:] == [
        "--flag", "two words", "--ros-args", "-r", "__node:=plant", "-r", "__ns:=/sail",
        "--params-file", f"{share}/config/plant.yaml",
        "-p", "model:=paper", "-p", "control_period_s:=0.5", "-r", "imu:=/sensors/imu"]


def test_arguments_given_win_and_conditions_drop_nodes(tmp_path):
    path = _write(tmp_path, """
launch:
  - arg: {name: extra, default: "false"}
  - node: {pkg: sail_dynamics, exec: plant, name: plant}
  - node: {pkg: sail_controller, exec: controller, name: controller, if: $(var extra)}
  - node: {pkg: sail_controller, exec: power_monitor, unless: $(var extra)}
""")
    assert [s.name for s in load_launch_file(path)] == ["plant", "power_monitor"]
    assert [s.name for s in load_launch_file(path, {"extra": "True"})] == ["plant", "controller"]


def test_the_installed_launch_file_is_the_graph(tmp_path):
    specs = load_launch_file(paths.launch_file())
    assert [s.name for s in specs] == ["plant", "power_monitor", "controller", "sail_markers"]
    share = paths.share_dir()
    for spec, name in zip(specs, ("plant", "power_monitor", "controller", "markers")):
        assert spec.params_files == [str(share / "config" / f"{name}.yaml")]
    with_recorder = load_launch_file(paths.launch_file(), {
        "record": "true", "markers": "false", "recorder_args": "--output /tmp/r.mcap"})
    assert [s.name for s in with_recorder] == ["recorder", "plant", "power_monitor",
                                               "controller"]
    assert with_recorder[0].args == ["--output", "/tmp/r.mcap"]


@pytest.mark.parametrize("text, complaint", [
    ("nodes: []\n", "one key, 'launch'"),
    ("launch:\n  - node: {exec: b}\n", "lacks ['pkg']"),
    ("launch:\n  - node: {pkg: a, exec: b, colour: red}\n", "unknown keys ['colour']"),
    ("launch:\n  - include: {file: x.launch.yaml}\n", "action 'include'"),
    ("launch:\n  - arg: {name: a}\n", "launch argument 'a' is required"),
    ("launch:\n  - node: {pkg: a, exec: $(var nope)}\n", "$(var nope): no such launch argument"),
    ("launch:\n  - node: {pkg: a, exec: $(command ls)}\n", "not a substitution"),
    ("launch:\n  - node: {pkg: $(find-pkg-share no_such_pkg), exec: b}\n",
     "package 'no_such_pkg' is not in the ament index"),
    ("launch:\n  - node: {pkg: a, exec: b, if: maybe}\n", "condition 'maybe'"),
    ("launch:\n  - node: {pkg: a, exec: b, remap: [{from: x}]}\n", "give 'from' and 'to'"),
])
def test_launch_file_errors_name_the_problem(tmp_path, text, complaint):
    with pytest.raises(LaunchFileError, match=re.escape(complaint)):
        load_launch_file(_write(tmp_path, text))


def test_arguments_the_file_does_not_declare_are_refused(tmp_path):
    path = _write(tmp_path, "launch:\n  - node: {pkg: sail_dynamics, exec: plant}\n")
    with pytest.raises(LaunchFileError, match=re.escape("no launch argument ['typo']")):
        load_launch_file(path, parse_launch_arguments(["typo:=1"]))
    with pytest.raises(LaunchFileError, match="must be NAME:=VALUE"):
        parse_launch_arguments(["typo=1"])


def test_unknown_executable_is_named():
    with pytest.raises(FileNotFoundError, match="no executable 'nope'"):
        NodeSpec("sail_dynamics", "nope", "x").command()


def test_prefix_and_env_of_one_node():
    spec = NodeSpec("sail_dynamics", "plant", "plant", prefix=["ip", "netns", "exec", "A"],
                    env={"ROS_STATIC_PEERS": "10.0.0.2"})
    argv = spec.command()
    assert argv[:4] == ["ip", "netns", "exec", "A"]
    assert argv[4].endswith("/lib/sail_dynamics/plant")
    assert argv[5:] == ["--ros-args", "-r", "__node:=plant"]
    assert NodeSpec("sail_dynamics", "plant", "plant").command()[0] == argv[4]


class _GraphView:
    """What a runner's node sees of the graph: ``{topic: ([publisher fqns], [subscriber
    fqns])}``, as rclpy's ``get_*_info_by_topic`` would return it."""

    def __init__(self, endpoints: dict):
        self.endpoints = endpoints

    def _infos(self, topic, i):
        from types import SimpleNamespace
        return [SimpleNamespace(node_namespace=n.rsplit("/", 1)[0] or "/",
                                node_name=n.rsplit("/", 1)[1])
                for n in self.endpoints.get(topic, ([], []))[i]]

    def get_publishers_info_by_topic(self, topic):
        return self._infos(topic, 0)

    def get_subscriptions_info_by_topic(self, topic):
        return self._infos(topic, 1)


def test_a_recorded_run_waits_for_the_recorder_on_the_markers_even_before_their_publisher_is_seen():
    """CI on 9a553f0: a recording's marker arrays began at 130 s of a turn drawn from 0 s.
    The runner had waited for the recorder on every topic whose publisher it had seen, and
    had not yet seen the markers node's; the recorder subscribed ~0.2 s of wall later. Now
    the markers' outputs and every core topic are edges with the recorder as subscriber:
    not wired until the recorder hears them, and wired once it does."""
    from sail_bringup.launch import GraphTimeout, wait_until_wired
    from sail_bringup.run_graph import graph_edges
    from sail_bringup.scenario import scenario_from_mapping

    sc = scenario_from_mapping({"goal": {"target": "turn_angle", "turn_angle_rad": 0.1}})
    edges = graph_edges(sc, recorded=True)
    assert ("/sail_markers", "sail_markers", "recorder") in edges
    assert ("/tf", "sail_markers", "recorder") in edges
    view = {}
    for topic, pub, sub in edges:
        pubs, subs = view.setdefault(topic, ([], []))
        pubs.append("/" + pub)
        subs.append("/" + sub)
    view["/sail_markers"] = ([], ["/recorder"])     # its publisher not discovered yet

    class _Up:
        def check(self):
            pass

    with pytest.raises(GraphTimeout, match=r"/sail_markers \(sail_markers -> recorder\)"):
        wait_until_wired(_GraphView(view), _Up(), edges, timeout_s=0.2)
    view["/sail_markers"] = (["/sail_markers"], ["/recorder"])
    wait_until_wired(_GraphView(view), _Up(), edges, timeout_s=0.2)
    assert {t for t, _p, s in edges if s == "recorder"} == {t for t, _p, _s in edges}
