"""Full message definitions for MCAP ``ros2msg`` schemas, written as rosbag2
(Jazzy) writes them for message types: the root type's .msg text as
installed, then each type it uses, depth first, each once, the dependencies
of one type in sorted order, each after a line of 80 '=' and ``MSG: pkg/Type``:
the name exactly as the field lines write it (``std_msgs/Header``, not
``std_msgs/msg/Header``; a type of the same package named bare gets the
package). Strict readers (Foxglove's ``@foxglove/rosmsg``) resolve field
types by that name and reject any other.

Service events (``pkg/srv/X_Event``) and action feedback messages
(``pkg/action/X_FeedbackMessage``) have no .msg file. rosbag2 stores a
service event's schema as the .srv text, which general readers cannot decode
as the event message; here their definition is the message rosidl generates
(``X_Request[<=1] request``, ...: the parts named bare, as rosidl writes
them), with each part as a dependency under its full resource name
(``MSG: pkg/srv/X_Request``, ``MSG: pkg/action/X_Feedback``). Foxglove
resolves a bare name by its last component; rosbags resolves it in the root
type's namespace, which keeps its type hashes right. Uses ament_index_python
only (no rclpy)."""
from __future__ import annotations

import functools
import pathlib
import re

from ament_index_python.packages import get_package_share_directory

PRIMITIVES = {"bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16", "uint16",
              "int32", "uint32", "int64", "uint64", "string", "wstring"}
SEPARATOR = "=" * 80
SERVICE_PARTS = ("Request", "Response")
ACTION_PARTS = ("Goal", "Result", "Feedback")
# the first word of a field line: its type, with an optional array suffix (rosbag2's rule)
FIELD_TYPE = re.compile(r"^\s*([a-zA-Z0-9_/]+)(?:\[[^\]]*\])?\s+")


class DefinitionError(LookupError):
    """An interface file that cannot be found or read."""


@functools.lru_cache(maxsize=None)
def _read(pkg: str, kind: str, name: str) -> str:
    try:
        share = pathlib.Path(get_package_share_directory(pkg))
    except Exception as e:  # PackageNotFoundError, or no ament index
        raise DefinitionError(f"package {pkg!r} not found in the ament index: {e}") from None
    path = share / kind / f"{name}.{kind}"
    if not path.is_file():
        raise DefinitionError(f"{path} does not exist")
    return path.read_text()


def _parts(text: str) -> list[str]:
    """The '---'-separated parts of a .srv / .action file, each ending in a newline."""
    return [p.strip("\n") + "\n" for p in re.split(r"^---\s*$", text, flags=re.M)]


def _split(msgtype: str) -> tuple[str, str, str]:
    """(package, kind, name) of 'pkg/kind/Name' or of a field's 'pkg/Name'
    (kind from the name: service and action parts, else msg)."""
    parts = msgtype.split("/")
    if len(parts) == 3:
        return parts[0], parts[1], parts[2]
    if len(parts) != 2:
        raise DefinitionError(f"type name {msgtype!r} is neither pkg/Name nor pkg/kind/Name")
    pkg, name = parts
    part = name.rpartition("_")[2]
    kind = "srv" if part in SERVICE_PARTS else "action" if part in ACTION_PARTS else "msg"
    return pkg, kind, name


def own_text(msgtype: str) -> str:
    """The definition text of one type, 'pkg/kind/Name' or 'pkg/Name' (no dependencies)."""
    pkg, kind, name = _split(msgtype)
    if kind == "msg":
        return _read(pkg, "msg", name)
    base, _, part = name.rpartition("_")
    if kind == "srv":
        if part == "Event":
            return (f"service_msgs/ServiceEventInfo info\n{base}_Request[<=1] request\n"
                    f"{base}_Response[<=1] response\n")
        if part in SERVICE_PARTS:
            return _parts(_read(pkg, "srv", base))[SERVICE_PARTS.index(part)]
    if kind == "action":
        if part == "FeedbackMessage":
            return f"unique_identifier_msgs/UUID goal_id\n{base}_Feedback feedback\n"
        if part in ACTION_PARTS:
            return _parts(_read(pkg, "action", base))[ACTION_PARTS.index(part)]
    raise DefinitionError(f"no definition for {msgtype!r}")


def dependencies(text: str, pkg: str, kind: str = "msg") -> list[str]:
    """The non-primitive field types of a definition text of package ``pkg``
    and interface kind ``kind``, as its lines name them, sorted, each once: a
    bare name gets the package ('pkg/Name'), or the package and kind for the
    parts of a service or an action ('pkg/srv/X_Request')."""
    out = set()
    for line in text.splitlines():
        m = FIELD_TYPE.match(line)
        if m is None or m.group(1) in PRIMITIVES:
            continue
        typ = m.group(1)
        if "/" not in typ:
            part_of = _split(f"{pkg}/{typ}")[1]
            typ = f"{pkg}/{kind}/{typ}" if kind != "msg" and part_of == kind else f"{pkg}/{typ}"
        out.add(typ)
    return sorted(out)


def full_definition(msgtype: str) -> str:
    """The concatenated ``ros2msg`` definition of 'pkg/kind/Name' and of
    everything it uses, as rosbag2 writes it."""
    seen = set()

    def text_with_dependencies(t: str) -> str:
        text = own_text(t)
        pkg, kind, _ = _split(t)
        for dep in dependencies(text, pkg, kind):
            if dep not in seen:
                seen.add(dep)
                text += f"\n{SEPARATOR}\nMSG: {dep}\n" + text_with_dependencies(dep)
        return text
    return text_with_dependencies(msgtype)
