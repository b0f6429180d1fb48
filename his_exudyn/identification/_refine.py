"""Output-error refinement of the poles: nonlinear least squares with variable projection.

SVM and ERA are equation-error / subspace estimates: quick and free of starting values, but
for heavily damped modes, whose information sits in a few dozen samples, their error at 1 %
noise is several times what the data allow (measured on the tests' case: 5-10 % for a
zeta = 0.93 pole where the least-squares fit of the modal model gets 1-2 %).  This step fits
``z_k = sum_i a_i exp(lambda_i k dt) + c`` to the scaled samples, with the poles as the only
nonlinear parameters (amplitudes and offset by linear least squares at every step: variable
projection), started from the method's poles.  With white noise of equal RMS in the scaled
channels it is the maximum-likelihood estimate.  Shapes come from the fitted amplitudes: for
one free decay the amplitude vector of a pole is its mode shape times a scalar.
"""

from __future__ import annotations

import math

import numpy as np

from ._subspace import Prepared

MAX_POINTS = 150_000  # residuals per evaluation; longer records are fitted on strided samples


def _basis(x, t, n_osc, offset):
    cols = []
    for i in range(n_osc):
        e = np.exp(-x[2 * i] * t)
        cols += [e * np.cos(x[2 * i + 1] * t), e * np.sin(x[2 * i + 1] * t)]
    for s in x[2 * n_osc:]:
        cols.append(np.exp(-s * t))
    if offset:
        cols.append(np.ones_like(t))
    return np.column_stack(cols)


def refine(prep: Prepared, lambdas, offset: bool):
    """Refined poles (Im >= 0 members only) and their shapes (m, n) in channel units.

    ``lambdas``: the oscillatory poles with Im > 0 and the real poles [1/s] to refine.
    Returns ``None`` when the fit fails (the caller keeps the unrefined estimate).
    """
    from scipy.linalg import lstsq
    from scipy.optimize import least_squares

    osc = [complex(l) for l in lambdas if complex(l).imag > 0]
    real = [complex(l).real for l in lambdas if complex(l).imag == 0]
    if not osc and not real:
        return None
    z = prep.z
    stride = max(1, math.ceil(z.size / MAX_POINTS))
    z = z[::stride]
    t = np.arange(z.shape[0]) * prep.dt * stride
    w_max = math.pi / (prep.dt * stride)
    x0 = np.array([v for l in osc for v in (-l.real, l.imag)] + [-r for r in real], dtype=float)
    lb = np.zeros_like(x0)
    ub = np.full_like(x0, np.inf)
    ub[1:2 * len(osc):2] = w_max
    x0 = np.clip(x0, lb + 1e-9, np.minimum(ub, 1e12) - 1e-9)

    def residual(x):
        B = _basis(x, t, len(osc), offset)
        # QR with column pivoting: rank-revealing like the SVD driver, several times cheaper
        coef = lstsq(B, z, lapack_driver="gelsy", check_finite=False)[0]
        return (z - B @ coef).ravel()

    try:
        with np.errstate(over="ignore", invalid="ignore", under="ignore"):
            sol = least_squares(residual, x0, bounds=(lb, ub), x_scale="jac", method="trf",
                                max_nfev=100 + 20 * x0.size)
            if not np.all(np.isfinite(sol.x)) or sol.cost > 0.5 * float(residual(x0) @ residual(x0)):
                return None
            # amplitudes on the full-rate samples for the shapes
            tt = np.arange(prep.z.shape[0]) * prep.dt
            B = _basis(sol.x, tt, len(osc), offset)
            coef, *_ = np.linalg.lstsq(B, prep.z, rcond=None)
    except (np.linalg.LinAlgError, ValueError):
        return None
    x = sol.x
    m = prep.m
    lam, shapes = [], []
    for i in range(len(osc)):
        lam.append(complex(-x[2 * i], x[2 * i + 1]))
        # e^{-st}(a cos wt + b sin wt) = Re[(a - i b) e^{(-s + i w) t}]
        shapes.append((coef[2 * i, :m] - 1j * coef[2 * i + 1, :m]) * prep.shape_scale)
    for j, s in enumerate(x[2 * len(osc):]):
        lam.append(complex(-s, 0.0))
        shapes.append(coef[2 * len(osc) + j, :m] * prep.shape_scale + 0j)
    return np.array(lam), np.array(shapes).T
