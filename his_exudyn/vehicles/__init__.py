"""Vehicle templates: mechanical layout + hydraulic netlists, swappable as subsystems."""

from .base import VehicleTemplate
from .halfcar import HalfCarRollPlane, roll_resistant_circuit

__all__ = ["HalfCarRollPlane", "VehicleTemplate", "roll_resistant_circuit"]
