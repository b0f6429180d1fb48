"""The network's right-hand side in solver (scaled) coordinates, cheap enough to be called from
an Exudyn user function at every Newton residual.

:meth:`FluidNetwork.rhs <his_exudyn.hydraulics.network.FluidNetwork.rhs>` is written for
clarity: a dozen small numpy operations on 16-element vectors, each paying about 1 us of call
overhead, 20-40 us per call.  Inside the time integrator it is called some 3000 times per
simulated second, so here the same equations are folded into precomputed matrices (~2 us):

    xi = (x - x0) / scale,      dxi/dt = c(p) * (W xi + n0 + Bz zdot)

where ``W = diag(1/(C_m scale)) L diag(scale)`` holds every linear term (valves, pipe inertance
and friction, node compliances at the mean pressure ``C_m``), ``Bz`` the piston sources and
``c(p) = C_m / C(p)`` corrects the nodes whose compliance changes with pressure (polytropic
accumulators); that factor is 1 everywhere else.  The folding is exact for linear valves,
constant bulk modulus and chambers without volume coupling (the paper's model and the
defaults); any other network falls back to ``FluidNetwork.rhs`` (``folded`` is then False).
:meth:`ScaledNetworkRHS.jacobian` gives the exact derivatives in the same coordinates (for the
solver's Newton matrix).
"""

from __future__ import annotations

import numpy as np

from .network import FluidNetwork


class ScaledNetworkRHS:
    """``dxi/dt`` [1/s in scaled units] of ``net`` for scaled states ``xi``, strut compressions
    ``z`` [m] and rates ``zdot`` [m/s].

    x0: state the scaling is about (default the equilibrium state, SI); scale: SI units per
    scaled unit (default ``net.scale``: MPa for pressures, l/s for flows).
    """

    def __init__(self, net: FluidNetwork, x0: np.ndarray | None = None,
                 scale: np.ndarray | None = None):
        self.net = net
        self.x0 = np.asarray(net.equilibrium_state() if x0 is None else x0, float).copy()
        self.scale = np.asarray(net.scale if scale is None else scale, float).copy()
        self.n_states, self.n_struts = net.n_states, len(net.struts)
        self.folded = bool(net.valves_linear and not net.any_coupled
                           and net.fluid.bulk_modulus_slope == 0.0)
        nn, nf = net.n_nodes, net.n_states
        if self.folded:
            # linear part of the numerators: node rows sum the branch flows, element rows the
            # pressure drop minus friction (FluidNetwork.rhs before the division by C or I)
            L = np.zeros((nf, nf))
            L[:nn, :nn] = -(net.EvT / net.vR) @ net.Ev
            L[:nn, nn:] = -net.EeT
            L[nn:, :nn] = net.Ee
            L[nn:, nn:] = np.diag(-net.eR)
            Cm = net.compliance(self.x0[:nn], np.zeros(self.n_struts))
            D = 1.0 / (np.r_[Cm, net.eI] * self.scale)
            W = D[:, None] * L * self.scale[None, :]
            Bz = np.zeros((nf, self.n_struts))
            Bz[:nn] = D[:nn, None] * net.G
            # one matrix for [xi, zdot]: a single dot product per call
            self._WB = np.hstack([W, Bz])
            self._n0 = D * (L @ self.x0)
            self._has_n0 = bool(np.any(self._n0 != 0.0))
            # pressure-dependent compliances: polytropic accumulators only
            self._acc = []
            for k, i in enumerate(net.acc_idx):
                if net.acc_linear[k]:
                    continue
                oil = float(net.V0[i] / net.fluid.beta(self.x0[i]))
                self._acc.append((int(i), float(self.x0[i]), float(self.scale[i]), float(Cm[i]),
                                  oil, float(net.acc_Vm[k]), float(net.acc_n[k]),
                                  1.0 / float(net.acc_n[k]), 1e-3 * net.mean_pressure))
        self._acc_laws = self._accumulator_laws() if self.folded else ()
        #: ``function(xi, z, zdot)``: the same as calling the object, one call level less
        self.function = self._build()

    def __call__(self, xi, z, zdot) -> np.ndarray:
        """Scaled rates for scaled state ``xi`` (sequence), ``z`` and ``zdot`` (sequences)."""
        return self.function(xi, z, zdot)

    def _accumulator_laws(self):
        """Per polytropic accumulator: (state index, x0, scale, C_m, law) where ``law(p)`` gives
        the compliance C(p) and dC/dp, the law of FluidNetwork.compliance: oil + V(p)/(n p)
        with V(p) = V_m (p_m/p)^(1/n), the pressure clipped at the floor inside V."""
        pm = self.net.mean_pressure
        out = []
        for i, x0, s, Cm, oil, Vm, n, inv_n, floor in self._acc:
            a, e = Vm * pm ** inv_n / n, -(1.0 + inv_n)   # V/(n p) = a p^e above the floor
            K = Vm * (pm / floor) ** inv_n / n            # V/(n p) = K / p below it

            def law(p, oil=oil, a=a, e=e, K=K, floor=floor):
                if p > floor:
                    g = a * p ** e
                    return oil + g, e * g / p
                p = p or 1e-300
                return oil + K / p, -K / (p * p)

            out.append((i, x0, s, Cm, law))
        return tuple(out)

    def _build(self):
        """The per-call function, with every constant bound to a local name."""
        if not self.folded:
            net, x0, scale = self.net, self.x0, self.scale

            def general(xi, z, zdot):
                x = x0 + scale * np.asarray(xi, float)
                return net.rhs(x, np.asarray(z, float), np.asarray(zdot, float)) / scale

            return general
        dot, array = self._WB.dot, np.array
        n0 = self._n0 if self._has_n0 else None
        acc = self._acc_laws

        def folded(xi, z, zdot):
            r = dot(array([*xi, *zdot], float))
            if n0 is not None:
                r += n0
            for i, x0, s, Cm, law in acc:   # correct the compliance from C_m to C(p)
                r[i] *= Cm / law(x0 + s * xi[i])[0]
            return r

        return folded

    def jacobian(self, xi, z, zdot):
        """Exact derivatives of the scaled rates: (d/dxi, d/dz, d/dzdot) [scaled units]."""
        xi = np.asarray(xi, float)
        if not self.folded:
            s = self.scale
            Jf, Jz, Jzd = self.net.jacobian(self.x0 + s * xi, np.asarray(z, float),
                                            np.asarray(zdot, float))
            return Jf * (s[None, :] / s[:, None]), Jz / s[:, None], Jzd / s[:, None]
        nf = self.n_states
        W, Bz = self._WB[:, :nf], self._WB[:, nf:]
        c = np.ones(nf)
        dc = np.zeros(nf)
        for i, x0, s, Cm, law in self._acc_laws:
            C, dC = law(x0 + s * xi[i])
            c[i] = Cm / C
            dc[i] = -Cm * dC * s / (C * C)          # d c_i / d xi_i
        y = W @ xi + Bz @ np.asarray(zdot, float) + self._n0   # rates before the correction
        Jf = c[:, None] * W
        Jf[np.diag_indices(nf)] += y * dc
        return Jf, np.zeros_like(Bz), c[:, None] * Bz

    def strut_force_terms(self) -> list[tuple[float, list[tuple[int, float]]]]:
        """Per strut ``(F0, [(state index, coefficient), ...])``: the exact strut force on the
        body ``G^T (p - p_ambient)`` [N] written as ``F0 + sum(coefficient * xi[index])``."""
        net = self.net
        nn = net.n_nodes
        out = []
        for j in range(self.n_struts):
            g = net.G[:, j]
            idx = np.flatnonzero(g)
            F0 = float(g[idx] @ (self.x0[idx] - net.ambient_pressure))
            out.append((F0, [(int(i), float(g[i] * self.scale[i])) for i in idx if i < nn]))
        return out

    def strut_forces(self, xi) -> np.ndarray:
        """Strut forces [N] from scaled states (reference for :meth:`strut_force_terms`)."""
        return self.net.strut_forces(self.x0 + self.scale * np.asarray(xi, float))
