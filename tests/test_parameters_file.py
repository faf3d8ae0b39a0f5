"""config/coop.params.yaml against every node's parameters dataclass: each
section repeats its node's defaults exactly, names no parameter the node
does not declare, and matches the node in its namespace (a node started
with the file declares the file's values: checked on a real node)."""
import pathlib

import pytest
import yaml

from coop_dynamics import names
from coop_dynamics.parameters import fields

REPO = pathlib.Path(__file__).resolve().parents[1]
PARAMS = yaml.safe_load((REPO / "config" / "coop.params.yaml").read_text())


def _classes():
    from coop_dynamics.node import NodeParameters as Dynamics
    from coop_planner.node import NodeParameters as Planner
    from coop_planner.planner import Defaults
    from coop_record.recorder import NodeParameters as Recorder
    from coop_scene.node import NodeParameters as Scene
    from coop_sim.node import NodeParameters as Sim
    return {names.PLANNER_NODE: (Planner, Defaults), names.DYNAMICS_NODE: (Dynamics,), names.SCENE_NODE: (Scene,),
            names.SIM_NODE: (Sim,), names.RECORDER_NODE: (Recorder,)}


@pytest.mark.parametrize("node", [names.PLANNER_NODE, names.DYNAMICS_NODE, names.SCENE_NODE, names.SIM_NODE,
                                  names.RECORDER_NODE])
def test_each_section_repeats_its_nodes_defaults(node):
    given = PARAMS[f"/**/{node}"]["ros__parameters"]
    every = {}
    for cls in _classes()[node]:
        every.update(fields(cls))
    for name, f in every.items():
        if name == "config_dir":              # given per run
            continue
        value = list(f.default) if isinstance(f.default, tuple) else f.default
        assert given.get(name, "<missing>") == value, (node, name)
        assert len(f.metadata["description"]) > 15, (node, name)
    assert set(given) <= set(every), (node, set(given) - set(every))


def test_no_other_section():
    assert set(PARAMS) == {f"/**/{n}" for n in _classes()}


def test_a_node_in_its_namespace_takes_the_files_values(tmp_path, ros_client):
    """The file's keys match a node in the suite's namespace (and in any
    other): a dynamics node started with a copy of the file that changes
    max_pending declares that value, at /coop/dynamics and at /lab/dynamics."""
    from rcl_interfaces.srv import GetParameters
    from conftest import NodeProcess, call
    doc = dict(PARAMS)
    doc[f"/**/{names.DYNAMICS_NODE}"] = {"ros__parameters": {**PARAMS[f"/**/{names.DYNAMICS_NODE}"]["ros__parameters"],
                                                             "max_pending": 7}}
    path = tmp_path / "params.yaml"
    path.write_text(yaml.safe_dump(doc))
    for ns, extra in ((names.NAMESPACE, ()), ("/lab", ("-r", "__ns:=/lab"))):
        node = NodeProcess("coop_dynamics.node", tmp_path, "--params-file", str(path), *extra)
        try:
            node.wait_for("ready:")
            client = ros_client.create_client(GetParameters, f"{ns}/{names.DYNAMICS_NODE}/get_parameters")
            assert client.wait_for_service(timeout_sec=20), ns
            response = call(client, GetParameters.Request(names=["max_pending", "stream_timeout"]), timeout=20.0,
                            server=node)
            values = [v.integer_value or v.double_value for v in response.values]
            assert values == [7, 30.0], (ns, values)
            ros_client.destroy_client(client)
        finally:
            node.stop()
