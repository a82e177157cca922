"""A turbulent, magnetised, self-gravitating cloud that collapses and forms sinks.

The set-up of Bate, Bonnell & Bromm (2003) and Price & Bate (2008): a uniform sphere of mass M
and radius R at rest plus a Gaussian random velocity field with P(k) ~ k^-4 scaled to a virial
ratio (E_kin = |E_grav| in those papers) or an rms Mach number, a uniform field B_0 set by the
mass-to-flux ratio mu in units of the critical value (M/Phi)_crit = (c_1/3 pi) sqrt(5/G)
(Mouschovias & Spitzer 1976), the barotropic EOS and sink particles.  Optionally the cloud
sits in a low-density medium filling a periodic cube (Price & Bate 2007; Phantom's
``setup_sphereinbox``), in pressure equilibrium through the EOS's warm branch; gravity stays
isolated.  With the ideal gas (eos.type adiabatic, e.g. with radiation, Price & Bate 2009) the
cloud starts at problem.temperature (10 K) and the medium is hotter by the density contrast.
Solid-body rotation and an azimuthal m-mode perturbation give the Boss & Bodenheimer (1979)
test of Bate & Burkert (1997).  The report is a column density map with the
sinks marked.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from ..config import FREQUENCY, LENGTH, MASS, TEMPERATURE, to_code
from ..ics.sphere import sphere_in_box, uniform_field_from_mass_to_flux, uniform_sphere
from ..ics.turbulence import normalise_to_mach, normalise_to_virial, turbulent_velocities
from ..particles import ParticleSet
from ..state import Box, SimState
from ._report import pyplot, run_snapshots


def initial_conditions(cfg, phys) -> SimState:
    prob = cfg.problem
    units = cfg.units.code_units()
    mass = to_code(prob.mass, units, MASS)
    radius = to_code(prob.radius, units, LENGTH)
    box = None
    if prob.medium is None:
        sphere = uniform_sphere(prob.n, radius, mass, placement=prob.placement,
                                seed=prob.seed, hfact=phys.hfact)
    else:
        side = prob.medium.box_side * radius
        sphere = sphere_in_box(prob.n, radius, mass,
                               density_contrast=prob.medium.density_contrast, box_size=side,
                               placement=prob.placement, seed=prob.seed, hfact=phys.hfact)
        half = 0.5 * sphere.box_side
        box = Box((-half,) * 3, (half,) * 3, (True, True, True))
    cloud = sphere.in_sphere
    if prob.perturbation is not None:
        sphere.xyz[:, cloud] = azimuthal_perturbation(sphere.xyz[:, cloud],
                                                      prob.perturbation.m,
                                                      prob.perturbation.amplitude)
    features = ("mhd",) if phys.mhd else ()
    p = ParticleSet.from_arrays(sphere.xyz, sphere.m, sphere.h, features=features)
    cs2 = isothermal_cs2(prob, phys, units)
    turb = prob.turbulence
    if turb is not None:                             # the cloud moves, the medium is at rest
        xc, mc = sphere.xyz[:, cloud], sphere.m[cloud]
        v = turbulent_velocities(xc, (-radius,) * 3, 2.0 * radius, m=mc,
                                 ngrid=turb.ngrid, power_index=turb.power_index,
                                 solenoidal_fraction=turb.solenoidal_fraction, seed=turb.seed)
        if turb.virial_ratio is not None:
            egrav = -0.6 * mass**2 / radius
            v = normalise_to_virial(v, mc, turb.virial_ratio, egrav)
        else:
            v = normalise_to_mach(v, turb.rms_mach, math.sqrt(cs2), mc)
        p.vxyz[:, cloud] = v
    if prob.rotation is not None:                    # solid body about z, cloud only
        omega = angular_velocity(prob.rotation, mass, radius, units)
        p.vxyz[0, cloud] -= omega * p.xyz[1, cloud]
        p.vxyz[1, cloud] += omega * p.xyz[0, cloud]
    if phys.mhd and prob.mass_to_flux is not None:   # threads the medium too
        b0 = uniform_field_from_mass_to_flux(mass, radius, prob.mass_to_flux)
        direction = np.asarray(prob.field_direction, dtype=float)
        p.Bxyz[:] = (b0 * direction / np.linalg.norm(direction))[:, None]
    # u is read only by the adiabatic EOS (u = c_v T = c_s^2/(gamma - 1)): the medium is
    # hotter by the contrast (pressure balance)
    p.u[:] = cs2 / (phys.gamma - 1.0) if phys.evolve_u else 1.5 * cs2
    if prob.medium is not None:
        p.u[~cloud] *= prob.medium.density_contrast
    # the first n_cloud particles (iorig) are the cloud's: radiation.boundary.type medium
    header = {"n_cloud": int(np.count_nonzero(cloud))} if prob.medium is not None else {}
    return SimState(particles=p, box=box, header=header)


#: Cloud temperature of the ideal gas when problem.temperature is null (Price & Bate 2009).
DEFAULT_TEMPERATURE = 10.0


def isothermal_cs2(prob, phys, units) -> float:
    """The cloud's isothermal c_s^2 = P/rho in code units: the EOS's c_s0^2 (barotropic,
    isothermal), or for the ideal gas (gamma - 1) c_v T = k_B T/(mu m_H) at
    problem.temperature (10 K by default) with mu = eos.mu."""
    if not phys.evolve_u:
        return phys.polyk
    T = (DEFAULT_TEMPERATURE if prob.temperature is None
         else float(to_code(prob.temperature, units, TEMPERATURE)))
    return (phys.gamma - 1.0) * phys.eos.c_v * T


def angular_velocity(rotation, mass, radius, units) -> float:
    """Omega in code units (G = 1): given, or from beta = E_rot/|E_grav| of a uniform
    sphere, E_rot = M R^2 Omega^2/5 and E_grav = -3 G M^2/(5 R), so Omega^2 = 3 beta G M/R^3."""
    if rotation.angular_velocity is not None:
        return to_code(rotation.angular_velocity, units, FREQUENCY)
    return math.sqrt(3.0 * rotation.beta * mass / radius**3)


def azimuthal_perturbation(xyz, m: int, amplitude: float):
    """Move particles in azimuth so that a uniform density becomes rho_0 [1 + A cos(m phi)]
    (Boss & Bodenheimer 1979): the mass below azimuth phi, phi + (A/m) sin(m phi), must equal
    the unperturbed phi_0, solved by Newton's method (monotone since A < 1)."""
    x, y = xyz[0], xyz[1]
    phi0 = np.arctan2(y, x)
    phi = phi0.copy()
    for _ in range(50):
        f = phi + amplitude / m * np.sin(m * phi) - phi0
        phi -= f / (1.0 + amplitude * np.cos(m * phi))
        if np.max(np.abs(f)) < 1e-14:
            break
    r_cyl = np.hypot(x, y)
    out = np.array(xyz, dtype=float, copy=True)
    out[0], out[1] = r_cyl * np.cos(phi), r_cyl * np.sin(phi)
    return out


def column_density_figure(snap, out: Path, extent=None, npix=400, title=None) -> Path:
    """log10 column density (g cm^-2) through z, sinks as white circles."""
    from ..render import column_map
    plt = pyplot()
    units = snap.units
    xyz = snap["xyz"]
    if extent is None:
        r = np.percentile(np.sqrt(np.sum(xyz**2, axis=1)), 90) * 1.1
        extent = (-r, r, -r, r)
    sigma = column_map(xyz, snap["m"], snap["h"], extent, npix,
                       kernel=snap.header.get("kernel", "cubic"))
    sigma_cgs = sigma * units.umass / units.udist**2
    pc = 3.0856775814913673e18
    ext_pc = [e * units.udist / pc for e in extent]
    fig, ax = plt.subplots(figsize=(6.4, 5.4), constrained_layout=True)
    positive = sigma_cgs[sigma_cgs > 0]
    vmin = np.log10(np.percentile(positive, 5)) if positive.size else -3
    im = ax.imshow(np.log10(np.maximum(sigma_cgs, 1e-30)), origin="lower", extent=ext_pc,
                   cmap="magma", vmin=vmin)
    fig.colorbar(im, ax=ax, label=r"$\log_{10}\,\Sigma$ [g cm$^{-2}$]")
    sinks = snap.sinks
    if sinks and len(sinks.get("m", ())):
        sx = sinks["xyz"][:, 0] * units.udist / pc
        sy = sinks["xyz"][:, 1] * units.udist / pc
        ax.scatter(sx, sy, s=30, facecolors="none", edgecolors="cyan", linewidths=1.2,
                   label=f"{len(sx)} sinks")
        ax.legend(loc="upper right", fontsize=8)
    ax.set_xlim(ext_pc[0], ext_pc[1])
    ax.set_ylim(ext_pc[2], ext_pc[3])
    ax.set_xlabel("x [pc]")
    ax.set_ylabel("y [pc]")
    myr = snap.time * units.utime / 3.15576e13
    ax.set_title(title or f"t = {myr:.4f} Myr, N = {snap.n}")
    fig.savefig(out, dpi=130)
    plt.close(fig)
    return out


def report(run_dir, cfg) -> list:
    """Column density of the last snapshot (sinks marked) and the sink masses against time."""
    from ..io.snapshot import load_snapshot
    snaps = run_snapshots(run_dir, cfg)
    if not snaps:
        return []
    run_dir = Path(run_dir)
    first, last = load_snapshot(snaps[0]), load_snapshot(snaps[-1])
    r = 1.1 * to_code(cfg.problem.radius, first.units, LENGTH)
    out = [column_density_figure(last, run_dir / f"{cfg.name}_column_density.png",
                                 extent=(-r, r, -r, r))]
    log_path = run_dir / f"{cfg.name}_sinks.txt"
    if log_path.exists():
        from ..sinks import read_sink_log
        data = read_sink_log(log_path)
        if data and len(data.get("time", ())):
            plt = pyplot()
            units = last.units
            fig, ax = plt.subplots(figsize=(6, 4), constrained_layout=True)
            for sid in np.unique(data["id"]):
                sel = data["id"] == sid
                ax.plot(data["time"][sel] * units.utime / 3.15576e13,
                        data["m"][sel] * units.umass / 1.98847e33, "-o", ms=2)
            ax.set_xlabel("t [Myr]")
            ax.set_ylabel(r"sink mass [M$_\odot$]")
            ax.set_title(f"{len(np.unique(data['id']))} sinks")
            path = run_dir / f"{cfg.name}_sink_masses.png"
            fig.savefig(path, dpi=130)
            plt.close(fig)
            out.append(path)
    return out
