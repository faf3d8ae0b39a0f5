"""Study files: validation with errors that name the key, deterministic
expansion, and what a variant changes."""
import math

import numpy as np
import pytest

from coop_dynamics.closure import endpoint_pose
from coop_dynamics.model import build_chain
from coop_dynamics.system import ConfigError
from coop_study.study import load_study
from coop_study.variant import applied, check_keys
from conftest import CONFIG_DIR


def _study(tmp_path, text):
    p = tmp_path / "s.yaml"
    p.write_text(text)
    return load_study(p, CONFIG_DIR)


def test_grid_expansion_is_deterministic_and_ordered(small_study):
    s = load_study(small_study, CONFIG_DIR)
    assert s.keys == ("goal.x", "goal.y")
    assert [v.id for v in s.variants] == [f"v{i:05d}" for i in range(6)]
    assert [tuple(v.values.values()) for v in s.variants] == [
        (0.0, 0.5), (0.0, 0.6), (0.0, 1.3), (0.2, 0.5), (0.2, 0.6), (0.2, 1.3)]
    assert load_study(small_study, CONFIG_DIR) == s


def test_random_sampling_is_seeded(tmp_path):
    text = """
study: {name: r, scenario: demo, sampling: random, samples: 5, sampling_seed: 3,
        vary: {goal.x: {range: [0.0, 0.2]}, object.mass: {values: [1.0, 2.0]}}}
"""
    a, b = _study(tmp_path, text), _study(tmp_path, text)
    assert a == b and len(a.variants) == 5
    assert all(0.0 <= v.values["goal.x"] <= 0.2 and v.values["object.mass"] in (1.0, 2.0) for v in a.variants)
    c = _study(tmp_path, text.replace("sampling_seed: 3", "sampling_seed: 4"))
    assert c.variants != a.variants


def test_explicit_requests(tmp_path):
    s = _study(tmp_path, "study: {name: e, scenario: demo, requests: [{goal.x: 0.1}, {goal.y: 0.5, mu: 0.3}]}")
    assert s.keys == ("goal.x", "goal.y", "mu")
    assert s.variants[0].values == {"goal.x": 0.1} and s.variants[1].values == {"goal.y": 0.5, "mu": 0.3}


@pytest.mark.parametrize("text, fragment", [
    ("study: {name: x, scenario: demo, vary: {goal.xx: {values: [1]}}}", "study.vary: unknown key(s) 'goal.xx'"),
    ("study: {name: x, scenario: demo, vary: {goal.x: {range: [0, 1]}}}", "study.vary.goal.x: a range on a grid needs steps"),
    ("study: {name: x, scenario: demo, vary: {goal.x: {values: []}}}", "study.vary.goal.x.values"),
    ("study: {name: x, scenario: demo, vary: {goal.x: {values: [1]}}, requests: [{goal.x: 1}]}", "study"),
    ("study: {name: x, scenario: demo, sampling: random, vary: {goal.x: {range: [0, 1]}}}", "study.samples"),
    ("study: {name: x, scenario: demo, vary: {goal.x: {values: [1]}}, budget: 3}", "unknown key(s) 'budget'"),
])
def test_bad_study_files_name_the_key(tmp_path, text, fragment):
    with pytest.raises(ConfigError) as e:
        _study(tmp_path, text)
    assert fragment in str(e.value) and "s.yaml" in str(e.value)


def test_keys_naming_unknown_arms_joints_or_scenarios(config):
    check_keys(["arms.left.joints.left_joint2.effort"], config, "demo", "s.yaml")
    with pytest.raises(ConfigError, match=r"arms\.middle\.base\.x: no arm 'middle' in vertical_3r"):
        check_keys(["arms.middle.base.x"], config, "demo", "s.yaml")
    with pytest.raises(ConfigError, match=r"no joint 'left_joint9' in arm left"):
        check_keys(["arms.left.joints.left_joint9.effort"], config, "demo", "s.yaml")
    with pytest.raises(ConfigError, match=r"study.scenario: unknown scenario 'nope'"):
        check_keys([], config, "nope", "s.yaml")


def test_a_variant_changes_what_it_names_and_nothing_else(config):
    base = {"scenario": "demo", "criterion": "min_time"}
    sc = config.scenarios["demo"]
    chain = build_chain(config.system_of("demo"))
    start, goal = endpoint_pose(chain, sc.start), endpoint_pose(chain, sc.goal)
    cfg, req = applied(config, base, {"goal.x": 0.2})
    assert cfg is config
    np.testing.assert_allclose(req.start[0], start[:3, 3], atol=1e-15)
    np.testing.assert_allclose(req.goal[0], [0.2, goal[1, 3], 0.0], atol=1e-15)
    assert 2 * math.atan2(req.goal[1][2], req.goal[1][3]) == pytest.approx(0.30, abs=1e-12)   # the goal's yaw kept
    cfg, req = applied(config, base, {"object.mass": 4.0, "arms.right.base.x": 0.5,
                                      "arms.left.joints.left_joint1.effort": 80.0})
    s0, s1 = config.system_of("demo"), cfg.system_of("demo")
    assert s1.object.mass == 4.0 and np.allclose(s1.object.inertia, s0.object.inertia * 2.0)
    assert s1.arm("right").base[0, 3] == 0.5 and np.array_equal(s1.arm("left").base, s0.arm("left").base)
    assert s1.arm("left").joints[0].effort == 80.0 and s1.arm("left").joints[1] == s0.arm("left").joints[1]
    assert req.start is None and req.goal is None
    assert config.system_of("demo").object.mass == s0.object.mass          # the base configuration untouched
