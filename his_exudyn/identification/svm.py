"""State variable method (SVM): least-squares fit of a discrete state transition matrix.

After Zhang & Hayama (1990), the method behind the paper's "transient" column of Table 1.
The state at sample k is built from the measured displacements ``y`` (and velocities ``v``
when given) and time-shifted copies::

    x_k = [z_k; z_{k+1}; ...; z_{k+p-1}],   z_k = [y_k; v_k]   (each channel at unit RMS)

and ``Phi`` is fitted to all samples of the free response by least squares,
``x_{k+1} = Phi x_k + c``.  The intercept ``c`` (default, ``offset=True``) absorbs the NEW
static equilibrium a step-bump response decays to; with ``offset=False`` a constant shows up as
a real pole at lambda ~ 0.  The eigenvalues ``mu`` of ``Phi`` give ``lambda = ln(mu)/dt``, and the
block of each eigenvector that belongs to the current-time displacements is the mode shape
(rescaled back to the channels' units).

With only the minimum number of copies (``p*q`` = order) the plain least squares is biased by
measurement noise (about 40 % pole errors at 1 % noise in the tests' case), so by default the
state is over-sized to about ``ROWS_TARGET`` entries and reduced to ``order`` principal
components (SVD of the centred state matrix) before the fit.  On the same number of copies this
is the subspace ERA works in, and the poles coincide with ERA's to round-off: the two methods
are two formulations (least squares with an intercept vs. balanced realisation of the centred
Hankel matrix), and by default differ in the number of copies.  ``shifts=p`` sets the copies.
"""

from __future__ import annotations

import numpy as np

from ._subspace import Subspace

ROWS_TARGET = 300  # default state size p*q before the reduction (noise averaging vs. cost)


def realize(sub: Subspace, n: int):
    """Discrete poles ``mu`` (n,) and shapes (m, n) in channel units for order ``n``."""
    Z0, Z1 = sub.P0[:n], sub.P1[:n]
    if sub.offset:
        # least squares for [Phi c]: x_{k+1} = Phi x_k + c over all samples
        A = np.vstack([Z0, np.ones((1, Z0.shape[1]))]).T
        theta, *_ = np.linalg.lstsq(A, Z1.T, rcond=None)
        phi = theta[:n].T
    else:
        theta, *_ = np.linalg.lstsq(Z0.T, Z1.T, rcond=None)
        phi = theta.T
    mu, psi = np.linalg.eig(phi)
    m = sub.prep.m
    # first block of the full shifted state = current-time channels, displacements first
    shapes = (sub.U[:m, :n] @ psi) * sub.prep.scale[:m, None]
    return mu, shapes
