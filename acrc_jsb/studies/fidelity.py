"""Does the linear model match the airframe? Its modes and responses against the nonlinear model's own.

The retrofit adapts on the difference between the aircraft and its linear model (Eq. 13), so every
error of that model is an error the element is told to "correct". Here the nonlinear model is
trimmed at the design point and flown with the longitudinal controls fixed and the wings held
level by the baseline's bank loop and yaw damper (heading free):

* a throttle pulse: the airspeed's damped oscillation, fitted with a damped sinusoid (plus a slow
  drift), is the phugoid;
* an elevator pulse: the pitch rate's damped oscillation after the pulse is the short period;
* a throttle step: the airspeed change 1, 3 and 10 s after it (each difference relative to the
  response's largest change: the airspeed swings through zero with the phugoid).

The linear model is put through the same test: the airframe (with the propeller's rpm) closed by
the same lateral laws, with the actuators; its eigenvalues, and the same fits of its own responses
to the same pulses. The bounds the tests hold it to: natural frequency within 10 %, damping within
0.03, the step response within 15 %.

Why the wings are held: stick-fixed, the propeller's torque rolls the aircraft after a throttle
change and the spiral mode leaks into the airspeed; a single damped sinusoid fitted to that
response found a phugoid damping of 0.11-0.12 where the longitudinal model's is 0.139, which
looked like a model error and is not (the coupled linear model, flown the same way, gives 0.12
too). Why the short period is also fitted on the linear model's own response: the propeller's
gyroscopic moment couples the short period (7.3 rad/s) to the Dutch roll (9.5 rad/s); a single
damped sinusoid fitted to the pitch rate then reads a damping 0.08 above the eigenvalue's, on the
linear model as on the nonlinear one.
"""
from __future__ import annotations

import numpy as np
from scipy.optimize import curve_fit
from scipy.signal import StateSpace, lsim

from ..control import design as D
from ..sim import properties as P
from ..sim.jsbsim_adapter import Simulator

PULSE = {"throttle": (0.05, 1.0), "elevator": (0.02, 0.2)}    # (size [norm], length [s])
STEP_THROTTLE = 0.02
STEP_TIMES_S = (1.0, 3.0, 10.0)
BOUNDS = {"wn_relative": 0.10, "zeta_absolute": 0.03, "step_relative": 0.15}


def _damped(t, a, zeta, wn, phase, c, drift):
    wd = wn * np.sqrt(max(1.0 - zeta * zeta, 1e-9))
    return c + drift * t + a * np.exp(-zeta * wn * t) * np.cos(wd * t + phase)


def fit_damped_sinusoid(t, y, wn_guess, zeta_guess=0.2):
    """(wn [rad/s], zeta) of c + d t + a exp(-zeta wn t) cos(wd t + phase) fitted to y(t)."""
    t = np.asarray(t, float) - t[0]
    y = np.asarray(y, float)
    amp = 0.5 * (np.max(y) - np.min(y)) or 1e-6
    best = None
    for phase in np.linspace(-np.pi, np.pi, 8, endpoint=False):      # a few starts: the fit is not convex
        try:
            p, _ = curve_fit(_damped, t, y, p0=[amp, zeta_guess, wn_guess, phase, float(np.mean(y)), 0.0],
                             bounds=([-np.inf, 0.0, 0.2 * wn_guess, -10, -np.inf, -np.inf],
                                     [np.inf, 0.99, 5.0 * wn_guess, 10, np.inf, np.inf]), maxfev=20000)
        except RuntimeError:
            continue
        err = float(np.sum((_damped(t, *p) - y) ** 2))
        if best is None or err < best[0]:
            best = (err, p)
    if best is None:
        raise RuntimeError("no damped sinusoid fits the response")
    return float(best[1][2]), float(best[1][1])


def _trimmed(scenario, dp):
    sim = Simulator(scenario.aircraft, scenario.aircraft_dir, scenario.dt_s)
    d = scenario.design_point
    sim.trim(d.altitude_m, d.speed_kmh, d.heading_deg)
    sim.move_trim_to_commands()
    return sim


def _fly_open_loop(sim, gains, channel, duration_s, shape):
    """Longitudinal controls fixed but for ``shape(t)`` on one of them, wings held level by the bank
    loop and the yaw damper of ``gains``; returns t, airspeed, pitch rate."""
    prop = sim.throttle_cmds[0] if channel == "throttle" else sim.commands["elevator"]
    base = sim.get(prop)
    da0, dr0 = sim.get(sim.commands["aileron"]), sim.get(sim.commands["rudder"])
    dt = sim.dt_s
    n = int(round(duration_s / dt))
    t, v, q = np.empty(n), np.empty(n), np.empty(n)
    r_lp = sim.get(P.R_RATE)
    for k in range(n):
        tk = k * dt
        if channel == "throttle":
            sim.set_throttle(base + shape(tk))
        else:
            sim.set(prop, base + shape(tk))
        r = sim.get(P.R_RATE)
        r_lp += dt / (gains.washout_tau_s + dt) * (r - r_lp)
        sim.set(sim.commands["aileron"], da0 - gains.k_phi * sim.get(P.PHI) - gains.k_p_s * sim.get(P.P_RATE))
        sim.set(sim.commands["rudder"], dr0 + gains.k_r_s * (r - r_lp))
        t[k], v[k], q[k] = tk, sim.get(P.AIRSPEED), sim.get(P.Q_RATE)
        sim.step()
    return t, v, q


def test_loop(air, gains):
    """The linear model flown as the test flies the nonlinear one: (A, B, states) with the bank
    loop and yaw damper closed through their actuators, and the elevator and throttle positions as
    states driven by their commands (B's columns: elevator, throttle command deviations)."""
    n = D.N_AIR
    i_de, i_thr, i_da, i_dr, i_lp = n, n + 1, n + 2, n + 3, n + 4
    A = np.zeros((n + 5, n + 5))
    A[:n, :n] = air.A
    for col, i in ((0, i_thr), (1, i_da), (2, i_de), (3, i_dr)):
        A[:n, i] = air.B[:, col]
    s = D.AIRFRAME_STATES.index
    A[i_de, i_de] = -D.SURFACE_LAG_RADPS
    A[i_thr, i_thr] = -D.THROTTLE_LAG_RADPS
    w = D.SURFACE_LAG_RADPS
    A[i_da, i_da] = -w
    A[i_da, s("Phi")] = -w * gains.k_phi
    A[i_da, s("P")] = -w * gains.k_p_s
    A[i_dr, i_dr] = -w
    A[i_dr, s("R")] = w * gains.k_r_s
    A[i_dr, i_lp] = -w * gains.k_r_s
    A[i_lp, s("R")] = 1.0 / gains.washout_tau_s
    A[i_lp, i_lp] = -1.0 / gains.washout_tau_s
    B = np.zeros((n + 5, 2))
    B[i_de, 0] = D.SURFACE_LAG_RADPS
    B[i_thr, 1] = D.THROTTLE_LAG_RADPS
    return A, B


def test_modes(air, gains):
    """The phugoid and short period of the linear test loop: the slowest and the fastest
    oscillatory pair whose eigenvector lies mostly in the longitudinal states."""
    A, _ = test_loop(air, gains)
    lam, vec = np.linalg.eig(A)
    lon = [D.AIRFRAME_STATES.index(x) for x in ("Vt", "Alpha", "Theta", "Q")]
    lat = [D.AIRFRAME_STATES.index(x) for x in ("Beta", "Phi", "P", "R")]
    cands = []
    for k in range(len(lam)):
        if lam[k].imag <= 1e-6:
            continue
        v = np.abs(vec[:, k])
        share = np.sum(v[lon] ** 2) / (np.sum(v[lon] ** 2) + np.sum(v[lat] ** 2))
        if share > 0.5:
            cands.append(lam[k])
    cands.sort(key=abs)
    mode = lambda z: {"wn_radps": float(abs(z)), "zeta": float(-z.real / abs(z))}   # noqa: E731
    if len(cands) < 2:            # no oscillatory short period in this airframe's test loop
        named = D.named_modes(air)
        return {m: {"wn_radps": named[m]["wn_radps"], "zeta": named[m]["zeta"]} for m in ("phugoid", "short_period")}
    return {"phugoid": mode(cands[0]), "short_period": mode(cands[-1])}


def _linear_response(air, gains, channel, t, u):
    A, B = test_loop(air, gains)
    col = 0 if channel == "elevator" else 1
    _, y, _ = lsim(StateSpace(A, B[:, [col]], np.eye(len(A)), np.zeros((len(A), 1))), u, t)
    return y


def _pulse(channel):
    size, length = PULSE[channel]
    return lambda tk: size if 1.0 <= tk < 1.0 + length - 1e-9 else 0.0


def _windows(channel, t):
    length = PULSE[channel][1]
    if channel == "throttle":
        return t >= 5.0                          # after the pulse and the propeller's own transient
    return (t >= 1.0 + length + 0.15) & (t <= 1.0 + length + 2.0)   # after the actuator has followed


def identified_modes(scenario, dp, gains, guess):
    """The phugoid and the short period fitted to the pulse responses, nonlinear and linear.

    Returns {"nonlinear": {mode: {wn_radps, zeta}}, "linear_fit": {...}}: the same pulses, the
    same lateral laws, the same fits, on the nonlinear model and on the linear one.
    """
    out = {"nonlinear": {}, "linear_fit": {}}
    for mode, channel, duration, signal in (("phugoid", "throttle", 90.0, 0), ("short_period", "elevator", 4.0, 3)):
        shape = _pulse(channel)
        t, v, q = _fly_open_loop(_trimmed(scenario, dp), gains, channel, duration, shape)
        m = _windows(channel, t)
        y = v if signal == 0 else q
        if np.ptp(y[m]) < 1e-5 * max(1.0, float(np.max(np.abs(y)))):
            # no response: for one, a pulse smaller than the elevator's hysteresis (JSBSim's c172x)
            out["nonlinear"][mode] = out["linear_fit"][mode] = None
            continue
        wn, z = fit_damped_sinusoid(t[m], y[m], guess[mode]["wn_radps"], guess[mode]["zeta"])
        out["nonlinear"][mode] = {"wn_radps": wn, "zeta": z}
        yl = _linear_response(dp.airframe, gains, channel, t, np.array([shape(tk) for tk in t]))[:, signal]
        wn, z = fit_damped_sinusoid(t[m], yl[m], guess[mode]["wn_radps"], guess[mode]["zeta"])
        out["linear_fit"][mode] = {"wn_radps": wn, "zeta": z}
    return out


def throttle_step(scenario, dp, gains):
    """Airspeed change [m/s] at STEP_TIMES_S after a throttle step, nonlinear and linear."""
    def shape(tk):
        return STEP_THROTTLE if tk >= 1.0 else 0.0
    t, v, _ = _fly_open_loop(_trimmed(scenario, dp), gains, "throttle", max(STEP_TIMES_S) + 1.0, shape)
    nonlinear = [float(np.interp(1.0 + ts, t, v) - v[0]) for ts in STEP_TIMES_S]
    y = _linear_response(dp.airframe, gains, "throttle", t, np.array([shape(tk) for tk in t]))
    linear = [float(np.interp(1.0 + ts, t, y[:, D.AIRFRAME_STATES.index("Vt")])) for ts in STEP_TIMES_S]
    # the response swings through zero with the phugoid (the aircraft climbs at about the same
    # speed), so each difference is taken relative to its largest change, not to its own value
    peak = float(np.max(np.abs(v - v[0])))
    errors = [abs(lv - nv) / peak for lv, nv in zip(linear, nonlinear)]
    return {"times_s": list(STEP_TIMES_S), "nonlinear_dv_mps": nonlinear, "linear_dv_mps": linear,
            "peak_dv_mps": peak, "error_over_peak": errors}


def _within(lin, nl):
    if lin is None or nl is None:
        return False
    return bool(abs(lin["wn_radps"] / nl["wn_radps"] - 1) <= BOUNDS["wn_relative"]
                and abs(lin["zeta"] - nl["zeta"]) <= BOUNDS["zeta_absolute"])


def report(scenario, dp, gains):
    """The linear model against the nonlinear one, as ``acrc-jsb design --json`` writes it:
    ``{"modes": {mode: {"linear": {wn_radps, zeta}, "nonlinear": {...}, "linear_fit": {...},
    "eigenvalue_within_bounds", "fit_within_bounds"}}, "throttle_step": {...}, "bounds": {...}}``.
    ``linear`` is the eigenvalue of the linear test loop; ``linear_fit`` the same fit as the
    nonlinear identification applied to the linear model's own response."""
    linear = test_modes(dp.airframe, gains)
    ident = identified_modes(scenario, dp, gains, linear)
    modes = {}
    for name in ("phugoid", "short_period"):
        nl, lf = ident["nonlinear"][name], ident["linear_fit"][name]
        modes[name] = {"linear": linear[name], "nonlinear": nl, "linear_fit": lf,
                       "eigenvalue_within_bounds": _within(linear[name], nl), "fit_within_bounds": _within(lf, nl)}
    step = throttle_step(scenario, dp, gains)
    step["within_bounds"] = bool(max(step["error_over_peak"]) <= BOUNDS["step_relative"])
    return {"modes": modes, "throttle_step": step, "bounds": BOUNDS}
