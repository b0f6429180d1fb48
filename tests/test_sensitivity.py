"""Design sensitivities of the multibody modes: perturbation theory against finite
differences of the re-analysed model, and elasticity identities that follow from the physics."""

from __future__ import annotations

import functools
import json
import math

import pytest

from his_exudyn import cli
from his_exudyn import params as P
from his_exudyn.analysis.modes import compute_modes
from his_exudyn.analysis.sensitivity import sensitivities

NAMES = ["bounce", "roll", "hop1", "hop2"]
CHECKED = ["valves.cylinder_resistance", "valves.accumulator_resistance",
           "accumulator.precharge_volume", "accumulator.gas_index", "vehicle.half_track",
           "vehicle.roll_inertia", "vehicle.tyre_damping", "fluid.density", "fluid.bulk_modulus",
           "fluid.mean_pressure", "pipes.diameter", "pipes.length_long", "cylinder.dead_length",
           "cylinder.area_lower"]


@functools.lru_cache(maxsize=None)
def default_sensitivities():
    return sensitivities(P.load())


def _fd(params, key: str, h: float = 1e-4):
    """Central differences of the re-analysed eigenvalues (modes tracked by name)."""
    p = params.get(key)
    plus = compute_modes(params.replace({key: p * (1 + h)}))
    minus = compute_modes(params.replace({key: p * (1 - h)}))
    return {n: (plus.mode(n), minus.mode(n), 2 * h * p) for n in NAMES}


@pytest.mark.parametrize("key", CHECKED)
def test_eigenvalue_derivatives_agree_with_finite_differences(key):
    params = P.load()
    sens = default_sensitivities()
    for name, (mp, mm, dp) in _fd(params, key).items():
        s = sens.get(name, key)
        lam = sens.eigenvalues[name]
        dlam = (mp.eigenvalue - mm.eigenvalue) / dp
        # compared as elasticities, so that parameters of every unit weigh alike
        p = params.get(key)
        assert abs(s.dlambda - dlam) * p / abs(lam) < 1e-4 * abs(dlam) * p / abs(lam) + 1e-8
        e_fn = (math.log(mp.f_n_hz) - math.log(mm.f_n_hz)) / dp * p
        e_zeta = (math.log(mp.zeta) - math.log(mm.zeta)) / dp * p
        assert s.e_f_n == pytest.approx(e_fn, rel=1e-4, abs=1e-8), (name, key)
        assert s.e_zeta == pytest.approx(e_zeta, rel=1e-4, abs=1e-8), (name, key)


def test_elasticities_obey_the_gas_law():
    # isothermal charge: V_gas = V0 p0 / p_m, so precharge volume and pressure act alike;
    # the gas compliance V_gas / (n p_m) = V0 p0 / (n p_m^2) makes the polytropic index act
    # exactly opposite and the mean pressure (constant bulk modulus) twice as strongly opposite
    sens = default_sensitivities()
    for name in NAMES:
        v = sens.get(name, "accumulator.precharge_volume")
        p0 = sens.get(name, "accumulator.precharge_pressure")
        n = sens.get(name, "accumulator.gas_index")
        pm = sens.get(name, "fluid.mean_pressure")
        for attr in ("e_f_n", "e_zeta"):
            assert getattr(p0, attr) == pytest.approx(getattr(v, attr), rel=1e-6)
            assert getattr(n, attr) == pytest.approx(-getattr(v, attr), rel=1e-6)
            assert getattr(pm, attr) == pytest.approx(-2 * getattr(v, attr), rel=1e-6)


def test_elasticities_obey_time_scaling():
    # masses and oil density x a^2, every resistance (valves, tyre damper, viscosity) x a and
    # every stiffness or compliance unchanged stretch time by a: lambda -> lambda / a, zeta
    # unchanged.  Euler's theorem for this homogeneous map: 2 sum e_mass + sum e_damp = -1.
    sens = default_sensitivities()
    masses = ["vehicle.sprung_mass", "vehicle.roll_inertia", "vehicle.unsprung_mass",
              "fluid.density"]
    dampers = ["valves.cylinder_resistance", "valves.accumulator_resistance",
               "vehicle.tyre_damping", "fluid.viscosity"]
    for name in NAMES:
        e_lam = (2 * sum(sens.get(name, k).e_lambda for k in masses)
                 + sum(sens.get(name, k).e_lambda for k in dampers))
        e_zeta = (2 * sum(sens.get(name, k).e_zeta for k in masses)
                  + sum(sens.get(name, k).e_zeta for k in dampers))
        assert abs(e_lam + 1) < 1e-6 and abs(e_zeta) < 1e-6, name


def test_rankings_are_physical():
    sens = default_sensitivities()
    assert sens.ranked("roll", "e_f_n")[0].parameter == "vehicle.half_track"
    assert sens.get("roll", "vehicle.roll_inertia").e_f_n < -0.5
    assert sens.get("hop1", "vehicle.unsprung_mass").e_f_n < -0.3
    # the symmetric model: roll inertia cannot move bounce, body mass cannot move roll
    assert abs(sens.get("bounce", "vehicle.roll_inertia").e_f_n) < 1e-9
    assert abs(sens.get("roll", "vehicle.sprung_mass").e_f_n) < 1e-9
    # roll damping is governed by the gas spring the valves work against
    assert sens.ranked("roll", "e_zeta")[0].parameter == "fluid.mean_pressure"


def test_settings_without_effect_and_zero_values():
    sens = default_sensitivities()
    for key in ("simulation.t_end", "road.max_height", "vehicle.gravity", "cylinder.travel_limit"):
        for name in NAMES:
            assert abs(sens.get(name, key).e_f_n) < 1e-9 and abs(sens.get(name, key).e_zeta) < 1e-9
    # zero-valued parameters have no elasticity and are listed, not silently dropped
    for key in ("fluid.bulk_modulus_slope", "valves.cylinder_quadratic", "fluid.ambient_pressure"):
        assert key in sens.skipped
    covered = {s.parameter for s in sens.modes["roll"]} | set(sens.skipped)
    assert covered == set(P.load().scalar_keys())


def test_cli_sensitivity_ranks_parameters(capsys):
    code = cli.main(["modes", "--sensitivity"])
    out, err = capsys.readouterr()
    assert code == 0 and err == ""
    assert "roll (" in out and "damping moved most by" in out
    # the roll block lists the largest |elasticity| first
    block = out.split("\nroll (")[1].split("\n\n")[0].splitlines()[2:]
    strengths = [max(abs(float(line.split()[-2])), abs(float(line.split()[-1])))
                 for line in block if line.startswith("  ") and not line.startswith("  (")]
    assert strengths == sorted(strengths, reverse=True) and len(strengths) > 5
    code = cli.main(["modes", "--sensitivity", "--json"])
    d = json.loads(capsys.readouterr()[0])
    roll = d["sensitivity"]["modes"]["roll"]
    assert {"parameter", "elasticity_zeta", "elasticity_f_n", "dlambda_dp"} <= set(roll[0])
