"""A recording's plans rebuilt from the recording alone.

``/coop/system_description`` (latched, written by the scene node) holds
every system file's text, the URDF text of URDF arms and the schema; each
``PlanSummary`` holds the plan's settings and its spline (knots, spacing,
knot values, T, start and goal). ``configuration`` writes those files into a
folder and loads them as a configuration (the URDF references pointed at
the copies); ``motion`` evaluates a plan's continuous joint motion at any
times with the planner's own spline and closure, so its torques follow from
the closed-chain dynamics (``coop_dynamics.closed_chain.inverse_dynamics``
under the summary's rule). No configuration directory is read.
"""
from __future__ import annotations

import pathlib
import types

import numpy as np
import yaml

from coop_dynamics import names
from coop_dynamics.convert import pose_array
from coop_dynamics.loading import load_config
from coop_dynamics.system import ConfigError, Config
from coop_planner.messages import CRITERIA, MODES

from .reading import decoded


def configuration(bag, folder) -> Config:
    """The configuration a recording was made with, rebuilt in ``folder``."""
    texts = [m.data for _, _, m in decoded(bag, {names.SYSTEM_DESCRIPTION})]
    if not texts:
        raise ConfigError(f"{bag}: no /coop/system_description in the recording (recorded without the scene node, "
                          "or before it existed)")
    desc = yaml.safe_load(texts[-1])
    folder = pathlib.Path(folder)
    (folder / "schema").mkdir(parents=True, exist_ok=True)
    (folder / "systems").mkdir(exist_ok=True)
    (folder / "schema" / "system.schema.yaml").write_text(desc["schema"])
    for name, entry in desc["systems"].items():
        doc = yaml.safe_load(entry["text"])
        for arm in doc["system"]["arms"]:
            if "urdf" in arm:
                path = folder / "urdf" / f"{name}_{arm['name']}.urdf"
                path.parent.mkdir(exist_ok=True)
                path.write_text(entry["urdf"][arm["name"]])
                arm["urdf"] = {"file": str(path)}
        (folder / "systems" / f"{name}.yaml").write_text(yaml.safe_dump(doc, sort_keys=False))
    return load_config(folder)


def plan_of(summary) -> types.SimpleNamespace:
    """What ``Planner.resample`` needs of a plan, from its PlanSummary."""
    K, d = summary.knots, summary.knot_dimension
    return types.SimpleNamespace(
        scenario=summary.scenario, start=pose_array(summary.start), goal=pose_array(summary.goal),
        criterion=CRITERIA[summary.criterion], mu=summary.mu, alpha=summary.alpha, mode=MODES[summary.mode],
        knots=K, knot_spacing=summary.knot_spacing, seed=summary.stats.seed, T=summary.transfer_time,
        knot_values=np.array(summary.knot_values, dtype=float).reshape(K, d))


def summaries(bag) -> list:
    """The successful plans' summaries of a recording, in order, once each."""
    out, seen = [], set()
    for _, _, m in decoded(bag, {names.PLAN_SUMMARY}):
        if m.success and m.plan_id not in seen:
            seen.add(m.plan_id)
            out.append(m)
    return out


def motion(planner, summary, t: np.ndarray):
    """A plan's joints (per arm Q, Qd, Qdd: rad, rad/s, rad/s^2) and object
    poses at times t (s in [0, T]), from its summary."""
    return planner.resample(plan_of(summary), np.asarray(t, dtype=float))
