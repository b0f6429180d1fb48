"""Vehicle templates: mechanical layout + hydraulic netlists, swappable as subsystems."""

from .base import VehicleTemplate
from .fullcar import FullCar, build_fullcar
from .halfcar import HalfCarRollPlane, roll_resistant_circuit
from .quartercar import QuarterCar, single_chamber_circuit
from .seal import SealFriction

__all__ = ["FullCar", "HalfCarRollPlane", "QuarterCar", "SealFriction", "VehicleTemplate",
           "build_fullcar", "roll_resistant_circuit", "single_chamber_circuit"]
