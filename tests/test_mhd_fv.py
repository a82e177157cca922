"""Tests of the independent finite-volume MHD reference solver ``starsph.exact.mhd_fv``.

The solver is checked against truths from outside itself:

* B = 0: the Sod tube against the exact Riemann solver ``starsph.exact.riemann`` (Toro 2009,
  ch. 4), with ~first-order L1 convergence (discontinuities).
* Ryu & Jones (1995) test 2a against the exact plateau states of Dai & Woodward (1994, JCP 111,
  354, tables Ia/Ib, as hard-coded in Athena++'s src/pgen/shock_tube.cpp). This also fixes the field
  convention: the code (magnetic pressure B^2/2) must be fed B = (2, 3.6, 2)/sqrt(4 pi).
* Brio & Wu (1988, JCP 75, 400) features: plateau values and wave positions at t = 0.1 as
  digitised from their fig. 2 (SPLASH ``src/exact_mhdshock.f90``, case 1; these are
  "ruler and pencil" values, hence the loose tolerances), and self-convergence to the stored
  10^4-cell reference.
* Circularly polarised Alfven wave (an exact nonlinear solution; e.g. Toth 2000, JCP 161, 605):
  propagation at v_A and second-order convergence, in 1D and obliquely in 2D.
* 2D constrained transport: grid-aligned flow reduces to the 1D scheme to round-off (Gardiner &
  Stone 2005 design property), div B stays at round-off, Orszag-Tang at 64^2 is within a few
  per cent of the stored high-resolution energies, and total energy is conserved to round-off.
"""
import json
import math
import pathlib

import numpy as np
import pytest

from starsph.exact import mhd_fv, riemann

DATA = pathlib.Path(__file__).parent / "data" / "mhd_reference"
SQRT4PI = math.sqrt(4.0 * math.pi)


def _load(name):
    path = DATA / f"{name}.npz"
    assert path.exists(), f"missing reference {path}; run tools/make_mhd_reference.py"
    return np.load(path)


def _solve(problem, ncell, **kw):
    p = problem
    return mhd_fv.solve_1d(p["left"], p["right"], p["gamma"], p["x0"], p["xmin"], p["xmax"],
                           ncell, p["t_end"], **kw)


# ----------------------------------------------------------------------------------------------
# Riemann solver kernel
# ----------------------------------------------------------------------------------------------

def test_hlld_flux_of_identical_states_is_the_physical_flux():
    gamma = 5.0 / 3.0
    rho, u, v, w, P, Bx, By, Bz = 1.3, 0.4, -0.7, 0.2, 0.8, 0.9, -0.5, 0.3
    state = (rho, u, v, w, P, By, Bz)
    f = mhd_fv.hlld_flux(state, state, Bx, gamma)
    pt = P + 0.5 * (Bx**2 + By**2 + Bz**2)
    E = P / (gamma - 1) + 0.5 * rho * (u**2 + v**2 + w**2) + 0.5 * (Bx**2 + By**2 + Bz**2)
    vb = u * Bx + v * By + w * Bz
    exact = [rho * u, rho * u * u + pt - Bx**2, rho * u * v - Bx * By, rho * u * w - Bx * Bz,
             (E + pt) * u - Bx * vb, By * u - Bx * v, Bz * u - Bx * w]
    np.testing.assert_allclose(f, exact, rtol=1e-13, atol=1e-14)


# ----------------------------------------------------------------------------------------------
# 1D: Sod with B = 0 against the exact Riemann solver
# ----------------------------------------------------------------------------------------------

def test_sod_without_field_matches_exact_riemann_solver():
    gamma, t = 1.4, 0.2
    left, right = dict(rho=1.0, P=1.0), dict(rho=0.125, P=0.1)
    errors = []
    for n in (100, 200, 400):
        sol = mhd_fv.solve_1d(left, right, gamma, 0.0, -0.5, 0.5, n, t)
        rho, u, p = riemann.sample(sol.x, t, 0.0, 1.0, 0.0, 1.0, 0.125, 0.0, 0.1, gamma)
        errors.append([np.mean(np.abs(sol.rho - rho)), np.mean(np.abs(sol.vx - u)),
                       np.mean(np.abs(sol.P - p))])
        assert sol.n_floor == 0
        assert np.all(sol.vy == 0.0) and np.all(sol.By == 0.0)
    errors = np.array(errors)
    # measured (rho, vx, P) at 400 cells: 1.45e-3, 2.55e-3, 8.9e-4
    assert np.all(errors[-1] < [2.0e-3, 3.5e-3, 1.3e-3]), errors[-1]
    order = np.log2(errors[0] / errors[-1]) / 2.0     # measured 0.89, 0.91, 0.98
    assert np.all(order > 0.75), order


# ----------------------------------------------------------------------------------------------
# 1D: Ryu & Jones 2a against Dai & Woodward's exact solution
# ----------------------------------------------------------------------------------------------

def _dw94_plateaus(t=0.2, xmin=-0.5, xmax=0.5):
    """(x_mid, width, state) of every constant region of the DW94 2a solution at time t."""
    dw = mhd_fv.DAI_WOODWARD_2A
    bounds = (-np.inf,) + dw["speeds"] + (np.inf,)
    out = []
    for k, state in enumerate(dw["states"]):
        a, b = max(bounds[k] * t, xmin), min(bounds[k + 1] * t, xmax)
        out.append((0.5 * (a + b), b - a, np.array(state)))
    return out


def _profile_states(sol_like, xs):
    keys = ("rho", "P", "vx", "vy", "vz", "By", "Bz")
    scale = np.array([1, 1, 1, 1, 1, SQRT4PI, SQRT4PI])
    x = sol_like["x"]
    return np.array([[np.interp(xm, x, sol_like[k]) for k in keys] for xm in xs]) * scale


def test_ryu_jones_2a_plateaus_match_dai_woodward():
    sol = _solve(mhd_fv.RYU_JONES_2A, 1600)
    assert sol.n_floor == 0
    plateaus = _dw94_plateaus()
    got = _profile_states(sol.as_dict(), [p[0] for p in plateaus])
    want = np.array([p[2] for p in plateaus])
    # relative to the magnitude of each variable over the whole problem
    scale = np.abs(want).max(axis=0)
    err = np.abs(got - want) / scale
    assert err.max() < 2.5e-3, err.max()        # measured 1.4e-3 at 1600 cells (7.2e-3 at 800)


def test_stored_ryu_jones_reference_matches_dai_woodward():
    ref = _load("ryu_jones_2a")
    meta = json.loads(str(ref["meta"]))
    assert meta["ncell"] >= 8000 and meta["gamma"] == pytest.approx(5.0 / 3.0)
    assert meta["t"] == pytest.approx(0.2)
    np.testing.assert_allclose(float(ref["Bx"]), 2.0 / SQRT4PI, rtol=1e-14)
    plateaus = _dw94_plateaus()
    got = _profile_states(ref, [p[0] for p in plateaus])
    want = np.array([p[2] for p in plateaus])
    err = np.abs(got - want) / np.abs(want).max(axis=0)
    # DW94 quote 5 significant figures; measured max 6.0e-4 (narrow region behind the right
    # slow shock)
    assert err.max() < 1e-3, err.max()


def test_ryu_jones_2a_converges_to_stored_reference():
    ref = _load("ryu_jones_2a")
    l1 = []
    for n in (200, 400):
        sol = _solve(mhd_fv.RYU_JONES_2A, n)
        l1.append(np.mean(np.abs(sol.rho - np.interp(sol.x, ref["x"], ref["rho"]))))
    assert l1[1] < 0.7 * l1[0], l1              # measured 6.1e-3 -> 3.4e-3
    assert l1[1] < 5e-3, l1


# ----------------------------------------------------------------------------------------------
# 1D: Brio & Wu
# ----------------------------------------------------------------------------------------------

def _jump_position(x, f, a, b):
    """Position of the steepest change of f in a < x < b."""
    sel = (x > a) & (x < b)
    xs, fs = x[sel], f[sel]
    k = np.argmax(np.abs(np.diff(fs)))
    return 0.5 * (xs[k] + xs[k + 1])


# Brio & Wu (1988) fig. 2 at t = 0.1, as digitised in SPLASH src/exact_mhdshock.f90 (case 1):
# (x, quantity, value, relative tolerance). The digitised P = 0.447 behind the left fast
# rarefaction is inconsistent with the isentrope P = rho^2 through rho = 0.676 (0.457, which the
# solver gives), hence 3 %; the digitised B_y values (2.1, -1.9, -3.25)/sqrt(4 pi) are good to ~2 %.
BRIO_WU_PLATEAUS = [
    (-0.06, "rho", 0.676, 0.01), (-0.06, "P", 0.447, 0.03), (-0.06, "vx", 0.637, 0.01),
    (-0.06, "vy", -0.233, 0.01), (-0.06, "By", 0.592, 0.02),
    (0.02, "rho", 0.696, 0.01), (0.02, "P", 0.516, 0.01), (0.02, "vx", 0.600, 0.01),
    (0.02, "vy", -1.584, 0.01), (0.02, "By", -0.536, 0.01),
    (0.10, "rho", 0.235, 0.01),
    (0.22, "rho", 0.117, 0.01), (0.22, "P", 0.088, 0.01), (0.22, "vx", -0.24, 0.01),
    (0.22, "By", -0.917, 0.02),
]


def test_stored_brio_wu_reference_has_the_published_features():
    ref = _load("brio_wu")
    meta = json.loads(str(ref["meta"]))
    assert meta["ncell"] >= 8000 and meta["gamma"] == 2.0 and meta["t"] == pytest.approx(0.1)
    x = ref["x"]
    for xm, key, value, rtol in BRIO_WU_PLATEAUS:
        assert np.interp(xm, x, ref[key]) == pytest.approx(value, rel=rtol), (xm, key)
    # wave positions (published: compound wave ~ -0.03, contact 0.06, slow shock 0.147,
    # fast rarefactions -0.18 ... -0.08 and 0.33 ... 0.36)
    assert _jump_position(x, ref["By"], -0.06, 0.0) == pytest.approx(-0.03, abs=0.01)
    assert _jump_position(x, ref["rho"], 0.03, 0.1) == pytest.approx(0.06, abs=0.01)
    assert _jump_position(x, ref["rho"], 0.1, 0.2) == pytest.approx(0.147, abs=0.01)
    moving = np.abs(ref["vx"]) > 1e-6
    assert x[moving].min() == pytest.approx(-0.18, abs=0.01)
    assert x[moving].max() == pytest.approx(0.36, abs=0.015)
    # the compound wave: B_y changes sign inside it (a slow compound structure, BW88)
    assert np.interp(-0.06, x, ref["By"]) > 0 > np.interp(0.0, x, ref["By"])


def test_brio_wu_self_convergence_to_stored_reference():
    ref = _load("brio_wu")
    l1 = {}
    for n in (200, 400, 800):
        sol = _solve(mhd_fv.BRIO_WU, n)
        assert sol.n_floor == 0
        l1[n] = {k: np.mean(np.abs(getattr(sol, k) - np.interp(sol.x, ref["x"], ref[k])))
                 for k in ("rho", "By")}
    # measured L1(rho): 4.9e-3, 2.9e-3, 1.5e-3; L1(By): 6.5e-3, 4.2e-3, 1.9e-3
    for k in ("rho", "By"):
        assert l1[400][k] < 0.75 * l1[200][k] and l1[800][k] < 0.75 * l1[400][k], l1
    assert l1[800]["rho"] < 2.5e-3 and l1[800]["By"] < 3e-3, l1


# ----------------------------------------------------------------------------------------------
# Circularly polarised Alfven wave (exact nonlinear solution)
# ----------------------------------------------------------------------------------------------

AMP = 0.1


def _alfven_1d(n, limiter="mc"):
    x = (np.arange(n) + 0.5) / n
    By, Bz = AMP * np.sin(2 * np.pi * x), AMP * np.cos(2 * np.pi * x)
    prim = dict(rho=np.ones(n), vy=-By, vz=-Bz, By=By, Bz=Bz, P=np.full(n, 0.1))
    sol = mhd_fv.evolve_1d(prim, 1.0, 5.0 / 3.0, 0.0, 1.0, 1.0, limiter=limiter)   # one period
    err = np.mean(np.abs(sol.By - By)) + np.mean(np.abs(sol.Bz - Bz))
    # speed from the phase of the k = 1 Fourier mode of Bz + i By = AMP exp(2 pi i (x - v t))
    kernel = np.exp(-2j * np.pi * x)
    ratio = np.sum((sol.Bz + 1j * sol.By) * kernel) / np.sum((Bz + 1j * By) * kernel)
    speed = 1.0 - np.angle(ratio) / (2 * np.pi)
    return err, speed, abs(ratio)


def test_circularly_polarised_alfven_wave_1d():
    res = {n: _alfven_1d(n) for n in (32, 64, 128)}
    errs = np.array([res[n][0] for n in (32, 64, 128)])
    order = np.log2(errs[:-1] / errs[1:])      # measured 1.71, 1.88
    assert order[-1] > 1.75 and order[0] > 1.5, order
    err, speed, damping = res[128]
    assert errs[-1] < 6e-4, errs                # measured 3.8e-4
    assert abs(speed - 1.0) < 1e-3, speed       # v_A = Bx/sqrt(rho) = 1; measured 1 + 2.3e-4
    assert damping > 0.999, damping             # measured 0.99989


def _alfven_2d(ny):
    """CP Alfven wave along k ~ (1, 2) in the periodic box [0, 2] x [0, 1] (one period)."""
    ca, sa = 1 / math.sqrt(5.0), 2 / math.sqrt(5.0)
    lam = 2 / math.sqrt(5.0)
    k = 2 * np.pi / lam

    def prim(X, Y):
        ph = k * (X * ca + Y * sa)
        vperp = -AMP * np.sin(ph)
        return 1.0, -sa * vperp, ca * vperp, -AMP * np.cos(ph), 0.1, AMP * np.cos(ph)

    def az(X, Y):       # B = curl(A_z z): B_par = 1 along k plus the in-plane perturbation
        return (Y * ca - X * sa) + AMP / k * np.cos(k * (X * ca + Y * sa))

    grid = mhd_fv.Periodic2D(2 * ny, ny, 2.0, 1.0, 5.0 / 3.0, prim, az)
    c0 = grid.conserved_totals()
    grid.advance(lam)           # v_A = 1
    p = grid.primitives()
    X, Y = np.meshgrid(grid.x, grid.y, indexing="ij")
    ph = k * (X * ca + Y * sa)
    bperp = -sa * p["Bx"] + ca * p["By"]
    err = np.mean(np.abs(bperp - AMP * np.sin(ph))) + np.mean(np.abs(p["Bz"] - AMP * np.cos(ph)))
    return err, grid.max_divb(), np.abs(grid.conserved_totals() - c0).max()


def test_oblique_alfven_wave_2d_constrained_transport():
    e16, div16, cons16 = _alfven_2d(16)
    e32, div32, cons32 = _alfven_2d(32)
    assert e32 < 5e-3, e32                      # measured 1.2e-2 (32 x 16), 4.1e-3 (64 x 32)
    assert np.log2(e16 / e32) > 1.4, (e16, e32)  # measured 1.59
    assert max(div16, div32) < 1e-11
    assert max(cons16, cons32) < 1e-12


# ----------------------------------------------------------------------------------------------
# 2D: reduction to 1D, Orszag-Tang
# ----------------------------------------------------------------------------------------------

def _double_tube_1d(problem, n, length=2.0):
    d = length / n
    s = (np.arange(n) + 0.5) * d
    inside = (s > 0.5) & (s < 1.5)
    return {k: np.where(inside, problem["left"][k], problem["right"][k])
            for k in mhd_fv.PRIMITIVES_1D}, d


@pytest.mark.parametrize("direction", ["x", "y"])
def test_2d_grid_aligned_flow_reduces_to_1d(direction):
    """Periodic double Ryu-Jones 2a tube along x or y: the CT scheme reproduces the 1D scheme
    to round-off (all three v and B components active)."""
    problem, n, t, length = mhd_fv.RYU_JONES_2A, 100, 0.1, 2.0
    gamma, bn = problem["gamma"], problem["left"]["Bx"]
    prim, d = _double_tube_1d(problem, n, length)
    sol = mhd_fv.evolve_1d(prim, bn, gamma, 0.0, length, t, bc="periodic")
    along_x = direction == "x"
    # 1D (n, t1, t2) = (x, y, z) maps to 2D (x, y, z) along x and to (y, z, x) along y
    trans_field = prim["By"] if along_x else prim["Bz"]
    cum = np.concatenate([[0.0], np.cumsum(trans_field) * d])

    def init(X, Y):
        s = X if along_x else Y
        i = np.clip(np.floor(s / d).astype(int), 0, n - 1)
        q = {k: v[i] for k, v in prim.items()}
        if along_x:
            return q["rho"], q["vx"], q["vy"], q["vz"], q["P"], q["Bz"]
        return q["rho"], q["vz"], q["vx"], q["vy"], q["P"], q["By"]

    def az(X, Y):
        if along_x:
            return bn * Y - cum[np.rint(X / d).astype(int)]
        return -bn * X + cum[np.rint(Y / d).astype(int)]

    wide = 4 * 100 * d        # 4 cells of 100 d across: the CFL limit is set by the tube
    shape = (n, 4, length, wide) if along_x else (4, n, wide, length)
    grid = mhd_fv.Periodic2D(shape[0], shape[1], shape[2], shape[3], gamma, init, az)
    grid.advance(t)
    assert grid.nsteps == sol.nsteps
    p = grid.primitives()
    names = (("rho", "rho"), ("vx", "vx"), ("vy", "vy"), ("vz", "vz"), ("By", "By"),
             ("Bz", "Bz"), ("P", "P"))
    if not along_x:
        names = (("rho", "rho"), ("vx", "vy"), ("vy", "vz"), ("vz", "vx"), ("By", "Bz"),
                 ("Bz", "Bx"), ("P", "P"))
    for k1, k2 in names:
        one = getattr(sol, k1)
        two = p[k2] if along_x else p[k2].T
        np.testing.assert_allclose(two, np.broadcast_to(one[:, None], two.shape), atol=1e-12,
                                   err_msg=k1)
    assert grid.max_divb() < 1e-11


@pytest.fixture(scope="module")
def orszag_tang_64():
    return mhd_fv.solve_orszag_tang(64, 1.0)


def test_orszag_tang_conservation_and_divergence(orszag_tang_64):
    res = orszag_tang_64
    assert res["n_floor"] == 0
    assert res["max_divb"] < 1e-11
    # conservative scheme: mass, momentum and total energy to round-off
    assert np.all(np.abs(res["conserved_drift"]) < 1e-13), res["conserved_drift"]
    assert np.max(np.abs(res["etot"] / res["etot"][0] - 1.0)) < 1e-13
    total = res["ekin"] + res["emag"] + res["etherm"]
    np.testing.assert_allclose(total, res["etot"], rtol=1e-13)
    ek0, em0, eth0 = mhd_fv.orszag_tang_initial_energies()
    assert res["ekin"][0] == pytest.approx(ek0, rel=1e-12)
    # B from corner differences of A_z = face averages: amplitudes sin(a)/a, a = pi/n (B_x) and
    # 2 pi/n (B_y); the two-face mean giving cell-centred B is exact here (B_x indep. of x etc.)
    n = 64
    s1, s2 = np.sinc(1.0 / n), np.sinc(2.0 / n)          # np.sinc(z) = sin(pi z)/(pi z)
    assert res["emag"][0] == pytest.approx(em0 * 0.5 * (s1**2 + s2**2), rel=1e-12)
    assert res["etherm"][0] == pytest.approx(eth0, rel=1e-12)


def test_orszag_tang_64_energies_close_to_stored_reference(orszag_tang_64):
    ref = _load("orszag_tang")
    meta = json.loads(str(ref["meta"]))
    n_best = meta["best_resolution"]
    assert n_best >= 256
    assert ref["t"][-1] == pytest.approx(1.0)
    assert ref["rho_t05"].shape == (128, 128) and ref["P_t05"].shape == (128, 128)
    res = orszag_tang_64
    t = ref["t"]
    early = t <= 0.5 + 1e-12
    # measured max |E_64/E_ref - 1| (ref = 512^2): t <= 0.5: ekin 4.8 %, emag 5.7 %;
    # t <= 1: ekin 16.4 %, emag 15.4 % (the 64^2 run is more dissipative: both lower)
    for key, tol_early, tol_all in (("ekin", 0.07, 0.20), ("emag", 0.08, 0.20)):
        rel = np.interp(t, res["t"], res[key]) / ref[key] - 1.0
        assert np.abs(rel[early]).max() < tol_early, (key, np.abs(rel[early]).max())
        assert np.abs(rel).max() < tol_all, (key, np.abs(rel).max())
        assert rel[t >= 0.3].max() < 0.0, key
        # the stored lower resolutions converge monotonically towards the best run
        dev = [np.abs(np.interp(t, ref[f"t_n{n}"], ref[f"{key}_n{n}"]) / ref[key] - 1.0).max()
               for n in (64, 128, 256) if n < n_best]
        assert all(d2 < d1 for d1, d2 in zip(dev, dev[1:])), (key, dev)
    # the fresh 64^2 run reproduces the stored 64^2 series (same scheme, deterministic)
    np.testing.assert_allclose(res["t"], ref["t_n64"], rtol=1e-10)
    np.testing.assert_allclose(res["ekin"], ref["ekin_n64"], rtol=1e-8)
    # the reference run itself conserved energy, kept div B at round-off and needed no floor
    best = meta["runs"][str(n_best)]
    assert abs(best["etot_rel_change"]) < 1e-12 and best["max_divb"] < 1e-10
    assert best["pressure_floor_hits"] == 0
