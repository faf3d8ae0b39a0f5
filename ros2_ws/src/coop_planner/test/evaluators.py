"""Helpers of the compiled evaluators' tests (test_compiled.py,
test_compiled_spatial.py): a scenario's problem both ways, and the object
paths of the search's initial shapes."""
import pathlib

import numpy as np

from coop_dynamics.closure import scenario_branches
from coop_dynamics.loading import load_config
from coop_planner.planner import PLANNING_RULE, PlanRequest
from coop_planner.problem import ClosedChainProblem

CONFIG = load_config(pathlib.Path(__file__).resolve().parents[4] / "config")


def problems(planner, name: str):
    """The scenario's problem evaluated by the compiled function and
    numerically, and its settings."""
    s = planner.settings(PlanRequest(scenario=name))
    chain = planner.chain(s.scenario.system)
    args = (chain, s.start, s.goal, scenario_branches(chain, s.scenario), PLANNING_RULE)
    return (ClosedChainProblem(*args, compiled=planner.compiled(s.scenario.system)),
            ClosedChainProblem(*args), s)


def initial_paths(planner, settings, problem, count: int = 8):
    """Object paths of the search's initial shapes (the straight path, each
    arm's joint interpolation, seeded random perturbations), the first
    ``count`` of each start timing (``search.START_TIMINGS``): (lambda, c,
    c', c'') on its grid."""
    from coop_planner.search import START_TIMINGS
    search = planner._search(settings)
    for timing in START_TIMINGS:
        search.o.start_timings = (timing,)
        for x in search.candidates()[:count]:
            y = np.vstack([problem.start, search.knots_of(x), problem.goal])
            yield (search.lam, *(B @ y for B in search.basis))


def values_checked(planner, name: str, fields, rtol: float = 1e-9) -> int:
    """On the scenario's initial shapes: every field of the compiled
    samples equals the numeric path's (rtol of its largest entry, at least
    1), and a shape the numeric path rejects the compiled path rejects with
    the same kind. Returns how many shapes were compared."""
    import pytest
    from coop_planner.problem import ShapeError
    fast, ref, s = problems(planner, name)
    assert fast.compiled is not None
    checked = 0
    for lam, c, cp, cpp in initial_paths(planner, s, ref):
        try:
            want = ref.samples(lam, c, cp, cpp, dynamic=True, internal=True)
        except ShapeError as e:
            with pytest.raises(ShapeError) as got:
                fast.samples(lam, c, cp, cpp, dynamic=True, internal=True)
            assert got.value.kind == e.kind
            continue
        got = fast.samples(lam, c, cp, cpp, dynamic=True, internal=True)
        for field in fields:
            a, b = getattr(got, field), getattr(want, field)
            if b is None:
                assert a is None, (name, field)
                continue
            assert np.abs(a - b).max() <= rtol * max(1.0, np.abs(b).max()), (name, field)
        checked += 1
    return checked
