"""The launcher's graph files and command lines (no processes started here)."""

import pytest

from sail_bringup.launch import NodeSpec, load_graph_file


def test_graph_file_paths_are_relative_to_the_file(tmp_path):
    (tmp_path / "cfg").mkdir()
    graph = tmp_path / "cfg" / "graph.yaml"
    graph.write_text(
        "nodes:\n"
        "  - {package: sail_dynamics, executable: plant, name: plant,\n"
        "     params_files: [plant.yaml], remap: {imu: /sensors/imu},\n"
        "     parameters: {publish_period_s: 0.5, model: paper, lockstep: true}}\n")
    (spec,) = load_graph_file(graph)
    assert spec.params_files == [str((tmp_path / "cfg" / "plant.yaml").resolve())]
    argv = spec.command()
    assert argv[1:] == [
        "--ros-args", "-r", "__node:=plant",
        "--params-file", str((tmp_path / "cfg" / "plant.yaml").resolve()),
        "-p", "publish_period_s:=0.5", "-p", "model:=paper", "-p", "lockstep:=true",
        "-r", "imu:=/sensors/imu"]
    assert argv[0].endswith("/lib/sail_dynamics/plant")


@pytest.mark.parametrize("text, complaint", [
    ("nodes: []\n", "non-empty list"),
    ("nodes:\n  - {package: a, executable: b}\n", "lacks ['name']"),
    ("nodes:\n  - {package: a, executable: b, name: c, colour: red}\n", "unknown keys ['colour']"),
])
def test_graph_file_errors_name_the_problem(tmp_path, text, complaint):
    graph = tmp_path / "graph.yaml"
    graph.write_text(text)
    with pytest.raises(ValueError, match=__import__("re").escape(complaint)):
        load_graph_file(graph)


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
