"""Red team of the command line: bad files, bad values and bad paths, as users type them.

Every case asserts what issue 15 asks of a bad input: exit status 2, exactly one line on
stderr that names what was wrong (the file, the key or the option), no traceback, and
nothing started or written. Most run a tool's ``main(argv)`` in-process (they fail before
any node starts); the cases that used to hang, and the ``./sail`` front end, run as the
user runs them, in a subprocess with a time limit. The last test starts a real plant
process with integers where floats are meant (``film_radius_m: 40``).
"""

import math
import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from sail_bringup import launch as launch_cli
from sail_bringup import montecarlo_cli, run_scenario
from sail_tools import paper_cli, replay, trade
from sail_tools.cli import exit_status

ROOT = Path(__file__).resolve().parents[1]
SAIL = str(ROOT / "sail")
GOAL = "goal: {target: turn_angle, turn_angle_rad: 1.0}\n"
HANG_LIMIT_S = 60.0
"""Wall time within which a case that used to hang must have ended (a refused input ends
in about a second; on main these ran for hours)."""

BOMB = "".join(f"{b}: &{b} [{', '.join([f'*{a}'] * 9)}]\n"
               for a, b in zip("abcdefgh", "bcdefghi")).replace("*a", "lol")
# Content of a file that is broken as a file, whatever tool reads it, and a fragment of
# the one line that must name the problem.
BROKEN_FILES = {
    "binary": (bytes(range(256)) * 4, "binary"),
    "latin1": (("name: caf\u00e9\n" + GOAL).encode("latin-1"), "not UTF-8"),
    "utf16": (("\ufeff" + GOAL).encode("utf-16-le"), "UTF-16"),
    "utf16_be": (GOAL.encode("utf-16"), "UTF-16"),
    "utf32": (GOAL.encode("utf-32"), "UTF-32"),
    "deep_flow": (("goal: " + "[" * 10000 + "]" * 10000 + "\n").encode(), "nested more than"),
    "deep_block": (("goal:\n" + "- " * 3000 + "x\n").encode(), "nested more than"),
    "deep_mapping": (("goal: " + "{a: " * 5000 + "1" + "}" * 5000 + "\n").encode(),
                     "nested more than"),
    "alias_bomb": (BOMB.encode(), "alias bomb"),
    "recursive_alias": (b"goal: &g {target: turn_angle, again: *g}\n", "holds it"),
    "too_big": (b"# padding\n" * 200_000 + GOAL.encode(), "bytes"),
    "unclosed": (b"goal: {target: turn_angle\n", "not valid YAML at line"),
    "bad_indent": (b"goal:\n  target: turn_angle\n turn_angle_rad: 1\n", "not valid YAML"),
    "tab": (b"goal:\n\ttarget: turn_angle\n", "not valid YAML"),
    "duplicate_key": ((GOAL + GOAL).encode(), "given twice"),
    "huge_integer": (("goal: " + "9" * 5000 + "\n").encode(), "cannot convert"),
    "undefined_alias": (b"goal: *nowhere\n", "undefined alias"),
    "python_tag": (b"goal: !!python/object:os.system {}\n", "not valid YAML"),
    "control_char": (b"goal: \x07\n", "not valid YAML"),
}


class Started(AssertionError):
    """A bad input got as far as starting a graph or a campaign."""


def _refuse_to_start(*_args, **_kwargs):
    raise Started("a bad input was taken: the graph or the campaign was started")


@pytest.fixture(autouse=True)
def _in_tmp(tmp_path, monkeypatch):
    """Each case in its own folder (runs/ would be made there), with the signal handlers
    that ``./sail run``'s main installs put back afterwards, and no graph or campaign
    ever started: every case must be refused before."""
    from sail_tools import montecarlo

    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(run_scenario, "run", _refuse_to_start)
    monkeypatch.setattr(launch_cli, "Graph", _refuse_to_start)
    monkeypatch.setattr(montecarlo, "run_local", _refuse_to_start)
    handlers = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}
    yield
    for s, h in handlers.items():
        signal.signal(s, h)


def one_line_error(capsys, main, argv, *named):
    """Run ``main(argv)``; assert exit 2 and one stderr line holding each of ``named``."""
    status = exit_status(main, [str(a) for a in argv])
    err = capsys.readouterr().err
    lines = err.strip().splitlines()
    assert status == 2, err
    assert len(lines) == 1, err
    assert "Traceback" not in err
    for fragment in named:
        assert str(fragment) in lines[0], lines[0]
    return lines[0]


def scenario(tmp_path, text: str, name: str = "case.yaml") -> Path:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


@pytest.fixture
def read_only_dir(tmp_path):
    """A folder nobody can write in: a read-only tmpfs for root (whom permissions do not
    stop), a mode-0555 folder for anyone else."""
    path = tmp_path / "read_only"
    path.mkdir()
    if os.geteuid() != 0:
        path.chmod(0o555)
        yield path
        path.chmod(0o755)
        return
    made = subprocess.run(["mount", "-t", "tmpfs", "-o", "ro,size=64k", "tmpfs", str(path)],
                          capture_output=True, text=True)
    if made.returncode != 0:
        pytest.skip(f"cannot mount a read-only tmpfs: {made.stderr.strip()}")
    yield path
    subprocess.run(["umount", str(path)], check=True)


# -- malformed files, through every tool that reads one -------------------------------

def _run(path):
    return run_scenario.main, [path, "--json"]


def _montecarlo(path):
    return montecarlo_cli.main, [path, "--cases", "1"]


def _paper(path):
    return paper_cli.main, ["--json", "--params", path]


def _launch(path):
    return launch_cli.main, [path]


READERS = {"run": _run, "montecarlo": _montecarlo, "paper_params": _paper,
           "launch": _launch}


@pytest.mark.parametrize("reader", READERS)
@pytest.mark.parametrize("kind", BROKEN_FILES)
def test_a_broken_file_is_one_line_naming_the_file(tmp_path, capsys, reader, kind):
    data, problem = BROKEN_FILES[kind]
    path = tmp_path / f"{kind}.yaml"
    path.write_bytes(data)
    main, argv = READERS[reader](path)
    one_line_error(capsys, main, argv, path.name, problem)
    assert not (tmp_path / "runs").exists()


@pytest.mark.parametrize("reader", READERS)
@pytest.mark.parametrize("kind, problem", [("missing", "cannot read"),
                                           ("folder", "not a regular file"),
                                           ("fifo", "not a regular file")])
def test_a_path_that_is_not_a_file_is_named_and_never_waited_on(tmp_path, capsys, reader,
                                                                 kind, problem):
    path = tmp_path / f"{kind}.yaml"
    if kind == "folder":
        path.mkdir()
    elif kind == "fifo":
        os.mkfifo(path)       # reading it would wait for a writer for ever
    main, argv = READERS[reader](path)
    one_line_error(capsys, main, argv, path.name, problem)


# -- bad values in a scenario file ----------------------------------------------------

BAD_SCENARIOS = [
    # (file text, fragments the one line must hold)
    ("goal: {target: turn_angle, turn_angle_rad: pi/0}\n", ["goal.turn_angle_rad", "pi/0"]),
    ("goal: {target: turn_angle, turn_angle_rad: 1e999}\n", ["goal.turn_angle_rad", "finite"]),
    ("goal: {target: turn_angle, turn_angle_rad: .nan}\n", ["goal.turn_angle_rad", "finite"]),
    ("goal: {target: turn_angle, turn_angle_rad: [1]}\n", ["goal.turn_angle_rad"]),
    ("goal: {target: turn_angle, turn_angle_rad: 2pi/0}\n", ["goal.turn_angle_rad"]),
    ("goal: {target: sun_angle, sun_angle_rad: pi/}\n", ["goal.sun_angle_rad"]),
    (GOAL + "parameters: {film_radius_m: 1.0e400}\n", ["film_radius_m"]),
    (GOAL + "parameters: {film_radius_m: 1" + "0" * 400 + "}\n", ["film_radius_m"]),
    (GOAL + "parameters: {film_radius_m: true}\n", ["film_radius_m"]),
    (GOAL + "parameters: {film_radius_m: pi/0}\n", ["film_radius_m"]),
    (GOAL + "parameters: {panel_count: 3.5}\n", ["panel_count"]),
    (GOAL + "parameters: {no_such_parameter: 1}\n", ["no_such_parameter"]),
    (GOAL + "parameters: [film_radius_m]\n", ["'parameters' must be a mapping"]),
    (GOAL + "name: ../../escaped\n", ["'name'", "../../escaped"]),
    (GOAL + "name: /tmp/escaped\n", ["'name'"]),
    (GOAL + "name: a/b\n", ["'name'"]),
    (GOAL + "name: '..'\n", ["'name'"]),
    (GOAL + "name: ''\n", ["'name'"]),
    (GOAL + "name: 42\n", ["'name'"]),
    (GOAL + "name: \"two\\nlines\"\n", ["'name'"]),
    (GOAL + "name: " + "n" * 1000 + "\n", ["'name'"]),
    (GOAL + "name: -rf\n", ["'name'"]),
    (GOAL + "control_period_s: 1.0e-300\n", ["control_period_s"]),
    (GOAL + "control_period_s: 1.0e6\n", ["control_period_s"]),
    (GOAL + "control_period_s: 0\n", ["control_period_s"]),
    (GOAL + "mode: realtime\nspeed_factor: 1.0e-300\n", ["speed_factor"]),
    (GOAL + "max_wall_time_s: 1.0e300\n", ["max_wall_time_s"]),
    (GOAL + "max_wall_time_s: -1\n", ["max_wall_time_s"]),
    ("goal: {target: turn_angle, turn_angle_rad: 1, time_allowance_s: 1.0e300}\n",
     ["goal.time_allowance_s"]),
    ("goal: {target: turn_angle, turn_angle_rad: 1, time_allowance_s: -5}\n",
     ["goal.time_allowance_s"]),
    ("goal: {target: banana}\n", ["'target'", "banana"]),
    ("goal: {target: turn_angle, turn_angle_rad: 1, strategy: [closed_loop]}\n",
     ["'strategy'"]),
    ("goal: {target: spin_axis, spin_axis: [1, 2]}\n", ["goal.spin_axis"]),
    ("goal: {target: spin_axis, spin_axis: abc}\n", ["goal.spin_axis"]),
    ("goal: {target: spin_axis, spin_axis: [1, x, 0]}\n", ["goal.spin_axis"]),
    ("goal: [turn_angle]\n", ["'goal' must be a mapping"]),
    (GOAL + "controller: {arive_tol_rad: 0.001}\n", ["controller.arive_tol_rad"]),
    (GOAL + "controller: {arrive_tol_rad: small}\n", ["controller.arrive_tol_rad"]),
    (GOAL + "controller: {arrive_tol_rad: 1.0e9}\n", ["arrive_tol_rad"]),
    (GOAL + "controller: {attitude_source: gps}\n", ["attitude_source"]),
    (GOAL + "plant: {hold_policy: sometimes}\n", ["hold_policy"]),
    (GOAL + "plant: {lockstep_timeout_s: .inf}\n", ["lockstep_timeout_s"]),
    (GOAL + "plant: {imu_seed: 1.5}\n", ["plant.imu_seed"]),
    (GOAL + "plant: {accept_multiple_sources: 1}\n", ["plant.accept_multiple_sources"]),
    (GOAL + "power_monitor: {power_budget_w: -1}\n", ["power_budget_w"]),
    (GOAL + "power_monitor: {checkpoint_path: 5}\n", ["power_monitor.checkpoint_path"]),
    (GOAL + "controller: [arrive_tol_rad]\n", ["'controller' must be a mapping"]),
    (GOAL + "with_flywheel: 'yes'\n", ["with_flywheel"]),
    (GOAL + "model: [paper]\n", ["'model'"]),
    (GOAL + "1: one\ncolour: red\n", ["unknown key", "colour"]),
    (GOAL + "~: nothing\n", ["unknown key", "None"]),
    ("sails: {'../x': {" + GOAL.strip() + "}}\n", ["is not a namespace"]),
    ("sails: {sail_a: [1]}\n", ["sails.sail_a", "must be a mapping"]),
    ("sails: {sail_a: {" + GOAL.strip() + ", speed_factor: 2}}\n", ["sails.sail_a",
                                                                   "unknown key"]),
    ("[" + GOAL.strip() + "]\n", ["must be a mapping"]),
    ("", ["must be a mapping"]),
]


@pytest.mark.parametrize("text, named", BAD_SCENARIOS,
                         ids=[f"{i:02d}" for i in range(len(BAD_SCENARIOS))])
def test_a_bad_scenario_value_is_one_line_naming_file_and_key(tmp_path, capsys, text, named):
    path = scenario(tmp_path, text)
    one_line_error(capsys, run_scenario.main, [path, "--json"], path.name, *named)
    one_line_error(capsys, montecarlo_cli.main, [path, "--cases", "1"], path.name, *named)
    # Nothing is written, and nothing outside the case's folder.
    assert not (tmp_path / "runs").exists()
    assert not any(tmp_path.parent.glob("escaped*"))


# -- bad values and paths on the command line -----------------------------------------

@pytest.mark.parametrize("argv, named", [
    (["--set", "sector_angle_rad=pi/0"], ["sector_angle_rad"]),
    (["--set", "sector_angle_rad=abc"], ["sector_angle_rad"]),
    (["--set", "sector_angle_rad="], ["sector_angle_rad"]),
    (["--set", "=1"], ["NAME=VALUE"]),
    (["--set", "sector_angle_rad"], ["NAME=VALUE"]),
    (["--set", "film_radius_m=1e999"], ["film_radius_m"]),
    (["--set", "panel_count=3.5"], ["panel_count"]),
    (["--set", "colour=red"], ["colour"]),
    (["--set", "sector_angle_rad=1e-300"], ["sector_angle_rad", "MIN_SECTOR_ANGLE_RAD"]),
    (["--set", "sector_angle_rad=0.001"], ["sector_angle_rad", "MIN_SECTOR_ANGLE_RAD"]),
    (["--set", "hub_radius_m=1e-300"], ["hub_radius_m=1e-300", "cannot be evaluated"]),
    (["--set", "spin_rate_rad_s=1e-300"], ["spin_rate_rad_s=1e-300"]),
    (["--set", "max_sail_rate_rad_s=1e-300"], ["max_sail_rate_rad_s=1e-300"]),
    (["--set", "max_sail_rate_rad_s=10"], ["max_sail_rate_rad_s"]),
    (["--set", "film_radius_m=10000"], ["inertia_spin_kg_m2"]),
    (["--set", "sail_inertia_kg_m2=1e12"], ["max_sail_rate_rad_s"]),
    (["--figure", "bogus"], ["--figure", "bogus"]),
    (["--bogus"], ["--bogus"]),
])
def test_paper_refuses_bad_values_in_one_line(capsys, argv, named):
    one_line_error(capsys, paper_cli.main, argv, *named)


@pytest.mark.parametrize("argv, named", [
    (["--points", "0"], ["--points = 0"]),
    (["--points", "1000000"], ["--points = 1000000"]),
    (["--points", "many"], ["--points", "many"]),
    (["--set", "sector_angle_rad=pi/0"], ["sector_angle_rad"]),
    (["--set", "solar_flux_w_m2=1e-300"], ["solar_flux_w_m2=1e-300",
                                          "MAX_PAPER_TURN_TIME_S"]),
])
def test_trade_refuses_bad_values_in_one_line(capsys, argv, named):
    one_line_error(capsys, trade.main, argv, *named)


@pytest.mark.parametrize("text, named", [
    # The paper's with-flywheel model has a minimum-time law only (tilt_law, eqs 7, 25):
    # a least-energy goal on it is refused before any case flies.
    ("model: paper\nwith_flywheel: true\n"
     "goal: {target: turn_angle, turn_angle_rad: 1.0, strategy: minimum_energy,"
     " time_allowance_s: 5000.0}\n", ["INVALID_GOAL", "with-flywheel"]),
    # Beyond pi/2 from the sun line, eq (1)'s torque vanishes.
    ("model: multibody\nwith_flywheel: true\n"
     "goal: {target: spin_axis, spin_axis: [1.0, 0.0, -0.5]}\n", ["INFEASIBLE"]),
])
def test_montecarlo_refuses_a_goal_no_case_can_fly_in_one_line(tmp_path, capsys, text, named):
    path = scenario(tmp_path, text)
    one_line_error(capsys, montecarlo_cli.main, [path, "--cases", "1"], path.name, "goal:",
                   *named)


@pytest.mark.parametrize("argv, named", [
    (["--cases", "0"], ["--cases = 0"]),
    (["--cases", "1000000000"], ["--cases = 1000000000"]),
    (["--cases", "1e3"], ["--cases", "1e3"]),
    (["--workers", "-1"], ["--workers = -1"]),
    (["--workers", "100000"], ["--workers = 100000"]),
    (["--seed", "-1"], ["--seed = -1"]),
])
def test_montecarlo_refuses_bad_values_in_one_line(tmp_path, capsys, argv, named):
    path = scenario(tmp_path, GOAL)
    one_line_error(capsys, montecarlo_cli.main, [path, *argv], *named)


@pytest.mark.parametrize("argv, named", [
    (["--live-port", "0"], ["--live-port = 0"]),
    (["--live-port", "70000"], ["--live-port = 70000"]),
    (["--live-port", "abc"], ["--live-port", "abc"]),
    (["--bogus"], ["--bogus"]),
    ([], ["give a SCENARIO.yaml"]),
])
def test_run_refuses_bad_options_in_one_line(tmp_path, capsys, argv, named):
    path = scenario(tmp_path, GOAL)
    one_line_error(capsys, run_scenario.main, ([path] if argv else []) + argv, *named)


@pytest.mark.parametrize("argv, named", [
    (["--timeout", "nan"], ["--timeout = nan"]),
    (["--timeout", "-1"], ["--timeout = -1"]),
    (["--timeout", "1e300"], ["--timeout = 1e+300"]),
    (["nope:=1"], ["no launch argument", "nope"]),
    ([":=1"], ["NAME:=VALUE"]),
])
def test_launch_refuses_bad_arguments_in_one_line(capsys, argv, named):
    one_line_error(capsys, launch_cli.main, argv, *named)


def _output_cases(tmp_path):
    """Each tool that writes a folder, with OUT where the folder goes."""
    sc = scenario(tmp_path, GOAL)
    return {"run": (run_scenario.main, [sc, "--json", "--output", "OUT"]),
            "montecarlo": (montecarlo_cli.main, [sc, "--cases", "1", "--output", "OUT"]),
            "paper": (paper_cli.main, ["--figure", "film", "--output", "OUT"]),
            "trade": (trade.main, ["--points", "1", "--output", "OUT"]),
            "replay": (replay.main, [tmp_path / "none.mcap", "--plots", "OUT"])}


@pytest.mark.parametrize("tool", ["run", "montecarlo", "paper", "trade", "replay"])
@pytest.mark.parametrize("where", ["a_file", "under_a_file", "read_only", "read_only_sub"])
def test_an_output_folder_that_cannot_be_written_is_named_before_any_work(
        tmp_path, capsys, request, tool, where):
    (tmp_path / "a_file").write_text("not a folder\n")
    out = {"a_file": tmp_path / "a_file", "under_a_file": tmp_path / "a_file" / "run"}.get(where)
    if out is None:
        ro = request.getfixturevalue("read_only_dir")
        out = ro if where == "read_only" else ro / "run"
    main, argv = _output_cases(tmp_path)[tool]
    argv = [out if a == "OUT" else a for a in argv]
    one_line_error(capsys, main, argv, str(out))
    assert (tmp_path / "a_file").read_text() == "not a folder\n"


def test_a_scenario_name_cannot_write_outside_runs(tmp_path, capsys):
    """``name: ../..`` used to put the run folder beside runs/, outside the project."""
    work = tmp_path / "a" / "b"
    work.mkdir(parents=True)
    os.chdir(work)
    path = scenario(tmp_path, GOAL + "name: ../../escaped\n")
    one_line_error(capsys, run_scenario.main, [path, "--json", "--no-record"], "'name'")
    assert sorted(p.name for p in tmp_path.rglob("*")) == ["a", "b", "case.yaml"]


def test_integers_where_floats_are_meant_load(tmp_path):
    """``film_radius_m: 40`` is the number 40 m, in a scenario as in a parameter file."""
    from sail_bringup.scenario import load_scenario
    from sail_core.params import SailParameters

    sc = load_scenario(scenario(tmp_path, GOAL + "parameters: {film_radius_m: 40}\n"
                                "controller: {arrive_tol_rad: 1}\nplant: {imu_seed: 3.0}\n"))
    assert SailParameters.from_mapping(sc.parameters).film_radius_m == 40.0
    params = tmp_path / "p.yaml"
    params.write_text("film_radius_m: 40\nhub_radius_m: 5\n")
    assert SailParameters.from_yaml(params).film_radius_m == 40.0


# -- as the user runs them: ./sail, and the inputs that used to hang -------------------

def sail(*argv, timeout_s=HANG_LIMIT_S):
    """``./sail ARGV`` in a subprocess; returns (exit status, stderr lines)."""
    done = subprocess.run([SAIL, *map(str, argv)], capture_output=True, text=True,
                          timeout=timeout_s)
    return done.returncode, done.stderr.strip().splitlines()


@pytest.mark.parametrize("argv, named", [
    (["paper", "--set", "sector_angle_rad=1e-300"], "MIN_SECTOR_ANGLE_RAD"),
    (["paper", "--set", "solar_flux_w_m2=1e-300"], "MAX_PAPER_TURN_TIME_S"),
    (["paper", "--set", "initial_sun_angle_rad=1.5707963"], "MAX_PAPER_TURN_TIME_S"),
    (["trade", "--points", "1000000000"], "--points"),
    (["bogus"], "unknown command 'bogus'"),
    (["node"], "usage: ./sail node"),
    (["node", "no_such_package", "x"], "no package 'no_such_package'"),
    (["node", "sail_tools", "../../../bin/sh"], "no executable"),
])
def test_the_front_end_answers_in_one_line_and_never_hangs(argv, named):
    status, lines = sail(*argv)
    assert status == 2, lines
    assert len(lines) == 1 and named in lines[0], lines


@pytest.mark.parametrize("cache_file", ["attitude.multiply_components-36.py311.1.nbc",
                                        "attitude.cpython-311.pyc.140245"])
def test_caches_written_beside_the_sources_do_not_rebuild_the_workspace(cache_file):
    """Running the code writes caches into src/**/__pycache__: numba's (``cache=True``:
    .nbi/.nbc) and CPython's .pyc with its temporary file. On a fresh clone the first
    jitted call wrote them mid-suite, every later ``./sail`` saw a file newer than the
    build and rebuilt, and its build output broke the one-line answers of
    test_the_front_end_answers_in_one_line_and_never_hangs (fresh-clone CI: 22 lines for
    1). A file newer than the build must make ``./sail`` rebuild only when colcon builds
    from it."""
    status, _ = sail("exec", "true")                        # built before the cache
    assert status == 0
    cache = ROOT / "src" / "sail_core" / "sail_core" / "__pycache__"
    cache.mkdir(exist_ok=True)
    written = cache / cache_file
    written.write_bytes(b"")
    try:
        status, lines = sail("exec", "true")
    finally:
        written.unlink()
    assert status == 0 and not any("building the workspace" in line for line in lines), lines


@pytest.mark.parametrize("kind", ["utf16", "alias_bomb", "deep_flow"])
def test_sail_run_of_a_broken_file_is_one_line(tmp_path, kind):
    path = tmp_path / f"{kind}.yaml"
    path.write_bytes(BROKEN_FILES[kind][0])
    status, lines = sail("run", path, "--json")
    assert status == 2 and len(lines) == 1 and path.name in lines[0], lines


def test_an_open_loop_scenario_too_slow_to_predict_does_not_hang_the_runner(tmp_path):
    """The runner predicts an open-loop turn's length for its progress line: with a tiny
    solar flux that prediction used to integrate for hours before any node started."""
    from sail_bringup.run_scenario import expected_turn_time_s
    from sail_bringup.scenario import load_scenario

    sc = load_scenario(scenario(tmp_path, "goal: {target: turn_angle, turn_angle_rad: 1, "
                                "strategy: paper_open_loop}\n"
                                "parameters: {solar_flux_w_m2: 1.0e-30}\n"))
    assert expected_turn_time_s(sc) is None


# -- a real plant process given integers for floats ------------------------------------

@pytest.mark.graph
def test_a_plant_given_integers_for_floats_runs_with_those_values(tmp_path, launch, probe):
    """``film_radius_m: 40`` in a parameter file and ``-p hub_radius_m:=4`` used to kill
    the plant at start-up (rclpy: "expecting type 'DOUBLE'"); now they are 40.0 and 4.0 m,
    as its sail_description says, and a whole float is taken for an integer."""
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

    from graph_helpers import spin_until
    from sail_bringup.launch_file import NodeSpec
    from sail_msgs.msg import SailDescription

    params = tmp_path / "plant.yaml"
    params.write_text("/**:\n  ros__parameters:\n    film_radius_m: 40\n"
                      "    control_period_s: 1\n    panel_count: 36.0\n")
    heard = []
    probe.create_subscription(SailDescription, "sail_description", heard.append, QoSProfile(
        depth=1, reliability=ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.TRANSIENT_LOCAL))
    launch(NodeSpec("sail_dynamics", "plant", "plant", params_files=[params],
                    parameters={"hub_radius_m": 4}), probe_node=probe)
    assert spin_until(probe, lambda: heard, 20.0), "no sail_description from the plant"
    values = dict(zip(heard[0].parameter_names, heard[0].parameter_values))
    assert values["film_radius_m"] == 40.0 and values["hub_radius_m"] == 4.0
    assert values["panel_count"] == 36.0
    assert math.isclose(heard[0].control_period_s, 1.0)


if __name__ == "__main__":
    sys.exit(pytest.main([__file__, "-q"]))
