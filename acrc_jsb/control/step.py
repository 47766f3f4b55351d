"""The control step: baseline, retrofit machinery, element and log in one call per simulation step.

The controller's whole memory is one ``CTL`` record, laid out by name: the measurements (true
and as the controllers see them, with sensor noise), the commands, the envelope, the autopilot,
the retrofit machinery and the two built-in elements. Every field is float64, so the same memory
also has a flat float view for the few vector loops (unit conversion, noise).

Per simulation step the runner reads the JSBSim properties into a tuple (JSBSim's units), calls
:func:`control_step` once and, on control steps, writes the four commands it returns. The step
calls the laws, each written once: :func:`acrc_jsb.control.baseline.autopilot_law`,
:mod:`acrc_jsb.control.retrofit`, :mod:`acrc_jsb.control.acrc`, :mod:`acrc_jsb.control.network`.
An element brought from outside the package runs on the interpreted path
(:meth:`Controller.step_function`): the same compiled pieces around a Python call to the element.
"""
from __future__ import annotations

import math

import numpy as np

from .acrc import CHEBYSHEV, acrc_evaluate, acrc_update
from .baseline import AUTOPILOT, autopilot_law
from ..interrupts import is_signal, raised_count, swallowed_since
from .element import KIND_ACRC, KIND_NN, KIND_NONE, checked_increment, checked_norm, kernel_kind, stray_interrupt
from .jit import COMPILED, fast_call, njit, records
from .network import NETWORK, nn_evaluate, nn_update
from .retrofit import RETROFIT, retrofit_advance, retrofit_errors, retrofit_saturation
from .signals import COMMAND, ENVELOPE, LOG, MEAS, N_MEAS, offset

F8 = np.float64
CTL = np.dtype([("meas", MEAS), ("meas_ctl", MEAS), ("to_si", F8, (N_MEAS,)), ("noise_on", F8),
                ("full_scale_deg", F8), ("command", COMMAND), ("envelope", ENVELOPE), ("autopilot", AUTOPILOT),
                ("retrofit", RETROFIT), ("acrc", CHEBYSHEV), ("nn", NETWORK)])
O_MEAS, O_MEAS_CTL, O_TO_SI = offset(CTL, "meas"), offset(CTL, "meas_ctl"), offset(CTL, "to_si")
DEG = 180.0 / math.pi
KMH = 3.6
OK, LEFT_ENVELOPE, PARAMS_NOT_FINITE = 0, 1, 2     # a step's status (PARAMS_NOT_FINITE: a built-in element's)


@njit
def begin_step(raw, ctl, flat, noise, k, control):
    """Measurements in SI (and with noise for the controllers); the envelope check; on control
    steps the autopilot and the retrofit's errors. Returns OK or LEFT_ENVELOPE."""
    for i in range(N_MEAS):
        flat[O_MEAS + i] = raw[i] * flat[O_TO_SI + i]
    mem = ctl[0]
    if mem.noise_on != 0.0:
        for i in range(N_MEAS):
            flat[O_MEAS_CTL + i] = flat[O_MEAS + i] + noise[k, i]
    else:
        for i in range(N_MEAS):
            flat[O_MEAS_CTL + i] = flat[O_MEAS + i]
    m, env = mem.meas, mem.envelope
    if not (env.altitude_lo_m <= m.altitude_m <= env.altitude_hi_m
            and env.airspeed_lo_mps <= m.airspeed_mps <= env.airspeed_hi_mps
            and env.alpha_lo_rad <= m.alpha_rad <= env.alpha_hi_rad and math.isfinite(m.theta_rad)):
        return LEFT_ENVELOPE
    if control:
        autopilot_law(ctl.autopilot, ctl.meas_ctl, ctl.command)
        if mem.retrofit.kind != KIND_NONE:
            retrofit_errors(ctl.retrofit, flat[O_MEAS_CTL:O_MEAS_CTL + N_MEAS])
    return OK


@njit
def saturation_step(ctl):
    """Between the element's evaluation and its update: which channels may adapt."""
    ap = ctl[0].autopilot
    retrofit_saturation(ctl.retrofit, ap.elevator_norm, ap.throttle_norm)


@njit
def builtin_element_step(ctl, kind):
    """evaluate, saturation, update of a built-in element; the parameter norm for the log."""
    rf = ctl[0].retrofit
    if kind == KIND_ACRC:
        acrc_evaluate(ctl.acrc, rf.x, rf.u)
    else:
        nn_evaluate(ctl.nn, rf.x, rf.u)
    saturation_step(ctl)
    if kind == KIND_ACRC:
        norm2 = acrc_update(ctl.acrc, rf.s, rf.active, rf.dt_s)
    else:
        norm2 = nn_update(ctl.nn, rf.s, rf.active, rf.dt_s)
    rf.param_norm = math.sqrt(norm2)


@njit
def finish_step(ctl, log, k, t, control):
    """The commands (baseline plus increments), the log row, the linear model's step.

    Returns (status, throttle, elevator, aileron, rudder), the commands normalised.
    """
    mem = ctl[0]
    ap, rf, m, cmd = mem.autopilot, mem.retrofit, mem.meas, mem.command
    fs = mem.full_scale_deg
    thr = ap.throttle_norm + rf.increment[1]
    de = ap.elevator_norm + rf.increment[0]
    row = log[k]
    row.time_s = t
    row.altitude_m = m.altitude_m
    row.altitude_cmd_m = cmd.altitude_m
    row.altitude_error_m = cmd.altitude_m - m.altitude_m
    row.airspeed_kmh = m.airspeed_mps * KMH
    row.airspeed_cmd_kmh = cmd.airspeed_mps * KMH
    row.alpha_deg = m.alpha_rad * DEG
    row.beta_deg = m.beta_rad * DEG
    row.pitch_rate_degps = m.q_radps * DEG
    row.pitch_deg = m.theta_rad * DEG
    row.pitch_cmd_deg = ap.theta_cmd_rad * DEG
    row.heading_deg = m.psi_rad * DEG
    row.heading_cmd_deg = cmd.heading_rad * DEG
    row.bank_deg = m.phi_rad * DEG
    row.bank_cmd_deg = ap.phi_cmd_rad * DEG
    row.climb_rate_mps = m.climb_rate_mps
    row.throttle_norm = m.throttle_pos_norm
    row.throttle_cmd_norm = thr
    row.elevator_left_deg = m.elevator_left_rad * DEG
    row.elevator_right_deg = m.elevator_right_rad * DEG
    row.elevator_cmd_deg = de * fs
    row.aileron_left_deg = m.aileron_left_rad * DEG
    row.aileron_right_deg = m.aileron_right_rad * DEG
    row.rudder_deg = m.rudder_rad * DEG
    row.engine_rpm = m.engine_rpm
    if rf.kind != KIND_NONE:
        ih, iv = int(rf.i_h), int(rf.i_vt)
        row.u_ad_elevator_deg = rf.increment[0] * fs
        row.u_ad_throttle_norm = rf.increment[1]
        row.model_altitude_m = rf.xL[ih] + rf.h0_m
        row.model_airspeed_kmh = (rf.xL[iv] + rf.v0_mps) * KMH
        row.model_error_altitude_m = rf.e[ih]
        row.model_error_airspeed_kmh = rf.e[iv] * KMH
        row.model_error_alpha_deg = rf.e[int(rf.i_alpha)] * DEG
        row.matched_error_elevator_deg = rf.s[0] * fs
        row.matched_error_throttle_norm = rf.s[1]
        row.adaptive_param_norm = rf.param_norm
        if control:
            retrofit_advance(ctl.retrofit, ap.elevator_norm, ap.throttle_norm)
    return float(OK), thr, de, ap.aileron_norm, ap.rudder_norm


@njit
def control_step(raw, ctl, flat, log, noise, k, t, control):
    """One simulation step with the built-in laws; see :func:`finish_step` for what it returns."""
    status = begin_step(raw, ctl, flat, noise, k, control)
    if status != OK:
        return float(status), 0.0, 0.0, 0.0, 0.0
    if control:
        kind = int(ctl[0].retrofit.kind)
        if kind == KIND_ACRC or kind == KIND_NN:
            builtin_element_step(ctl, kind)
            if not math.isfinite(ctl[0].retrofit.param_norm):   # the adaptation diverged: the increment,
                return float(PARAMS_NOT_FINITE), 0.0, 0.0, 0.0, 0.0   # held at its bound, would hide it
    return finish_step(ctl, log, k, t, control)


def new_log(n_rows):
    """The log of a flight: one LOG record per simulation step, NaN until written (a plain
    structured array where compiled, a recarray where the laws run as Python)."""
    log = records(LOG, n_rows)
    np.asarray(log).view(F8)[:] = np.nan
    return np.asarray(log) if COMPILED else log


class Controller:
    """The controller's memory for one flight, and the step function the runner calls.

    ``autopilot``: a :class:`acrc_jsb.control.baseline.BaselineAutopilot`; ``retrofit``: a
    :class:`acrc_jsb.control.retrofit.Retrofit` already reset for the flight, or None;
    ``to_si``: the factor of each measurement from JSBSim's unit to SI; ``envelope``: (altitude
    [m], airspeed [m/s], alpha [rad]) ranges. The elements' and the autopilot's records become
    views of this memory, so the objects see every update.
    """

    def __init__(self, autopilot, retrofit, to_si, envelope, full_scale_deg, noise_on=False):
        self.ctl = records(CTL)
        mem = self.ctl[0]
        mem.to_si[:] = to_si
        mem.noise_on = 1.0 if noise_on else 0.0
        mem.full_scale_deg = full_scale_deg
        e = mem.envelope
        (e.altitude_lo_m, e.altitude_hi_m), (e.airspeed_lo_mps, e.airspeed_hi_mps), (e.alpha_lo_rad, e.alpha_hi_rad) = \
            envelope
        self.ctl["autopilot"][0] = autopilot.record[0]
        autopilot.record = self.ctl.autopilot
        self.autopilot = autopilot
        self.retrofit = retrofit
        self.element = None
        if retrofit is not None:
            self.ctl["retrofit"][0] = retrofit.record[0]
            retrofit.record = self.ctl.retrofit
            el = retrofit.element
            self.element = el
            field = {KIND_ACRC: "acrc", KIND_NN: "nn"}.get(kernel_kind(el))
            if field is not None:
                self.ctl[field][0] = el.record[0]
                el.record = getattr(self.ctl, field)
        self.flat = np.asarray(self.ctl).view(F8)

    def set_command(self, altitude_m, airspeed_mps, heading_rad):
        c = self.ctl[0].command
        c.altitude_m, c.airspeed_mps, c.heading_rad = altitude_m, airspeed_mps, heading_rad

    def memory(self):
        """The memory as the step takes it: (record array, its flat float view). Compiled, plain
        ndarrays (a recarray costs numba about 0.25 us more per argument and call, measured)."""
        return (np.asarray(self.ctl) if COMPILED else self.ctl), self.flat

    def step_function(self, sample_raw, log, noise):
        """``step(raw, ctl, flat, log, noise, k, t, control) -> (status, throttle, elevator, aileron,
        rudder)`` for this flight, ``ctl, flat = self.memory()``.

        Built-in elements (and the baseline alone): the compiled :func:`control_step`, called
        without numba's dispatch. Other elements: the compiled pieces around the element's Python
        methods, called as :mod:`acrc_jsb.control.element` describes (copies of the inputs, the
        matched error and the active channels; an increment that is not two numbers fails the
        flight).
        """
        ctl, flat = self.memory()
        el = self.element
        if el is None or kernel_kind(el) in (KIND_ACRC, KIND_NN):
            return fast_call(control_step, sample_raw, ctl, flat, log, noise, 0, 0.0, True)
        begin = fast_call(begin_step, sample_raw, ctl, flat, noise, 0, True)
        saturate = fast_call(saturation_step, ctl)
        finish = fast_call(finish_step, ctl, log, 0, 0.0, True)
        rf = np.asarray(ctl["retrofit"])
        x, u, s, active = (rf[name][0] for name in ("x", "u", "s", "active"))
        x = x[: int(self.ctl[0].retrofit.n_inputs)]
        norm_view = rf["param_norm"]
        dt = self.retrofit.dt_s

        def step(raw, ctl, flat, log, noise, k, t, control):
            status = begin(raw, ctl, flat, noise, k, control)
            if status != OK:
                return float(status), 0.0, 0.0, 0.0, 0.0
            if control:
                signals = raised_count()
                try:
                    u[:] = checked_increment(el.evaluate(x.copy()), t)    # two finite increments, never one broadcast
                    saturate(ctl)
                    el.update(s.copy(), dt, active.copy())
                    norm_view[0] = checked_norm(el.param_norm(), t)
                except KeyboardInterrupt as exc:     # the element's own raise, not a signal: its failure
                    if is_signal(exc):
                        raise
                    raise stray_interrupt(f"at t = {t:.3f} s the element", exc) from None
                swallowed = swallowed_since(signals)    # a signal the element caught and went on from
                if swallowed is not None:
                    raise swallowed
            return finish(ctl, log, k, t, control)
        return step


def compile_all(stream=None):
    """Compile (or load from the per-user cache) the control step before anything is timed."""
    from .jit import check_environment, ensure_compiled

    check_environment()
    if not COMPILED:
        return 0.0
    raw = (0.0,) * N_MEAS
    ctl = records(CTL)
    log = new_log(1)
    noise = np.zeros((1, N_MEAS))
    return ensure_compiled(control_step, (raw, ctl, np.asarray(ctl).view(F8), log, noise, 0, 0.0, True),
                           "the control step", stream)
