"""Graph tier: the launcher starts processes, reports a node that dies, and stops them."""

import signal
import subprocess
import sys
import time


def test_launcher_exits_non_zero_when_a_node_dies(tmp_path):
    graph = tmp_path / "graph.yaml"
    graph.write_text(
        "nodes:\n"
        "  - {package: sail_controller, executable: power_monitor, name: power_monitor}\n"
        "  - {package: sail_dynamics, executable: plant, name: plant,\n"
        "     parameters: {mode: realtime}}\n")
    proc = subprocess.Popen([sys.executable, "-m", "sail_bringup.launch", str(graph),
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
    graph = tmp_path / "graph.yaml"
    graph.write_text("nodes:\n"
                     "  - {package: sail_dynamics, executable: plant, name: plant}\n")
    proc = subprocess.Popen([sys.executable, "-m", "sail_bringup.launch", str(graph)],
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
