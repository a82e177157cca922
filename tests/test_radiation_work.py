"""The radiation pressure p_r = lambda E (starsph.radiation.pressure): its force on the gas and
its work on the radiation (the implicit update's theta term).

References outside the code: the conjugacy of the two SPH sums (the kinetic energy gains what
the radiation loses) and the antisymmetry of the pair force (momentum), both to round-off;
the optically thick limit -grad(E)/(3 rho) of a linear E; the adiabat E ~ rho^(4/3) of
optically thick radiation; the exact propagator exp(-lambda theta) of uniform gas; and a
radiation-pressure sound wave in a periodic box against the linear dispersion relation of the
code's own grad-h SPH equations for a gamma = 4/3 gas (starsph.exact.sph_dispersion), with the
total energy kinetic + gas + radiation converging with the step.
"""
import math

import numpy as np
import pytest

from starsph.config import default_config
from starsph.density import density_pass
from starsph.tree.groups import Gas, KernelArgs
from starsph.exact.sph_dispersion import LatticeSPH
from starsph.ics.lattice import cube_lattice, lattice
from starsph.integrate.simulation import Simulation
from starsph.kernels import kernel_info
from starsph.particles import ParticleSet
from starsph.physics import Physics
from starsph.radiation import ImplicitFLD, KrylovSettings, PowerLawOpacity
from starsph.radiation.explicit import ExplicitFLD
from starsph.radiation.pressure import radiation_force_pass
from starsph.state import Box, SimState
from starsph.tree import build_tree, morton_order, update_node_h
from starsph.tree.neighbours import neighbour_lists

KERNEL = kernel_info("cubic")


def sph_particles(xyz, m, vxyz, period):
    """Sort, build the tree, solve h and rho (grad-h) with div v, and the CSR lists; an open
    box where ``period`` is zero."""
    lo, hi = xyz.min(axis=1) - 1e-9, xyz.max(axis=1) + 1e-9
    perm, keys = morton_order(xyz, lo, hi)
    xyz, vxyz = np.ascontiguousarray(xyz[:, perm]), np.ascontiguousarray(vxyz[:, perm])
    n = xyz.shape[1]
    m = np.broadcast_to(np.asarray(m, np.float64), (n,)).copy()
    spacing = (np.prod(hi - lo) / n) ** (1 / 3)
    h = np.full(n, KERNEL.hfact * spacing)
    tree = build_tree(keys, xyz, h, m, 16)
    rho, omega, divv, nn = np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n, np.int64)
    hmax = 0.49 * period.min() / KERNEL.radkern if np.all(period > 0) else 1e30
    gas = Gas.of(xyz=xyz, vxyz=vxyz, axyz=np.zeros((3, n)), m=m, h=h, rho=rho, omega=omega,
                 divv=divv, curlv=np.zeros((3, n)))
    nfail = density_pass(KernelArgs.of(KERNEL), KERNEL.hfact, 1e-12, hmax, tree, gas, period,
                         np.ones(n, np.bool_), np.zeros(n), nn)
    assert nfail == 0
    update_node_h(tree, h)
    offsets, nbrs = neighbour_lists(tree, xyz, h, period, KERNEL.radkern)
    return dict(xyz=xyz, vxyz=vxyz, m=m, h=h, rho=rho, omega=omega, divv=divv, period=period,
                offsets=offsets, nbrs=nbrs)


def fld(kappa):
    """An ImplicitFLD in units with c = a = c_v = 1 and a constant opacity."""
    return ImplicitFLD(PowerLawOpacity(kappa), 1.0, 1.0, 1.0, KERNEL,
                       solver=KrylovSettings("cg", "jacobi", 1e-12, 1e-50, 500), tol=1e-10)


def force(s, prad, active=None):
    n = s["m"].shape[0]
    a = np.zeros((3, n))
    radiation_force_pass(KERNEL.kid, KERNEL.radkern, KERNEL.cnorm, s["offsets"], s["nbrs"],
                         s["xyz"], s["h"], s["m"], s["rho"], s["omega"], prad, s["period"],
                         np.ones(n, np.bool_) if active is None else active, a)
    return a


def limiter(s, kappa, E):
    f = fld(kappa)
    geometry = f.geometry(s["offsets"], s["nbrs"], s["xyz"], s["h"], s["m"], s["rho"],
                          s["omega"], s["period"], coupling=False)
    lam, _ = f.limiter(geometry, s["rho"], E, np.ones_like(E))
    return lam


# -- the SPH sums ---------------------------------------------------------------------------------

def test_force_is_the_conjugate_of_the_work_and_conserves_momentum():
    """At one state (a jittered lattice, random velocities, a non-uniform E with lambda from
    0.33 down to 0.08) the force's power sum m v.a equals the rate at which the work term
    takes energy from the radiation, sum (m/rho) lambda E div v, and sum m a = 0, both to
    round-off (measured 5e-17 of sum |m v.a| and 4e-17 of sum m |a|)."""
    rng = np.random.default_rng(11)
    xyz = lattice("cubic", (0.0,) * 3, (1.0,) * 3, (10,) * 3)
    xyz = (xyz + 0.03 * rng.standard_normal(xyz.shape)) % 1.0
    v = rng.standard_normal(xyz.shape)
    s = sph_particles(xyz, 1e-3, v, np.ones(3))
    x, y = s["xyz"][0], s["xyz"][1]
    E = 1.0 + 0.6 * np.sin(2 * np.pi * x) * np.cos(2 * np.pi * y) + 0.01 * rng.random(x.size)
    lam = limiter(s, 0.5, E)
    assert lam.min() < 0.1 and lam.max() > 0.33            # thin and thick particles
    prad = lam * E
    a = force(s, prad)
    m = s["m"]
    power = np.sum(m * np.sum(s["vxyz"] * a, axis=0))
    work = np.sum(m / s["rho"] * prad * s["divv"])
    scale = np.sum(np.abs(m * np.sum(s["vxyz"] * a, axis=0)))
    assert abs(power - work) < 1e-13 * scale
    assert np.all(np.abs(np.sum(m * a, axis=1)) < 1e-13 * np.sum(m * np.abs(a), axis=1))
    # under individual steps the force of the active particles is the full force's rows
    active = rng.random(x.size) < 0.3
    assert np.array_equal(force(s, prad, active)[:, active], a[:, active])


def open_lattice(nside):
    xyz = lattice("cubic", (0.0,) * 3, (float(nside),) * 3, (nside,) * 3)
    s = sph_particles(xyz, 1.0, np.zeros_like(xyz), np.zeros(3))
    inner = np.all((s["xyz"] > 6.0) & (s["xyz"] < nside - 6.0), axis=0)
    return s, inner


def test_optically_thick_limit_of_a_linear_profile():
    """E = E0 (1 + g.x) in gas with kappa rho L = 1e9 (lambda = 1/3 to round-off): away from
    the edges of an open 20^3 cubic lattice the force equals -grad(E)/(3 rho), which is WB04's
    -lambda grad E / rho there, to round-off (measured 8e-15 rms, relative): the symmetric
    pair sum is exact for a linear field on a lattice (sum_j m_j r_ij grad_i W_ij = -rho Omega
    I).  On disordered particles it carries the zeroth-order error of that form, of order
    p_r / (h |grad p_r|) times the disorder, as the gas pressure does (docs/radiation.md)."""
    s, inner = open_lattice(20)
    g = np.array([0.03, -0.02, 0.01])
    E = 5.0 * (1.0 + g @ s["xyz"])
    lam = limiter(s, 1e9 / 20.0, E)
    assert np.all(np.abs(3 * lam[inner] - 1.0) < 1e-12)
    a = force(s, lam * E)[:, inner]
    expect = -(5.0 * g)[:, None] / (3.0 * s["rho"][inner])
    err = np.sqrt(np.mean(np.sum((a - expect) ** 2, axis=0))) / np.linalg.norm(expect[:, 0])
    assert err < 1e-12


# -- the work term in the update --------------------------------------------------------------------

@pytest.mark.parametrize("mode", ["implicit", "explicit"])
@pytest.mark.parametrize("theta", [-9.0, -3.0, -0.1, 0.5])
def test_uniform_gas_follows_the_exact_propagator(theta, mode):
    """Uniform, optically thick gas without exchange: the update gives E = E^n exp(-theta/3)
    (the adiabat E ~ rho^(4/3) for theta = -delta ln rho), to the Krylov tolerance, at any
    compression (backward Euler's 1/(1 + theta/3) would be singular at theta = -3); the
    diagonal exp(lambda theta) V keeps the matrix positive definite for CG.  The explicit
    update's substeps multiply to the same factor."""
    s = sph_particles(lattice("cubic", (0.0,) * 3, (1.0,) * 3, (8,) * 3), 1 / 512,
                      np.zeros((3, 512)), np.ones(3))
    n = s["m"].shape[0]

    class NoExchange(PowerLawOpacity):
        def planck(self, rho, T):
            return np.zeros(np.shape(rho))

    up = (ImplicitFLD(NoExchange(1e6), 1.0, 1.0, 1.0, KERNEL,
                      solver=KrylovSettings("cg", "jacobi", 1e-12, 1e-50, 500), tol=1e-10)
          if mode == "implicit" else ExplicitFLD(NoExchange(1e6), 1.0, 1.0, 1.0, KERNEL))
    xi = np.full(n, 2.0) / s["rho"]
    u, xi_new, report = up.step(0.1, s["offsets"], s["nbrs"], s["xyz"], s["h"], s["m"],
                                s["rho"], s["omega"], np.ones(n), xi, s["period"],
                                theta=np.full(n, theta))
    assert np.allclose(xi_new / xi, math.exp(-theta / 3.0), rtol=1e-10, atol=0)
    assert report.work == pytest.approx(np.sum(s["m"] * (xi - xi_new)), rel=1e-10)


# -- a radiation-pressure sound wave through the driver's stepper -------------------------------

NSIDE, AMP, KAPPA = 12, 1e-2, "40 cm2/g"


def wave_simulation(dt_max=None):
    """A periodic 12^3 cubic lattice of optically thick (kappa rho L = 1e5), radiation-
    dominated gas (E / rho u = 3.6e5 at T = 1e4 K) in a standing wave v_x = AMP c_r sin(kx)."""
    cfg = default_config("rad_diffusion")
    cfg.problem.resolution = NSIDE
    cfg.radiation.opacity = type(cfg.radiation.opacity)(type="constant", kappa=KAPPA)
    cfg.radiation.radiation_force = True  # the problem's static default is false
    cfg.radiation.dt_exchange = None      # the test sets the step (the gas holds 2.7e-6 of it)
    cfg.numerics.tol_h = 1e-10            # rho to far below the wave's 1 % (default 1e-4)
    if dt_max is not None:
        cfg.time.dt_max = dt_max
    phys = Physics.from_config(cfg)
    from starsph.problems import rad_diffusion
    q = rad_diffusion.parameters(cfg)
    side, rho = q["side"], q["rho"]
    xyz = cube_lattice("cubic", side, NSIDE)
    n = xyz.shape[1]
    p = ParticleSet.from_arrays(xyz, rho * side ** 3 / n, phys.hfact * side / NSIDE,
                                features=("radiation",))
    setup = phys.radiation
    p.xi[:] = q["E0"] / rho
    p.u[:] = setup.gas.u_of_temperature((q["E0"] / setup.a_rad) ** 0.25)
    c_r = math.sqrt(4.0 * p.xi[0] / 9.0)                  # (4/3) (E/3) / rho
    k = 2 * math.pi / side
    p.vxyz[0] = AMP * c_r * np.sin(k * xyz[0])
    half = 0.5 * side
    sim = Simulation(SimState(particles=p, box=Box((-half,) * 3, (half,) * 3)), phys)
    sim.initialise()
    return sim, k, c_r, side


def energies(p):
    kin = 0.5 * float(np.sum(p.m * np.sum(p.vxyz ** 2, axis=0)))
    return kin, kin + float(np.sum(p.m * p.u)) + float(np.sum(p.m * p.xi))


@pytest.fixture(scope="module")
def waves():
    return run_waves((40, 80))


def run_waves(step_counts):
    """One period of the wave at each number of steps per period of the SPH dispersion
    relation: the velocity mode, the energy error relative to the initial kinetic energy and
    the slope d ln E / d ln rho at the quarter period."""
    out = {}
    for steps in step_counts:
        sim, k, c_r, side = wave_simulation()
        p = sim.state.particles
        lat = LatticeSPH.build(sim.phys.kernel, "cubic", sim.phys.hfact)
        dx = side / NSIDE
        omega = math.sqrt(lat.longitudinal_omega2(np.array([k * dx, 0, 0]), 4.0 / 3.0)) \
            * c_r / dx
        dt = 2 * math.pi / omega / steps
        rho0, E0 = p.rho.copy(), p.rho * p.xi
        iorig0 = p.iorig.copy()
        kin0, etot0 = energies(p)
        t, mode, err, slope = [0.0], [AMP * c_r], [0.0], None
        for i in range(steps):
            sim.step(dt)
            kin, etot = energies(p)
            t.append(sim.state.time)
            x = p.xyz[0]
            mode.append(float(np.sum(p.vxyz[0] * np.sin(k * x)) / np.sum(np.sin(k * x) ** 2)))
            err.append((etot - etot0) / kin0)
            if i + 1 == steps // 4:                       # the quarter period: most compressed
                order = np.argsort(p.iorig)
                r0, e0 = rho0[np.argsort(iorig0)], E0[np.argsort(iorig0)]
                lr, le = np.log(p.rho[order] / r0), np.log((p.rho * p.xi)[order] / e0)
                slope = float(np.sum(lr * le) / np.sum(lr * lr))
                compression = float(np.max(np.abs(lr)))
        out[steps] = dict(t=np.array(t), mode=np.array(mode), err=np.array(err), omega=omega,
                          slope=slope, compression=compression, c_r=c_r, k=k)
    return out


def zero_crossings(t, y):
    i = np.flatnonzero(np.sign(y[1:]) != np.sign(y[:-1]))
    return t[i] - y[i] * (t[i + 1] - t[i]) / (y[i + 1] - y[i])


def test_wave_frequency_is_that_of_a_gamma_four_thirds_gas(waves):
    """The standing wave's velocity mode crosses zero at pi/2 and 3 pi/2 of the SPH
    dispersion relation's omega for gamma = 4/3 (the radiation as a gamma = 4/3 gas: force
    -grad(E/3)/rho with E ~ rho^(4/3) from the work term), converging at second order in the
    step: measured 1.7e-3 off at 40 steps per period and 4.2e-4 at 80.  Without the work term
    (E ~ rho) the wave would be slower by sqrt(3/4) = 0.87."""
    off = {}
    for steps, w in waves.items():
        zeros = zero_crossings(w["t"], w["mode"])
        assert zeros.size == 2
        measured = np.array([0.5 * math.pi, 1.5 * math.pi]) / zeros
        off[steps] = np.max(np.abs(measured / w["omega"] - 1.0))
    assert off[80] < 1e-3
    assert off[80] < 0.35 * off[40]


def test_optically_thick_compression_follows_the_four_thirds_adiabat(waves):
    """At the quarter period (0.9 % compression) every particle's ln(E/E0) against
    ln(rho/rho0) has the slope 4/3 of optically thick radiation (E ~ rho^(4/3)), to 1.5e-3:
    measured 4/3 + 6e-4 at 40 steps per period and 4/3 - 8.7e-4 at 80 (diffusion, D k^2 /
    omega = 1.1e-3, lowers it); E ~ rho (slope 1) without the work term."""
    for w in waves.values():
        assert w["compression"] > 5e-3
        assert abs(w["slope"] - 4.0 / 3.0) < 1.5e-3


def test_total_energy_converges_with_the_step(waves):
    """Kinetic + gas + radiation energy over one period, relative to the wave's initial
    kinetic energy (1e-5 of the total): its largest drift falls by a factor 5 from 40 to 80
    steps per period (measured 1.2e-2 and 2.3e-3; the force is in the leapfrog, the work term
    a trapezoidal theta in the implicit step)."""
    e40, e80 = (np.max(np.abs(waves[s]["err"])) for s in (40, 80))
    assert e80 < 0.3 * e40
    assert e80 < 5e-3


def test_the_step_resolves_the_radiation_pressure_sound_speed():
    """With radiation_force the 'radiation pressure' constraint gives every particle
    C_cour h / sqrt(c_s^2 + (4/3) lambda E / rho): in the wave's radiation-dominated gas
    (c_s / c_r = 2e-3, lambda = 1/3) that is C_cour h / c_r, c_r^2 = (4/9) E / rho, about 400
    times shorter than the gas Courant step.  Stepping the wave with the steps the driver
    chooses (33 per period) gives the gamma = 4/3 frequency of the SPH dispersion relation
    within 1e-2 (measured 2.5e-3) and keeps kinetic + gas + radiation energy within 5e-2 of
    the wave's kinetic energy over the period (measured 2.0e-2; 1.2e-2 at 40 fixed steps,
    test_total_energy_converges_with_the_step)."""
    sim, k, c_r, side = wave_simulation(dt_max=1e30)      # no ceiling below the wave's steps
    p = sim.state.particles
    c = sim.timestep.by_name["radiation pressure"]
    lam = 1.0 / 3.0                                   # uniform E: R = 0
    expect = sim.phys.c_cour * p.h / np.sqrt(p.cs ** 2 + (4.0 / 3.0) * lam * p.rho * p.xi / p.rho)
    assert np.allclose(c.dt, expect, rtol=1e-6, atol=0)
    assert np.allclose(c.dt, sim.phys.c_cour * p.h / c_r, rtol=1e-3)
    assert sim.state.dt_next == pytest.approx(float(c.dt.min()), rel=1e-12)
    assert np.min(p.cs) < 3e-3 * c_r
    lat = LatticeSPH.build(sim.phys.kernel, "cubic", sim.phys.hfact)
    dx = side / NSIDE
    omega = math.sqrt(lat.longitudinal_omega2(np.array([k * dx, 0, 0]), 4.0 / 3.0)) * c_r / dx
    kin0, etot0 = energies(p)
    t, mode, err = [0.0], [AMP * c_r], [0.0]
    while sim.state.time < 2 * math.pi / omega:
        sim.step(sim.state.dt_next)
        kin, etot = energies(p)
        t.append(sim.state.time)
        x = p.xyz[0]
        mode.append(float(np.sum(p.vxyz[0] * np.sin(k * x)) / np.sum(np.sin(k * x) ** 2)))
        err.append((etot - etot0) / kin0)
    assert 25 < len(t) - 1 < 60
    zeros = zero_crossings(np.array(t), np.array(mode))
    assert zeros.size == 2
    off = np.max(np.abs(np.array([0.5 * math.pi, 1.5 * math.pi]) / zeros / omega - 1.0))
    assert off < 1e-2
    assert np.max(np.abs(err)) < 5e-2


def test_the_update_takes_the_lists_of_the_force_stage(monkeypatch):
    """One global step with the radiation force builds the CSR neighbour lists once: the force
    stage of the step's evaluation builds them, and the implicit update after it and its
    snapshot fields (lambda, kappa) take the same lists, at the positions of that evaluation."""
    import starsph.tree.neighbours as neighbours
    sim, *_ = wave_simulation()
    build = neighbours.neighbour_lists
    calls = []
    monkeypatch.setattr(neighbours, "neighbour_lists",
                        lambda *args: calls.append(1) or build(*args))
    sim.step(sim.state.dt_next)
    assert len(calls) == 1
    assert sim.radiation.report.picard_iterations >= 1
