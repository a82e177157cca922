"""MHD declares itself (:mod:`starsph.physics_registry`): the ``mhd:`` section (:mod:`.config`),
placed after ``output:``; the fields of the ``mhd`` feature; the code-unit
:class:`.params.MHDParams` (``phys.mhd``, None without MHD, which is also the fused force loop's
flag) and their header entries; the runtime :class:`.stages.MHDRun` (``sim.mhd``) with its
stages (B after the EOS; the external field's induction, the Borve net force and work after
the forces); the evolved pairs B/rho and psi/c_h (Price 2012, JCP 231, 759; Tricco, Price &
Bate 2016, JCP 322, 326); and the .ev columns E_mag, E_psi and h|div B|/|B|, which every run
writes (zeros without MHD), with the health check on the mean h|div B|/|B|.

MHD has no constraint of its own: the fast magnetosonic and cleaning speeds are in the Courant
condition of the force loop (:class:`starsph.integrate.constraints.CourantForce`).
"""
from __future__ import annotations

from ..fields import Field
from ..physics_registry import PhysicsDeclaration

#: SPMHD (Price 2012; Tricco, Price & Bate 2016): B/rho and psi/c_h are evolved.  The order is
#: that of the snapshots' datasets.
FIELDS = (
    Field("Bevol", 3, "float64", ("B", 3, -1, 0), "evolved B/rho", True, None, "G cm3 g-1",
          feature="mhd"),
    Field("psi", 1, "float64", ("B",), "divergence-cleaning field psi/c_h", True, None, "G",
          feature="mhd"),
    Field("dBevoldt", 3, "float64", ("B", 3, -1, -1), "d(B/rho)/dt at the last force evaluation",
          True, None, "G cm3 g-1 s-1", feature="mhd"),
    Field("dpsidt", 1, "float64", ("B", 0, 0, -1), "d(psi/c_h)/dt at the last force evaluation",
          True, None, "G s-1", feature="mhd"),
    Field("Bxyz", 3, "float64", ("B",), "magnetic field B (including any external field)",
          False, "MagneticField", "G", feature="mhd"),
    Field("divB", 1, "float64", ("B", -1, 0, 0), "div B (difference operator)", False, None,
          "G cm-1", "float32", feature="mhd"),
    Field("curlBxyz", 3, "float64", ("B", -1, 0, 0), "curl B", False, None, "G cm-1", "float32",
          feature="mhd"),
)

#: Part of every run's .ev layout (driver.EV_COLUMNS), zeros without MHD.
EV_COLUMNS = ("emag", "epsi", "hdivbbmax", "hdivbbave")


def _params(cfg, units):
    from .params import build_mhd
    return build_mhd(cfg.mhd, units)


def _check_run(run):
    from .config import check_run
    check_run(run)


def _header(params):
    return params.header()


def _attach(sim):
    from .stages import MHDRun
    return MHDRun(sim)


def _stages(sim):
    return sim.mhd.stages(sim)


def _evolved(phys):
    from ..integrate.evolved import Pair
    return (Pair("Bevol", "dBevoldt"), Pair("psi", "dpsidt"))


DECLARATION = PhysicsDeclaration(
    name="mhd", section="starsph.mhd.config:MHDConfig", description="Magnetic fields (SPMHD)",
    section_after="output", fields=FIELDS, params=_params, check_run=_check_run,
    header=_header, attach=_attach, stages=_stages, evolved=_evolved,
    ev_columns=EV_COLUMNS, energy_columns=("emag", "epsi"), ev_every_run=True,
    restart_keys=("max_mean_hdivb",))
