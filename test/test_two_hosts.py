"""Graph tier, "Two hosts" (README): the plant and the flight software in two network
namespaces joined by a veth pair, talking DDS over UDP, complete a turn.

Host A (10.231.0.1) runs the plant. Host B (10.231.0.2) runs the controller, the power
monitor and the action client (two_hosts_client.py): the flight computer and its ground
link on one side, the simulated spacecraft on the other. Every lockstep period then
crosses the link both ways (sail_state and reflectivity_applied A -> B, reflectivity_cmd
B -> A), and the power monitor's books (reliable, KEEP_ALL) are kept over the link too.

Two discovery set-ups, one turn each (see DISCOVERY; the second only in the slow tier).
The traffic must cross the veth: its packet counters must rise by at least one packet
per control period each way. Shared memory cannot carry it past the veth: with SUBNET,
Fast DDS runs UDPv4 only (FASTDDS_BUILTIN_TRANSPORTS=UDPv4); with LOCALHOST,
rmw_fastrtps sets its own transports (shared memory + UDPv4, the variable is then
ignored), but Fast DDS 2.14 gives participants in two network namespaces different host
ids (bytes 2-3 of the GUID prefix: equal within a namespace, different across), so they
count as two hosts and talk UDP (with the veth down they do not find each other).

Needs root and iproute2 (`ip netns`); otherwise it is skipped with the reason. The
namespaces are named after this process's id and removed even when the test fails.
"""

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml

from sail_bringup.launch import Graph
from sail_bringup.paths import scenarios_dir
from sail_bringup.run_scenario import graph_specs, write_parameter_files
from sail_bringup.scenario import scenario_from_mapping
from test_graph_turns import ARRIVE_TOL_RAD, GRAPH_VS_CORE_REL, RATE_TOL_RAD_S, offline

SCENARIO = scenarios_dir() / "closed_loop_paper.yaml"
TURN_RAD = 0.3        # closed_loop_paper.yaml's turn cut from 1 rad to 0.3: 625 periods
ADDR = {"a": "10.231.0.1", "b": "10.231.0.2"}
CLIENT = Path(__file__).with_name("two_hosts_client.py")

# What each host needs, besides ROS_DOMAIN_ID, for the two to find each other.
# "static_peers": the discovery range left at LOCALHOST (the project's default) and the
# other host named as a unicast peer (no multicast needed). "subnet": SPDP multicast on
# the link (239.255.0.1), no peer list.
DISCOVERY = {
    "static_peers": lambda peer: {"ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST",
                                  "ROS_STATIC_PEERS": peer},
    "subnet": lambda peer: {"ROS_AUTOMATIC_DISCOVERY_RANGE": "SUBNET"},
}


def _ip(*args, check=True):
    out = subprocess.run(["ip", *args], capture_output=True, text=True, timeout=10)
    if check and out.returncode != 0:
        raise RuntimeError(f"ip {' '.join(args)}: {out.stderr.strip()}")
    return out


class Hosts:
    """Two network namespaces ``ns[a]``, ``ns[b]`` joined by veth ``veth[a]``-``veth[b]``."""

    def __init__(self, tag: str):
        self.ns = {h: f"sail{tag}{h}" for h in "ab"}
        self.veth = {h: f"sv{tag}{h}" for h in "ab"}   # <= 15 characters

    def prefix(self, host: str) -> list:
        return ["ip", "netns", "exec", self.ns[host]]

    def packets(self) -> dict:
        """Packets sent and received by host A's end of the veth."""
        out = _ip("-n", self.ns["a"], "-s", "-j", "link", "show", "dev", self.veth["a"])
        stats = json.loads(out.stdout)[0]["stats64"]
        return {"a_to_b": stats["tx"]["packets"], "b_to_a": stats["rx"]["packets"]}

    def remove(self):
        for host in "ab":
            pids = _ip("netns", "pids", self.ns[host], check=False).stdout.split()
            for pid in pids:              # only our own processes live in these namespaces
                try:
                    os.kill(int(pid), signal.SIGKILL)
                except (ProcessLookupError, ValueError):
                    pass
            _ip("netns", "del", self.ns[host], check=False)  # takes its veth end along
        _ip("link", "del", self.veth["a"], check=False)      # if it never left the root ns


@pytest.fixture(scope="module")
def hosts(request):
    if os.geteuid() != 0:
        pytest.skip(f"two hosts: network namespaces need root (euid is {os.geteuid()})")
    if shutil.which("ip") is None:
        pytest.skip("two hosts: no `ip` command (iproute2) to make network namespaces")
    h = Hosts(str(os.getpid()))
    request.addfinalizer(h.remove)
    made = _ip("netns", "add", h.ns["a"], check=False)
    if made.returncode != 0:
        pytest.skip(f"two hosts: `ip netns add` failed: {made.stderr.strip()}")
    _ip("netns", "add", h.ns["b"])
    made = _ip("link", "add", h.veth["a"], "type", "veth", "peer", "name", h.veth["b"],
               check=False)
    if made.returncode != 0:
        pytest.skip(f"two hosts: cannot make a veth pair: {made.stderr.strip()}")
    for host in "ab":
        _ip("link", "set", h.veth[host], "netns", h.ns[host])
        _ip("-n", h.ns[host], "addr", "add", f"{ADDR[host]}/24", "dev", h.veth[host])
        _ip("-n", h.ns[host], "link", "set", "lo", "up")
        _ip("-n", h.ns[host], "link", "set", h.veth[host], "up")
    return h


def _scenario():
    data = yaml.safe_load(SCENARIO.read_text(encoding="utf-8"))
    data["goal"]["turn_angle_rad"] = TURN_RAD
    data["name"] += "_two_hosts"
    data["max_wall_time_s"] = 60.0
    # A rendezvous every period (the controller's max_schedule_s 0): the traffic counted
    # below is a state and a command each period.
    data.setdefault("controller", {})["max_schedule_s"] = 0.0
    return data


# static_peers in every tier (the settings the project's LOCALHOST default needs); subnet
# only in the whole suite: each turn takes 7-14 s of wall time on the shared 2-core box.
@pytest.mark.parametrize("discovery", ["static_peers",
                                       pytest.param("subnet", marks=pytest.mark.slow)])
def test_turn_across_two_hosts(hosts, discovery, tmp_path):
    spec = _scenario()
    sc = scenario_from_mapping(spec)
    env = {k: v for k, v in os.environ.items() if k != "ROS_STATIC_PEERS"}
    env["FASTDDS_BUILTIN_TRANSPORTS"] = "UDPv4"
    host_env = {"a": DISCOVERY[discovery](ADDR["b"]), "b": DISCOVERY[discovery](ADDR["a"])}
    where = {"plant": "a", "controller": "b", "power_monitor": "b"}
    specs = graph_specs(sc, write_parameter_files(sc, tmp_path))
    for node in specs:
        node.prefix, node.env = hosts.prefix(where[node.name]), host_env[where[node.name]]

    before = hosts.packets()
    wall0 = time.monotonic()
    graph = Graph(specs, env=env, log_dir=tmp_path / "logs").start()
    try:
        with open(tmp_path / "logs" / "client.log", "wb") as err:
            client = subprocess.Popen(
                [*hosts.prefix("b"), sys.executable, str(CLIENT), json.dumps(spec),
                 ",".join(where)], env={**env, **host_env["b"]}, stdout=subprocess.PIPE,
                stderr=err, stdin=subprocess.DEVNULL)
            try:
                # a safety net: the client gives up by itself (discovery, settle, result)
                deadline = time.monotonic() + 60.0 + sc.max_wall_time_s
                while client.poll() is None and time.monotonic() < deadline:
                    graph.check()
                    time.sleep(0.2)
            finally:
                if client.poll() is None:
                    client.kill()
                out = client.communicate()[0].decode()
    finally:
        codes = graph.stop()
    wall_s = time.monotonic() - wall0
    after = hosts.packets()
    log = (tmp_path / "logs" / "client.log").read_text(errors="replace")[-2000:]
    assert client.returncode == 0, f"client exit {client.returncode}: {out}\n{log}"
    got = json.loads(out.strip().splitlines()[-1])
    sent = {k: after[k] - before[k] for k in after}
    print(f"two hosts ({discovery}): discovery {got['discovery_s']:.2f} s, turn "
          f"{got['turn_wall_time_s']:.2f} s, all {wall_s:.2f} s; veth packets {sent}; turn "
          f"time {got['turn_time_s']} s, energy {got['energy_j']} J; exit codes {codes}")

    assert got["error"] == "NONE", got["error_msg"]
    # A node that died during the turn failed graph.check() above. The exit codes on
    # stop are only shown: on a loaded machine a node has been seen to need more than
    # Graph.stop()'s 5 s after SIGINT (SIGKILLed, -9), which is no two-hosts matter.
    # Reference: the ROS-free cores stepped in a plain loop (test_graph_turns.offline),
    # the same reference and tolerance as the one-host graph tests (0.5 %).
    ref = offline(sc)
    assert got["turn_time_s"] == pytest.approx(ref["turn_time_s"], rel=GRAPH_VS_CORE_REL)
    assert got["energy_j"] == pytest.approx(ref["energy_j"], rel=GRAPH_VS_CORE_REL)
    assert got["final_error_rad"] <= ARRIVE_TOL_RAD
    assert got["final_rate_rad_s"] <= RATE_TOL_RAD_S
    # Tighter, since 0.5 % is 3 periods here: the link lost or doubled no period. In
    # lockstep the graph ends on the core's period (a command later than the plant's
    # lockstep_timeout_s, 2 s, would change the history), and the power monitor's books
    # are within half a mean period's energy of the core's (one sample of
    # reflectivity_applied lost over the link would be a whole period's).
    periods = round(got["turn_time_s"] / sc.control_period_s)
    assert periods == round(ref["turn_time_s"] / sc.control_period_s)
    assert abs(got["energy_j"] - ref["energy_j"]) <= 0.5 * ref["energy_j"] / periods
    # The traffic crossed the veth: at least one datagram per control period each way
    # (the state out, the command back), not only discovery.
    assert sent["a_to_b"] >= periods and sent["b_to_a"] >= periods, sent
