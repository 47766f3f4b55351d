"""The paper's element: an adaptive Chebyshev function approximator (ACRC), Eqs. 12 and 21.

u_ad = -Theta^T phi(x) (Eq. 12 in control space: the approximation of f_U mapped through -b+),
phi the separable Chebyshev basis of :mod:`acrc_jsb.control.chebyshev`, one column of Theta per
channel. The law, with our signs (derived in :mod:`acrc_jsb.control.retrofit`; the paper's minus
sign is positive feedback for these definitions):

    Theta_dot = Gamma [ phi s^T - (sigma + kappa |s|) Theta ]                          (Eq. 21)

on the active channels, with the dead-zone and the projection of :mod:`acrc_jsb.control.robust`.
Gamma is diagonal: the paper's gamma_Vt on the Vt polynomials, gamma_q on the q polynomials, their
mean on the constant term. Because s is in control units and phi in [-1, 1], gamma = 3 means a
1 deg matched elevator error moves a parameter by 0.1 /s.
"""
from __future__ import annotations

import numpy as np

from ..errors import field_error
from ..schema import ListOf, Number
from . import robust
from .chebyshev import basis
from .element import KIND_ACRC, MAX_INPUTS, AdaptiveElement
from .jit import arg, njit, records

MAX_ORDER = 16                      # capacity of the compiled memory; the paper: order 5
MAX_BASIS = 1 + MAX_INPUTS * MAX_ORDER
F8 = np.float64
CHEBYSHEV = np.dtype([
    ("n_inputs", F8), ("order", F8), ("n_basis", F8), ("lo", F8, (MAX_INPUTS,)), ("hi", F8, (MAX_INPUTS,)),
    ("gamma", F8, (MAX_BASIS,)), ("theta", F8, (MAX_BASIS, 2)), ("phi", F8, (MAX_BASIS,)),
    ("tbuf", F8, (MAX_ORDER + 1,)), ("sigma", F8), ("kappa", F8), ("projection_max_norm", F8), ("deadzone", F8),
    ("norm2", F8)])


@njit
def acrc_evaluate(el_rec, x, u):
    """u = -Theta^T phi(x), Eqs. 6, 9 and 12; phi kept for the update."""
    el = el_rec[0]
    nb = int(el.n_basis)
    basis(x, el.lo, el.hi, int(el.n_inputs), int(el.order), el.phi, el.tbuf)
    for j in range(2):
        acc = 0.0
        for k in range(nb):
            acc += el.phi[k] * el.theta[k, j]
        u[j] = -acc


@njit
def acrc_update(el_rec, s, active, dt):
    """Theta += dt Gamma (phi s^T - (sigma + kappa |s|) Theta) on the active channels (Eq. 21), with
    the dead-zone and the projection; phi from the last evaluation. Returns |Theta|^2."""
    el = el_rec[0]
    nb = int(el.n_basis)
    s0, s1, ns = robust.gated_error(s, active, el.deadzone)
    leak = el.sigma + el.kappa * ns
    theta, phi, gamma = el.theta, el.phi, el.gamma
    norm2 = 0.0
    for k in range(nb):
        g = dt * gamma[k]
        theta[k, 0] += g * (phi[k] * s0 - leak * theta[k, 0])
        theta[k, 1] += g * (phi[k] * s1 - leak * theta[k, 1])
        norm2 += theta[k, 0] * theta[k, 0] + theta[k, 1] * theta[k, 1]
    f = robust.projection_factor(norm2, el.projection_max_norm)
    if f != 1.0:
        robust.scale(theta, nb, 2, f)
        norm2 = el.projection_max_norm * el.projection_max_norm
    el.norm2 = norm2
    return norm2


class ChebyshevElement(AdaptiveElement):
    """ACRC: the separable Chebyshev approximator of the paper (``[controllers.acrc]``)."""

    SETTINGS = {
        "order": Number(5, lo=1, hi=MAX_ORDER, integer=True, unit="1",
                        doc=f"order of the Chebyshev polynomials (the paper: 5; at most {MAX_ORDER}, the "
                            "compiled step's capacity)"),
        "gamma": ListOf(default=[3.0, 3.0], item=Number(lo=0.0, hi=1e4), min_len=1, max_len=MAX_INPUTS,
                        unit="1/s per control unit", doc="learning rate on each input's polynomials (the paper: "
                                                         "gamma_Vt = gamma_q = 3.0); their mean on the constant"),
        **robust.SETTINGS,
    }
    LEARNING_RATES = ("gamma",)
    KIND = KIND_ACRC
    description = "adaptive Chebyshev retrofit (the paper's element)"

    @classmethod
    def check_settings(cls, source, prefix, settings, retrofit):
        if len(settings["gamma"]) != len(retrofit["inputs"]):
            raise field_error(source, prefix + "gamma", settings["gamma"], f"one adaptive gain per input (inputs = "
                              f"{list(retrofit['inputs'])}); give gamma with inputs")

    def __init__(self, settings, retrofit):
        super().__init__(settings, retrofit)
        intervals = retrofit["intervals"]
        n_in, order = len(intervals), int(settings["order"])
        self.record = records(CHEBYSHEV)
        r = self.record[0]
        r.n_inputs, r.order, r.n_basis = n_in, order, 1 + n_in * order
        r.lo[:n_in] = [iv[0] for iv in intervals]
        r.hi[:n_in] = [iv[1] for iv in intervals]
        g = settings["gamma"]
        r.gamma[0] = float(np.mean(g))
        for i, gi in enumerate(g):
            r.gamma[1 + i * order: 1 + (i + 1) * order] = gi
        for name in robust.SETTINGS:
            setattr(r, name, float(settings[name]))

    @property
    def n_params(self):
        return 2 * int(self.record[0].n_basis)

    @property
    def theta(self):
        """The parameters, one column per channel (a view: writes go to the element)."""
        return self.record[0].theta[: int(self.record[0].n_basis)]

    def evaluate(self, x):
        acrc_evaluate(arg(self.record), np.asarray(x, float), self.u)
        return self.u

    def update(self, s, dt, active):
        acrc_update(arg(self.record), np.asarray(s, float), np.asarray(active, float), float(dt))

    def param_norm(self):
        with np.errstate(over="ignore", invalid="ignore"):    # inf after a divergence, said by its status
            return float(np.sqrt(np.sum(self.theta ** 2)))
