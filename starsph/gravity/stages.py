"""The self-gravity stage of a run: the tree gravity in the slot every run has (``gravity``,
where a run without it zeroes the accelerations, :class:`starsph.integrate.stages.NoGravity`)."""
from __future__ import annotations

import numpy as np

from ..integrate.stages import Stage
from ..kernels.softening import softening_tables
from .moments import node_quadrupoles_pass
from .walk import gravity_pass
from .zeta import zeta_pass


class Gravity(Stage):
    """Tree gravity into axyz and poten, and the grad-softening zeta (Price & Monaghan 2007).

    Gravity is isolated (no periodic images) even in a periodic box, whose use is a cloud
    in a box of low-density medium.  Phantom's tree instead takes the minimum image of
    every separation; in its sphere-in-box collapse that delays the density maximum by
    about 0.01 t_ff against isolated gravity (docs/phantom_collapse.md)."""

    name, phase = "gravity", "gravity"

    def __init__(self, phys):
        self.soft = softening_tables(phys.kernel)
        self.no_period = np.zeros(3)

    def __call__(self, sim, ev):
        p, tr, phys = sim.state.particles, sim.tree, sim.phys
        radkern, act = phys.kinfo.radkern, sim.active_mask()
        zeta_pass(radkern, self.soft, tr, p.xyz, p.m, p.h, p.rho, self.no_period, p.zeta, act)
        quad, radius = node_quadrupoles_pass(tr, p.xyz, p.m)
        gravity_pass(phys.gravity.theta, radkern, self.soft, tr, quad, radius, p.xyz, p.m, p.h,
                     p.axyz, p.poten, act)
