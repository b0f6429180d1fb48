"""Eigensystem realization algorithm (ERA, Juang & Pappa 1985) on a free-decay record.

For a free decay ``y_k = C A^k x_0`` the block Hankel matrix ``H0`` (column j stacks
``y_j, y_{j+d}, ..., y_{j+(r-1)d}``) factors as ``O X`` and its shift by ``d`` samples ``H1``
as ``O A^d X``.  With the SVD ``H0 = U S V^T`` truncated to the order ``n``, the balanced
realisation is::

    A_d = S_n^-1/2 U_n^T H1 V_n S_n^-1/2,     C = (first block row of U_n S_n^1/2)

whose eigenvalues ``mu`` give ``lambda = ln(mu)/(d dt)`` and ``C psi`` the mode shapes.
``d = 1`` is the textbook form; by default ``d`` > 1 (``spacing``, about 1/8 of the window
over the block rows) because densely sampled records put every ``mu`` near 1, where noise
moves lambda most; the alias branch of ``ln`` is picked with the one-sample realisation
(``_subspace.dealias``).

Offset (the NEW static equilibrium of a step-bump response): it is included in the fit, not
estimated from the end of the record.  The rows of ``H0`` and of ``H1`` are each centred over
the columns (``offset=True``, default), which removes a constant exactly while the shift
relation ``H1 P = O A^d (X P)`` still holds; an estimated final value would be biased whenever
the slowest mode has not died out.  ``offset=False`` realises the raw response, where a
constant appears as a real pole at lambda ~ 0.

Velocity channels, when given, are extra outputs (rows of ``C``); shapes are reported for the
displacement channels.  ``rows=r`` sets the number of block rows (default: about
``ROWS_TARGET`` rows r*q, at most a third of the record).
"""

from __future__ import annotations

import numpy as np

from ._subspace import Subspace, dealias

ROWS_TARGET = 600  # more block rows than the SVM's default: better noise averaging


def realize(sub: Subspace, n: int):
    """Discrete one-sample poles ``mu`` (n,) and shapes (m, n) in channel units for order n."""
    # a direction lost in round-off gets a floor instead of 1/0
    s = np.sqrt(np.maximum(sub.S[:n], sub.S[0] * 1e-12))
    A = sub.G[:n, :n] / s[:, None] / s[None, :]  # the d-sample map (d = sub.spacing)
    A1 = sub.Gs[:n, :n] / s[:, None] / s[None, :]  # the one-sample map, to pick the alias
    q, m = sub.prep.q, sub.prep.m
    C = sub.U[:q, :n] * s[None, :]
    mu_d, psi = np.linalg.eig(A)
    mu = dealias(mu_d, psi, A1, sub.spacing, sub.prep.dt)
    shapes = (C[:m] @ psi) * sub.prep.shape_scale[:, None]
    return mu, shapes
