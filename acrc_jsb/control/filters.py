"""Discrete-time filters and models, discretized exactly for a zero-order-hold input.

W(s) = lambda/(s + lambda) (the paper's Eqs. 15-16) becomes y[k+1] = a y[k] + (1 - a) u[k] with
a = exp(-lambda dt): exact for an input held constant over each step, so the step response matches
1 - exp(-lambda t) at every sample (a forward-Euler guess, a = 1 - lambda dt, would not, and goes
unstable for lambda dt > 2). Linear models x_dot = A x + B u are discretized the same way, by
scipy's zero-order hold (the matrix exponential of [[A, B], [0, 0]] dt).
"""
from __future__ import annotations

import numpy as np
from scipy.signal import cont2discrete


class FirstOrderLag:
    """lambda/(s + lambda) applied to a vector signal, exact ZOH discretization."""

    def __init__(self, lam_radps, dt_s, size):
        if lam_radps <= 0:
            raise ValueError(f"lambda = {lam_radps}: must be positive")
        self.a = float(np.exp(-lam_radps * dt_s))
        self.y = np.zeros(size)

    def reset(self, y0=0.0):
        self.y[:] = y0

    def step(self, u):
        """Advance one step with input u held; return the output at the new step."""
        y = self.y
        y *= self.a
        y += (1.0 - self.a) * u
        return y


def zoh(A, B, dt_s):
    """(Ad, Bd) of x[k+1] = Ad x[k] + Bd u[k] for x_dot = A x + B u, u held over dt."""
    n, m = B.shape
    Ad, Bd, *_ = cont2discrete((A, B, np.zeros((0, n)), np.zeros((0, m))), dt_s, method="zoh")
    return Ad, Bd
