"""Every preset loads; broken configurations are rejected with file, key and reason."""
import shutil

import pytest
import yaml

from coop_dynamics.loading import load_config, load_system_file

from coop_dynamics.system import ConfigError
from conftest import CONFIG_DIR


def test_every_preset_loads(config):
    assert set(config.systems) == {"seed_example1", "seed_example2", "seed_example3", "vertical_3r",
                                   "two_ur5", "baxter"}
    assert {"demo", "seed_example1", "seed_example2", "seed_example3"} <= set(config.scenarios)
    assert config.system_of("seed_example1").object_dof == 2     # sphere held at its centre
    assert config.system_of("seed_example3").object_dof == 3
    assert config.scenarios["seed_example1"].reference["T_seed"] == 0.59
    assert config.systems["two_ur5"].object_dof == 6


def test_urdf_arms_take_names_and_limits_from_the_file_with_overrides(config):
    ur = config.systems["two_ur5"]
    left = ur.arm("left")
    assert left.joint_names[0] == "left_shoulder_pan_joint" and left.n == 6
    # URDF: effort 150 / 28, velocity 3.15 / 3.2; the preset derates the wrists to 12 N.m
    assert list(left.limits("effort")) == [150.0, 150.0, 150.0, 12.0, 12.0, 12.0]
    assert list(left.limits("velocity")) == [3.15, 3.15, 3.15, 3.2, 3.2, 3.2]
    assert list(left.limits("acceleration")) == [8.0] * 6
    bax = config.systems["baxter"].arm("left")
    assert bax.n == 7 and bax.hold == ("left_e0",) and bax.held.sum() == 1
    assert bax.limits("effort")[0] == 50.0 and bax.limits("upper")[3] == 2.618


def spatial_doc():
    with open(CONFIG_DIR / "systems" / "two_ur5.yaml") as f:
        return yaml.safe_load(f)


U0 = ["system", "arms", 0]
URDF_BROKEN = [
    ("unknown tip link", U0 + ["tip"], "tool9", r"system\.arms\[0\]\.tip: link 'tool9' is not in ur5_robot\.urdf"),
    ("missing URDF file", U0 + ["urdf", "file"], "robots/nope.urdf", r"URDF file 'robots/nope\.urdf' not found"),
    ("unknown root link", U0 + ["root"], "base9", r"system\.arms\[0\]\.root: link 'base9' is not in ur5_robot\.urdf"),
    ("override of an unknown joint", U0 + ["limits", "wrist_4_joint"], {"effort": 1.0},
     r"system\.arms\[0\]\.limits: unknown joint\(s\) \['wrist_4_joint'\]"),
    ("typo in an override", U0 + ["limits", "wrist_1_joint"], {"efort": 1.0}, r"unknown key\(s\) 'efort'"),
    ("posture of the wrong length", U0 + ["posture"], [0.0, 1.0], r"posture: 2 values for the chain's 6 joints"),
    ("posture out of range", U0 + ["posture"], [0.0, 0.0, 3.5, 0.0, 0.0, 0.0], r"left_elbow_joint = 3\.5 is outside"),
    ("held joint unknown", U0 + ["hold"], ["elbow_joint"], r"hold: unknown joint\(s\) \['elbow_joint'\]"),
    ("held joint leaves too few", U0 + ["hold"], ["left_elbow_joint"],
     r"a rigid grasp fixes 6 coordinates but arm 'left' moves 5 joints"),
    ("planar arm in a spatial system", ["system", "arms", 0], "PLANAR_ARM", r"a spatial system's arms come from URDF"),
    ("URDF arm in a planar system", ["system", "planar"], True, r"URDF arms need a spatial system"),
]


@pytest.mark.parametrize("kind,path,value,message", URDF_BROKEN, ids=[b[0] for b in URDF_BROKEN])
def test_broken_urdf_arm_is_rejected(tmp_path, kind, path, value, message):
    if value == "PLANAR_ARM":
        value = base_doc()["system"]["arms"][0]
    doc = edit(spatial_doc(), path, value)
    f = tmp_path / "broken.yaml"
    f.write_text(yaml.safe_dump(doc))
    with pytest.raises(ConfigError, match=message):
        load_system_file(f, CONFIG_DIR)


def test_redundant_arm_without_a_stated_resolution_is_rejected(tmp_path):
    with open(CONFIG_DIR / "systems" / "baxter.yaml") as f:
        doc = yaml.safe_load(f)
    del doc["system"]["arms"][0]["hold"]
    f = tmp_path / "nohold.yaml"
    f.write_text(yaml.safe_dump(doc))
    with pytest.raises(ConfigError, match=r"arm 'left' moves 7 joints .*hold 1 of them at the posture"):
        load_system_file(f, CONFIG_DIR)


def test_planar_pose_with_z_is_rejected(tmp_path):
    doc = base_doc()
    doc["scenarios"][0]["goal"] = {"x": 0.1, "y": 0.5, "z": 0.2}
    f = tmp_path / "z.yaml"
    f.write_text(yaml.safe_dump(doc))
    with pytest.raises(ConfigError, match=r"scenarios\[0\]\.goal: a planar system's poses are \{x, y, yaw\}"):
        load_system_file(f, CONFIG_DIR)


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
    ("unknown knot spacing", ["scenarios", 0, "knot_spacing"], "chebyshev",
     r"scenarios\[0\]\.knot_spacing: 'chebyshev' is not one of"),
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
