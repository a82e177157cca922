"""Self-gravity: kernel-softened tree gravity with the grad-softening (zeta) term.

Price & Monaghan (2007, MNRAS 374, 1347): the softening length of every particle is its
smoothing length, the pair force uses the kernel-consistent softened law of
:mod:`starsph.kernels.softening`, symmetrised between h_a and h_b, and the zeta term
restores energy conservation when h varies with the density.  The far field comes from a
walk of the Morton tree with monopole + traceless quadrupole moments (Barnes & Hut 1986),
opening angle theta.
G = 1 (code units); open boundaries.

Jitted passes (explicit arrays, for the integrator's loops):
  :func:`node_quadrupoles_pass`, :func:`gravity_pass`, :func:`direct_gravity_pass`,
  :func:`zeta_pass` (the zeta acceleration itself is in the fused force loop).
Convenience wrappers taking a :class:`starsph.tree.Tree` and a kernel name:
  :func:`node_quadrupoles`, :func:`tree_gravity`, :func:`direct_gravity`,
  :func:`grad_softening`, :func:`zeta_acceleration`, :func:`potential_energy`.
"""
from __future__ import annotations

import numpy as np

from ..kernels.shapes import kernel_info
from ..kernels.softening import softening_tables
from .moments import node_quadrupoles, node_quadrupoles_pass
from .walk import direct_gravity_pass, gravity_pass, pair_softened, softened_phi_force
from .zeta import zeta_pass

DEFAULT_THETA = 0.5

_OPEN = np.zeros(3)


def tree_gravity(tree, xyz, m, h, kernel: str = "cubic", theta: float = DEFAULT_THETA,
                 moments=None):
    """Acceleration (3, N) and potential (N,) of every particle by the tree walk.

    ``tree`` must be built on the Morton-sorted ``xyz``, ``m`` and have ``hmax`` current for
    ``h`` (``update_node_h``).  ``moments`` = ``node_quadrupoles(tree, xyz, m)`` if already
    computed.  See :mod:`starsph.gravity.walk` for the pair law and the opening criterion.
    """
    if not 0.0 < theta <= 1.0:
        raise ValueError(f"opening angle theta must be in (0, 1], got {theta!r}")
    quad, radius = moments if moments is not None else node_quadrupoles(tree, xyz, m)
    n = xyz.shape[1]
    acc = np.empty((3, n))
    phi = np.empty(n)
    gravity_pass(float(theta), kernel_info(kernel).radkern, softening_tables(kernel), tree,
                 quad, radius, xyz, m, h, acc, phi, np.ones(n, np.bool_))
    return acc, phi


def direct_gravity(xyz, m, h, kernel: str = "cubic"):
    """Acceleration (3, N) and potential (N,) by O(N^2) direct summation (same pair law)."""
    n = xyz.shape[1]
    acc = np.empty((3, n))
    phi = np.empty(n)
    direct_gravity_pass(kernel_info(kernel).radkern, *softening_tables(kernel),
                        np.ascontiguousarray(xyz, dtype=np.float64),
                        np.ascontiguousarray(m, dtype=np.float64),
                        np.ascontiguousarray(h, dtype=np.float64), acc, phi)
    return acc, phi


def potential_energy(m, phi) -> float:
    """E_pot = (1/2) sum_a m_a phi_a (PM07; phi_a symmetrised, self-term included)."""
    return 0.5 * float(np.dot(m, phi))


def grad_softening(tree, xyz, m, h, rho, kernel: str = "cubic", period=None):
    """zeta_a of PM07 (eqs. 25-27) for every particle (N,); see :func:`zeta_pass`."""
    zeta = np.empty(xyz.shape[1])
    zeta_pass(kernel_info(kernel).radkern, softening_tables(kernel), tree, xyz, m, h, rho,
              _OPEN if period is None else period, zeta, np.ones(xyz.shape[1], np.bool_))
    return zeta


def zeta_acceleration(tree, xyz, m, h, omega, zeta, kernel: str = "cubic", out=None,
                      period=None):
    """The zeta acceleration of PM07 (eqs. 25-27), (3, N); added to ``out`` if given.

    It is the integrator's own term: the force loop run with zero pressure, velocity and
    dissipation, so that only the zeta term is left.
    """
    from ..forces.force_loop import ForceParams, MHDArrays, force_pass
    from ..tree.groups import Gas, KernelArgs
    n = xyz.shape[1]
    if out is None:
        out = np.zeros((3, n))
    zeros = np.zeros(n)
    gas = Gas.of(xyz=xyz, vxyz=np.zeros((3, n)), axyz=out, u=zeros, m=m, h=h, rho=np.ones(n),
                 omega=omega, pressure=zeros, cs=zeros, alpha=zeros, divv=zeros,
                 dudt=zeros.copy())
    force_pass(KernelArgs.of(kernel_info(kernel)), ForceParams(0.0, 0.0, 0, False, 0.3, 0.25),
               tree, gas, MHDArrays.off(), True, zeta, _OPEN if period is None else period,
               np.ones(n, np.bool_), np.zeros(n, np.int8), zeros.copy(), np.zeros(n, np.int8))
    return out


__all__ = ["DEFAULT_THETA", "node_quadrupoles", "node_quadrupoles_pass", "gravity_pass",
           "direct_gravity_pass", "pair_softened", "softened_phi_force", "zeta_pass",
           "tree_gravity", "direct_gravity", "potential_energy",
           "grad_softening", "zeta_acceleration"]
