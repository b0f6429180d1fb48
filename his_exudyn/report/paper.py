"""Published reference values: Table 1 of Zhang, Smith, Jeyakumaran & Hu (ACAM 2007).

Columns: "free" = the paper's free-vibration analysis (its reference [8], transfer matrix
method); "transient" = its state-variable identification from 0.05 m step-bump responses.
Shapes as printed: (magnitude, phase in degrees) in the paper's convention |c|, atan(Im/|Re|)
(see :func:`his_exudyn.analysis.modal.paper_convention`).
Frequencies as printed: bounce is the damped frequency, the others the undamped one.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class PaperMode:
    eigenvalue: complex
    zeta: float
    printed_frequency_hz: float
    shape: dict          # dof -> (magnitude, phase_deg) as printed


def _s(ywl, ywr, yv, th):
    return {"y_wl": ywl, "y_wr": ywr, "y_v": yv, "theta": th}


TABLE1 = {
    "bounce": {
        "free": PaperMode(-2.875 + 6.598j, 0.399, 1.05, _s((0.098, 47.1), (0.098, 47.1), (1.0, 0.0), (0.0, 0.0))),
        "transient": PaperMode(-2.478 + 6.786j, 0.344, 1.08, _s((0.099, 39.9), (0.099, 39.9), (1.0, 0.0), (0.0, 0.0))),
    },
    "roll": {
        "free": PaperMode(-6.568 + 14.987j, 0.402, 2.60, _s((0.279, 48.2), (0.279, -48.2), (0.0, 0.0), (1.0, 0.0))),
        "transient": PaperMode(-5.591 + 15.28j, 0.349, 2.43, _s((0.291, 42.3), (0.291, -42.3), (0.0, 0.0), (1.0, 0.0))),
    },
    "hop1": {
        "free": PaperMode(-30.61 + 60.54j, 0.451, 10.8, _s((1.0, 0.0), (1.0, 0.0), (0.085, 77.1), (0.0, 0.0))),
        "transient": PaperMode(-30.61 + 60.54j, 0.451, 10.8, _s((1.0, 0.0), (1.0, 0.0), (0.074, 62.5), (0.0, 0.0))),
    },
    "hop2": {
        "free": PaperMode(-62.62 + 25.52j, 0.926, 10.8, _s((1.0, 0.0), (-1.0, 0.0), (0.0, 0.0), (0.343, 24.8))),
        "transient": PaperMode(-78.54 + 11.94j, 0.989, 12.6, _s((1.0, 0.0), (-1.0, 0.0), (0.0, 0.0), (0.303, 7.5))),
    },
}

#: which bump excites which modes in the paper (section 5)
CASE_OF_MODE = {"bounce": "bounce", "hop1": "bounce", "roll": "roll", "hop2": "roll"}
