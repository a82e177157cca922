"""Phantom's implicit radiation test problem on starsph's implicit update (docs/radiation_phantom.md).

The problem is Phantom's ``setup_radiation_diffusion_problem_sinusoid`` (src/tests/
test_radiation.f90, Price et al. 2018, PASA 35, e031): a periodic close-packed lattice in the
box [-0.5, 0.5] x [-0.1, 0.1]^2 (code units au, solar mass, G = 1), density 2.5e-24, constant
opacity 1 cm^2/g, gamma 5/3, mean molecular weight 2, gas at 100 K, xi = E/rho =
xi0 (1 + 0.1 sin(2 pi x)) with xi0 = a (100 K)^4 / rho0, no velocity.  With rho this low the
gas-radiation exchange is negligible and xi diffuses: the mode decays as exp(-D k^2 t),
D = c / (3 kappa rho), k = 2 pi.  As in Phantom's test (limit_radiation_flux = .false.), the
flux limiter is off: lambda = 1/3 (:class:`FixedLambdaFLD`).

This script builds that lattice exactly as Phantom's ``set_unifdis('closepacked')`` does (its
periodic branch), with Phantom's physical constants (src/main/physcon.f90), solves h and rho
as tests/test_radiation.py's static_particles does, and steps ``ImplicitFLD.step`` with the
settings a run's ``radiation`` section builds by default (CG/ICC, reused preconditioner, Krylov
rtol, Picard tolerance and forcing from starsph.radiation.config), at the steps
dt = dtfac x 6.7e-24 (Phantom's test forces 6.7e-24).  Per case it prints the Picard and CG
iterations per step, the median wall time of an update, the final amplitude of the sine mode
(the projection sum (xi/xi0 - 1) sin kx / sum sin^2 kx, as the modified Phantom test prints
it) and its error against the analytic amplitude 0.1 exp(-D k^2 t), backward Euler on the
continuum operator and backward Euler on the code's own SPH operator (:func:`references`);
with ``--phantom`` (the modified test binary) each case runs in Phantom first, parsed from its
output (Jacobi sweeps per update, their wall time, the amplitude).

    NUMBA_NUM_THREADS=1 python tools/rad_phantom_compare.py --nx 32 64 --dtfac 1 8 64 \\
        --t-end 64 --phantom /path/to/phantom/bin/phantomtest --json out.json

``--t-end`` is in units of the 6.7e-24 step (so 64 = 64, 8 and 1 steps of the three dtfac).
"""
from __future__ import annotations

import argparse
import json
import math
import os
import re
import subprocess
import tempfile
import time

import numpy as np

from starsph.density import density_pass
from starsph.kernels import kernel_info
from starsph.radiation import ConstantOpacity, ImplicitFLD, KrylovSettings
from starsph.radiation.config import NonlinearConfig, SolverConfig
from starsph.tree import build_tree, morton_order, update_node_h
from starsph.tree.groups import Gas, KernelArgs
from starsph.tree.neighbours import neighbour_lists

# Phantom's constants (src/main/physcon.f90), cgs
C_LIGHT = 2.997924e10
GRAV = 6.672041e-8
RADCONST = 7.5646e-15
RGAS = 8.31446261815324e7
SOLARM = 1.9891e33
AU = 1.496e13

#: the problem (Phantom's src/tests/test_radiation.f90)
BOX_LO = np.array([-0.5, -0.1, -0.1])
BOX_HI = np.array([0.5, 0.1, 0.1])
RHO0 = 2.5e-24                 # code units
KAPPA_CGS = 1.0
GAMMA, GMW, TREF = 5.0 / 3.0, 2.0, 100.0
DT_TEST = 6.7e-24              # the step Phantom's test forces (code units)
KERNEL = kernel_info("cubic")


class CodeUnits:
    """au, solar mass and G = 1, as Phantom's test sets them (set_units)."""
    udist, umass = AU, SOLARM
    utime = math.sqrt(AU ** 3 / (GRAV * SOLARM))
    uergg = (AU / utime) ** 2
    c = C_LIGHT / (AU / utime)
    a = RADCONST * AU * utime ** 2 / SOLARM          # erg cm^-3 K^-4 in code units
    kappa = KAPPA_CGS * SOLARM / AU ** 2             # cm^2 g^-1 in code units
    c_v = RGAS / ((GAMMA - 1.0) * GMW) / uergg       # u = c_v T (Phantom: Tref / cv1)


def closepacked(psep, lo=BOX_LO, hi=BOX_HI):
    """Phantom's set_unifdis('closepacked') with periodic boundaries (not centred): layers of
    rows offset by half a spacing, three layers repeating in z, ny even and nz a multiple of
    3, the spacings stretched to fit the box."""
    dbox = hi - lo
    eps = np.finfo(float).eps
    nx = int((1.0 - eps) * dbox[0] / psep) + 1
    ny = int((1.0 - eps) * dbox[1] / (psep * math.sqrt(0.75))) + 1
    nz = int((1.0 - eps) * dbox[2] / (psep * math.sqrt(6.0) / 3.0)) + 1
    ny, nz = 2 * (ny // 2), 3 * (nz // 3)
    dx, dy, dz = dbox[0] / nx, dbox[1] / ny, dbox[2] / nz
    delx, dely = 0.5 * psep, dy / 3.0            # Phantom keeps delx = psep/2
    k, l, m = np.meshgrid(np.arange(1, nx + 1), np.arange(1, ny + 1), np.arange(1, nz + 1),
                          indexing="ij")
    k, l, m = (a.transpose(2, 1, 0).ravel() for a in (k, l, m))   # x fastest, as Phantom
    jy, jz = l % 2, m % 3
    xs = np.full(k.shape, lo[0] + 0.5 * delx)
    ys = np.full(k.shape, lo[1] + 0.5 * dely)
    zs = lo[2] + 0.5 * dz
    third, second = jz == 0, jz == 2
    ys[third] += 2.0 * dely
    xs[third & (jy == 0)] += delx
    ys[second] += dely
    xs[second & (jy == 1)] += delx
    xs[(jz == 1) & (jy == 0)] += delx
    xyz = np.stack([xs + (k - 1) * dx, ys + (l - 1) * dy, zs + (m - 1) * dz])
    return np.ascontiguousarray(xyz)


def particles(nx):
    """The lattice at psep = 1/nx with h, rho, Omega and the CSR lists (periodic box)."""
    xyz_phantom = closepacked(1.0 / nx)
    period = BOX_HI - BOX_LO
    xyz0 = xyz_phantom - BOX_LO[:, None]          # the tree's box is [0, period)
    perm, keys = morton_order(xyz0, np.zeros(3), period)
    xyz = np.ascontiguousarray(xyz0[:, perm])
    n = xyz.shape[1]
    m = np.full(n, RHO0 * np.prod(period) / n)
    h = np.full(n, KERNEL.hfact / nx)             # Phantom's start: hfact x deltax
    tree = build_tree(keys, xyz, h, m, 16)
    rho, omega, divv, nn = np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n, np.int64)
    zero3 = np.zeros((3, n))
    gas = Gas.of(xyz=xyz, vxyz=zero3, axyz=zero3, m=m, h=h, rho=rho, omega=omega, divv=divv,
                 curlv=np.zeros((3, n)))
    nfail = density_pass(KernelArgs.of(KERNEL), KERNEL.hfact, 1e-10,
                         0.49 * period.min() / KERNEL.radkern, tree, gas, period,
                         np.ones(n, np.bool_), np.zeros(n), nn)
    if nfail:
        raise RuntimeError(f"density: {nfail} particles failed")
    update_node_h(tree, h)
    offsets, nbrs = neighbour_lists(tree, xyz, h, period, KERNEL.radkern)
    x = xyz[0] + BOX_LO[0]                        # Phantom's x
    return dict(xyz=xyz, x=x, m=m, h=h, rho=rho, omega=omega, period=period,
                offsets=offsets, nbrs=nbrs)


class FixedLambdaFLD(ImplicitFLD):
    """The update with lambda = 1/3 everywhere: Phantom's test sets limit_radiation_flux =
    .false. (the gas is optically thin, kappa rho L ~ 2e-17 over the box, so the limiter would
    switch the diffusion off; the analytic decay is that of lambda = 1/3)."""

    def limiter(self, geometry, rho, E, T, kappa_R=None):
        kr = self.opacity.rosseland(rho, T) if kappa_R is None else kappa_R
        return np.full(rho.shape, 1.0 / 3.0), kr * rho


def default_update():
    """The update (lambda = 1/3) with the settings build_radiation makes from a default
    radiation section."""
    s, nl = SolverConfig(), NonlinearConfig()
    solver = KrylovSettings(s.ksp_type, s.pc_type, s.rtol, s.atol, s.max_it,
                            s.petsc_option_pairs(), s.reuse_preconditioner)
    u = CodeUnits
    fld = FixedLambdaFLD(ConstantOpacity(u.kappa), u.c_v, u.a, u.c, KERNEL, solver=solver,
                      tol=nl.rtol, max_iterations=nl.max_iterations, forcing=nl.forcing)
    return fld, dict(ksp=s.ksp_type, pc=s.pc_type, krylov_rtol=s.rtol,
                     reuse_pc=s.reuse_preconditioner, picard_tol=nl.rtol, forcing=nl.forcing)


def _radial_dwdr(p, rows, cols):
    """F(r, h_i) / r and F(r, h_j) / r on the CSR pairs (zero for the self pair)."""
    d = p["xyz"][:, rows] - p["xyz"][:, cols]
    per = p["period"][:, None]
    d -= per * np.round(d / per)
    r = np.sqrt(np.sum(d * d, axis=0))
    out = []
    for h in (p["h"][rows], p["h"][cols]):
        q = np.where(r > 0, r / h, 0.0)
        # the cubic spline's dW/dq (Monaghan & Lattanzio 1985), norm 1/pi in 3D
        df = np.where(q < 1.0, -3.0 * q + 2.25 * q * q,
                      np.where(q < 2.0, -0.75 * (2.0 - q) ** 2, 0.0))
        with np.errstate(divide="ignore", invalid="ignore"):
            out.append(np.where(r > 0, df / (math.pi * h ** 4) / r, 0.0))
    return out


def amplitude(x, xi, xi0, k):
    s = np.sin(k * x)
    return float(np.sum((xi / xi0 - 1.0) * s) / np.sum(s * s))


def pair_coupling(p, fld, phantom_form=False):
    """V_i V_j Fbar_ij / r_ij on the CSR pairs: starsph's (implicit.py, Fbar = (F(h_i) +
    F(h_j)) / 2), or Phantom's (radiation_implicit.f90, fill_arrays: each F times its particle's
    grad-h factor 1/Omega), ``phantom_form``."""
    if not phantom_form:
        return fld.geometry(p["offsets"], p["nbrs"], p["xyz"], p["h"], p["m"], p["rho"],
                            p["omega"], p["period"]).coupling
    rows = np.repeat(np.arange(p["m"].size), np.diff(p["offsets"]))
    cols = p["nbrs"]
    vol = p["m"] / p["rho"]
    fi_over_r, fj_over_r = _radial_dwdr(p, rows, cols)
    return vol[rows] * vol[cols] * 0.5 * (fi_over_r / p["omega"][rows]
                                          + fj_over_r / p["omega"][cols])


def effective_k2(p, coupling):
    """The Rayleigh quotient -<s, L s> / (D <s, s>_V) of the SPH diffusion operator on the sine
    mode s = sin(kx): the mode's decay rate per unit D in the spatial discretisation (k^2 for
    the continuum)."""
    rows = np.repeat(np.arange(p["m"].size), np.diff(p["offsets"]))
    k = 2.0 * math.pi / (BOX_HI[0] - BOX_LO[0])
    s = np.sin(k * p["x"])
    Ls = np.zeros_like(s)
    np.add.at(Ls, rows, 2.0 * coupling * (s[rows] - s[p["nbrs"]]))      # D_i + D_j = 2
    return float(-(s @ Ls) / ((p["m"] / p["rho"]) @ (s * s)))


def own_backward_euler(p, coupling, dt, nsteps):
    """The mode's amplitude after ``nsteps`` backward-Euler steps of pure diffusion (lambda =
    1/3, D_i = c / (3 kappa rho_i), as both codes have it; the exchange, c kappa rho dt ~ 1e-34,
    is left out) on this
    SPH operator, each solved by SciPy's CG to a relative residual of 1e-13: the solution a
    fully converged solve of that code gives."""
    import scipy.sparse as sp
    import scipy.sparse.linalg as spla
    n = p["m"].size
    rows = np.repeat(np.arange(n), np.diff(p["offsets"]))
    D = CodeUnits.c / (3.0 * CodeUnits.kappa * p["rho"])
    off = dt * (D[rows] + D[p["nbrs"]]) * coupling        # <= 0; the self pair has 0
    vol = p["m"] / p["rho"]
    A = sp.csr_matrix((off, p["nbrs"], p["offsets"]), shape=(n, n))
    A = A + sp.diags(vol - np.bincount(rows, weights=off, minlength=n))
    k = 2.0 * math.pi / (BOX_HI[0] - BOX_LO[0])
    e = 0.1 * np.sin(k * p["x"])                  # the perturbation of xi / xi0 (linear)
    precond = sp.diags(1.0 / A.diagonal())
    for _ in range(nsteps):
        b = vol * e
        e, info = spla.cg(A, b, x0=e, rtol=1e-13, atol=0.0, M=precond, maxiter=100000)
        if info != 0:
            raise RuntimeError(f"reference CG did not converge (info {info})")
    s = np.sin(k * p["x"])
    return float(e @ s / (s @ s))


def references(p, fld, dt, nsteps, phantom_form=False):
    """The amplitudes the mode should have after ``nsteps`` steps of dt: the analytic
    0.1 exp(-D k^2 t), backward Euler on the continuum operator 0.1 (1 + D k^2 dt)^-n, and
    backward Euler on the code's own SPH operator (:func:`own_backward_euler`)."""
    D = CodeUnits.c / (3.0 * CodeUnits.kappa * RHO0)
    k = 2.0 * math.pi / (BOX_HI[0] - BOX_LO[0])
    coupling = pair_coupling(p, fld, phantom_form)
    return dict(analytic=0.1 * math.exp(-k * k * D * dt * nsteps),
                be_continuum=0.1 * (1.0 + k * k * D * dt) ** (-nsteps),
                be_own=own_backward_euler(p, coupling, dt, nsteps),
                k2_over_k2=effective_k2(p, coupling) / (k * k))


def errors(amp, ref):
    return dict(err_analytic=amp / ref["analytic"] - 1.0,
                err_be_continuum=amp / ref["be_continuum"] - 1.0,
                err_be_own=amp / ref["be_own"] - 1.0)


def run(nx, dtfac, t_end, fld, p=None):
    """Step the problem ``round(t_end / dtfac)`` times at dt = dtfac x 6.7e-24."""
    p = particles(nx) if p is None else p
    u = CodeUnits
    n = p["m"].size
    k = 2.0 * math.pi / (BOX_HI[0] - BOX_LO[0])
    xi0 = u.a * TREF ** 4 / RHO0
    xi = xi0 * (1.0 + 0.1 * np.sin(k * p["x"]))
    ugas = np.full(n, TREF * u.c_v)
    D = u.c / (3.0 * u.kappa * RHO0)
    dt = dtfac * DT_TEST
    nsteps = max(1, int(round(t_end / dtfac)))
    out = dict(nx=nx, npart=n, dtfac=dtfac, dt=dt, D=D, diffusion_number=dt * D * nx ** 2,
               nsteps=nsteps, steps=[])
    t = 0.0
    for step in range(1, nsteps + 1):
        t0 = time.perf_counter()
        ugas, xi, rep = fld.step(dt, p["offsets"], p["nbrs"], p["xyz"], p["h"], p["m"],
                                 p["rho"], p["omega"], ugas, xi, p["period"])
        wall = time.perf_counter() - t0
        t += dt
        exact = xi0 * (1.0 + 0.1 * np.sin(k * p["x"]) * math.exp(-k * k * D * t))
        out["steps"].append(dict(
            step=step, t=t, wall=wall, picard=rep.picard_iterations,
            krylov=list(rep.krylov_iterations), amplitude=amplitude(p["x"], xi, xi0, k),
            max_rel_err=float(np.max(np.abs(xi / exact - 1.0)))))
    return out


def summary(r, ref):
    st = r["steps"]
    picard = [s["picard"] for s in st]
    krylov = [sum(s["krylov"]) for s in st]
    walls = sorted(s["wall"] for s in st)
    last = st[-1]
    return dict(picard_per_step=sum(picard) / len(st), krylov_per_step=sum(krylov) / len(st),
                krylov_per_solve=sum(krylov) / sum(picard), wall_median=walls[len(walls) // 2],
                amplitude=last["amplitude"], max_rel_err=last["max_rel_err"], **ref,
                **errors(last["amplitude"], ref))


# ----------------------------------------------------------------------------- Phantom's side
_NUM = r"([-+0-9.Ee]+)"


def parse_phantom(text, dt):
    """The modified Phantom test's output (docs/radiation_phantom.md): per step the Jacobi
    iterations of each implicit update, their wall time, and the amplitude it prints."""
    head = re.search(r"radphantom: tol_rad =\s*" + _NUM + r"\s+itsmax_rad =\s*(\d+)", text)
    setup = re.search(r"radphantom: npart =\s*(\d+).*dt\*D/psep\^2 =\s*" + _NUM, text)
    if head is None or setup is None or "radphantom: begin stepping" not in text:
        raise RuntimeError("not the output of the modified Phantom test:\n" + text[-2000:])
    body = text.split("radphantom: begin stepping", 1)[1]
    steps, its, walls = [], [], []
    for line in body.splitlines():
        m = re.search(r"succeeded with\s+(\d+) iterations", line)
        if m:
            its.append(int(m.group(1)))
        elif "maximum iterations reached" in line:
            its.append(-1)                                  # not converged: flagged
        m = re.search(r"do_radiation_implicit wall s:\s*" + _NUM + r"\s+dt:\s*" + _NUM, line)
        if m and abs(float(m.group(2)) / dt - 1.0) < 1e-6:
            walls.append(float(m.group(1)))
        m = re.search(r"radphantom: step\s+(\d+) t =\s*" + _NUM + r" amplitude =\s*" + _NUM +
                      r" analytic =\s*" + _NUM + r" max \|xi/exact - 1\| =\s*" + _NUM +
                      r" step wall s =\s*" + _NUM, line)
        if m:
            steps.append(dict(step=int(m.group(1)), t=float(m.group(2)),
                              amplitude=float(m.group(3)), analytic=float(m.group(4)),
                              max_rel_err=float(m.group(5)), step_wall=float(m.group(6)),
                              iterations=its, update_walls=walls))
            its, walls = [], []
    return dict(tol_rad=float(head.group(1)), itsmax_rad=int(head.group(2)),
                npart=int(setup.group(1)), diffusion_number=float(setup.group(2)), steps=steps)


def run_phantom(binary, nx, dtfac, nsteps, itsmax, tol):
    """Run the modified test (``phantomtest radiation``) for one case on one thread."""
    env = dict(os.environ, RADTEST_NX=str(nx), RADTEST_DTFAC=repr(float(dtfac)),
               RADTEST_NSTEPS=str(nsteps), RADTEST_ITSMAX=str(itsmax), RADTEST_TOL=repr(tol),
               RADTEST_ZERO_DRAD="1", OMP_NUM_THREADS="1")
    with tempfile.TemporaryDirectory() as tmp:
        proc = subprocess.run([binary, "radiation"], cwd=tmp, env=env, capture_output=True,
                              text=True)
    return parse_phantom(proc.stdout + proc.stderr, dtfac * DT_TEST)


def phantom_summary(r, ref):
    st = r["steps"]
    its = [i for s in st for i in s["iterations"]]
    walls = sorted(w for s in st for w in s["update_walls"])
    last = st[-1]
    return dict(updates_per_step=len(its) / len(st),
                iterations_per_update=(sum(its) / len(its)) if -1 not in its else float("nan"),
                first=its[0], last=its[-1], not_converged=its.count(-1),
                wall_median=walls[len(walls) // 2], amplitude=last["amplitude"],
                max_rel_err=last["max_rel_err"], **ref, **errors(last["amplitude"], ref))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--nx", type=int, nargs="+", default=[32], help="1/psep")
    ap.add_argument("--dtfac", type=float, nargs="+", default=[1.0, 8.0, 64.0],
                    help="dt in units of Phantom's test step 6.7e-24")
    ap.add_argument("--t-end", type=float, default=64.0,
                    help="end time in units of 6.7e-24 (the same for every dtfac)")
    ap.add_argument("--phantom", help="the modified test binary (bin/phantomtest): run each "
                    "case in Phantom first, then in starsph")
    ap.add_argument("--phantom-logs", help="instead of running Phantom, read its output of each "
                    "case from this folder, as ph_nx<nx>_f<dtfac>.log (docs/radiation_phantom.md)")
    ap.add_argument("--itsmax", type=int, default=1000000, help="Phantom's itsmax_rad")
    ap.add_argument("--tol-rad", type=float, default=1e-6, help="Phantom's tol_rad")
    ap.add_argument("--json", help="write every step's numbers here")
    ap.add_argument("--verbose", action="store_true", help="print every step")
    args = ap.parse_args(argv)
    fld, settings = default_update()
    print("starsph ImplicitFLD defaults:", settings)
    results = []
    # compile the kernels on a small case first, so no timed step includes it
    run(min(args.nx), args.dtfac[0], args.dtfac[0], fld)
    print("errors of the final amplitude against: the analytic decay, backward Euler on the "
          "continuum operator, backward Euler on the code's own SPH operator (k2_eff/k^2)")
    print(f"{'code':>7} {'nx':>4} {'N':>7} {'dtD/dx^2':>8} {'steps':>5} {'iterations per step':<44}"
          f" {'wall/upd s':>10} {'amplitude':>11} {'vs exact':>9} {'vs BE':>9} {'vs ownBE':>9}"
          f" {'k2eff/k2':>8}")
    for nx in args.nx:
        p = particles(nx)
        for dtfac in args.dtfac:
            nsteps = max(1, int(round(args.t_end / dtfac)))
            dt = dtfac * DT_TEST
            log = (os.path.join(args.phantom_logs, f"ph_nx{nx}_f{dtfac:g}.log")
                   if args.phantom_logs else None)
            if args.phantom or (log and os.path.exists(log)):
                if log and os.path.exists(log):
                    with open(log) as f:
                        ph = parse_phantom(f.read(), dt)
                else:
                    ph = run_phantom(args.phantom, nx, dtfac, nsteps, args.itsmax, args.tol_rad)
                ps = phantom_summary(ph, references(p, fld, dt, nsteps, phantom_form=True))
                ph["summary"] = ps
                results.append(dict(code="phantom", nx=nx, dtfac=dtfac, **ph))
                its = (f"Jacobi {ps['iterations_per_update']:.1f} ({ps['first']}..{ps['last']},"
                       f" tol_rad {ph['tol_rad']:.0e}, {ps['not_converged']} unconv.)")
                print(f"{'phantom':>7} {nx:4d} {ph['npart']:7d} {ph['diffusion_number']:8.2f} "
                      f"{nsteps:5d} {its:<44} {ps['wall_median']:10.4f} {ps['amplitude']:11.5e} "
                      f"{ps['err_analytic']:9.2e} {ps['err_be_continuum']:9.2e} "
                      f"{ps['err_be_own']:9.2e} {ps['k2_over_k2']:8.5f}", flush=True)
            r = run(nx, dtfac, args.t_end, fld, p)
            s = summary(r, references(p, fld, dt, nsteps))
            r["summary"] = s
            results.append(dict(code="starsph", **r))
            if args.verbose:
                for st in r["steps"]:
                    print(f"   step {st['step']}: Picard {st['picard']} CG {st['krylov']} "
                          f"wall {st['wall']:.4f} s amplitude {st['amplitude']:.6e}")
            its = (f"Picard {s['picard_per_step']:.2f}, CG {s['krylov_per_step']:.1f} "
                   f"({s['krylov_per_solve']:.1f}/solve)")
            print(f"{'starsph':>7} {nx:4d} {r['npart']:7d} {r['diffusion_number']:8.2f} "
                  f"{nsteps:5d} {its:<44} {s['wall_median']:10.4f} {s['amplitude']:11.5e} "
                  f"{s['err_analytic']:9.2e} {s['err_be_continuum']:9.2e} "
                  f"{s['err_be_own']:9.2e} {s['k2_over_k2']:8.5f}", flush=True)
    if args.json:
        with open(args.json, "w") as f:
            json.dump(dict(settings=settings, results=results), f, indent=1)


if __name__ == "__main__":
    main()
