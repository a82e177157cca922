"""The implicit flux-limited-diffusion core (starsph.radiation) on static particles: the
limiter's limits, the PETSc solve against a direct solve, a failed solve, energy conservation,
the Turner & Stone (2001) gas-radiation equilibration against its ODE, and the diffusion of a
Gaussian pulse against the analytic solution at two resolutions."""
import numpy as np
import pytest
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from scipy.integrate import solve_ivp

from starsph import constants as cgs
from starsph.density import density_pass
from starsph.tree.groups import Gas, KernelArgs
from starsph.ics.lattice import lattice
from starsph.kernels import kernel_info
from starsph.radiation import (BellLinOpacity, ConstantOpacity, ImplicitFLD, KrylovSettings,
                               PowerLawOpacity, RadiationSolveError, eddington_factor,
                               flux_limiter, solve_csr)
from starsph.radiation.config import SolverConfig
from starsph.radiation.solver import KrylovSolver
from starsph.tree import build_tree, morton_order, update_node_h
from starsph.tree.neighbours import neighbour_lists

KERNEL = kernel_info("cubic")


def static_particles(xyz, m, box):
    """Sort, build the tree and solve h and rho (grad-h) for particles in a periodic cube."""
    period = np.full(3, box)
    perm, keys = morton_order(xyz, np.zeros(3), period)
    xyz = np.ascontiguousarray(xyz[:, perm])
    n = xyz.shape[1]
    m = np.broadcast_to(np.asarray(m, np.float64), (n,)).copy()
    h = np.full(n, KERNEL.hfact * (box ** 3 / n) ** (1 / 3))
    tree = build_tree(keys, xyz, h, m, 16)
    rho, omega, divv, nn = np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n, np.int64)
    zero3 = np.zeros((3, n))
    gas = Gas.of(xyz=xyz, vxyz=zero3, axyz=zero3, m=m, h=h, rho=rho, omega=omega, divv=divv,
                 curlv=np.zeros((3, n)))
    nfail = density_pass(KernelArgs.of(KERNEL), KERNEL.hfact, 1e-10, 0.49 * box / KERNEL.radkern,
                         tree, gas, period, np.ones(n, np.bool_), np.zeros(n), nn)
    assert nfail == 0
    update_node_h(tree, h)
    offsets, nbrs = neighbour_lists(tree, xyz, h, period, KERNEL.radkern)
    return dict(xyz=xyz, m=m, h=h, rho=rho, omega=omega, period=period, offsets=offsets,
                nbrs=nbrs)


def geometry(p):
    """The implicit update's pair weights of the particles ``p`` (static_particles)."""
    fld = ImplicitFLD(ConstantOpacity(1.0), 1.0, 1.0, 1.0, KERNEL)
    return fld.geometry(p["offsets"], p["nbrs"], p["xyz"], p["h"], p["m"], p["rho"],
                        p["omega"], p["period"])


def cubic_lattice(nside, box=1.0, rho0=1.0):
    xyz = lattice("cubic", (0.0,) * 3, (box,) * 3, (nside,) * 3)
    return static_particles(xyz, rho0 * box ** 3 / xyz.shape[1], box)


class ThickNoExchange:
    """kappa_R = kappa0, kappa_P = 0: pure diffusion, no gas coupling."""
    def __init__(self, kappa0):
        self.kappa0 = kappa0

    def rosseland(self, rho, T):
        return np.full(np.shape(rho), self.kappa0)

    def planck(self, rho, T):
        return np.zeros(np.shape(rho))


# -- the limiter ---------------------------------------------------------------------------------

def test_flux_limiter_limits():
    """Levermore & Pomraning (1981): lambda -> 1/3 (diffusion) as R -> 0, lambda R -> 1 (free
    streaming, |F| -> cE) as R -> inf; f goes from 1/3 to 1."""
    assert flux_limiter(0.0) == pytest.approx(1 / 3, rel=1e-15)
    assert flux_limiter(1e-6) == pytest.approx(1 / 3, rel=1e-6)
    assert 1e8 * flux_limiter(1e8) == pytest.approx(1.0, rel=1e-7)
    assert eddington_factor(0.0) == pytest.approx(1 / 3, rel=1e-15)
    assert eddington_factor(1e8) == pytest.approx(1.0, rel=1e-7)
    R = np.logspace(-3, 3, 50)
    lam = np.array([flux_limiter(r) for r in R])
    assert np.all(np.diff(lam) < 0) and np.all(lam * R < 1.0)


# -- the linear algebra ----------------------------------------------------------------------------

def random_system(seed=3, n=1500):
    rng = np.random.default_rng(seed)
    p = static_particles(rng.random((3, n)), 1.0 / n, 1.0)
    D = rng.uniform(0.5, 2.0, n)
    values = np.empty(p["nbrs"].size)
    diag = p["m"] / p["rho"] * rng.uniform(1.0, 2.0, n)
    geometry(p).assemble(D, 1e-2, diag, values)
    A = sp.csr_matrix((values, p["nbrs"], p["offsets"]), shape=(n, n))
    return p, values, A, rng.random(n)


def test_matrix_is_symmetric_and_petsc_equals_a_direct_solve():
    """The assembled diffusion matrix is exactly symmetric with a positive diagonal and
    non-positive off-diagonals; PETSc's CG/GAMG and CG/Jacobi solutions equal a sparse direct
    solve (SuperLU) to 1e-10."""
    p, values, A, b = random_system()
    assert abs(A - A.T).max() == 0.0
    off = A - sp.diags(A.diagonal())
    assert off.max() <= 0.0 and A.diagonal().min() > 0.0
    assert A.nnz > 50 * A.shape[0]                       # a real 3D neighbour stencil
    direct = spla.spsolve(A.tocsc(), b)
    for pc in ("gamg", "jacobi"):
        res = solve_csr(p["offsets"], p["nbrs"], values, b,
                        KrylovSettings(ksp_type="cg", pc_type=pc, rtol=1e-14, max_it=2000))
        assert res.reason.startswith("CONVERGED")
        assert np.max(np.abs(res.x - direct)) < 1e-10 * np.max(np.abs(direct)), pc


def test_a_solve_that_cannot_converge_raises_with_the_petsc_reason():
    p, values, A, b = random_system(n=600)
    with pytest.raises(RadiationSolveError, match="DIVERGED_ITS|DIVERGED_MAX_IT"):
        solve_csr(p["offsets"], p["nbrs"], values, b,
                  KrylovSettings(ksp_type="cg", pc_type="jacobi", rtol=1e-12, max_it=1))


def jittered_lattice_system(nside, dt, seed=5):
    """V (1 + dt L) x = b for pure diffusion (D = 1) on a periodic unit lattice of nside^3
    particles moved by 0.1 spacing at random: the step matrix where diffusion dominates
    (dt D / dx^2 = dt nside^2)."""
    rng = np.random.default_rng(seed)
    xyz = lattice("cubic", (0.0,) * 3, (1.0,) * 3, (nside,) * 3)
    xyz = np.mod(xyz + rng.normal(0.0, 0.1 / nside, xyz.shape), 1.0)
    p = static_particles(xyz, 1.0 / xyz.shape[1], 1.0)
    n = p["m"].size
    values = np.empty(p["nbrs"].size)
    geometry(p).assemble(np.ones(n), dt, p["m"] / p["rho"], values)
    A = sp.csr_matrix((values, p["nbrs"], p["offsets"]), shape=(n, n))
    return p, values, A, rng.random(n)


#: GAMG with the weak-coupling threshold and symmetric SOR smoothing (docs/radiation.md)
GAMG_SOR = (("mg_levels_ksp_type", "richardson"), ("mg_levels_pc_type", "sor"),
            ("pc_gamg_threshold", "0.02"))


@pytest.fixture(scope="module")
def lattice_iterations():
    """CG iterations to rtol 1e-12 of the default radiation.solver (CG with ICC(0)) and of
    ICC(0), Jacobi, plain GAMG and GAMG_SOR on the diffusion step matrix at
    N = 10^3 and 8N = 20^3 with the same dt (dt D / dx^2 = 1 and 4), each solution checked
    against SuperLU's to 1e-10."""
    d = SolverConfig()
    settings = {"default": KrylovSettings(d.ksp_type, d.pc_type, 1e-12, d.atol, 2000,
                                          d.petsc_option_pairs(), d.reuse_preconditioner)}
    for pc in ("gamg", "icc", "jacobi"):
        settings[pc] = KrylovSettings(ksp_type="cg", pc_type=pc, rtol=1e-12, max_it=2000)
    settings["gamg_sor"] = KrylovSettings("cg", "gamg", 1e-12, 1e-50, 2000, GAMG_SOR, True)
    its = {}
    for nside in (10, 20):
        p, values, A, b = jittered_lattice_system(nside, dt=1e-2)
        direct = spla.spsolve(A.tocsc(), b)
        for pc, setting in settings.items():
            res = solve_csr(p["offsets"], p["nbrs"], values, b, setting)
            assert np.max(np.abs(res.x - direct)) < 1e-10 * np.max(np.abs(direct)), pc
            its[pc, nside] = res.iterations
    return its


def test_preconditioned_cg_iterations_from_n_to_8n(lattice_iterations):
    """From N to 8N (h halves, so the condition number of the diffusion part grows 4x): the
    default ICC(0) and Jacobi grow about as h^-1, the square root of the condition number
    (measured 9 -> 15 and 24 -> 45; asserted 1.5x to 2.2x), ICC below Jacobi; plain GAMG
    stays flat (11 -> 11; asserted growth <= 1.25x) and GAMG with SOR smoothing needs 4 -> 6
    (asserted <= 1.5x), the fewest at both sizes."""
    its = lattice_iterations
    for pc in ("default", "icc", "jacobi"):
        assert 1.5 * its[pc, 10] <= its[pc, 20] <= 2.2 * its[pc, 10], pc
    assert its["icc", 20] < its["jacobi", 20]
    assert its["gamg", 20] <= 1.25 * its["gamg", 10]
    assert its["gamg_sor", 20] <= 1.5 * its["gamg_sor", 10]
    for nside in (10, 20):
        assert its["gamg_sor", nside] < min(its[pc, nside] for pc in ("gamg", "icc", "jacobi"))


def test_a_kept_preconditioner_solves_the_changed_matrix():
    """reuse_pc: the GAMG set up on the dt = 1e-2 matrix serves the dt = 0.3 one (30x the
    diffusion part, as a strongly nonlinear Picard iteration may change it); the solution is
    that matrix's (SuperLU's to 1e-10).  With GAMG's default Chebyshev smoother the kept
    preconditioner turns indefinite here (DIVERGED_INDEFINITE_PC, PETSc 3.26), so the solve
    is redone once with a fresh set-up (asserted: one retry); with symmetric SOR smoothing
    (GAMG_SOR), which reads the current matrix, no retry is needed (asserted)."""
    p, v1, _, b = jittered_lattice_system(10, dt=1e-2)
    _, v2, A2, _ = jittered_lattice_system(10, dt=0.3)
    direct = spla.spsolve(A2.tocsc(), b)
    with KrylovSolver(p["offsets"], p["nbrs"],
                      KrylovSettings("cg", "gamg", 1e-12, 1e-50, 2000, reuse_pc=True)) as k:
        k.solve(v1, b)
        res = k.solve(v2, b)
        assert k.retries == 1
    assert np.max(np.abs(res.x - direct)) < 1e-10 * np.max(np.abs(direct))
    with KrylovSolver(p["offsets"], p["nbrs"],
                      KrylovSettings("cg", "gamg", 1e-12, 1e-50, 2000, GAMG_SOR, True)) as k:
        k.solve(v1, b)
        res = k.solve(v2, b)
        assert k.retries == 0
    assert np.max(np.abs(res.x - direct)) < 1e-10 * np.max(np.abs(direct))


def test_bad_solver_settings_name_the_key():
    with pytest.raises(ValueError, match="radiation.solver.ksp_type"):
        KrylovSettings(ksp_type="nonsense")
    with pytest.raises(ValueError, match="radiation.solver.pc_type"):
        KrylovSettings(pc_type="nonsense")
    with pytest.raises(ValueError, match="radiation.opacity.kappa0"):
        ConstantOpacity(-1.0)


# -- conservation ----------------------------------------------------------------------------------

def closed_box():
    """1200 disordered particles in a closed periodic box with E/rho and u varying by tens of
    per cent: (particles, u, xi, the arguments of ImplicitFLD.step over dt = 0.05)."""
    rng = np.random.default_rng(8)
    n = 1200
    p = static_particles(rng.random((3, n)), 1.0 / n, 1.0)
    x = p["xyz"]
    xi = 1.0 + 0.5 * np.sin(2 * np.pi * x[0]) * np.cos(2 * np.pi * x[1])   # E/rho
    u = 2.0 + 0.5 * np.cos(2 * np.pi * x[2])
    args = (0.05, p["offsets"], p["nbrs"], x, p["h"], p["m"], p["rho"], p["omega"], u, xi,
            p["period"])
    return p, u, xi, args


def box_update(args, tol, forcing=0.0, rtol=1e-14):
    """The implicit update of the closed box, kappa = 3 / T (code units c_v = 1, a = 0.1,
    c = 10)."""
    return ImplicitFLD(PowerLawOpacity(3.0, 0.0, -1.0), c_v=1.0, a_rad=1e-1, c_light=10.0,
                       kernel_info=KERNEL, tol=tol, forcing=forcing,
                       solver=KrylovSettings(rtol=rtol, max_it=2000)).step(*args)


def test_total_energy_is_conserved_to_the_solver_tolerance():
    """Diffusion plus exchange in a closed periodic box of disordered particles: sum m (u + xi)
    is unchanged to the Picard/Krylov tolerance while both energies change by tens of per cent."""
    p, u, xi, args = closed_box()
    e0 = np.sum(p["m"] * (u + xi))
    u1, xi1, rep = box_update(args, 1e-12)
    assert rep.picard_iterations > 1
    assert np.max(np.abs(xi1 - xi) / xi) > 0.1 and np.max(np.abs(u1 - u) / u) > 0.1
    assert abs(np.sum(p["m"] * (u1 + xi1)) - e0) < 1e-11 * e0


def test_the_picard_stop_test_bounds_the_distance_to_the_fixed_point():
    """The Picard iteration stops when its estimated error (the last change times
    min(1, r/(1 - r)), r = max(0.3 r, ratio of the last two changes) from r = 1) is below tol.  On the closed box
    above with a temperature-dependent opacity, at tol = 1e-4, 1e-5, 2e-6 and 1e-6 the answer
    lies within tol of the fixed point (the same update iterated to 1e-13), never after more
    iterations than stopping at a change below tol would take, and at one of them fewer."""
    _, _, _, args = closed_box()
    u_ref, xi_ref, ref = box_update(args, 1e-13)
    saved = 0
    for tol in (1e-4, 1e-5, 2e-6, 1e-6):
        u1, xi1, rep = box_update(args, tol)
        err = max(np.max(np.abs(u1 - u_ref) / u_ref), np.max(np.abs(xi1 - xi_ref) / xi_ref))
        assert err < tol and rep.error < tol, (tol, err, rep.error)
        plain = next(k for k, c in enumerate(ref.changes, 1) if c < tol)
        assert rep.picard_iterations <= plain
        saved += plain - rep.picard_iterations
    assert saved >= 1


def test_inexact_picard_keeps_the_answer_and_the_energy_with_fewer_krylov_iterations():
    """Inexact Picard (radiation.nonlinear.forcing): the corrections the stop test is not
    expected to accept are solved to 1e-2 only, the last to the Krylov rtol.  On the closed
    box above at tol 1e-6 the answer still lies within tol of the fixed point (the update
    iterated to 1e-13; measured 5e-8, and 2e-9 from the answer with every correction solved
    to rtol), sum m (u + xi) is kept to round-off (1e-13 asserted; measured 3e-16), the Picard
    count is that of exact solves and the Krylov iterations summed over the update are at most
    half of theirs (measured 24 against 54, at the default rtol 1e-8)."""
    p, u, xi, args = closed_box()
    u_ref, xi_ref, _ = box_update(args, 1e-13)
    e0 = np.sum(p["m"] * (u + xi))
    (_, _, exact), (u1, xi1, inexact) = (box_update(args, 1e-6, rtol=1e-8),
                                         box_update(args, 1e-6, 1e-2, rtol=1e-8))
    err = max(np.max(np.abs(u1 - u_ref) / u_ref), np.max(np.abs(xi1 - xi_ref) / xi_ref))
    assert err < 1e-6 and inexact.error < 1e-6
    assert abs(np.sum(p["m"] * (u1 + xi1)) - e0) < 1e-13 * e0
    assert inexact.picard_iterations == exact.picard_iterations
    assert sum(inexact.krylov_iterations) <= 0.5 * sum(exact.krylov_iterations)
    assert inexact.krylov_iterations[-1] >= exact.krylov_iterations[-1] - 1   # the last: rtol


# -- Turner & Stone (2001) equilibration -----------------------------------------------------------

@pytest.mark.parametrize("e_gas", [1e10, 1e2])
def test_turner_stone_equilibration_follows_the_ode(e_gas):
    """Turner & Stone (2001, sec. 4.1): rho = 1e-7 g/cm3, kappa rho = 4e-8 /cm, mu = 0.6,
    gamma = 5/3, E = 1e12 erg/cm3, gas energy density 1e10 (cooling) or 1e2 (heating), in a
    periodic lattice box of 1e16 cm.  Uniform
    E means no diffusion, so every particle follows de/dt = c kappa rho (E - a T^4), dE/dt the
    opposite, whose solution (scipy Radau) the implicit steps, 2 % of the time each, match
    within 1 % at every decade of time (largest error measured: 0.44 %, cooling); both end at
    the equilibrium of e + E = const."""
    rho, kappa, E0 = 1e-7, 0.4, 1e12
    cv = cgs.k_B / ((5 / 3 - 1) * 0.6 * cgs.m_H)
    a, c = cgs.a_rad, cgs.c
    p = cubic_lattice(8, box=1e16, rho0=rho)       # cm; E is uniform, so size does not enter
    n = p["m"].size
    rad = ImplicitFLD(ConstantOpacity(kappa), c_v=cv, a_rad=a, c_light=c, kernel_info=KERNEL,
                      solver=KrylovSettings(pc_type="jacobi"))

    def rhs(t, y):
        q = c * kappa * rho * (y[1] - a * (y[0] / (rho * cv)) ** 4)
        return [q, -q]
    outputs = np.logspace(-14, -6, 9)
    ode = solve_ivp(rhs, (0.0, outputs[-1]), [e_gas, E0], method="Radau", t_eval=outputs,
                    rtol=1e-12, atol=[1e-20, 1e-3])
    u, xi = np.full(n, e_gas / rho), np.full(n, E0 / rho)
    t, dt = 0.0, 1e-17
    for k, t_out in enumerate(outputs):
        while t < t_out * (1 - 1e-12):
            dt = min(max(dt, 0.02 * t), t_out - t)
            u, xi, rep = rad.step(dt, p["offsets"], p["nbrs"], p["xyz"], p["h"], p["m"],
                                  p["rho"], p["omega"], u, xi, p["period"])
            t += dt
        T_ode = ode.y[0, k] / (rho * cv)
        T_sph = u / cv
        assert np.ptp(T_sph) <= 1e-12 * T_sph[0]
        assert T_sph[0] == pytest.approx(T_ode, rel=1e-2), f"t = {t_out:g} s"
    T_eq = ((e_gas + E0 - ode.y[0, -1]) / a) ** 0.25        # a T^4 = E at equilibrium
    assert T_sph[0] == pytest.approx(T_eq, rel=1e-3)


# -- diffusion of a Gaussian pulse -----------------------------------------------------------------

def gaussian_pulse_error(nside, nsteps):
    """L1 error (relative to the pulse's peak) of E after the variance of a Gaussian pulse has
    doubled: optically thick (R ~ 1e-5, so lambda = 1/3 to 1e-6), no gas coupling, D = 1."""
    p = cubic_lattice(nside)
    kappa0, c = 1e6, 3e6                               # D = c / (3 kappa rho) = 1
    rad = ImplicitFLD(ThickNoExchange(kappa0), c_v=1.0, a_rad=1.0, c_light=c,
                      kernel_info=KERNEL, solver=KrylovSettings(pc_type="jacobi", rtol=1e-12))
    s0, t_end = 0.1, 0.1 ** 2 / 2.0                    # sigma^2 = s0^2 + 2 D t

    def exact(t):
        var = s0 ** 2 + 2.0 * t
        d2 = 0.0
        total = np.zeros(p["m"].size)
        for shift in np.ndindex(3, 3, 3):              # the periodic images
            d = p["xyz"] - 0.5 - (np.array(shift) - 1.0)[:, None]
            total += np.exp(-0.5 * np.sum(d * d, axis=0) / var)
        return 1.0 + (s0 ** 2 / var) ** 1.5 * total
    xi = exact(0.0) / p["rho"]
    u = np.ones_like(xi)
    dt = t_end / nsteps
    for _ in range(nsteps):
        u, xi, rep = rad.step(dt, p["offsets"], p["nbrs"], p["xyz"], p["h"], p["m"], p["rho"],
                              p["omega"], u, xi, p["period"])
    assert np.all(u == 1.0)                            # kappa_P = 0: the gas is untouched
    return np.mean(np.abs(xi * p["rho"] - exact(t_end))) / 0.5 ** 1.5


def test_gaussian_pulse_diffuses_as_the_analytic_solution():
    """E = 1 + exp(-r^2/2 sigma^2) (sigma_0 = 0.1, periodic unit box, rho = 1) spreads as
    (sigma_0/sigma)^3 exp(-r^2/2 sigma^2) with sigma^2 = sigma_0^2 + 2 D t.  With 32 backward-
    Euler steps to the doubling of the variance (the time error is then ~1e-4, measured by
    doubling the steps), the L1 error relative to the final peak is 2.0e-3 at 16^3 and 1.2e-3
    at 24^3 particles: sigma_0 is only 1.6 and 2.4 particle spacings (h = 1.2 spacings), and
    the measured order there is 1.3 (1.1 from 24^3 to 32^3), short of the operator's
    asymptotic second order."""
    e16 = gaussian_pulse_error(16, 32)
    e24 = gaussian_pulse_error(24, 32)
    assert e24 < 1.4e-3
    assert np.log(e16 / e24) / np.log(24 / 16) > 1.0


# -- opacities -------------------------------------------------------------------------------------

def test_bell_lin_transitions_and_values():
    """Bell & Lin (1994, table 3): the regime boundaries 166.81 K, 202.677 K, 2286.77 rho^(2/49),
    2029.76 rho^(1/81), 1e4 rho^(1/21), 31195.2 rho^(4/75) and 1.79393e8 rho^(2/5) K, where
    neighbouring laws are equal; kappa = 2e-4 T^2 (0.02 cm^2/g at 10 K) in cold gas and 0.348
    (electron scattering) when hot; continuous through every boundary where they are ordered."""
    from starsph.radiation.opacity import BELL_LIN_REGIMES, bell_lin_transition
    table = [(166.81, 0.0), (202.677, 0.0), (2286.77, 2 / 49), (2029.76, 1 / 81), (1e4, 1 / 21),
             (31195.2, 4 / 75), (1.79393e8, 2 / 5)]
    for i, (t0, power) in enumerate(table):
        for rho in (1e-12, 1e-9):
            assert bell_lin_transition(i, rho) == pytest.approx(t0 * rho ** power, rel=1e-5)
    op = BellLinOpacity()
    assert op.rosseland(1e-18, 10.0) == pytest.approx(0.02, rel=1e-14)
    assert op.rosseland(1e-9, 1e9) == pytest.approx(0.348, rel=1e-14)
    rho = 1e-9
    for i in range(len(BELL_LIN_REGIMES) - 1):
        T = bell_lin_transition(i, rho)
        below, above = op.rosseland(rho, T * (1 - 1e-9)), op.rosseland(rho, T * (1 + 1e-9))
        assert op.regime(rho, T * (1 + 1e-9)) == i + 1
        assert above == pytest.approx(below, rel=1e-6), BELL_LIN_REGIMES[i]
