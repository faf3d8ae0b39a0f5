"""The planning node's parameters have one source (planner.Defaults and the
node's NodeParameters): the parameters file repeats exactly those values,
and the search library's defaults are the same. (Every node's file section:
tests/test_parameters_file.py.)"""
import dataclasses
import pathlib

import yaml

from coop_dynamics.parameters import fields
from coop_planner.node import NodeParameters
from coop_planner.planner import PARAMETERS, Defaults
from coop_planner.search import Options

PARAMS_FILE = pathlib.Path(__file__).resolve().parents[4] / "config" / "coop.params.yaml"


def test_the_parameters_file_repeats_the_defaults():
    given = yaml.safe_load(PARAMS_FILE.read_text())["/**/planner"]["ros__parameters"]
    every = {**fields(NodeParameters), **PARAMETERS}
    for name, field in every.items():
        if name != "config_dir":
            assert name in given, f"{PARAMS_FILE.name} lacks {name}"
            assert given[name] == field.default, (name, given[name], field.default)
    assert set(given) <= set(every), set(given) - set(every)        # no stale parameter


def test_every_parameter_has_a_description_and_a_valid_default():
    for name, field in {**fields(NodeParameters), **PARAMETERS}.items():
        assert len(field.metadata["description"]) > 20, name
        lo_hi = field.metadata["range"]
        if lo_hi is not None:
            assert lo_hi[0] <= field.default <= lo_hi[1], name


def test_the_search_library_defaults_agree():
    d = Defaults()
    for f in dataclasses.fields(Options):
        if hasattr(d, f.name):
            assert getattr(d, f.name) == f.default, f.name
