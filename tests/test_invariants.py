"""Physical invariants over a long run (10 s of repeated steps and bumps) and determinism.

Oil conservation: ``FluidNetwork.stored_oil`` is exactly conserved by the continuous
equations; the Exudyn run conserves it to the time integrator's accuracy.  Measured on
:func:`long_run` (relative to the circuit volume, oil plus gas at the mean pressure, 220 ml):
6.4e-7 with the polytropic gas law, 2.9e-9 with the linear law (generalized-alpha,
h = 1 ms, Newton relative tolerance 1e-7).  The sources, each measured (docs/reliability.md):
the pressure-state formulation with the polytropic law (the invariant is nonlinear in the
states, the trapezoidal rule conserves it only to O(h^2)), the Newton tolerance, the
generalized-alpha/trapezoidal mismatch between ODE2 and ODE1 (spectral radius 0.9), and the
sin(theta) strut kinematics.  With the linear law, spectral radius 1 and no roll the
invariant is linear in the states and the run keeps it to ~1e-12
(:func:`test_oil_is_kept_to_round_off_when_the_invariant_is_linear`).
"""

from __future__ import annotations

import functools
import hashlib
import os
import subprocess
import sys
import textwrap

import numpy as np
import pytest

from his_exudyn import params as P
from his_exudyn.road import HalfSineBump, RoadSum, SmoothStep
from his_exudyn.simulate import simulate
from his_exudyn.vehicles import HalfCarRollPlane

T_END = 10.0


def repeated_bumps() -> dict:
    """10 s of road: steps up and down (bounce and roll) and half-sine bumps under one or both
    tyres, every event on the 1 ms output grid; gentle enough that no node cavitates."""
    left = RoadSum([SmoothStep(0.02, 0.5, 0.06), HalfSineBump(0.015, 0.3, 1.5),
                    SmoothStep(-0.02, 3.0, 0.06), HalfSineBump(0.01, 0.3, 4.5),
                    SmoothStep(0.01, 6.0, 0.06), HalfSineBump(-0.01, 0.3, 7.5),
                    SmoothStep(-0.01, 9.0, 0.06)])
    right = RoadSum([SmoothStep(0.01, 0.5, 0.06), HalfSineBump(0.015, 0.3, 1.5),
                     SmoothStep(-0.01, 3.0, 0.06), HalfSineBump(-0.01, 0.3, 4.6),
                     SmoothStep(0.01, 6.0, 0.06), HalfSineBump(0.01, 0.3, 7.6),
                     SmoothStep(-0.01, 9.0, 0.06)])
    return {"left": left, "right": right}


def _run(overrides: tuple = (), bounce_only: bool = False):
    params = P.load(overrides=dict(overrides))
    vehicle = HalfCarRollPlane(params)
    road = repeated_bumps()
    if bounce_only:
        road = {"left": road["left"], "right": road["left"]}
    return params, vehicle, road, simulate(params, road, T_END, vehicle=vehicle, progress=False)


@functools.lru_cache(maxsize=None)
def long_run(overrides: tuple = ()):
    """(params, vehicle, road, response) of the 10 s repeated-bump run (cached: ~1.5 s)."""
    return _run(overrides)


def oil_drift(vehicle, resp) -> np.ndarray:
    """max |stored oil - initial| per circuit / circuit volume (oil + gas at the mean pressure)."""
    net = vehicle.network
    X, Z = resp.info["states"], resp.info["z"]
    m = np.array([net.stored_oil(x, z) for x, z in zip(X, Z)])
    volume = (np.bincount(net.circuit_of_node, weights=net.V0, minlength=len(net.circuits))
              + np.bincount(net.circuit_of_node[net.acc_idx], weights=net.acc_Vm,
                            minlength=len(net.circuits)))
    return np.abs(m - m[0]).max(axis=0) / volume


def test_the_long_run_is_excited_and_stays_valid():
    _, vehicle, road, resp = long_run()
    assert resp.t[-1] == pytest.approx(T_END) and len(resp.t) == 10001
    assert resp.info["warnings"] == [] and resp.info["cavitation_samples"] == 0
    assert np.ptp(resp["V_gas_A.accumulator"]) > 5e-6        # the gas swings by 7.7 ml
    assert np.abs(resp["theta"]).max() > 0.01                  # and the body rolls


def test_closed_circuit_oil_is_conserved_over_a_long_run():
    _, vehicle, _, resp = long_run()
    drift = oil_drift(vehicle, resp)
    assert np.all(drift < 2e-6), drift          # measured 6.4e-7, 3.1e-7 (circuits A, B)


def test_oil_conservation_with_the_linear_gas_law():
    _, vehicle, _, resp = long_run((("accumulator.law", "linear"),))
    drift = oil_drift(vehicle, resp)
    assert np.all(drift < 2e-8), drift          # measured 2.9e-9, 2.8e-9


def test_oil_is_kept_to_round_off_when_the_invariant_is_linear(monkeypatch):
    """Linear gas law (invariant linear in the pressures), no roll (no sin(theta) in the strut
    kinematics) and spectral radius 1 (generalized-alpha = trapezoidal rule, the ODE1 rule):
    what is left is the Newton tolerance.  A test-only settings override (the simulation
    module builds its settings with ``exudyn.SimulationSettings()``)."""
    import exudyn as exu
    original = exu.SimulationSettings

    def settings():
        s = original()
        s.timeIntegration.generalizedAlpha.spectralRadius = 1.0
        return s

    monkeypatch.setattr(exu, "SimulationSettings", settings)
    _, vehicle, _, resp = _run((("accumulator.law", "linear"),), bounce_only=True)
    assert np.abs(resp["theta"]).max() < 1e-9
    drift = oil_drift(vehicle, resp)
    # measured 1.0e-12 (Newton relative tolerance 1e-7), 4.5e-13 with 1e-10; the default
    # spectral radius 0.9 gives 1.4e-9 on the same run
    assert np.all(drift < 2e-11), drift


def _digest(resp) -> str:
    h = hashlib.sha256()
    h.update(np.ascontiguousarray(resp.t).tobytes())
    for name in resp.names:
        h.update(name.encode())
        h.update(np.ascontiguousarray(resp[name]).tobytes())
    for key in ("states", "q", "qd", "z"):
        h.update(np.ascontiguousarray(resp.info[key]).tobytes())
    return h.hexdigest()


def test_two_runs_are_identical_bit_for_bit():
    _, _, _, first = long_run()
    _, _, _, second = _run()
    assert first.names == second.names
    assert np.array_equal(first.t, second.t)
    for name in first.names:
        assert np.array_equal(first[name], second[name]), name
    for key in ("states", "q", "qd", "z"):
        assert np.array_equal(first.info[key], second.info[key]), key
    assert _digest(first) == _digest(second)


def test_a_fresh_process_gives_the_same_bits():
    """Another interpreter with another hash seed (dict and set order) gives the same arrays."""
    _, _, _, resp = long_run()
    code = textwrap.dedent(f"""
        import sys
        sys.path.insert(0, {os.path.dirname(__file__)!r})
        from test_invariants import _digest, _run
        print(_digest(_run()[3]))
    """)
    env = dict(os.environ, PYTHONHASHSEED="12345")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env,
                         timeout=300, check=True)
    assert out.stdout.strip().splitlines()[-1] == _digest(resp)
