"""The configuration of a cooperating-arms system: schema, loading, validation.

A system file (``config/systems/<name>.yaml``) describes two arms, one object,
the two grasps, gravity and the scenarios (start/goal transfers) run on them.
Loading validates it against ``config/schema/system.schema.yaml`` (which rejects
unknown keys, so typos fail) and then checks what a schema cannot say
(consistent names, limits, grasps). Every error names the file, the key path
and the reason, as ``ConfigError``.

Everything here is plain data: numpy arrays and frozen dataclasses, no
pinocchio, no rclpy. Units are SI; poses are 4x4 homogeneous matrices.
"""
from __future__ import annotations

import dataclasses
import functools
import math
import os
import pathlib
from typing import Any

import jsonschema
import numpy as np
import yaml

GRASP_CONSTRAINTS_PLANAR = {"rigid": 3, "point": 2}
GRASP_CONSTRAINTS_SPATIAL = {"rigid": 6, "point": 3}


class ConfigError(ValueError):
    """A configuration file is invalid; the message names file, key and reason."""


@dataclasses.dataclass(frozen=True)
class Joint:
    """One revolute joint: position range (rad), |velocity| (rad/s),
    |acceleration| (rad/s^2, inf if not limited) and |torque| (N.m) limits."""
    name: str
    lower: float
    upper: float
    velocity: float
    acceleration: float
    effort: float


@dataclasses.dataclass(frozen=True)
class Link:
    """A planar link: joint-to-joint length (m), centre of mass (x, y) in the
    link frame (m, x along the link), mass (kg), inertia about the COM (kg.m^2)."""
    length: float
    com: tuple[float, float]
    mass: float
    izz: float
    radius: float | None = None     # collision capsule radius (m); None: not checked


@dataclasses.dataclass(frozen=True)
class UrdfChain:
    """An arm taken from a URDF: the file, the tip link and the root link
    (the chain runs from the root, by default the URDF's own root, to the tip;
    every joint off that chain is locked at 0), the URDF names of the chain's
    joints (root to tip) and the prefix that makes them the system's joint
    names."""
    path: str
    tip: str
    joints: tuple[str, ...]
    prefix: str
    root: str = ""


@dataclasses.dataclass(frozen=True)
class Arm:
    """A serial arm. ``base``: T_W_B (4x4). ``tool``: the tool frame relative
    to the end of the last link (planar) or to the URDF tip link (4x4).
    Planar arms have ``links``; URDF arms have ``urdf`` (inertias come from
    the file), a ``posture`` (rad: the IK's starting point, which picks the
    branch) and the joints ``hold`` keeps at that posture (how a redundant
    arm's extra freedom is resolved)."""
    name: str
    base: np.ndarray
    links: tuple[Link, ...]
    joints: tuple[Joint, ...]
    tool: np.ndarray
    urdf: UrdfChain | None = None
    posture: tuple[float, ...] | None = None
    hold: tuple[str, ...] = ()
    collision: tuple = ("urdf",)     # URDF arms: ("urdf",), ("none",) or ("capsules", radius m)

    @property
    def spatial(self) -> bool:
        """True for an arm built from a URDF (any joint axes), False for a planar chain."""
        return self.urdf is not None

    @property
    def held(self) -> np.ndarray:
        """Boolean mask (n,) of the joints held at the posture (redundancy resolution)."""
        return np.array([j.name in self.hold for j in self.joints], dtype=bool)

    @property
    def n(self) -> int:
        return len(self.joints)

    @property
    def joint_names(self) -> list[str]:
        return [j.name for j in self.joints]

    def limits(self, field: str) -> np.ndarray:
        """One limit field of every joint as an array (e.g. 'effort')."""
        return np.array([getattr(j, field) for j in self.joints], dtype=float)


@dataclasses.dataclass(frozen=True)
class RigidObject:
    """The carried object: mass (kg) and inertia about its centre of mass C in
    the object frame (3x3, kg.m^2). The object frame is at C."""
    name: str
    mass: float
    inertia: np.ndarray
    shape: tuple = ()          # ("box", (sx, sy, sz)) m, ("sphere", (diameter,)) m, or () when only the inertia is given


@dataclasses.dataclass(frozen=True)
class Obstacle:
    """A fixed obstacle: ``shape`` ("box", (sx, sy, sz)), ("cylinder",
    (radius, length)) along its z axis, or ("sphere", (radius,)), m; ``pose``
    T_W_O (4x4) of its centre."""
    name: str
    shape: tuple
    pose: np.ndarray


@dataclasses.dataclass(frozen=True)
class Grasp:
    """Grasp of one arm: its tool frame E in the object frame (T_O_E, 4x4).
    rigid: full pose fixed, transmits force and moment; point: only the tool
    point's position fixed, transmits a force."""
    arm: str
    type: str
    pose: np.ndarray


@dataclasses.dataclass(frozen=True)
class Endpoint:
    """A scenario's start or goal: an object pose (4x4, from x, y, z, roll,
    pitch, yaw as written) or an arm's joint vector whose tool pose fixes the object (with yaw when that
    arm's grasp is a point grasp and the object's rotation is controlled)."""
    pose: np.ndarray | None = None
    arm: str | None = None
    q: tuple[float, ...] | None = None
    yaw: float | None = None


@dataclasses.dataclass(frozen=True)
class Scenario:
    """A transfer on a system and its default request settings."""
    name: str
    system: str
    description: str
    start: Endpoint
    goal: Endpoint
    criterion: str
    mu: float
    alpha: float
    mode: str
    knots: int
    branches: dict[str, int]
    reference: dict[str, Any]
    knot_spacing: str = "uniform"
    clearance: float | None = None                  # m; None: the planning node's default
    environment: tuple[Obstacle, ...] = ()          # this transfer's obstacles (added to the system's)


@dataclasses.dataclass(frozen=True)
class System:
    """Two arms holding one object. ``gravity``: world frame, m/s^2."""
    name: str
    description: str
    planar: bool
    gravity: np.ndarray
    arms: tuple[Arm, ...]
    object: RigidObject
    grasps: tuple[Grasp, ...]
    source: str
    environment: tuple[Obstacle, ...] = ()
    allowed_contacts: tuple[tuple[str, str], ...] = ()

    def arm(self, name: str) -> Arm:
        for a in self.arms:
            if a.name == name:
                return a
        raise KeyError(name)

    def grasp(self, arm: str) -> Grasp:
        for g in self.grasps:
            if g.arm == arm:
                return g
        raise KeyError(arm)

    @property
    def arm_names(self) -> list[str]:
        return [a.name for a in self.arms]

    @property
    def object_rotates(self) -> bool:
        """False when every grasp is a point grasp at the centre of mass: the
        object (a sphere held at its centre) is then a point mass whose spin is
        free and unactuated, and its pose is its position only."""
        return not all(g.type == "point" and np.allclose(g.pose[:3, 3], 0.0)
                       for g in self.grasps)

    @property
    def object_dof(self) -> int:
        """Dimension of the object's controlled pose (planar: 3 or 2)."""
        if self.planar:
            return 3 if self.object_rotates else 2
        return 6 if self.object_rotates else 3


@dataclasses.dataclass(frozen=True)
class Config:
    """Every system and scenario of a configuration directory."""
    systems: dict[str, System]
    scenarios: dict[str, Scenario]

    def system_of(self, scenario: str) -> System:
        return self.systems[self.scenarios[scenario].system]


POSE_KEYS = ("x", "y", "z", "roll", "pitch", "yaw")


def pose_matrix(x: float = 0.0, y: float = 0.0, z: float = 0.0,
                roll: float = 0.0, pitch: float = 0.0, yaw: float = 0.0) -> np.ndarray:
    """4x4 pose: translation (x, y, z) m, rotation Rz(yaw) Ry(pitch) Rx(roll)
    (rad, fixed axes: URDF's rpy convention)."""
    cr, sr, cp, sp, cy, sy = (math.cos(roll), math.sin(roll), math.cos(pitch), math.sin(pitch),
                              math.cos(yaw), math.sin(yaw))
    T = np.eye(4)
    T[:3, :3] = [[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
                 [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
                 [-sp, cp * sr, cp * cr]]
    T[:3, 3] = x, y, z
    return T


def planar_pose(x: float = 0.0, y: float = 0.0, yaw: float = 0.0) -> np.ndarray:
    """4x4 pose of a planar frame: translation (x, y, 0) m, rotation yaw (rad) about z."""
    c, s = math.cos(yaw), math.sin(yaw)
    T = np.eye(4)
    T[:2, :2] = [[c, -s], [s, c]]
    T[0, 3], T[1, 3] = x, y
    return T


def default_config_dir() -> pathlib.Path:
    """$COOP_CONFIG_DIR, else the repository's config/ next to this workspace."""
    env = os.environ.get("COOP_CONFIG_DIR")
    if env:
        return pathlib.Path(env)
    here = pathlib.Path(__file__).resolve()
    for parent in here.parents:
        if (parent / "config" / "schema" / "system.schema.yaml").is_file():
            return parent / "config"
    raise ConfigError("cannot find the configuration directory: set COOP_CONFIG_DIR")


@functools.lru_cache(maxsize=8)
def _schema(config_dir: pathlib.Path) -> dict:
    """The system schema of a configuration directory (read once)."""
    path = config_dir / "schema" / "system.schema.yaml"
    with open(path, encoding="utf-8") as f:
        return yaml.safe_load(f)


def _key(path) -> str:
    out = ""
    for p in path:
        out += f"[{p}]" if isinstance(p, int) else (f".{p}" if out else str(p))
    return out or "<top>"


def _schema_message(err: jsonschema.ValidationError) -> str:
    if err.validator == "additionalProperties":
        extra = sorted(set(err.instance) - set(err.schema.get("properties", {})))
        allowed = ", ".join(sorted(err.schema.get("properties", {})))
        return f"unknown key(s) {', '.join(map(repr, extra))}; allowed: {allowed}"
    if err.validator == "required":
        return err.message.replace("is a required property", "is required but missing")
    if err.validator in ("exclusiveMinimum", "minimum"):
        return f"{err.instance!r} is too small: must be {'>' if err.validator == 'exclusiveMinimum' else '>='} {err.validator_value}"
    if err.validator == "oneOf" and isinstance(err.instance, (int, float)):
        return f"{err.instance!r} is not valid: {err.schema.get('description', 'see the schema')}"
    return err.message


def _fail(source: str, key: str, reason: str):
    raise ConfigError(f"{source}: {key}: {reason}")


def check_schema(doc, schema: dict, source: str) -> None:
    """Validate a loaded YAML document against a JSON schema; ConfigError
    naming the file, the deepest failing key and the reason."""
    validator = jsonschema.Draft202012Validator(schema)
    errors = sorted(validator.iter_errors(doc), key=lambda e: (len(e.path), list(map(str, e.path))))
    if errors:
        # the deepest error is the most specific one
        err = max(errors, key=lambda e: len(e.path))
        _fail(source, _key(err.absolute_path), _schema_message(err))


def read_yaml(path: pathlib.Path, source: str):
    """A YAML file's document; ConfigError when it cannot be read or parsed."""
    try:
        with open(path, encoding="utf-8") as f:
            return yaml.safe_load(f)
    except OSError as e:
        raise ConfigError(f"{source}: cannot read: {e.strerror}") from None
    except yaml.YAMLError as e:
        raise ConfigError(f"{source}: not valid YAML: {e}") from None


def load_system_file(path: str | os.PathLike, config_dir: pathlib.Path | None = None
                     ) -> tuple[System, list[Scenario]]:
    """Load, validate and build one system file and its scenarios."""
    path = pathlib.Path(path)
    config_dir = config_dir or default_config_dir()
    source = str(path)
    doc = read_yaml(path, source)
    check_schema(doc, _schema(pathlib.Path(config_dir).resolve()), source)
    system = _build_system(doc["system"], source, config_dir)
    scenarios = [_build_scenario(s, i, system, source) for i, s in enumerate(doc["scenarios"])]
    return system, scenarios


def load_config(config_dir: str | os.PathLike | None = None) -> Config:
    """Load every ``systems/*.yaml`` of a configuration directory."""
    config_dir = pathlib.Path(config_dir) if config_dir else default_config_dir()
    files = sorted((config_dir / "systems").glob("*.yaml"))
    if not files:
        raise ConfigError(f"{config_dir}/systems: no system file (*.yaml)")
    systems: dict[str, System] = {}
    scenarios: dict[str, Scenario] = {}
    for f in files:
        system, scen = load_system_file(f, config_dir)
        if system.name in systems:
            _fail(str(f), "system.name", f"{system.name!r} already defined in {systems[system.name].source}")
        systems[system.name] = system
        for s in scen:
            if s.name in scenarios:
                _fail(str(f), "scenarios", f"scenario {s.name!r} already defined in "
                      f"{systems[scenarios[s.name].system].source}")
            scenarios[s.name] = s
    return Config(systems, scenarios)


def _pose(d: dict | None, planar: bool = True, source: str = "", key: str = "") -> np.ndarray:
    d = d or {}
    if planar and any(d.get(k, 0.0) != 0.0 for k in ("z", "roll", "pitch")):
        _fail(source, key, "a planar system's poses are {x, y, yaw}: z, roll and pitch must be 0 "
              "(or make the system spatial: planar: false)")
    return pose_matrix(*(float(d.get(k, 0.0)) for k in POSE_KEYS))


def _build_arm(d: dict, i: int, source: str, planar: bool = True,
               config_dir: pathlib.Path | None = None) -> Arm:
    key = f"system.arms[{i}]"
    if "urdf" in d:
        if planar:
            _fail(source, f"{key}.urdf", "URDF arms need a spatial system (planar: false)")
        return _build_urdf_arm(d, key, source, config_dir)
    if not planar:
        _fail(source, key, "a spatial system's arms come from URDF (urdf: {package, file}, tip: <link>)")
    if len(d["links"]) != len(d["joints"]):
        _fail(source, key, f"{len(d['links'])} links but {len(d['joints'])} joints: a planar arm needs one joint per link")
    joints = []
    for k, j in enumerate(d["joints"]):
        if not j["lower"] < j["upper"]:
            _fail(source, f"{key}.joints[{k}]", f"lower {j['lower']} must be below upper {j['upper']}")
        acc = j.get("acceleration")
        joints.append(Joint(j["name"], float(j["lower"]), float(j["upper"]), float(j["velocity"]),
                            math.inf if acc is None else float(acc), float(j["effort"])))
    links = []
    for k, l in enumerate(d["links"]):
        com = l["com"]
        com = (float(com), 0.0) if isinstance(com, (int, float)) else (float(com[0]), float(com[1]))
        links.append(Link(float(l["length"]), com, float(l["mass"]), float(l["izz"]),
                          None if l.get("radius") is None else float(l["radius"])))
    return Arm(d["name"], _pose(d["base"], True, source, f"{key}.base"), tuple(links), tuple(joints),
               _pose(d.get("tool"), True, source, f"{key}.tool"))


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


def _urdf_file(spec: dict, key: str, source: str, config_dir: pathlib.Path | None) -> pathlib.Path:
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
    _fail(source, key, f"URDF file {spec['file']!r} not found{hint}; looked in: "
          f"{', '.join(str(t) for t in tried)}")


def _urdf_joints(path: pathlib.Path, tip: str, key: str, source: str, root: str = ""):
    """The movable joints (XML elements) from ``root`` (default: the URDF's
    root link) to ``tip``."""
    import xml.etree.ElementTree as ET
    try:
        robot = ET.parse(path).getroot()
    except ET.ParseError as e:
        _fail(source, key, f"{path}: not valid URDF XML: {e}")
    by_child = {j.find("child").get("link"): j for j in robot.findall("joint")}
    links = {l.get("name") for l in robot.findall("link")}
    if tip not in links:
        _fail(source, f"{key}.tip", f"link {tip!r} is not in {path.name}; links include "
              f"{', '.join(sorted(links)[:12])}...")
    if root and root not in links:
        _fail(source, f"{key}.root", f"link {root!r} is not in {path.name}")
    chain, link = [], tip
    while link in by_child and link != root:
        j = by_child[link]
        if j.get("type") != "fixed":
            if j.get("type") != "revolute":
                _fail(source, f"{key}.tip", f"joint {j.get('name')!r} on the chain to {tip!r} is "
                      f"{j.get('type')}: only revolute joints (with limits) are supported")
            chain.append(j)
        link = j.find("parent").get("link")
    if root and link != root:
        _fail(source, f"{key}.root", f"link {root!r} is not between the URDF's root and {tip!r}")
    return chain[::-1]


def _build_urdf_arm(d: dict, key: str, source: str, config_dir) -> Arm:
    path = _urdf_file(d["urdf"], f"{key}.urdf", source, config_dir)
    elements = _urdf_joints(path, d["tip"], key, source, d.get("root", ""))
    if not elements:
        _fail(source, f"{key}.tip", f"no movable joint between the root of {path.name} and {d['tip']!r}")
    prefix = d.get("prefix", "")
    urdf_names = [j.get("name") for j in elements]
    overrides = dict(d.get("limits", {}))
    unknown = sorted(set(overrides) - set(urdf_names))
    if unknown:
        _fail(source, f"{key}.limits", f"unknown joint(s) {unknown}; the chain's joints are {urdf_names}")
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
            _fail(source, f"{key}.limits.{name}", f"the URDF gives no {', '.join(missing)} for {name}: set it here")
        if not got["lower"] < got["upper"]:
            _fail(source, f"{key}.limits.{name}", f"lower {got['lower']} must be below upper {got['upper']}")
        joints.append(Joint(prefix + name, got["lower"], got["upper"], got["velocity"],
                            got["acceleration"], got["effort"]))
    names = [j.name for j in joints]
    posture = d.get("posture")
    if posture is None:
        posture = [min(max(0.0, j.lower), j.upper) for j in joints]
    if len(posture) != len(joints):
        _fail(source, f"{key}.posture", f"{len(posture)} values for the chain's {len(joints)} joints {names}")
    for j, v in zip(joints, posture):
        if not j.lower <= v <= j.upper:
            _fail(source, f"{key}.posture", f"{j.name} = {v} is outside its range [{j.lower}, {j.upper}]")
    hold = tuple(d.get("hold", ()))
    bad = [h for h in hold if h not in names]
    if bad:
        _fail(source, f"{key}.hold", f"unknown joint(s) {bad}; the arm's joints are {names}")
    col = d.get("collision", "urdf")
    collision = ("capsules", float(col["capsules"])) if isinstance(col, dict) else (col,)
    return Arm(d["name"], _pose(d.get("base"), False), (), tuple(joints), _pose(d.get("tool"), False),
               UrdfChain(str(path), d["tip"], tuple(urdf_names), prefix, d.get("root", "")),
               tuple(float(v) for v in posture), hold, collision)


def _object_inertia(d: dict, source: str) -> np.ndarray:
    m = float(d["mass"])
    if "inertia" in d:
        i = d["inertia"]
        I = np.array([[i["ixx"], i.get("ixy", 0.0), i.get("ixz", 0.0)],
                      [i.get("ixy", 0.0), i["iyy"], i.get("iyz", 0.0)],
                      [i.get("ixz", 0.0), i.get("iyz", 0.0), i["izz"]]], dtype=float)
        ev = np.linalg.eigvalsh(I)
        if ev[0] < -1e-12 or any(ev[k] > ev[(k + 1) % 3] + ev[(k + 2) % 3] + 1e-12 for k in range(3)):
            _fail(source, "system.object.inertia", f"not a physical inertia (principal moments {ev.round(6).tolist()} "
                  "must be >= 0 and satisfy the triangle inequality)")
        return I
    shape = d.get("shape")
    if shape is None:
        _fail(source, "system.object", "needs 'inertia' or 'shape'")
    if "box" in shape:
        a, b, c = shape["box"]
        return m / 12.0 * np.diag([b * b + c * c, a * a + c * c, a * a + b * b])
    r = shape["sphere"] / 2.0
    return 0.4 * m * r * r * np.eye(3)


def _shape(d: dict) -> tuple:
    shape = d.get("shape") or {}
    if "box" in shape:
        return ("box", tuple(float(v) for v in shape["box"]))
    if "sphere" in shape:
        return ("sphere", (float(shape["sphere"]),))
    return ()


def _build_system(d: dict, source: str, config_dir=None) -> System:
    planar = bool(d["planar"])
    arms = tuple(_build_arm(a, i, source, planar, config_dir) for i, a in enumerate(d["arms"]))
    names = [a.name for a in arms]
    if len(set(names)) != len(names):
        _fail(source, "system.arms", f"arm names must be unique, got {names}")
    jnames = [j.name for a in arms for j in a.joints]
    dup = sorted({n for n in jnames if jnames.count(n) > 1})
    if dup:
        _fail(source, "system.arms", f"joint names must be unique across the system, repeated: {dup}")
    grasps = []
    for i, g in enumerate(d["grasps"]):
        if g["arm"] not in names:
            _fail(source, f"system.grasps[{i}].arm", f"unknown arm {g['arm']!r}; arms are {names}")
        arm = arms[names.index(g["arm"])]
        if planar:
            need = GRASP_CONSTRAINTS_PLANAR[g["type"]]
            if arm.n < need:
                _fail(source, f"system.grasps[{i}].type",
                      f"a {g['type']} grasp fixes {need} coordinates in the plane but arm {arm.name!r} has only "
                      f"{arm.n} joints: it cannot realise it (use type: point, or an arm with >= {need} joints)")
        else:
            need = GRASP_CONSTRAINTS_SPATIAL[g["type"]]
            free = arm.n - len(arm.hold)
            if free != need:
                fix = (f"hold {free - need} of them at the posture (hold: [...]) to say how the extra "
                       "freedom is used" if free > need else "hold fewer joints, or use a point grasp")
                _fail(source, f"system.grasps[{i}].type",
                      f"a {g['type']} grasp fixes {need} coordinates but arm {arm.name!r} moves {free} joints "
                      f"({arm.n} minus {len(arm.hold)} held): {fix}")
        grasps.append(Grasp(g["arm"], g["type"], _pose(g["pose"], planar, source, f"system.grasps[{i}].pose")))
    held = [g.arm for g in grasps]
    if sorted(held) != sorted(names):
        _fail(source, "system.grasps", f"each arm needs exactly one grasp; grasps name {held}, arms are {names}")
    grasps.sort(key=lambda g: names.index(g.arm))
    g = d["gravity"]
    obj = d["object"]
    environment = _obstacles(d.get("environment", ()), "system.environment", planar, source)
    system = System(d["name"], d.get("description", ""), planar, np.array(g, dtype=float), arms,
                    RigidObject(obj["name"], float(obj["mass"]), _object_inertia(obj, source), _shape(obj)),
                    tuple(grasps), source, environment)
    system = dataclasses.replace(system, allowed_contacts=_allowed_contacts(d.get("allowed_contacts", ()),
                                                                            system, source))
    if system.planar and abs(g[0]) + abs(g[1]) > 0 and abs(g[2]) > 0:
        _fail(source, "system.gravity", f"{g}: a planar system needs gravity in the plane (z = 0) or along z only")
    return system


OBSTACLE_SHAPES = ("box", "cylinder", "sphere")


def _obstacles(items, key: str, planar: bool, source: str, taken=()) -> tuple[Obstacle, ...]:
    """Obstacles of a system's or a scenario's ``environment`` list: one
    shape each, unique names (``taken``: names already in use)."""
    out, names = [], list(taken)
    for i, o in enumerate(items):
        k = f"{key}[{i}]"
        shapes = [s for s in OBSTACLE_SHAPES if s in o]
        if len(shapes) != 1:
            _fail(source, k, f"an obstacle has exactly one shape of {', '.join(OBSTACLE_SHAPES)}; got "
                  f"{shapes or 'none'}")
        if o["name"] in names:
            _fail(source, f"{k}.name", f"obstacle name {o['name']!r} is used twice")
        names.append(o["name"])
        kind = shapes[0]
        v = o[kind]
        dims = (tuple(float(a) for a in v) if kind == "box" else
                (float(v["radius"]), float(v["length"])) if kind == "cylinder" else (float(v["radius"]),))
        out.append(Obstacle(o["name"], (kind, dims), _pose(o["pose"], planar, source, f"{k}.pose")))
    return tuple(out)


def collision_names(system: System, extra: tuple[Obstacle, ...] = ()) -> dict[str, list[str]]:
    """The names ``allowed_contacts`` may use, each with the collision bodies
    it stands for: every link ``<arm>/<link>`` (planar arms: link1, link2,
    ...; URDF arms: every link of the file), each arm's name (all of its
    links), the object's name and every obstacle's."""
    import xml.etree.ElementTree as ET
    out: dict[str, list[str]] = {}
    for a in system.arms:
        if a.urdf is None:
            links = [f"link{k + 1}" for k in range(a.n)]
        else:
            links = [l.get("name") for l in ET.parse(a.urdf.path).getroot().findall("link")]
        out.update({f"{a.name}/{l}": [f"{a.name}/{l}"] for l in links})
        out[a.name] = [f"{a.name}/{l}" for l in links]
    out[system.object.name] = [system.object.name]
    out.update({o.name: [o.name] for o in system.environment + tuple(extra)})
    return out


def _allowed_contacts(items, system: System, source: str) -> tuple[tuple[str, str], ...]:
    known = collision_names(system)
    for i, pair in enumerate(items):
        bad = [n for n in pair if n not in known]
        if bad:
            arms = ", ".join(f"{a}/..." for a in system.arm_names)
            _fail(source, f"system.allowed_contacts[{i}]", f"unknown collision body {bad[0]!r}; accepted: an arm "
                  f"name ({', '.join(system.arm_names)}), a link ({arms}), the object "
                  f"({system.object.name!r}) or an obstacle ({', '.join(o.name for o in system.environment) or 'none'})")
    return tuple((str(a), str(b)) for a, b in items)


def _endpoint(d: dict, key: str, system: System, source: str) -> Endpoint:
    has_pose = any(k in d for k in POSE_KEYS if k != "yaw")
    if "arm" in d or "q" in d:
        if has_pose or "arm" not in d or "q" not in d:
            _fail(source, key, "give either an object pose {x, y, z, roll, pitch, yaw} or {arm, q[, yaw]}")
        if d["arm"] not in system.arm_names:
            _fail(source, f"{key}.arm", f"unknown arm {d['arm']!r}; arms are {system.arm_names}")
        arm = system.arm(d["arm"])
        if len(d["q"]) != arm.n:
            _fail(source, f"{key}.q", f"arm {arm.name!r} has {arm.n} joints, got {len(d['q'])} values")
        needs_yaw = system.grasp(arm.name).type == "point" and system.object_rotates
        if needs_yaw and (not system.planar or "yaw" not in d):
            _fail(source, key, f"arm {arm.name!r} holds the object at a point, so its joints do not fix the "
                  "object's orientation: " + ("add yaw" if system.planar else "give the object pose instead"))
        return Endpoint(arm=arm.name, q=tuple(map(float, d["q"])), yaw=d.get("yaw"))
    if not has_pose:
        _fail(source, key, "give either an object pose {x, y, z, roll, pitch, yaw} or {arm, q[, yaw]}")
    return Endpoint(pose=_pose(d, system.planar, source, key))


def _build_scenario(d: dict, i: int, system: System, source: str) -> Scenario:
    key = f"scenarios[{i}]"
    branches = dict(d.get("branches", {}))
    for arm in branches:
        if arm not in system.arm_names:
            _fail(source, f"{key}.branches", f"unknown arm {arm!r}; arms are {system.arm_names}")
    criterion = d.get("criterion", "min_time")
    if criterion != "min_time" and "mu" not in d:
        _fail(source, f"{key}.mu", f"criterion {criterion} needs mu in (0, 1)")
    if criterion == "time_torque_power" and "alpha" not in d:
        _fail(source, f"{key}.alpha", "criterion time_torque_power needs alpha in [0, 1]")
    return Scenario(
        name=d["name"], system=system.name, description=d.get("description", ""),
        start=_endpoint(d["start"], f"{key}.start", system, source),
        goal=_endpoint(d["goal"], f"{key}.goal", system, source),
        criterion=criterion, mu=float(d.get("mu", 0.5)), alpha=float(d.get("alpha", 0.5)),
        mode=d.get("mode", "dynamic"), knots=int(d.get("knots", 4)),
        branches=branches, reference=dict(d.get("reference", {})),
        knot_spacing=d.get("knot_spacing", "uniform"),
        clearance=None if d.get("clearance") is None else float(d["clearance"]),
        environment=_obstacles(d.get("environment", ()), f"{key}.environment", system.planar, source,
                               [o.name for o in system.environment] + [system.object.name] + system.arm_names))
