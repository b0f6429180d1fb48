"""Hydraulic element library: elements, circuit netlists and their assembly into ODE1 states."""

from .circuit import Circuit
from .elements import Accumulator, Chamber, DamperValve, Junction, Pipe
from .fluid import Fluid
from .network import FluidNetwork

__all__ = ["Accumulator", "Chamber", "Circuit", "DamperValve", "Fluid", "FluidNetwork",
           "Junction", "Pipe"]
