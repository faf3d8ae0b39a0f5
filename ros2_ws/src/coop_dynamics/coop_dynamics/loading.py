"""Loading a configuration: its system files (``config/systems/*.yaml``)
validated against ``config/schema/system.schema.yaml`` (which rejects unknown
keys, so typos fail), then what a schema cannot say (consistent names,
limits, grasps, obstacles, allowed contacts). Every error names the file, the
key path and the reason, as ``ConfigError``.
"""
from __future__ import annotations

import dataclasses
import functools
import math
import os
import pathlib

import jsonschema
import numpy as np
import yaml

from .system import (POSE_KEYS, Arm, Config, ConfigError, Endpoint, Grasp, Joint, Link, Obstacle, PlanDefaults,
                     RigidObject, Scenario, System, fail, pose_of)
from .urdf_arms import build_urdf_arm, link_names

GRASP_CONSTRAINTS_PLANAR = {"rigid": 3, "point": 2}
GRASP_CONSTRAINTS_SPATIAL = {"rigid": 6, "point": 3}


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


def check_schema(doc, schema: dict, source: str) -> None:
    """Validate a loaded YAML document against a JSON schema; ConfigError
    naming the file, the deepest failing key and the reason."""
    validator = jsonschema.Draft202012Validator(schema)
    errors = sorted(validator.iter_errors(doc), key=lambda e: (len(e.path), list(map(str, e.path))))
    if errors:
        # the deepest error is the most specific one
        err = max(errors, key=lambda e: len(e.path))
        fail(source, _key(err.absolute_path), _schema_message(err))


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
            fail(str(f), "system.name", f"{system.name!r} already defined in {systems[system.name].source}")
        systems[system.name] = system
        for s in scen:
            if s.name in scenarios:
                fail(str(f), "scenarios", f"scenario {s.name!r} already defined in "
                      f"{systems[scenarios[s.name].system].source}")
            scenarios[s.name] = s
    return Config(systems, scenarios)


def _pose(d: dict | None, planar: bool = True, source: str = "", key: str = "") -> np.ndarray:
    d = d or {}
    if planar and any(d.get(k, 0.0) != 0.0 for k in ("z", "roll", "pitch")):
        fail(source, key, "a planar system's poses are {x, y, yaw}: z, roll and pitch must be 0 "
              "(or make the system spatial: planar: false)")
    return pose_of(d)


def _build_arm(d: dict, i: int, source: str, planar: bool = True,
               config_dir: pathlib.Path | None = None) -> Arm:
    key = f"system.arms[{i}]"
    if "urdf" in d:
        if planar:
            fail(source, f"{key}.urdf", "URDF arms need a spatial system (planar: false)")
        return build_urdf_arm(d, key, source, config_dir)
    if not planar:
        fail(source, key, "a spatial system's arms come from URDF (urdf: {package, file}, tip: <link>)")
    if len(d["links"]) != len(d["joints"]):
        fail(source, key, f"{len(d['links'])} links but {len(d['joints'])} joints: a planar arm needs one joint per link")
    joints = []
    for k, j in enumerate(d["joints"]):
        if not j["lower"] < j["upper"]:
            fail(source, f"{key}.joints[{k}]", f"lower {j['lower']} must be below upper {j['upper']}")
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


def _object_inertia(d: dict, source: str) -> np.ndarray:
    m = float(d["mass"])
    if "inertia" in d:
        i = d["inertia"]
        I = np.array([[i["ixx"], i.get("ixy", 0.0), i.get("ixz", 0.0)],
                      [i.get("ixy", 0.0), i["iyy"], i.get("iyz", 0.0)],
                      [i.get("ixz", 0.0), i.get("iyz", 0.0), i["izz"]]], dtype=float)
        ev = np.linalg.eigvalsh(I)
        if ev[0] < -1e-12 or any(ev[k] > ev[(k + 1) % 3] + ev[(k + 2) % 3] + 1e-12 for k in range(3)):
            fail(source, "system.object.inertia", f"not a physical inertia (principal moments {ev.round(6).tolist()} "
                  "must be >= 0 and satisfy the triangle inequality)")
        return I
    shape = d.get("shape")
    if shape is None:
        fail(source, "system.object", "needs 'inertia' or 'shape'")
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
        fail(source, "system.arms", f"arm names must be unique, got {names}")
    jnames = [j.name for a in arms for j in a.joints]
    dup = sorted({n for n in jnames if jnames.count(n) > 1})
    if dup:
        fail(source, "system.arms", f"joint names must be unique across the system, repeated: {dup}")
    grasps = []
    for i, g in enumerate(d["grasps"]):
        if g["arm"] not in names:
            fail(source, f"system.grasps[{i}].arm", f"unknown arm {g['arm']!r}; arms are {names}")
        arm = arms[names.index(g["arm"])]
        if planar:
            need = GRASP_CONSTRAINTS_PLANAR[g["type"]]
            if arm.n < need:
                fail(source, f"system.grasps[{i}].type",
                      f"a {g['type']} grasp fixes {need} coordinates in the plane but arm {arm.name!r} has only "
                      f"{arm.n} joints: it cannot realise it (use type: point, or an arm with >= {need} joints)")
        else:
            need = GRASP_CONSTRAINTS_SPATIAL[g["type"]]
            free = arm.n - len(arm.hold)
            if free != need:
                fix = (f"hold {free - need} of them at the posture (hold: [...]) to say how the extra "
                       "freedom is used" if free > need else "hold fewer joints, or use a point grasp")
                fail(source, f"system.grasps[{i}].type",
                      f"a {g['type']} grasp fixes {need} coordinates but arm {arm.name!r} moves {free} joints "
                      f"({arm.n} minus {len(arm.hold)} held): {fix}")
        grasps.append(Grasp(g["arm"], g["type"], _pose(g["pose"], planar, source, f"system.grasps[{i}].pose")))
    held = [g.arm for g in grasps]
    if sorted(held) != sorted(names):
        fail(source, "system.grasps", f"each arm needs exactly one grasp; grasps name {held}, arms are {names}")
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
        fail(source, "system.gravity", f"{g}: a planar system needs gravity in the plane (z = 0) or along z only")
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
            fail(source, k, f"an obstacle has exactly one shape of {', '.join(OBSTACLE_SHAPES)}; got "
                  f"{shapes or 'none'}")
        if o["name"] in names:
            fail(source, f"{k}.name", f"obstacle name {o['name']!r} is used twice")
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
    out: dict[str, list[str]] = {}
    for a in system.arms:
        if a.urdf is None:
            links = [f"link{k + 1}" for k in range(a.n)]
        else:
            links = link_names(a.urdf.path)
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
            fail(source, f"system.allowed_contacts[{i}]", f"unknown collision body {bad[0]!r}; accepted: an arm "
                  f"name ({', '.join(system.arm_names)}), a link ({arms}), the object "
                  f"({system.object.name!r}) or an obstacle ({', '.join(o.name for o in system.environment) or 'none'})")
    return tuple((str(a), str(b)) for a, b in items)


def _endpoint(d: dict, key: str, system: System, source: str) -> Endpoint:
    has_pose = any(k in d for k in POSE_KEYS if k != "yaw")
    if "arm" in d or "q" in d:
        if has_pose or "arm" not in d or "q" not in d:
            fail(source, key, "give either an object pose {x, y, z, roll, pitch, yaw} or {arm, q[, yaw]}")
        if d["arm"] not in system.arm_names:
            fail(source, f"{key}.arm", f"unknown arm {d['arm']!r}; arms are {system.arm_names}")
        arm = system.arm(d["arm"])
        if len(d["q"]) != arm.n:
            fail(source, f"{key}.q", f"arm {arm.name!r} has {arm.n} joints, got {len(d['q'])} values")
        needs_yaw = system.grasp(arm.name).type == "point" and system.object_rotates
        if needs_yaw and (not system.planar or "yaw" not in d):
            fail(source, key, f"arm {arm.name!r} holds the object at a point, so its joints do not fix the "
                  "object's orientation: " + ("add yaw" if system.planar else "give the object pose instead"))
        return Endpoint(arm=arm.name, q=tuple(map(float, d["q"])), yaw=d.get("yaw"))
    if not has_pose:
        fail(source, key, "give either an object pose {x, y, z, roll, pitch, yaw} or {arm, q[, yaw]}")
    return Endpoint(pose=_pose(d, system.planar, source, key))


def _build_scenario(d: dict, i: int, system: System, source: str) -> Scenario:
    key = f"scenarios[{i}]"
    branches = dict(d.get("branches", {}))
    for arm in branches:
        if arm not in system.arm_names:
            fail(source, f"{key}.branches", f"unknown arm {arm!r}; arms are {system.arm_names}")
    numbers = {"mu": float, "alpha": float, "knots": int, "clearance": float}      # YAML may write 1 for 1.0
    plan = PlanDefaults(**{f.name: numbers.get(f.name, str)(d[f.name]) for f in dataclasses.fields(PlanDefaults)
                           if d.get(f.name) is not None})
    if plan.criterion != "min_time" and "mu" not in d:
        fail(source, f"{key}.mu", f"criterion {plan.criterion} needs mu in (0, 1)")
    if plan.criterion == "time_torque_power" and "alpha" not in d:
        fail(source, f"{key}.alpha", "criterion time_torque_power needs alpha in [0, 1]")
    return Scenario(
        name=d["name"], system=system.name, description=d.get("description", ""),
        start=_endpoint(d["start"], f"{key}.start", system, source),
        goal=_endpoint(d["goal"], f"{key}.goal", system, source),
        branches=branches, reference=dict(d.get("reference", {})), plan=plan,
        environment=_obstacles(d.get("environment", ()), f"{key}.environment", system.planar, source,
                               [o.name for o in system.environment] + [system.object.name] + system.arm_names))
