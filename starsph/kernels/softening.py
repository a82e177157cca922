"""Kernel-consistent gravitational softening (Price & Monaghan 2007, MNRAS 374, 1347, appendix A).

For a kernel of shape f(q) the mass inside q is M(q) = 4 pi C int_0^q f(s) s^2 ds, the
softened force is fsoft(q) = M(q)/q^2 (-> 1/q^2 outside the support) and the potential is
phi(q) = -int_q^inf fsoft ds (-> -1/q outside).  Physical values: acceleration G m fsoft/h^2,
potential G m phi/h, and d(phi)/dh = -(G m/h^2) (phi + q fsoft), the identity of PM07 eq. (A5)
that enters the zeta (grad-softening) term.  The tables are derived exactly from the kernel's
polynomials, so the three kernels need no hand-written softening code.
"""
from __future__ import annotations

from functools import lru_cache

import numpy as np
from numba import njit
from numpy.polynomial import Polynomial

from .shapes import kernel_info

_q = Polynomial([0.0, 1.0])


@lru_cache(maxsize=None)
def softening_tables(name: str):
    """(breaks, phi_poly, phi_inv, force_poly, force_inv2) arrays for kernel ``name``.

    On piece k: phi = phi_poly[k](q) + phi_inv[k]/q and fsoft = force_poly[k](q) + force_inv2[k]/q^2
    (coefficients in increasing powers of q, zero-padded).
    """
    info = kernel_info(name)
    pieces, breaks = info.pieces, info.breaks
    mass_polys, mass_at = [], 0.0
    for lo, p in zip(breaks[:-1], pieces):
        g = (4.0 * np.pi * info.cnorm) * p * _q**2
        anti = g.integ()                                  # zero constant term
        c = mass_at - anti(lo)                            # M(q) = c + anti(q) on this piece
        mass_polys.append((c, anti))
        mass_at = c + anti(breaks[len(mass_polys)])
    force_polys, inv2 = [], []
    for c, anti in mass_polys:
        coef = anti.coef
        force_polys.append(Polynomial(coef[2:]) if len(coef) > 2 else Polynomial([0.0]))
        inv2.append(c)
    phi_polys, phi_inv = [None] * len(pieces), [0.0] * len(pieces)
    phi_at_hi = -1.0 / breaks[-1]
    for k in reversed(range(len(pieces))):
        anti = force_polys[k].integ()
        inv = -inv2[k]                                    # int c/q^2 dq = -c/q
        hi = breaks[k + 1]
        const = phi_at_hi - (anti(hi) + inv / hi)
        phi_polys[k] = anti + const
        phi_inv[k] = inv
        phi_at_hi = phi_polys[k](breaks[k]) + (inv / breaks[k] if breaks[k] > 0 else 0.0)
    deg = max(len(p.coef) for p in phi_polys + force_polys)
    pad = lambda polys: np.array([np.pad(p.coef, (0, deg - len(p.coef))) for p in polys])  # noqa: E731
    return (np.array(breaks, dtype=np.float64), pad(phi_polys), np.array(phi_inv),
            pad(force_polys), np.array(inv2))


@njit(cache=True)
def _horner(coef, q):
    s = 0.0
    for k in range(coef.shape[0] - 1, -1, -1):
        s = s * q + coef[k]
    return s


@njit(cache=True)
def grav_phi_force(q, breaks, phi_poly, phi_inv, force_poly, force_inv2):
    """Dimensionless softened potential phi(q) and force fsoft(q) = dphi/dq."""
    radkern = breaks[breaks.shape[0] - 1]
    if q >= radkern:
        return -1.0 / q, 1.0 / (q * q)
    k = 0
    while q >= breaks[k + 1]:
        k += 1
    phi = _horner(phi_poly[k], q)
    force = _horner(force_poly[k], q)
    if k > 0:
        phi += phi_inv[k] / q
        force += force_inv2[k] / (q * q)
    return phi, force


@njit(cache=True)
def grav_dphidh(q, breaks, phi_poly, phi_inv, force_poly, force_inv2):
    """Dimensionless d(phi)/dh = -(phi + q fsoft) (Price & Monaghan 2007 eq. A5)."""
    phi, force = grav_phi_force(q, breaks, phi_poly, phi_inv, force_poly, force_inv2)
    return -(phi + q * force)
