"""Tests of the softened tree self-gravity and the zeta term (starsph.gravity).

Every check is against an outside truth: Newton's law outside the kernel, the analytic
potential and binding energy -3GM^2/(5R) of a uniform sphere, direct O(N^2) summation of
the same pair law, Newton's third law (sum m a = 0), finite differences of the total
potential energy (with h fixed, with respect to h, and with h(x) from the density), and
energy conservation of a leapfrog integration.  G = 1 throughout.  The bounds below were set
from measured values (given in each test) with a margin of about 1.5-3x.
"""
import math

import numba
import numpy as np
import pytest

from starsph.density import density_pass
from starsph.tree.groups import Gas, KernelArgs
from starsph.gravity import (direct_gravity, grad_softening, node_quadrupoles, potential_energy,
                             softened_phi_force, tree_gravity, zeta_acceleration)
from starsph.kernels import grav_phi_force, kernel_info, softening_tables
from starsph.tree import build_tree, morton_order, update_node_h

KERNELS = ["cubic", "quintic", "wendland_c4"]


# ----------------------------------------------------------------------------------------------
# particle set-ups
# ----------------------------------------------------------------------------------------------

def uniform_sphere(rng, n, radius=1.0):
    r = radius * rng.random(n) ** (1.0 / 3.0)
    u = rng.standard_normal((3, n))
    u /= np.linalg.norm(u, axis=0)
    return np.ascontiguousarray(r * u)


def plummer_sphere(rng, n, a=1.0, rcut=10.0):
    """Plummer (1911) positions, by inverting M(<r) = r^3/(r^2 + a^2)^(3/2); cut at rcut*a."""
    radii = np.empty(0)
    while radii.size < n:
        x = rng.random(n)
        r = a / np.sqrt(x ** (-2.0 / 3.0) - 1.0)
        radii = np.concatenate((radii, r[r < rcut * a]))
    u = rng.standard_normal((3, n))
    u /= np.linalg.norm(u, axis=0)
    return np.ascontiguousarray(radii[:n] * u)


def lattice_sphere(nside):
    """Cubic lattice points inside a sphere, scaled so that the volume per point times N is the
    volume of the unit sphere (the sphere the lattice samples has radius 1)."""
    g = np.arange(nside) - 0.5 * (nside - 1)
    xyz = np.array(np.meshgrid(g, g, g, indexing="ij")).reshape(3, -1)
    xyz = xyz[:, np.sum(xyz ** 2, axis=0) <= (0.5 * (nside - 1)) ** 2]
    reff = (3.0 * xyz.shape[1] / (4.0 * math.pi)) ** (1.0 / 3.0)
    return np.ascontiguousarray(xyz / reff)


def solve_density(xyz, m, h, keys, kernel, tol, leaf_size=16):
    """Tree on the given order + density_pass: returns (tree, h, rho, omega), h solved in place."""
    info = kernel_info(kernel)
    n = xyz.shape[1]
    tree = build_tree(keys, xyz, h, m, leaf_size)
    rho, omega, divv, ddivv = np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n)
    curl, zero3 = np.zeros((3, n)), np.zeros((3, n))
    nneigh = np.zeros(n, np.int64)
    gas = Gas.of(xyz=xyz, vxyz=zero3, axyz=zero3, m=m, h=h, rho=rho, omega=omega, divv=divv,
                 curlv=curl)
    nfail = density_pass(KernelArgs.of(info), info.hfact, tol, np.inf, tree, gas, np.zeros(3),
                         np.ones(n, bool), ddivv, nneigh)
    assert nfail == 0
    update_node_h(tree, h)
    return tree, h, rho, omega


def prepare(xyz, m, kernel="cubic", tol=1e-6, h0=None, leaf_size=16, solve=True):
    """Morton-sort, build the tree and (if ``solve``) rho, h; returns a dict of sorted arrays."""
    perm, keys = morton_order(xyz)
    xyz = np.ascontiguousarray(xyz[:, perm])
    m = np.ascontiguousarray(m[perm])
    n = xyz.shape[1]
    if h0 is None:
        h = np.full(n, 0.5 * np.ptp(xyz) / n ** (1.0 / 3.0))
    else:
        h = np.ascontiguousarray(h0[perm])
    if not solve:
        tree = build_tree(keys, xyz, h, m, leaf_size)
        return dict(xyz=xyz, m=m, h=h, tree=tree, keys=keys, perm=perm, kernel=kernel)
    tree, h, rho, omega = solve_density(xyz, m, h, keys, kernel, tol, leaf_size)
    return dict(xyz=xyz, m=m, h=h, rho=rho, omega=omega, tree=tree, keys=keys, perm=perm,
                kernel=kernel)


def relative_errors(a, a_ref):
    return np.linalg.norm(a - a_ref, axis=0) / np.linalg.norm(a_ref, axis=0)


def rms(x):
    return float(np.sqrt(np.mean(np.square(x))))


# ----------------------------------------------------------------------------------------------
# the softened pair law
# ----------------------------------------------------------------------------------------------

@pytest.mark.parametrize("kernel", KERNELS)
def test_fast_softening_evaluation_matches_the_kernel_module(kernel):
    """The gravity loops' interleaved-Horner evaluation gives grav_phi_force's values."""
    tables = softening_tables(kernel)
    for q in np.concatenate((np.linspace(0.0, 3.5, 701), [0.999999999, 1.0, 2.0, 3.0])):
        fast = softened_phi_force(q, *tables)
        ref = grav_phi_force(q, *tables)
        assert fast == pytest.approx(ref, rel=1e-13, abs=1e-15)


@pytest.mark.parametrize("kernel", KERNELS)
def test_pair_law_is_newtonian_outside_the_kernel(kernel):
    """Two particles: exactly Newtonian beyond radkern*max(h_a, h_b), softer inside, and the
    force vanishes linearly as r -> 0 (a uniform-density core)."""
    radkern = kernel_info(kernel).radkern
    m = np.array([0.3, 0.7])
    h = np.array([0.2, 0.5])
    for r in (radkern * 0.5 * 1.0000001, 1.7, 40.0):                  # outside both kernels
        xyz = np.array([[0.0, r], [0.0, 0.0], [0.0, 0.0]])
        acc, phi = direct_gravity(xyz, m, h, kernel)
        self_phi = m * softening_tables(kernel)[1][0, 0] / h          # phi~(0) m/h
        assert acc[0, 0] == pytest.approx(m[1] / r ** 2, rel=1e-13)
        assert acc[0, 1] == pytest.approx(-m[0] / r ** 2, rel=1e-13)
        assert phi == pytest.approx(-m[::-1] / r + self_phi, rel=1e-13)
    for r in (0.05, 0.3, 0.6, 0.9):                                   # inside a kernel
        xyz = np.array([[0.0, r], [0.0, 0.0], [0.0, 0.0]])
        acc, phi = direct_gravity(xyz, m, h, kernel)
        assert 0.0 < acc[0, 0] < m[1] / r ** 2
        assert acc[0, 0] * m[0] == pytest.approx(-acc[0, 1] * m[1], rel=1e-14)
    r1, r2 = 1e-4, 2e-4
    a1 = direct_gravity(np.array([[0.0, r1], [0.0, 0.0], [0.0, 0.0]]), m, h, kernel)[0][0, 0]
    a2 = direct_gravity(np.array([[0.0, r2], [0.0, 0.0], [0.0, 0.0]]), m, h, kernel)[0][0, 0]
    assert a2 / a1 == pytest.approx(2.0, rel=1e-3)


def test_cubic_self_potential():
    """Isolated particle, M4 kernel: phi(0) = -(7/5) G m/h (Price & Monaghan 2007, appendix A)."""
    acc, phi = direct_gravity(np.zeros((3, 1)), np.array([2.0]), np.array([0.5]), "cubic")
    assert phi[0] == pytest.approx(-1.4 * 2.0 / 0.5, rel=1e-14)
    assert np.all(acc == 0.0)


@pytest.mark.parametrize("kernel", KERNELS)
def test_direct_force_is_minus_gradient_and_conserves_momentum(kernel):
    """Direct summation: sum m a = 0 to round-off; a_c = -(1/m_c) dE_pot/dx_c at fixed h
    (central differences).  Measured: |sum m a|/sum m|a| = 3-5e-17; FD agreement 7e-9 to
    1e-7, the round-off floor of the difference quotient."""
    rng = np.random.default_rng(7)
    n = 300
    xyz = uniform_sphere(rng, n)
    m = rng.uniform(0.5, 1.5, n) / n
    h = rng.uniform(0.1, 0.3, n)                                      # large overlaps
    acc, phi = direct_gravity(xyz, m, h, kernel)
    assert np.linalg.norm(acc @ m) < 1e-15 * np.sum(m * np.linalg.norm(acc, axis=0))

    def epot(x):
        return potential_energy(m, direct_gravity(x, m, h, kernel)[1])

    for c in (0, 101, 250):
        grad = np.empty(3)
        eps = 1e-5 * h[c]
        for d in range(3):
            xp, xm = xyz.copy(), xyz.copy()
            xp[d, c] += eps
            xm[d, c] -= eps
            grad[d] = (epot(xp) - epot(xm)) / (2.0 * eps)
        assert np.linalg.norm(-grad / m[c] - acc[:, c]) < 1e-6 * np.linalg.norm(acc[:, c])


# ----------------------------------------------------------------------------------------------
# the zeta (grad-softening) term
# ----------------------------------------------------------------------------------------------

@pytest.fixture(scope="module", params=KERNELS)
def small_sphere(request):
    """400 particles of unequal mass in a uniform sphere, rho and h converged to 1e-12."""
    rng = np.random.default_rng(11)
    n = 400
    xyz = uniform_sphere(rng, n)
    m = rng.uniform(0.5, 1.5, n)
    return prepare(xyz, m / m.sum(), kernel=request.param, tol=1e-12)


def test_zeta_is_the_softening_derivative_of_the_energy(small_sphere):
    """zeta_c = (dh/drho)_c (2/m_c) dE_pot/dh_c (PM07 eqs. 25-27 with E_pot = (1/2) sum m phi),
    by central differences in h_c.  Measured agreement ~5e-7 (the FD round-off)."""
    p = small_sphere
    xyz, m, h, rho, kernel = p["xyz"], p["m"], p["h"], p["rho"], p["kernel"]
    zeta = grad_softening(p["tree"], xyz, m, h, rho, kernel)
    assert np.all(zeta < 0.0)                     # a larger h makes every phi_ab shallower
    for c in (0, 57, 200, 399):
        eps = 1e-6 * h[c]
        hp, hm = h.copy(), h.copy()
        hp[c] += eps
        hm[c] -= eps
        dedh = (potential_energy(m, direct_gravity(xyz, m, hp, kernel)[1])
                - potential_energy(m, direct_gravity(xyz, m, hm, kernel)[1])) / (2.0 * eps)
        zeta_fd = -h[c] / (3.0 * rho[c]) * 2.0 * dedh / m[c]
        assert zeta[c] == pytest.approx(zeta_fd, rel=5e-6)


def test_zeta_force_completes_the_gradient_with_adaptive_h(small_sphere):
    """With h_a = h(rho_a(x)) solved by density_pass, the total gravitational acceleration
    a + a_zeta equals -(1/m_c) dE_pot/dx_c (the derivation of PM07 eqs. 25-27) and
    sum m a_zeta = 0 (measured 2-5e-17 relative).  Measured: FD agreement 1e-8 to 8e-8 with
    zeta, while a alone is off by 6-15% (median |a_zeta|/|a| = 0.09 for these 400 particles)."""
    p = small_sphere
    xyz, m, h, kernel, keys = p["xyz"], p["m"], p["h"], p["kernel"], p["keys"]
    tree = p["tree"]
    acc, _ = direct_gravity(xyz, m, h, kernel)
    zeta = grad_softening(tree, xyz, m, h, p["rho"], kernel)
    azeta = zeta_acceleration(tree, xyz, m, h, p["omega"], zeta, kernel)
    assert np.linalg.norm(azeta @ m) < 1e-15 * np.sum(m * np.linalg.norm(azeta, axis=0))

    def epot_adaptive(x):
        hx = h.copy()
        _, hx, _, _ = solve_density(x, m, hx, keys, kernel, 1e-12)
        return potential_energy(m, direct_gravity(x, m, hx, kernel)[1])

    for c in (0, 57, 200):
        eps = 1e-5 * h[c]
        grad = np.empty(3)
        for d in range(3):
            xp, xm = xyz.copy(), xyz.copy()
            xp[d, c] += eps
            xm[d, c] -= eps
            grad[d] = (epot_adaptive(xp) - epot_adaptive(xm)) / (2.0 * eps)
        total = acc[:, c] + azeta[:, c]
        assert np.linalg.norm(-grad / m[c] - total) < 1e-6 * np.linalg.norm(total)
        assert np.linalg.norm(-grad / m[c] - acc[:, c]) > 1e-2 * np.linalg.norm(total)


def _cold_collapse_energy_error(nstep, use_zeta, n=300, t_end=0.5):
    """Leapfrog (KDK) of a cold uniform sphere under softened self-gravity alone, rho and h
    recomputed every step; returns the final relative energy error (E - E0)/E0."""
    rng = np.random.default_rng(2)
    xyz = uniform_sphere(rng, n)
    m = np.full(n, 1.0 / n)
    v = np.zeros((3, n))
    h = np.full(n, 0.2)

    def accel(xyz, h):
        p = prepare(xyz, m, tol=1e-10, h0=h)
        inv = np.empty_like(p["perm"])
        inv[p["perm"]] = np.arange(n)
        acc, phi = direct_gravity(p["xyz"], p["m"], p["h"])
        if use_zeta:
            zeta = grad_softening(p["tree"], p["xyz"], p["m"], p["h"], p["rho"])
            zeta_acceleration(p["tree"], p["xyz"], p["m"], p["h"], p["omega"], zeta, out=acc)
        return acc[:, inv], potential_energy(p["m"], phi), p["h"][inv]

    acc, e0, h = accel(xyz, h)
    dt = t_end / nstep
    for _ in range(nstep):
        v += 0.5 * dt * acc
        xyz += dt * v
        acc, epot, h = accel(xyz, h)
        v += 0.5 * dt * acc
    return (0.5 * np.sum(m * np.sum(v * v, axis=0)) + epot) / e0 - 1.0


def test_zeta_term_conserves_energy():
    """Cold collapse of 300 particles to t = 0.5 (t_ff = 1.11): with the zeta term the energy
    error is the leapfrog's O(dt^2) (measured 1.7e-5 at 50 steps, 4.3e-6 at 100: ratio 4.0);
    without it a systematic 1.15% error that does not shrink with dt."""
    threads = numba.get_num_threads()
    numba.set_num_threads(1)              # 300 particles: thread start-up would dominate
    try:
        e50 = _cold_collapse_energy_error(50, True)
        e100 = _cold_collapse_energy_error(100, True)
        e50_no_zeta = _cold_collapse_energy_error(50, False)
    finally:
        numba.set_num_threads(threads)
    assert abs(e50) < 4e-5
    assert 3.0 < e50 / e100 < 5.0
    assert abs(e50_no_zeta) > 5e-3
    assert abs(e50_no_zeta) > 100.0 * abs(e50)


# ----------------------------------------------------------------------------------------------
# tree moments and the tree walk
# ----------------------------------------------------------------------------------------------

def test_node_quadrupoles_match_their_definition():
    """Every node's traceless quadrupole sum m (3 s s - s^2 I) about its centre of mass, and a
    radius that bounds all its particles (but not by more than the box half-diagonal)."""
    rng = np.random.default_rng(4)
    n = 3000
    p = prepare(plummer_sphere(rng, n), rng.uniform(0.5, 2.0, n) / n)
    tree, xyz, m = p["tree"], p["xyz"], p["m"]
    quad, radius = node_quadrupoles(tree, xyz, m)
    comp = [(0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2)]
    for node in range(tree.nnode):
        s, e = tree.start[node], tree.end[node]
        d = xyz[:, s:e] - tree.com[:, node][:, None]
        s2 = np.sum(d * d, axis=0)
        q = 3.0 * np.einsum("k,ik,jk->ij", m[s:e], d, d) - np.sum(m[s:e] * s2) * np.eye(3)
        scale = np.sum(m[s:e] * s2) + 1e-300
        for k, (i, j) in enumerate(comp):
            assert abs(quad[k, node] - q[i, j]) <= 1e-12 * scale
        assert radius[node] >= np.sqrt(s2.max()) * (1.0 - 1e-12)
        diag = np.linalg.norm(np.maximum(tree.bmax[:, node] - tree.com[:, node],
                                         tree.com[:, node] - tree.bmin[:, node]))
        assert radius[node] <= diag * (1.0 + 1e-12)


@pytest.fixture(scope="module")
def plummer_reference():
    """5000-particle Plummer sphere, masses uniform in [0.5, 1.5]/N, h from the density
    (0.06 in the core to 4.4 outside), and its direct-summation gravity."""
    rng = np.random.default_rng(3)
    n = 5000
    p = prepare(plummer_sphere(rng, n), rng.uniform(0.5, 1.5, n) / n)
    p["acc"], p["phi"] = direct_gravity(p["xyz"], p["m"], p["h"])
    return p


def test_tree_matches_direct_summation(plummer_reference):
    """Tree (quadrupole) vs direct summation, Plummer sphere.  Measured relative force errors:
    theta 0.7: rms 1.4e-3; 0.5: rms 7.0e-4, max 1.1e-2 (in the core, where |a| -> 0),
    99th percentile 2.2e-3, potential rms 6.6e-5; 0.35: 2.7e-4; 0.25: 7.0e-5; 0.1: 1.3e-6."""
    p = plummer_reference
    errs = {}
    for theta in (0.7, 0.5, 0.35, 0.25, 0.1):
        acc, phi = tree_gravity(p["tree"], p["xyz"], p["m"], p["h"], theta=theta)
        errs[theta] = relative_errors(acc, p["acc"])
        if theta == 0.5:
            assert rms(errs[theta]) < 1.2e-3
            assert errs[theta].max() < 2e-2
            assert np.quantile(errs[theta], 0.99) < 4e-3
            assert rms(phi / p["phi"] - 1.0) < 1.2e-4
            # Newton's third law holds only to the multipole accuracy (measured 4.9e-5)
            momentum = np.linalg.norm(acc @ p["m"]) / np.sum(p["m"] * np.linalg.norm(acc, axis=0))
            assert momentum < 1e-4
    rmss = [rms(errs[t]) for t in (0.7, 0.5, 0.35, 0.25, 0.1)]
    assert all(a > 1.5 * b for a, b in zip(rmss, rmss[1:]))
    assert rmss[-1] < 3e-6


def test_tree_with_tiny_theta_is_direct_summation(plummer_reference):
    """theta -> 0 opens every node with more than one particle: the tree is then direct
    summation (up to summation order)."""
    p = plummer_reference
    acc, phi = tree_gravity(p["tree"], p["xyz"], p["m"], p["h"], theta=1e-8)
    assert np.max(relative_errors(acc, p["acc"])) < 1e-11
    assert np.max(np.abs(phi / p["phi"] - 1.0)) < 1e-12


@pytest.mark.parametrize("kernel", KERNELS)
@pytest.mark.parametrize("wide", ["target", "source"])
def test_tree_never_expands_inside_a_kernel(kernel, wide):
    """A compact clump (radius ~1e-3, 24 particles, its own h = 0.01) at D = 0.1 from a single
    particle whose kernel ("target") or the clump's kernels ("source") reach across the gap
    (q = 0.75 radkern): the clump easily passes the geometric test (b/D ~ 0.03) but must not
    be taken as a Newtonian multipole, whichever side's kernel (including the M6 support 3h)
    overlaps.  Every interaction is then a direct pair: tree = direct sum to round-off
    (measured 5e-16; a criterion using only one side's h, or 2h for M6, gives 7e-6 to 6e-2)."""
    rng = np.random.default_rng(1)
    nc = 24
    xyz = np.concatenate((np.zeros((3, 1)), np.array([[0.1], [0.0], [0.0]])
                          + 1e-3 * rng.standard_normal((3, nc))), axis=1)
    m = rng.uniform(0.5, 1.5, nc + 1) / (nc + 1)
    hwide = 0.1 / (0.75 * kernel_info(kernel).radkern)
    h_single, h_clump = (hwide, 0.01) if wide == "target" else (0.01, hwide)
    h = np.concatenate(([h_single], np.full(nc, h_clump)))
    p = prepare(xyz, m, kernel=kernel, h0=h, solve=False, leaf_size=4)
    ref, ref_phi = direct_gravity(p["xyz"], p["m"], p["h"], kernel)
    acc, phi = tree_gravity(p["tree"], p["xyz"], p["m"], p["h"], kernel=kernel, theta=0.5)
    assert np.max(relative_errors(acc, ref)) < 1e-12
    assert np.max(np.abs(phi / ref_phi - 1.0)) < 1e-12


@pytest.mark.parametrize("kernel", ["quintic", "wendland_c4"])
def test_tree_other_kernels(kernel):
    """The opening criterion uses each kernel's support (3h for M6).  Measured at theta 0.5 on
    a 3000-particle Plummer sphere: force rms 5.7e-4, max 8.2e-3; potential rms 5.0e-5."""
    rng = np.random.default_rng(8)
    n = 3000
    p = prepare(plummer_sphere(rng, n), np.full(n, 1.0 / n), kernel=kernel)
    ref, ref_phi = direct_gravity(p["xyz"], p["m"], p["h"], kernel)
    acc, phi = tree_gravity(p["tree"], p["xyz"], p["m"], p["h"], kernel=kernel, theta=0.5)
    err = relative_errors(acc, ref)
    assert rms(err) < 1.2e-3
    assert err.max() < 2e-2
    assert rms(phi / ref_phi - 1.0) < 1e-4


def test_far_field_is_a_point_mass():
    """A distant cluster (radius b = 0.1, h = 0.01) pulls a test particle at D = 11.6 like a
    point mass: the direct sum differs from GM/D^2 by the cluster's quadrupole, O((b/D)^2),
    and the tree reproduces the direct sum to the octupole order, O((b/D)^3)."""
    rng = np.random.default_rng(5)
    n = 2000
    xyz = np.concatenate((0.1 * uniform_sphere(rng, n - 1), np.array([[10.0], [3.0], [-4.0]])),
                         axis=1)
    m = np.concatenate((rng.uniform(0.5, 1.5, n - 1) / (n - 1), [1e-6]))
    p = prepare(xyz, m, h0=np.full(n, 0.01), solve=False)
    far = int(np.argmin(p["m"]))
    com = (p["xyz"] @ p["m"] - p["m"][far] * p["xyz"][:, far]) / (p["m"].sum() - p["m"][far])
    dvec = p["xyz"][:, far] - com
    dist = np.linalg.norm(dvec)
    point = -(p["m"].sum() - p["m"][far]) * dvec / dist ** 3
    ref, ref_phi = direct_gravity(p["xyz"], p["m"], p["h"])
    acc, phi = tree_gravity(p["tree"], p["xyz"], p["m"], p["h"], theta=0.5)
    b_over_d = 0.1 / dist
    # measured: 0.055 (b/D)^2, 0.038 (b/D)^3 and 0.008 (b/D)^3 (a nearly spherical cluster)
    assert np.linalg.norm(ref[:, far] - point) < 0.2 * b_over_d ** 2 * np.linalg.norm(point)
    assert np.linalg.norm(acc[:, far] - ref[:, far]) < 0.1 * b_over_d ** 3 * np.linalg.norm(point)
    assert phi[far] == pytest.approx(ref_phi[far], rel=0.03 * b_over_d ** 3)


# ----------------------------------------------------------------------------------------------
# uniform sphere: potential and binding energy
# ----------------------------------------------------------------------------------------------

def test_uniform_sphere_lattice_energy_and_potential():
    """Lattice-sampled uniform sphere, M = R = 1, h from the density, tree at theta 0.5:
    E_pot -> -3/5 (measured -3.2e-3 relative at N = 9171, -2.0e-3 at N = 18656: the discrete
    surface and the softening, shrinking with N), and inside r < 0.8 the potential
    -(3 - r^2)/2 and acceleration -r (measured rms 3.0e-3 and 4.3e-3 at N = 9171)."""
    errors = []
    for nside in (27, 34):
        xyz = lattice_sphere(nside)
        n = xyz.shape[1]
        p = prepare(xyz, np.full(n, 1.0 / n))
        acc, phi = tree_gravity(p["tree"], p["xyz"], p["m"], p["h"])
        errors.append(potential_energy(p["m"], phi) / -0.6 - 1.0)
        if nside == 27:
            r = np.linalg.norm(p["xyz"], axis=0)
            inner = r < 0.8
            assert rms(phi[inner] / (-(3.0 - r[inner] ** 2) / 2.0) - 1.0) < 6e-3
            da = acc[:, inner] + p["xyz"][:, inner]
            assert rms(np.linalg.norm(da, axis=0)) < 8e-3 * rms(r[inner])
    assert abs(errors[0]) < 5e-3
    assert abs(errors[1]) < abs(errors[0])


def test_uniform_sphere_random_energy():
    """10^4 random points in a uniform sphere: E_pot = -3/5 GM^2/R to the shot noise
    (measured -0.9e-3, -2.7e-3, -1.0e-3 for seeds 0-2; pair-sum expectation -(1 - 1/N) 3/5)."""
    n = 10000
    p = prepare(uniform_sphere(np.random.default_rng(0), n), np.full(n, 1.0 / n))
    _, phi = tree_gravity(p["tree"], p["xyz"], p["m"], p["h"])
    assert potential_energy(p["m"], phi) / -0.6 - 1.0 == pytest.approx(0.0, abs=3e-3)
