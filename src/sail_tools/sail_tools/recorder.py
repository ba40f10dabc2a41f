"""Recorder node: every topic of the graph into one MCAP file, readable without our packages.

Our replacement for `ros2 bag record -a -s mcap`, which the PyPI wheels do not ship.

- Discovers topics every ``discovery_period_s`` and subscribes to each with ``raw=True``:
  the serialized CDR bytes go to the file untouched, nothing is deserialized.
- QoS follows the publishers, as rosbag2 does: reliable unless a publisher offers best
  effort only, transient local if every publisher offers it (so a latched
  ``sail_state`` or ``film_shape`` sent before the recorder joined is still recorded);
  the reader keeps all samples (KEEP_ALL), so a burst is queued, not dropped.
- The file follows the MCAP ``ros2`` profile: message encoding ``cdr``, schema encoding
  ``ros2msg`` holding the full message definition with every dependency (the rosbag2
  layout: the type's own .msg text first, then for each nested type a line of 80 ``=``
  and ``MSG: pkg/msg/Type``), and the offered QoS in each channel's
  ``offered_qos_profiles``. The definitions are read from the ``.msg`` and ``.action``
  files in each package's share folder (the ament index).
- **log_time and publish_time are simulated time, in ns**: a message that begins with a
  ``std_msgs/Header`` (``sail_state``, ``film_shape``, ``energy``, ``reflectivity_*``,
  ``imu``, ``/diagnostics``) is logged at its own ``header.stamp``; ``/clock`` at its
  ``clock``; any other message (action feedback and status, ``/rosout``,
  ``/parameter_events``) at the newest simulated time seen so far on the stamped topics.
  A tool's time axis is then the simulation's, as in a ``use_sim_time`` graph.
- On SIGINT or SIGTERM it takes what is still queued, closes the file (summary and index
  written) and exits 0.

Command line (a console script of sail_tools)::

    recorder --output FILE.mcap [--exclude REGEX] [--ros-args ...]
"""

from __future__ import annotations

import argparse
import importlib
import re
import signal
import struct
import sys
import time
from pathlib import Path

NS = 1_000_000_000
SEPARATOR = "=" * 80
PRIMITIVES = {"bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16",
              "uint16", "int32", "uint32", "int64", "uint64", "string", "wstring"}
ACTION_SECTIONS = ("Goal", "Result", "Feedback")
ACTION_WRAPPERS = {
    # Types rosidl derives from an .action file, beyond its three sections.
    "FeedbackMessage": "unique_identifier_msgs/UUID goal_id\n{name}_Feedback feedback\n",
}


class DefinitionError(LookupError):
    """A message definition (or one it depends on) could not be found."""


# -- message definitions (ros2msg) -----------------------------------------------------
def _split_type(type_name: str) -> "tuple[str, str, str]":
    parts = type_name.split("/")
    if len(parts) == 3:
        return parts[0], parts[1], parts[2]
    if len(parts) == 2:
        return parts[0], "msg", parts[1]
    raise DefinitionError(f"'{type_name}' is not a ROS type name like pkg/msg/Type")


def _share_dir(package: str) -> Path:
    from ament_index_python.packages import PackageNotFoundError, get_package_share_directory

    try:
        return Path(get_package_share_directory(package))
    except PackageNotFoundError:
        raise DefinitionError(f"package '{package}' is not in the ament index") from None


def own_definition(type_name: str) -> str:
    """The .msg text of one type (no dependencies), from its package's share folder.

    ``pkg/msg/T`` reads ``share/pkg/msg/T.msg``. ``pkg/action/A_Goal`` (``_Result``,
    ``_Feedback``) is that section of ``share/pkg/action/A.action``;
    ``pkg/action/A_FeedbackMessage`` is the goal id plus the feedback, as rosidl makes it.
    """
    package, kind, name = _split_type(type_name)
    share = _share_dir(package)
    if kind == "msg":
        path = share / "msg" / f"{name}.msg"
        if not path.is_file():
            raise DefinitionError(f"no definition of {type_name}: {path} does not exist")
        return path.read_text(encoding="utf-8")
    if kind == "action":
        base, _, suffix = name.partition("_")
        path = share / "action" / f"{base}.action"
        if not path.is_file():
            raise DefinitionError(f"no definition of {type_name}: {path} does not exist")
        if suffix in ACTION_WRAPPERS:
            return ACTION_WRAPPERS[suffix].format(name=base)
        if suffix in ACTION_SECTIONS:
            sections = re.split(r"^---\s*$", path.read_text(encoding="utf-8"),
                                flags=re.MULTILINE)
            return sections[ACTION_SECTIONS.index(suffix)].strip("\n") + "\n"
    raise DefinitionError(f"no definition of {type_name}: only msg types and action "
                          "goal/result/feedback types are recorded")


def _dependencies(package: str, text: str) -> list:
    """The complex field types of a .msg text, as ``pkg/msg/Type``, in order."""
    out = []
    for line in text.splitlines():
        line = line.split("#", 1)[0].strip()
        if not line:
            continue
        field_type = line.split()[0]
        base = re.sub(r"\[.*\]$", "", field_type)       # arrays: T[], T[3], T[<=3]
        base = re.sub(r"<=\d+$", "", base)               # bounded strings
        if base in PRIMITIVES:
            continue                                     # (constants are primitive too)
        pkg, _, name = base.rpartition("/")
        dep = f"{pkg or package}/msg/{name}"
        if name.endswith(("_Goal", "_Result", "_Feedback")) and not pkg:
            dep = f"{package}/action/{name}"             # a section of this package's action
        if dep not in out:
            out.append(dep)
    return out


def full_definition(type_name: str) -> str:
    """The complete ``ros2msg`` definition of ``type_name`` (rosbag2's layout): its own
    text, then each nested type once, breadth first, under ``=`` * 80 and ``MSG: T``."""
    package = _split_type(type_name)[0]
    root = own_definition(type_name)
    parts = [root.rstrip("\n")]
    seen = {type_name}
    pending = _dependencies(package, root)
    while pending:
        dep = pending.pop(0)
        if dep in seen:
            continue
        seen.add(dep)
        text = own_definition(dep)
        parts.append(f"{SEPARATOR}\nMSG: {dep}\n" + text.rstrip("\n"))
        pending += _dependencies(_split_type(dep)[0], text)
    return "\n".join(parts) + "\n"


def message_class(type_name: str):
    """The generated Python class of ``pkg/msg/T`` or ``pkg/action/A_Suffix``."""
    package, kind, name = _split_type(type_name)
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


def cdr_stamp_ns(data: bytes) -> "int | None":
    """The Time at the start of a CDR message (after the 4-byte encapsulation), in ns."""
    if len(data) < 12:
        return None
    endian = "<" if data[1] & 1 else ">"
    sec, nanosec = struct.unpack_from(endian + "iI", data, 4)
    return sec * NS + nanosec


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


def offered_qos_yaml(publishers) -> str:
    """The channel's ``offered_qos_profiles``: a YAML list in rosbag2's layout."""
    import yaml

    def duration(d):
        ns = d.nanoseconds
        if ns <= 0 or ns >= 2**63 - 1:     # "infinite", as rosbag2 writes it
            return {"sec": 2147483647, "nsec": 4294967295}
        return {"sec": ns // NS, "nsec": ns % NS}

    profiles = []
    for p in publishers:
        q = p.qos_profile
        profiles.append({
            "history": int(q.history), "depth": int(q.depth),
            "reliability": int(q.reliability), "durability": int(q.durability),
            "deadline": duration(q.deadline), "lifespan": duration(q.lifespan),
            "liveliness": int(q.liveliness),
            "liveliness_lease_duration": duration(q.liveliness_lease_duration),
            "avoid_ros_namespace_conventions": bool(q.avoid_ros_namespace_conventions)})
    return yaml.safe_dump(profiles, sort_keys=False)


# -- the node -------------------------------------------------------------------------
class Recorder:
    """Owns an rclpy node and an MCAP writer; :meth:`discover` subscribes to new topics."""

    def __init__(self, node, output: Path, exclude: "str | None" = None):
        from mcap.writer import CompressionType, Writer

        self.node = node
        self.output = Path(output)
        self.output.parent.mkdir(parents=True, exist_ok=True)
        self._file = open(self.output, "wb")
        self.writer = Writer(self._file, compression=CompressionType.ZSTD)
        self.writer.start(profile="ros2", library="sail_tools recorder")
        self.exclude = re.compile(exclude) if exclude else None
        self.schemas: dict = {}        # type name -> schema id
        self.channels: dict = {}       # topic -> channel id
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
        if type_name not in self.schemas:
            self.schemas[type_name] = self.writer.register_schema(
                name=type_name, encoding="ros2msg",
                data=full_definition(type_name).encode("utf-8"))
        channel = self.writer.register_channel(
            topic=topic, message_encoding="cdr", schema_id=self.schemas[type_name],
            metadata={"offered_qos_profiles": offered_qos_yaml(pubs)})
        self.channels[topic] = channel
        self.counts[topic] = 0
        stamped = starts_with_stamp(type_name)

        def on_message(data: bytes, topic=topic, channel=channel, stamped=stamped):
            t_ns = cdr_stamp_ns(data) if stamped else None
            if t_ns is None:
                t_ns = self.sim_time_ns
            else:
                self.sim_time_ns = max(self.sim_time_ns, t_ns)
            self.counts[topic] += 1
            self.writer.add_message(channel, log_time=t_ns, data=data, publish_time=t_ns,
                                    sequence=self.counts[topic])
            self.last_message_wall = time.monotonic()

        self.subscriptions.append(self.node.create_subscription(
            cls, topic, on_message, qos_for(pubs), raw=True))

    def close(self) -> None:
        self.writer.finish()
        self._file.close()


def main(argv=None) -> int:
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.signals import SignalHandlerOptions
    from rclpy.utilities import remove_ros_args

    argv = sys.argv if argv is None else argv
    parser = argparse.ArgumentParser(prog="recorder", description=__doc__.split("\n\n")[0])
    parser.add_argument("--output", required=True, help="the MCAP file to write")
    parser.add_argument("--exclude", default=None, help="regular expression: topics not "
                        "to record")
    parser.add_argument("--discovery-period-s", type=float, default=0.1,
                        help="how often to look for new topics, wall s")
    parser.add_argument("--executor", choices=("events", "single"), default="events",
                        help="rclpy executor: the EventsExecutor (about 3x less overhead "
                        "per message) or the SingleThreadedExecutor")
    args = parser.parse_args(remove_ros_args(argv)[1:])
    stop = []
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda signum, frame: stop.append(signum))
    rclpy.init(args=argv, signal_handler_options=SignalHandlerOptions.NO)
    node = rclpy.create_node("recorder")
    try:
        rec = Recorder(node, Path(args.output), args.exclude)
    except OSError as exc:
        print(f"recorder: cannot write {args.output}: {exc.strerror}", file=sys.stderr)
        return 2
    if args.executor == "events":
        from rclpy.experimental import EventsExecutor
        executor = EventsExecutor()
    else:
        executor = SingleThreadedExecutor()
    executor.add_node(node)
    next_look = 0.0
    try:
        while not stop:
            now = time.monotonic()
            if now >= next_look:
                rec.discover()
                next_look = now + args.discovery_period_s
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
    print(f"recorder: wrote {total} messages on {len(rec.channels)} topics to {rec.output} "
          f"(CPU {time.process_time():.2f} s)", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
