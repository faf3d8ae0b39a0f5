"""Arms taken from URDF files: finding the file, the chain of joints from a
root link to a tip, their limits (with the system file's overrides), the
posture and the held joints (``coop_dynamics.system.Arm``). Errors name the
system file and key (``ConfigError``)."""
from __future__ import annotations

import math
import os
import pathlib
import xml.etree.ElementTree as ET

from .system import Arm, Joint, UrdfChain, fail, pose_of


def share_dirs() -> list[pathlib.Path]:
    """Where ``urdf: {package: P, file: F}`` looks for ``<dir>/P/F``: the
    cmeel prefix of the Python environment (example-robot-data installs
    there), the environment's share/, and every $AMENT_PREFIX_PATH share/."""
    import sysconfig
    import sys
    out = [pathlib.Path(sysconfig.get_paths()["purelib"]) / "cmeel.prefix" / "share",
           pathlib.Path(sys.prefix) / "share"]
    out += [pathlib.Path(p) / "share" for p in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep) if p]
    return out


def urdf_file(spec: dict, key: str, source: str, config_dir: pathlib.Path | None) -> pathlib.Path:
    if "package" in spec:
        tried = [d / spec["package"] / spec["file"] for d in share_dirs()]
    else:
        base = pathlib.Path(config_dir) if config_dir else pathlib.Path(source).parent
        tried = [pathlib.Path(spec["file"]) if os.path.isabs(spec["file"]) else base / spec["file"]]
    for t in tried:
        if t.is_file():
            return t
    hint = (f" (is the {spec['package']!r} package installed? pip install -r requirements-libs.txt)"
            if "package" in spec else "")
    fail(source, key, f"URDF file {spec['file']!r} not found{hint}; looked in: "
          f"{', '.join(str(t) for t in tried)}")


def urdf_joints(path: pathlib.Path, tip: str, key: str, source: str, root: str = ""):
    """The movable joints (XML elements) from ``root`` (default: the URDF's
    root link) to ``tip``."""
    try:
        robot = ET.parse(path).getroot()
    except ET.ParseError as e:
        fail(source, key, f"{path}: not valid URDF XML: {e}")
    by_child = {j.find("child").get("link"): j for j in robot.findall("joint")}
    links = {l.get("name") for l in robot.findall("link")}
    if tip not in links:
        fail(source, f"{key}.tip", f"link {tip!r} is not in {path.name}; links include "
              f"{', '.join(sorted(links)[:12])}...")
    if root and root not in links:
        fail(source, f"{key}.root", f"link {root!r} is not in {path.name}")
    chain, link = [], tip
    while link in by_child and link != root:
        j = by_child[link]
        if j.get("type") != "fixed":
            if j.get("type") != "revolute":
                fail(source, f"{key}.tip", f"joint {j.get('name')!r} on the chain to {tip!r} is "
                      f"{j.get('type')}: only revolute joints (with limits) are supported")
            chain.append(j)
        link = j.find("parent").get("link")
    if root and link != root:
        fail(source, f"{key}.root", f"link {root!r} is not between the URDF's root and {tip!r}")
    return chain[::-1]


def build_urdf_arm(d: dict, key: str, source: str, config_dir) -> Arm:
    path = urdf_file(d["urdf"], f"{key}.urdf", source, config_dir)
    elements = urdf_joints(path, d["tip"], key, source, d.get("root", ""))
    if not elements:
        fail(source, f"{key}.tip", f"no movable joint between the root of {path.name} and {d['tip']!r}")
    prefix = d.get("prefix", "")
    urdf_names = [j.get("name") for j in elements]
    overrides = dict(d.get("limits", {}))
    unknown = sorted(set(overrides) - set(urdf_names))
    if unknown:
        fail(source, f"{key}.limits", f"unknown joint(s) {unknown}; the chain's joints are {urdf_names}")
    joints = []
    for j, name in zip(elements, urdf_names):
        lim = j.find("limit")
        got = {k: float(lim.get(k)) for k in ("lower", "upper", "velocity", "effort")
               if lim is not None and lim.get(k) is not None}
        acc = d.get("acceleration")
        got["acceleration"] = math.inf if acc is None else float(acc)
        got.update({k: (math.inf if v is None else float(v)) for k, v in overrides.get(name, {}).items()})
        missing = [k for k in ("lower", "upper", "velocity", "effort") if k not in got]
        if missing:
            fail(source, f"{key}.limits.{name}", f"the URDF gives no {', '.join(missing)} for {name}: set it here")
        if not got["lower"] < got["upper"]:
            fail(source, f"{key}.limits.{name}", f"lower {got['lower']} must be below upper {got['upper']}")
        joints.append(Joint(prefix + name, got["lower"], got["upper"], got["velocity"],
                            got["acceleration"], got["effort"]))
    names = [j.name for j in joints]
    posture = d.get("posture")
    if posture is None:
        posture = [min(max(0.0, j.lower), j.upper) for j in joints]
    if len(posture) != len(joints):
        fail(source, f"{key}.posture", f"{len(posture)} values for the chain's {len(joints)} joints {names}")
    for j, v in zip(joints, posture):
        if not j.lower <= v <= j.upper:
            fail(source, f"{key}.posture", f"{j.name} = {v} is outside its range [{j.lower}, {j.upper}]")
    hold = tuple(d.get("hold", ()))
    bad = [h for h in hold if h not in names]
    if bad:
        fail(source, f"{key}.hold", f"unknown joint(s) {bad}; the arm's joints are {names}")
    col = d.get("collision", "urdf")
    collision = ("capsules", float(col["capsules"])) if isinstance(col, dict) else (col,)
    return Arm(d["name"], pose_of(d.get("base")), (), tuple(joints), pose_of(d.get("tool")),
               UrdfChain(str(path), d["tip"], tuple(urdf_names), prefix, d.get("root", "")),
               tuple(float(v) for v in posture), hold, collision)


def link_names(path) -> list[str]:
    """Every link of a URDF file."""
    return [l.get("name") for l in ET.parse(path).getroot().findall("link")]
