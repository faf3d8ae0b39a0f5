"""Node parameters as data: each node's parameters are one frozen dataclass
whose fields carry their default, description, range and whether they may
change at run time; ``declare`` declares them on a node and returns the
values. The parameters file (``config/coop.params.yaml``) repeats the
defaults; a test holds the two equal. No rclpy at import: the library's
own defaults (``coop_planner.planner.Defaults``) use ``parameter`` too.
"""
from __future__ import annotations

import dataclasses


def parameter(default, description: str, value_range: tuple | None = None, *, name: str | None = None,
              read_only: bool = True):
    """A dataclass field that is a ROS parameter: its default, description,
    (lo, hi) range, the parameter's name where it differs from the field's,
    and whether it is fixed at start-up (``read_only``). Sequence defaults
    are tuples (ROS arrays)."""
    return dataclasses.field(default=default, metadata={"param": name, "description": description,
                                                          "range": value_range, "read_only": read_only})


def fields(cls) -> dict[str, dataclasses.Field]:
    """Parameter name -> field of every parameter of a parameters dataclass
    (fields without a description are not parameters)."""
    return {f.metadata.get("param") or f.name: f for f in dataclasses.fields(cls) if "description" in f.metadata}


def declare(node, cls):
    """Declare cls's parameters on ``node`` (rclpy) and return cls of their
    values (ranges as integer or floating-point ranges by the default's type)."""
    from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
    values = {}
    for name, f in fields(cls).items():
        m = f.metadata
        desc = ParameterDescriptor(description=m["description"], read_only=m["read_only"])
        lo_hi = m["range"]
        if lo_hi is not None and isinstance(f.default, int) and not isinstance(f.default, bool):
            desc.integer_range = [IntegerRange(from_value=int(lo_hi[0]), to_value=int(lo_hi[1]), step=1)]
        elif lo_hi is not None:
            desc.floating_point_range = [FloatingPointRange(from_value=float(lo_hi[0]), to_value=float(lo_hi[1]))]
        default = list(f.default) if isinstance(f.default, tuple) else f.default
        value = node.declare_parameter(name, default, desc).value
        values[f.name] = tuple(value) if isinstance(f.default, tuple) else value
    return cls(**values)
