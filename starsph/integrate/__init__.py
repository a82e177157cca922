"""Time integration: the derivative evaluation and the kick-drift-kick leapfrog."""
from .simulation import Simulation, SimulationError

__all__ = ["Simulation", "SimulationError"]
