"""Chebyshev polynomials of the first kind, the paper's basis (Eqs. 6-11). No JSBSim.

A separable basis on m inputs of order N: phi = [1, T1(t1)..TN(t1), ..., T1(tm)..TN(tm)], 1 + m N
terms, each input mapped from its declared interval [a, b] to t in [-1, 1] by Eq. 9 and clamped.
:func:`basis` is the one implementation the element and the compiled step use.
"""
from __future__ import annotations

import numpy as np

from .jit import njit


def to_unit_interval(x, a, b):
    """Eq. 9: t = 2 (x - a)/(b - a) - 1, clamped to [-1, 1] (inputs outside [a, b] saturate)."""
    t = 2.0 * (np.asarray(x, float) - a) / (b - a) - 1.0
    return np.clip(t, -1.0, 1.0)


def from_unit_interval(t, a, b):
    """Eq. 9 inverted (Eq. 11): x = (b - a)/2 t + (a + b)/2."""
    return (b - a) / 2.0 * np.asarray(t, float) + (a + b) / 2.0


@njit
def recurrence(t, order, out):
    """T0..T_order at t into ``out`` by the recurrence of Eq. 6: T0 = 1, T1 = t, Tn = 2 t T(n-1) - T(n-2)."""
    out[0] = 1.0
    if order >= 1:
        out[1] = t
    for n in range(2, order + 1):
        out[n] = 2.0 * t * out[n - 1] - out[n - 2]


def chebyshev_t(t, order, out=None):
    """T0..T_order at t (Eq. 6), as a new array unless ``out`` is given."""
    if out is None:
        out = np.empty(order + 1)
    recurrence(float(t), int(order), out)
    return out


@njit
def basis(x, lo, hi, n_inputs, order, phi, tbuf):
    """phi(x) of Eq. 12 into ``phi``: 1, then T1..T_order of each input mapped by Eq. 9 and clamped.

    ``x``, ``lo``, ``hi``: the inputs and their intervals (first ``n_inputs`` used); ``tbuf``: at
    least ``order + 1`` scratch values. Fills ``phi[0 : 1 + n_inputs order]``.
    """
    phi[0] = 1.0
    for i in range(n_inputs):
        t = 2.0 * (x[i] - lo[i]) / (hi[i] - lo[i]) - 1.0
        if t < -1.0:
            t = -1.0
        elif t > 1.0:
            t = 1.0
        recurrence(t, order, tbuf)
        for n in range(1, order + 1):
            phi[i * order + n] = tbuf[n]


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
        self._lo = np.array([a for a, _ in self.intervals])
        self._hi = np.array([b for _, b in self.intervals])

    def __call__(self, x):
        basis(np.asarray(x, float), self._lo, self._hi, len(self.intervals), self.order, self.phi, self._t)
        return self.phi
