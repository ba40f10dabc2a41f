"""Graph tier: ``./sail run --live`` serves the running graph over the Foxglove WebSocket
protocol, and a plain WebSocket client (as the Foxglove app) receives and decodes it.

The client speaks the protocol itself (foxglove/ws-protocol, as ``foxglove.sdk.v1``):
it reads the server's ``advertise``, subscribes to ``/sail_state``, and decodes the binary
``messageData`` frames (opcode 1: subscription id, log time, CDR payload) with rosbags,
from the schema the server advertised, knowing nothing of sail_msgs.
"""

import json
import math
import socket
import struct
import subprocess
import time
from pathlib import Path

import yaml
from ament_index_python.packages import get_package_prefix
from websockets.exceptions import ConnectionClosed
from websockets.sync.client import connect

RUN = Path(get_package_prefix("sail_bringup")) / "lib" / "sail_bringup" / "run_scenario"
SCENARIO = {
    "name": "live_check", "model": "multibody", "with_flywheel": True,
    "control_period_s": 2.0, "mode": "realtime", "speed_factor": 40.0,
    "goal": {"target": "turn_angle", "turn_angle_rad": 0.1, "strategy": "closed_loop",
             "sector_angle_rad": "pi"},
}
SUBPROTOCOL = "foxglove.sdk.v1"
MESSAGE_DATA = 0x01
WANTED = 20            # states to receive
OFFERED = {"/sail_state", "/energy", "/reflectivity_applied", "/sail_markers", "/tf",
           "/diagnostics"}   # advertised once their publishers are up (the markers last)


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _connect(port: int, proc, timeout_s: float = 40.0):
    deadline = time.monotonic() + timeout_s
    while True:
        try:
            return connect(f"ws://127.0.0.1:{port}", subprotocols=[SUBPROTOCOL],
                           open_timeout=2, max_size=None)
        except OSError:
            assert proc.poll() is None, "the run ended before its live server came up"
            assert time.monotonic() < deadline, "no live server"
            time.sleep(0.2)


def test_a_live_run_serves_its_topics_to_a_websocket_client(tmp_path):
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    scenario = tmp_path / "live_check.yaml"
    scenario.write_text(yaml.safe_dump(SCENARIO))
    port = _free_port()
    proc = subprocess.Popen([str(RUN), str(scenario), "--live", "--live-port", str(port),
                             "--quiet", "--no-record", "--output", str(tmp_path / "run")],
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    try:
        with _connect(port, proc) as ws:
            channels, states = {}, []
            deadline = time.monotonic() + 60
            while (len(states) < WANTED or not OFFERED <= set(channels)) \
                    and time.monotonic() < deadline:
                try:
                    frame = ws.recv(timeout=10)
                except ConnectionClosed:
                    break           # the run ended: the asserts below say what was missing
                if isinstance(frame, str):
                    op = json.loads(frame)
                    if op["op"] == "advertise":
                        channels.update({c["topic"]: c for c in op["channels"]})
                elif frame[0] == MESSAGE_DATA:
                    sub_id, log_time_ns = struct.unpack_from("<IQ", frame, 1)
                    assert sub_id == 7
                    states.append((log_time_ns, frame[13:]))
                # foxglove-sdk can advertise a channel a moment before it takes
                # subscriptions to it ("attempted to subscribe to unknown channel" in its
                # log, nothing to the client): until data comes, ask again at each frame
                # the server sends (advertisements, time); a repeat is ignored.
                if "/sail_state" in channels and not states:
                    ws.send(json.dumps({"op": "subscribe", "subscriptions": [
                        {"id": 7, "channelId": channels["/sail_state"]["id"]}]}))
    finally:
        proc.terminate()
        err = proc.communicate(timeout=30)[1]
    assert len(states) >= WANTED and OFFERED <= set(channels), \
        (len(states), sorted(channels), err)
    channel = channels["/sail_state"]
    assert (channel["encoding"], channel["schemaEncoding"], channel["schemaName"]) == \
        ("cdr", "ros2msg", "sail_msgs/msg/SailState")
    store = get_typestore(Stores.EMPTY)
    store.register(get_types_from_msg(channel["schema"], channel["schemaName"]))
    stamps = []
    for log_time_ns, payload in states:
        msg = store.deserialize_cdr(payload, channel["schemaName"])
        stamp_ns = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
        assert log_time_ns == stamp_ns          # served at simulated time, as recorded
        q = msg.q_despun_to_inertial
        assert math.isclose(math.hypot(q.x, q.y, q.z, q.w), 1.0, abs_tol=1e-9)
        assert msg.model == "multibody" and msg.has_flywheel
        assert msg.header.frame_id == "inertial"
        stamps.append(stamp_ns)
    assert stamps == sorted(stamps) and stamps[-1] > stamps[0]
