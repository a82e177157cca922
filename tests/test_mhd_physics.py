"""SPMHD against reference solutions: MHD shock tubes and the Orszag-Tang vortex.

The shock tubes (Brio & Wu 1988; Ryu & Jones 1995 test 2a) are compared over the central half
with a converged finite-volume solution (HLLD Riemann solver, MUSCL + RK2, 4000 cells) of the
same Riemann problem, at two resolutions: the L1 errors must fall below measured bounds and
converge.  Discontinuities limit SPH (first-order dissipation) to order ~1/2-1 there.
"""
import numpy as np
import pytest

from starsph import driver
from starsph.config import config_from_text, default_config, resolved_yaml
from starsph.io.snapshot import find_snapshots, load_snapshot
from starsph.problems import mhd_shock_tube


def run_problem(tmp_path, problem, label, *overrides):
    cfg = config_from_text(resolved_yaml(default_config(problem)), overrides=overrides)
    out = tmp_path / label
    driver.run(cfg, out, progress=False)
    return cfg, load_snapshot(find_snapshots(out, cfg.name)[-1])


def tube_errors(tmp_path, problem, resolutions):
    errors = {}
    for res in resolutions:
        cfg, snap = run_problem(tmp_path, problem, f"{problem}{res}", f"problem.resolution={res}",
                                "problem.width=6", f"time.dt_output={float(cfg_t_end(problem))}")
        assert snap.time == pytest.approx(cfg_t_end(problem))
        errors[res] = mhd_shock_tube.l1_errors(snap, cfg)
    return errors


def cfg_t_end(problem):
    return float(default_config(problem).time.t_end)


def test_brio_wu_l1_errors_and_convergence(tmp_path):
    """Measured (cubic kernel, close-packed lattice, width 6, gamma = 2, t = 0.1):
    resolution 32: L1 rho 0.0285, P 0.0297, vx 0.0469, vy 0.110, By 0.0655;
    resolution 64: 0.0185, 0.0195, 0.0290, 0.0651, 0.0414 (orders 0.62-0.76)."""
    errors = tube_errors(tmp_path, "brio_wu", (32, 64))
    fine, coarse = errors[64], errors[32]
    bounds = {"rho": 0.021, "P": 0.022, "vx": 0.033, "vy": 0.073, "By": 0.047}
    for key, bound in bounds.items():
        assert fine[key] < bound, (key, errors)
    order = {k: np.log2(coarse[k] / fine[k]) for k in fine}
    assert all(order[k] > 0.45 for k in bounds), order


def test_ryu_jones_2a_l1_errors_and_convergence(tmp_path):
    """All seven waves of the 3-component Riemann problem (gamma = 5/3, t = 0.2). Measured:
    resolution 24: L1 rho 0.0282, P 0.0442, vx 0.0238, vy 0.0133, By 0.0247;
    resolution 48: 0.0189, 0.0277, 0.0135, 0.0098, 0.0144 (orders 0.45-0.82; v_y carries
    the thin rotational discontinuities, which SPH spreads over a few h)."""
    errors = tube_errors(tmp_path, "ryu_jones_2a", (24, 48))
    fine, coarse = errors[48], errors[24]
    bounds = {"rho": 0.022, "P": 0.032, "vx": 0.016, "vy": 0.0115, "By": 0.017}
    for key, bound in bounds.items():
        assert fine[key] < bound, (key, errors)
    order = {k: np.log2(coarse[k] / fine[k]) for k in fine}
    assert order["vy"] > 0.3 and all(order[k] > 0.45 for k in ("rho", "P", "vx", "By")), order


def orszag_tang_run(tmp_path, res):
    cfg, snap = run_problem(tmp_path, "orszag_tang", f"ot{res}", f"problem.resolution={res}",
                            "time.t_end=0.5", "time.dt_output=0.25")
    from starsph.io.evfile import read_ev
    ev = read_ev(tmp_path / f"ot{res}" / f"{cfg.name}01.ev")
    return snap, ev


def test_orszag_tang_energies_against_finite_volume(tmp_path):
    """E_kin and E_mag per unit area at t = 0.5 against the 512^2 HLLD + constrained-transport
    solution (stored, tools/make_mhd_reference.py). Measured: resolution 24 (5400 particles):
    -21 % and -27 %; 36 (12 696): -16 % and -18 %; 48: -13 % and -13.5 % (SPMHD dissipates
    more than the grid at this resolution, and converges towards it).  The total energy rises
    by 0.7 % and 0.6 %: the Borve correction is not energy conserving (it is off for beta > 10)."""
    from starsph.problems import orszag_tang
    ref = orszag_tang.reference_energies()
    errs = {}
    for res in (24, 36):
        snap, ev = orszag_tang_run(tmp_path, res)
        assert snap.time == pytest.approx(0.5)
        e = orszag_tang.energies_per_area(ev, orszag_tang.slab_depth(snap.box))
        assert e["ekin"][0] == pytest.approx(25 / (72 * np.pi), rel=2e-3)     # exact initial values
        assert e["emag"][0] == pytest.approx(1 / (8 * np.pi), rel=2e-3)
        errs[res] = {k: e[k][-1] / np.interp(0.5, ref["time"], ref[k]) - 1 for k in ("ekin", "emag")}
        drift = (ev["etot"][-1] - ev["etot"][0]) / ev["etot"][0]
        assert abs(drift) < 0.01, drift
        assert ev["hdivbbave"].max() < 0.05
    assert abs(errs[36]["ekin"]) < 0.19 and abs(errs[36]["emag"]) < 0.21, errs
    assert abs(errs[36]["ekin"]) < abs(errs[24]["ekin"]) and abs(errs[36]["emag"]) < abs(errs[24]["emag"])


def test_orszag_tang_low_resolution_map_is_unchanged(tmp_path):
    """Regression guard: the t = 0.5 density and pressure maps of a resolution-24 run, stored
    in tests/data, are reproduced to 1e-6 (round-off differences between machines stay far
    below that over these 60 steps).  Stored again when the cleaning speed gained its
    compression term (mhd.cleaning.compression), which changed the maps by 2.3e-3 (rho) and
    2.7e-3 (P) of their maxima; the energy errors at t = 0.5 stay those quoted above
    (-20.8 %, -27.0 % at 24; -16.0 %, -17.6 % at 36)."""
    from pathlib import Path

    from starsph.problems import orszag_tang
    snap, _ = orszag_tang_run(tmp_path, 24)
    rho, pressure = orszag_tang.maps(snap, npix=32)
    stored = np.load(Path(__file__).parent / "data" / "orszag_tang_res24_t05.npz")
    assert np.abs(rho - stored["rho"]).max() < 1e-6 * stored["rho"].max()
    assert np.abs(pressure - stored["P"]).max() < 1e-6 * stored["P"].max()


def test_mach25_shocks(tmp_path):
    """Two Mach-25 fast shocks (Dai & Woodward 1994). The jump conditions give the shocked plateau
    rho = 3.9818, P = 1806.2, B_y = 15.952/sqrt(4 pi) and shock fronts at x = +-0.3710 at
    t = 0.03 (solved directly and by the HLLD solver).  Measured at resolution 32 (14 400
    particles): plateau rho 3.971 (0.3 % low, std 0.009), P 1800.6, B_y sqrt(4 pi) 15.94;
    half-height of the density jump at +-0.3777 (SPH spreads a shock over ~2h); energy change
    -7e-4 of the total."""
    cfg, snap = run_problem(tmp_path, "mhd_mach25", "m25", "problem.resolution=32",
                            "problem.width=6", "time.dt_output=0.03")
    x, rho, pressure = snap["xyz"][:, 0], snap["rho"], snap["pressure"]
    plateau = (np.abs(x) > 0.12) & (np.abs(x) < 0.3)          # outside the wall-heating dip
    assert rho[plateau].mean() == pytest.approx(3.9818, rel=0.01)
    assert pressure[plateau].mean() == pytest.approx(1806.2, rel=0.01)
    assert snap["Bxyz"][plateau, 1].mean() * np.sqrt(4 * np.pi) == pytest.approx(15.952, rel=0.01)
    order = np.argsort(x)
    for side in (1, -1):
        xs = side * np.linspace(0.2, 0.6, 4001)
        grid = np.sort(xs)
        front = grid[np.argmin(np.abs(np.interp(grid, x[order], rho[order]) - 2.49))]
        assert abs(abs(front) - 0.371) < 0.015, front
    from starsph.io.evfile import read_ev
    ev = read_ev(tmp_path / "m25" / f"{cfg.name}01.ev")
    assert abs(ev["etot"][-1] / ev["etot"][0] - 1) < 3e-3


def test_ideal_mhd_run_conserves_energy_to_integrator_accuracy(tmp_path):
    """Orszag-Tang at resolution 16 to t = 0.2 without the (non-conservative) Borve term and
    without the parabolic cleaning decay: kinetic + thermal + magnetic + psi energy changes by
    9.8e-5 at C_cour = 0.3 and 2.4e-5 at 0.15, i.e. at second order in the timestep (the
    leapfrog's), while viscosity, conductivity, resistivity and hyperbolic cleaning stay on."""
    from starsph.io.evfile import read_ev
    drift = {}
    for c in (0.3, 0.15):
        cfg, _ = run_problem(tmp_path, "orszag_tang", f"e{c}", "problem.resolution=16",
                             "time.t_end=0.2", "time.dt_output=0.2",
                             "mhd.tensile_correction=none", "mhd.cleaning.sigma=0",
                             f"time.C_cour={c}", f"time.C_force={c * 0.25 / 0.3}")
        e = read_ev(tmp_path / f"e{c}" / f"{cfg.name}01.ev")["etot"]
        drift[c] = np.max(np.abs(e - e[0])) / e[0]
    assert drift[0.3] < 2e-4, drift
    assert np.log2(drift[0.3] / drift[0.15]) > 1.6, drift
