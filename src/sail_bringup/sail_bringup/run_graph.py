"""The graph of a run: its parameter files, its nodes and the edges it waits for, for one
sail or several.

One sail: the nodes of ``launch/sail.launch.yaml`` with the run's parameter files.
Several (a scenario's ``sails``): one plant in the root namespace hosting them all (its
``sails`` parameter, each sail's own values under its name), and each sail's power
monitor and controller from the same launch file in the sail's namespace.
"""

from __future__ import annotations

import shlex
from pathlib import Path

import yaml

from .launch_file import load_launch_file
from .paths import launch_file
from .scenario import Scenario

RECORDER = "recorder"
MARKERS = "sail_markers"
RECORDING_FILE = "recording.mcap"


def _write(path: Path, values: dict) -> Path:
    # "/**": the file applies whatever the node's namespace and name (a node keyed by its
    # bare name is not found in a namespace, and its parameters are silently missed).
    path.write_text(yaml.safe_dump({"/**": {"ros__parameters": values}}, sort_keys=True))
    return path


def write_parameter_files(sc: Scenario, run_dir: Path) -> dict:
    """One ROS parameter file per node; returns ``{key: path}``: ``plant``, and for each
    sail ``controller`` and ``power_monitor`` (one sail) or ``NS/controller`` and
    ``NS/power_monitor``, and ``sail_markers`` for one sail."""
    run_dir.mkdir(parents=True, exist_ok=True)
    files = {"plant": _write(run_dir / "plant.yaml", sc.plant_parameters())}
    for ns, sail in sc.vehicles().items():
        for node, values in (("controller", sail.controller_parameters()),
                             ("power_monitor", sail.power_monitor_parameters())):
            key = f"{ns}/{node}" if ns else node
            files[key] = _write(run_dir / (key.replace("/", ".") + ".yaml"), values)
    if not sc.sails:
        files[MARKERS] = _write(run_dir / f"{MARKERS}.yaml", sc.markers_parameters())
    return files


def graph_specs(sc: Scenario, files: dict, recorder_args: "list | None" = None) -> list:
    """The nodes of the run, from ``sail_bringup/launch/sail.launch.yaml`` with its
    parameter files; with ``recorder_args`` also the recorder (first, so that it stops
    last) and, for one sail, the markers node (several sails would share its frames)."""
    extra = recorder_args is not None

    def nodes(namespace: str, ns: str, sail: Scenario, first: bool) -> list:
        """The launch file's nodes in ``namespace``, with sail ``ns``'s files."""
        prefix = f"{ns}/" if ns else ""
        args = {"namespace": namespace,
                "plant_params": str(files["plant"]),
                "power_monitor_params": str(files[prefix + "power_monitor"]),
                "controller_params": str(files[prefix + "controller"]),
                "attitude_estimate": "imu" if sail.estimator else "attitude_estimate",
                "markers": str(extra and not sc.sails).lower(),
                "record": str(extra and first).lower(),
                "recorder_args": shlex.join(recorder_args or [])}
        if MARKERS in files:
            args["markers_params"] = str(files[MARKERS])
        return load_launch_file(launch_file(), args)

    if not sc.sails:
        specs = nodes("", "", sc, True)
    else:
        first = next(iter(sc.sails))
        specs = [s for s in nodes("", first, sc.sails[first], True)
                 if s.name in (RECORDER, "plant")]
        for ns, sail in sc.sails.items():
            specs += [s for s in nodes(ns, ns, sail, False) if s.name not in (RECORDER, "plant")]
    if extra:        # the recording has the run from its first step (plant: start_readers)
        for spec in specs:
            if spec.name == "plant":
                spec.parameters["start_readers"] = [RECORDER]
    return specs


def graph_edges(sc: Scenario, recorded: bool = False) -> list:
    """``(topic, publisher, subscriber)`` of the README's diagram, for every sail; nodes
    by fully qualified name (the plant is in the root namespace). ``recorded``: also the
    markers node's (one sail), and the recorder as a subscriber of every topic of those
    edges: a topic whose publisher the runner had not yet seen when it looked would
    otherwise be subscribed late, and its first messages missed by the recording."""
    edges = []
    if recorded and not sc.sails:
        edges += [("/sail_state", "plant", MARKERS), ("/reflectivity_applied", "plant", MARKERS),
                  ("/sail_markers", MARKERS, RECORDER), ("/tf", MARKERS, RECORDER)]
    for ns, sail in sc.vehicles().items():
        t = f"/{ns}" if ns else ""
        n = f"{ns}/" if ns else ""
        edges += [(f"{t}/reflectivity_cmd", f"{n}controller", "plant"),
                  (f"{t}/sail_state", "plant", f"{n}controller"),
                  (f"{t}/reflectivity_applied", "plant", f"{n}power_monitor"),
                  (f"{t}/energy", f"{n}power_monitor", f"{n}controller"),
                  (f"{t}/reorient/_action/status", f"{n}controller", f"{n}power_monitor")]
        if sail.estimator:
            edges.append((f"{t}/imu", "plant", f"{n}controller"))
    if recorded:
        edges += sorted({(t, p, RECORDER) for t, p, _s in edges})
    return edges
