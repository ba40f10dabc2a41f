"""Launch files in ``ros2 launch``'s YAML frontend, read into the launcher's NodeSpecs.

The graph is written once, in ``sail_bringup/launch/sail.launch.yaml``: native ROS 2
users run it with ``ros2 launch sail_bringup sail.launch.yaml``, and ``./sail launch``,
``./sail run`` and the graph tests start the same file through this module, which
implements the part of the launch YAML schema (launch_ros; docs.ros.org, "Using XML,
YAML, and Python for ROS 2 Launch Files") that the file uses:

- ``launch:`` a list of actions, each a one-key mapping:
- ``arg``: ``name`` (required), ``default``, ``description``. A value given on the
  command line (``name:=value``) wins over the default; an arg with neither is an error.
- ``node``: ``pkg``, ``exec`` (required), ``name``, ``namespace``, ``args`` (a string,
  split as a shell would), ``param`` (a list of ``{from: FILE}`` or ``{name, value}``),
  ``remap`` (a list of ``{from, to}``), ``ros_args`` (a string), ``if`` / ``unless``
  (a condition: ``true``/``1`` or ``false``/``0``, any case, as launch's IfCondition).
- Substitutions in any string: ``$(var NAME)``, ``$(find-pkg-share PKG)``,
  ``$(find-pkg-prefix PKG)``, ``$(env NAME)`` and ``$(env NAME DEFAULT)``.

Anything else (another action, an unknown key, a substitution not listed) is an error
that names it and the file, rather than being ignored: a file that ``ros2 launch`` would
read differently must not start here.
"""

from __future__ import annotations

import os
import re
import shlex
from dataclasses import dataclass, field
from pathlib import Path

SUBSTITUTION = re.compile(r"\$\(([a-z-]+)((?:\s+[^\s()]+)*)\s*\)")
NODE_KEYS = {"pkg", "exec", "name", "namespace", "args", "param", "remap", "ros_args",
             "if", "unless"}
ARG_KEYS = {"name", "default", "description"}


@dataclass
class NodeSpec:
    """One node process to start."""

    package: str
    executable: str
    name: str
    params_files: list = field(default_factory=list)
    remap: dict = field(default_factory=dict)
    parameters: dict = field(default_factory=dict)
    args: list = field(default_factory=list)
    prefix: list = field(default_factory=list)   # argv put before the executable
    env: dict = field(default_factory=dict)      # added to the graph's environment
    namespace: str = ""
    ros_args: list = field(default_factory=list)  # more arguments after --ros-args

    @property
    def key(self) -> str:
        """The node's fully qualified name without the leading "/" (``plant``,
        ``sail_a/controller``): how a graph names its processes and their logs."""
        namespace = self.namespace.strip("/")
        return f"{namespace}/{self.name}" if namespace else self.name

    def command(self) -> list:
        """The argv that starts the node, like `ros2 run PACKAGE EXECUTABLE --ros-args ...`."""
        from ament_index_python.packages import get_package_prefix

        exe = Path(get_package_prefix(self.package)) / "lib" / self.package / self.executable
        if not os.access(exe, os.X_OK):
            raise FileNotFoundError(f"package '{self.package}' has no executable "
                                    f"'{self.executable}' ({exe})")
        argv = [*self.prefix, str(exe), *self.args, "--ros-args", "-r", f"__node:={self.name}"]
        if self.namespace:
            argv += ["-r", f"__ns:={'/' + self.namespace.lstrip('/')}"]
        for path in self.params_files:
            argv += ["--params-file", str(path)]
        for key, value in self.parameters.items():
            argv += ["-p", f"{key}:={_ros_literal(value)}"]
        for src, dst in self.remap.items():
            argv += ["-r", f"{src}:={dst}"]
        return argv + list(self.ros_args)


def _ros_literal(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    return repr(value) if isinstance(value, float) else str(value)


class LaunchFileError(ValueError):
    """The launch file (or an argument given for it) is not one this launcher reads."""


def parse_launch_arguments(items) -> dict:
    """``["name:=value", ...]`` (the command line of ``ros2 launch``) as a dict."""
    out = {}
    for item in items:
        name, sep, value = item.partition(":=")
        if not sep or not name:
            raise LaunchFileError(f"launch argument '{item}': must be NAME:=VALUE")
        out[name] = value
    return out


def _substitute(text, variables: dict, where: str) -> str:
    from ament_index_python.packages import (
        PackageNotFoundError,
        get_package_prefix,
        get_package_share_directory,
    )

    def one(match):
        kind, args = match.group(1), match.group(2).split()
        try:
            if kind == "var" and len(args) == 1:
                if args[0] not in variables:
                    raise LaunchFileError(f"{where}: $(var {args[0]}): no such launch argument")
                return variables[args[0]]
            if kind == "find-pkg-share" and len(args) == 1:
                return get_package_share_directory(args[0])
            if kind == "find-pkg-prefix" and len(args) == 1:
                return get_package_prefix(args[0])
            if kind == "env" and len(args) in (1, 2):
                value = os.environ.get(args[0], args[1] if len(args) == 2 else None)
                if value is None:
                    raise LaunchFileError(f"{where}: $(env {args[0]}): not set, no default")
                return value
        except PackageNotFoundError:
            raise LaunchFileError(f"{where}: {match.group(0)}: package '{args[0]}' is not "
                                  "in the ament index") from None
        raise LaunchFileError(f"{where}: {match.group(0)}: not a substitution this launcher "
                              "reads (var, find-pkg-share, find-pkg-prefix, env)")

    text = str(text)
    if "$(" in SUBSTITUTION.sub("", text):
        raise LaunchFileError(f"{where}: '{text}': unbalanced or unknown substitution")
    return SUBSTITUTION.sub(one, text)


def _condition(value: str, where: str) -> bool:
    v = value.strip().lower()
    if v in ("true", "1"):
        return True
    if v in ("false", "0"):
        return False
    raise LaunchFileError(f"{where}: condition '{value}': must be true, false, 1 or 0")


def _entries(node: dict, key: str, where: str, keys) -> list:
    value = node.get(key, [])
    if not isinstance(value, list) or not all(isinstance(e, dict) for e in value):
        raise LaunchFileError(f"{where}: '{key}' must be a list of mappings")
    for e in value:
        if not set(e) <= keys:
            raise LaunchFileError(f"{where}: {key} entry {e}: keys must be {sorted(keys)}")
    return value


def _node_spec(node: dict, variables: dict, where: str) -> "NodeSpec | None":
    unknown = set(node) - NODE_KEYS
    if unknown:
        raise LaunchFileError(f"{where}: unknown keys {sorted(unknown)}; this launcher "
                              f"reads {sorted(NODE_KEYS)}")
    missing = {"pkg", "exec"} - set(node)
    if missing:
        raise LaunchFileError(f"{where}: lacks {sorted(missing)}")

    def sub(value, what):
        return _substitute(value, variables, f"{where}: {what}")

    if "if" in node and not _condition(sub(node["if"], "if"), where):
        return None
    if "unless" in node and _condition(sub(node["unless"], "unless"), where):
        return None
    files, parameters = [], {}
    for e in _entries(node, "param", where, {"name", "value", "from"}):
        if set(e) == {"from"}:
            files.append(sub(e["from"], "param from"))
        elif set(e) == {"name", "value"}:
            value = e["value"]
            parameters[sub(e["name"], "param name")] = sub(value, "param value") \
                if isinstance(value, str) else value
        else:
            raise LaunchFileError(f"{where}: param entry {e}: give 'from' or 'name' and 'value'")
    remap = {}
    for e in _entries(node, "remap", where, {"from", "to"}):
        if set(e) != {"from", "to"}:
            raise LaunchFileError(f"{where}: remap entry {e}: give 'from' and 'to'")
        remap[sub(e["from"], "remap from")] = sub(e["to"], "remap to")
    args = shlex.split(sub(node.get("args", ""), "args"))
    ros_args = shlex.split(sub(node.get("ros_args", ""), "ros_args"))
    executable = sub(node["exec"], "exec")
    return NodeSpec(sub(node["pkg"], "pkg"), executable,
                    sub(node.get("name", executable), "name"), files, remap, parameters,
                    args, namespace=sub(node.get("namespace", ""), "namespace"),
                    ros_args=ros_args)


def load_launch_file(path: "str | Path", arguments: "dict | None" = None) -> list:
    """The nodes ``path`` starts with these launch ``arguments``, as NodeSpecs in the
    file's order; raises LaunchFileError naming the file and what is wrong."""
    from sail_core.safe_yaml import YamlFileError, load_yaml_file

    path = Path(path)
    try:
        data = load_yaml_file(path)
    except YamlFileError as exc:
        raise LaunchFileError(str(exc)) from None
    if not isinstance(data, dict) or set(data) != {"launch"} or not isinstance(data["launch"],
                                                                              list):
        raise LaunchFileError(f"{path}: must be a mapping with one key, 'launch', holding "
                              "a list of actions")
    given = dict(arguments or {})
    variables, specs = {}, []
    for i, action in enumerate(data["launch"]):
        where = f"{path}: launch[{i}]"
        if not isinstance(action, dict) or len(action) != 1:
            raise LaunchFileError(f"{where}: each action is a one-key mapping (arg, node)")
        (kind, body), = action.items()
        if not isinstance(body, dict):
            raise LaunchFileError(f"{where}: {kind} must be a mapping")
        if kind == "arg":
            unknown = set(body) - ARG_KEYS
            if unknown or "name" not in body:
                raise LaunchFileError(f"{where}: arg takes {sorted(ARG_KEYS)}, 'name' "
                                      "required")
            name = str(body["name"])
            if name in given:
                variables[name] = str(given.pop(name))
            elif "default" in body:
                variables[name] = _substitute(body["default"], variables, f"{where}: {name}")
            else:
                raise LaunchFileError(f"{path}: launch argument '{name}' is required "
                                      f"({body.get('description', 'no description')})")
        elif kind == "node":
            spec = _node_spec(body, variables, f"{where} (node)")
            if spec is not None:
                specs.append(spec)
        else:
            raise LaunchFileError(f"{where}: action '{kind}': this launcher reads 'arg' and "
                                  "'node' only")
    if given:
        raise LaunchFileError(f"{path}: no launch argument {sorted(given)}; it declares "
                              f"{sorted(variables)}")
    return specs
