"""Recorder node: every topic of the graph into a rosbag2 bag directory (``metadata.yaml``
beside one MCAP file) readable without our packages, and/or served live over the Foxglove
WebSocket protocol.

Our replacement for ``ros2 bag record -a -s mcap``, which the PyPI wheels do not ship.

- Discovers topics every ``discovery_period_s`` and subscribes to each with ``raw=True``:
  the serialized CDR bytes go to the file (and the live view) untouched, nothing is
  deserialized.
- QoS follows the publishers as rosbag2 does (``Rosbag2QoS::adapt_request_to_offers`` in
  ``rosbag2_storage/src/rosbag2_storage/qos.cpp``): reliable if every publisher offers
  it, else best effort; transient local if every publisher offers it (so a latched
  ``sail_state`` or ``film_shape`` sent before the recorder joined is still recorded);
  the reader keeps all samples (KEEP_ALL), so a burst is queued, not dropped.
- The file is what rosbag2 Jazzy's MCAP storage plugin writes (:mod:`.bag` names the
  sources): profile ``ros2``, message encoding ``cdr``, one schema per type named
  ``pkg/msg/Type`` in ``ros2msg`` encoding with the complete definition in rosbag2's
  concatenated layout (:mod:`.ros2msg`), the offered QoS and the type hash in each
  channel's metadata, and the ``rosbag2`` metadata record. On close, ``metadata.yaml``
  is written beside it from the file's own summary (:func:`.bag.write_metadata`).
- **log_time and publish_time are simulated time, in ns**: a message that begins with a
  ``std_msgs/Header`` (``sail_state``, ``film_shape``, ``energy``, ``reflectivity_*``,
  ``imu``, ``/diagnostics``) is logged at its own ``header.stamp``; ``/clock`` at its
  ``clock``; any other message (action feedback and status, ``/tf``, ``sail_markers``,
  ``/rosout``, ``/parameter_events``) at the newest simulated time seen so far on the
  stamped topics. A tool's time axis is then the simulation's, as in a ``use_sim_time``
  graph.
- ``--live-port``: the same channels and messages go to a Foxglove WebSocket server
  (the ``foxglove-sdk`` package) on 127.0.0.1, which also broadcasts the simulated time,
  so the Foxglove app connects to the running graph (``ws://127.0.0.1:PORT``).
- **A run never ends for the recorder's sake.** The file is readable at every moment up
  to its last chunk (:mod:`.bag_stream`): chunks are written when full and at least
  every ``--flush-every-s``, each followed by the summary and footer, and ``metadata.yaml`` is
  written beside them then, so a ``kill -9``, a crash or a full disk leaves a bag that
  rosbags and mcap read. Any stamp is tolerated: a message stamped before 0 (which MCAP
  cannot log) is logged at the newest simulated time seen, and counted. A write that
  fails (ENOSPC) stops the recording with an ERROR on ``/diagnostics`` (``sail/recorder``)
  and in the log; the node, and the graph, go on. No callback kills it
  (:class:`sail_ros_common.guarded_node.GuardedNode`).
- On SIGINT or SIGTERM it takes what is still queued, closes the file (summary and index
  written, then ``metadata.yaml``) and exits 0 (1 if the recording had stopped).

Command line (a console script of sail_tools)::

    recorder [--output FILE.mcap] [--live-port PORT] [--exclude REGEX]
             [--flush-every-s S] [--ros-args ...]
"""

from __future__ import annotations

import argparse
import importlib
import re
import signal
import sys
import time
from pathlib import Path

from sail_core.status import Level

from . import bag
from .bag_stream import McapSink
from .cdr import cdr_stamp_ns
from .ros2msg import DefinitionError, full_definition, own_definition, split_type

NS = 1_000_000_000
STATUS_EVERY_S = 1.0             # wall seconds between the recorder's /diagnostics


# -- message types --------------------------------------------------------------------
def message_class(type_name: str):
    """The generated Python class of ``pkg/msg/T`` or ``pkg/action/A_Suffix``."""
    package, kind, name = split_type(type_name)
    module = importlib.import_module(f"{package}.{kind}")
    if hasattr(module, name):
        return getattr(module, name)
    base, _, suffix = name.partition("_")
    try:
        return getattr(getattr(module, base).Impl, suffix)
    except AttributeError:
        raise DefinitionError(f"no Python class for {type_name}") from None


def starts_with_stamp(type_name: str) -> bool:
    """Whether the serialized message begins with a builtin_interfaces/Time of simulated
    time: a std_msgs/Header first field, or rosgraph_msgs/Clock."""
    if type_name == "rosgraph_msgs/msg/Clock":
        return True
    try:
        text = own_definition(type_name)
    except DefinitionError:
        return False
    for line in text.splitlines():
        line = line.split("#", 1)[0].strip()
        if line:
            return line.split()[0] == "std_msgs/Header"
    return False


# -- QoS ------------------------------------------------------------------------------
def qos_for(publishers) -> "object":
    """The reader QoS for a topic with these publishers (rosbag2's rule), KEEP_ALL."""
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

    reliable = all(p.qos_profile.reliability == ReliabilityPolicy.RELIABLE for p in publishers)
    latched = bool(publishers) and all(
        p.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL for p in publishers)
    return QoSProfile(history=HistoryPolicy.KEEP_ALL,
                      reliability=ReliabilityPolicy.RELIABLE if reliable
                      else ReliabilityPolicy.BEST_EFFORT,
                      durability=DurabilityPolicy.TRANSIENT_LOCAL if latched
                      else DurabilityPolicy.VOLATILE)


# -- where the messages go ------------------------------------------------------------
class LiveSink:
    """A Foxglove WebSocket server on 127.0.0.1 that serves the same channels live."""

    def __init__(self, port: int):
        import foxglove

        self._foxglove = foxglove
        self.server = foxglove.start_server(name="sail", host="127.0.0.1", port=port,
                                            capabilities=[foxglove.Capability.Time])
        self.last_time_ns = -1

    def add_channel(self, topic: str, type_name: str, definition: str, metadata: dict):
        schema = self._foxglove.Schema(name=type_name, encoding="ros2msg",
                                       data=definition.encode("utf-8"))
        return self._foxglove.Channel(topic, schema=schema, message_encoding="cdr",
                                      metadata=metadata)

    def write(self, channel, t_ns: int, data: bytes, sequence: int) -> None:
        channel.log(data, log_time=t_ns)
        if t_ns > self.last_time_ns:
            self.last_time_ns = t_ns
            self.server.broadcast_time(t_ns)

    def flush(self) -> None:
        """Nothing is held back from a live view."""

    def close(self) -> None:
        self.server.stop()

    def abandon(self) -> None:
        self.server.stop()


# -- the node -------------------------------------------------------------------------
class Recorder:
    """Owns an rclpy node and the sinks; :meth:`discover` subscribes to new topics.
    ``diagnostics`` (a :class:`sail_ros_common.diagnostics.Diagnostics`, optional) gets
    the recorder's status (:meth:`publish_status`)."""

    def __init__(self, node, sinks, exclude: "str | None" = None, diagnostics=None):
        self.node = node
        self.sinks = list(sinks)
        self.diagnostics = diagnostics
        self.stopped: dict = {}        # sink -> why it stopped recording
        self.stamps_replaced = 0       # messages stamped before 0, logged at sim time
        self.exclude = re.compile(exclude) if exclude else None
        self.channels: dict = {}       # topic -> one channel handle per sink
        self.counts: dict = {}         # topic -> messages written
        self.skipped: dict = {}        # topic -> why it is not recorded
        self.subscriptions = []
        self.sim_time_ns = 0
        self.last_message_wall = time.monotonic()

    def discover(self) -> None:
        me = self.node.get_name()
        for topic, types in self.node.get_topic_names_and_types():
            if topic in self.channels or topic in self.skipped:
                continue
            if self.exclude and self.exclude.search(topic):
                self.skipped[topic] = "excluded"
                continue
            pubs = [p for p in self.node.get_publishers_info_by_topic(topic)
                    if p.node_name != me]
            if not pubs:
                continue                  # nobody publishes (yet): look again later
            if len(types) != 1:
                self.skipped[topic] = f"more than one type: {types}"
                self.node.get_logger().warn(f"not recording {topic}: {self.skipped[topic]}")
                continue
            try:
                self._subscribe(topic, types[0], pubs)
            except (DefinitionError, ImportError) as exc:
                self.skipped[topic] = str(exc)
                self.node.get_logger().warn(f"not recording {topic}: {exc}")

    def _subscribe(self, topic: str, type_name: str, pubs) -> None:
        cls = message_class(type_name)
        definition = full_definition(type_name)
        metadata = {"offered_qos_profiles": bag.offered_qos_yaml(pubs),
                    "topic_type_hash": str(pubs[0].topic_type_hash)}
        channels = [sink.add_channel(topic, type_name, definition, metadata)
                    for sink in self.sinks]
        self.channels[topic] = channels
        self.counts[topic] = 0
        stamped = starts_with_stamp(type_name)

        def on_message(data: bytes, topic=topic, channels=channels, stamped=stamped):
            t_ns = cdr_stamp_ns(data) if stamped else None
            if t_ns is not None and t_ns < 0:
                self.stamps_replaced += 1
                t_ns = None
            if t_ns is None:
                t_ns = self.sim_time_ns
            else:
                self.sim_time_ns = max(self.sim_time_ns, t_ns)
            self.counts[topic] += 1
            for sink, channel in zip(self.sinks, channels):
                if sink not in self.stopped:
                    self._write_or_stop(sink, sink.write, channel, t_ns, data, self.counts[topic])
            self.last_message_wall = time.monotonic()

        self.subscriptions.append(self.node.create_subscription(
            cls, topic, on_message, qos_for(pubs), raw=True))

    def flush(self) -> None:
        """Every sink's chunk in progress out to its file (see :mod:`.bag_stream`)."""
        for sink in self.sinks:
            if sink not in self.stopped:
                self._write_or_stop(sink, sink.flush)

    def _write_or_stop(self, sink, method, *args) -> None:
        try:
            method(*args)
        except OSError as exc:
            where = getattr(sink, "output", "the live view")
            self.stopped[sink] = (f"recording stopped: cannot write {where}: "
                                  f"{exc.strerror or exc}; the file holds what was written "
                                  "up to its last chunk, and the graph goes on")
            self.node.get_logger().error(self.stopped[sink])
            sink.abandon()
            self.publish_status()

    def publish_status(self) -> None:
        """``sail/recorder`` on ``/diagnostics``: ERROR while a recording has stopped."""
        if self.diagnostics is None:
            return
        from sail_ros_common.conversions import time_msg_ns

        message = next(iter(self.stopped.values()), "recording")
        self.diagnostics.publish(
            time_msg_ns(self.sim_time_ns), Level.ERROR if self.stopped else Level.OK, message,
            [("messages", sum(self.counts.values())), ("topics", len(self.channels)),
             ("recording", "no" if self.stopped else "yes"),
             ("stamps_replaced", self.stamps_replaced)], periodic=True)

    def close(self) -> None:
        for sink in self.sinks:
            if sink not in self.stopped:
                self._write_or_stop(sink, sink.close)


def main(argv=None) -> int:
    import rclpy
    from rclpy.signals import SignalHandlerOptions
    from rclpy.utilities import remove_ros_args

    from sail_ros_common.node import EXECUTORS, make_executor

    argv = sys.argv if argv is None else argv
    parser = argparse.ArgumentParser(prog="recorder", description=__doc__.split("\n\n")[0])
    parser.add_argument("--output", default=None, help="the MCAP file to write; "
                        "metadata.yaml goes beside it")
    parser.add_argument("--live-port", type=int, default=None,
                        help="serve the topics live over the Foxglove WebSocket protocol "
                        "on 127.0.0.1:PORT")
    parser.add_argument("--exclude", default=None, help="regular expression: topics not "
                        "to record")
    parser.add_argument("--discovery-period-s", type=float, default=0.1,
                        help="how often to look for new topics, wall s")
    parser.add_argument("--flush-every-s", type=float, default=1.0,
                        help="wall seconds between chunks written (the file is readable "
                        "up to its last chunk after a kill)")
    parser.add_argument("--executor", choices=EXECUTORS, default=None,
                        help="rclpy executor: the EventsExecutor (about 3x less overhead "
                        "per message) or the SingleThreadedExecutor (default: as the "
                        "nodes, $SAIL_EXECUTOR or events)")
    args = parser.parse_args(remove_ros_args(argv)[1:])
    if args.output is None and args.live_port is None:
        parser.error("give --output FILE.mcap, --live-port PORT or both")
    stop = []
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda signum, frame: stop.append(signum))
    sinks = []
    try:
        if args.output is not None:
            sinks.append(McapSink(Path(args.output)))
        if args.live_port is not None:
            sinks.append(LiveSink(args.live_port))
    except OSError as exc:
        print(f"recorder: cannot write {args.output}: {exc.strerror}", file=sys.stderr)
        return 2
    except RuntimeError as exc:        # foxglove: the port is taken
        print(f"recorder: cannot serve on port {args.live_port}: {exc}", file=sys.stderr)
        return 2
    rclpy.init(args=argv, signal_handler_options=SignalHandlerOptions.NO)
    from sail_ros_common.diagnostics import Diagnostics
    from sail_ros_common.guarded_node import GuardedNode

    node = GuardedNode("recorder")
    rec = Recorder(node, sinks, args.exclude,
                   Diagnostics(node, "recorder", "sail_recorder", namespace="/"))
    executor = make_executor(args.executor)
    executor.add_node(node)
    next_look = next_flush = next_status = 0.0
    try:
        while not stop:
            now = time.monotonic()
            if now >= next_look:
                rec.discover()
                next_look = now + args.discovery_period_s
            if now >= next_flush:
                rec.flush()
                next_flush = now + args.flush_every_s
            if now >= next_status:
                rec.publish_status()
                next_status = now + STATUS_EVERY_S
            executor.spin_once(timeout_sec=0.02)
        # Take what is still queued: stop when nothing has come for 0.2 s (at most 3 s).
        quiet_s, give_up = 0.2, time.monotonic() + 3.0
        while time.monotonic() - rec.last_message_wall < quiet_s and time.monotonic() < give_up:
            executor.spin_once(timeout_sec=0.02)
    finally:
        rec.close()
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown()
    total = sum(rec.counts.values())
    where = " and ".join(([args.output] if args.output else [])
                         + ([f"ws://127.0.0.1:{args.live_port}"] if args.live_port else []))
    print(f"recorder: wrote {total} messages on {len(rec.channels)} topics to {where} "
          f"(CPU {time.process_time():.2f} s)", file=sys.stderr)
    for line in rec.stopped.values():
        print(f"recorder: {line}", file=sys.stderr)
    return 1 if rec.stopped else 0


if __name__ == "__main__":
    sys.exit(main())
