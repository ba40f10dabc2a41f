"""Who writes a topic, from endpoint discovery: the single-writer rule's input.

A topic with one owner (``/clock``, ``sail_state``, ``reflectivity_applied``, ``energy``,
``reflectivity_cmd``) is contested while discovery reports more than one writer on it.
Jazzy's message info carries no publisher GID, so a sample cannot be tied to its writer:
the count is what a node can judge by.
"""

from rclpy.node import Node


def publisher_names(node: Node, topic: str) -> list:
    """Fully qualified names of the nodes publishing on ``topic``, sorted (one entry per
    writer: a node with two writers on it is named twice)."""
    return sorted(i.node_namespace.rstrip("/") + "/" + i.node_name
                  for i in node.get_publishers_info_by_topic(topic))
