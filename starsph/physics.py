"""Resolved physics and numerics parameters of a run, in code units, for the jitted loops."""
from __future__ import annotations

import math
from dataclasses import dataclass

from .eos import EOS_IDS, ISOTHERMAL
from .forces.hydro import SIGNAL_PRESSURE, SIGNAL_VELOCITY
from .kernels import kernel_info


@dataclass(frozen=True)
class Physics:
    kernel: str = "cubic"
    hfact: float = 1.2
    ieos: int = 2
    gamma: float = 5.0 / 3.0
    polyk: float = 0.0                 # c_s^2 of the isothermal EOS
    alpha_init: float = 1.0
    alpha_min: float = 0.0
    alpha_max: float = 1.0
    beta: float = 2.0
    switch: bool = True
    decay: float = 0.1
    alpha_u: float = 1.0
    cond_signal: int = SIGNAL_PRESSURE
    c_cour: float = 0.3
    c_force: float = 0.25
    tol_h: float = 1e-4
    leaf_size: int = 16
    dt_max: float = math.inf

    @property
    def kinfo(self):
        return kernel_info(self.kernel)

    @property
    def evolve_u(self) -> bool:
        return self.ieos != ISOTHERMAL

    def header(self) -> dict:
        """Values written to the snapshot header (Phantom names where they exist)."""
        return {"hfact": self.hfact, "ieos": self.ieos, "gamma": self.gamma, "polyk": self.polyk,
                "kernel": self.kernel, "alpha": self.alpha_init, "alphau": self.alpha_u,
                "beta": self.beta}

    @classmethod
    def from_config(cls, cfg) -> "Physics":
        from .config import TIME, VELOCITY, to_code
        units = cfg.units.code_units()
        ieos = EOS_IDS[cfg.eos.type]
        cs = to_code(cfg.eos.cs, units, VELOCITY) if ieos == ISOTHERMAL else 0.0
        dt_max = to_code(cfg.time.dt_max, units, TIME)
        visc = cfg.viscosity
        return cls(kernel=cfg.kernel.name, hfact=cfg.kernel.resolved_hfact, ieos=ieos,
                   gamma=1.0 if ieos == ISOTHERMAL else cfg.eos.gamma, polyk=cs * cs,
                   alpha_init=visc.alpha, alpha_min=visc.alpha_min if visc.switch != "none" else visc.alpha,
                   alpha_max=visc.alpha_max if visc.switch != "none" else visc.alpha,
                   beta=visc.beta, switch=visc.switch == "cullen_dehnen", decay=visc.decay,
                   alpha_u=cfg.conductivity.alpha_u,
                   cond_signal=SIGNAL_PRESSURE if cfg.conductivity.signal == "pressure" else SIGNAL_VELOCITY,
                   c_cour=cfg.time.C_cour, c_force=cfg.time.C_force, tol_h=cfg.numerics.tol_h,
                   leaf_size=cfg.numerics.leaf_size, dt_max=dt_max if dt_max else math.inf)
