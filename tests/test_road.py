"""Road inputs: values, rates (the derivative of the value), tabulated profiles, errors."""

import numpy as np
import pytest

from his_exudyn.errors import DataError, ParameterError
from his_exudyn.road import HalfSineBump, Ramp, SmoothStep, TabulatedProfile, case_inputs, read_profile_csv


@pytest.mark.parametrize("road", [SmoothStep(0.05, 0.1, 0.005), SmoothStep(-0.02, 0.0, 0.01, "linear"),
                                  HalfSineBump(0.03, 0.2, 0.05), Ramp(0.04, 0.3, 0.1),
                                  TabulatedProfile([0, 0.1, 0.2, 0.5], [0, 0.01, 0.03, 0.0])])
def test_rate_is_the_derivative_of_the_value(road):
    t = np.linspace(0.0, 0.7, 1401)[1:-1]
    h = 1e-7
    for ti in t:
        fd = (road.value(ti + h) - road.value(ti - h)) / (2 * h)
        if all(abs(ti - e) > 1e-5 for ev in road.events for e in ev):
            assert road.rate(ti) == pytest.approx(fd, rel=1e-4, abs=1e-6)


def test_smooth_step_shape():
    s = SmoothStep(0.05, 0.0, 0.005)
    assert s.value(0.0) == 0.0 and s.value(0.0025) == pytest.approx(0.025) and s.value(1.0) == 0.05
    assert s.rate(0.0025) == pytest.approx(0.05 * np.pi / 0.01)


def test_the_papers_cases():
    b, r = case_inputs("bounce", 0.05), case_inputs("roll", 0.05)
    assert b["left"].value(1) == b["right"].value(1) == 0.05
    assert r["left"].value(1) == 0.05 and r["right"].value(1) == -0.05
    with pytest.raises(ParameterError, match="case = 'pitch' must be 'bounce', 'roll' or 'none'"):
        case_inputs("pitch", 0.05)


def test_profile_csv(tmp_path):
    f = tmp_path / "road.csv"
    f.write_text("t,left,right\n0,0,0\n0.1,0.01,-0.01\n0.2,0.02,0\n")
    road = read_profile_csv(f)
    assert road["left"].value(0.1) == pytest.approx(0.01)
    assert road["right"].value(5.0) == 0.0
    bad = tmp_path / "bad.csv"
    bad.write_text("t,left\n0,0\n0.1,0.01\n")
    with pytest.raises(DataError, match="missing column\\(s\\) right"):
        read_profile_csv(bad)
    bad.write_text("t,left,right\n0,0,0\n0.1,x,0\n")
    with pytest.raises(DataError, match="line 3 has a value that is not a number"):
        read_profile_csv(bad)
    bad.write_text("t,left,right\n0,0,0\n0,0.1,0\n")
    with pytest.raises(DataError, match="time is not increasing at sample 2"):
        read_profile_csv(bad)
