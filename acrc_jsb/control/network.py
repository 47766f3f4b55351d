"""The comparator: a single-hidden-layer neural network (the paper's Fig. 2; Kim 2003 after Calise
et al. 2002), on the same inputs and the same matched error as the Chebyshev element.

x_bar = [b_v; t] (bias, inputs mapped to [-1, 1] as for the Chebyshev basis), z = V^T x_bar,
sigma_bar = [b_w; sigma(z)] with sigma_i(z) = 1/(1 + exp(-a_i z)), u_ad = -W^T sigma_bar. Weight
laws with e-modification (``shared/notes/adaptive.md``), signs derived as for the Chebyshev
element (u_ad = -W^T sigma_bar):

    W_dot = Gamma_W [ (sigma_bar - sigma_bar' V^T x_bar) s^T - (kappa |s| + sigma) W ]
    V_dot = Gamma_V [ x_bar s^T W^T sigma_bar' - (kappa |s| + sigma) V ]

with sigma_bar' = [0; diag(sigma_i'(z_i))], the dead-zone and the projection of
:mod:`acrc_jsb.control.robust` (over W and V together).
"""
from __future__ import annotations

import math

import numpy as np

from ..errors import field_error
from ..schema import Number
from . import robust
from .element import KIND_NN, MAX_INPUTS, AdaptiveElement
from .jit import arg, njit, records

MAX_HIDDEN = 64                     # capacity of the compiled memory; usual sizes 5-10
F8 = np.float64
NETWORK = np.dtype([
    ("n_inputs", F8), ("n_hidden", F8), ("lo", F8, (MAX_INPUTS,)), ("hi", F8, (MAX_INPUTS,)),
    ("a", F8, (MAX_HIDDEN,)), ("V", F8, (MAX_INPUTS + 1, MAX_HIDDEN)), ("W", F8, (MAX_HIDDEN + 1, 2)),
    ("xbar", F8, (MAX_INPUTS + 1,)), ("sbar", F8, (MAX_HIDDEN + 1,)), ("dsig", F8, (MAX_HIDDEN,)),
    ("z", F8, (MAX_HIDDEN,)), ("gamma_w", F8), ("gamma_v", F8), ("kappa", F8), ("sigma", F8),
    ("projection_max_norm", F8), ("deadzone", F8), ("norm2", F8)])


@njit
def nn_evaluate(el_rec, x, u):
    """u = -W^T sigma_bar(V^T x_bar); x_bar, z, sigma_bar and sigma' kept for the update."""
    el = el_rec[0]
    n1, n2 = int(el.n_inputs), int(el.n_hidden)
    xbar, sbar, V, W = el.xbar, el.sbar, el.V, el.W
    xbar[0] = 1.0
    for i in range(n1):
        t = 2.0 * (x[i] - el.lo[i]) / (el.hi[i] - el.lo[i]) - 1.0
        if t < -1.0:
            t = -1.0
        elif t > 1.0:
            t = 1.0
        xbar[1 + i] = t
    sbar[0] = 1.0
    for h in range(n2):
        acc = 0.0
        for i in range(n1 + 1):
            acc += xbar[i] * V[i, h]
        el.z[h] = acc
        sg = 1.0 / (1.0 + math.exp(-el.a[h] * acc))
        sbar[1 + h] = sg
        el.dsig[h] = el.a[h] * sg * (1.0 - sg)
    for j in range(2):
        acc = 0.0
        for h in range(n2 + 1):
            acc += sbar[h] * W[h, j]
        u[j] = -acc


@njit
def nn_update(el_rec, s, active, dt):
    """The weight laws of the module docstring on the active channels. Returns |W|^2 + |V|^2."""
    el = el_rec[0]
    n1, n2 = int(el.n_inputs), int(el.n_hidden)
    xbar, sbar, dsig, z, V, W = el.xbar, el.sbar, el.dsig, el.z, el.V, el.W
    s0, s1, ns = robust.gated_error(s, active, el.deadzone)
    leak = el.kappa * ns + el.sigma
    gw, gv = el.gamma_w, el.gamma_v
    # V first, with W before its own update
    for h in range(n2):
        ws = (W[1 + h, 0] * s0 + W[1 + h, 1] * s1) * dsig[h]
        for i in range(n1 + 1):
            V[i, h] += dt * gv * (xbar[i] * ws - leak * V[i, h])
    # W: (sigma_bar - sigma_bar' V^T x_bar) s^T, z from before the V step
    for h in range(n2 + 1):
        lin = 0.0 if h == 0 else dsig[h - 1] * z[h - 1]
        c = sbar[h] - lin
        W[h, 0] += dt * gw * (c * s0 - leak * W[h, 0])
        W[h, 1] += dt * gw * (c * s1 - leak * W[h, 1])
    norm2 = 0.0
    for h in range(n2 + 1):
        norm2 += W[h, 0] * W[h, 0] + W[h, 1] * W[h, 1]
    for i in range(n1 + 1):
        for h in range(n2):
            norm2 += V[i, h] * V[i, h]
    f = robust.projection_factor(norm2, el.projection_max_norm)
    if f != 1.0:
        robust.scale(W, n2 + 1, 2, f)
        robust.scale(V, n1 + 1, n2, f)
        norm2 = el.projection_max_norm * el.projection_max_norm
    el.norm2 = norm2
    return norm2


class NetworkElement(AdaptiveElement):
    """The single-hidden-layer network comparator (``[controllers.nn]``)."""

    SETTINGS = {
        "hidden": Number(5, lo=1, hi=MAX_HIDDEN, integer=True, unit="1",
                         doc=f"hidden neurons (at most {MAX_HIDDEN}, the compiled step's capacity)"),
        "gamma_w": Number(3.0, lo=0.0, hi=1e4, unit="1/s per control unit", doc="learning rate of the output layer W"),
        "gamma_v": Number(3.0, lo=0.0, hi=1e4, unit="1/s per control unit", doc="learning rate of the hidden layer V"),
        **robust.SETTINGS,
        "kappa": Number(0.1, lo=0.0, hi=100.0, unit="1", doc="e-modification, part of the published law"),
        "seed": Number(1, lo=0, hi=2**31 - 1, integer=True, doc="seed of V's random start"),
        "activation_min": Number(0.5, lo=0.0, above=True, hi=100.0, doc="smallest activation potential a_i"),
        "activation_max": Number(2.5, lo=0.0, above=True, hi=100.0, doc="largest activation potential a_i"),
        "v_init_std": Number(0.1, lo=0.0, hi=10.0, doc="standard deviation of V's random start"),
    }
    LEARNING_RATES = ("gamma_w", "gamma_v")
    ACTS_ONLY_IF = {
        "seed": (lambda s: s["v_init_std"] > 0, "V starts at zero (v_init_std = 0), so nothing is random"),
        "activation_max": (lambda s: s["hidden"] > 1, "one hidden neuron takes activation_min"),
    }
    KIND = KIND_NN
    description = "single-hidden-layer neural network (the paper's comparator)"

    @classmethod
    def check_settings(cls, source, prefix, settings, retrofit):
        if settings["gamma_w"] == 0:
            raise field_error(source, prefix + "gamma_w", settings["gamma_w"], "W starts at zero and would stay "
                              "there, so the network's output would be zero whatever gamma_v does; give a rate above 0")
        if settings["gamma_v"] == 0 and settings["v_init_std"] == 0:
            raise field_error(source, prefix + "gamma_v", settings["gamma_v"], "with v_init_std = 0 too, V starts at "
                              "zero and stays there: the hidden layer never sees the inputs, so the inputs, their "
                              "intervals, the input filter and the activations change nothing; give gamma_v or "
                              "v_init_std above 0")
        if settings["activation_max"] < settings["activation_min"]:
            raise field_error(source, prefix + "activation_max", settings["activation_max"],
                              "must not be below activation_min")

    def __init__(self, settings, retrofit):
        super().__init__(settings, retrofit)
        intervals = retrofit["intervals"]
        n1, n2 = len(intervals), int(settings["hidden"])
        self.record = records(NETWORK)
        r = self.record[0]
        r.n_inputs, r.n_hidden = n1, n2
        r.lo[:n1] = [iv[0] for iv in intervals]
        r.hi[:n1] = [iv[1] for iv in intervals]
        r.a[:n2] = np.linspace(settings["activation_min"], settings["activation_max"], n2)
        rng = np.random.default_rng(int(settings["seed"]))
        r.V[: n1 + 1, :n2] = rng.normal(0.0, settings["v_init_std"], size=(n1 + 1, n2))
        for name in ("gamma_w", "gamma_v", *robust.SETTINGS):
            setattr(r, name, float(settings[name]))

    def _sizes(self):
        r = self.record[0]
        return int(r.n_inputs), int(r.n_hidden)

    @property
    def n_params(self):
        n1, n2 = self._sizes()
        return (n1 + 1) * n2 + (n2 + 1) * 2

    @property
    def V(self):
        n1, n2 = self._sizes()
        return self.record[0].V[: n1 + 1, :n2]

    @property
    def W(self):
        return self.record[0].W[: self._sizes()[1] + 1]

    @property
    def xbar(self):
        return self.record[0].xbar[: self._sizes()[0] + 1]

    @property
    def dsig(self):
        return self.record[0].dsig[: self._sizes()[1]]

    def evaluate(self, x):
        nn_evaluate(arg(self.record), np.asarray(x, float), self.u)
        return self.u

    def forward(self, x):
        """W^T sigma_bar(V^T x_bar), the network's output before the sign of u_ad."""
        return -self.evaluate(x)

    def update(self, s, dt, active):
        nn_update(arg(self.record), np.asarray(s, float), np.asarray(active, float), float(dt))

    def param_norm(self):
        with np.errstate(over="ignore", invalid="ignore"):    # inf after a divergence, said by its status
            return float(np.sqrt(np.sum(self.W ** 2) + np.sum(self.V ** 2)))
