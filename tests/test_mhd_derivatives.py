"""SPMHD derivatives on a periodic lattice against analytic fields (cf. Phantom's test_derivs).

As in test_derivatives.py, on a perfect lattice an SPH derivative of a sinusoid of wavenumber k
equals the exact derivative times the kernel's Fourier transform W~(kh); comparing with
W~ x exact isolates the discretisation error.  Then the energy and momentum budgets of each
MHD term, pair by pair: ideal SPMHD, viscosity, resistivity (whose heating must balance the
magnetic energy it removes) and hyperbolic cleaning conserve energy to round-off; the parabolic
cleaning term only removes energy.
"""
import numpy as np
import pytest

from starsph.ics.lattice import lattice
from starsph.integrate import Simulation
from starsph.kernels import KERNELS
from starsph.kernels.shapes import kernel_fourier
from starsph.particles import ParticleSet
from starsph.mhd import TENSILE_MODES, MHDParams
from starsph.mhd.infall import infall_floor
from starsph.physics import Physics
from starsph.sinks import SinkSet
from starsph.state import Box, SimState

K = 2 * np.pi
GAMMA = 5.0 / 3.0
NCELL = 12
B0 = np.array([0.7, 0.4, 0.2])


def lattice_state(kernel="cubic", ncell=NCELL, **phys_kwargs):
    info = KERNELS[kernel]
    xyz = lattice("close_packed", (0,) * 3, (1,) * 3, (ncell,) * 3)
    n = xyz.shape[1]
    kwargs = dict(kernel=kernel, hfact=info.hfact, gamma=GAMMA, alpha_init=0.0, alpha_min=0.0,
                  alpha_max=0.0, switch=False, alpha_u=0.0)
    mhd = dict(alpha_B=0.0, tensile=TENSILE_MODES["none"], clean_sigma=0.0)
    for key, value in phys_kwargs.items():
        (mhd if key in MHDParams.__dataclass_fields__ else kwargs)[key] = value
    phys = Physics(**kwargs).replace(mhd=MHDParams(**mhd))
    p = ParticleSet.from_arrays(xyz, 1.0 / n, info.hfact * n ** (-1 / 3), features=("mhd",))
    p.u[:] = 1.0 / (GAMMA - 1.0)
    sim = Simulation(SimState(p, box=Box((0,) * 3, (1,) * 3)), phys)
    return sim, kernel_fourier(kernel, K * info.hfact * n ** (-1 / 3))


def evaluate(sim, B=None, psi=None):
    """Derivatives with B given (the lattice density is found first, as for initial conditions)."""
    p = sim.state.particles
    sim.densities()
    x, y, z = p.xyz
    if B is not None:
        p.Bevol[:] = B(x, y, z) / p.rho
    if psi is not None:
        p.psi[:] = psi(x, y, z)
    sim.derivatives(0.0)
    return p


def max_rel(a, b):
    return np.abs(a - b).max() / np.abs(b).max()


A = 1e-3        # perturbation amplitude: the quadratic terms are ~A of the linear ones


def perturbed_field(x, y, z):
    return np.array([B0[0] + A * np.sin(K * x), B0[1] + A * np.sin(K * z),
                     B0[2] + A * np.cos(K * y)])


@pytest.mark.parametrize("kernel", ["cubic", "quintic"])
def test_div_and_curl_of_B(kernel):
    sim, wk = lattice_state(kernel)
    p = evaluate(sim, B=perturbed_field)
    x, y, z = p.xyz
    divb = A * K * np.cos(K * x)
    curl = np.array([-A * K * np.sin(K * y) - A * K * np.cos(K * z), 0 * x, 0 * x])
    assert max_rel(p.divB, wk * divb) < 1e-3
    assert max_rel(p.curlBxyz[0], wk * curl[0]) < 1e-3
    assert np.abs(p.curlBxyz[1:]).max() < 1e-3 * np.abs(curl[0]).max()
    assert max_rel(p.Bxyz, perturbed_field(x, y, z)) < 1e-15       # B = rho (B/rho) exactly


@pytest.mark.parametrize("tensile", ["none", "always"])
def test_magnetic_force(tensile):
    """Linear in A: F = B0 div(dB) + (B0.grad) dB - grad(B0.dB), minus B0 div(dB) with Borve."""
    sim, wk = lattice_state(tensile=TENSILE_MODES[tensile])
    p = evaluate(sim, B=perturbed_field)
    x, y, z = p.xyz
    c = A * K
    grad = np.zeros((3, 3) + x.shape)                 # grad[j, i] = d(dB_i)/dx_j
    grad[0, 0] = c * np.cos(K * x)
    grad[2, 1] = c * np.cos(K * z)
    grad[1, 2] = -c * np.sin(K * y)
    div = grad[0, 0] + grad[1, 1] + grad[2, 2]
    force = np.empty((3,) + x.shape)
    for i in range(3):
        advect = sum(B0[j] * grad[j, i] for j in range(3))
        grad_b0db = sum(B0[j] * grad[i, j] for j in range(3))
        force[i] = advect - grad_b0db + (0.0 if tensile == "always" else B0[i] * div)
    force /= p.rho
    assert max_rel(p.axyz, wk * force) < 5e-3


def test_induction_equation():
    """Uniform B0, sinusoidal v: d(B/rho)/dt = (B0.grad) v / rho (Price 2012 eq. 131)."""
    sim, wk = lattice_state()
    p = sim.state.particles
    x, y, z = p.xyz
    av = 0.01
    p.vxyz[0] = av * (np.sin(K * y) + np.sin(K * x))
    p.vxyz[1] = av * np.cos(K * z)
    p.vxyz[2] = av * np.sin(K * x)
    p = evaluate(sim, B=lambda x, y, z: B0[:, None] * np.ones_like(x))
    x, y, z = p.xyz
    c = av * K
    b0_grad_v = np.array([B0[0] * c * np.cos(K * x) + B0[1] * c * np.cos(K * y),
                          -B0[2] * c * np.sin(K * z),
                          B0[0] * c * np.cos(K * x)])
    for i in range(3):
        assert max_rel(p.dBevoldt[i], wk * b0_grad_v[i] / p.rho) < 1e-3, i


def test_cleaning_terms():
    """d(B/rho)/dt = -grad(psi)/rho and d(psi/c_h)/dt = -c_h div B - ... (TPB16 eqs. 8, 10)."""
    sigma = 0.4
    sim, wk = lattice_state(clean_sigma=sigma, overclean=1.5)
    ap = 1e-3
    p = evaluate(sim, B=perturbed_field, psi=lambda x, y, z: ap * np.sin(K * y))
    x, y, z = p.xyz
    ch = 1.5 * np.sqrt(p.cs**2 + np.sum(p.Bxyz**2, axis=0) / p.rho)
    grad_psi_y = ch * ap * K * np.cos(K * y)            # c_h uniform to O(A)
    assert max_rel(p.dBevoldt[1], -wk * grad_psi_y / p.rho) < 2e-3
    assert np.abs(p.dBevoldt[0]).max() < 1e-3 * np.abs(grad_psi_y).max()
    expected = -ch * p.divB - p.psi * sigma * ch / p.h - 0.5 * p.psi * p.divv
    assert np.allclose(p.dpsidt, expected, rtol=1e-12, atol=0)
    assert max_rel(-ch * p.divB, -ch * wk * A * K * np.cos(K * x)) < 1e-3


def energy_rates(p):
    """d/dt of the kinetic, thermal, magnetic and psi energies from the derivatives alone.

    E_mag = sum m rho (B/rho)^2/2 and E_psi = sum m (psi/c_h)^2/(2 rho) (TPB16 eq. 13), with
    d(rho)/dt = -rho div v.
    """
    m, rho = p.m, p.rho
    drho = -rho * p.divv
    ekin = np.sum(m * np.sum(p.vxyz * p.axyz, axis=0))
    eth = np.sum(m * p.dudt)
    emag = np.sum(m * (rho * np.sum(p.Bevol * p.dBevoldt, axis=0)
                       + 0.5 * np.sum(p.Bevol**2, axis=0) * drho))
    epsi = np.sum(m * (p.psi * p.dpsidt / rho - 0.5 * p.psi**2 / rho**2 * drho))
    scale = np.sum(m * np.abs(np.sum(p.vxyz * p.axyz, axis=0))) + np.sum(m * np.abs(p.dudt))
    return ekin, eth, emag, epsi, scale


def random_state(sim, seed=3):
    """A disordered, strongly magnetised state (random v, B, psi, u on a jittered lattice)."""
    rng = np.random.default_rng(seed)
    p = sim.state.particles
    p.xyz += rng.normal(scale=0.1 / NCELL, size=p.xyz.shape)
    p.vxyz[:] = rng.normal(scale=0.3, size=p.vxyz.shape)
    p.u *= 1 + 0.3 * rng.uniform(size=p.n)
    sim.densities()
    p.Bevol[:] = (B0[:, None] + 0.5 * rng.normal(size=p.Bevol.shape)) / p.rho
    p.psi[:] = rng.normal(scale=0.1, size=p.n)
    sim.derivatives(0.0)
    return p


@pytest.mark.parametrize("terms", [
    dict(),                                                       # ideal SPMHD
    dict(alpha_init=1.0, alpha_min=1.0, alpha_max=1.0, alpha_u=1.0),  # + viscosity, conductivity
    dict(alpha_B=1.0),                                            # + artificial resistivity
    dict(clean_sigma=0.0, overclean=2.0),                         # + hyperbolic cleaning
])
def test_energy_is_conserved_pairwise(terms):
    sim, _ = lattice_state(ncell=8, **terms)
    p = random_state(sim)
    ekin, eth, emag, epsi, scale = energy_rates(p)
    assert abs(ekin + eth + emag + epsi) < 1e-13 * scale, (ekin, eth, emag, epsi)
    if "alpha_B" in terms:                    # resistivity removes field energy, heats the gas
        sim_ideal, _ = lattice_state(ncell=8)
        q = random_state(sim_ideal)
        de_mag = emag - energy_rates(q)[2]
        de_th = eth - energy_rates(q)[1]
        assert de_mag < 0 and de_th == pytest.approx(-de_mag, rel=1e-12)


def cleaning_speed(p, overclean=1.0, compression=2.0):
    """c_h = f_clean sqrt(c_s^2 + v_A^2) + f_comp h max(0, -div v) (docs/physics.md)."""
    fast = np.sqrt(p.cs**2 + np.sum(p.Bxyz**2, axis=0) / p.rho)
    return overclean * fast + compression * p.h * np.maximum(-p.divv, 0.0)


def test_cleaning_speed_in_converging_gas():
    """The psi equation with the compression part of c_h: converging gas (div v < 0) cleans
    faster, diverging gas at the fast speed alone, and the Courant step includes c_h."""
    sigma = 0.4
    sim, _ = lattice_state(clean_sigma=sigma, overclean=1.5, clean_compression=3.0)
    p = sim.state.particles
    p.vxyz[0] = -0.2 * np.sin(K * p.xyz[0])          # div v = -0.2 k cos(kx): both signs
    p = evaluate(sim, B=perturbed_field, psi=lambda x, y, z: 1e-3 * np.sin(K * y))
    ch = cleaning_speed(p, 1.5, 3.0)
    assert np.any(p.divv < 0) and np.any(p.divv > 0)
    expected = -ch * p.divB - p.psi * sigma * ch / p.h - 0.5 * p.psi * p.divv
    assert np.allclose(p.dpsidt, expected, rtol=1e-12, atol=0)
    dt = sim.timestep.by_name["Courant/force"].dt
    assert np.all(dt <= sim.phys.c_cour * p.h / ch * (1 + 1e-12))


def compressed_divergence(overclean, compression, t_end=1.2):
    """Isothermal lattice converging on x = 0 (v_x = -0.1 sin kx) with B = (0.01 + 1e-3 sin kx,
    0, 0.02): a div B wave in a flow that compresses it.  Returns the density growth and, for
    the particles within 0.1 of x = 0, the median of (div B/rho) at t_end over its start."""
    sim, _ = lattice_state(ieos=1, polyk=1e-4, overclean=overclean, clean_compression=compression,
                           clean_sigma=1.0)
    p = sim.state.particles
    p.vxyz[0] = -0.1 * np.sin(K * p.xyz[0])
    sim.densities()
    B = np.zeros_like(p.xyz)
    B[0], B[2] = 0.01 + 1e-3 * np.sin(K * p.xyz[0]), 0.02
    p.Bevol[:] = B / p.rho
    sim.initialise()
    p = sim.state.particles
    start = dict(zip(p.iorig, p.divB / p.rho))
    rho0 = p.rho.max()
    while sim.state.time < t_end:
        sim.step(min(sim.state.dt_next, t_end - sim.state.time))
    p = sim.state.particles
    near = np.abs((p.xyz[0] + 0.5) % 1.0 - 0.5) < 0.1
    ratio = p.divB / p.rho / np.array([start[i] for i in p.iorig])
    return p.rho.max() / rho0, float(np.median(ratio[near]))


def test_compression_amplifies_div_b_and_the_compression_term_cleans_it():
    """The induction equation SPMHD solves carries div B/rho with the gas (Powell et al. 1999),
    so compression multiplies div B by the density increase.  Without cleaning, div B/rho near
    x = 0 stays within 8 % of its start (median) while rho grows 2.6 times.  Cleaning at the
    fast speed (c_h/h = 0.2, against a compression rate of 0.63) removes 4 % of it; with the
    compression term (c_h/h >= 1.3) 38 %: the case of the infall onto sinks
    (docs/divb_near_sinks.md)."""
    growth, none = compressed_divergence(0.0, 0.0)
    assert growth > 2.5                                     # measured 2.62
    assert abs(none - 1.0) < 0.1, none                      # measured 1.077
    _, fast = compressed_divergence(1.0, 0.0)
    _, compressive = compressed_divergence(1.0, 2.0)
    assert fast > 0.95 * none, (fast, none)                 # measured 1.029
    assert compressive < 0.7 * none, (compressive, none)    # measured 0.668 (0.62 of none)


def test_parabolic_cleaning_only_removes_energy():
    sim, _ = lattice_state(ncell=8, clean_sigma=1.0)
    p = random_state(sim)
    ekin, eth, emag, epsi, scale = energy_rates(p)
    ch = cleaning_speed(p)
    assert np.any(ch > np.sqrt(p.cs**2 + np.sum(p.Bxyz**2, 0) / p.rho))   # compression part
    expected = -np.sum(p.m * p.psi**2 * ch / (p.h * p.rho))
    assert ekin + eth + emag + epsi == pytest.approx(expected, rel=1e-10)
    assert expected < 0


@pytest.mark.parametrize("tensile", ["none", "always"])
def test_momentum_conserved(tensile):
    """Pair forces conserve momentum to round-off; the Borve source term does not (here its
    net force is 2e-3 of sum m|f_Borve|), and its net is removed as a uniform acceleration."""
    sim, _ = lattice_state(ncell=8, alpha_B=1.0, alpha_init=1.0, alpha_min=1.0, alpha_max=1.0,
                           tensile=TENSILE_MODES[tensile])
    p = random_state(sim)
    total = np.sum(p.m * p.axyz, axis=1)
    assert np.abs(total).max() < 1e-13 * np.sum(p.m * np.abs(p.axyz))
    if tensile == "always":
        borve = sim.mhd.borve
        net = np.abs(np.sum(p.m * borve, axis=1)).max()
        assert net > 1e-3 * np.sum(p.m * np.abs(borve))        # what was removed was there


# ----------------------------------------------------------------------------- external field
BEXT = np.array([0.0, 0.0, 0.02])   # Alfven speed 0.02, well below the flow speed
AV = 0.1        # v_x = -AV sin(k x): gas converges on x = 0 (mod 1), across B_ext || z


def compressing_lattice():
    """Isothermal lattice with no field of its own, only B_ext along z, and v_x(x) only."""
    sim, wk = lattice_state(ieos=1, polyk=1e-4, B_external=tuple(BEXT))   # 1: isothermal
    p = sim.state.particles
    p.vxyz[0] = -AV * np.sin(K * p.xyz[0])
    sim.initialise()
    return sim, wk


def test_external_field_alone_is_the_initial_field_and_gets_the_compression_term():
    sim, wk = compressing_lattice()
    p = sim.state.particles
    assert np.array_equal(p.Bxyz, np.broadcast_to(BEXT[:, None], p.Bxyz.shape))
    # (B.grad)v = B_z dv/dz = 0 exactly, so d(B/rho)/dt = 0 and d(Bevol)/dt = -B_ext div v/rho;
    # on the lattice SPH's div v is W~(kh) times the exact -AV k cos(kx)
    expect = -BEXT[2] * wk * (-AV * K * np.cos(K * p.xyz[0])) / p.rho
    assert max_rel(p.dBevoldt[2], expect) < 1e-3
    assert np.abs(p.dBevoldt[:2]).max() < 1e-12 * np.abs(expect).max()


def test_compression_across_an_external_field_freezes_the_flux():
    """Compression perpendicular to B: B/rho stays constant for every particle (B ~ rho)."""
    sim, _ = compressing_lattice()
    p = sim.state.particles
    b_over_rho0 = dict(zip(p.iorig, p.Bxyz[2] / p.rho))
    rho0 = p.rho.copy()
    t = 0.0
    while t < 0.6:
        dt = min(sim.state.dt_next, 0.6 - t)
        sim.step(dt)
        t += dt
    p = sim.state.particles
    ratio = p.Bxyz[2] / p.rho / np.array([b_over_rho0[i] for i in p.iorig])
    assert p.rho.max() > 1.4 * rho0.max()                    # measured 1.52
    # measured 3.2e-4: the summation density and the integrated SPH div v differ slightly;
    # without the -B_ext div v/rho term B would stay B_ext and the ratio fall to 1/1.52
    assert np.abs(ratio - 1.0).max() < 1e-3, np.abs(ratio - 1.0).max()
    assert np.abs(p.Bxyz[:2]).max() < 1e-6 * BEXT[2]

# ----------------------------------------------------------------------------- sink-infall floor
# The floor on c_h of gas falling onto a sink (mhd.cleaning.infall, starsph/mhd/infall.py), on a
# manufactured flow: radial infall at a known speed onto a moving sink, seen across the periodic
# boundary.  Then, in the force loop: the psi equation uses c_h = max(fast + compression term,
# floor), the Courant step includes it, and the cleaning with such a c_h still exchanges energy
# exactly between E_mag and E_psi and removes exactly sum m psi^2 c_h/(h rho) (the psi/c_h
# formulation, Tricco, Price & Bate 2016, eq. 13).

def test_infall_floor_on_a_radial_infall_seen_across_the_periodic_boundary():
    """v = U - V rhat about a sink at (0.95, 0.5, 0.5) moving at U in a unit periodic box:
    floor = f V for d <= k r_acc, f V (2 - d/(k r_acc)) out to 2 k r_acc, 0 beyond, and 0
    for gas moving outwards."""
    rng = np.random.default_rng(5)
    n = 4000
    sink = np.array([0.95, 0.5, 0.5])
    U = np.array([0.3, -0.2, 0.1])
    rel = rng.uniform(-0.45, 0.45, size=(3, n))             # separation, no image ambiguity
    xyz = (sink[:, None] + rel) % 1.0                        # many wrap across x = 1
    d = np.sqrt(np.sum(rel**2, axis=0))
    speed = 1.0 + rng.uniform(size=n)
    sign = np.where(rng.uniform(size=n) < 0.8, -1.0, 1.0)   # 80 % infall, 20 % outflow
    vxyz = U[:, None] + sign * speed * rel / d
    f, k, racc = 1.7, 3.0, 0.04
    out = np.full(n, np.nan)
    infall_floor(xyz, vxyz, sink[:, None], U[:, None], np.array([racc]), f, k,
                 np.ones(3), out)
    x = d / (k * racc)
    taper = np.clip(2.0 - x, 0.0, 1.0)
    expect = np.where(sign < 0, f * speed * taper, 0.0)
    assert np.any(x < 1) and np.any((x > 1) & (x < 2)) and np.any(x > 2)
    assert np.any((xyz[0] < 0.5) & (x < 2))                 # images across x = 1 are used
    assert np.allclose(out, expect, rtol=1e-12, atol=1e-14)


def test_infall_floor_takes_the_largest_over_sinks_and_ignores_open_axes():
    xyz = np.array([[0.0], [0.0], [0.0]])
    vxyz = np.array([[1.0], [0.0], [0.0]])                  # towards +x
    sxyz = np.array([[1.0, -0.5], [0.0, 0.0], [0.0, 0.0]])  # one ahead at 1, one behind at 0.5
    svxyz = np.zeros((3, 2))
    out = np.zeros(1)
    infall_floor(xyz, vxyz, sxyz, svxyz, np.array([0.5, 0.5]), 2.0, 2.0, np.zeros(3), out)
    assert out[0] == pytest.approx(2.0)                     # only the sink it falls onto
    infall_floor(xyz, vxyz, sxyz, svxyz, np.array([0.4, 0.5]), 2.0, 2.0, np.zeros(3), out)
    assert out[0] == pytest.approx(2.0 * (2.0 - 1.0 / 0.8))   # tapered: d = 1.25 k r_acc
    # in a box of side 1.2 periodic along x the sink ahead is nearer behind, at 0.2: outflow
    infall_floor(xyz, vxyz, sxyz[:, :1], svxyz[:, :1], np.array([0.5]), 2.0, 2.0,
                 np.array([1.2, 0.0, 0.0]), out)
    assert out[0] == 0.0


def sink_in_lattice(infall, **kw):
    """The MHD lattice above with a massless sink at its centre (nothing but the floor sees
    it) and clean_infall = ``infall`` within 1.5 r_acc = 0.15."""
    sim, wk = lattice_state(clean_infall=infall, clean_infall_radius=1.5, **kw)
    sim.state.sinks = SinkSet.from_arrays(np.full((3, 1), 0.5), np.zeros((3, 1)), 0.0, 0.1)
    return sim, wk


def expected_ch(p, sinks, f, k, overclean=1.0, compression=2.0):
    """c_h from the particle data, written out here (docs/physics.md)."""
    fast = np.sqrt(p.cs**2 + np.sum(p.Bxyz**2, axis=0) / p.rho)
    ch = overclean * fast + compression * p.h * np.maximum(-p.divv, 0.0)
    rel = p.xyz - sinks.xyz
    rel -= np.rint(rel)                                      # unit periodic box
    d = np.sqrt(np.sum(rel**2, axis=0))
    vr = np.sum((p.vxyz - sinks.vxyz) * rel, axis=0) / d
    taper = np.clip(2.0 - d / (k * sinks.r_acc[0]), 0.0, 1.0)
    return np.maximum(ch, f * np.maximum(-vr, 0.0) * taper)


def test_psi_equation_and_courant_step_use_the_infall_floor():
    sigma = 0.4
    sim, _ = sink_in_lattice(8.0, clean_sigma=sigma, overclean=1.5)
    p = sim.state.particles
    rel = p.xyz - 0.5
    d = np.sqrt(np.sum(rel**2, axis=0))
    p.vxyz[:] = -2.0 * rel / np.maximum(d, 1e-3)             # infall at 2
    p = evaluate(sim, B=perturbed_field, psi=lambda x, y, z: 1e-3 * np.sin(K * y))
    ch = expected_ch(p, sim.state.sinks, 8.0, 1.5, overclean=1.5)
    base = 1.5 * np.sqrt(p.cs**2 + np.sum(p.Bxyz**2, axis=0) / p.rho) \
        + 2.0 * p.h * np.maximum(-p.divv, 0.0)
    assert np.sum(ch > 1.01 * base) > 0.05 * p.n            # the floor sets c_h there
    expected = -ch * p.divB - p.psi * sigma * ch / p.h - 0.5 * p.psi * p.divv
    assert np.allclose(p.dpsidt, expected, rtol=1e-12, atol=0)
    dt = sim.timestep.by_name["Courant/force"].dt
    assert np.all(dt <= sim.phys.c_cour * p.h / ch * (1 + 1e-12))


def test_cleaning_with_the_infall_floor_conserves_and_dissipates_exactly():
    """Random, strongly magnetised moving state with a sink, the floor raising c_h on part of
    the gas: the hyperbolic part conserves E_kin + E_th + E_mag + E_psi to round-off and the
    parabolic part removes exactly sum m psi^2 c_h/(h rho)."""
    sim, _ = sink_in_lattice(10.0, ncell=8, clean_sigma=0.0)
    p = random_state(sim)
    ch = expected_ch(p, sim.state.sinks, 10.0, 1.5)
    base = np.sqrt(p.cs**2 + np.sum(p.Bxyz**2, 0) / p.rho) \
        + 2.0 * p.h * np.maximum(-p.divv, 0.0)
    assert np.sum(ch > 1.01 * base) > 10                     # the floor sets c_h there
    ekin, eth, emag, epsi, scale = energy_rates(p)
    assert abs(ekin + eth + emag + epsi) < 1e-13 * scale, (ekin, eth, emag, epsi)
    sim, _ = sink_in_lattice(10.0, ncell=8, clean_sigma=1.0)
    p = random_state(sim)
    ch = expected_ch(p, sim.state.sinks, 10.0, 1.5)
    ekin, eth, emag, epsi, scale = energy_rates(p)
    removed = -np.sum(p.m * p.psi**2 * ch / (p.h * p.rho))
    assert ekin + eth + emag + epsi == pytest.approx(removed, rel=1e-10)
