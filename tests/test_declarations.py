"""Problems and physics declare themselves: the ``problem:`` union, the defaults and the set-ups
are assembled from the problems' config modules (starsph.problems.CONFIG_MODULES)."""
import importlib

from starsph.config import schema
from starsph.problems import CONFIG_MODULES, problem_module, problem_specs


def test_the_problem_union_is_the_registry_in_its_order():
    """Every problem of the schema comes from one ProblemSpec of a config module beside its
    set-up, in CONFIG_MODULES order, with a set-up module that has initial conditions and a
    report; the discriminated union holds exactly these models."""
    specs = problem_specs()
    assert schema.PROBLEMS == tuple(specs)
    assert len(set(schema.PROBLEMS)) == len(schema.PROBLEMS)
    order = [spec.model.__module__.rsplit(".", 1)[1] for spec in specs.values()]
    assert order == sorted(order, key=CONFIG_MODULES.index)
    assert set(schema.Problem.__args__) == {spec.model for spec in specs.values()}
    for name, spec in specs.items():
        assert importlib.util.find_spec(f"starsph.problems.{spec.module}") is not None
        assert schema.PROBLEM_DEFAULTS[name] is spec.defaults
        for setup in spec.setups:
            assert schema.SETUPS[setup][0] == name
    module = problem_module("sedov")
    assert callable(module.initial_conditions) and callable(module.report)
