"""The code-unit MHD parameters of a run (``phys.mhd``, an :class:`MHDParams`, None without
MHD), built from the ``mhd:`` section (:mod:`.config`), and the Phantom header entries made
from them."""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..forces.force_loop import (MHD_ALPHA_B, MHD_COMPRESSION, MHD_NPAR, MHD_OVERCLEAN,
                                 MHD_SIGMA, MHD_TENSILE, TENSILE_ALWAYS, TENSILE_BETA_RAMP,
                                 TENSILE_NONE)

#: ``mhd.tensile_correction`` -> the force loop's Borve mode.
TENSILE_MODES = {"beta_ramp": TENSILE_BETA_RAMP, "always": TENSILE_ALWAYS, "none": TENSILE_NONE}


@dataclass(frozen=True)
class MHDParams:
    """The code-unit MHD parameters of a run (``phys.mhd``; None without MHD)."""

    alpha_B: float = 1.0                  # artificial resistivity coefficient
    clean_sigma: float = 1.0              # parabolic decay: tau = h/(sigma c_h)
    overclean: float = 1.0                # c_h = overclean * fast speed; 0 switches cleaning off
    clean_compression: float = 2.0        # ... + clean_compression * h max(0, -div v)
    clean_infall: float = 4.0             # c_h >= clean_infall * infall speed onto a sink
    clean_infall_radius: float = 5.0      # ... within this many r_acc (tapered to twice it)
    tensile: int = TENSILE_BETA_RAMP
    B_external: tuple = (0.0, 0.0, 0.0)   # uniform external field (code units)
    max_mean_hdivb: float = math.inf      # stop when the mean h|div B|/|B| exceeds this

    @property
    def par(self) -> np.ndarray:
        """The scalars of the MHD terms, in the slots of forces.force_loop.MHD_*."""
        par = np.zeros(MHD_NPAR)
        par[MHD_ALPHA_B], par[MHD_SIGMA] = self.alpha_B, self.clean_sigma
        par[MHD_OVERCLEAN], par[MHD_TENSILE] = self.overclean, self.tensile
        par[MHD_COMPRESSION] = self.clean_compression
        return par

    def header(self) -> dict:
        """Snapshot header entries (Phantom's names)."""
        return {"alphaB": self.alpha_B, "psidecayfac": self.clean_sigma,
                "overcleanfac": self.overclean, "Bextx": self.B_external[0],
                "Bexty": self.B_external[1], "Bextz": self.B_external[2]}


def build_mhd(mhd, units) -> MHDParams:
    """The :class:`MHDParams` of an enabled ``mhd:`` section in ``units``; cleaning off is
    overclean 0 (c_h = 0)."""
    return MHDParams(
        alpha_B=mhd.resistivity.alpha_B, clean_sigma=mhd.cleaning.sigma,
        overclean=mhd.cleaning.overclean if mhd.cleaning.enabled else 0.0,
        clean_compression=mhd.cleaning.compression,
        clean_infall=mhd.cleaning.infall if mhd.cleaning.enabled else 0.0,
        clean_infall_radius=mhd.cleaning.infall_radius,
        tensile=TENSILE_MODES[mhd.tensile_correction],
        B_external=tuple(mhd.external_field.code_vector(units, None))
        if mhd.external_field is not None else (0.0, 0.0, 0.0),
        max_mean_hdivb=mhd.max_mean_hdivb)
