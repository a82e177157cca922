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
    """Sinks are a registered declaration (the first after MHD's and gravity's, so their section
    stays right after gravity, before radiation's): the ``sinks:`` section is the model beside them, not one of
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

    assert DECLARATION_MODULES.index("starsph.sinks.declaration") == 2
    assert [d.name for d in declarations()][:4] == ["mhd", "gravity", "sinks", "radiation"]
    sections = list(schema.RunConfig.model_fields)
    assert sections[sections.index("gravity") + 1:] == ["sinks", "radiation"]
    assert "sinks" not in schema._RunSections.model_fields
    assert schema.RunConfig.model_fields["sinks"].annotation is SinksConfig
    import starsph.fields as fields
    assert not declarations()[2].fields and "sinks" not in fields.FEATURES   # no particle field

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
    assert sim.declared == [sim.mhd, sim.sinks] and sim.state.sinks.n == 0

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


#: The /particles layout (registry order) of snapshots written before MHD declared itself:
#: the core fields, then the mhd feature's, then radiation's.
LAYOUT = ["iorig", "itype", "xyz", "vxyz", "m", "h", "u", "alpha", "axyz", "dudt", "rho",
          "omega", "pressure", "cs", "divv", "curlvxyz", "poten", "zeta", "temperature", "ibin",
          "tick0", "tick1", "dt", "Bevol", "psi", "dBevoldt", "dpsidt", "Bxyz", "divB",
          "curlBxyz", "xi", "radiation_temperature", "kappa", "lambda"]


def _orszag_tang(**changes):
    from starsph.integrate import Simulation
    from starsph.physics import Physics
    from starsph.problems import problem_module

    cfg = schema.default_config("orszag_tang")
    cfg.problem.resolution = 16
    for key, value in changes.items():
        section, name = key.split(".")
        setattr(getattr(cfg, section), name, value)
    cfg = schema.RunConfig.model_validate(cfg.model_dump())
    phys = Physics.from_config(cfg)
    return Simulation(problem_module("orszag_tang").initial_conditions(cfg, phys), phys)


def test_mhd_comes_from_its_declaration():
    """MHD is the first registered declaration, with its section anchored after output: (so
    the YAML keeps output, mhd, gravity, sinks, radiation); its seven fields sit in the
    registry where the snapshots have always had them; phys.mhd holds its code-unit
    parameters (the slots of the force loop's parameter array); an MHD run gets B after the
    EOS, the Borve net force after the forces (and the external field's induction term before
    it when there is one), the pairs B/rho and psi/c_h after v and u, and its four .ev columns
    where every run has them, with etot summed in column order: ekin + etherm + emag + epsi +
    epot, bit for bit."""
    import numpy as np

    import starsph.fields as fields
    from starsph.driver import EV_COLUMNS, ev_columns
    from starsph.forces.force_loop import MHD_OVERCLEAN, MHD_SIGMA
    from starsph.mhd import MHDConfig, MHDParams
    from starsph.physics_registry import DECLARATION_MODULES, declarations

    assert DECLARATION_MODULES[0] == "starsph.mhd.declaration"
    assert declarations()[0].name == "mhd"
    sections = list(schema.RunConfig.model_fields)
    assert sections[sections.index("output"):] == ["output", "mhd", "gravity", "sinks",
                                                    "radiation"]
    assert "mhd" not in schema._RunSections.model_fields
    assert schema.RunConfig.model_fields["mhd"].annotation is MHDConfig
    assert [f.name for f in fields.PARTICLE_FIELDS] == LAYOUT
    assert {f.feature for f in declarations()[0].fields} == {"mhd"}

    sim = _orszag_tang()
    phys = sim.phys
    assert isinstance(phys.mhd, MHDParams) and sim.state.header["mhd"] is True
    assert phys.mhd.par[MHD_SIGMA] == 1.0 and phys.mhd.par[MHD_OVERCLEAN] == 1.0
    names = [s.name for s in sim.stages.list]
    assert names == ["order", "density", "eos", "field", "switch", "gravity", "forces",
                     "borve_momentum", "timestep"]
    assert [(q.var, q.rate) for q in sim.evolved.pairs] == [
        ("vxyz", "axyz"), ("u", "dudt"), ("Bevol", "dBevoldt"), ("psi", "dpsidt")]
    assert ev_columns(phys) == EV_COLUMNS and {"emag", "epsi", "hdivbbmax",
                                               "hdivbbave"} <= set(EV_COLUMNS)
    sim.initialise()
    glob = sim.globals()
    assert glob["emag"] > 0 and glob["hdivbbave"] > 0
    assert glob["etot"] == (glob["ekin"] + glob["etherm"] + glob["emag"] + glob["epsi"]
                            + glob["epot"])

    sim = _orszag_tang(**{"mhd.external_field": {"direction": (0, 0, 1), "strength": 0.1}})
    names = [s.name for s in sim.stages.list]
    assert names[names.index("forces"):] == ["forces", "external_field", "borve_momentum",
                                             "timestep"]
    assert np.array_equal(sim.mhd.B_ext[:, 0], [0.0, 0.0, 0.1])


def test_a_run_without_mhd_carries_none_of_it():
    """With mhd.enabled false (the cloud at mu = infinity) phys.mhd is None, the particles
    have no field of the mhd feature, no MHD stage runs, only v is evolved (u follows rho), and
    the .ev row still has MHD's columns, as zeros; a state with magnetic arrays is refused,
    naming the key; the header says mhd False and has none of MHD's entries."""
    from starsph.integrate import Simulation, SimulationError
    from starsph.physics import Physics
    from starsph.problems import problem_module

    cfg = schema.default_config("cloud")
    cfg.problem.n = 500
    cfg.problem.turbulence = None
    cfg.problem.mass_to_flux = None
    cfg.mhd.enabled = False
    phys = Physics.from_config(cfg)
    assert phys.mhd is None
    assert phys.header()["mhd"] is False and "alphaB" not in phys.header()
    state = problem_module("cloud").initial_conditions(cfg, phys)
    sim = Simulation(state, phys)
    p = sim.state.particles
    assert "mhd" not in p.features and not hasattr(p, "Bevol") and not hasattr(p, "Bxyz")
    assert sim.mhd is None and sim.declared == [sim.sinks]
    names = [s.name for s in sim.stages.list]
    assert not {"field", "external_field", "borve_momentum", "borve_work"} & set(names)
    assert [(q.var, q.rate) for q in sim.evolved.pairs] == [("vxyz", "axyz")]
    sim.initialise()
    glob = sim.globals()
    assert [glob[c] for c in ("emag", "epsi", "hdivbbmax", "hdivbbave")] == [0.0] * 4

    state = problem_module("cloud").initial_conditions(cfg, phys)
    state.particles.add_feature("mhd")
    with pytest.raises(SimulationError, match="mhd.enabled: true"):
        Simulation(state, phys)


def test_gravity_comes_from_its_declaration():
    """Self-gravity is the registered declaration after MHD's, its section anchored after
    output: (after mhd:, before sinks:); its two fields sit in the registry where the
    snapshots have always had them (after curl v); phys.gravity holds its code-unit
    parameters (theta), and its tree gravity takes the ``gravity`` slot of the stage list.
    A run without gravity (Orszag-Tang) has phys.gravity None, none of its fields, and in
    that slot only the core stage that zeroes the accelerations; its header says False."""
    import starsph.fields as fields
    from starsph.gravity.config import GravityConfig
    from starsph.gravity.params import GravityParams
    from starsph.gravity.stages import Gravity
    from starsph.integrate import Simulation
    from starsph.integrate.stages import NoGravity
    from starsph.physics import Physics
    from starsph.physics_registry import DECLARATION_MODULES, declarations

    assert DECLARATION_MODULES[1] == "starsph.gravity.declaration"
    assert declarations()[1].name == "gravity"
    sections = list(schema.RunConfig.model_fields)
    assert sections[sections.index("output"):] == ["output", "mhd", "gravity", "sinks",
                                                    "radiation"]
    assert "gravity" not in schema._RunSections.model_fields
    assert schema.RunConfig.model_fields["gravity"].annotation is GravityConfig
    names = [f.name for f in fields.PARTICLE_FIELDS]
    assert names[names.index("curlvxyz"):names.index("curlvxyz") + 4] == [
        "curlvxyz", "poten", "zeta", "temperature"]
    assert [f.name for f in declarations()[1].fields] == ["poten", "zeta"]
    assert {f.feature for f in declarations()[1].fields} == {"gravity"}

    cfg = schema.default_config("evrard")
    cfg.problem.n = 500
    cfg.gravity.theta = 0.7
    phys = Physics.from_config(cfg)
    assert phys.gravity == GravityParams(theta=0.7) and phys.header()["gravity"] is True
    sim = Simulation(problem_module("evrard").initial_conditions(cfg, phys), phys)
    assert "gravity" in sim.state.particles.features
    assert [type(s) for s in sim.stages.list if s.name == "gravity"] == [Gravity]

    sim = _orszag_tang()
    p = sim.state.particles
    assert sim.phys.gravity is None and sim.phys.header()["gravity"] is False
    assert "gravity" not in p.features and not hasattr(p, "poten") and not hasattr(p, "zeta")
    assert [type(s) for s in sim.stages.list if s.name == "gravity"] == [NoGravity]
    assert not any(type(s).__module__.startswith("starsph.gravity") for s in sim.stages.list)
