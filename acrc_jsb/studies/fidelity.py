"""Does the linear model match the airframe? Its modes and responses against the nonlinear model's own.

The retrofit adapts on the difference between the aircraft and its linear model (Eq. 13), so every
error of that model is an error the element is told to "correct". Here the nonlinear model is
trimmed at the design point and flown with the longitudinal controls fixed and the wings held
level by the baseline's bank loop and yaw damper (heading free):

* a throttle pulse, whose free response after it is dominated by the phugoid;
* an elevator pulse, whose free response after it is dominated by the short period;
* a throttle step: the airspeed change 1, 3 and 10 s after it (each difference relative to the
  response's largest change: the airspeed swings through zero with the phugoid).

The modes are identified from the free response (after the pulse has ended and the actuator has
followed) of eight measured states at once (airspeed, alpha, theta, q, beta, phi, p, r) by the
eigensystem realization algorithm (Juang and Pappa, "An eigensystem realization algorithm for modal
parameter identification and model reduction", J. Guidance 8(5), 1985): a Hankel matrix of the
responses, its leading singular vectors, and the eigenvalues of the realised state matrix. Each
mode is the oscillatory eigenvalue nearest the linear model's, the median over three model orders.
The linear model is put through the same test: the airframe (with the propeller's rpm) closed by
the same lateral laws, with the actuators; its eigenvalues, and the same identification of its own
responses to the same pulses, which must give back its eigenvalues (it does, to 0.001 in damping):
the method carries no bias of its own. The bounds the tests hold the eigenvalues to: natural
frequency within 10 %, damping within 0.03, the step response within 15 %.

Why several states and not one damped sinusoid: the propeller's gyroscopic moment couples the short
period (7.3 rad/s) to the Dutch roll (9.8 rad/s), and a single damped sinusoid fitted to the pitch
rate read a short-period damping 0.07 above the eigenvalue's, on the linear model as on the
nonlinear one. Why the wings are held: stick-fixed, the propeller's torque rolls the aircraft after
a throttle change and the spiral mode leaks into the airspeed.
"""
from __future__ import annotations

import numpy as np
from scipy.signal import StateSpace, lsim

from ..control import design as D
from ..sim import properties as P
from ..sim.jsbsim_adapter import Simulator

PULSE = {"throttle": (0.05, 1.0), "elevator": (0.02, 0.2)}    # (size [norm], length [s])
STEP_THROTTLE = 0.02
STEP_TIMES_S = (1.0, 3.0, 10.0)
BOUNDS = {"wn_relative": 0.10, "zeta_absolute": 0.03, "step_relative": 0.15}
# the measured states the identification reads, as named in the linear model
MEASURED = (("Vt", P.AIRSPEED), ("Alpha", P.ALPHA), ("Theta", P.THETA), ("Q", P.Q_RATE),
            ("Beta", P.BETA), ("Phi", P.PHI), ("P", P.P_RATE), ("R", P.R_RATE))
ERA_ORDERS = (8, 10, 12)
# per mode: the free-response window after the pulse [s from its end], the sampling step [s] and
# the Hankel matrix's block rows (a window of several periods of the mode, rows about a third of it)
ERA_SETTINGS = {"short_period": {"window_s": (0.01, 2.0), "sample_s": 0.01, "rows": 60},
                "phugoid": {"window_s": (4.0, 89.0), "sample_s": 0.1, "rows": 150}}


def era_eigenvalues(y, dt_s, order, rows):
    """Continuous-time eigenvalues [1/s] realised by the eigensystem realization algorithm from
    the free response ``y`` (samples x outputs, spaced ``dt_s``): Hankel matrices H0 and H1 (the
    same shifted one sample), H0 = U S V', A = S^-1/2 U' H1 V S^-1/2, lambda = ln(eig A) / dt."""
    y = np.asarray(y, float)
    n, m = y.shape
    cols = n - rows
    if cols < order or rows * m < order:
        raise ValueError(f"{n} samples are too few for order {order} with {rows} rows")
    h0 = np.column_stack([y[i:i + rows].reshape(-1) for i in range(cols - 1)])
    h1 = np.column_stack([y[i + 1:i + 1 + rows].reshape(-1) for i in range(cols - 1)])
    u, s, vt = np.linalg.svd(h0, full_matrices=False)
    s = s[:order]
    if s[-1] <= 1e-12 * s[0]:
        order = int(np.sum(s > 1e-12 * s[0]))
        s = s[:order]
    w = np.diag(s ** -0.5)
    a = w @ u[:, :order].T @ h1 @ vt[:order].T @ w
    return np.log(np.linalg.eigvals(a).astype(complex)) / dt_s


def identify_mode(y, dt_s, guess, rows, orders=ERA_ORDERS):
    """{wn_radps, zeta} of the mode of the free response ``y`` nearest ``guess`` ({wn_radps, zeta}):
    at each model order the oscillatory eigenvalue nearest the guess (in the complex plane, relative
    to its size), then the median over the orders. Each output is scaled to unit spread first (the
    states have different units). None where no order realises an oscillatory mode."""
    y = np.asarray(y, float)
    spread = np.std(y, axis=0)
    y = y[:, spread > 0] / spread[spread > 0]
    z0 = guess["wn_radps"] * complex(-guess["zeta"], np.sqrt(max(1.0 - guess["zeta"] ** 2, 0.0)))
    found = []
    for order in orders:
        lam = [z for z in era_eigenvalues(y, dt_s, order, rows) if z.imag > 1e-6 and np.isfinite(z)]
        if lam:
            found.append(min(lam, key=lambda z: abs(z - z0)))
    if not found:
        return None
    wn = float(np.median([abs(z) for z in found]))
    zeta = float(np.median([-z.real / abs(z) for z in found]))
    return {"wn_radps": wn, "zeta": zeta}


def _trimmed(scenario, dp):
    sim = Simulator(scenario.aircraft, scenario.aircraft_dir, scenario.dt_s)
    d = scenario.design_point
    sim.trim(d.altitude_m, d.speed_kmh, d.heading_deg)
    sim.move_trim_to_commands()
    return sim


def _fly_open_loop(sim, gains, channel, duration_s, shape):
    """Longitudinal controls fixed but for ``shape(t)`` on one of them, wings held level by the bank
    loop and the yaw damper of ``gains``; returns t [s] and the MEASURED states' deviations from
    their values at t = 0 (samples x states, SI)."""
    prop = sim.throttle_cmds[0] if channel == "throttle" else sim.commands["elevator"]
    base = sim.get(prop)
    da0, dr0 = sim.get(sim.commands["aileron"]), sim.get(sim.commands["rudder"])
    dt = sim.dt_s
    n = int(round(duration_s / dt))
    t, y = np.arange(n) * dt, np.empty((n, len(MEASURED)))
    r_lp = sim.get(P.R_RATE)
    for k in range(n):
        if channel == "throttle":
            sim.set_throttle(base + shape(t[k]))
        else:
            sim.set(prop, base + shape(t[k]))
        r = sim.get(P.R_RATE)
        r_lp += dt / (gains.washout_tau_s + dt) * (r - r_lp)
        sim.set(sim.commands["aileron"], da0 - gains.k_phi * sim.get(P.PHI) - gains.k_p_s * sim.get(P.P_RATE))
        sim.set(sim.commands["rudder"], dr0 + gains.k_r_s * (r - r_lp))
        y[k] = [sim.get(prop_) for _, prop_ in MEASURED]
        sim.step()
    return t, y - y[0]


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
    """The linear test loop's response to ``u(t)`` on ``channel``: the MEASURED states' deviations."""
    A, B = test_loop(air, gains)
    col = 0 if channel == "elevator" else 1
    _, y, _ = lsim(StateSpace(A, B[:, [col]], np.eye(len(A)), np.zeros((len(A), 1))), u, t)
    return y[:, [D.AIRFRAME_STATES.index(name) for name, _ in MEASURED]]


def _pulse(channel):
    size, length = PULSE[channel]
    return lambda tk: size if 1.0 <= tk < 1.0 + length - 1e-9 else 0.0


def _free_response(mode, channel, t, y):
    """The samples of ``y`` in the mode's window after the pulse, at its sampling step."""
    lo, hi = ERA_SETTINGS[mode]["window_s"]
    end = 1.0 + PULSE[channel][1]
    m = (t >= end + lo - 1e-9) & (t <= end + hi + 1e-9)
    step = max(1, int(round(ERA_SETTINGS[mode]["sample_s"] / (t[1] - t[0]))))
    return y[m][::step], step * (t[1] - t[0])


def identified_modes(scenario, dp, gains, guess):
    """The phugoid and the short period identified from the pulse responses, nonlinear and linear.

    Returns {"nonlinear": {mode: {wn_radps, zeta}}, "linear_fit": {...}}: the same pulses, the
    same lateral laws, the same identification, on the nonlinear model and on the linear one.
    """
    out = {"nonlinear": {}, "linear_fit": {}}
    for mode, channel, duration in (("phugoid", "throttle", 90.0), ("short_period", "elevator", 3.5)):
        shape = _pulse(channel)
        t, y = _fly_open_loop(_trimmed(scenario, dp), gains, channel, duration, shape)
        free, dt_s = _free_response(mode, channel, t, y)
        rows = ERA_SETTINGS[mode]["rows"]
        if np.ptp(free[:, [name for name, _ in MEASURED].index("Q")]) < 1e-7:
            # no response: for one, a pulse smaller than the elevator's hysteresis (JSBSim's c172x)
            out["nonlinear"][mode] = out["linear_fit"][mode] = None
            continue
        out["nonlinear"][mode] = identify_mode(free, dt_s, guess[mode], rows)
        yl = _linear_response(dp.airframe, gains, channel, t, np.array([shape(tk) for tk in t]))
        out["linear_fit"][mode] = identify_mode(_free_response(mode, channel, t, yl)[0], dt_s, guess[mode], rows)
    return out


def throttle_step(scenario, dp, gains):
    """Airspeed change [m/s] at STEP_TIMES_S after a throttle step, nonlinear and linear."""
    def shape(tk):
        return STEP_THROTTLE if tk >= 1.0 else 0.0
    t, y = _fly_open_loop(_trimmed(scenario, dp), gains, "throttle", max(STEP_TIMES_S) + 1.0, shape)
    v = y[:, 0]
    nonlinear = [float(np.interp(1.0 + ts, t, v)) for ts in STEP_TIMES_S]
    yl = _linear_response(dp.airframe, gains, "throttle", t, np.array([shape(tk) for tk in t]))
    linear = [float(np.interp(1.0 + ts, t, yl[:, 0])) for ts in STEP_TIMES_S]
    # the response swings through zero with the phugoid (the aircraft climbs at about the same
    # speed), so each difference is taken relative to its largest change, not to its own value
    peak = float(np.max(np.abs(v)))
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
    ``linear`` is the eigenvalue of the linear test loop; ``linear_fit`` the same identification
    as the nonlinear one applied to the linear model's own response (a check of the method: it
    should give back the eigenvalue)."""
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
