"""Problems and physics declare themselves: the ``problem:`` union, the defaults and the set-ups
are assembled from the problems' config modules (starsph.problems.CONFIG_MODULES)."""
import importlib

import pytest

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


TOY_RUN = r"""
import json, math, sys
sys.path.insert(0, sys.argv[1])
import starsph.physics_registry as registry
registry.DECLARATION_MODULES += ("toy_decay",)         # the one registration line
import numpy as np
from starsph.config import RunConfig, config_from_text, default_config, dump_commented_yaml
from starsph.driver import run
from starsph.io.snapshot import load_snapshot
from starsph.io.evfile import read_ev

out = {"sections": list(RunConfig.model_fields)[-2:], "runs": []}
cfg = default_config("uniform_box")
out["yaml_has_toy"] = "\ntoy:\n" in dump_commented_yaml(cfg)
for C in (0.1, 0.05):
    cfg = config_from_text("problem: {type: uniform_box, resolution: 8}\n"
                           "time: {t_end: 0.1, dt_output: 0.1}\noutput: {progress: false}\n"
                           "toy: {enabled: true, tau: 0.1, C: %r}\n" % C)
    where = sys.argv[2] + "/C%r" % C
    run(cfg, where, progress=False)
    snap = load_snapshot(where + "/run_00001.h5")
    ev = read_ev(where + "/run01.ev")
    out["runs"].append({
        "C": C, "tracer": float(np.max(np.abs(np.asarray(snap["tracer"]) - math.exp(-1.0)))),
        "column": list(ev)[-1], "dt": float(np.asarray(ev["dt"])[0])})
print(json.dumps(out))
"""


def test_a_new_physics_is_its_module_plus_one_registration_line(tmp_path):
    """A toy physics (tests/data/toy_decay.py: dc/dt = -c/tau) declared in its own module and
    registered by one line gets its config section (last, in the commented YAML), its fields
    in the snapshot, its stage, evolved pair and constraint (the first step is C tau, below
    the Courant step of the static box), and its .ev column.  Its tracer follows
    exp(-t/tau) to second order in dt, as the kick-drift-kick leapfrog should: halving C
    divides the error at t = tau by 4 (measured 3.99; 3.5 to 4.5 allowed for the O(dt^3)
    terms at these steps)."""
    import json
    import pathlib
    import subprocess
    import sys

    data = str(pathlib.Path(__file__).parent / "data")
    done = subprocess.run([sys.executable, "-c", TOY_RUN, data, str(tmp_path)],
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr[-3000:]
    res = json.loads(done.stdout.strip().splitlines()[-1])
    assert res["sections"] == ["radiation", "toy"] and res["yaml_has_toy"]
    for r in res["runs"]:
        assert r["column"] == "tracermass"
        assert r["dt"] == pytest.approx(r["C"] * 0.1, rel=1e-9)     # .ev rows keep 10 digits
    ratio = res["runs"][0]["tracer"] / res["runs"][1]["tracer"]
    assert 3.5 < ratio < 4.5, (res, ratio)


def test_declarations_load_in_any_order_and_the_field_registry_loads_no_solver():
    """A problem's or a physics' config module can be imported before the schema, and the
    field registry (what snapshot readers use) is assembled without importing PETSc."""
    import subprocess
    import sys

    code = ("import sys\n"
            "import starsph.fields as f\n"
            "names = [x.name for x in f.PARTICLE_FIELDS]\n"
            "assert 'xi' in names and 'petsc4py' not in sys.modules, names\n"
            "import starsph.problems.cloud_config, starsph.radiation.config\n"
            "from starsph.config import RunConfig, default_config\n"
            "assert list(RunConfig.model_fields)[-1] == 'radiation'\n"
            "default_config('cloud')\n")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=120)
    assert done.returncode == 0, done.stderr[-3000:]


def test_sinks_come_from_their_declaration():
    """Sinks are a registered declaration (the first, so their section stays right after
    gravity, before radiation's): the ``sinks:`` section is the model beside them, not one of
    the sections every run has; phys.sinks holds their code-unit parameters (None without
    sinks), with r_acc the configured 60 au in the cloud's parsec unit and r_crit = 2 r_acc
    (the default); a run with sinks gets their stage just before the timestep and their
    timestep constraint between Courant/force and dt_max, one without gets neither.  Sinks
    bring no particle field, so "sinks" is no particle feature."""
    import astropy.units as u

    from starsph.integrate import Simulation
    from starsph.physics import Physics
    from starsph.physics_registry import DECLARATION_MODULES, declarations
    from starsph.problems import problem_module
    from starsph.sinks.config import SinkParams, SinksConfig

    assert DECLARATION_MODULES.index("starsph.sinks.declaration") == 0
    assert [d.name for d in declarations()][:2] == ["sinks", "radiation"]
    sections = list(schema.RunConfig.model_fields)
    assert sections[sections.index("gravity") + 1:] == ["sinks", "radiation"]
    assert "sinks" not in schema._RunSections.model_fields
    assert schema.RunConfig.model_fields["sinks"].annotation is SinksConfig
    import starsph.fields as fields
    assert not declarations()[0].fields and "sinks" not in fields.FEATURES   # no particle field

    cfg = schema.default_config("cloud")
    phys = Physics.from_config(cfg)
    assert isinstance(phys.sinks, SinkParams)
    assert phys.sinks.r_acc == pytest.approx((60 * u.au).to_value(u.pc), rel=1e-12)
    assert phys.sinks.r_crit == 2.0 * phys.sinks.r_acc
    assert Physics.from_config(schema.default_config("sod")).sinks is None

    cfg.problem.n = 500
    cfg.problem.turbulence = None
    sim = Simulation(problem_module("cloud").initial_conditions(cfg, phys), phys)
    names = [s.name for s in sim.stages.list]
    assert names[-2:] == ["sinks", "timestep"] and sim.stages["sinks"] is sim.sinks
    assert [c.name for c in sim.timestep.constraints] == ["Courant/force", "sink", "dt_max"]
    assert sim.declared[0] is sim.sinks and sim.state.sinks.n == 0

    cfg.sinks.enabled = False
    phys = Physics.from_config(cfg)
    sim = Simulation(problem_module("cloud").initial_conditions(cfg, phys), phys)
    assert sim.sinks is None and "sinks" not in sim.stages
    assert [c.name for c in sim.timestep.constraints] == ["Courant/force", "dt_max"]


def test_a_run_without_sinks_refuses_a_state_with_sinks():
    """The sinks' ``check_off``: a state that carries sinks under sinks.enabled: false stops
    with the message naming the key."""
    from starsph.integrate import Simulation, SimulationError
    from starsph.physics import Physics
    from starsph.problems import problem_module

    cfg = schema.default_config("cloud")
    cfg.problem.n = 500
    cfg.problem.turbulence = None
    cfg.sinks.enabled = False
    phys = Physics.from_config(cfg)
    state = problem_module("cloud").initial_conditions(cfg, phys)
    from starsph.sinks import SinkSet
    state.sinks = SinkSet()
    state.sinks.append([0.0, 0.0, 0.0], [0.0, 0.0, 0.0], 1e-3, 1e-3)
    with pytest.raises(SimulationError, match="sinks.enabled is false"):
        Simulation(state, phys)
