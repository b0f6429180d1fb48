"""State variable method (SVM): least-squares fit of a discrete state transition matrix.

After Zhang & Hayama (1990), the method behind the paper's "transient" column of Table 1.
The state at sample k is built from the measured displacements ``y`` (and velocities ``v``
when given) and time-shifted copies::

    x_k = [z_k; z_{k+d}; ...; z_{k+(p-1)d}],   z_k = [y_k; v_k]   (each channel at unit RMS)

and ``Phi`` is fitted to all samples of the free response by least squares,
``x_{k+d} = Phi x_k + c``.  The intercept ``c`` (default, ``offset=True``) absorbs the NEW
static equilibrium a step-bump response decays to; with ``offset=False`` a constant shows up as
a real pole at lambda ~ 0.  The eigenvalues ``mu`` of ``Phi`` give ``lambda = ln(mu)/(d dt)``
(the alias branch is picked with the one-sample fit, see ``_subspace.dealias``), and the block
of each eigenvector that belongs to the current-time displacements is the mode shape, rescaled
back to the channels' units.

Choices, each measured on the tests' case (4 channels, 1 % noise, zeta up to 0.93):

- with only the minimum number of copies (``p*q`` = order) the plain least squares is biased
  by the noise in the regressors (about 40 % pole errors), so the state is over-sized to about
  ``ROWS_TARGET`` entries and reduced to ``order`` principal components (SVD of the centred
  state matrix) before the fit;
- copies ``d`` > 1 samples apart (``spacing``; default about 1/8 of the window over the
  copies) instead of ``d = 1``: the oversampled record otherwise puts every ``mu`` near 1.

``shifts=p`` and ``spacing=d`` override the defaults (``shifts=ceil(order/q), spacing=1`` is
the textbook form).  On the same ``p`` and ``d`` the poles coincide with ERA's to round-off
(the least squares in principal components and ERA's balanced realisation are similar
matrices); by default the two differ in the number of copies (300 rows here, 600 in ERA).
"""

from __future__ import annotations

import numpy as np

from ._subspace import Subspace, dealias

ROWS_TARGET = 300  # default state size p*q before the reduction (noise averaging vs. cost)


def _fit(Z0, Z1, offset):
    """Least squares for Phi in Z1 = Phi Z0 (+ c 1^T when offset)."""
    n = Z0.shape[0]
    if offset:
        A = np.vstack([Z0, np.ones((1, Z0.shape[1]))]).T
        theta, *_ = np.linalg.lstsq(A, Z1.T, rcond=None)
        return theta[:n].T
    theta, *_ = np.linalg.lstsq(Z0.T, Z1.T, rcond=None)
    return theta.T


def realize(sub: Subspace, n: int):
    """Discrete one-sample poles ``mu`` (n,) and shapes (m, n) in channel units for order n."""
    Z0 = sub.P0[:n]
    # x_{k+d} = Phi_d x_k + c over all samples (d = sub.spacing); Phi_1 only picks the alias
    phi_d = _fit(Z0, sub.P1[:n], sub.offset)
    phi_1 = _fit(Z0, sub.Ps[:n], sub.offset) if sub.spacing > 1 else phi_d
    mu_d, psi = np.linalg.eig(phi_d)
    mu = dealias(mu_d, psi, phi_1, sub.spacing, sub.prep.dt)
    m = sub.prep.m
    # first block of the full shifted state = current-time channels, displacements first
    shapes = (sub.U[:m, :n] @ psi) * sub.prep.shape_scale[:, None]
    return mu, shapes
