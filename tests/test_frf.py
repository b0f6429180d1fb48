"""Frequency response of the linear model to road displacement."""

from __future__ import annotations

import numpy as np
import pytest

from his_exudyn import cli
from his_exudyn.analysis.frf import frf, road_cases
from his_exudyn.analysis.linearize import linearize
from his_exudyn.analysis.modes import compute_modes
from his_exudyn.errors import HisError
from single_cylinder_modes import SingleCylinderMass


def test_single_cylinder_frf_matches_the_hand_derived_transfer_function():
    v = SingleCylinderMass(c=400.0)
    f = np.array([0.1, 0.7, 1.68, 5.0, 30.0, 300.0])
    H = frf(linearize(v), f).response("y", "base")
    assert np.allclose(H, v.transfer_function(2j * np.pi * f), rtol=1e-9, atol=0)


def test_halfcar_static_limits_and_symmetry():
    result = compute_modes()
    r = frf(result.linear_model, [0.01, 1.0, 10.0])
    # quasi-static: the car follows the road; anti-phase road of +-1 m rolls it by 1/b
    assert r.response("y_v", "in_phase")[0] == pytest.approx(1.0, rel=1e-3)
    assert r.response("y_wl", "in_phase")[0] == pytest.approx(1.0, rel=1e-3)
    assert r.response("theta", "anti_phase")[0] == pytest.approx(1 / 0.8, rel=1e-3)
    assert abs(r.response("z_left", "in_phase")[0]) < 1e-2
    # mirror symmetry: in-phase road does not roll, anti-phase road does not heave
    assert np.abs(r.response("theta", "in_phase")).max() < 1e-10
    assert np.abs(r.response("y_v", "anti_phase")).max() < 1e-10
    # each wheel is the sum of the two road cases
    both = r.response("y_v", "left") + r.response("y_v", "right")
    assert np.allclose(both, r.response("y_v", "in_phase"), rtol=1e-12)


def test_frf_equals_the_exported_displacement_realisation():
    # the realisation with road height as the only input has the same transfer function
    model = compute_modes().linear_model
    A, B, C, D = model.displacement_realisation()
    f = np.array([0.5, 2.0, 11.0, 130.0])
    H = np.array([C @ np.linalg.solve(2j * np.pi * fk * np.eye(len(A)) - A, B) + D for fk in f])
    assert np.allclose(H, frf(model, f).H, rtol=1e-7, atol=1e-9 * np.abs(H).max())


def test_bounce_peak_sits_near_the_bounce_mode():
    result = compute_modes()
    r = frf(result.linear_model, np.linspace(0.5, 2.0, 301))
    peak = r.freq_hz[np.argmax(np.abs(r.response("y_v")))]
    assert peak == pytest.approx(result.mode("bounce").f_d_hz, rel=0.05)


def test_road_cases_and_errors():
    assert set(road_cases(["left", "right"])) == {"in_phase", "anti_phase"}
    assert set(road_cases(["wheel"])) == {"in_phase"}
    r = frf(compute_modes().linear_model, [1.0])
    with pytest.raises(HisError, match="unknown FRF output 'nope'"):
        r.response("nope")
    with pytest.raises(HisError, match="unknown road case"):
        r.response("y_v", "sideways")
    with pytest.raises(HisError, match="non-negative"):
        frf(compute_modes().linear_model, [-1.0])


def test_plot_is_written(tmp_path, capsys):
    path = tmp_path / "frf.png"
    assert cli.main(["modes", "--frf", str(path)]) == 0
    assert f"wrote {path}" in capsys.readouterr()[0]
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
