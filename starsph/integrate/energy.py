"""Energy budget of gas whose pressure follows its density, and of gas removed into sinks.

For P = P(rho) (isothermal, barotropic) the SPH momentum equation with grad-h terms conserves
E = E_kin + E_mag + E_pot + sum_a m_a u(rho_a), with u the work integral

    u(rho) = int^rho P(rho') / rho'^2 drho'                                             (1)

(du/drho = P/rho^2 is the first law at constant entropy; Springel & Hernquist 2002, MNRAS 333,
649, section 2, for the SPH form: the force is -grad_a of sum m u(rho) when
drho_a/dt = (1/Omega_a) sum_b m_b v_ab . grad_a W_ab(h_a)), up to what artificial viscosity and
resistivity dissipate: their heating du/dt is dropped for P(rho) gas, so it is booked instead.
The constant of integration is irrelevant as long as the mass is conserved; removed gas takes
its m u(rho) with it, which the booking also records.  Each EOS gives its u(rho)
(:meth:`starsph.eos.base.EquationOfState.work_energy`, with its reference density).

Gas removed into sinks (accretion, creation) takes its kinetic, thermal, magnetic and
divergence-cleaning energy with it, and its share of the gas self-potential energy
E_pot = (1/2) sum_a m_a phi_a (Price & Monaghan 2007; the sum includes the self term):
removing a set S changes it by

    dE_pot = -sum_{i in S} m_i phi_i + (1/2) sum_{i, j in S} m_i m_j phi_ij            (2)

(phi_ij the symmetrised softened pair potential, i = j the self term).
"""
from __future__ import annotations

import numpy as np

from ..sinks.creation import clump_egrav
from ..sinks.gravity import kernel_tables, pair_phi_fr


def removed_gas_energy(idx, xyz, vxyz, m, h, u_work=None, rho=None, B=None, psi=None,
                       phi_gas=None, kernel="cubic"):
    """Energy that leaves the gas sums with the particles ``idx``: dict of
    ``kin`` (sum m v^2/2), ``therm`` (sum m u), ``mag`` (sum m B^2/(2 rho)), ``psi``
    (sum m psi^2/(2 rho), Tricco, Price & Bate 2016 eq. 13) and ``pot``, minus the change of the
    gas self-potential energy, eq. (2), with ``phi_gas`` the gas-only potential per unit mass at
    each particle (None: no self-gravity).  ``u_work`` is the specific energy of each particle
    that enters E (None: none); all arrays are over the whole gas, ``idx`` selects."""
    idx = np.asarray(idx, dtype=np.int64)
    mi = m[idx]
    out = {"kin": 0.5 * float(np.sum(mi * np.sum(vxyz[:, idx] ** 2, axis=0))),
           "therm": float(np.sum(mi * u_work[idx])) if u_work is not None else 0.0,
           "mag": 0.0, "psi": 0.0, "pot": 0.0}
    if B is not None:
        out["mag"] = 0.5 * float(np.sum(mi * np.sum(B[:, idx] ** 2, axis=0) / rho[idx]))
        out["psi"] = 0.5 * float(np.sum(mi * psi[idx] ** 2 / rho[idx]))
    if phi_gas is not None:
        tables = kernel_tables(kernel)
        pairs = clump_egrav(idx, xyz, m, h, True, *tables)          # i < j, softened
        self_terms = sum(float(mi[k]) ** 2 * pair_phi_fr(0.0, float(h[i]), *tables)[0]
                         for k, i in enumerate(idx))
        # -(dE_pot) of eq. (2): sum_S m phi - (pairs + self terms / 2)
        out["pot"] = float(np.sum(mi * phi_gas[idx])) - pairs - 0.5 * self_terms
    out["total"] = out["kin"] + out["therm"] + out["mag"] + out["psi"] + out["pot"]
    return out


def book(header: dict, key: str, value: float) -> None:
    """Add ``value`` to the energy account ``key`` of a snapshot header (restart state)."""
    header[key] = float(header.get(key, 0.0)) + float(value)
