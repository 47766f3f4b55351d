"""The retrofit's error machinery: the linear model of Eq. 13 beside the plant, the filtered error
of Eqs. 14-16, its matched (control-space) part, saturation and the increments.

Each control step (:mod:`acrc_jsb.control.step` calls these in order, around the element):

1. :func:`retrofit_errors`: the plant state x_T from the measurements, in deviations about the
   design trim; e = x_T - x_L (Eq. 14); e filtered by W(s) = lambda/(s + lambda) (Eqs. 15-16,
   exact for a held input), or, with ``error_signal = "error_rate"``, the error's rate filtered
   by W(s) (Eq. 15 as printed: W(s) (y_T dot - y_L dot) = lambda (e - W(s) e)); the matched error
   s = (b^T P b)^-1 b^T P e_f, the part of the filtered error the controls can cancel
   (Assumption 4, with the Lyapunov weighting of Eqs. 18-20); the element's inputs.
2. the element: u = evaluate(x), then :func:`retrofit_saturation` (the increment through an
   optional pure delay; a channel whose total command is at a stop does not adapt; beyond the
   alpha range where the linear model holds, the elevator increment that would take alpha further
   out fades away and the channel does not adapt), then update(s, dt, active).
3. :func:`retrofit_advance`: the linear model steps with the baseline's own command u_ec (Eq. 13),
   not u_ad, plus the output injection k (x_T - x_L) of :mod:`acrc_jsb.control.reference_model`.

Sign, derived for these definitions (the paper's own signs are inconsistent: Eq. 16 defines
theta_tilde = theta_hat - theta*, yet the residual f_U - b b+ f_hat is -theta_tilde^T phi): with
u_ad = -Theta^T phi and e_dot = A e + b (w*^T phi - Theta^T phi), the Lyapunov function
V = e^T P e + tr(Gamma^-1 Theta~ M^-1 Theta~^T), M = (b^T P b)^-1, gives V_dot = -e^T Q e when
Theta_dot = + Gamma phi s^T; flown with the paper's minus sign it is positive feedback
(``tests/test_adaptive.py``).
"""
from __future__ import annotations

import math

import numpy as np

from .element import CHANNELS, INPUTS, MAX_INPUTS, kernel_kind
from .jit import njit, records
from .signals import MEAS_INDEX

MEAS_INDEX_ALPHA = MEAS_INDEX["alpha_rad"]
MEAS_INDEX_AIRSPEED = MEAS_INDEX["airspeed_mps"]

MAX_STATES = 10          # capacity of the linear model in the compiled memory
MAX_DELAY_STEPS = 1024   # the delay line: 0.5 s at up to 2000 Hz of control
F8 = np.float64
RETROFIT = np.dtype([
    ("n_states", F8), ("kind", F8), ("freeze", F8), ("error_rate", F8), ("lam", F8), ("a_f", F8), ("dt_s", F8),
    ("elevator_limit_norm", F8), ("delay_steps", F8), ("delay_head", F8), ("started", F8), ("n_inputs", F8),
    ("param_norm", F8), ("airspeed_mps", F8), ("v_protect_mps", F8), ("v_zero_mps", F8), ("alpha_rad", F8),
    ("alpha_lo_rad", F8), ("alpha_hi_rad", F8), ("alpha_band_rad", F8),
    ("h0_m", F8), ("v0_mps", F8), ("i_h", F8), ("i_vt", F8), ("i_alpha", F8),
    ("mask", F8, (2,)), ("active", F8, (2,)), ("u", F8, (2,)), ("u_applied", F8, (2,)), ("increment", F8, (2,)),
    ("s", F8, (2,)), ("channel_rate", F8, (2,)), ("u0", F8, (2,)), ("authority", F8, (2,)),
    ("x", F8, (MAX_INPUTS,)), ("input_index", F8, (MAX_INPUTS,)), ("a_in", F8),
    ("source", F8, (MAX_STATES, 2)), ("source_gain", F8, (MAX_STATES, 2)), ("source_offset", F8, (MAX_STATES,)),
    ("Ad", F8, (MAX_STATES, MAX_STATES)), ("Bd", F8, (MAX_STATES, MAX_STATES + 2)), ("L", F8, (2, MAX_STATES)),
    ("xT", F8, (MAX_STATES,)), ("xL", F8, (MAX_STATES,)), ("e", F8, (MAX_STATES,)), ("ef", F8, (MAX_STATES,)),
    ("sig", F8, (MAX_STATES,)), ("w", F8, (MAX_STATES + 2,)), ("tmp", F8, (MAX_STATES,)),
    ("delay_buf", F8, (MAX_DELAY_STEPS, 2))])


@njit
def retrofit_errors(rf_rec, m):
    """Step 1: x_T, e, the filtered error, the matched error s and the element's inputs x.

    ``m``: the measurement vector the controllers see (SI, :data:`acrc_jsb.control.signals.MEASUREMENTS`).
    """
    rf = rf_rec[0]
    n = int(rf.n_states)
    for i in range(n):             # each state: offset + gain m[source], or the mean of two measurements
        rf.xT[i] = (rf.source_offset[i] + rf.source_gain[i, 0] * m[int(rf.source[i, 0])]
                    + rf.source_gain[i, 1] * m[int(rf.source[i, 1])])
    first = rf.started == 0.0
    if first:                                  # the model starts from the plant's state
        for i in range(n):
            rf.xL[i] = rf.xT[i]
        rf.started = 1.0
    a = rf.a_f
    for i in range(n):
        e = rf.xT[i] - rf.xL[i]
        rf.e[i] = e
        if rf.error_rate != 0.0:
            rf.sig[i] = rf.lam * (e - rf.ef[i])     # W(s) s e = lambda (e - W(s) e)
            rf.ef[i] = a * rf.ef[i] + (1.0 - a) * e
        else:
            rf.ef[i] = a * rf.ef[i] + (1.0 - a) * e
            rf.sig[i] = rf.ef[i]
    for j in range(2):
        acc = 0.0
        for i in range(n):
            acc += rf.L[j, i] * rf.sig[i]
        rf.s[j] = rf.channel_rate[j] * acc
    a_in = 0.0 if first else rf.a_in        # the inputs' low-pass filter, started at the measurement
    for i in range(int(rf.n_inputs)):
        rf.x[i] = a_in * rf.x[i] + (1.0 - a_in) * m[int(rf.input_index[i])]
    rf.alpha_rad = m[MEAS_INDEX_ALPHA]
    rf.airspeed_mps = m[MEAS_INDEX_AIRSPEED]


@njit
def retrofit_saturation(rf_rec, elevator_cmd_norm, throttle_cmd_norm):
    """Step 2, between evaluate and update: the increment through the delay line, the channels that
    may adapt (``active``), and the increments added to the baseline's commands (``increment``)."""
    rf = rf_rec[0]
    d = int(rf.delay_steps)
    if d > 0:
        head = int(rf.delay_head)
        rf.delay_buf[head, 0] = rf.u[0]
        rf.delay_buf[head, 1] = rf.u[1]
        k = (head - d) % MAX_DELAY_STEPS
        rf.u_applied[0] = rf.delay_buf[k, 0]
        rf.u_applied[1] = rf.delay_buf[k, 1]
        rf.delay_head = (head + 1) % MAX_DELAY_STEPS
    else:
        rf.u_applied[0] = rf.u[0]
        rf.u_applied[1] = rf.u[1]
    rf.active[0] = rf.mask[0]
    rf.active[1] = rf.mask[1]
    # bounded authority: the increment stays within +-authority of each channel; where it is held
    # there, the channel does not adapt further (it could only wind up)
    for j in range(2):
        lim = rf.authority[j]
        if rf.u_applied[j] > lim or rf.u_applied[j] < -lim:
            rf.u_applied[j] = lim if rf.u_applied[j] > 0.0 else -lim
            rf.active[j] = 0.0
    # alpha protection: beyond the range where the linear model holds, the elevator increment that
    # would take alpha further out fades to nothing over alpha_band, and the channel does not adapt
    a = rf.alpha_rad
    if a > rf.alpha_hi_rad or a < rf.alpha_lo_rad:
        rf.active[0] = 0.0
        over = (a - rf.alpha_hi_rad) if a > rf.alpha_hi_rad else (rf.alpha_lo_rad - a)
        fade = 1.0 - over / rf.alpha_band_rad
        fade = 0.0 if fade < 0.0 else fade
        if (a > rf.alpha_hi_rad and rf.u_applied[0] < 0.0) or (a < rf.alpha_lo_rad and rf.u_applied[0] > 0.0):
            rf.u_applied[0] *= fade
    # airspeed protection: near the minimum speed, no nose-up increment (it would trade speed for
    # altitude towards the stall); it fades from v_protect to nothing at v_zero
    v = rf.airspeed_mps
    if v < rf.v_protect_mps:
        rf.active[0] = 0.0
        if rf.u_applied[0] < 0.0:
            fade = (v - rf.v_zero_mps) / (rf.v_protect_mps - rf.v_zero_mps)
            rf.u_applied[0] *= 0.0 if fade < 0.0 else fade
    if rf.freeze != 0.0:
        if abs(elevator_cmd_norm + rf.u_applied[0]) >= rf.elevator_limit_norm:
            rf.active[0] = 0.0
        thr = throttle_cmd_norm + rf.u_applied[1]
        if thr <= 0.0 or thr >= 1.0:
            rf.active[1] = 0.0
    rf.increment[0] = rf.u_applied[0] * rf.mask[0]
    rf.increment[1] = rf.u_applied[1] * rf.mask[1]


@njit
def retrofit_advance(rf_rec, elevator_cmd_norm, throttle_cmd_norm):
    """Step 3: x_L[k+1] = Ad x_L + Bd [sat(u_ec) - u_ec0; x_T] (Eq. 13 with the output injection).

    The baseline's command is limited as the actuators limit it (elevator to its stops, throttle to
    0-1) before it drives the model: a model driven by an unlimited command predicts what the
    aircraft cannot do (a speed step that saturates the throttle at zero took the model's airspeed
    to 28 km/h while the aircraft flew at 90, and the element pitched the aircraft into a stall
    chasing it; suite_speed_steps)."""
    rf = rf_rec[0]
    n = int(rf.n_states)
    lim = rf.elevator_limit_norm
    de = -lim if elevator_cmd_norm < -lim else lim if elevator_cmd_norm > lim else elevator_cmd_norm
    thr = 0.0 if throttle_cmd_norm < 0.0 else 1.0 if throttle_cmd_norm > 1.0 else throttle_cmd_norm
    rf.w[0] = de - rf.u0[0]
    rf.w[1] = thr - rf.u0[1]
    for i in range(n):
        rf.w[2 + i] = rf.xT[i]
    for i in range(n):
        acc = 0.0
        for k in range(n):
            acc += rf.Ad[i, k] * rf.xL[k]
        for k in range(n + 2):
            acc += rf.Bd[i, k] * rf.w[k]
        rf.tmp[i] = acc
    for i in range(n):
        rf.xL[i] = rf.tmp[i]


def plant_state_map(states, x0, h0_m, full_scale_rad):
    """x_T[i] = c[i] + sum_j gain[i, j] m[source[i, j]]: each linear-model state from at most two
    measurements, in deviations about the design trim ``x0``.

    ``states``: the model's state names (:data:`acrc_jsb.control.reference_model.STATES`); altitude
    is taken about ``h0_m`` (the initial command); the elevator state is the mean of both
    elevators, normalised.
    """
    half = 0.5 / full_scale_rad
    sources = {"Vt_mps": (("airspeed_mps", 1.0),), "alpha_rad": (("alpha_rad", 1.0),),
               "theta_rad": (("theta_rad", 1.0),), "q_radps": (("q_radps", 1.0),), "h_m": (("altitude_m", 1.0),),
               "rpm": (("engine_rpm", 1.0),), "thr_norm": (("throttle_pos_norm", 1.0),),
               "de_norm": (("elevator_left_rad", half), ("elevator_right_rad", half))}
    n = len(states)
    source, gain = np.zeros((n, 2)), np.zeros((n, 2))
    c = -np.asarray(x0, float).copy()
    for i, name in enumerate(states):
        for j, (meas, k) in enumerate(sources[name]):
            source[i, j], gain[i, j] = MEAS_INDEX[meas], k
        if name == "h_m":
            c[i] -= h0_m
    return source, gain, c


class Retrofit:
    """The machinery's configuration and its RETROFIT record, around one adaptive element."""

    def __init__(self, element, settings, dt_s):
        self.element = element
        self.settings = settings
        self.dt_s = float(dt_s)
        self.record = records(RETROFIT)

    def reset(self, model, x0, h0_m, v0_mps, full_scale_deg, elevator_limit_norm):
        """Fill the record for a flight: the error model (:func:`reference_model.build`), the
        design trim ``x0`` of its states, the initial altitude command, the surfaces' scale."""
        st = self.settings
        n = len(model.states)
        if n > MAX_STATES:
            raise ValueError(f"the linear model has {n} states; the compiled memory holds {MAX_STATES}")
        rec = records(RETROFIT)
        r = rec[0]
        fs_rad = math.radians(full_scale_deg)
        source, gain, c = plant_state_map(model.states, x0, h0_m, fs_rad)
        r.n_states = n
        r.kind = float(kernel_kind(self.element))
        r.freeze = float(bool(st["freeze_when_saturated"]))
        r.error_rate = 1.0 if st["error_signal"] == "error_rate" else 0.0
        r.lam = float(st["lambda"])
        r.a_in = float(np.exp(-st["input_filter_radps"] * self.dt_s)) if st["input_filter_radps"] > 0 else 0.0
        r.a_f = float(np.exp(-r.lam * self.dt_s))
        r.dt_s = self.dt_s
        r.elevator_limit_norm = float(elevator_limit_norm)
        r.delay_steps = int(round(float(st["delay_s"]) / self.dt_s))
        if r.delay_steps >= MAX_DELAY_STEPS:
            raise ValueError(f"delay_s = {st['delay_s']}: more than {MAX_DELAY_STEPS - 1} control steps")
        r.h0_m, r.v0_mps = h0_m, v0_mps
        lo, hi = st["alpha_protection_deg"]
        r.alpha_lo_rad, r.alpha_hi_rad = math.radians(lo), math.radians(hi)
        r.alpha_band_rad = math.radians(st["alpha_protection_band_deg"])
        r.v_protect_mps, r.v_zero_mps = (x / 3.6 for x in st["airspeed_protection_kmh"])
        r.i_h, r.i_vt, r.i_alpha = (model.states.index(s) for s in ("h_m", "Vt_mps", "alpha_rad"))
        r.mask[:] = [1.0 if ch in st["channels"] else 0.0 for ch in CHANNELS]
        r.channel_rate[:] = st["channel_rates"]
        r.authority[:] = [st["authority_deg"] / full_scale_deg, st["authority_throttle"]]
        ide, ithr = model.states.index("de_norm"), model.states.index("thr_norm")
        r.u0[:] = [x0[ide], x0[ithr]]
        r.n_inputs = len(st["inputs"])
        r.input_index[: len(st["inputs"])] = [MEAS_INDEX[INPUTS[name]] for name in st["inputs"]]
        r.source[:n], r.source_gain[:n], r.source_offset[:n] = source, gain, c
        r.Ad[:n, :n] = model.Ad
        r.Bd[:n, : n + 2] = model.Bd
        r.L[:, :n] = model.matched_gain()
        self.record = rec
        return rec
