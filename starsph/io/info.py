"""``starsph info``: :func:`describe` summarises a snapshot (time, counts, units, conserved
quantities, density and h ranges) as text.
"""
from __future__ import annotations

import astropy.units as u
import numpy as np

from .api import load_snapshot


def _in_best_unit(quantity: u.Quantity, candidates) -> str:
    """Express ``quantity`` in the largest candidate unit giving a magnitude >= 1."""
    chosen = candidates[0]
    for unit in candidates:
        if abs(quantity.to_value(unit)) >= 1.0 - 1e-9:      # 1 pc is 0.9999999999 pc in cm
            chosen = unit
    return f"{quantity.to_value(chosen):.4g} {chosen.to_string()}"


TIME_UNITS = (u.s, u.yr, u.kyr, u.Myr, u.Gyr)
LENGTH_UNITS = (u.cm, u.km, u.au, u.pc)
MASS_UNITS = (u.g, u.M_sun)


def describe(path) -> str:
    """The text of ``starsph info SNAPSHOT``: time, counts, units and global diagnostics."""
    snap = load_snapshot(path)
    units = snap.units
    m = np.asarray(snap["m"], dtype=np.float64)
    xyz = np.asarray(snap["xyz"], dtype=np.float64)
    vxyz = np.asarray(snap["vxyz"], dtype=np.float64)
    uint = np.asarray(snap["u"], dtype=np.float64)
    rho = np.asarray(snap["rho"], dtype=np.float64) if "rho" in snap else np.zeros(snap.n)
    h = np.asarray(snap["h"], dtype=np.float64)

    sinks = snap.sinks
    nsinks = len(sinks["m"]) if "m" in sinks else 0
    ms = sinks.get("m", np.zeros(0))
    xs = sinks.get("xyz", np.zeros((0, 3)))
    vs = sinks.get("vxyz", np.zeros((0, 3)))
    spins = sinks.get("spinxyz", np.zeros((0, 3)))

    mass_gas, mass_sinks = m.sum(), ms.sum()
    momentum = (m[:, None] * vxyz).sum(axis=0) + (ms[:, None] * vs).sum(axis=0)
    angmom = ((m[:, None] * np.cross(xyz, vxyz)).sum(axis=0)
              + (ms[:, None] * np.cross(xs, vs)).sum(axis=0) + spins.sum(axis=0))
    ekin = 0.5 * (m * (vxyz**2).sum(axis=1)).sum() + 0.5 * (ms * (vs**2).sum(axis=1)).sum()
    etherm = (m * uint).sum()

    def code_and_cgs(value, dims, unit):
        return f"{value:.6e} code = {units.to_quantity(value, dims).to_value(unit):.6e} {unit}"

    def vector(v):
        return "(" + ", ".join(f"{x:.6e}" for x in v) + ")"

    def range_line(values, dims, candidates):
        if values.size == 0:
            return "n/a"
        lo, hi = values.min(), values.max()
        return (f"min {lo:.6e}, max {hi:.6e} code = "
                f"{_in_best_unit(units.to_quantity(lo, dims), candidates)} .. "
                f"{_in_best_unit(units.to_quantity(hi, dims), candidates)}")

    itype_counts = snap.header.get("npartoftype")
    lines = [
        f"snapshot   {snap.path}",
        f"written    starsph {snap.attrs.get('starsph_version', '?')} "
        f"(layout {snap.attrs.get('starsph_layout_version', '?')}, "
        f"git {snap.attrs.get('git_commit', 'unknown')}) at {snap.attrs.get('created_utc', '?')}",
        f"time       {snap.time:.10g} code = "
        f"{_in_best_unit(units.to_quantity(snap.time, (0, 0, 1)), TIME_UNITS)}"
        f"   (step {snap.step})",
        f"particles  {snap.n} (npartoftype {np.atleast_1d(itype_counts).tolist()}), "
        f"sinks {nsinks}",
        f"units      udist = {units.udist:.6e} cm "
        f"({_in_best_unit(units.udist * u.cm, LENGTH_UNITS)}), "
        f"umass = {units.umass:.6e} g ({_in_best_unit(units.umass * u.g, MASS_UNITS)}), "
        f"utime = {units.utime:.6e} s ({_in_best_unit(units.utime * u.s, TIME_UNITS)}), "
        f"umagfd = {units.umagfd:.6e} G",
    ]
    if snap.box is None:
        lines.append("box        open boundaries")
    else:
        lines.append(f"box        lo {vector(snap.box.lo)}, hi {vector(snap.box.hi)}, "
                     f"periodic {tuple(snap.box.periodic)}")
    lines += [
        f"mass       total {mass_gas + mass_sinks:.6e} code = "
        f"{_in_best_unit(units.to_quantity(mass_gas + mass_sinks, (0, 1, 0)), MASS_UNITS)} "
        f"(gas {mass_gas:.6e}, sinks {mass_sinks:.6e})",
        f"momentum   P = {vector(momentum)} code, |P| = {np.linalg.norm(momentum):.6e}",
        f"ang. mom.  L = {vector(angmom)} code, |L| = {np.linalg.norm(angmom):.6e}",
        f"kinetic    {code_and_cgs(ekin, (2, 1, -2), 'erg')}",
        f"thermal    {code_and_cgs(etherm, (2, 1, -2), 'erg')}",
    ]
    if "xi" in snap:                        # radiation energy sum m xi (starsph.radiation)
        erad = float((m * np.asarray(snap["xi"], np.float64)).sum())
        lines.append(f"radiation  {code_and_cgs(erad, (2, 1, -2), 'erg')}")
    lines += [
        f"density    {range_line(rho, (-3, 1, 0), (u.g / u.cm**3,))}",
        f"h          {range_line(h, (1, 0, 0), LENGTH_UNITS)}",
    ]
    return "\n".join(lines)
