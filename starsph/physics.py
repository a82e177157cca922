"""Resolved physics and numerics parameters of a run, in code units, for the jitted loops."""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from .eos import ADIABATIC, BAROTROPIC, DEFAULT_MU, EOS_IDS, ISOTHERMAL, equation_of_state
from .forces.force_loop import SIGNAL_PRESSURE, SIGNAL_VELOCITY
from .kernels import kernel_info
from .physics_registry import declarations, enabled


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
    dt_min: float = 0.0                   # stop when the timestep falls below this
    individual: bool = False              # individual power-of-two timesteps
    max_energy_error: float = math.inf    # stop when |E - E0| exceeds this times the energy scale
    # barotropic EOS table (eos/barotropic.py), code units
    baro_breaks: tuple = ()
    baro_gammas: tuple = ()
    baro_Ks: tuple = ()
    baro_form: int = 0
    mu: float = DEFAULT_MU                # mean molecular weight, for temperatures
    uergg: float = 1.0                    # code specific energy in erg/g (CodeUnits.uergg)
    # the self-declaring physics (starsph.physics_registry): (name, code-unit parameters) of
    # those enabled, read as phys.<name> (None when disabled): mhd (mhd.params.MHDParams, also
    # the force loop's flag), gravity (gravity.params.GravityParams), sinks
    # (sinks.config.SinkParams), radiation
    declared: tuple = ()

    def __getattr__(self, name):
        if not name.startswith("__") and name != "declared":
            for key, params in self.declared:
                if key == name:
                    return params
            if any(d.name == name for d in declarations()):
                return None
        raise AttributeError(f"{type(self).__name__!r} object has no attribute {name!r}")

    def replace(self, **changes) -> "Physics":
        """A copy with ``changes``: of fields, or of a declared physics' parameters by its name
        (e.g. ``mhd=MHDParams(...)``; None switches it off)."""
        names = {d.name for d in declarations()}
        declared = dict(self.declared)
        for name in names & set(changes):
            declared[name] = changes.pop(name)
        order = [d.name for d in declarations()]
        kept = tuple((k, v) for k, v in sorted(declared.items(), key=lambda kv: order.index(kv[0]))
                     if v is not None)
        return dataclasses.replace(self, declared=kept, **changes)

    @property
    def kinfo(self):
        return kernel_info(self.kernel)

    @cached_property
    def eos(self):
        """The run's :class:`starsph.eos.EquationOfState` (P, c_s, T, internal and work
        energy; c_v and u(T) for the ideal gas), in code units."""
        baro = None
        if self.ieos == BAROTROPIC:
            baro = (np.asarray(self.baro_breaks), np.asarray(self.baro_gammas),
                    np.asarray(self.baro_Ks), self.baro_form)
        return equation_of_state(self.ieos, gamma=self.gamma, polyk=self.polyk, mu=self.mu,
                                 uergg=self.uergg, barotropic=baro)

    @property
    def evolve_u(self) -> bool:
        return self.eos.evolves_u

    def header(self) -> dict:
        """Values written to the snapshot header (Phantom names where they exist)."""
        out = {"hfact": self.hfact, "ieos": self.ieos, "gamma": self.gamma, "polyk": self.polyk,
               "kernel": self.kernel, "alpha": self.alpha_init, "alphau": self.alpha_u,
               "beta": self.beta, "mhd": self.mhd is not None,
               "gravity": self.gravity is not None}
        for decl in enabled(self):
            if decl.header is not None:
                out.update(decl.header(getattr(self, decl.name)))
        return out

    @classmethod
    def from_config(cls, cfg) -> "Physics":
        from .config import TIME, VELOCITY, to_code
        units = cfg.units.code_units()
        ieos = EOS_IDS[cfg.eos.type]
        cs = to_code(cfg.eos.cs, units, VELOCITY) if ieos == ISOTHERMAL else 0.0
        dt_max = to_code(cfg.time.dt_max, units, TIME)
        visc = cfg.viscosity
        max_err = cfg.numerics.max_energy_error
        eos_kwargs = {"mu": cfg.eos.resolved_mu, "uergg": float(units.uergg)}
        if ieos == BAROTROPIC:
            table = cfg.barotropic_table()
            eos_kwargs.update(baro_breaks=tuple(table.rho_breaks), baro_gammas=tuple(table.gammas),
                              baro_Ks=tuple(table.Ks), baro_form=int(table.form_id),
                              polyk=table.cs0**2)
        declared = tuple((d.name, d.params(cfg, units)) for d in declarations()
                         if getattr(cfg, d.name).enabled and d.params is not None)
        return cls(**eos_kwargs, declared=declared, max_energy_error=math.inf if max_err is None else max_err,
                   kernel=cfg.kernel.name, hfact=cfg.kernel.resolved_hfact, ieos=ieos,
                   gamma=cfg.eos.gamma if ieos == ADIABATIC else 1.0,
                   **({} if ieos == BAROTROPIC else {"polyk": cs * cs}),
                   alpha_init=visc.alpha, alpha_min=visc.alpha_min if visc.switch != "none" else visc.alpha,
                   alpha_max=visc.alpha_max if visc.switch != "none" else visc.alpha,
                   beta=visc.beta, switch=visc.switch == "cullen_dehnen", decay=visc.decay,
                   alpha_u=cfg.conductivity.alpha_u,
                   cond_signal=SIGNAL_PRESSURE if cfg.conductivity.signal == "pressure" else SIGNAL_VELOCITY,
                   c_cour=cfg.time.C_cour, c_force=cfg.time.C_force, tol_h=cfg.numerics.tol_h,
                   leaf_size=cfg.numerics.leaf_size, dt_max=dt_max if dt_max else math.inf,
                   dt_min=cfg.time.dt_min_fraction * to_code(cfg.time.t_end, units, TIME),
                   individual=cfg.time.individual)
