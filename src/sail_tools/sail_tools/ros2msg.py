"""Complete message definitions in rosbag2's ``ros2msg`` layout, from the ament index.

What a recording's schema must hold for a reader that knows none of our packages
(Foxglove, PlotJuggler, rosbags, ``ros2 bag``) to decode it. rosbag2 Jazzy builds it in
``rosbag2_cpp/src/rosbag2_cpp/message_definitions/local_message_definition_source.cpp``
(``LocalMessageDefinitionSource::get_full_text``; the layout is specified in rosbag2's
``docs/message_definition_encoding.md``); this module does the same:

- The root type's ``.msg`` text, exactly as in the file, comes first, without delimiter.
- Each type it depends on follows once, depth first, the dependencies of each type in
  sorted order (rosbag2 collects them in a ``std::set``), each preceded by ``"\\n"``, a
  line of 80 ``=`` and a line ``MSG: NAME``.
- ``NAME`` is the type as the field writes it: ``std_msgs/Header``, not
  ``std_msgs/msg/Header``; a type without a package, ``Foo``, is ``PKG/Foo`` of the
  package whose text names it (``parse_msg_dependencies``). Foxglove's parser matches a
  field's type against these names exactly. A bare type inside an action's type keeps
  the action namespace (``pkg/action/Foo``), where rosidl puts it and where rosbags
  looks for it.
- The field types are found with rosbag2's expression ``MSG_FIELD_TYPE_REGEX``, and the
  primitive types are skipped (``PRIMITIVE_TYPES``; ``wstring`` is added here, which
  rosbag2's list lacks).

Action types. rosbag2 Jazzy looks a type ``pkg/action/A_FeedbackMessage`` up as
``share/pkg/action/A_FeedbackMessage.msg``, which rosidl does not install, so its
recordings carry no definition for an action's topics. Here the definition is made as
rosidl makes the type (``rosidl_adapter/parser.py``: the ``.action`` file's three
sections, and ``FeedbackMessage`` = ``unique_identifier_msgs/UUID goal_id`` plus
``A_Feedback feedback``), in the same layout and naming: ``A_Feedback`` has no package,
so its block is ``MSG: pkg/action/A_Feedback``, read from the section of
``share/pkg/action/A.action``.
"""

from __future__ import annotations

import re
from pathlib import Path

SEPARATOR = "=" * 80
FIELD_TYPE = re.compile(r"(?:^|\n)\s*([a-zA-Z0-9_/]+)(?:\[[^\]]*\])?\s+")
PRIMITIVES = {"bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16",
              "uint16", "int32", "uint32", "int64", "uint64", "string", "wstring"}
ACTION_SECTIONS = ("Goal", "Result", "Feedback")
FEEDBACK_MESSAGE = "unique_identifier_msgs/UUID goal_id\n{action}_Feedback feedback\n"
MAX_DEPTH = 50
"""rosbag2's ROSBAG2_CPP_LOCAL_MESSAGE_DEFINITION_SOURCE_MAX_RECURSION_DEPTH."""


class DefinitionError(LookupError):
    """A message definition (or one it depends on) could not be found."""


def split_type(type_name: str) -> "tuple[str, str, str]":
    """``(package, kind, name)`` of ``pkg/kind/Name`` or ``pkg/Name`` (kind ``msg``)."""
    parts = type_name.split("/")
    if len(parts) == 3 and all(parts):
        return parts[0], parts[1], parts[2]
    if len(parts) == 2 and all(parts):
        return parts[0], "msg", parts[1]
    raise DefinitionError(f"'{type_name}' is not a ROS type name like pkg/msg/Type")


def _share_dir(package: str) -> Path:
    from ament_index_python.packages import PackageNotFoundError, get_package_share_directory

    try:
        return Path(get_package_share_directory(package))
    except PackageNotFoundError:
        raise DefinitionError(f"package '{package}' is not in the ament index") from None


def _action_section(share: Path, action: str, section: str, type_name: str) -> str:
    path = share / "action" / f"{action}.action"
    if not path.is_file():
        raise DefinitionError(f"no definition of {type_name}: {path} does not exist")
    if section == "FeedbackMessage":
        return FEEDBACK_MESSAGE.format(action=action)
    sections = re.split(r"^---[ \t]*$\n?", path.read_text(encoding="utf-8"), flags=re.MULTILINE)
    return sections[ACTION_SECTIONS.index(section)]


def own_definition(type_name: str) -> str:
    """The text of one type without its dependencies.

    ``pkg/msg/T`` and ``pkg/T`` read ``share/pkg/msg/T.msg``; ``pkg/action/T``, with T
    one of ``A_Goal``, ``A_Result``, ``A_Feedback`` and ``A_FeedbackMessage``, is made
    from ``share/pkg/action/A.action`` as rosidl makes it.
    """
    package, kind, name = split_type(type_name)
    share = _share_dir(package)
    path = share / kind / f"{name}.msg"
    if kind == "msg" and path.is_file():
        return path.read_text(encoding="utf-8")
    action, _, section = name.rpartition("_")
    if kind == "action" and action and section in (*ACTION_SECTIONS, "FeedbackMessage"):
        return _action_section(share, action, section, type_name)
    raise DefinitionError(f"no definition of {type_name}: {path} does not exist")


def dependencies(type_name: str, text: str) -> list:
    """The complex field types in the text of ``type_name``, named as rosbag2 names them
    (a bare ``Foo`` as ``pkg/Foo``, or ``pkg/action/Foo`` in an action's type), sorted."""
    package, kind, _ = split_type(type_name)
    context = package if kind == "msg" else f"{package}/{kind}"
    found = set()
    for match in FIELD_TYPE.finditer(text):
        field_type = match.group(1)
        if field_type in PRIMITIVES:
            continue
        found.add(field_type if "/" in field_type else f"{context}/{field_type}")
    return sorted(found)


def full_definition(type_name: str) -> str:
    """The complete ``ros2msg`` definition of ``type_name``, as rosbag2 Jazzy writes it."""
    seen = set()

    def append(name: str, depth: int) -> str:
        if depth <= 0:
            raise DefinitionError(f"definition of {type_name} nests deeper than {MAX_DEPTH}")
        text = own_definition(name)
        for dep in dependencies(name, text):
            if dep not in seen:
                seen.add(dep)
                text += f"\n{SEPARATOR}\nMSG: {dep}\n" + append(dep, depth - 1)
        return text

    return append(type_name, MAX_DEPTH)
