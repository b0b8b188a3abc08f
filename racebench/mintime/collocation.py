"""Coefficients of direct orthogonal collocation with Legendre points (per unit interval).

On an interval s ∈ [s_k, s_k + h] the state is the Lagrange polynomial through τ_0 = 0 and
the d Legendre roots τ_1..τ_d (τ = (s − s_k)/h). ``C[r, j]`` is dL_r/dτ at τ_j (collocation
equations), ``D[r]`` = L_r(1) (continuity), ``B[r]`` = ∫₀¹ L_r dτ (quadrature).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import casadi as ca
import numpy as np


@dataclass(frozen=True)
class Collocation:
    tau: np.ndarray  # (d+1,), tau[0] = 0
    C: np.ndarray    # (d+1, d+1)
    D: np.ndarray    # (d+1,)
    B: np.ndarray    # (d+1,)

    @property
    def degree(self) -> int:
        return len(self.tau) - 1

    def basis(self, tau_eval) -> np.ndarray:
        """Lagrange basis L_r(τ) at the points ``tau_eval``, shape (len(tau_eval), d+1)."""
        t = np.asarray(tau_eval, float)[:, None]
        out = np.ones((t.shape[0], len(self.tau)))
        for r, tr in enumerate(self.tau):
            for q, tq in enumerate(self.tau):
                if q != r:
                    out[:, r] *= (t[:, 0] - tq) / (tr - tq)
        return out


@lru_cache(maxsize=8)
def legendre(degree: int = 3) -> Collocation:
    tau = np.append(0.0, ca.collocation_points(degree, "legendre"))
    n = degree + 1
    C, D, B = np.zeros((n, n)), np.zeros(n), np.zeros(n)
    for r in range(n):
        p = np.poly1d([1.0])
        for q in range(n):
            if q != r:
                p *= np.poly1d([1.0, -tau[q]]) / (tau[r] - tau[q])
        D[r] = p(1.0)
        dp = np.polyder(p)
        C[r, :] = [dp(t) for t in tau]
        B[r] = np.polyint(p)(1.0)
    return Collocation(tau=tau, C=C, D=D, B=B)
