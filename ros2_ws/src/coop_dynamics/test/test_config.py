"""Every preset loads; broken configurations are rejected with file, key and reason."""
import shutil

import pytest
import yaml

from coop_dynamics.system import ConfigError, load_config, load_system_file
from conftest import CONFIG_DIR


def test_every_preset_loads(config):
    assert set(config.systems) == {"seed_example1", "seed_example2", "seed_example3", "vertical_3r"}
    assert {"demo", "seed_example1", "seed_example2", "seed_example3"} <= set(config.scenarios)
    assert config.system_of("seed_example1").object_dof == 2     # sphere held at its centre
    assert config.system_of("seed_example3").object_dof == 3
    assert config.scenarios["seed_example1"].reference["T_seed"] == 0.59


def base_doc():
    with open(CONFIG_DIR / "systems" / "vertical_3r.yaml") as f:
        return yaml.safe_load(f)


def edit(doc, path, value):
    node = doc
    for p in path[:-1]:
        node = node[p]
    if value is DELETE:
        del node[path[-1]]
    else:
        node[path[-1]] = value
    return doc


DELETE = object()
A0 = ["system", "arms", 0]
BROKEN = [
    ("typo in a key", A0 + ["links", 0, "lenght"], 0.4, r"system\.arms\[0\]\.links\[0\]: unknown key\(s\) 'lenght'"),
    ("missing field", A0 + ["links", 1, "mass"], DELETE, r"system\.arms\[0\]\.links\[1\]: 'mass' is required but missing"),
    ("negative mass", ["system", "object", "mass"], -2.0, r"system\.object\.mass: -2\.0 is too small: must be > 0"),
    ("zero torque limit", A0 + ["joints", 2, "effort"], 0.0, r"joints\[2\]\.effort: 0\.0 is too small"),
    ("grasp of an unknown arm", ["system", "grasps", 1, "arm"], "rihgt", r"system\.grasps\[1\]\.arm: unknown arm 'rihgt'"),
    ("two grasps on one arm", ["system", "grasps", 1, "arm"], "left", r"system\.grasps: each arm needs exactly one grasp"),
    ("lower above upper", A0 + ["joints", 0, "lower"], 3.5, r"joints\[0\]: lower 3\.5 must be below upper 2\.967"),
    ("links and joints differ", A0 + ["links"], [{"length": 0.4, "com": 0.2, "mass": 4.0, "izz": 0.05}] * 2,
     r"system\.arms\[0\]: 2 links but 3 joints"),
    ("repeated joint name", ["system", "arms", 1, "joints", 0, "name"], "left_joint1", r"repeated: \['left_joint1'\]"),
    ("unknown criterion", ["scenarios", 0, "criterion"], "fastest", r"scenarios\[0\]\.criterion: 'fastest' is not one of"),
    ("mu out of range", ["scenarios", 1, "mu"], 1.5, r"scenarios\[1\]\.mu: 1\.5 is greater than or equal"),
    ("non-physical inertia", ["system", "object", "inertia"], {"ixx": 0.1, "iyy": 0.1, "izz": 0.5},
     r"system\.object\.inertia: not a physical inertia"),
    ("gravity out of the plane", ["system", "gravity"], [0.0, -9.81, 1.0], r"system\.gravity: .* planar system needs gravity"),
    ("endpoint with wrong joint count", ["scenarios", 0, "start"], {"arm": "left", "q": [0.1, 0.2]},
     r"scenarios\[0\]\.start\.q: arm 'left' has 3 joints, got 2 values"),
    ("two arms with one name", ["system", "arms", 1, "name"], "left", r"arm names must be unique"),
    ("wrong type", ["system", "planar"], "yes", r"system\.planar: 'yes' is not of type 'boolean'"),
]


@pytest.mark.parametrize("kind,path,value,message", BROKEN, ids=[b[0] for b in BROKEN])
def test_broken_config_is_rejected(tmp_path, kind, path, value, message):
    doc = edit(base_doc(), path, value)
    f = tmp_path / "broken.yaml"
    f.write_text(yaml.safe_dump(doc))
    with pytest.raises(ConfigError, match=message) as err:
        load_system_file(f, CONFIG_DIR)
    assert str(f) in str(err.value)          # the message names the file


def test_rigid_grasp_on_two_joint_arm_is_rejected(tmp_path):
    with open(CONFIG_DIR / "systems" / "seed_example1.yaml") as f:
        doc = yaml.safe_load(f)
    doc["system"]["grasps"][0]["type"] = "rigid"
    path = tmp_path / "rigid2r.yaml"
    path.write_text(yaml.safe_dump(doc))
    with pytest.raises(ConfigError, match=r"grasps\[0\]\.type: a rigid grasp fixes 3 coordinates .* arm 'arm1' has only 2 joints"):
        load_system_file(path, CONFIG_DIR)


def test_point_grasp_endpoint_needs_yaw(tmp_path):
    with open(CONFIG_DIR / "systems" / "seed_example3.yaml") as f:
        doc = yaml.safe_load(f)
    del doc["scenarios"][0]["start"]["yaw"]
    path = tmp_path / "noyaw.yaml"
    path.write_text(yaml.safe_dump(doc))
    with pytest.raises(ConfigError, match=r"scenarios\[0\]\.start: arm 'arm1' holds the object at a point.*add yaw"):
        load_system_file(path, CONFIG_DIR)


def test_not_yaml_and_duplicate_scenarios(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("system: [unclosed\n")
    with pytest.raises(ConfigError, match="not valid YAML"):
        load_system_file(bad, CONFIG_DIR)
    cfg = tmp_path / "cfg"
    shutil.copytree(CONFIG_DIR, cfg)
    doc = base_doc()
    doc["system"]["name"] = "other"
    (cfg / "systems" / "zz_copy.yaml").write_text(yaml.safe_dump(doc))
    with pytest.raises(ConfigError, match="scenario 'demo' already defined"):
        load_config(cfg)
