"""SPH kernels and their gravitational softening functions.

Three kernels share one interface (``W = C f(q) / h^3`` in 3D with support ``radkern*h``):

* ``cubic``       M4 cubic B-spline (Monaghan & Lattanzio 1985), radkern 2, hfact 1.2
* ``quintic``     M6 quintic B-spline (Schoenberg 1946; Morris 1996), radkern 3, hfact 1.0
* ``wendland_c4`` Wendland (1995) C4, radkern 2, hfact 1.5 (Dehnen & Aly 2012, with Phantom's 2h support)

Jitted code selects a kernel by its integer id (``KERNEL_IDS``), dispatched by
:func:`kernel_fdf`; the branch is perfectly predictable and keeps every loop cacheable.
The gravitational softening functions (Price & Monaghan 2007, MNRAS 374, 1347, appendix)
are derived exactly from each kernel's piecewise polynomial in :mod:`.softening`.
"""
from .shapes import KERNELS, KERNEL_IDS, KernelInfo, kernel_info, kernel_fdf, kernel_w_dwdh
from .softening import softening_tables, grav_phi_force, grav_dphidh

__all__ = ["KERNELS", "KERNEL_IDS", "KernelInfo", "kernel_info", "kernel_fdf", "kernel_w_dwdh",
           "softening_tables", "grav_phi_force", "grav_dphidh"]
