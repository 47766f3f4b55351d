"""The robust modifications of an adaptive law, shared by the elements (Ioannou and Sun, *Robust
Adaptive Control*; Lavretsky and Wise, *Robust and Adaptive Control*).

* dead-zone: no adaptation while the matched error's norm is below ``deadzone``;
* sigma-modification (``- sigma Gamma Theta``) and e-modification (``- kappa |s| Gamma Theta``):
  a leakage rate ``sigma + kappa |s|`` that pulls the parameters towards zero;
* projection: the parameters are scaled back onto the ball ``|Theta| <= projection_max_norm``.
"""
from __future__ import annotations

import math

from ..schema import Number
from .jit import njit

SETTINGS = {
    "sigma": Number(0.0, lo=0.0, hi=100.0, unit="1", doc="sigma-modification, leakage - sigma Gamma Theta (the built-in "
                    "laws refuse a leakage step dt gamma sigma of 1 or more: each step would flip the parameters' sign)"),
    "kappa": Number(0.0, lo=0.0, hi=100.0, unit="1", doc="e-modification, leakage - kappa |s| Gamma Theta"),
    "projection_max_norm": Number(0.0, lo=0.0, hi=1000.0, unit="1",
                                  doc="projection of the parameters onto the ball |Theta| <= this (0: off)"),
    "deadzone": Number(0.0, lo=0.0, hi=10.0, unit="control units",
                       doc="no adaptation while the matched error's norm is below this (0: off)"),
}


@njit
def gated_error(s, active, deadzone):
    """The matched error on the channels that may adapt, and its norm; zero inside the dead-zone."""
    s0 = s[0] * active[0]
    s1 = s[1] * active[1]
    ns = math.sqrt(s0 * s0 + s1 * s1)
    if ns < deadzone:
        return 0.0, 0.0, 0.0
    return s0, s1, ns


@njit
def projection_factor(norm2, bound):
    """The factor that scales parameters of squared norm ``norm2`` back onto ``|Theta| <= bound``."""
    if bound > 0.0 and norm2 > bound * bound:
        return bound / math.sqrt(norm2)
    return 1.0


@njit
def scale(a, rows, cols, f):
    """a[:rows, :cols] *= f: the projection's scaling of one parameter matrix."""
    for i in range(rows):
        for j in range(cols):
            a[i, j] *= f
