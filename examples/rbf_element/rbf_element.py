"""A Gaussian radial-basis-function element: an adaptive element brought from outside acrc-jsb.

Written only against the public interface (:class:`acrc_jsb.control.element.AdaptiveElement` and
:mod:`acrc_jsb.schema`); see ``README.md`` beside this file for how to fly it.

Each input x_i (SI, in the order of the retrofit's ``inputs``) is mapped from its interval
[lo_i, hi_i] to t_i in [-1, 1] and clamped. ``centers`` Gaussians per input, evenly spaced over
[-1, 1], make a grid of centres c_k; with their width w (``width`` times the centres' spacing):

    phi = [1, exp(-|t - c_1|^2 / (2 w^2)), ..., exp(-|t - c_N|^2 / (2 w^2))]
    u   = -Theta^T phi                              (one column of Theta per channel)
    Theta_dot = gamma (phi s^T - leak Theta)        (on the active channels only)

the sign convention of the built-in Chebyshev element (``acrc_jsb/control/acrc.py``): with
u = -Theta^T phi, adapting with +phi s^T makes the matched error s decay.
"""
from __future__ import annotations

import itertools

import numpy as np

from acrc_jsb.control.element import AdaptiveElement
from acrc_jsb.schema import Number


class RBFElement(AdaptiveElement):
    """A grid of Gaussians over the element's mapped inputs, plus a constant term."""

    SETTINGS = {
        "centers": Number(5, lo=2, hi=7, integer=True, unit="1",
                          doc="Gaussians per input, evenly spaced over its interval (the grid has centers^inputs)"),
        "width": Number(1.0, lo=0.0, above=True, hi=10.0, unit="1",
                        doc="the Gaussians' standard deviation, in spacings of the centres"),
        "gamma": Number(3.0, lo=0.0, hi=1e4, unit="1/s per control unit", doc="learning rate"),
        "leak": Number(0.0, lo=0.0, hi=100.0, unit="1",
                       doc="sigma-modification: the leakage -gamma leak Theta (0: none)"),
    }
    LEARNING_RATES = ("gamma",)
    description = "Gaussian radial-basis-function network (examples/rbf_element)"

    def __init__(self, settings, retrofit):
        super().__init__(settings, retrofit)
        intervals = np.asarray(retrofit["intervals"], float)
        self.lo, self.hi = intervals[:, 0], intervals[:, 1]
        n = int(settings["centers"])
        axis = np.linspace(-1.0, 1.0, n)
        self.centers = np.array(list(itertools.product(axis, repeat=len(intervals))))
        self.width = float(settings["width"]) * (axis[1] - axis[0])
        self.gamma = float(settings["gamma"])
        self.leak = float(settings["leak"])
        self.theta = np.zeros((1 + len(self.centers), 2))
        self.phi = np.zeros(1 + len(self.centers))

    @property
    def n_params(self):
        return self.theta.size

    def basis(self, x):
        """phi(x): the constant term, then each Gaussian at the mapped, clamped inputs."""
        t = np.clip(2.0 * (np.asarray(x, float) - self.lo) / (self.hi - self.lo) - 1.0, -1.0, 1.0)
        d2 = np.sum((self.centers - t) ** 2, axis=1)
        self.phi[0] = 1.0
        self.phi[1:] = np.exp(-0.5 * d2 / self.width ** 2)
        return self.phi

    def evaluate(self, x):
        self.u[:] = -(self.theta.T @ self.basis(x))
        return self.u

    def update(self, s, dt, active):
        on = np.asarray(active, float) > 0.0
        rate = np.outer(self.phi, np.asarray(s, float)) - self.leak * self.theta
        self.theta[:, on] += dt * self.gamma * rate[:, on]

    def param_norm(self):
        return float(np.linalg.norm(self.theta))
