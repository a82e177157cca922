"""Energy budget of P(rho) gas and sinks (issue 13, item 7b; starsph/integrate/energy.py).

E = E_kin + E_mag + E_psi + E_pot + sum m u(rho), u(rho) = int P/rho^2 drho, is what the SPH
equations with P = P(rho) conserve (Springel & Hernquist 2002, section 2) apart from the
heating that P(rho) gas discards and the work of the Borve correction (booked as ``edissip``)
and the energy that sink creation, accretion and merging take (``eaccreted``).  Checked here:
the work integral against quadrature of P(rho); the removal formula for the self-potential
against direct summation; the budget of a magnetised barotropic collapse (conserved while E
alone drifts); the same through sink formation and accretion; the health check's stop.
"""
import math

import numpy as np
import pytest
from scipy.integrate import quad

from starsph import driver
from starsph.config import config_from_text, default_config, resolved_yaml
from starsph.eos.barotropic import BarotropicTable, barotropic_pass, barotropic_work_energy
from starsph.eos.isothermal import isothermal_work_energy
from starsph.gravity.walk import direct_gravity_pass
from starsph.integrate import SimulationError
from starsph.integrate.energy import removed_gas_energy
from starsph.io import load_snapshot
from starsph.io.evfile import read_ev
from starsph.kernels.softening import softening_tables
from starsph.sinks.gravity import kernel_tables


# ------------------------------------------------------------------ (c) the work integral u(rho)

def _tables():
    """The piecewise law with the warm ramp (gamma < 0), Phantom ieos 8's five pieces, and the
    two smooth forms, in code units of order one."""
    return {
        "piecewise+warm": BarotropicTable(1.0, [1.0, 30.0, 1e3, 1e5], [1.4, 1.1, 5 / 3, 1.1],
                                          warm=(4.0, 0.05)),
        "bbb03": BarotropicTable(0.5, [2.0], [1.4]),
        "smooth_sum": BarotropicTable(1.0, [3.0], [5 / 3], form="smooth_sum"),
        "smooth_sqrt": BarotropicTable(1.0, [3.0], [5 / 3], form="smooth_sqrt"),
    }


@pytest.mark.parametrize("name", list(_tables()))
def test_work_integral_matches_quadrature_of_the_pressure(name):
    """u(b) - u(a) = int_a^b P/rho^2 drho, with P from the EOS pass itself and the integral by
    adaptive quadrature over each piece (breaks as points), across every break and the warm
    ramp: 1e-10 relative (quadrature accuracy)."""
    table = _tables()[name]
    rb, ga, ks, form = table.arrays()

    def p_over_rho2(r):
        p = np.empty(1)
        c = np.empty(1)
        barotropic_pass(np.array([r]), p, c, rb, ga, ks, form)
        return p[0] / r**2

    rho = np.geomspace(1e-3, 1e6, 23)
    u = barotropic_work_energy(rho, rb, ga, ks, form)
    edges = sorted(set(rb[1:].tolist()))
    for a, b, du in zip(rho[:-1], rho[1:], np.diff(u)):
        pts = [a] + [e for e in edges if a < e < b] + [b]
        exact = sum(quad(p_over_rho2, lo, hi, epsabs=0, epsrel=1e-13, limit=200)[0]
                    for lo, hi in zip(pts[:-1], pts[1:]))
        assert du == pytest.approx(exact, rel=1e-10, abs=1e-13), (name, a, b)


def test_work_integral_closed_forms():
    """Isothermal: c^2 ln(b/a); one polytropic piece K rho^g: K (b^(g-1) - a^(g-1))/(g - 1); the
    zero of the piecewise form is at its first break; u is continuous at the breaks."""
    cs2 = 0.3
    assert isothermal_work_energy(5.0, cs2) - isothermal_work_energy(2.0, cs2) == \
        pytest.approx(cs2 * math.log(2.5), rel=1e-14)
    t = BarotropicTable(0.5, [2.0], [1.4])
    rb, ga, ks, form = t.arrays()
    assert barotropic_work_energy(np.array([2.0]), rb, ga, ks, form)[0] == 0.0
    k1 = ks[1]
    got = barotropic_work_energy(np.array([3.0, 7.0]), rb, ga, ks, form)
    assert got[1] - got[0] == pytest.approx(k1 * (7.0**0.4 - 3.0**0.4) / 0.4, rel=1e-13)
    for table in _tables().values():
        rb, ga, ks, form = table.arrays()
        for e in rb[1:]:
            lo, hi = barotropic_work_energy(np.array([e * (1 - 1e-12), e]), rb, ga, ks, form)
            assert abs(hi - lo) < 1e-9 * max(1.0, abs(hi))
    with pytest.raises(ValueError, match="positive"):
        barotropic_work_energy(np.array([0.0]), rb, ga, ks, form)


# -------------------------------------------------- removal of gas: self-potential, eq. (2)

def test_removed_self_potential_energy_matches_direct_summation():
    """Removing a set S of particles changes (1/2) sum m phi (self terms included, softened
    with each particle's h) by -sum_S m phi + (1/2) sum_{S,S} m m phi: booked 'pot' equals
    E_pot(before) - E_pot(after) by direct summation to round-off (1e-12 relative)."""
    rng = np.random.default_rng(3)
    n = 300
    xyz = np.ascontiguousarray(rng.normal(size=(3, n)))
    m = rng.uniform(0.5, 1.5, n) / n
    h = rng.uniform(0.1, 0.4, n)
    radkern = kernel_tables("cubic")[0]
    soft = softening_tables("cubic")

    def epot(sel):
        x, mm, hh = np.ascontiguousarray(xyz[:, sel]), m[sel].copy(), h[sel].copy()
        acc, phi = np.zeros_like(x), np.zeros(mm.size)
        direct_gravity_pass(radkern, *soft, x, mm, hh, acc, phi)
        return 0.5 * float(np.dot(mm, phi)), phi

    e0, phi = epot(np.ones(n, bool))
    for idx in (np.array([17]), np.array([3, 4, 5, 40, 41, 200])):
        keep = np.ones(n, bool)
        keep[idx] = False
        e1, _ = epot(keep)
        got = removed_gas_energy(idx, xyz, np.zeros((3, n)), m, h, phi_gas=phi)
        assert got["pot"] == pytest.approx(e0 - e1, rel=1e-12)
        assert got["total"] == got["pot"]


# ------------------------------------------------------------ (a), (b) collapse runs

def _cloud(*overrides):
    return config_from_text(resolved_yaml(default_config("cloud")), overrides=overrides)


def _errors(ev):
    """Budget and bare-E changes over the run, both in units of the largest
    max(|E_pot|, E_kin + E_mag + E_psi) so far (the health check's scale, less its E_int)."""
    scale = np.maximum.accumulate(np.maximum(np.abs(ev["epot"]),
                                             ev["ekin"] + ev["emag"] + ev["epsi"]))
    return ((ev["ebudget"] - ev["ebudget"][0]) / scale, (ev["etot"] - ev["etot"][0]) / scale)


def test_barotropic_magnetised_collapse_conserves_the_budget(tmp_path):
    """(a) The README cloud made small (1000 particles, no medium, no turbulence: a uniform
    magnetised sphere, mu = 5), barotropic, global steps, no sinks, to 0.09 Myr (rho_max rises
    317-fold).  E alone falls by 0.147 of the scale (viscous and resistive heating leave it,
    the Borve term works on the gas); with the booked dissipation the budget closes to
    4.3e-4 (the leapfrog at C_cour = 0.3).  Asserted: rho_max rises over 300-fold, |budget
    change| < 1e-3 at every row, and E alone drifts by > 0.1 and by over 100 times more."""
    cfg = _cloud("problem.n=1000", "problem.turbulence=null", "problem.medium=null",
                 "sinks.enabled=false", "time.individual=false", "time.t_end=0.09 Myr",
                 "time.dt_output=0.03 Myr")
    cfg.output.progress = False
    assert cfg.eos.type == "barotropic" and cfg.mhd.enabled and cfg.gravity.enabled
    driver.run(cfg, tmp_path, progress=False)
    ev = read_ev(tmp_path / "cloud01.ev")
    budget, bare = _errors(ev)
    assert ev["rhomax"][-1] > 300 * ev["rhomax"][0]
    assert np.all(ev["eaccreted"] == 0.0) and ev["edissip"][-1] > 0.0
    assert np.max(np.abs(budget)) < 1e-3, np.max(np.abs(budget))
    assert abs(bare[-1]) > 0.1 and abs(bare[-1]) > 100 * np.max(np.abs(budget))


def test_budget_closes_through_sink_formation_and_accretion(tmp_path):
    """(b) The same cloud with individual steps and sinks (r_acc = 100 au, as in the main job's
    restart test) to 0.1 Myr: one sink forms at 0.096 Myr and holds 27 % of the mass by
    0.1 Myr.  The booked accreted energy (-1.49e3) and dissipation (+1.74e3) each exceed the
    scale (max |E_pot| = 0.98e3); the budget closes to 2.2e-2 of the scale (8.7e-4 before the
    sink forms): the error of integrating the fast infall onto the unsoftened sink, which
    falls 16-fold, to 1.4e-3, with C_cour and C_force halved (measured, not run here), and
    grows as the sink accretes (7.2e-2 by 0.105 Myr).  Asserted: each booked term above the
    scale, budget within 1e-3 before the sink and within 3e-2 at 0.1 Myr."""
    cfg = _cloud("problem.n=1000", "problem.turbulence=null", "problem.medium=null",
                 "sinks.r_acc=100 au", "time.t_end=0.1 Myr", "time.dt_output=0.05 Myr")
    cfg.output.progress = False
    assert cfg.time.individual and cfg.sinks.enabled
    driver.run(cfg, tmp_path, progress=False)
    ev = read_ev(tmp_path / "cloud01.ev")
    budget, bare = _errors(ev)
    before = ev["nsink"] == 0
    assert ev["nsink"][-1] >= 1 and np.any(before)
    scale = np.max(np.abs(ev["epot"]))
    assert -ev["eaccreted"][-1] > scale and ev["edissip"][-1] > scale
    assert np.max(np.abs(budget[before])) < 1e-3, np.max(np.abs(budget[before]))
    assert np.max(np.abs(budget)) < 3e-2, np.max(np.abs(budget))


def test_health_check_stops_a_drifting_budget(make_tiny_config, tmp_path):
    """A limit below what the leapfrog achieves (adiabatic Sod, 1e-12 of the scale) stops the
    run with a message that names the limit."""
    cfg = make_tiny_config("sod")
    cfg.numerics.max_energy_error = 1e-12
    with pytest.raises(SimulationError, match="numerics.max_energy_error"):
        driver.run(cfg, tmp_path)


def test_static_isothermal_box_has_its_internal_energy_as_scale(tmp_path):
    """The default uniform_box (isothermal gas at rest, no gravity) has E_kin = E_pot = 0, so
    the health check's scale is its internal energy (3/2) c_s^2 M; before E_int was in the
    scale, round-off in sum m c_s^2 ln rho over a zero scale stopped the run at t = 0.02.
    Asserted: the run reaches t_end under the default limit, the scale is (3/2) c_s^2 M to
    1e-12, and the budget holds to 1e-12 of it."""
    cfg = config_from_text(resolved_yaml(default_config("uniform_box")),
                           overrides=["problem.resolution=12", "output.progress=false"])
    assert cfg.eos.type == "isothermal" and cfg.numerics.max_energy_error is not None
    result = driver.run(cfg, tmp_path, progress=False)
    ev = read_ev(tmp_path / "uniform_box01.ev")
    assert ev["time"][-1] == pytest.approx(0.1)
    last = load_snapshot(result.snapshots[-1])
    cs2 = float(cfg.eos.cs) ** 2
    escale = last.header["escale"]
    mass = float(np.sum(last["m"]))
    assert escale == pytest.approx(1.5 * cs2 * mass, rel=1e-12)
    assert np.max(np.abs(ev["ebudget"] - ev["ebudget"][0])) < 1e-12 * escale


def test_sink_merger_books_the_pair_energy_and_the_sink_gas_change():
    """A bound sink pair merged by the simulation (sinks.merge_radius) books what leaves E:
    the pair's mu v_rel^2/2 + m_1 m_2 phi(r) (an inelastic merger keeps the momentum, so this
    is its kinetic plus mutual potential energy) and the change of the sinks' potential on
    the gas, -sum_g m_g [m_1/r_1g + m_2/r_2g - (m_1 + m_2)/r_g] (gas far outside every
    softening).  Both by direct formulas: 1e-12 relative."""
    from starsph.physics import Physics
    from starsph.problems import problem_module
    from starsph.integrate import Simulation

    cfg = _cloud("problem.n=1000", "problem.turbulence=null", "problem.medium=null",
                 "sinks.r_acc=100 au", "sinks.merge_radius=500 au")
    phys = Physics.from_config(cfg)
    state = problem_module("cloud").initial_conditions(cfg, phys)
    sim = Simulation(state, phys)
    sim.initialise()
    p = state.particles
    radius = float(np.max(np.linalg.norm(p.xyz - p.xyz.mean(axis=1, keepdims=True), axis=0)))
    centre = p.xyz.mean(axis=1) + np.array([3.0 * radius, 0.0, 0.0])
    msink = 0.1 * float(p.m.sum())
    sep = 0.5 * phys.sinks.merge_radius
    m1, m2 = msink, 0.5 * msink
    x1, x2 = centre - [sep / 3, 0, 0], centre + [2 * sep / 3, 0, 0]
    vrel = 0.3 * math.sqrt((m1 + m2) / sep)                         # bound: v < v_esc
    state.sinks.append(x1, [0.0, -vrel / 3, 0.0], m1, phys.sinks.r_acc)
    state.sinks.append(x2, [0.0, 2 * vrel / 3, 0.0], m2, phys.sinks.r_acc)
    assert 3.0 * radius - sep > 2 * 2 * float(p.h.max())             # outside the softening

    def phi_on_gas(xs, ms):
        return -ms / np.linalg.norm(p.xyz - np.asarray(xs)[:, None], axis=0)

    mu = m1 * m2 / (m1 + m2)
    pair = 0.5 * mu * vrel**2 - m1 * m2 / sep
    xcom = (m1 * x1 + m2 * x2) / (m1 + m2)
    gas = float(np.dot(p.m, phi_on_gas(x1, m1) + phi_on_gas(x2, m2) - phi_on_gas(xcom, m1 + m2)))
    sim.sinks.merge()
    assert state.sinks.n == 1
    assert state.header["e_accreted"] == pytest.approx(pair + gas, rel=1e-12)


def test_ev_file_of_an_older_run_gets_the_budget_columns(tmp_path):
    """A restart of a run whose .ev file predates the budget columns keeps its rows (NaN in
    the new columns) and appends full rows; other column changes are still refused."""
    from starsph.driver import EV_COLUMNS
    from starsph.io.evfile import EvFile

    old = EV_COLUMNS[:-3]
    assert EV_COLUMNS[-3:] == ["eaccreted", "edissip", "ebudget"]
    path = tmp_path / "run01.ev"
    with EvFile(path, old) as ev:
        for t in (0.0, 0.1):
            ev.append({c: t for c in old})
    with EvFile(path, EV_COLUMNS) as ev:
        ev.append({c: 0.2 for c in EV_COLUMNS})
    table = read_ev(path)
    assert list(table) == EV_COLUMNS
    assert table["time"].tolist() == [0.0, 0.1, 0.2]
    assert np.isnan(table["ebudget"][:2]).all() and table["ebudget"][2] == 0.2
    with pytest.raises(ValueError, match="has the columns"):
        EvFile(path, EV_COLUMNS[:-1] + ["other"])
