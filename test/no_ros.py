"""Run test files where ROS cannot be imported: proof that the code they test needs no
rclpy, no message package and no ROS glue (the nodes' ROS-free logic)."""

import subprocess
import sys
from pathlib import Path

BLOCKED = ("rclpy", "rcl_interfaces", "builtin_interfaces", "sail_msgs", "sail_ros_common",
           "std_msgs", "geometry_msgs", "sensor_msgs", "diagnostic_msgs", "rosgraph_msgs",
           "action_msgs")

_BOOT = f"""
import importlib.abc, sys
class NoRos(importlib.abc.MetaPathFinder):
    def find_spec(self, name, path=None, target=None):
        if name.split(".")[0] in {BLOCKED!r}:
            raise ImportError(f"{{name}} is blocked: this code must run without ROS")
        return None
sys.meta_path.insert(0, NoRos())
import pytest
sys.exit(pytest.main(sys.argv[1:]))
"""


def run_without_ros(*test_files: "str | Path") -> subprocess.CompletedProcess:
    """pytest on ``test_files`` in a fresh interpreter that cannot import ROS."""
    root = Path(__file__).resolve().parents[1]
    return subprocess.run([sys.executable, "-c", _BOOT, "-q", "-p", "no:cacheprovider",
                           *map(str, test_files)], cwd=root, capture_output=True, text=True)
