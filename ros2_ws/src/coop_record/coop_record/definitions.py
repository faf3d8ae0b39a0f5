"""Full message definitions for MCAP ``ros2msg`` schemas, built from the
installed interface files (share/<pkg>/msg|srv|action), as rosbag2 stores
them: the type's own text, then every type it uses, each after a line of 80
'=' and ``MSG: pkg/Name``. Service events (``pkg/srv/X_Event``) and action
feedback messages (``pkg/action/X_FeedbackMessage``) have no .msg file: their
definitions are assembled from the .srv / .action parts, as rosidl generates
them. Uses ament_index_python only (no rclpy)."""
from __future__ import annotations

import functools
import pathlib
import re

from ament_index_python.packages import get_package_share_directory

PRIMITIVES = {"bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16", "uint16",
              "int32", "uint32", "int64", "uint64", "string", "wstring"}
SEPARATOR = "=" * 80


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
    """The '---'-separated parts of a .srv / .action file."""
    return [p.strip("\n") for p in re.split(r"^---\s*$", text, flags=re.M)]


def own_text(msgtype: str) -> str:
    """The definition text of one type 'pkg/kind/Name' (no dependencies)."""
    pkg, kind, name = msgtype.split("/")
    if kind == "msg":
        return _read(pkg, "msg", name)
    if kind == "srv":
        base, _, part = name.rpartition("_")
        if part == "Event":
            return (f"service_msgs/ServiceEventInfo info\n{base}_Request[<=1] request\n"
                    f"{base}_Response[<=1] response\n")
        return _parts(_read(pkg, "srv", base))[{"Request": 0, "Response": 1}[part]] + "\n"
    if kind == "action":
        base, _, part = name.rpartition("_")
        parts = dict(zip(("Goal", "Result", "Feedback"), _parts(_read(pkg, "action", base))))
        if part == "FeedbackMessage":
            return f"unique_identifier_msgs/UUID goal_id\n{base}_Feedback feedback\n"
        return parts[part] + "\n"
    raise DefinitionError(f"unknown interface kind in {msgtype!r}")


def _field_types(text: str, pkg: str, kind: str) -> list[str]:
    """Full names 'pkg/kind/Name' of the non-primitive field types in a text."""
    out = []
    for line in text.splitlines():
        line = line.split("#", 1)[0].strip()
        if not line:
            continue
        typ = line.split()[0]                         # (constants have primitive types)
        base = re.sub(r"\[.*\]$", "", typ)
        base = re.sub(r"<=\d+$", "", base)
        if base in PRIMITIVES:
            continue
        if "/" in base:
            p, n = base.split("/")[0], base.split("/")[-1]
            out.append(f"{p}/msg/{n}")
        else:                                         # same package and kind
            out.append(f"{pkg}/{kind}/{base}")
    return out


def full_definition(msgtype: str) -> str:
    """The concatenated definition of 'pkg/kind/Name' and everything it uses
    (depth-first, each type once)."""
    seen, order = {msgtype}, []

    def visit(t):
        pkg, kind, _ = t.split("/")
        for dep in _field_types(own_text(t), pkg, kind):
            if dep not in seen:
                seen.add(dep)
                order.append(dep)
                visit(dep)
    visit(msgtype)
    parts = [own_text(msgtype).rstrip("\n")]
    for dep in order:
        # full resource names (pkg/kind/Name), as rosbag2's format document
        # writes them: the parts of services and actions stay apart from msg
        parts.append(f"{SEPARATOR}\nMSG: {dep}\n{own_text(dep).rstrip(chr(10))}")
    return "\n".join(parts) + "\n"
