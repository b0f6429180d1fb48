"""Energy balance: input work by the road = stored + dissipated energy.

The stored energies are checked first as functions: along the model's own vector field their
time derivative equals road power minus dissipation (an identity of the equations, to the
finite-difference error).  Then the balance over the 10 s repeated-bump run closes to the
time integrator's accuracy: measured 2.6e-6 of the energy throughput (integral of |road
power|, 918 J) with Hermite/Gauss quadrature of the powers, 1.0e-3 with the trapezoidal rule
on the 1 ms samples.
"""

from __future__ import annotations

import numpy as np
import pytest

from his_exudyn import params as P
from his_exudyn.analysis.energy import energy_balance
from his_exudyn.hydraulics import Fluid
from his_exudyn.road import HalfSineBump, SmoothStep
from his_exudyn.simulate import simulate, simulate_case
from his_exudyn.vehicles import HalfCarRollPlane, QuarterCar, single_chamber_circuit

from conftest import energy_rate_at_random_state
from test_invariants import long_run


def _identity_error(vehicle, road, seed: int) -> float:
    """|dE/dt - (P_road - D)| / (|P_road| + D) at a random state (conftest)."""
    dE, pf, _ = energy_rate_at_random_state(vehicle, road, seed)
    balance = pf["input"][0] - pf["dissipated_fluid"][0] - pf["dissipated_tyre"][0]
    scale = abs(pf["input"][0]) + pf["dissipated_fluid"][0] + pf["dissipated_tyre"][0]
    return abs(dE - balance) / scale


@pytest.mark.parametrize("overrides", [
    {},
    {"fluid.bulk_modulus_slope": 8.0, "valves.cylinder_quadratic": 3e13,
     "fluid.ambient_pressure": 1e5, "accumulator.law": "linear"},
    {"accumulator.gas_index": 1.0, "pipes.elements_per_pipe": 3, "accumulator.charge": "adiabatic"},
])
def test_stored_energy_changes_at_road_power_minus_dissipation(overrides):
    vehicle = HalfCarRollPlane(P.load(overrides=overrides))
    road = {"left": HalfSineBump(0.03, 0.2), "right": HalfSineBump(-0.01, 0.2)}
    for seed in range(3):
        assert _identity_error(vehicle, road, seed) < 1e-8


def test_the_identity_holds_for_the_quarter_car():
    fluid = Fluid(1.4e9, 870.0, 0.05, 2e6)
    vehicle = QuarterCar(300.0, 35.0, 2e4, 2e5, [single_chamber_circuit(5e-4, 0.1, 1e9, 5e5, 2e-4, 1.4)],
                         fluid, 2e6, tyre_damping=300.0)
    assert _identity_error(vehicle, {"wheel": HalfSineBump(0.02, 0.2)}, 0) < 1e-8


def test_volume_coupling_has_no_exact_energy():
    """With volume coupling the piston source carries 1 + g(p) and the strut force does not:
    the balance is off by about p/beta of the piston power (documented in the module)."""
    vehicle = HalfCarRollPlane(P.load(overrides={"cylinder.volume_coupling": True}))
    road = {"left": HalfSineBump(0.03, 0.2), "right": HalfSineBump(-0.01, 0.2)}
    err = _identity_error(vehicle, road, 0)
    assert 1e-8 < err < 1e-4


def test_the_balance_closes_over_ten_seconds_of_bumps():
    _, vehicle, road, resp = long_run()
    eb = energy_balance(resp, vehicle, road)
    assert eb.throughput > 500.0 and eb.input_work[-1] > 100.0
    assert eb.closure() < 1e-5, eb.summary()          # measured 2.6e-6
    trap = energy_balance(resp, vehicle, road, method="trapezoid")
    assert trap.closure() > 100 * eb.closure()         # measured 1.0e-3: the quadrature matters
    # what is dissipated only grows; nothing stored is negative that cannot be
    assert np.all(np.diff(eb.dissipated_fluid) >= 0) and np.all(np.diff(eb.dissipated_tyre) >= 0)
    assert np.all(eb.kinetic >= 0) and np.all(eb.pipe_kinetic >= 0)


def test_a_bounce_step_stores_the_lifted_weight():
    """After a 1 cm bounce step the car stands 1 cm higher: the road did (M + 2m) g h of work
    on the potential energy plus what the dampers dissipated on the way."""
    p = P.default()
    vehicle = HalfCarRollPlane(p)
    h = 0.01
    road = {"left": SmoothStep(h, 0.0, 0.005), "right": SmoothStep(h, 0.0, 0.005)}
    resp = simulate(p, road, 3.0, vehicle=vehicle, progress=False)
    eb = energy_balance(resp, vehicle, road)
    weight = (vehicle.M + 2 * vehicle.m) * vehicle.g
    assert eb.potential[-1] == pytest.approx(weight * h, rel=1e-4)       # measured 2.7e-6
    assert eb.input_work[-1] == pytest.approx(eb.potential[-1] + eb.dissipated[-1], rel=3e-5)  # 9.3e-6
    assert eb.kinetic[-1] < 1e-6 * eb.input_work[-1]


def test_hermite_needs_the_road_and_trapezoid_works_without():
    resp = simulate_case("bounce", 0.01, 0.3, progress=False)
    vehicle = HalfCarRollPlane(P.default())
    with pytest.raises(Exception, match="needs the road inputs"):
        energy_balance(resp, vehicle)
    eb = energy_balance(resp, vehicle, method="trapezoid")
    assert np.isfinite(eb.closure())
