"""Shared fixtures: default parameters and cached simulations (each run costs ~0.3 s)."""

from __future__ import annotations

import functools

import numpy as np
import pytest

from his_exudyn import params as P


@pytest.fixture(scope="session")
def default_params():
    return P.default()


@functools.lru_cache(maxsize=None)
def cached_case(case: str, height: float, t_end: float, overrides: tuple = ()):
    from his_exudyn.simulate import simulate_case
    return simulate_case(case, height, t_end, P.load(overrides=dict(overrides)), progress=False)


@functools.lru_cache(maxsize=None)
def scipy_reference(case: str, height: float, t_end: float, overrides: tuple = ()):
    """Tight-tolerance stiff integration (scipy Radau, exact Jacobian) of the same equations."""
    from scipy.integrate import solve_ivp
    from his_exudyn.analysis.statespace import CoupledStateSpace
    from his_exudyn.road import case_inputs
    from his_exudyn.vehicles import HalfCarRollPlane
    p = P.load(overrides=dict(overrides))
    road = case_inputs(case, height, p["road"]["rise_time"])
    ss = CoupledStateSpace(HalfCarRollPlane(p), road)
    t_eval = np.arange(0.0, t_end + 1e-12, p["simulation"]["output_step"])
    atol = np.r_[np.full(2 * ss.n, 1e-11), ss.net.scale * 1e-11]
    sol = solve_ivp(ss.rhs, (0.0, t_end), ss.equilibrium(), method="Radau", jac=ss.jacobian,
                    rtol=1e-10, atol=atol, t_eval=t_eval, max_step=2e-3)
    assert sol.status == 0
    return ss, sol
