"""Chebyshev polynomials of the first kind, the paper's basis (Eqs. 6-11). Pure numpy, no JSBSim.

A separable basis on m inputs of order N: phi = [1, T1(t1)..TN(t1), ..., T1(tm)..TN(tm)], 1 + m N
terms, each input mapped from its declared interval [a, b] to t in [-1, 1] by Eq. 9 and clamped.
"""
from __future__ import annotations

import numpy as np


def to_unit_interval(x, a, b):
    """Eq. 9: t = 2 (x - a)/(b - a) - 1, clamped to [-1, 1] (inputs outside [a, b] saturate)."""
    t = 2.0 * (np.asarray(x, float) - a) / (b - a) - 1.0
    return np.clip(t, -1.0, 1.0)


def from_unit_interval(t, a, b):
    """Eq. 9 inverted (Eq. 11): x = (b - a)/2 t + (a + b)/2."""
    return (b - a) / 2.0 * np.asarray(t, float) + (a + b) / 2.0


def chebyshev_t(t, order, out=None):
    """T0..T_order at t by the recurrence of Eq. 6: T0 = 1, T1 = t, Tn = 2 t T(n-1) - T(n-2)."""
    if out is None:
        out = np.empty(order + 1)
    out[0] = 1.0
    if order >= 1:
        out[1] = t
    for n in range(2, order + 1):
        out[n] = 2.0 * t * out[n - 1] - out[n - 2]
    return out


def nodes(n):
    """Eq. 10: t_k = cos((2n + 1 - 2k) pi / (2n + 2)), k = 0..n: the zeros of T(n+1)."""
    k = np.arange(n + 1)
    return np.cos((2 * n + 1 - 2 * k) * np.pi / (2 * n + 2))


class SeparableBasis:
    """phi(x) of Eq. 12 for several inputs, evaluated in place into a preallocated vector."""

    def __init__(self, intervals, order):
        if order < 1:
            raise ValueError(f"order = {order}: must be at least 1")
        self.intervals = [(float(a), float(b)) for a, b in intervals]
        for a, b in self.intervals:
            if not b > a:
                raise ValueError(f"interval [{a}, {b}]: upper bound must exceed lower bound")
        self.order = int(order)
        self.size = 1 + len(self.intervals) * self.order
        self.phi = np.zeros(self.size)
        self._t = np.zeros(self.order + 1)

    def __call__(self, x):
        phi, tbuf, n = self.phi, self._t, self.order
        phi[0] = 1.0
        for i, (a, b) in enumerate(self.intervals):
            t = 2.0 * (x[i] - a) / (b - a) - 1.0
            t = -1.0 if t < -1.0 else 1.0 if t > 1.0 else t
            chebyshev_t(t, n, tbuf)
            phi[1 + i * n: 1 + (i + 1) * n] = tbuf[1:]
        return phi
