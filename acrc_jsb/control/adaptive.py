"""The retrofit: an adaptive element added to the baseline's elevator and throttle commands.

Two approximators share one error machinery (the paper's Fig. 1 and Fig. 2):

* :class:`ChebyshevApproximator`: f_hat = Theta^T phi(x), phi the separable Chebyshev basis of
  Eqs. 6-12 on (Vt, q);
* :class:`NetworkApproximator`: a single-hidden-layer sigmoid network (Kim 2003; Calise et al.
  2002) on the same inputs, with e-modification.

Error machinery (:class:`Retrofit`): the reference model of Eq. 13 (:mod:`acrc_jsb.reference_model`)
runs beside the plant from the plant's initial state; e = x_T - x_L (Eq. 14) is filtered by
W(s) = lambda/(s + lambda) (Eqs. 15-16, exact discretization); the filtered error is projected onto
the controls through the Lyapunov weighting of Eqs. 18-20, s = (b^T P b)^-1 b^T P e_f (the matched
part: the part of the error the controls can cancel), and the approximator adapts on s.

Sign, derived for these definitions (the paper's own signs are inconsistent, see the README): with
u_ad = -Theta^T phi and e_dot = A e + b (w*^T phi - Theta^T phi), the Lyapunov function
V = e^T P e + tr(Gamma^-1 Theta~ M^-1 Theta~^T), M = (b^T P b)^-1, gives V_dot = -e^T Q e when

    Theta_dot = + Gamma phi s^T                                     (Eq. 21, our signs)

so the update is positive in s; flown with the paper's minus sign it is positive feedback.
Gains keep a meaning because s is in control units (normalised elevator, 1 = 30 deg, and throttle)
and phi in [-1, 1]: gamma = 3 means a 1 deg matched elevator error moves a parameter by 0.1 /s.
Saturation: while a channel's total command is at its stop, that channel's parameters are frozen
(the error it shows then is not one the element can remove).
"""
from __future__ import annotations

import math

import numpy as np

from . import reference_model as RM
from .chebyshev import SeparableBasis
from ..errors import field_error, unknown_key
from .filters import FirstOrderLag

CHANNELS = ("elevator", "throttle")
DEFAULTS = {
    "inputs": ["Vt", "q"],
    "intervals": [[20.0, 45.0], [-0.6, 0.6]],    # Vt m/s (72-162 km/h), q rad/s (+-34 deg/s)
    "order": 5,
    "gamma": [3.0, 3.0],                          # the paper's gamma_Vt = gamma_q = 3.0
    "lambda": 10.0,                               # the paper's filter
    "channels": ["elevator"],
    "freeze_when_saturated": True,
    "k_obs": 0.1,
    # robust modifications (Ioannou and Sun; Lavretsky and Wise), all off by default:
    "sigma": 0.0,                 # sigma-modification: - sigma Gamma Theta
    "kappa": 0.0,                 # e-modification: - kappa |s| Gamma Theta
    "projection_max_norm": 0.0,   # projection onto |Theta| <= this (0: off)
    "deadzone": 0.0,              # no adaptation while |s| < this (control units; 0: off)
}
NN_DEFAULTS = {
    "inputs": ["Vt", "q"],
    "intervals": [[20.0, 45.0], [-0.6, 0.6]],
    "hidden": 5,
    "gamma_w": 3.0,
    "gamma_v": 3.0,
    "kappa": 0.1,
    "lambda": 10.0,
    "channels": ["elevator"],
    "freeze_when_saturated": True,
    "seed": 1,
    "activation_min": 0.5,
    "activation_max": 2.5,
    "v_init_std": 0.1,
    "k_obs": 0.1,
    "sigma": 0.0,
    "projection_max_norm": 0.0,
    "deadzone": 0.0,
}
INPUTS = {"Vt": "airspeed_mps", "q": "q_radps", "alpha": "alpha_rad", "theta": "theta_rad"}


def _check(source, prefix, settings, defaults):
    out = dict(defaults)
    for k, v in settings.items():
        if k not in defaults:
            raise unknown_key(source, prefix + k, v, defaults)
        d = defaults[k]
        if isinstance(d, bool):
            if not isinstance(v, bool):
                raise field_error(source, prefix + k, v, "must be true or false")
        elif isinstance(d, (int, float)):
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v < 0:
                raise field_error(source, prefix + k, v, "must be a finite number >= 0")
            if isinstance(d, int) and (int(v) != v or v < 1):
                raise field_error(source, prefix + k, v, "must be a whole number >= 1")
        elif isinstance(d, list) and not isinstance(v, list):
            raise field_error(source, prefix + k, v, "must be a list")
        out[k] = v
    for name in out["inputs"]:
        if name not in INPUTS:
            raise field_error(source, prefix + "inputs", name, f"allowed inputs: {', '.join(INPUTS)}")
    if len(out["intervals"]) != len(out["inputs"]) or any(
            not isinstance(iv, list) or len(iv) != 2 or not iv[1] > iv[0] for iv in out["intervals"]):
        raise field_error(source, prefix + "intervals", out["intervals"],
                          "one [low, high] pair per input, high > low")
    for c in out["channels"]:
        if c not in CHANNELS:
            raise field_error(source, prefix + "channels", c, f"allowed: {', '.join(CHANNELS)}")
    if "gamma" in out and (not isinstance(out["gamma"], list) or len(out["gamma"]) != len(out["inputs"])):
        raise field_error(source, prefix + "gamma", out["gamma"], "one adaptive gain per input")
    if out["lambda"] <= 0:
        raise field_error(source, prefix + "lambda", out["lambda"], "must be positive")
    return out


def chebyshev_settings(source, settings):
    return _check(source, "controllers.acrc.", settings, DEFAULTS)


def network_settings(source, settings):
    out = _check(source, "controllers.nn.", settings, NN_DEFAULTS)
    if out["activation_max"] < out["activation_min"]:
        raise field_error(source, "controllers.nn.activation_max", out["activation_max"],
                          "must not be below activation_min")
    return out


class ChebyshevApproximator:
    """u_ad = -Theta^T phi(x) (Eq. 12 in control space); Theta_dot = Gamma phi s^T (Eq. 21)."""

    kind = "acrc"

    def __init__(self, cfg):
        self.basis = SeparableBasis(cfg["intervals"], int(cfg["order"]))
        n = int(cfg["order"])
        g = np.empty(self.basis.size)
        g[0] = float(np.mean(cfg["gamma"]))
        for i, gi in enumerate(cfg["gamma"]):
            g[1 + i * n: 1 + (i + 1) * n] = gi
        self.gamma = g
        self.theta = np.zeros((self.basis.size, 2))
        self.u = np.zeros(2)
        self.sigma, self.kappa = float(cfg["sigma"]), float(cfg["kappa"])
        self.proj, self.deadzone = float(cfg["projection_max_norm"]), float(cfg["deadzone"])

    @property
    def n_params(self):
        return self.theta.size

    def param_norm(self):
        return float(np.sqrt(np.sum(self.theta**2)))

    def evaluate(self, x):
        phi = self.basis(x)
        np.dot(phi, self.theta, out=self.u)
        self.u *= -1.0
        return self.u

    def update(self, s, dt, mask):
        """Theta += dt Gamma (phi s^T - (sigma + kappa |s|) Theta) on the channels in ``mask``
        (phi from the last evaluate), with the dead-zone and the projection where they are on."""
        phi = self.basis.phi
        s = s * mask
        ns = float(np.sqrt(s @ s)) if (self.kappa or self.deadzone) else 0.0
        if ns < self.deadzone:
            s = s * 0.0
            ns = 0.0
        leak = self.sigma + self.kappa * ns
        if leak:
            self.theta += dt * (np.outer(self.gamma * phi, s) - leak * self.gamma[:, None] * self.theta)
        else:
            self.theta += dt * np.outer(self.gamma * phi, s)
        _project(self.theta, None, self.proj)


def _project(a, b, bound):
    """Scale the parameters back onto the ball |(a, b)| <= bound (0: no projection)."""
    if bound <= 0:
        return
    n = float(np.sqrt(np.sum(a * a) + (np.sum(b * b) if b is not None else 0.0)))
    if n > bound:
        a *= bound / n
        if b is not None:
            b *= bound / n


def sigmoid(z, a):
    return 1.0 / (1.0 + np.exp(-a * z))


class NetworkApproximator:
    """Single-hidden-layer network of the paper's Fig. 2, u_ad = -W^T sigma_bar(V^T x_bar).

    x_bar = [b_v; t], t the inputs mapped to [-1, 1] as for the Chebyshev basis; sigma_bar =
    [b_w; sigma(V^T x_bar)], sigma_i(z) = 1/(1 + exp(-a_i z)). Weight laws with e-modification
    (``shared/notes/adaptive.md``), signs as derived for the Chebyshev element (u_ad = -W^T sigma_bar):

        W_dot = Gamma_W [ (sigma_bar - sigma_bar' V^T x_bar) s^T - kappa |s| W ]
        V_dot = Gamma_V [ x_bar s^T W^T sigma_bar' - kappa |s| V ]
    """

    kind = "nn"

    def __init__(self, cfg):
        self.intervals = [(float(a), float(b)) for a, b in cfg["intervals"]]
        n1 = len(self.intervals)
        n2 = int(cfg["hidden"])
        rng = np.random.default_rng(int(cfg["seed"]))
        self.a = np.linspace(cfg["activation_min"], cfg["activation_max"], n2)
        self.V = rng.normal(0.0, cfg["v_init_std"], size=(n1 + 1, n2))
        self.W = np.zeros((n2 + 1, 2))
        self.gw, self.gv, self.kappa = float(cfg["gamma_w"]), float(cfg["gamma_v"]), float(cfg["kappa"])
        self.sigma = float(cfg["sigma"])
        self.proj, self.deadzone = float(cfg["projection_max_norm"]), float(cfg["deadzone"])
        self.xbar = np.ones(n1 + 1)
        self.sbar = np.ones(n2 + 1)
        self.dsig = np.zeros(n2)
        self.z = np.zeros(n2)
        self.u = np.zeros(2)

    @property
    def n_params(self):
        return self.V.size + self.W.size

    def param_norm(self):
        return float(np.sqrt(np.sum(self.W**2) + np.sum(self.V**2)))

    def forward(self, x):
        for i, (lo, hi) in enumerate(self.intervals):
            t = 2.0 * (x[i] - lo) / (hi - lo) - 1.0
            self.xbar[1 + i] = -1.0 if t < -1.0 else 1.0 if t > 1.0 else t
        np.dot(self.xbar, self.V, out=self.z)
        sig = sigmoid(self.z, self.a)
        self.sbar[1:] = sig
        self.dsig[:] = self.a * sig * (1.0 - sig)
        np.dot(self.sbar, self.W, out=self.u)
        return self.u

    def evaluate(self, x):
        u = self.forward(x)
        u *= -1.0
        return u

    def update(self, s, dt, mask):
        s = s * mask
        ns = float(np.sqrt(s @ s))
        if ns < self.deadzone:
            s = s * 0.0
            ns = 0.0
        xbar, sbar, dsig, W, V = self.xbar, self.sbar, self.dsig, self.W, self.V
        # sigma_bar' V^T x_bar: the hidden-layer linearisation term (zero for the bias row)
        lin = np.zeros_like(sbar)
        lin[1:] = dsig * self.z
        leak = self.kappa * ns + self.sigma
        dW = np.outer(sbar - lin, s) - leak * W
        # x_bar s^T W^T sigma_bar': W^T sigma_bar' is (2 x n2) with sigma_bar' = [0; diag(dsig)]
        dV = np.outer(xbar, (W[1:] @ s) * dsig) - leak * V
        W += dt * self.gw * dW
        V += dt * self.gv * dV
        _project(W, V, self.proj)


class Retrofit:
    """The error machinery around an approximator, called by the runner once per control step."""

    columns = ("u_ad_elevator_deg", "u_ad_throttle_norm", "model_altitude_m", "model_airspeed_kmh",
               "model_error_altitude_m", "model_error_airspeed_kmh", "model_error_alpha_deg",
               "matched_error_elevator_deg", "matched_error_throttle_norm", "adaptive_param_norm")

    def __init__(self, approximator, cfg, dt_s):
        self.approx = approximator
        self.cfg = cfg
        self.dt_s = dt_s
        self.mask = np.array([1.0 if c in cfg["channels"] else 0.0 for c in CHANNELS])
        self.freeze = bool(cfg["freeze_when_saturated"])
        self.inputs = [INPUTS[n] for n in cfg["inputs"]]

    def reset(self, scenario, dp, sim):
        self.model = RM.build(dp.airframe, self.dt_s, float(self.cfg["k_obs"]))
        self.L = self.model.matched_gain()
        self.filter = FirstOrderLag(float(self.cfg["lambda"]), self.dt_s, len(RM.STATES))
        t = dp.trim
        self.x0 = np.array([t.airspeed_mps, t.alpha_rad, t.theta_rad, 0.0, 0.0, t.elevator_norm, t.throttle_norm])
        self.h0 = scenario.initial.altitude_m      # altitude deviations about the initial command
        self.v0 = t.airspeed_mps
        self.get_el = sim.getter(sim.positions["elevator_left"])
        self.get_er = sim.getter(sim.positions["elevator_right"])
        self.get_thr = sim.getter(sim.positions["throttle"])
        self.full_scale_rad = math.radians(sim.full_scale_deg)
        self.elevator_limit_norm = min(1.0, float(sim.profile["surfaces"]["limit_deg"]) / sim.full_scale_deg)
        self.xT = np.zeros(len(RM.STATES))
        self.xL = None
        self.xin = np.zeros(len(self.inputs))
        self.w = np.zeros(2 + len(RM.STATES))     # model input [u_ec; x_T]

    def _plant_state(self, m):
        x = self.xT
        x[0] = m.airspeed_mps
        x[1] = m.alpha_rad
        x[2] = m.theta_rad
        x[3] = m.q_radps
        x[4] = m.altitude_m - self.h0
        x[5] = 0.5 * (self.get_el() + self.get_er()) / self.full_scale_rad
        x[6] = self.get_thr()
        x -= self.x0
        return x

    def step(self, t_s, m, out, row):
        """Adapt on the error at this step, return (d_elevator_norm, d_throttle_norm)."""
        xT = self._plant_state(m)
        if self.xL is None:
            self.xL = xT.copy()                   # the model starts from the plant's state
        e = xT - self.xL
        ef = self.filter.step(e)
        s = self.L @ ef
        for i, name in enumerate(self.inputs):
            self.xin[i] = getattr(m, name)
        u = self.approx.evaluate(self.xin)
        mask = self.mask
        if self.freeze:
            de_total = out.elevator_norm + u[0]
            thr_total = out.throttle_norm + u[1]
            mask = mask.copy()
            if abs(de_total) >= self.elevator_limit_norm:
                mask[0] = 0.0
            if thr_total <= 0.0 or thr_total >= 1.0:
                mask[1] = 0.0
        d_de = float(u[0] * self.mask[0])
        d_thr = float(u[1] * self.mask[1])
        self.approx.update(s, self.dt_s, mask)
        k = len(row) - len(self.columns)
        row[k + 0] = d_de * math.degrees(self.full_scale_rad)
        row[k + 1] = d_thr
        row[k + 2] = self.xL[4] + self.h0
        row[k + 3] = (self.xL[0] + self.v0) * 3.6
        row[k + 4] = e[4]
        row[k + 5] = e[0] * 3.6
        row[k + 6] = math.degrees(e[1])
        row[k + 7] = s[0] * math.degrees(self.full_scale_rad)
        row[k + 8] = s[1]
        row[k + 9] = self.approx.param_norm()
        # advance the linear model (Eq. 13) with the baseline's command u_ec, not u_ad
        w = self.w
        w[0] = out.elevator_norm - self.x0[5]
        w[1] = out.throttle_norm - self.x0[6]
        w[2:] = xT
        self.xL = self.model.Ad @ self.xL + self.model.Bd @ w
        return d_de, d_thr


def make(kind, scenario, dt_s):
    src = scenario.source
    if kind == "acrc":
        cfg = chebyshev_settings(src, scenario.settings.get("acrc", {}))
        return Retrofit(ChebyshevApproximator(cfg), cfg, dt_s)
    if kind == "nn":
        cfg = network_settings(src, scenario.settings.get("nn", {}))
        return Retrofit(NetworkApproximator(cfg), cfg, dt_s)
    return None
