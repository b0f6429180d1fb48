"""Vehicle templates: mechanical layout + hydraulic netlists, swappable as subsystems."""

from .base import VehicleTemplate
from .halfcar import HalfCarRollPlane, roll_resistant_circuit
from .quartercar import QuarterCar, single_chamber_circuit

__all__ = ["HalfCarRollPlane", "QuarterCar", "VehicleTemplate", "roll_resistant_circuit",
           "single_chamber_circuit"]
