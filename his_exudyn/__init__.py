"""his-exudyn: hydraulically interconnected suspensions (HIS) for the Exudyn multibody library.

Units are SI throughout (m, kg, s, Pa, m^3, m^3/s, rad).
"""

__version__ = "0.1.0"
