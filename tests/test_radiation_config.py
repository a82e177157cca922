"""The ``radiation:`` config section (starsph.radiation.config), the tabulated opacity and the
ideal gas of the radiation stage: defaults, messages for bad input that name the key, the table
against the power law it samples and against the linear-interpolation error bound, the
opacities through the config against the cgs formulae, and c_v against the gas law.

``radiation`` is a field of RunConfig (whose validation runs check_run); the tests read YAML
through ``config_from_text``, so the messages are the user's.  (They still patch in a subclass
that declares the field, which is now the same schema.)"""
import math

import astropy.constants as ac
import astropy.units as u
import numpy as np
import pytest
import yaml
from astropy.table import Table
from pydantic import Field

from starsph.config import schema
from starsph.config.yamlio import ConfigError, config_from_text, dump_commented_yaml
from starsph.radiation import solver
from starsph.radiation.config import (RadiationConfig, build_radiation, check_run,
                                      _petsc_names)
from starsph.eos import IdealGas
from starsph.kernels import kernel_info
from starsph.radiation.constants import radiation_constants
from starsph.radiation.opacity import (BellLinOpacity, OpacityRangeError, PowerLawOpacity,
                                       TableOpacity)
from starsph.units import CodeUnits

EXAMPLE = "tests/data/opacity_table_example.ecsv"
PC_MSUN = CodeUnits.from_quantities("1 pc", "1 Msun")
KAPPA_CGS_PER_CODE = PC_MSUN.udist ** 2 / PC_MSUN.umass


def example_kappa(rho, T):
    """The power laws tests/data/opacity_table_example.ecsv samples (its description)."""
    s = (rho / 1e-13) ** (1 / 3)
    return 0.3 * s * (T / 10) ** 1.5, 0.1 * s * (T / 10) ** 2


class RunWithRadiation(schema.RunConfig):
    radiation: RadiationConfig = Field(default_factory=RadiationConfig,
                                       description="Radiation: flux-limited diffusion")


@pytest.fixture
def load(monkeypatch):
    """``load(radiation_dict, **sections)``: validate YAML through config_from_text."""
    monkeypatch.setattr(schema, "RunConfig", RunWithRadiation)

    def _load(radiation, **sections):
        data = {"problem": {"type": "sod"}, "radiation": radiation, **sections}
        return config_from_text(yaml.safe_dump(data))
    return _load


def write_table(path, rho, T, kP, kR, units=("g / cm3", "K", "cm2 / g", "cm2 / g")):
    Table([rho, T, kP, kR], names=("rho", "T", "kappa_P", "kappa_R"),
          units=units).write(path, format="ascii.ecsv", overwrite=True)
    return str(path)


def example_columns():
    t = Table.read(EXAMPLE, format="ascii.ecsv")
    return [np.array(t[c], np.float64) for c in ("rho", "T", "kappa_P", "kappa_R")]


# -- defaults ------------------------------------------------------------------------------------

def test_defaults_validate_and_build():
    """The default section validates, is off, and builds Bell & Lin, CG/ICC with a GMRES
    retry (the preconditioner kept over the Picard iterations), and the Picard settings
    of ImplicitFLD."""
    cfg = RadiationConfig()
    assert not cfg.enabled and cfg.opacity.type == "bell_lin"
    setup = build_radiation(cfg, PC_MSUN, schema.EosConfig())
    assert isinstance(setup.opacity, BellLinOpacity)
    assert setup.solver == solver.KrylovSettings("cg", "icc", 1e-8, 1e-50, 500, reuse_pc=True)
    assert setup.fallback_solver.ksp_type == "gmres"
    nl = setup.nonlinear
    assert (nl.rtol, nl.max_iterations, nl.forcing) == (1e-8, 50, 1e-2)
    fld = setup.implicit_fld(kernel_info("cubic"))
    assert (fld.tol, fld.max_iterations, fld.forcing) == (1e-8, 50, 1e-2)
    assert setup.boundary.type == "none" and setup.initial_temperature is None


def test_every_field_is_described_and_the_commented_yaml_reads_back(load):
    def walk(model):
        for name, field in model.model_fields.items():
            assert field.description, f"{model.__name__}.{name} has no description"
            for arg in [field.annotation, *getattr(field.annotation, "__args__", ())]:
                if isinstance(arg, type) and issubclass(arg, schema.BaseModel):
                    walk(arg)
    walk(RadiationConfig)
    from starsph.radiation import config as rc
    for model in (rc.ConstantOpacityConfig, rc.PowerLawOpacityConfig, rc.TableOpacityConfig):
        walk(model)
    cfg = load({"enabled": True, "opacity": {"type": "table", "file": EXAMPLE},
                "boundary": {"type": "radius", "radius": "0.05 pc"}},
               eos={"gamma": 1.4})
    text = dump_commented_yaml(cfg)
    assert "# Which particles are held at the ambient radiation temperature" in text
    assert config_from_text(text) == cfg


def test_solver_names_are_petsc4py_names():
    from petsc4py import PETSc
    assert set(solver.KSP_TYPES) <= set(_petsc_names(PETSc.KSP.Type))
    assert set(solver.PC_TYPES) <= set(_petsc_names(PETSc.PC.Type))


# -- bad input names the key ---------------------------------------------------------------------

BAD = [
    ({"opacity": {"type": "constant", "kappa": "-1 cm2/g"}}, "radiation.opacity.kappa: ", "> 0"),
    ({"opacity": {"type": "constant", "kappa": "1 cm"}}, "radiation.opacity.kappa: ",
     "not a length"),
    ({"opacity": {"type": "power_law", "b": 2}}, "radiation.opacity.kappa0: ", "missing"),
    ({"opacity": {"type": "kramers"}}, "radiation.opacity.type 'kramers'", "bell_lin"),
    ({"opacity": {"kappa": 1.0}}, "radiation.opacity.type is missing", "constant"),
    ({"solver": {"ksp_type": "cgg"}}, "radiation.solver.ksp_type 'cgg' is not a PETSc KSP",
     "did you mean cg"),
    ({"solver": {"ksp_type": "tfqmr"}}, "radiation.solver.ksp_type 'tfqmr' is a PETSc KSP type",
     "cg, gmres"),
    ({"solver": {"pc_type": "multigrid"}}, "radiation.solver.pc_type 'multigrid' is not a PETSc PC",
     "gamg, jacobi"),
    ({"solver": {"rtol": 2.0}}, "radiation.solver.rtol: ", "less than 1"),
    ({"nonlinear": {"max_iterations": 0}}, "radiation.nonlinear.max_iterations: ",
     "greater than 0"),
    ({"boundary": {"type": "radius"}}, "radiation.boundary.radius is required", "0.05 pc"),
    ({"boundary": {"radius": "1 pc"}}, "radiation.boundary.radius is only used", "remove it"),
    ({"explicit": {"safety": 0.2}}, "radiation.explicit is used only with radiation.mode "
     "explicit", "set the mode"),
    ({"mode": "explicit", "explicit": {"max_substeps": 0}}, "radiation.explicit.max_substeps: ",
     "greater than or equal to 1"),
    ({"radiation_force": "sometimes"}, "radiation.radiation_force: ", "must be true"),
    ({"radiation_force": 1}, "radiation.radiation_force: ", "or false"),
    ({"opacity": {"type": "table", "file": "no/such/table.ecsv"}},
     "radiation.opacity.file: no such file 'no/such/table.ecsv'", "ECSV"),
]


@pytest.mark.parametrize("radiation, key, fix", BAD)
def test_bad_input_names_the_key(load, radiation, key, fix):
    with pytest.raises(ConfigError) as err:
        load({"enabled": True, **radiation})
    assert key in str(err.value) and fix in str(err.value)


def test_options_while_disabled_are_refused(load):
    with pytest.raises(ConfigError, match="radiation.solver.pc_type differs from its default "
                                          "but radiation.enabled is false"):
        load({"solver": {"pc_type": "gamg"}})
    assert not load({"solver": {"pc_type": "icc"}}).radiation.enabled   # the default: fine


def test_the_run_checks_name_the_other_sections(load):
    """RunConfig runs check_run itself, so the user sees the message on loading."""
    with pytest.raises(ConfigError, match="radiation.boundary.type medium needs a problem with "
                                          "a medium"):
        load({"enabled": True, "boundary": {"type": "medium"}}, eos={"gamma": 1.4})
    with pytest.raises(ConfigError, match="radiation.enabled needs eos.type adiabatic"):
        load({"enabled": True}, eos={"type": "isothermal", "gamma": 1.0, "cs": 1.0})
    cfg = load({"enabled": True}, eos={"gamma": 1.4})
    cfg.radiation.boundary.type = "medium"              # assignment skips the run's check
    with pytest.raises(ValueError, match="radiation.boundary.type medium needs a problem with a "
                                         "medium"):
        check_run(cfg)
    with pytest.raises(ValueError, match="eos.type adiabatic"):
        build_radiation(cfg.radiation, PC_MSUN, schema.EosConfig(type="isothermal", gamma=1.0,
                                                                 cs=1.0))


def _edited(tmp_path, edit):
    cols = example_columns()
    cols = edit(cols)
    return write_table(tmp_path / "t.ecsv", *cols)


TABLE_FAULTS = [
    ("a hole", lambda c: [np.delete(x, 10) for x in c], "data row 11", "T = 316.228 K is missing"),
    ("the last row missing", lambda c: [x[:-1] for x in c], "data row 48", "only 6 of the 7"),
    ("a NaN", lambda c: c[:3] + [np.where(np.arange(49) == 20, np.nan, c[3])], "data row 21",
     "kappa_R is nan ("),
    ("a zero", lambda c: c[:2] + [np.where(np.arange(49) == 5, 0.0, c[2])] + c[3:], "data row 6",
     "kappa_P is 0 ("),
    ("a non-monotone T axis", lambda c: [np.concatenate([x[:2][::-1], x[2:]]) if i == 1 else x
                                        for i, x in enumerate(c)], "data row 2",
     "temperature axis is not increasing"),
    ("a non-monotone rho axis",
     lambda c: [np.concatenate([x[7:14], x[:7], x[14:]]) for x in c], "data row 8",
     "density axis is not increasing"),
    ("a temperature that differs", lambda c: [x * (1.0 + 0.1 * (np.arange(49) == 30)) if i == 1
                                              else x for i, x in enumerate(c)], "data row 31",
     "the table has a hole"),
]


@pytest.mark.parametrize("what, edit, row, detail", TABLE_FAULTS, ids=[f[0] for f in TABLE_FAULTS])
def test_a_faulty_table_names_the_file_key_and_the_row(load, tmp_path, what, edit, row, detail):
    path = _edited(tmp_path, edit)
    with pytest.raises(ConfigError) as err:
        load({"enabled": True, "opacity": {"type": "table", "file": path}})
    msg = str(err.value)
    assert f"radiation.opacity.file '{path}', {row}: " in msg and detail in msg, msg


def test_a_table_without_units_or_columns_is_refused(tmp_path):
    cols = example_columns()
    bare = write_table(tmp_path / "bare.ecsv", *cols, units=(None, "K", "cm2 / g", "cm2 / g"))
    with pytest.raises(ValueError, match="radiation.opacity.file .*column rho has no unit"):
        TableOpacity.from_file(bare)
    wrong = write_table(tmp_path / "wrong.ecsv", *cols, units=("g / cm3", "K", "cm2", "cm2 / g"))
    with pytest.raises(ValueError, match="column kappa_P is in cm2, which does not convert"):
        TableOpacity.from_file(wrong)
    Table(cols[:3], names=("rho", "T", "kappa_P")).write(tmp_path / "three.ecsv")
    with pytest.raises(ValueError, match="lacks the column.s. kappa_R"):
        TableOpacity.from_file(tmp_path / "three.ecsv")


# -- the table against what it samples -----------------------------------------------------------

def test_table_reproduces_the_power_law_it_samples():
    """Bilinear interpolation of log kappa in (log rho, log T) is exact for a power law: the
    nodes and points between them agree with the formula to round-off."""
    table = TableOpacity.from_file(EXAMPLE)
    rho, T = np.meshgrid(10.0 ** table.log_rho, 10.0 ** table.log_T, indexing="ij")
    kP, kR = example_kappa(rho, T)
    np.testing.assert_allclose(table.planck(rho, T), kP, rtol=1e-12)
    np.testing.assert_allclose(table.rosseland(rho, T), kR, rtol=1e-12)
    rng = np.random.default_rng(1)
    r, t = 10.0 ** rng.uniform(-20, -8, 500), 10.0 ** rng.uniform(1, 4, 500)
    kP, kR = example_kappa(r, t)
    np.testing.assert_allclose(table.planck(r, t), kP, rtol=1e-12)
    np.testing.assert_allclose(table.rosseland(r, t), kR, rtol=1e-12)


def test_table_interpolation_meets_the_linear_interpolation_bound():
    """log10 kappa = f(x) + g(y) with x = log10 rho, y = log10 T, f = x/2 + 0.3 sin x and
    g = -log10(1 + 10^(3 (y - y1))), sampled on a grid.  Bilinear interpolation of such a sum is
    linear interpolation of each term, so its error is at most h_x^2/8 max|f''| +
    h_y^2/8 max|g''| (the linear-interpolation bound), with |f''| <= 0.3 and
    |g''| = 9 ln10 s(1 - s) <= 9 ln10 / 4 (s the logistic function of 3 ln10 (y - y1))."""
    lx, ly = np.linspace(-18, -8, 11), np.linspace(1, 4, 13)          # h_x = 1, h_y = 0.25
    y1 = 2.5

    def logk(x, y):
        return 0.5 * x - np.log10(1 + 10.0 ** (3 * (y - y1))) + 0.3 * np.sin(x)

    X, Y = np.meshgrid(lx, ly, indexing="ij")
    k = 10.0 ** logk(X, Y)
    table = TableOpacity(10.0 ** X.ravel(), 10.0 ** Y.ravel(), k.ravel(), k.ravel())
    bound = 1.0 ** 2 / 8 * 0.3 + 0.25 ** 2 / 8 * 9 * math.log(10) / 4
    xm, ym = np.meshgrid(np.linspace(-18, -8, 101), np.linspace(1, 4, 121), indexing="ij")
    err = np.abs(np.log10(table.rosseland(10.0 ** xm, 10.0 ** ym)) - logk(xm, ym))
    assert err.max() <= bound
    assert err.max() >= 0.3 * bound                 # it is interpolating, not exact
    np.testing.assert_allclose(table.planck(10.0 ** X, 10.0 ** Y), k, rtol=1e-12)   # nodes


def test_outside_the_table_error_or_clamp():
    cols = example_columns()
    strict = TableOpacity(*cols)
    with pytest.raises(OpacityRangeError, match=r"1 point\(s\) lie outside .*T = 2e\+04 K.*"
                                                "radiation.opacity.outside: clamp"):
        strict.rosseland(np.array([1e-13, 1e-13]), np.array([100.0, 2e4]))
    clamp = TableOpacity(*cols, outside="clamp")
    _, edge = example_kappa(np.array([1e-20, 1e-8, 1e-13]), np.array([1e4, 10.0, 1e4]))
    np.testing.assert_allclose(clamp.rosseland(np.array([1e-24, 1.0, 1e-13]),
                                               np.array([1e6, 1.0, 3e4])), edge, rtol=1e-12)


# -- opacities through the config, in code units -------------------------------------------------

def build(load, opacity, **extra):
    cfg = load({"enabled": True, "opacity": opacity, **extra}, eos={"gamma": 1.4},
               units={"length": "1 pc", "mass": "1 Msun"})
    return build_radiation(cfg.radiation, cfg.units.code_units(), cfg.eos)


def test_bell_lin_through_the_config_equals_bell_lin_in_cgs(load):
    """The code-unit Bell & Lin opacity at code density equals BellLinOpacity() in cgs."""
    opacity = build(load, {"type": "bell_lin"}).opacity
    rho_cgs = 10.0 ** np.linspace(-18, -6, 13)[:, None]
    T = 10.0 ** np.linspace(1, 5, 41)[None, :]
    direct = BellLinOpacity().rosseland(rho_cgs, T)
    via = opacity.rosseland(rho_cgs / PC_MSUN.udens, T) * KAPPA_CGS_PER_CODE
    np.testing.assert_allclose(via, direct, rtol=1e-12)
    assert len(np.unique(BellLinOpacity().regime(rho_cgs, T))) == 8     # every regime tried


def test_constant_power_law_and_table_through_the_config(load):
    rho_cgs, T = np.array([1e-19, 1e-13, 1e-9]), np.array([12.0, 300.0, 2000.0])
    rho = rho_cgs / PC_MSUN.udens
    const = build(load, {"type": "constant", "kappa": "0.05 cm2/g"}).opacity
    np.testing.assert_allclose(const.planck(rho, T) * KAPPA_CGS_PER_CODE, 0.05, rtol=1e-12)
    law = build(load, {"type": "power_law", "kappa0": "0.1 cm2/g", "a": 1 / 3, "b": 2,
                       "rho_ref": "1e-13 g/cm3", "T_ref": "10 K"}).opacity
    assert isinstance(law, PowerLawOpacity)
    _, kR = example_kappa(rho_cgs, T)
    np.testing.assert_allclose(law.rosseland(rho, T) * KAPPA_CGS_PER_CODE, kR, rtol=1e-12)
    cgs_law = build(load, {"type": "power_law", "kappa0": "2e-4 cm2/g", "b": 2}).opacity
    np.testing.assert_allclose(cgs_law.rosseland(rho, T) * KAPPA_CGS_PER_CODE, 2e-4 * T ** 2,
                               rtol=1e-12)                    # Bell & Lin's ice-grain law
    table = build(load, {"type": "table", "file": EXAMPLE}).opacity
    kP, kR = example_kappa(rho_cgs, T)
    np.testing.assert_allclose(table.planck(rho, T) * KAPPA_CGS_PER_CODE, kP, rtol=1e-12)
    np.testing.assert_allclose(table.rosseland(rho, T) * KAPPA_CGS_PER_CODE, kR, rtol=1e-12)


# -- the ideal gas and the constants -------------------------------------------------------------

def test_c_v_matches_the_gas_law_and_u_round_trips():
    """P = (gamma - 1) rho u with u = c_v T equals rho k_B T / (mu m_H) (astropy constants), in
    cgs and in code units; T(u(T)) = T."""
    kB, mH = ac.k_B.cgs.value, ac.m_p.cgs.value
    for gamma, mu in ((5 / 3, 2.381), (1.4, 2.46), (1.1, 0.6)):
        gas = IdealGas(gamma, mu)
        rho, T = np.array([1e-20, 1e-13, 1e-3]), np.array([10.0, 1e3, 1e5])
        pressure, cs = np.empty(3), np.empty(3)
        gas.update(rho, gas.u_of_temperature(T), pressure, cs)
        np.testing.assert_allclose(pressure, rho * kB * T / (mu * mH), rtol=1e-12)
        np.testing.assert_allclose(gas.temperature_of_u(gas.u_of_temperature(T)), T, rtol=1e-14)
        code = IdealGas.in_units(gamma, mu, PC_MSUN)
        u_code = code.u_of_temperature(T)
        np.testing.assert_allclose(u_code * PC_MSUN.uergg, gas.u_of_temperature(T), rtol=1e-12)
        np.testing.assert_allclose(code.u_of_temperature(code.temperature_of_u(u_code)),
                                   u_code, rtol=1e-14)
    with pytest.raises(ValueError, match="eos.gamma must be > 1"):
        IdealGas(1.0, 2.381)


def test_radiation_constants_in_code_units():
    """a T^4 and c in code units convert back to 4 sigma/c T^4 and c (astropy)."""
    a, c = radiation_constants(PC_MSUN)
    T = 30.0 * u.K
    E_cgs = (4 * ac.sigma_sb / ac.c * T ** 4).to_value(u.erg / u.cm ** 3)
    assert a * T.value ** 4 * PC_MSUN.udens * PC_MSUN.uergg == pytest.approx(E_cgs, rel=1e-12)
    assert c * PC_MSUN.uvel == pytest.approx(ac.c.cgs.value, rel=1e-12)


def test_setup_initial_field_boundary_and_the_implicit_update(load):
    from starsph.kernels import kernel_info
    setup = build(load, {"type": "constant", "kappa": "1 cm2/g"},
                  boundary={"type": "radius", "radius": "0.05 pc", "temperature": "20 K"},
                  initial={"temperature": "15 K"})
    assert setup.boundary.radius == pytest.approx(0.05)             # code length is 1 pc
    assert setup.boundary_energy_density == pytest.approx(setup.a_rad * 20.0 ** 4, rel=1e-14)
    rho = np.array([1.0, 2.0])
    np.testing.assert_allclose(setup.initial_xi(rho, setup.gas.u_of_temperature([10.0, 50.0])),
                               setup.a_rad * 15.0 ** 4 / rho, rtol=1e-14)
    gas_T = build(load, {"type": "constant", "kappa": "1 cm2/g"})
    np.testing.assert_allclose(gas_T.initial_xi(rho, gas_T.gas.u_of_temperature([10.0, 50.0])),
                               gas_T.a_rad * np.array([10.0, 50.0]) ** 4 / rho, rtol=1e-12)
    fld = setup.implicit_fld(kernel_info("cubic"))
    assert (fld.c_v, fld.tol, fld.solver) == (setup.gas.c_v, 1e-8, setup.solver)
    retry = setup.implicit_fld(kernel_info("cubic"), setup.fallback_solver)
    assert retry.solver.ksp_type == "gmres"
