"""Eigensystem realization algorithm (ERA, Juang & Pappa 1985) on a free-decay record.

For a free decay ``y_k = C A^k x_0`` the block Hankel matrix ``H0`` (column j stacks
``y_j ... y_{j+r-1}``) factors as ``O X`` and its one-sample shift ``H1`` as ``O A X``.  With
the SVD ``H0 = U S V^T`` truncated to the order ``n``, the balanced realisation is::

    A = S_n^-1/2 U_n^T H1 V_n S_n^-1/2,     C = (first block row of U_n S_n^1/2)

whose eigenvalues ``mu`` give ``lambda = ln(mu)/dt`` and ``C psi`` the mode shapes.

Offset (the NEW static equilibrium of a step-bump response): it is included in the fit, not
estimated from the end of the record.  The rows of ``H0`` and of ``H1`` are each centred over
the columns (``offset=True``, default), which removes a constant exactly while the shift
relation ``H1 P = O A (X P)`` still holds; an estimated final value would be biased whenever
the slowest mode has not died out.  ``offset=False`` realises the raw response, where a
constant appears as a real pole at lambda ~ 0.

Velocity channels, when given, are extra outputs (rows of ``C``); shapes are reported for the
displacement channels.  ``rows=r`` sets the number of block rows (default: about
``ROWS_TARGET`` rows r*q, at most a third of the record).
"""

from __future__ import annotations

import numpy as np

from ._subspace import Subspace

ROWS_TARGET = 600  # more block rows than the SVM's default: better noise averaging


def realize(sub: Subspace, n: int):
    """Discrete poles ``mu`` (n,) and shapes (m, n) in channel units for order ``n``."""
    s = np.sqrt(sub.S[:n])
    A = sub.G[:n, :n] / s[:, None] / s[None, :]
    q, m = sub.prep.q, sub.prep.m
    C = sub.U[:q, :n] * s[None, :]
    mu, psi = np.linalg.eig(A)
    shapes = (C[:m] @ psi) * sub.prep.scale[:m, None]
    return mu, shapes
