"""The fused force loop: hydrodynamics, artificial dissipation (and, later, MHD)."""
from .hydro import force_pass
from .switches import cullen_dehnen_update

__all__ = ["force_pass", "cullen_dehnen_update"]
