"""The magnetic field in a run: the runtime :class:`MHDRun` (``sim.mhd``) and its derivative
stages.

Magnetised initial conditions give the field B in ``Bxyz`` with ``Bevol`` zero; the first
density evaluation turns it into B/rho (:meth:`MHDRun.start`), so B starts exactly as given.
A uniform external field B_ext (``mhd.external_field``) is added to it: the total field is
B = rho Bevol + B_ext (:class:`TotalField`) and Bevol = (B - B_ext)/rho obeys the induction
equation with the -B_ext (div v)/rho term that B_ext's own compression brings
(:class:`ExternalFieldInduction`).  The fused force loop (:mod:`starsph.forces.force_loop`)
computes every other MHD rate from :meth:`MHDRun.force_arrays`.
"""
from __future__ import annotations

import math

import numpy as np

from ..forces.force_loop import TENSILE_NONE, MHDArrays
from ..integrate.errors import SimulationError
from ..integrate.stages import Stage
from .infall import infall_floor


class TotalField(Stage):
    """B = rho (B/rho) + B_ext: the evolved B/rho (Price 2012, JCP 231, 759) and the
    uniform external field."""

    name = "field"

    def __init__(self, mhd: "MHDRun"):
        self.mhd = mhd

    def __call__(self, sim, ev):
        p = sim.state.particles
        np.multiply(p.Bevol, p.rho, out=p.Bxyz)
        p.Bxyz += self.mhd.B_ext


class ExternalFieldInduction(Stage):
    """The external field's part of the induction equation for Bevol = (B - B_ext)/rho.

    d(B/rho)/dt = (B.grad)v/rho (Price 2012 eq. 131 for the total B, which the force loop
    uses) and d(1/rho)/dt = (div v)/rho give d(Bevol)/dt = (B.grad)v/rho - B_ext (div v)/rho;
    div v is the density pass's SPH estimate, the same pair sum as the induction term.
    Without it, gas compressed across B_ext would keep B = B_ext instead of B ~ rho."""

    name = "external_field"

    def __init__(self, mhd: "MHDRun"):
        self.mhd = mhd

    def __call__(self, sim, ev):
        p, act = sim.state.particles, sim.active_mask()
        p.dBevoldt[:, act] -= self.mhd.B_ext * (p.divv[act] / p.rho[act])


class BorveMomentum(Stage):
    """Remove the net force of the Borve tensile correction as one uniform acceleration.

    The correction -fhat_a B_a (div B)_a (Borve et al. 2001) is a source term, not a pair
    force, so sum_a m_a f_a != 0 where the field varies: in the turbulent magnetised cloud
    it drove the centre of mass (|sum m v|/sum m|v| = 1e-3 per 0.01 Myr, against 1e-6
    without it).  Subtracting its mean over the evaluated particles, weighted by mass and,
    under block steps, by the step length its kicks span, makes it push no net momentum
    and leaves every relative acceleration, and so the tensile stabilisation, as it was:
    the mean is 2 % of sum m|f| there, 0.4 % of the rms acceleration (``mean``)."""

    name = "borve_momentum"

    def __init__(self, mhd: "MHDRun"):
        self.mhd = mhd
        self.mean = None

    def __call__(self, sim, ev):
        p, borve = sim.state.particles, self.mhd.borve
        if sim.active is None:          # global steps: every particle, no masked copies
            self.mean = np.sum(p.m * borve, axis=1) / np.sum(p.m)
            p.axyz -= self.mean[:, None]
            return
        act = sim.active_mask()         # block steps: weighted by the step each kick spans
        w = p.m[act] * (p.tick1[act] - p.tick0[act]).astype(np.float64)
        self.mean = np.sum(w * borve[:, act], axis=1) / np.sum(w)
        p.axyz[:, act] -= self.mean[:, None]


class BorveWork(Stage):
    """For gas whose pressure follows its density, the work f_a . v_a of the Borve term
    (minus its net force, :class:`BorveMomentum`) is taken out of the heating rate that
    :class:`starsph.integrate.stages.DissipativeHeating` leaves in du/dt: it is not a pair
    force and conserves neither momentum nor energy (docs/physics.md), so the energy it
    does is not heating that P(rho) gas discards.  Runs just after that stage."""

    name = "borve_work"

    def __init__(self, mhd: "MHDRun", momentum: BorveMomentum):
        self.mhd, self.momentum = mhd, momentum

    def __call__(self, sim, ev):
        p, act = sim.state.particles, sim.active_mask()
        mean = self.momentum.mean
        p.dudt[act] -= np.sum((self.mhd.borve[:, act] - mean[:, None]) * p.vxyz[:, act], axis=0)


def hdivb_over_b(p) -> tuple[float, float]:
    """Max and field-weighted mean of h|div B|/|B| (Price et al. 2018, PASA 35, e031, s2.10).

    The mean is sum h|div B| / sum |B|, i.e. each particle's ratio weighted by its |B|,
    so that field-free gas (e.g. around a current loop), whose ratio is meaningless, does
    not dominate; the maximum is over particles with |B| > 1e-4 of the rms field.
    """
    bmag = np.sqrt(np.sum(p.Bxyz**2, axis=0))
    total = float(np.sum(bmag))
    if total == 0.0:
        return 0.0, 0.0
    herr = p.h * np.abs(p.divB)
    ok = bmag > 1e-4 * math.sqrt(float(np.mean(bmag**2)))
    return float(np.max(herr[ok] / bmag[ok])), float(np.sum(herr) / total)


class MHDRun:
    """The magnetic field of one run (``sim.mhd``): B_ext, the arrays of the fused force loop,
    the stages, the B/rho of the initial field, the .ev values and the div B health check."""

    def __init__(self, sim):
        p, params = sim.state.particles, sim.phys.mhd
        if "mhd" not in p.features:
            raise SimulationError("mhd.enabled is true but the particles carry no magnetic "
                                  "field arrays (a hydro snapshot or initial condition)")
        self.params = params
        self.B_ext = np.asarray(params.B_external, dtype=np.float64).reshape(3, 1)
        self.has_B_ext = bool(np.any(self.B_ext))
        self.tensile = params.tensile != TENSILE_NONE
        self.borve = np.zeros((3, 0))            # Borve accelerations of the last evaluation

    def force_arrays(self, p, sinks=None, period=None) -> MHDArrays:
        """B, psi/c_h and the MHD outputs for :func:`starsph.forces.force_pass`; with
        ``mhd.cleaning.infall`` and sinks, the c_h floor of :mod:`.infall` (all particles:
        inactive neighbours' c_h enters the active ones' grad psi)."""
        borve = np.zeros((3, 0))
        if self.tensile:
            if self.borve.shape[1] != p.n:
                self.borve = np.zeros((3, p.n))
            borve = self.borve
        floor = np.zeros(0)
        if self.params.clean_infall > 0.0 and sinks is not None and sinks.n > 0:
            floor = np.empty(p.n)
            infall_floor(p.xyz, p.vxyz, sinks.xyz, sinks.vxyz, sinks.r_acc,
                         self.params.clean_infall, self.params.clean_infall_radius,
                         np.zeros(3) if period is None else period, floor)
        return MHDArrays(True, self.params.par, p.Bxyz, p.psi, p.dBevoldt, p.dpsidt, p.divB,
                         p.curlBxyz, borve, floor)

    def stages(self, sim) -> list:
        """(anchor, stage): B after the EOS; after the forces the external field's induction
        term, the Borve net force and, for P(rho) gas, the Borve work after the dissipation."""
        out, last = [("eos", TotalField(self))], "forces"
        if self.has_B_ext:
            out.append((last, ExternalFieldInduction(self)))
            last = "external_field"
        if self.tensile:
            momentum = BorveMomentum(self)
            out.append((last, momentum))
            if not sim.phys.evolve_u:
                out.append(("dissipation", BorveWork(self, momentum)))
        return out

    def start(self, sim) -> None:
        p = sim.state.particles
        if not np.any(p.Bevol):
            sim.densities()
            p.Bevol[:] = p.Bxyz / p.rho          # the initial conditions' own field

    def ev_row(self, sim) -> dict:
        """E_mag = sum m B^2/(2 rho), E_psi = sum m psi^2/(2 rho) (Tricco, Price & Bate 2016,
        eq. 13, with psi/c_h evolved) and h|div B|/|B|."""
        p = sim.state.particles
        m = p.m
        B = p.Bevol * p.rho + self.B_ext
        b2 = np.sum(B**2, axis=0)
        emag = 0.5 * float(np.sum(m * b2 / p.rho))
        epsi = 0.5 * float(np.sum(m * p.psi**2 / p.rho))
        hdivbb_max, hdivbb_ave = hdivb_over_b(p)
        return {"emag": emag, "epsi": epsi, "hdivbbmax": hdivbb_max, "hdivbbave": hdivbb_ave}

    def check_health(self, sim, glob: dict) -> None:
        """Stop a run whose field is dominated by divergence errors."""
        limit = self.params.max_mean_hdivb
        if glob["hdivbbave"] > limit:
            raise SimulationError(
                f"mean h|div B|/|B| = {glob['hdivbbave']:.3g} at t = {sim.state.time:.6g} "
                f"exceeds mhd.max_mean_hdivb = {limit:g}: the field is dominated by "
                "divergence errors (raise mhd.cleaning.overclean or the resolution)")
