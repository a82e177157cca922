"""Cloud initial conditions: turbulent velocity fields (starsph.ics.turbulence), uniform
spheres and their magnetisation (starsph.ics.sphere), checked against the papers' numbers
(Bate, Bonnell & Bromm 2003; Price & Bate 2008; Federrath et al. 2010; Mouschovias &
Spitzer 1976) and analytic properties."""
import math

import astropy.constants as ac
import astropy.units as u
import numpy as np
import pytest

from starsph.ics.sphere import (critical_mass_to_flux_cgs, critical_mass_to_flux_code,
                                free_fall_time, mass_to_flux_from_field, plasma_beta,
                                sphere_in_box, uniform_field_from_mass_to_flux, uniform_sphere,
                                uniform_sphere_egrav)
from starsph.ics.turbulence import (interpolate_periodic, kinetic_energy, normalise_to_mach,
                                    normalise_to_virial, rms_velocity, spectrum_slope,
                                    turbulent_velocities, turbulent_velocity_grid)
from starsph.units import CodeUnits

G_CGS = ac.G.cgs.value
MSUN = ac.M_sun.cgs.value
PC = u.pc.to(u.cm)
# The BBB03 / Price & Bate (2008) cloud: 50 Msun, diameter 0.375 pc, 10 K
M_CLOUD = 50 * MSUN
R_CLOUD = 0.1875 * PC
RHO_CLOUD = M_CLOUD / (4.0 / 3.0 * math.pi * R_CLOUD**3)
CS_10K = math.sqrt(ac.k_B.cgs.value * 10.0 / (2.46 * ac.m_p.cgs.value))   # mu_gas = 2.46
UNITS = CodeUnits.from_quantities("0.1 pc", "1 Msun")


def spectral_parts(grid):
    """Fourier modes v_k and wavevectors (unit-free integers) of a (3, n, n, n) grid."""
    n = grid.shape[1]
    vk = np.fft.fftn(grid, axes=(1, 2, 3))
    k1 = np.fft.fftfreq(n, d=1.0 / n)
    kx, ky, kz = np.meshgrid(k1, k1, k1, indexing="ij")
    return vk, (kx, ky, kz)


# ------------------------------------------------------------------------------------------
# turbulence
# ------------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def solenoidal_grid():
    return turbulent_velocity_grid(64, power_index=-4.0, solenoidal_fraction=1.0, seed=1)


@pytest.mark.parametrize("power_index", [-4.0, -6.0])
def test_spectrum_slope(solenoidal_grid, power_index):
    """P(k) = <|v_k|^2> ∝ k^-4 (BBB03; Bate 2009 also ran k^-6): the fitted slope over
    2 <= |k| <= 24 of a 64^3 field matches within 0.05 (measured -3.985 for seed 1;
    -4.006 and -4.007 for seeds 2 and 3)."""
    grid = solenoidal_grid if power_index == -4.0 else turbulent_velocity_grid(
        64, power_index=power_index, seed=1)
    slope = spectrum_slope(grid, 2.0, 24.0)
    assert slope == pytest.approx(power_index, abs=0.05)


def test_no_power_outside_kmin_kmax():
    grid = turbulent_velocity_grid(32, kmin=2, kmax=8, seed=3)
    vk, (kx, ky, kz) = spectral_parts(grid)
    kmag = np.sqrt(kx**2 + ky**2 + kz**2)
    power = np.sum(np.abs(vk) ** 2, axis=0)
    outside = (kmag < 2) | (kmag > 8)
    assert power[outside].max() < 1e-24 * power.max()
    assert np.abs(grid.mean(axis=(1, 2, 3))).max() < 1e-14


def test_solenoidal_field_is_divergence_free(solenoidal_grid):
    """zeta = 1: k . v_k = 0 to round-off for every mode."""
    vk, k = spectral_parts(solenoidal_grid)
    kdotv = np.abs(k[0] * vk[0] + k[1] * vk[1] + k[2] * vk[2])
    scale = np.sqrt(k[0] ** 2 + k[1] ** 2 + k[2] ** 2) * np.sqrt(np.sum(np.abs(vk) ** 2, 0))
    assert kdotv.max() < 1e-12 * scale.max()


def test_compressive_field_is_curl_free():
    """zeta = 0: k x v_k = 0 to round-off for every mode."""
    grid = turbulent_velocity_grid(48, solenoidal_fraction=0.0, seed=2)
    vk, k = spectral_parts(grid)
    curl = np.sqrt(np.abs(k[1] * vk[2] - k[2] * vk[1]) ** 2
                   + np.abs(k[2] * vk[0] - k[0] * vk[2]) ** 2
                   + np.abs(k[0] * vk[1] - k[1] * vk[0]) ** 2)
    scale = np.sqrt(k[0] ** 2 + k[1] ** 2 + k[2] ** 2) * np.sqrt(np.sum(np.abs(vk) ** 2, 0))
    assert curl.max() < 1e-12 * scale.max()


@pytest.mark.parametrize("zeta", [0.5, 0.25])
def test_mixture_power_ratio(zeta):
    """Compressive/total power = (1-zeta)^2 / (1 - 2 zeta + 3 zeta^2) (Federrath et al. 2010,
    section 2.1): 1/3 for the natural mixture zeta = 1/2.  A flat spectrum (power_index 0)
    weights all ~6e4 modes equally; with k^-4 the few k = 1, 2 modes dominate and the
    ratio of one realisation scatters by ~0.03."""
    grid = turbulent_velocity_grid(48, power_index=0.0, solenoidal_fraction=zeta, seed=4)
    vk, k = spectral_parts(grid)
    k2 = k[0] ** 2 + k[1] ** 2 + k[2] ** 2
    k2[0, 0, 0] = 1.0
    vpar2 = np.abs(k[0] * vk[0] + k[1] * vk[1] + k[2] * vk[2]) ** 2 / k2
    ratio = vpar2.sum() / np.sum(np.abs(vk) ** 2)
    expected = (1 - zeta) ** 2 / (1 - 2 * zeta + 3 * zeta**2)
    assert ratio == pytest.approx(expected, abs=0.005)


def test_trilinear_interpolation_periodic():
    n, L, lo = 32, 2.0, -1.0
    x = lo + np.arange(n) * L / n
    X, Y, Z = np.meshgrid(x, x, x, indexing="ij")
    f = np.stack([np.sin(2 * np.pi * (X - lo) / L), np.cos(2 * np.pi * (Y - lo) / L),
                  np.sin(2 * np.pi * (X + Z - 2 * lo) / L)])
    rng = np.random.default_rng(0)
    nodes = np.stack([X.ravel(), Y.ravel(), Z.ravel()])[:, ::97]
    np.testing.assert_allclose(interpolate_periodic(f, nodes, lo, L),
                               f.reshape(3, -1)[:, ::97], atol=1e-13)
    pts = rng.uniform(lo, lo + L, size=(3, 2000))
    exact = np.stack([np.sin(2 * np.pi * (pts[0] - lo) / L), np.cos(2 * np.pi * (pts[1] - lo) / L),
                      np.sin(2 * np.pi * (pts[0] + pts[2] - 2 * lo) / L)])
    got = interpolate_periodic(f, pts, lo, L)
    # trilinear error <= (2 pi dx / L)^2 / 8 per axis for a unit sine: 4.8e-3 per axis here
    assert np.abs(got - exact).max() < 2 * (2 * np.pi / n) ** 2 / 8 + 1e-12
    shifted = pts + np.array([[L], [-2 * L], [3 * L]])
    np.testing.assert_allclose(interpolate_periodic(f, shifted, lo, L), got, atol=1e-12)


def test_scaling_reaches_mach_and_virial_targets_exactly():
    rng = np.random.default_rng(5)
    v = rng.standard_normal((3, 5000))
    m = rng.uniform(0.5, 2.0, 5000)
    vm = normalise_to_mach(v, 6.4, 0.3, m)
    assert math.sqrt(np.sum(m * np.sum(vm**2, 0)) / m.sum()) / 0.3 == pytest.approx(6.4,
                                                                                     rel=1e-13)
    egrav = uniform_sphere_egrav(m.sum(), 1.0)
    vv = normalise_to_virial(v, m, 2.0, egrav)
    assert kinetic_energy(vv, m) == pytest.approx(abs(egrav), rel=1e-13)
    with pytest.raises(ValueError, match="rms_mach"):
        normalise_to_mach(v, -1.0, 0.3)
    with pytest.raises(ValueError, match="alpha_vir"):
        normalise_to_virial(v, m, float("nan"), egrav)


def test_bbb03_cloud_turbulence_normalisation():
    """E_kin = |E_grav| = (3/5) G M^2 / R for the 50 Msun, R = 0.1875 pc cloud gives
    v_rms = sqrt(6 G M / 5 R) = 1.173 km/s, Mach 6.40 at 10 K, mu = 2.46 (BBB03; Price &
    Bate 2008)."""
    n = 20000
    M = M_CLOUD / UNITS.umass
    R = R_CLOUD / UNITS.udist
    cloud = uniform_sphere(n, R, M, placement="random", seed=11)
    v = turbulent_velocities(cloud.xyz, -R, 2 * R, m=cloud.m, ngrid=32, seed=7)
    assert np.abs(cloud.m @ v.T).max() < 1e-12 * M          # no bulk motion
    v = normalise_to_virial(v, cloud.m, 2.0, uniform_sphere_egrav(M, R))
    assert kinetic_energy(v, cloud.m) == pytest.approx(0.6 * M**2 / R, rel=1e-12)
    vrms_kms = rms_velocity(v, cloud.m) * UNITS.uvel / 1e5
    assert vrms_kms == pytest.approx(1.173, rel=1e-3)
    assert vrms_kms * 1e5 / CS_10K == pytest.approx(6.40, rel=2e-3)


def test_turbulence_argument_errors():
    with pytest.raises(ValueError, match="ngrid"):
        turbulent_velocity_grid(33)
    with pytest.raises(ValueError, match="kmax"):
        turbulent_velocity_grid(16, kmax=9)
    with pytest.raises(ValueError, match="kmin"):
        turbulent_velocity_grid(16, kmin=0)
    with pytest.raises(ValueError, match="solenoidal_fraction"):
        turbulent_velocity_grid(16, solenoidal_fraction=1.5)


# ------------------------------------------------------------------------------------------
# spheres
# ------------------------------------------------------------------------------------------
@pytest.mark.parametrize("placement, kind", [("random", None), ("lattice", "close_packed"),
                                             ("lattice", "cubic")])
def test_uniform_sphere(placement, kind):
    n, R, M = 20000, 2.0, 3.0
    kw = {} if kind is None else {"lattice_kind": kind}
    s = uniform_sphere(n, R, M, placement=placement, seed=3, **kw)
    assert s.xyz.shape == (3, n) and s.m.shape == (n,)
    assert s.m.sum() == pytest.approx(M, rel=1e-14)
    assert np.abs(s.m @ s.xyz.T).max() / M < 1e-14 * R           # centre of mass at 0
    r = np.sqrt(np.sum(s.xyz**2, axis=0))
    assert r.max() <= R * 1.01                      # recentring shift is tiny
    assert r.max() >= R * 0.98
    rho0 = M / (4.0 / 3.0 * math.pi * R**3)
    assert s.rho_sphere == pytest.approx(rho0, rel=1e-14)
    # density of the inner half-radius sphere: n/8 = 2500 particles, Poisson sigma 1.9 %
    inner = np.sum(s.m[r < 0.5 * R]) / (4.0 / 3.0 * math.pi * (0.5 * R) ** 3)
    assert inner == pytest.approx(rho0, rel=0.06 if placement == "random" else 0.02)
    assert s.h == pytest.approx(1.2 * (M / n / rho0) ** (1.0 / 3.0), rel=1e-14)


def test_sphere_in_box_density_contrast():
    n, R, M = 4000, 1.0, 1.0
    for placement in ("random", "lattice"):
        s = sphere_in_box(n, R, M, density_contrast=30.0, placement=placement, seed=2)
        assert s.in_sphere.sum() == n
        # box side 4 R (a lattice's rounded to whole cells: within half a cell)
        assert s.box_side == pytest.approx(4.0 * R, rel=0 if placement == "random" else 0.05)
        assert np.all(np.abs(s.xyz[:, ~s.in_sphere]) <= 0.5 * s.box_side)
        r_med = np.sqrt(np.sum(s.xyz[:, ~s.in_sphere] ** 2, axis=0))
        assert r_med.min() > R
        vol_med = s.box_side ** 3 - 4.0 / 3.0 * math.pi * R**3
        rho_med = s.m[~s.in_sphere].sum() / vol_med
        assert s.rho_medium == pytest.approx(s.rho_sphere / 30.0, rel=1e-14)
        assert rho_med == pytest.approx(s.rho_sphere / 30.0, rel=0.005 if placement == "random"
                                        else 0.01)
        assert np.all(s.m == s.m[0])


def test_sphere_errors():
    with pytest.raises(ValueError, match="placement"):
        uniform_sphere(10, 1.0, 1.0, placement="glass")
    with pytest.raises(ValueError, match="radius"):
        uniform_sphere(10, -1.0, 1.0)
    with pytest.raises(ValueError, match="n = "):
        uniform_sphere(0, 1.0, 1.0)
    with pytest.raises(ValueError, match="density_contrast"):
        sphere_in_box(10, 1.0, 1.0, density_contrast=0.5)
    with pytest.raises(ValueError, match="box_size"):
        sphere_in_box(10, 1.0, 1.0, box_size=1.5)


def test_free_fall_time_of_the_cloud():
    """rho_0 = 1.226e-19 g/cm^3, t_ff = sqrt(3 pi / (32 G rho_0)) = 1.90e5 yr (BBB03: 50 Msun,
    diameter 0.375 pc)."""
    assert RHO_CLOUD == pytest.approx(1.226e-19, rel=1e-3)
    t_ff_yr = free_fall_time(RHO_CLOUD, G=G_CGS) / u.yr.to(u.s)
    assert t_ff_yr == pytest.approx(1.90e5, rel=3e-3)
    # the same in code units (G = 1)
    t_code = free_fall_time(RHO_CLOUD / UNITS.udens)
    assert t_code * UNITS.utime / u.yr.to(u.s) == pytest.approx(t_ff_yr, rel=1e-12)


# ------------------------------------------------------------------------------------------
# mass-to-flux ratio
# ------------------------------------------------------------------------------------------
def b0_gauss_by_hand(mu):
    """B_0 = M / (pi R^2 mu (M/Phi)_crit), (M/Phi)_crit = (0.53 / 3 pi) sqrt(5 / G) [Gaussian]."""
    crit = 0.53 / (3.0 * math.pi) * math.sqrt(5.0 / G_CGS)
    return M_CLOUD / (math.pi * R_CLOUD**2 * mu * crit)


def test_critical_mass_to_flux_constants():
    assert critical_mass_to_flux_code() == pytest.approx(2.0 / 3.0 * 0.53 * math.sqrt(5 / math.pi),
                                                         rel=1e-15)      # Phantom / sphNG
    # Gaussian -> mu_0 = 1 units: B_code = B_G / sqrt(4 pi), G = 1, so the code value is
    # sqrt(4 pi) (M/Phi)_crit,G sqrt(G) = 2 sqrt(pi) x 0.1257 = 0.4458
    assert critical_mass_to_flux_code() == pytest.approx(
        2.0 * math.sqrt(math.pi) * critical_mass_to_flux_cgs() * math.sqrt(G_CGS), rel=1e-14)
    assert critical_mass_to_flux_code() == pytest.approx(0.44575, rel=1e-4)
    # (0.53 / 3 pi) sqrt(5 / G) = 0.1257 G^-1/2 = 486.7 g G^-1 cm^-2 (Mouschovias & Spitzer 1976)
    assert critical_mass_to_flux_cgs() * math.sqrt(G_CGS) == pytest.approx(0.1257, rel=1e-3)
    assert critical_mass_to_flux_cgs() == pytest.approx(486.7, rel=1e-3)


@pytest.mark.parametrize("mu, b_uG, beta", [(20, 9.71, 10.96), (10, 19.43, 2.74),
                                            (5, 38.86, 0.685), (3, 64.76, 0.246)])
def test_price_bate_2008_field_strengths(mu, b_uG, beta):
    """B_0 of the 50 Msun, 0.375 pc cloud for mu = 20, 10, 5, 3 (and plasma beta at 10 K,
    mu_gas = 2.46): the code-unit result (G = mu_0 = 1) converted to gauss equals the
    hand computation in Gaussian units, and both equal the values parametrised here (hand-
    computed from the same formulas, beta = 8 pi P / B_0^2)."""
    M = M_CLOUD / UNITS.umass
    R = R_CLOUD / UNITS.udist
    b_code = uniform_field_from_mass_to_flux(M, R, mu)
    b_gauss = b_code * UNITS.umagfd
    assert b_gauss == pytest.approx(b0_gauss_by_hand(mu), rel=1e-10)
    assert b_gauss * 1e6 == pytest.approx(b_uG, rel=2e-3)
    assert mass_to_flux_from_field(M, R, b_code) == pytest.approx(mu, rel=1e-13)
    p_code = (CS_10K / UNITS.uvel) ** 2 * RHO_CLOUD / UNITS.udens
    assert plasma_beta(p_code, b_code) == pytest.approx(beta, rel=3e-3)
    # Gaussian check: beta = 8 pi P / B^2
    assert plasma_beta(p_code, b_code) == pytest.approx(
        8 * math.pi * CS_10K**2 * RHO_CLOUD / b0_gauss_by_hand(mu) ** 2, rel=1e-10)


def test_mass_to_flux_limits_and_errors():
    assert uniform_field_from_mass_to_flux(1.0, 1.0, math.inf) == 0.0
    assert mass_to_flux_from_field(1.0, 1.0, 0.0) == math.inf
    for bad in (0.0, -3.0, float("nan"), "strong"):
        with pytest.raises(ValueError, match="mass_to_flux"):
            uniform_field_from_mass_to_flux(1.0, 1.0, bad)


# -- rotation and the m = 2 perturbation (Boss & Bodenheimer 1979) -----------------------------
@pytest.mark.parametrize("m, amplitude", [(2, 0.1), (2, 0.5), (3, 0.3)])
def test_azimuthal_perturbation_gives_the_cosine_density(m, amplitude):
    """A uniform sample moved by the exact inverse of the azimuthal mass profile has density
    1 + A cos(m phi): its Fourier moments are <cos m phi> = A/2, <sin m phi> = 0 and no other
    low mode, within the sampling noise (sqrt(1/2N)); radii and z are untouched."""
    from starsph.problems.cloud import azimuthal_perturbation
    rng = np.random.default_rng(3)
    xyz = rng.uniform(-1, 1, (3, 400_000))
    xyz = xyz[:, np.sum(xyz**2, axis=0) < 1]               # a uniform ball: phi uniform
    n = xyz.shape[1]
    out = azimuthal_perturbation(xyz, m, amplitude)
    phi = np.arctan2(out[1], out[0])
    noise = 4 * math.sqrt(0.5 / n)
    assert np.mean(np.cos(m * phi)) == pytest.approx(amplitude / 2, abs=noise)
    assert abs(np.mean(np.sin(m * phi))) < noise
    for k in range(1, 2 * m + 2):
        if k != m:
            assert abs(np.mean(np.cos(k * phi))) < noise, k
    np.testing.assert_allclose(np.hypot(out[0], out[1]), np.hypot(xyz[0], xyz[1]), rtol=1e-14)
    assert np.array_equal(out[2], xyz[2])


def _cloud(*overrides):
    from starsph import driver
    from starsph.config import config_from_text, default_config, resolved_yaml
    cfg = config_from_text(resolved_yaml(default_config("cloud")), overrides=(
        "problem.n=3000", "problem.turbulence=null", "mhd.enabled=false",
        "problem.mass_to_flux=null", "problem.medium=null", *overrides))
    return cfg, driver.new_simulation(cfg).state


def test_rotation_from_beta_and_from_angular_velocity():
    """beta = E_rot/|E_grav| (Bate & Burkert 1997: 0.16) gives Omega^2 = 3 beta G M/R^3, and
    the particles' rotational energy over -3GM^2/5R is beta to the lattice's accuracy; an
    angular velocity in rad/s arrives unchanged."""
    cfg, st = _cloud("problem.rotation.beta=0.16")
    p, units = st.particles, st.units
    mass = p.m.sum()
    radius = 0.05 * PC / units.udist
    erot = 0.5 * np.sum(p.m * np.sum(p.vxyz**2, axis=0))
    assert erot / (0.6 * mass**2 / radius) == pytest.approx(0.16, rel=0.03)
    omega = p.vxyz[1] / np.where(p.xyz[0] != 0, p.xyz[0], np.inf)
    big = np.abs(p.xyz[0]) > 0.3 * radius
    np.testing.assert_allclose(omega[big], math.sqrt(3 * 0.16 * mass / radius**3), rtol=1e-12)
    np.testing.assert_allclose(p.vxyz[2], 0.0)
    cfg, st = _cloud("problem.rotation.angular_velocity=1.6e-12 rad/s")
    p = st.particles
    omega_code = 1.6e-12 * st.units.utime
    big = np.abs(p.xyz[0]) > 0.3 * radius
    np.testing.assert_allclose(p.vxyz[1][big] / p.xyz[0][big], omega_code, rtol=1e-12)


@pytest.mark.parametrize("override, message", [
    (("problem.rotation.beta=0.1", "problem.rotation.angular_velocity=1e-12 rad/s"),
     "exactly one of rotation.angular_velocity and rotation.beta"),
    (("problem.rotation.angular_velocity=1e-12 km/s",), "angular velocity"),
    (("problem.perturbation.amplitude=1.2",), "amplitude"),
])
def test_rotation_and_perturbation_errors(override, message):
    from starsph.config import ConfigError
    with pytest.raises(ConfigError, match=message):
        _cloud(*override)
