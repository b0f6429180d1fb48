"""Hydraulic elements and netlist assembly: laws, exact Jacobian, invariants, errors."""

import numpy as np
import pytest

from his_exudyn import params as P
from his_exudyn.errors import ParameterError
from his_exudyn.hydraulics import (Accumulator, Chamber, Circuit, DamperValve, Fluid, FluidNetwork,
                                   Junction, Pipe)
from his_exudyn.vehicles import HalfCarRollPlane

FLUID = Fluid(1.4e9, 870.0, 0.05, 2e6)


def _halfcar_network(**overrides):
    return HalfCarRollPlane(P.load(overrides=overrides)).network


def _random_state(net, rng, dp=3e6, q=2e-4):
    x = net.equilibrium_state()
    x[:net.n_nodes] += rng.uniform(-0.5, 1.0, net.n_nodes) * dp
    x[net.n_nodes:] = rng.uniform(-1, 1, net.n_elements) * q
    return x


@pytest.mark.parametrize("overrides", [
    {},
    {"valves.cylinder_quadratic": 3e13, "valves.accumulator_quadratic": 1e13},
    {"cylinder.volume_coupling": True, "fluid.bulk_modulus_slope": 8.0},
    {"pipes.elements_per_pipe": 3, "accumulator.law": "linear"},
])
def test_jacobian_is_the_exact_derivative(overrides):
    net = _halfcar_network(**overrides)
    rng = np.random.default_rng(1)
    for _ in range(3):
        x = _random_state(net, rng)
        z, zd = rng.uniform(-0.03, 0.03, 2), rng.uniform(-1, 1, 2)
        J, Jz, Jzd = net.jacobian(x, z, zd)
        h = np.r_[np.full(net.n_nodes, 10.0), np.full(net.n_elements, 1e-9)]
        for j in range(net.n_states):
            e = np.zeros(net.n_states)
            e[j] = h[j]
            fd = (net.rhs(x + e, z, zd) - net.rhs(x - e, z, zd)) / (2 * h[j])
            assert np.allclose(J[:, j], fd, rtol=1e-6, atol=1e-9 * np.abs(J).max())
        for k in range(2):
            e = np.zeros(2)
            e[k] = 1e-6
            fdz = (net.rhs(x, z + e, zd) - net.rhs(x, z - e, zd)) / 2e-6
            fdzd = (net.rhs(x, z, zd + e) - net.rhs(x, z, zd - e)) / 2e-6
            assert np.allclose(Jz[:, k], fdz, rtol=1e-5, atol=1e-6 * np.abs(Jzd).max())
            assert np.allclose(Jzd[:, k], fdzd, rtol=1e-6, atol=1e-9 * np.abs(Jzd).max())


def test_pipe_meshing_adds_nodes_and_shares_volume():
    net1 = _halfcar_network()
    net4 = _halfcar_network(**{"pipes.elements_per_pipe": 4})
    assert net1.n_nodes == 12 and net1.n_elements == 4
    assert net4.n_nodes == 12 + 4 * 3 and net4.n_elements == 16
    assert net4.V0.sum() == pytest.approx(net1.V0.sum(), rel=1e-14)
    area = np.pi * 7.07e-3 ** 2 / 4
    assert net1.eI[0] == pytest.approx(870 * 0.5 / area)
    assert net1.eR[1] == pytest.approx(8 * np.pi * 0.05 * 1.5 / area ** 2)
    assert "Q_A.pipe_long.4" in net4.labels and "p_B.pipe_short.3" in net4.labels


def test_accumulator_gas_volume_from_the_charge_rule():
    acc = Accumulator("a", 5e5, 200e-6, 1.4, "isothermal")
    assert acc.gas_volume_at(2e6) == pytest.approx(50e-6)
    acc = Accumulator("a", 5e5, 200e-6, 1.4, "adiabatic")
    assert acc.gas_volume_at(2e6) == pytest.approx(200e-6 * 0.25 ** (1 / 1.4))
    with pytest.raises(ParameterError, match="precharge_pressure = 2e\\+06 Pa is not below the mean pressure"):
        Accumulator("a", 2e6, 200e-6).gas_volume_at(2e6)


def test_quadratic_valve_law():
    """dp = R Q + K Q|Q| is solved exactly for Q, with slope 1/R through zero."""
    circuit = Circuit("C", [Chamber("ch", "s", "upper", 5e-4, 0.1), Junction("b", 1e-5),
                            DamperValve("v", "ch", "b", resistance=2e9, quadratic=5e13)])
    net = FluidNetwork([circuit], ["s"], FLUID, 2e6)
    dp = np.array([-3e6, -1e3, 0.0, 2e5, 4e6])
    Q, dQ = net.valve_flow(dp)
    assert np.allclose(2e9 * Q + 5e13 * Q * np.abs(Q), dp, rtol=1e-12, atol=1e-6)
    assert dQ[2] == pytest.approx(1 / 2e9)


def test_dissipated_power_is_never_negative():
    rng = np.random.default_rng(7)
    for overrides in ({}, {"valves.cylinder_quadratic": 3e13}):
        net = _halfcar_network(**overrides)
        for _ in range(200):
            assert np.all(net.dissipated_power(_random_state(net, rng)) >= 0.0)


def test_stored_oil_is_the_integral_of_the_node_equations():
    """d/dt stored_oil = 0 for any state and strut motion (chain rule on the exact rhs)."""
    rng = np.random.default_rng(3)
    for overrides in ({}, {"cylinder.volume_coupling": True, "fluid.bulk_modulus_slope": 8.0}):
        net = _halfcar_network(**overrides)
        for _ in range(5):
            x = _random_state(net, rng)
            z, zd = rng.uniform(-0.03, 0.03, 2), rng.uniform(-1, 1, 2)
            xdot = net.rhs(x, z, zd)
            h = 1e-7
            m1 = net.stored_oil(x + h * xdot, z + h * zd)
            m0 = net.stored_oil(x - h * xdot, z - h * zd)
            rate = (m1 - m0) / (2 * h)
            assert np.all(np.abs(rate) < 1e-9 * 5e-4), rate  # vs piston flows ~5e-4 m^3/s


def test_netlist_errors_name_the_element():
    with pytest.raises(ParameterError, match="valve v joins unknown node 'x'"):
        Circuit("C", [Junction("a", 1e-6), DamperValve("v", "a", "x", 1e9)]).check()
    with pytest.raises(ParameterError, match="node\\(s\\) b not connected to 'a'"):
        Circuit("C", [Junction("a", 1e-6), Junction("b", 1e-6)]).check()
    with pytest.raises(ParameterError, match="element name 'a' is used twice"):
        Circuit("C", [Junction("a"), Junction("a")])
    with pytest.raises(ParameterError, match="pipe p: diameter = -0.01 must be a positive finite number"):
        Pipe("p", "a", "b", -0.01, 1.0)
    circuit = Circuit("C", [Chamber("ch", "s", "upper", 5e-4, 0.1), Junction("j"),
                            DamperValve("v", "ch", "j", 1e9)])
    with pytest.raises(ParameterError, match="node\\(s\\) p_C.j have no oil or gas volume"):
        FluidNetwork([circuit], ["s"], FLUID, 2e6)
    with pytest.raises(ParameterError, match="chamber ch is on unknown strut 's'"):
        FluidNetwork([circuit], ["left"], FLUID, 2e6)


def test_netlist_from_a_table_equals_the_python_one():
    table = {"nodes": [{"type": "chamber", "name": "ch", "strut": "s", "side": "upper", "area": 5e-4,
                        "dead_length": 0.1},
                       {"type": "accumulator", "name": "acc", "precharge_pressure": 5e5,
                        "precharge_volume": 2e-4}],
             "branches": [{"type": "valve", "name": "v", "a": "ch", "b": "acc", "resistance": 1e9}]}
    c1 = Circuit.from_dict("C", table)
    c2 = Circuit("C", [Chamber("ch", "s", "upper", 5e-4, 0.1), Accumulator("acc", 5e5, 2e-4),
                       DamperValve("v", "ch", "acc", 1e9)])
    n1, n2 = FluidNetwork([c1], ["s"], FLUID, 2e6), FluidNetwork([c2], ["s"], FLUID, 2e6)
    x = n1.equilibrium_state() + np.r_[1e5, -2e5]
    assert np.array_equal(n1.rhs(x, np.zeros(1), np.ones(1)), n2.rhs(x, np.zeros(1), np.ones(1)))
    with pytest.raises(ParameterError, match="type = 'orifice' must be one of valve, pipe"):
        Circuit.from_dict("C", {"nodes": table["nodes"], "branches": [{"type": "orifice"}]})


def test_strut_force_at_rest_is_mean_pressure_on_the_rod_area():
    net = _halfcar_network()
    F = net.strut_forces(net.equilibrium_state())
    assert F == pytest.approx([2e6 * (506.7e-6 - 412.4e-6)] * 2, rel=1e-12)


@pytest.mark.parametrize("slope", [0.0, 8.0])
def test_strain_changes_are_exact_and_invert(slope):
    """g(p0 + dp) - g(p0) without cancellation, and its inverse, across beta's 1 % floor
    (below it the strain continues linearly, dg/dp = 1/beta everywhere)."""
    f = Fluid(1.4e9, 870.0, 0.05, 2e6, slope)
    dp = np.array([-3e8, -1.75e8, -1e6, -1.0, 0.0, 1e-3, 1e5, 3e6, 2e8])
    for p0 in (2e6, 5e7, -1.7e8):
        dg = f.strain_change(p0, dp)
        # (the difference of strains is the inexact side: it cancels to ~1e-16 absolute)
        assert np.allclose(dg, f.strain(p0 + dp) - f.strain(p0), rtol=1e-9, atol=1e-15)
        assert np.allclose(f.pressure_change(p0, dg), dp, rtol=1e-12, atol=1e-6)
    # small changes keep their relative accuracy (a millipascal at 2 MPa)
    assert f.strain_change(2e6, 1e-3) == pytest.approx(1e-3 / 1.4e9, rel=1e-12)
    # dg/dp = 1/beta, also on the floor
    for p in (2e6, -1.8e8):
        h = 1.0
        num = (f.strain(p + h) - f.strain(p - h)) / (2 * h)
        assert num == pytest.approx(1.0 / f.beta(p), rel=1e-6)


def test_content_state_round_trip_and_small_deviations():
    """The content state (oil per node relative to the equilibrium) resolves millipascals and
    gives back the pressures, for every node kind and the polytropic gas law."""
    net = HalfCarRollPlane(P.default()).network
    x = net.equilibrium_state()
    x[:net.n_nodes] += 1e-3                     # 1 mPa everywhere
    z = np.array([1e-3, -2e-3])
    y = net.content_state(x, z)
    assert np.allclose(net.pressure_state(y, z), x, rtol=0, atol=1e-9)
    C = net.compliance(x[:net.n_nodes], z)
    y0 = net.content_state(net.equilibrium_state(), z)
    assert np.allclose(y[:net.n_nodes] - y0[:net.n_nodes], 1e-3 * C, rtol=1e-6)
