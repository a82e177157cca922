"""Barotropic EOS (starsph.eos.barotropic) against Phantom's ieos = 8 formulas, the
Bate, Bonnell & Bromm (2003) two-piece form, and analytic properties of P(rho)."""
import math

import astropy.constants as ac
import astropy.units as u
import numpy as np
import pytest

from starsph.eos.barotropic import (PIECEWISE, PRESETS, SMOOTH_SQRT, SMOOTH_SUM,
                                    BarotropicTable, barotropic_internal_energy, barotropic_pass,
                                    barotropic_preset)
from starsph.units import CodeUnits

# the BBB03 / Price & Bate cloud's natural units (Phantom's setup_cluster: 0.1 pc, 1 Msun)
UNITS = CodeUnits.from_quantities("0.1 pc", "1 Msun")
K_B = ac.k_B.cgs.value
M_H = ac.m_p.cgs.value


def cs_iso_cgs(T, mu):
    """Isothermal sound speed sqrt(k_B T / (mu m_H)) straight from astropy's constants."""
    return math.sqrt(K_B * T / (mu * M_H))


def cgs_eval(table, rho_cgs):
    """P [dyn cm^-2] and c_s [cm s^-1] at densities in g cm^-3."""
    p, c = table.evaluate(np.asarray(rho_cgs) / table.units.udens)
    return p * table.units.udens * table.units.uergg, c * table.units.uvel


# ------------------------------------------------------------------------------------------
# Phantom ieos = 8
# ------------------------------------------------------------------------------------------
PHANTOM_BREAKS = (1e-14, 1e-10, 1e-3, 1e-1)        # rhocrit1..4 [g/cm^3], eos_barotropic.f90
PHANTOM_GAMMAS = (1.4, 1.1, 5.0 / 3.0, 1.1)        # gamma1..4


def phantom_ponrho(rho, cs2):
    """P/rho of Phantom's get_eos_barotropic (no warm medium), written as Phantom chains it:
    fac2 = polyk (r2/r1)^(g1-1), fac3 = fac2 (r3/r2)^(g2-1), fac4 = fac3 (r4/r3)^(g3-1)."""
    r1, r2, r3, r4 = PHANTOM_BREAKS
    g1, g2, g3, g4 = PHANTOM_GAMMAS
    fac2 = cs2 * (r2 / r1) ** (g1 - 1)
    fac3 = fac2 * (r3 / r2) ** (g2 - 1)
    fac4 = fac3 * (r4 / r3) ** (g3 - 1)
    if rho < r1:
        return cs2, 1.0
    if rho < r2:
        return cs2 * (rho / r1) ** (g1 - 1), g1
    if rho < r3:
        return fac2 * (rho / r2) ** (g2 - 1), g2
    if rho < r4:
        return fac3 * (rho / r3) ** (g3 - 1), g3
    return fac4 * (rho / r4) ** (g4 - 1), g4


@pytest.fixture(scope="module")
def ieos8():
    return barotropic_preset("phantom_ieos8", UNITS)


def test_preset_numbers_are_phantoms(ieos8):
    d = ieos8.describe()
    assert d["rho_breaks_cgs"] == pytest.approx(PHANTOM_BREAKS, rel=1e-12)
    assert d["gammas"] == pytest.approx(PHANTOM_GAMMAS, rel=1e-15)
    assert ieos8.mu == 2.381                         # Phantom eos.f90 gmw default
    # c_s = sqrt(k_B T / (mu m_H)) at 10 K for mu = 2.381: 1.862e4 cm/s
    assert d["cs0_cgs"] == pytest.approx(cs_iso_cgs(10.0, 2.381), rel=1e-12)
    assert d["cs0_cgs"] == pytest.approx(1.862e4, rel=1e-3)


def test_matches_phantom_chain_formula(ieos8):
    """P/rho and c_s = sqrt(gamma_i P/rho) equal Phantom's formulas across all five pieces."""
    cs2 = ieos8.describe()["cs0_cgs"] ** 2
    rho = np.logspace(-20, 2, 401)
    p, c = cgs_eval(ieos8, rho)
    for r, pi, ci in zip(rho, p, c):
        ponrho, g = phantom_ponrho(r, cs2)
        assert pi / r == pytest.approx(ponrho, rel=1e-12)
        assert ci == pytest.approx(math.sqrt(g * ponrho), rel=1e-12)


@pytest.mark.parametrize("name", sorted(PRESETS))
def test_pressure_continuous_at_every_break(name):
    table = barotropic_preset(name, UNITS)
    for rb in table.rho_breaks[1:]:
        below = np.nextafter(rb, 0.0)
        p = table.pressure(np.array([below, rb]))
        assert abs(p[1] - p[0]) / p[1] < 1e-12, (name, rb * UNITS.udens)


@pytest.mark.parametrize("name", sorted(PRESETS))
def test_local_exponent_in_each_piece(name):
    """d ln P / d ln rho (centred finite difference) equals each piece's gamma mid-range."""
    table = barotropic_preset(name, UNITS)
    edges = list(table.rho_breaks[1:])
    mids = [edges[0] / 1e3]                                        # isothermal piece
    mids += [math.sqrt(a * b) for a, b in zip(edges[:-1], edges[1:])]
    mids += [edges[-1] * 1e3]                                      # open top piece
    want = [1.0] + list(PRESETS[name]["gammas"])
    eps = 1e-6
    for rho, g in zip(mids, want):
        p = table.pressure(np.array([rho * (1 - eps), rho * (1 + eps)]))
        slope = math.log(p[1] / p[0]) / math.log((1 + eps) / (1 - eps))
        assert slope == pytest.approx(g, abs=1e-7), (name, rho * UNITS.udens)


@pytest.mark.parametrize("name", sorted(PRESETS))
def test_sound_speed_is_dP_drho(name):
    """c_s^2 = dP/drho (numerical derivative) inside every piece, and c_s jumps by
    sqrt(gamma_i / gamma_{i-1}) at a break (a density on the break is in the upper piece)."""
    table = barotropic_preset(name, UNITS)
    gam = table.gammas
    for i, rb in enumerate(table.rho_breaks[1:], start=1):
        for rho in (rb * 1.7, rb / 1.7):
            h = rho * 1e-6
            p = table.pressure(np.array([rho - h, rho + h]))
            c = table.sound_speed(np.array([rho]))[0]
            assert c**2 == pytest.approx((p[1] - p[0]) / (2 * h), rel=1e-8)
        c = table.sound_speed(np.array([np.nextafter(rb, 0.0), rb]))
        assert c[1] / c[0] == pytest.approx(math.sqrt(gam[i] / gam[i - 1]), rel=1e-12)


def test_isothermal_regime_gives_configured_cs_and_10K():
    """Below the first break c_s = c_s0 = sqrt(k_B 10 K / mu m_H) and T = 10 K."""
    for name, mu in (("bate_bonnell_bromm_2003", 2.46), ("phantom_ieos8", 2.381),
                     ("price_bate_2008", 2.46)):
        table = barotropic_preset(name, UNITS)
        rho_cgs = np.array([1e-22, 1.226e-19, 0.5 * PRESETS[name]["rho_breaks_cgs"][0]])
        _, c = cgs_eval(table, rho_cgs)
        assert c == pytest.approx(cs_iso_cgs(10.0, mu), rel=1e-12)
        assert table.temperature(rho_cgs / UNITS.udens) == pytest.approx(10.0, rel=1e-12)
    # sqrt(k_B 10 K / (2.46 m_H)) = 1.832e4 cm/s
    # (Bate, Bonnell & Bromm 2003 quote 1.84e4 cm/s for their cloud)
    bbb = barotropic_preset("bate_bonnell_bromm_2003", UNITS)
    assert bbb.cs0 * UNITS.uvel == pytest.approx(1.832e4, rel=1e-3)
    assert bbb.cs0 * UNITS.uvel == pytest.approx(1.84e4, rel=1e-2)


def test_bbb03_temperature_above_break():
    """T = 10 K (rho / 1e-13)^(2/5): 63.1 K at 1e-11 g/cm^3 (the two-piece form of Bate,
    Bonnell & Bromm 2003, MNRAS 339, 577, section 2)."""
    bbb = barotropic_preset("bate_bonnell_bromm_2003", UNITS)
    rho = np.array([1e-11, 1e-9]) / UNITS.udens
    T = bbb.temperature(rho)
    assert T[0] == pytest.approx(63.0957, rel=1e-5)
    assert T[1] == pytest.approx(10.0 * 1e4**0.4, rel=1e-12)


def test_temperature_override_and_function():
    t20 = barotropic_preset("bate_bonnell_bromm_2003", UNITS, temperature="20 K")
    assert t20.cs0 * UNITS.uvel == pytest.approx(cs_iso_cgs(20.0, 2.46), rel=1e-12)
    p, _ = t20.evaluate(np.array([1.0]))
    assert t20.temperature(np.array([1.0]))[0] == pytest.approx(20.0)


def test_independent_of_code_units():
    """The same preset in two unit systems gives the same P(rho) in cgs."""
    other = CodeUnits.from_quantities("1 au", "0.01 Msun")
    rho = np.logspace(-21, 1, 57)
    pa, ca = cgs_eval(barotropic_preset("phantom_ieos8", UNITS), rho)
    pb, cb = cgs_eval(barotropic_preset("phantom_ieos8", other), rho)
    np.testing.assert_allclose(pa, pb, rtol=1e-12)
    np.testing.assert_allclose(ca, cb, rtol=1e-12)


def test_quantity_inputs_and_empty_density():
    table = BarotropicTable(0.2 * u.km / u.s, [1e-14 * u.g / u.cm**3, "1e-10 g/cm3"], [1.4, 1.1],
                            units=UNITS)
    assert table.cs0 * UNITS.uvel == pytest.approx(2e4, rel=1e-12)
    assert table.rho_breaks[1] * UNITS.udens == pytest.approx(1e-14, rel=1e-12)
    rho = np.array([0.0, -1.0, 1.0])
    p = np.empty(3)
    c = np.empty(3)
    barotropic_pass(rho, p, c, *table.arrays())
    assert p[0] == 0.0 and p[1] == 0.0 and c[0] == pytest.approx(table.cs0)


def test_smooth_forms_limits_and_sound_speed():
    """smooth_sum: P = cs^2 rho [1 + (rho/rc)^(g-1)]; smooth_sqrt: cs^2 rho sqrt(1 + x^(2(g-1))).
    Both are isothermal far below rho_c, have exponent gamma far above, and c_s^2 = dP/drho."""
    rc = 1e-13 / UNITS.udens
    cs0 = 0.2
    for form, fid in (("smooth_sum", SMOOTH_SUM), ("smooth_sqrt", SMOOTH_SQRT)):
        t = BarotropicTable(cs0, [rc], [5.0 / 3.0], form=form)
        assert t.form_id == fid
        x = np.array([1e-8, 1.0, 3.0, 1e8])
        p = t.pressure(x * rc)
        if form == "smooth_sum":
            want = cs0**2 * x * rc * (1 + x ** (2.0 / 3.0))
        else:
            want = cs0**2 * x * rc * np.sqrt(1 + x ** (4.0 / 3.0))
        np.testing.assert_allclose(p, want, rtol=1e-13)
        g = t.local_gamma(np.array([1e-9 * rc, 1e9 * rc]))
        assert g[0] == pytest.approx(1.0, abs=1e-5)
        assert g[1] == pytest.approx(5.0 / 3.0, abs=1e-5)
        for rho in (0.3 * rc, 2.0 * rc, 40 * rc):
            h = rho * 1e-6
            pp = t.pressure(np.array([rho - h, rho + h]))
            assert t.sound_speed(np.array([rho]))[0] ** 2 == pytest.approx(
                (pp[1] - pp[0]) / (2 * h), rel=1e-7)


# ------------------------------------------------------------------------------------------
# invalid tables
# ------------------------------------------------------------------------------------------
@pytest.mark.parametrize("kwargs, field", [
    (dict(cs0=0.2, rho_breaks=[1e-10, 1e-14], gammas=[1.4, 1.1]), "rho_breaks"),
    (dict(cs0=0.2, rho_breaks=[1e-14, 1e-14], gammas=[1.4, 1.1]), "rho_breaks"),
    (dict(cs0=0.2, rho_breaks=[-1e-14], gammas=[1.4]), "rho_breaks[0]"),
    (dict(cs0=0.2, rho_breaks=[float("nan")], gammas=[1.4]), "rho_breaks[0]"),
    (dict(cs0=0.2, rho_breaks=[1.0, float("inf")], gammas=[1.4, 1.1]), "rho_breaks[1]"),
    (dict(cs0=0.2, rho_breaks=[1e-14], gammas=[0.0]), "gammas[0]"),
    (dict(cs0=0.2, rho_breaks=[1e-14, 1.0], gammas=[1.4, -1.1]), "gammas[1]"),
    (dict(cs0=0.2, rho_breaks=[1e-14], gammas=[float("nan")]), "gammas[0]"),
    (dict(cs0=0.2, rho_breaks=[1e-14, 1e-10], gammas=[1.4]), "gammas"),
    (dict(cs0=0.2, rho_breaks=[], gammas=[]), "rho_breaks"),
    (dict(cs0=0.0, rho_breaks=[1e-14], gammas=[1.4]), "cs0"),
    (dict(cs0=float("inf"), rho_breaks=[1e-14], gammas=[1.4]), "cs0"),
    (dict(cs0=0.2, rho_breaks=[1e-14], gammas=[1.4], mu=-2.0), "mu"),
    (dict(cs0=0.2, rho_breaks=[1e-14], gammas=[1.4], form="cubic"), "form"),
    (dict(cs0=0.2, rho_breaks=[1.0, 2.0], gammas=[1.4, 1.1], form="smooth_sum"), "rho_breaks"),
    (dict(cs0="0.2 km/s", rho_breaks=[1e-14], gammas=[1.4]), "cs0"),       # units missing
    (dict(cs0=0.2, rho_breaks=["1e-14 km"], gammas=[1.4], units=UNITS), "rho_breaks[0]"),
])
def test_invalid_tables_name_the_field(kwargs, field):
    cs0 = kwargs.pop("cs0")
    rb = kwargs.pop("rho_breaks")
    ga = kwargs.pop("gammas")
    with pytest.raises(ValueError, match=field.replace("[", r"\[").replace("]", r"\]")):
        BarotropicTable(cs0, rb, ga, **kwargs)


def test_invalid_presets_and_temperatures():
    with pytest.raises(ValueError, match="preset"):
        barotropic_preset("bate_2009", UNITS)
    with pytest.raises(ValueError, match="temperature"):
        barotropic_preset("phantom_ieos8", UNITS, temperature=-5.0)
    with pytest.raises(ValueError, match="temperature"):
        barotropic_preset("phantom_ieos8", UNITS, temperature="3 km")
    with pytest.raises(ValueError, match="mu"):
        barotropic_preset("phantom_ieos8", UNITS, mu=0.0)
    with pytest.raises(ValueError, match="units"):
        BarotropicTable(0.2, [1.0], [1.4]).temperature(np.array([1.0]))


def test_form_constants_are_distinct():
    assert len({PIECEWISE, SMOOTH_SUM, SMOOTH_SQRT}) == 3


# ------------------------------------------------------------------------------------------
# warm medium (Phantom's rhocrit0 / polyk2 branch: a log-linear ramp in P/rho over a factor 2)
# ------------------------------------------------------------------------------------------
def test_warm_medium_is_in_pressure_equilibrium_with_the_cold_gas():
    """A 300 K medium below 1e-20 g/cm3 joined to 10 K gas from 2e-20 g/cm3 on: T is 300 K
    below, 10 K above, log-linear in rho between (so sqrt(300 x 10) K at sqrt(2) 1e-20); P
    is continuous, and a medium at 5e-21 has the pressure of 10 K gas 30 times denser."""
    t = BarotropicTable.from_temperature(10.0, [1e-14 / UNITS.udens], [1.4], mu=2.46,
                                         units=UNITS, warm=(300.0, 1e-20 / UNITS.udens))
    cs_w, rho_w, rho_cold = t.warm
    assert rho_cold * UNITS.udens == pytest.approx(2e-20, rel=1e-12)      # Phantom's factor 2
    code = lambda rho: np.array(rho) / UNITS.udens
    temps = t.temperature(code([1e-21, 9.99e-21, np.sqrt(2) * 1e-20, 2.001e-20, 1e-17]))
    assert temps == pytest.approx([300.0, 300.0, np.sqrt(3000.0), 10.0, 10.0], rel=1e-9)
    for edge in (1e-20, 2e-20):                    # P continuous at both ends of the ramp
        below, above = cgs_eval(t, [edge * (1 - 1e-12), edge])[0]
        assert above == pytest.approx(below, rel=1e-10)
    p_medium, p_cloud = cgs_eval(t, [5e-21, 1.5e-19])[0]
    assert p_medium == pytest.approx(p_cloud, rel=1e-12)
    rho = np.geomspace(1.001e-20, 1.999e-20, 50)
    p, c = cgs_eval(t, rho)
    assert np.all(np.diff(p) < 0.0)                 # the thermally unstable band
    assert np.allclose(c, np.sqrt(p / rho), rtol=1e-12)                # signal speed sqrt(P/rho)
    assert t.sound_speed(np.array([1e-21 / UNITS.udens]))[0] * UNITS.uvel == pytest.approx(
        cs_iso_cgs(300.0, 2.46), rel=1e-12)


def test_warm_medium_errors():
    with pytest.raises(ValueError, match="exceed the cold"):
        BarotropicTable.from_temperature(10.0, [1e-14 / UNITS.udens], [1.4], mu=2.46,
                                         units=UNITS, warm=(5.0, 1e-20 / UNITS.udens))
    with pytest.raises(ValueError, match="first transition"):
        BarotropicTable.from_temperature(10.0, [1e-14 / UNITS.udens], [1.4], mu=2.46,
                                         units=UNITS, warm=(1e4, 6e-15 / UNITS.udens))


def test_internal_energy_follows_the_current_state():
    """sinks.thermal_term internal reads u = (P/rho)/(gamma - 1) of the gas as it is now (an
    adiabat through the current state where gamma > 1, 3/2 P/rho where isothermal or on the
    warm ramp), so it changes as the gas is compressed; it used to keep the initial u."""
    t = BarotropicTable.from_temperature(10.0, [1e-14 / UNITS.udens, 1e-10 / UNITS.udens],
                                         [1.4, 1.1], mu=2.381, units=UNITS,
                                         warm=(300.0, 1e-20 / UNITS.udens))
    rho = np.array([1e-22, 1.5e-20, 1e-18, 1e-12, 1e-8]) / UNITS.udens
    p, _ = t.evaluate(rho)
    got = barotropic_internal_energy(rho, p, t.rho_breaks, t.gammas, t.form_id)
    ponrho = p / rho
    want = ponrho * np.array([1.5, 1.5, 1.5, 1 / 0.4, 1 / 0.1])
    assert got == pytest.approx(want, rel=1e-14)
    assert got[0] / got[2] == pytest.approx(30.0, rel=1e-12)     # 300 K against 10 K
    assert got[3] > 1.5 * t.cs0**2 * 10               # heated gas: far above the initial u
