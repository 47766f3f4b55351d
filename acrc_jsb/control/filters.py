"""Discrete-time filters and models, discretized exactly for a zero-order-hold input.

W(s) = lambda/(s + lambda) (the paper's Eqs. 15-16) becomes y[k+1] = a y[k] + (1 - a) u[k] with
a = exp(-lambda dt): exact for an input held constant over each step, so the step response matches
1 - exp(-lambda t) at every sample (a forward-Euler guess, a = 1 - lambda dt, would not, and goes
unstable for lambda dt > 2). Linear models x_dot = A x + B u are discretized the same way, by
the zero-order hold: the matrix exponential of [[A, B], [0, 0]] dt, as scipy.signal.cont2discrete's
"zoh" computes it (scipy.signal is not imported: it reads scipy.stats, 1.3 s of every start,
in every Dask worker too).
"""
from __future__ import annotations

import numpy as np
from scipy.linalg import expm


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
    A, B = np.asarray(A, dtype=float), np.asarray(B, dtype=float)
    n, m = B.shape
    em = np.vstack((np.hstack((A, B)), np.zeros((m, n + m))))
    ms = expm(dt_s * em)[:n, :]
    return ms[:, :n], ms[:, n:]
