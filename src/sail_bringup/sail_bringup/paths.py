"""Where the graph's installed files are: found through the ament index, so they work in
colcon's default isolated install as in a merged or symlinked one, and in a native
install alike."""

from __future__ import annotations

import os
from pathlib import Path

PACKAGE = "sail_bringup"


def share_dir() -> Path:
    """``share/sail_bringup`` of the install this package was found in."""
    from ament_index_python.packages import get_package_share_directory

    return Path(get_package_share_directory(PACKAGE))


def config_file(name: str) -> Path:
    """An installed parameter file, e.g. ``config_file("plant.yaml")``."""
    return share_dir() / "config" / name


def launch_file(name: str = "sail.launch.yaml") -> Path:
    """An installed launch file: ``share/sail_bringup/launch/NAME``."""
    return share_dir() / "launch" / name


def scenarios_dir() -> Path:
    """The installed scenarios (``share/sail_bringup/scenarios``), or $SAIL_SCENARIOS."""
    env = os.environ.get("SAIL_SCENARIOS")
    return Path(env) if env else share_dir() / "scenarios"


def find_scenario(name_or_path: str) -> Path:
    """A scenario file: ``name_or_path`` itself if it exists, else the installed scenario
    of that name (with or without ``.yaml``). The path returned may not exist; loading
    it then says so."""
    path = Path(name_or_path)
    if path.exists():
        return path
    for candidate in (scenarios_dir() / name_or_path, scenarios_dir() / f"{name_or_path}.yaml"):
        if candidate.exists():
            return candidate
    return path
