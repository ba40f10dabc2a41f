"""Graph tier: the launcher starts the processes of a launch file, reports a node that
dies, and stops them."""

import json
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from ament_index_python.packages import get_package_prefix

from graph_helpers import spin_until

LAUNCH = str(Path(get_package_prefix("sail_bringup")) / "lib" / "sail_bringup" / "launch")


def test_launcher_exits_non_zero_when_a_node_dies(tmp_path):
    graph = tmp_path / "graph.launch.yaml"
    graph.write_text(
        "launch:\n"
        "  - node: {pkg: sail_controller, exec: power_monitor, name: power_monitor}\n"
        "  - node: {pkg: sail_dynamics, exec: plant, name: plant,\n"
        "           param: [{name: mode, value: realtime}]}\n")
    proc = subprocess.Popen([LAUNCH, str(graph),
                             "--log-dir", str(tmp_path / "logs")],
                            stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 30
    while not (tmp_path / "logs" / "plant.log").exists() and time.monotonic() < deadline:
        time.sleep(0.1)
    time.sleep(3.0)
    # Kill the plant by its pid: the launcher's child whose command names the plant.
    out = subprocess.run(["pgrep", "-P", str(proc.pid), "-a"], capture_output=True, text=True)
    for line in out.stdout.splitlines():
        pid, cmd = line.split(" ", 1)
        if "lib/sail_dynamics/plant" in cmd:
            subprocess.run(["kill", "-KILL", pid], check=False)
    rc = proc.wait(timeout=30)
    err = proc.stderr.read()
    assert rc == 1, err
    assert "node 'plant' exited with code -9" in err


def test_launcher_passes_sigterm_on_and_exits_zero(tmp_path):
    graph = tmp_path / "graph.launch.yaml"
    graph.write_text("launch:\n"
                     "  - node: {pkg: sail_dynamics, exec: plant, name: plant}\n")
    proc = subprocess.Popen([LAUNCH, str(graph)],
                            stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 30
    err_lines = []
    while time.monotonic() < deadline:
        line = proc.stderr.readline()
        err_lines.append(line)
        if "graph up" in line:
            break
    proc.send_signal(signal.SIGTERM)
    assert proc.wait(timeout=30) == 0, "".join(err_lines) + proc.stderr.read()
    kids = subprocess.run(["pgrep", "-P", str(proc.pid)], capture_output=True, text=True)
    assert kids.stdout.strip() == ""


def _isolated_install(tmp_path):
    """sail_bringup built by colcon's default (isolated, copying) install into tmp_path,
    and an environment in which that install comes first."""
    import os

    root = Path(__file__).resolve().parents[1]
    built = subprocess.run(
        ["colcon", "--log-base", str(tmp_path / "log"), "build", "--base-paths",
         str(root / "src" / "sail_bringup"), "--build-base", str(tmp_path / "build"),
         "--install-base", str(tmp_path / "install")],
        cwd=tmp_path, capture_output=True, text=True)
    assert built.returncode == 0, built.stdout + built.stderr
    prefix = tmp_path / "install" / "sail_bringup"
    site = next(prefix.glob("lib/python*/site-packages"))
    env = dict(os.environ)
    env["AMENT_PREFIX_PATH"] = f"{prefix}:{env['AMENT_PREFIX_PATH']}"
    env["PYTHONPATH"] = f"{site}:{env.get('PYTHONPATH', '')}"
    return prefix, env


def test_installed_graph_and_scenarios_work_in_an_isolated_install(tmp_path):
    """The launch file, its parameter files and the scenarios are found through the
    ament index and refer only to files of their own install (a path into another
    package's share folder resolves only in a merged or symlinked install). Then the
    installed launcher starts the installed launch file."""
    prefix, env = _isolated_install(tmp_path)
    probe = subprocess.run([sys.executable, "-c", (
        "import json; from sail_bringup import paths; "
        "from sail_bringup.launch_file import load_launch_file; "
        "specs = load_launch_file(paths.launch_file()); "
        "print(json.dumps({'graph': str(paths.launch_file()), "
        "'params': [p for s in specs for p in s.params_files], "
        "'scenarios': sorted(str(p) for p in paths.scenarios_dir().glob('*.yaml'))}))")],
        env=env, capture_output=True, text=True)
    assert probe.returncode == 0, probe.stderr
    found = json.loads(probe.stdout)
    share = prefix / "share" / "sail_bringup"
    assert Path(found["graph"]) == share / "launch" / "sail.launch.yaml"
    assert len(found["params"]) == 4
    for path in [found["graph"], *found["params"], *found["scenarios"]]:
        assert Path(path).is_file() and not Path(path).is_symlink(), path
        assert Path(path).is_relative_to(share), path
    assert {Path(p).name for p in found["scenarios"]} >= {"table1_pi.yaml",
                                                          "closed_loop_flywheel.yaml"}
    proc = subprocess.Popen([str(prefix / "lib" / "sail_bringup" / "launch")], env=env,
                            stderr=subprocess.PIPE, text=True)
    lines = []
    deadline = time.monotonic() + 30
    while time.monotonic() < deadline and not any("graph up" in ln for ln in lines):
        lines.append(proc.stderr.readline())
    proc.send_signal(signal.SIGTERM)
    assert proc.wait(timeout=30) == 0, "".join(lines) + proc.stderr.read()
    assert any("graph up: plant, power_monitor, controller, sail_markers" in ln
               for ln in lines), lines


def _processes_naming(text: str) -> list:
    out = subprocess.run(["pgrep", "-f", "-a", text], capture_output=True, text=True)
    return [line for line in out.stdout.splitlines() if "pgrep" not in line]


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT])
def test_a_stopped_run_stops_its_node_processes(tmp_path, sig):
    """``./sail run`` stopped by a signal takes its plant, controller and power monitor
    with it (found by the run folder in their parameter-file arguments) and exits
    128 + the signal number."""
    run_dir = tmp_path / "run"
    exe = Path(get_package_prefix("sail_bringup")) / "lib" / "sail_bringup" / "run_scenario"
    proc = subprocess.Popen([str(exe), "table1_pi_4", "--quiet", "--no-record",
                             "--output", str(run_dir)],
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 30
        while len(_processes_naming(f"{run_dir}/")) < 3 and time.monotonic() < deadline:
            time.sleep(0.2)
        assert len(_processes_naming(f"{run_dir}/")) == 3, "the three nodes did not start"
        proc.send_signal(sig)
        assert proc.wait(timeout=30) == 128 + sig, proc.stderr.read()
        assert _processes_naming(f"{run_dir}/") == []
    finally:
        proc.kill()
        subprocess.run(["pkill", "-KILL", "-f", f"{run_dir}/"], check=False)


def test_a_killed_run_takes_its_node_processes_with_it(tmp_path):
    """``./sail run`` killed (SIGKILL: a CI job cancelled, pytest killed) cannot pass a
    signal on; its nodes must not outlive it (they did, loading the machine for 40
    minutes). The kernel sends each SIGTERM when its parent dies (PR_SET_PDEATHSIG), and
    each stops as on a SIGTERM: in at most its 2 s wait for acknowledgements."""
    run_dir = tmp_path / "run"
    exe = Path(get_package_prefix("sail_bringup")) / "lib" / "sail_bringup" / "run_scenario"
    proc = subprocess.Popen([str(exe), "table1_pi_4", "--quiet", "--no-record",
                             "--output", str(run_dir)],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        deadline = time.monotonic() + 30
        while len(_processes_naming(f"{run_dir}/")) < 3 and time.monotonic() < deadline:
            time.sleep(0.2)
        assert len(_processes_naming(f"{run_dir}/")) == 3, "the three nodes did not start"
        proc.kill()
        proc.wait()
        deadline = time.monotonic() + 20
        while _processes_naming(f"{run_dir}/") and time.monotonic() < deadline:
            time.sleep(0.2)
        assert _processes_naming(f"{run_dir}/") == []
    finally:
        proc.kill()
        subprocess.run(["pkill", "-KILL", "-f", f"{run_dir}/"], check=False)


def test_the_shipped_launch_file_runs_a_vehicle_in_a_namespace(probe):
    """Finding 2 of issue 11: the launcher takes a namespace and says "graph up" only when
    every node is seen by its fully qualified name (before: no namespace key, and bare
    names: one vehicle's controller stood in for another's)."""
    proc = subprocess.Popen([LAUNCH, "namespace:=sail_x", "markers:=false"],
                            stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 60
        lines = []
        while time.monotonic() < deadline and not any("graph up" in x for x in lines):
            lines.append(proc.stderr.readline())
        assert any("graph up" in x for x in lines), "".join(lines)
        # This probe discovers the graph on its own (DDS discovery is per participant).
        wanted = {"/sail_x/plant", "/sail_x/power_monitor", "/sail_x/controller"}

        def seen():
            return {ns.rstrip("/") + "/" + n for n, ns in probe.get_node_names_and_namespaces()}
        assert spin_until(probe, lambda: wanted <= seen(), 15.0), seen()
        assert spin_until(probe, lambda: {"/sail_x/sail_state", "/clock"}
                          <= set(dict(probe.get_topic_names_and_types())), 15.0)
    finally:
        proc.send_signal(signal.SIGTERM)
        rc = proc.wait(timeout=30)
    assert rc == 0, proc.stderr.read()
