"""A recording as a rosbag2 bag: QoS metadata and ``metadata.yaml`` as rosbag2 Jazzy writes
them, so that ``ros2 bag info RUN_DIR`` and ``ros2 bag play RUN_DIR`` open a run folder.

Sources, rosbag2 on Jazzy (metadata version 9):

- QoS: ``rosbag2_storage/src/rosbag2_storage/qos.cpp`` (``convert<Rosbag2QoS>::encode``,
  ``serialize_rclcpp_qos_vector``): a YAML list, one entry per publisher, with the keys
  below in this order; from version 9 on the policies are the strings of
  ``rmw/qos_string_conversions`` (``keep_last``, ``reliable``, ``transient_local``,
  ``automatic``; ``unknown`` for an UNKNOWN policy, which is what an endpoint query
  returns for history), durations as ``{sec, nsec}`` of the rmw_time_t (infinite is
  RMW_DURATION_INFINITE, ``{sec: 9223372036, nsec: 854775807}``).
- MCAP channels: ``rosbag2_storage_mcap/src/mcap_storage.cpp`` (``create_topic``): the
  metadata keys ``offered_qos_profiles`` (that YAML) and ``topic_type_hash``
  (``RIHS01_...``), message encoding ``cdr``, schema named by the type
  (``pkg/msg/Type``); ``update_metadata`` adds a Metadata record ``rosbag2`` with
  ``ROS_DISTRO``; log time and publish time equal.
- ``metadata.yaml``: ``rosbag2_storage/include/rosbag2_storage/yaml.hpp``
  (``convert<BagMetadata>::encode`` and the structs it calls), under the key
  ``rosbag2_bagfile_information``; the counts and times as ``MCAPStorage::get_metadata``
  takes them from the file's Statistics record.
"""

from __future__ import annotations

import os
from pathlib import Path

import yaml

METADATA_FILE = "metadata.yaml"
METADATA_VERSION = 9
NS_PER_S = 1_000_000_000
ROS_DISTRO = os.environ.get("ROS_DISTRO") or "jazzy"
UNKNOWN = "unknown"


def _policy(enum_value) -> str:
    name = enum_value.name.lower()
    return UNKNOWN if name == UNKNOWN else name


def _duration(d) -> dict:
    ns = d.nanoseconds
    return {"sec": ns // NS_PER_S, "nsec": ns % NS_PER_S}


def qos_profile_entry(q) -> dict:
    """One offered profile (an rclpy QoSProfile) in rosbag2's version-9 layout."""
    return {"history": _policy(q.history), "depth": int(q.depth),
            "reliability": _policy(q.reliability), "durability": _policy(q.durability),
            "deadline": _duration(q.deadline), "lifespan": _duration(q.lifespan),
            "liveliness": _policy(q.liveliness),
            "liveliness_lease_duration": _duration(q.liveliness_lease_duration),
            "avoid_ros_namespace_conventions": bool(q.avoid_ros_namespace_conventions)}


def offered_qos_yaml(publishers) -> str:
    """The ``offered_qos_profiles`` string of a topic: the publishers' profiles."""
    return yaml.safe_dump([qos_profile_entry(p.qos_profile) for p in publishers],
                          sort_keys=False)


def bag_metadata(mcap_path: "str | Path") -> dict:
    """``rosbag2_bagfile_information`` of a bag whose one file is ``mcap_path``, from the
    file's summary (its Statistics, channels and schemas)."""
    from mcap.reader import make_reader

    mcap_path = Path(mcap_path)
    with open(mcap_path, "rb") as f:
        summary = make_reader(f).get_summary()
    if summary is None or summary.statistics is None:
        raise ValueError(f"{mcap_path}: no summary with statistics (was the file closed?)")
    stats = summary.statistics
    start = stats.message_start_time if stats.message_count else 0
    duration = (stats.message_end_time - start) if stats.message_count else 0
    topics = []
    for channel_id, channel in sorted(summary.channels.items()):
        topics.append({
            "topic_metadata": {
                "name": channel.topic,
                "type": summary.schemas[channel.schema_id].name,
                "serialization_format": channel.message_encoding,
                "offered_qos_profiles": channel.metadata.get("offered_qos_profiles", ""),
                "type_description_hash": channel.metadata.get("topic_type_hash", ""),
            },
            "message_count": stats.channel_message_counts.get(channel_id, 0),
        })
    return {
        "version": METADATA_VERSION,
        "storage_identifier": "mcap",
        "duration": {"nanoseconds": duration},
        "starting_time": {"nanoseconds_since_epoch": start},
        "message_count": stats.message_count,
        "topics_with_message_count": topics,
        "compression_format": "",
        "compression_mode": "",
        "relative_file_paths": [mcap_path.name],
        "files": [{"path": mcap_path.name,
                   "starting_time": {"nanoseconds_since_epoch": start},
                   "duration": {"nanoseconds": duration},
                   "message_count": stats.message_count}],
        "custom_data": None,
        "ros_distro": ROS_DISTRO,
    }


def write_metadata(mcap_path: "str | Path") -> Path:
    """Write ``metadata.yaml`` beside ``mcap_path``: its folder becomes a bag directory."""
    mcap_path = Path(mcap_path)
    out = mcap_path.parent / METADATA_FILE
    text = yaml.safe_dump({"rosbag2_bagfile_information": bag_metadata(mcap_path)},
                          sort_keys=False)
    tmp = out.with_suffix(".yaml.tmp")
    try:
        tmp.write_text(text, encoding="utf-8")
        tmp.replace(out)
    finally:
        tmp.unlink(missing_ok=True)        # a write that failed (a full disk) leaves none
    return out
