"""Tests of the exact reference solutions in starsph.exact.

Reference numbers: Sod star states and wave speeds from an exact Riemann solution (Toro 2009,
ch. 4) computed independently of this solver (for gamma = 1.4 they agree with the values
hard-coded in Athena++'s src/pgen/shock_tube.cpp), the Sedov-Taylor constants xi0 of the
similarity solution (Sedov 1959; 1.15167 and 1.0328 for spherical blasts at gamma = 5/3 and
1.4 are the classical values), plus Toro (2009) table 4.3 for his tests 2-5.
"""
import math

import numpy as np
import pytest

from starsph.exact import riemann, sedov
from starsph.exact import sample, star_state

SOD = dict(rhoL=1.0, uL=0.0, pL=1.0, rhoR=0.125, uR=0.0, pR=0.1)
SOD_REVERSED = dict(rhoL=0.125, uL=0.0, pL=0.1, rhoR=1.0, uR=0.0, pR=1.0)

# independent exact solution: gamma -> (p*, u*, rho*L, rho*R, head, tail, contact, shock speeds,
# positions at t = 0.2 of head, tail, contact, shock)
SOD_REFERENCE = {
    1.4: dict(p_star=0.303130, u_star=0.927453, rho_star_L=0.426319, rho_star_R=0.265574,
              speeds=(-1.183216, -0.070273, 0.927453, 1.752156),
              positions=(-0.23664, -0.01405, 0.18549, 0.35043)),
    5.0 / 3.0: dict(p_star=0.293945, u_star=0.841195, rho_star_L=0.479689, rho_star_R=0.229806,
                    speeds=(-1.290994, -0.169401, 0.841195, 1.844473),
                    positions=(-0.25820, -0.03388, 0.16824, 0.36889)),
}


# ----------------------------------------------------------------------------------------------
# Riemann solver: reference star states and wave speeds
# ----------------------------------------------------------------------------------------------

@pytest.mark.parametrize("gamma", sorted(SOD_REFERENCE))
def test_sod_star_state_matches_validation_table(gamma):
    ref = SOD_REFERENCE[gamma]
    star = star_state(**SOD, gamma=gamma)
    assert star["left_wave"] == "rarefaction" and star["right_wave"] == "shock"
    for key in ("p_star", "u_star", "rho_star_L", "rho_star_R"):
        assert star[key] == pytest.approx(ref[key], rel=1e-5), key
    speeds = star["speeds"]
    computed = (speeds["left_head"], speeds["left_tail"], speeds["contact"], speeds["right_shock"])
    assert set(speeds) == {"left_head", "left_tail", "contact", "right_shock"}
    assert computed == pytest.approx(ref["speeds"], rel=1e-5)


@pytest.mark.parametrize("gamma", sorted(SOD_REFERENCE))
def test_sod_wave_positions_at_t02(gamma):
    """Positions x = s t (quoted to 5 decimals, so compared to half a unit in the last place),
    and the sampled profile does jump there."""
    t = 0.2
    speeds = star_state(**SOD, gamma=gamma)["speeds"]
    names = ("left_head", "left_tail", "contact", "right_shock")
    positions = [speeds[name] * t for name in names]
    assert positions == pytest.approx(SOD_REFERENCE[gamma]["positions"], abs=5e-6)

    dx = 1e-9
    rho_minus, u_minus, p_minus = sample(np.array(positions) - dx, t, 0.0, **SOD, gamma=gamma)
    rho_plus, u_plus, p_plus = sample(np.array(positions) + dx, t, 0.0, **SOD, gamma=gamma)
    star = star_state(**SOD, gamma=gamma)
    # head and tail: weak discontinuities (continuous values)
    assert rho_minus[:2] == pytest.approx(rho_plus[:2], rel=1e-7)
    # contact: density jumps, u and p continuous
    assert rho_minus[2] == pytest.approx(star["rho_star_L"], rel=1e-12)
    assert rho_plus[2] == pytest.approx(star["rho_star_R"], rel=1e-12)
    assert (u_minus[2], p_minus[2]) == pytest.approx((u_plus[2], p_plus[2]), rel=1e-12)
    # shock: star state behind, undisturbed right state ahead
    assert (rho_minus[3], u_minus[3], p_minus[3]) == pytest.approx(
        (star["rho_star_R"], star["u_star"], star["p_star"]), rel=1e-12)
    assert (rho_plus[3], u_plus[3], p_plus[3]) == (SOD["rhoR"], SOD["uR"], SOD["pR"])


def test_gandalf_adsod_variant_star_state():
    """The Sod variant of GANDALF's tests/hydro_tests/test_adsod.py (rho_R = 0.25,
    P_R = 0.1975, gamma = 1.4), star state from an independent exact solution."""
    star = star_state(1.0, 0.0, 1.0, 0.25, 0.0, 0.1975, 1.4)
    assert star["p_star"] == pytest.approx(0.442968, rel=1e-5)
    assert star["u_star"] == pytest.approx(0.649656, rel=1e-5)
    assert star["rho_star_L"] == pytest.approx(0.558996, rel=1e-5)
    assert star["rho_star_R"] == pytest.approx(0.438477, rel=1e-5)
    assert star["speeds"]["right_shock"] == pytest.approx(1.511372, rel=1e-5)


# Toro (2009) table 4.3 (gamma = 1.4): (left state, right state, p*, u*, rho*L, rho*R, waves)
TORO_TESTS = {
    "test2_123": ((1.0, -2.0, 0.4), (1.0, 2.0, 0.4), 0.00189, 0.0, 0.02185, 0.02185,
                  ("rarefaction", "rarefaction")),
    "test3_left_blast": ((1.0, 0.0, 1000.0), (1.0, 0.0, 0.01), 460.894, 19.5975, 0.57506,
                         5.99924, ("rarefaction", "shock")),
    "test4_right_blast": ((1.0, 0.0, 0.01), (1.0, 0.0, 100.0), 46.0950, -6.19633, 5.99242,
                          0.57511, ("shock", "rarefaction")),
    "test5_two_shocks": ((5.99924, 19.5975, 460.894), (5.99242, -6.19633, 46.0950), 1691.64,
                         8.68975, 14.2823, 31.0426, ("shock", "shock")),
}


@pytest.mark.parametrize("name", sorted(TORO_TESTS))
def test_toro_table_4_3(name):
    left, right, p_star, u_star, rho_star_L, rho_star_R, waves = TORO_TESTS[name]
    star = star_state(*left, *right, 1.4)
    computed = (star["p_star"], star["u_star"], star["rho_star_L"], star["rho_star_R"])
    assert computed == pytest.approx((p_star, u_star, rho_star_L, rho_star_R), rel=1e-5, abs=5e-6)
    assert (star["left_wave"], star["right_wave"]) == waves


# ----------------------------------------------------------------------------------------------
# Riemann solver: conservation, symmetry and sampling behaviour
# ----------------------------------------------------------------------------------------------

CONSERVATION_CASES = {
    "sod_1.4": (tuple(SOD.values()), 1.4, 0.2),
    "sod_5/3": (tuple(SOD.values()), 5.0 / 3.0, 0.2),
    "sod_reversed": (tuple(SOD_REVERSED.values()), 1.4, 0.2),
    "toro_123": ((1.0, -2.0, 0.4, 1.0, 2.0, 0.4), 1.4, 0.15),
    "toro_left_blast": ((1.0, 0.0, 1000.0, 1.0, 0.0, 0.01), 1.4, 0.012),
    "toro_two_shocks": ((5.99924, 19.5975, 460.894, 5.99242, -6.19633, 46.0950), 1.4, 0.035),
    "moving_sod_5/3": ((1.0, 0.75, 1.0, 0.125, 0.75, 0.1), 5.0 / 3.0, 0.2),
}


def _conserved(rho, u, p, gamma):
    return np.array([rho, rho * u, p / (gamma - 1.0) + 0.5 * rho * u**2])


def _flux(rho, u, p, gamma):
    energy = p / (gamma - 1.0) + 0.5 * rho * u**2
    return np.array([rho * u, rho * u**2 + p, u * (energy + p)])


def _integrate_piecewise(func, breakpoints, subintervals=40, order=16):
    """Composite Gauss-Legendre quadrature of func(x) -> (n, len(x)) over each smooth piece."""
    nodes, weights = np.polynomial.legendre.leggauss(order)
    total = 0.0
    for a, b in zip(breakpoints[:-1], breakpoints[1:]):
        edges = np.linspace(a, b, subintervals + 1)
        half = 0.5 * np.diff(edges)[:, None]
        x = (0.5 * (edges[:-1] + edges[1:]))[:, None] + half * nodes[None, :]
        values = func(x.ravel())
        total = total + np.sum(values * (half * weights[None, :]).ravel(), axis=-1)
    return total


@pytest.mark.parametrize("case", sorted(CONSERVATION_CASES))
def test_sample_conserves_mass_momentum_energy(case):
    (rhoL, uL, pL, rhoR, uR, pR), gamma, t = CONSERVATION_CASES[case]
    x0 = 0.1
    star = star_state(rhoL, uL, pL, rhoR, uR, pR, gamma)
    wave_positions = sorted(x0 + np.array(list(star["speeds"].values())) * t)
    a, b = wave_positions[0] - 0.3, wave_positions[-1] + 0.3

    def conserved_at_t(x):
        return _conserved(*sample(x, t, x0, rhoL, uL, pL, rhoR, uR, pR, gamma), gamma)

    integral_t = _integrate_piecewise(conserved_at_t, [a] + wave_positions + [b])
    initial = (_conserved(rhoL, uL, pL, gamma) * (x0 - a)
               + _conserved(rhoR, uR, pR, gamma) * (b - x0))
    boundary_flux = _flux(rhoR, uR, pR, gamma) - _flux(rhoL, uL, pL, gamma)
    expected = initial - t * boundary_flux
    scale = np.abs(initial) + t * (np.abs(_flux(rhoL, uL, pL, gamma))
                                   + np.abs(_flux(rhoR, uR, pR, gamma)))
    assert np.all(np.abs(integral_t - expected) <= 1e-9 * scale), (integral_t, expected)

    # the same with plain fine uniform (midpoint) sampling: each discontinuity costs up to
    # |jump| dx/2, i.e. ~1e-7 relative for Sod and ~5e-6 for the pressure-ratio 1e5 blast
    n_cells = 2_000_000
    dx = (b - a) / n_cells
    x_mid = a + dx * (np.arange(n_cells) + 0.5)
    integral_uniform = conserved_at_t(x_mid).sum(axis=-1) * dx
    assert np.all(np.abs(integral_uniform - expected) <= 1e-5 * scale)


def test_reversed_sod_is_mirror_image():
    gamma, t = 1.4, 0.2
    x = np.random.default_rng(12345).uniform(-0.5, 0.5, 2001)
    rho, u, p = sample(x, t, 0.0, **SOD, gamma=gamma)
    rho_rev, u_rev, p_rev = sample(-x, t, 0.0, **SOD_REVERSED, gamma=gamma)
    np.testing.assert_allclose(rho_rev, rho, rtol=1e-12)
    np.testing.assert_allclose(u_rev, -u, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(p_rev, p, rtol=1e-12)

    star = star_state(**SOD, gamma=gamma)
    star_rev = star_state(**SOD_REVERSED, gamma=gamma)
    assert star_rev["p_star"] == pytest.approx(star["p_star"], rel=1e-13)
    assert star_rev["u_star"] == pytest.approx(-star["u_star"], rel=1e-13)
    assert star_rev["rho_star_L"] == pytest.approx(star["rho_star_R"], rel=1e-13)
    assert star_rev["rho_star_R"] == pytest.approx(star["rho_star_L"], rel=1e-13)
    assert (star_rev["left_wave"], star_rev["right_wave"]) == ("shock", "rarefaction")
    s, s_rev = star["speeds"], star_rev["speeds"]
    assert s_rev["left_shock"] == pytest.approx(-s["right_shock"], rel=1e-13)
    assert s_rev["right_head"] == pytest.approx(-s["left_head"], rel=1e-13)
    assert s_rev["right_tail"] == pytest.approx(-s["left_tail"], rel=1e-13)


def test_galilean_invariance():
    """Adding a uniform velocity V shifts the solution by V t."""
    gamma, t, V = 5.0 / 3.0, 0.2, 0.6
    x = np.linspace(-0.45, 0.45, 901) + 1e-4
    rho, u, p = sample(x, t, 0.0, **SOD, gamma=gamma)
    moving = dict(SOD, uL=SOD["uL"] + V, uR=SOD["uR"] + V)
    rho_m, u_m, p_m = sample(x + V * t, t, 0.0, **moving, gamma=gamma)
    np.testing.assert_allclose(rho_m, rho, rtol=1e-10)
    np.testing.assert_allclose(u_m, u + V, rtol=1e-10)
    np.testing.assert_allclose(p_m, p, rtol=1e-10)


def test_rarefaction_fan_is_isentropic_and_sonic_point():
    gamma, t = 1.4, 0.2
    speeds = star_state(**SOD, gamma=gamma)["speeds"]
    x = np.linspace(speeds["left_head"] * t, speeds["left_tail"] * t, 101)[1:-1]
    rho, u, p = sample(x, t, 0.0, **SOD, gamma=gamma)
    np.testing.assert_allclose(p / rho**gamma, SOD["pL"] / SOD["rhoL"] ** gamma, rtol=1e-12)
    # Riemann invariant u + 2c/(gamma-1) is constant through the left fan, and u - c = x/t
    c = np.sqrt(gamma * p / rho)
    np.testing.assert_allclose(u + 2.0 * c / (gamma - 1.0),
                               2.0 * math.sqrt(gamma) / (gamma - 1.0), rtol=1e-12)
    np.testing.assert_allclose(u - c, x / t, rtol=1e-10, atol=1e-13)


def test_sample_shapes_scalars_and_t0():
    x = np.linspace(-0.5, 0.5, 12).reshape(3, 4)
    rho, u, p = sample(x, 0.1, 0.0, **SOD, gamma=1.4)
    assert rho.shape == u.shape == p.shape == (3, 4)
    rho0, u0, p0 = sample(x, 0.0, 0.0, **SOD, gamma=1.4)
    left = x < 0.0
    np.testing.assert_array_equal(rho0, np.where(left, 1.0, 0.125))
    np.testing.assert_array_equal(u0, 0.0)
    np.testing.assert_array_equal(p0, np.where(left, 1.0, 0.1))
    rho_s, u_s, p_s = sample(0.25, 0.2, 0.0, **SOD, gamma=1.4)  # between contact and shock
    assert np.ndim(rho_s) == 0
    star = star_state(**SOD, gamma=1.4)
    assert (float(rho_s), float(u_s), float(p_s)) == pytest.approx(
        (star["rho_star_R"], star["u_star"], star["p_star"]), rel=1e-14)


@pytest.mark.parametrize("bad, message", [
    (dict(rhoL=0.0), "density"),
    (dict(rhoR=-1.0), "density"),
    (dict(pL=0.0), "pressure"),
    (dict(pR=-0.1), "pressure"),
    (dict(uL=-10.0, uR=10.0), "vacuum"),
    (dict(rhoL=float("nan")), "finite"),
])
def test_riemann_rejects_invalid_states(bad, message):
    state = dict(SOD, **bad)
    with pytest.raises(ValueError, match=message):
        star_state(**state, gamma=1.4)
    with pytest.raises(ValueError, match=message):
        sample(np.zeros(3), 0.1, 0.0, **state, gamma=1.4)


def test_riemann_vacuum_threshold_and_other_errors():
    gamma = 1.4
    cL = math.sqrt(gamma * 0.4 / 1.0)
    critical = 2.0 / (gamma - 1.0) * 2.0 * cL          # 2/(gamma-1)(cL + cR), equal states
    with pytest.raises(ValueError, match="vacuum"):
        star_state(1.0, -0.5 * critical, 0.4, 1.0, 0.5 * critical, 0.4, gamma)
    star = star_state(1.0, -0.49 * critical, 0.4, 1.0, 0.49 * critical, 0.4, gamma)
    assert 0.0 < star["p_star"] < 1e-6
    with pytest.raises(ValueError, match="gamma"):
        star_state(**SOD, gamma=1.0)
    with pytest.raises(ValueError, match="t must be"):
        sample(0.0, -0.1, 0.0, **SOD, gamma=1.4)


# ----------------------------------------------------------------------------------------------
# Sedov-Taylor
# ----------------------------------------------------------------------------------------------

# xi0 of the similarity solution, computed independently (Sedov 1959, ch. IV)
XI0_REFERENCE = {(5.0 / 3.0, 3): 1.15167, (1.4, 3): 1.03278, (5.0 / 3.0, 2): 1.15379,
                 (1.4, 2): 1.00402, (5.0 / 3.0, 1): 1.18371, (1.4, 1): 0.97543}
SEDOV_CASES = sorted(XI0_REFERENCE)
SPHERE_AREA = {1: 1.0, 2: 2.0 * math.pi, 3: 4.0 * math.pi}   # planar: both sides integrated


@pytest.mark.parametrize("gamma, j", SEDOV_CASES)
def test_sedov_xi0_table(gamma, j):
    assert sedov.sedov_xi0(gamma, j) == pytest.approx(XI0_REFERENCE[(gamma, j)], rel=1e-4)


def test_sedov_shock_radius_examples():
    assert sedov.shock_radius(0.05) == pytest.approx(0.34747, rel=1e-4)
    assert sedov.shock_radius(0.1) == pytest.approx(0.45849, rel=1e-4)
    assert sedov.shock_radius(0.1, j=2) == pytest.approx(0.36486, rel=1e-4)
    radii = sedov.shock_radius(np.array([0.0, 0.05, 0.1]))
    assert radii.shape == (3,) and radii[0] == 0.0
    # R_s scales as (E t^2/rho0)^(1/(j+2))
    assert sedov.shock_radius(0.1, E=8.0, rho0=2.0, gamma=1.4, j=1) == pytest.approx(
        sedov.shock_radius(0.1, gamma=1.4, j=1) * 4.0 ** (1.0 / 3.0), rel=1e-13)
    # strong-shock jumps at t = 0.1 (3D, gamma = 5/3): v_s = (2/5) R_s/t = 1.834,
    # P_post = 2 rho0 v_s^2/(gamma + 1) = 2.5225
    rho, v, p = sedov.profile(sedov.shock_radius(0.1), 0.1)
    assert float(rho) == pytest.approx(4.0, rel=1e-12)
    assert float(p) == pytest.approx(2.5225, rel=1e-4)
    assert float(v) * (5.0 / 3.0 + 1.0) / 2.0 == pytest.approx(1.834, rel=1e-3)


def _radial_integrals(gamma, j, t, E, rho0):
    """(mass, energy) inside the shock from composite Gauss-Legendre quadrature of the profile."""
    radius = sedov.shock_radius(t, E, rho0, gamma, j)
    nodes, weights = np.polynomial.legendre.leggauss(20)
    edges = radius * np.linspace(0.0, 1.0, 401) ** 0.5     # finer towards the shock
    half = 0.5 * np.diff(edges)[:, None]
    r = ((0.5 * (edges[:-1] + edges[1:]))[:, None] + half * nodes).ravel()
    w = (half * weights).ravel() * SPHERE_AREA[j] * r ** (j - 1)
    if j == 1:                                           # signed coordinate, both sides
        r, w = np.concatenate([-r, r]), np.concatenate([w, w])
    rho, v, p = sedov.profile(r, t, E, rho0, gamma, j)
    mass = np.sum(w * rho)
    energy = np.sum(w * (0.5 * rho * v**2 + p / (gamma - 1.0)))
    return radius, mass, energy


@pytest.mark.parametrize("gamma, j", SEDOV_CASES)
def test_sedov_profile_energy_and_mass(gamma, j):
    t, E, rho0 = 0.07, 2.5, 0.8
    radius, mass, energy = _radial_integrals(gamma, j, t, E, rho0)
    assert energy == pytest.approx(E, rel=1e-6)     # brief asks 1e-3; we reach ~1e-12
    swept_mass = rho0 * SPHERE_AREA[j] * radius**j / j * (2.0 if j == 1 else 1.0)
    assert mass == pytest.approx(swept_mass, rel=1e-6)


@pytest.mark.parametrize("gamma, j", SEDOV_CASES)
def test_sedov_jump_conditions(gamma, j):
    t, E, rho0 = 0.1, 1.0, 1.0
    radius = sedov.shock_radius(t, E, rho0, gamma, j)
    shock_speed = 2.0 / (j + 2.0) * radius / t
    r = radius * np.array([1.0 - 1e-9, 1.0, 1.0 + 1e-9, 2.0])
    rho, v, p = sedov.profile(r, t, E, rho0, gamma, j)
    post = np.array([rho0 * (gamma + 1.0) / (gamma - 1.0), 2.0 * shock_speed / (gamma + 1.0),
                     2.0 * rho0 * shock_speed**2 / (gamma + 1.0)])
    for k in (0, 1):
        np.testing.assert_allclose([rho[k], v[k], p[k]], post, rtol=1e-7)
    np.testing.assert_array_equal(rho[2:], rho0)
    np.testing.assert_array_equal(v[2:], 0.0)
    np.testing.assert_array_equal(p[2:], 0.0)
    # Rankine-Hugoniot in the shock frame (cold upstream): mass, momentum, energy fluxes
    rho1, v1, p1 = rho[1], v[1], p[1]
    w1 = shock_speed - v1
    assert rho1 * w1 == pytest.approx(rho0 * shock_speed, rel=1e-12)
    assert rho1 * w1**2 + p1 == pytest.approx(rho0 * shock_speed**2, rel=1e-12)
    enthalpy1 = gamma / (gamma - 1.0) * p1 / rho1
    assert enthalpy1 + 0.5 * w1**2 == pytest.approx(0.5 * shock_speed**2, rel=1e-12)


@pytest.mark.parametrize("gamma, j", SEDOV_CASES)
def test_sedov_centre_and_shape(gamma, j):
    t = 0.1
    radius = sedov.shock_radius(t, gamma=gamma, j=j)
    r = radius * np.array([0.0, 1e-12, 1e-3, 0.3, 0.6, 0.9, 1.0])
    rho, v, p = sedov.profile(r, t, gamma=gamma, j=j)
    assert rho[0] == 0.0 and v[0] == 0.0 and p[0] > 0.0
    assert np.all(np.diff(rho) > 0.0)
    assert np.all(np.diff(v) > 0.0)
    assert np.all(np.diff(p) >= -1e-12 * p[0])          # p is flat (to rounding) near the centre
    assert p[0] < 0.5 * p[-1]
    # v -> r/((j+2) gamma t) * 2 at the centre (F -> 1/gamma)
    assert v[2] == pytest.approx(2.0 / (j + 2.0) * r[2] / t / gamma, rel=1e-6)
    if j == 1:   # planar: odd velocity, even density and pressure
        rho_m, v_m, p_m = sedov.profile(-r, t, gamma=gamma, j=j)
        np.testing.assert_array_equal(rho_m, rho)
        np.testing.assert_array_equal(v_m, -v)
        np.testing.assert_array_equal(p_m, p)


@pytest.mark.parametrize("call, message", [
    (lambda: sedov.sedov_xi0(1.0), "gamma"),
    (lambda: sedov.sedov_xi0(1.4, j=4), "geometry"),
    (lambda: sedov.sedov_xi0(8.0, j=3), "gamma < 7"),
    (lambda: sedov.shock_radius(-1.0), "t must be"),
    (lambda: sedov.shock_radius(0.1, E=0.0), "E must be"),
    (lambda: sedov.profile(0.1, 0.0), "t must be"),
    (lambda: sedov.profile(-0.1, 0.1, j=3), "r must be"),
    (lambda: sedov.profile(0.1, 0.1, rho0=-1.0), "rho0 must be"),
])
def test_sedov_rejects_invalid_input(call, message):
    with pytest.raises(ValueError, match=message):
        call()
