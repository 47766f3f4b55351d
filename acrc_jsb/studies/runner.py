"""The fixed-rate closed loop: JSBSim stepped at ``sim_hz``, the controller run at ``control_hz``.

Each run: trim at the design point (the baseline's feed-forward and design model), then trim at the
scenario's initial condition, hand the trim solution to the stick commands, and fly the schedule.
Every simulation step is logged into a preallocated array; the result is a pandas DataFrame in
the output units of the timeseries contract (deg, km/h, m, norm).
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from ..sim import properties as P
from ..control.baseline import BaselineAutopilot, BaselineGains, BaselineOutput, DesignTrim, Measurements
from ..control.design import LinearAirframe, airframe_model
from ..sim.jsbsim_adapter import Simulator, TrimPoint
from ..units import DEG_PER_RAD, KMH_PER_MPS, MPS_PER_KMH

BASE_COLUMNS = (
    "time_s", "altitude_m", "altitude_cmd_m", "altitude_error_m", "airspeed_kmh", "airspeed_cmd_kmh",
    "alpha_deg", "beta_deg", "pitch_rate_degps", "pitch_deg", "pitch_cmd_deg", "heading_deg",
    "heading_cmd_deg", "bank_deg", "bank_cmd_deg", "climb_rate_mps", "throttle_norm", "throttle_cmd_norm",
    "elevator_left_deg", "elevator_right_deg", "elevator_cmd_deg", "aileron_left_deg", "aileron_right_deg",
    "rudder_deg", "engine_rpm")


@dataclass
class DesignPoint:
    """What the baseline knows: its design trim and the airframe linearized there."""

    trim: TrimPoint
    airframe: LinearAirframe

    @property
    def feed_forward(self):
        return DesignTrim.from_trim_point(self.trim)


def design_point(scenario):
    """Trim and linearize at the scenario's design point (done once per scenario)."""
    sim = Simulator(scenario.aircraft, scenario.aircraft_dir, scenario.dt_s)
    dp = scenario.design_point
    tp = sim.trim(dp.altitude_m, dp.speed_kmh, dp.heading_deg)
    A, B, names, inputs = sim.linearize()
    return DesignPoint(trim=tp, airframe=airframe_model(A, B, names, inputs))


@dataclass
class RunResult:
    controller: str
    timeseries: pd.DataFrame
    status: str = "ok"
    reason: str = ""
    initial_trim: TrimPoint | None = None
    wall_time_s: float = 0.0
    extra: dict = field(default_factory=dict)


def empty_timeseries():
    return pd.DataFrame(columns=list(BASE_COLUMNS))


class CommandSchedule:
    """Piecewise-constant commands; starts at the initial condition."""

    def __init__(self, scenario):
        ini = scenario.initial
        self._steps = sorted(scenario.commands, key=lambda c: c.time_s)
        self._k = 0
        self.altitude_m = ini.altitude_m
        self.speed_mps = ini.speed_kmh * MPS_PER_KMH
        self.heading_rad = math.radians(ini.heading_deg)

    def update(self, t_s):
        steps = self._steps
        while self._k < len(steps) and steps[self._k].time_s <= t_s + 1e-9:
            c = steps[self._k]
            if c.altitude_m is not None:
                self.altitude_m = c.altitude_m
            if c.speed_kmh is not None:
                self.speed_mps = c.speed_kmh * MPS_PER_KMH
            if c.heading_deg is not None:
                self.heading_rad = math.radians(c.heading_deg)
            self._k += 1


def baseline_gains(scenario, dp: DesignPoint):
    """The baseline's gains: the profile's design method, then the profile's and the scenario's
    hand-set overrides, in that order."""
    prof = scenario.profile.get("baseline", {"design": "fixed", "gains": {}})
    gains = BaselineGains()
    if prof["design"] == "auto":
        from ..control.design import auto_gains

        gains = auto_gains(dp.airframe, dp.trim.airspeed_mps)
    gains = gains.with_overrides(prof.get("gains", {}), f"{scenario.aircraft} profile: baseline.gains")
    return gains.with_overrides(scenario.settings.get("baseline", {}).get("gains", {}),
                                f"{scenario.source}: controllers.baseline.gains")


def make_baseline(scenario, dp: DesignPoint, dt_s):
    return BaselineAutopilot(gains=baseline_gains(scenario, dp), trim=dp.feed_forward, dt_s=dt_s)


class Envelope:
    """The airframe's flight envelope (its profile); leaving it ends a run as ``diverged``."""

    def __init__(self, profile):
        env = profile.get("envelope", {"altitude_m": [-1e9, 1e9], "speed_kmh": [0, 1e9], "alpha_deg": [-180, 180]})
        self.h = tuple(env["altitude_m"])
        self.v_mps = tuple(x * MPS_PER_KMH for x in env["speed_kmh"])
        self.alpha = tuple(math.radians(x) for x in env["alpha_deg"])
        # the same limits in JSBSim's units, for the compiled loop's raw reads
        self.raw = (self.h[0] / 0.3048, self.h[1] / 0.3048, self.v_mps[0] / 0.3048, self.v_mps[1] / 0.3048,
                    self.alpha[0], self.alpha[1])

    def inside_raw(self, h_ft, v_fps, alpha_rad):
        r = self.raw
        return r[0] <= h_ft <= r[1] and r[2] <= v_fps <= r[3] and r[4] <= alpha_rad <= r[5]

    def reason(self, t, h_m, v_mps, alpha_rad):
        """Why a state is outside (NaN and infinity included)."""
        if not all(math.isfinite(x) for x in (h_m, v_mps, alpha_rad)):
            return f"non-finite state at t = {t:.2f} s"
        checks = (("altitude", h_m, self.h, "m", 1.0), ("airspeed", v_mps, self.v_mps, "km/h", KMH_PER_MPS),
                  ("alpha", alpha_rad, self.alpha, "deg", DEG_PER_RAD))
        for name, x, (lo, hi), unit, k in checks:
            if not lo <= x <= hi:
                return (f"{name} {x * k:.1f} {unit} left the envelope [{lo * k:g}, {hi * k:g}] {unit} "
                        f"at t = {t:.2f} s")
        return ""


class Events:
    """Timed actions (gusts, faults) fired once each when their time comes."""

    def __init__(self, timed):
        self.timed = list(timed)
        self.k = 0
        self.next_t = self.timed[0][0] if self.timed else float("inf")

    def fire(self, t):
        while self.k < len(self.timed) and self.timed[self.k][0] <= t + 1e-9:
            self.timed[self.k][1]()
            self.k += 1
        self.next_t = self.timed[self.k][0] if self.k < len(self.timed) else float("inf")


_NOISY = (("altitude_m", 0), ("airspeed_mps", 1), ("climb_rate_mps", 2), ("alpha_rad", 3), ("p_radps", 5),
          ("q_radps", 6), ("r_radps", 7), ("phi_rad", 8), ("theta_rad", 9), ("psi_rad", 10))


def _loop_python(scenario, sim, autopilot, sched, adaptive, log, n_steps, timed=(), noise=None):
    """The reference loop: the Python autopilot and retrofit objects, one step at a time."""
    pos = sim.positions
    g = {k: sim.getter(p) for k, p in {
        "h": P.ALTITUDE, "hdot": P.CLIMB_RATE, "v": P.AIRSPEED, "alpha": P.ALPHA, "beta": P.BETA,
        "p": P.P_RATE, "q": P.Q_RATE, "r": P.R_RATE, "phi": P.PHI, "theta": P.THETA, "psi": P.PSI,
        "thr": pos["throttle"], "el": pos["elevator_left"], "er": pos["elevator_right"],
        "al": pos["aileron_left"], "ar": pos["aileron_right"], "rud": pos["rudder"], "rpm": P.ENGINE_RPM}.items()}
    set_thr, set_de = sim.throttle_setter(), sim.setter(sim.commands["elevator"])
    set_da, set_dr = sim.setter(sim.commands["aileron"]), sim.setter(sim.commands["rudder"])
    full_scale_deg = sim.full_scale_deg
    every = scenario.steps_per_control
    m = Measurements()
    mn = Measurements()           # what the controllers measure: m plus sensor noise
    out = BaselineOutput()
    ev = Events(timed)
    thr_cmd = de_cmd = 0.0
    d_de = d_thr = 0.0
    dt = scenario.dt_s
    env = Envelope(scenario.profile)
    (h_lo, h_hi), (v_lo, v_hi), (a_lo, a_hi) = env.h, env.v_mps, env.alpha
    for k in range(n_steps + 1):
        t = k * dt
        m.altitude_m = g["h"]()
        m.climb_rate_mps = g["hdot"]()
        m.airspeed_mps = g["v"]()
        m.theta_rad = g["theta"]()
        m.q_radps = g["q"]()
        m.phi_rad = g["phi"]()
        m.p_radps = g["p"]()
        m.psi_rad = g["psi"]()
        m.r_radps = g["r"]()
        m.alpha_rad = g["alpha"]()
        row = log[k]
        if not (h_lo <= m.altitude_m <= h_hi and v_lo <= m.airspeed_mps <= v_hi and a_lo <= m.alpha_rad <= a_hi
                and math.isfinite(m.theta_rad)):
            return log[:k], "diverged", env.reason(t, m.altitude_m, m.airspeed_mps, m.alpha_rad) or \
                f"non-finite state at t = {t:.2f} s"
        if t + 1e-9 >= ev.next_t:
            ev.fire(t)
        meas = m
        if noise is not None:
            nz = noise[k]
            for name, col in _NOISY:
                setattr(mn, name, getattr(m, name) + nz[col])
            meas = mn
        if k % every == 0:
            sched.update(t)
            autopilot.step(meas, sched.altitude_m, sched.speed_mps, sched.heading_rad, out)
            if adaptive is not None:
                d_de, d_thr = adaptive.step(t, meas, out, row)
            thr_cmd = out.throttle_norm + d_thr
            de_cmd = out.elevator_norm + d_de
            set_thr(thr_cmd)
            set_de(de_cmd)
            set_da(out.aileron_norm)
            set_dr(out.rudder_norm)
        row[0] = t
        row[1] = m.altitude_m
        row[2] = sched.altitude_m
        row[3] = sched.altitude_m - m.altitude_m
        row[4] = m.airspeed_mps * KMH_PER_MPS
        row[5] = sched.speed_mps * KMH_PER_MPS
        row[6] = m.alpha_rad * DEG_PER_RAD
        row[7] = g["beta"]() * DEG_PER_RAD
        row[8] = m.q_radps * DEG_PER_RAD
        row[9] = m.theta_rad * DEG_PER_RAD
        row[10] = out.theta_cmd_rad * DEG_PER_RAD
        row[11] = m.psi_rad * DEG_PER_RAD
        row[12] = sched.heading_rad * DEG_PER_RAD
        row[13] = m.phi_rad * DEG_PER_RAD
        row[14] = out.phi_cmd_rad * DEG_PER_RAD
        row[15] = m.climb_rate_mps
        row[16] = g["thr"]()
        row[17] = thr_cmd
        row[18] = g["el"]() * DEG_PER_RAD
        row[19] = g["er"]() * DEG_PER_RAD
        row[20] = de_cmd * full_scale_deg
        row[21] = g["al"]() * DEG_PER_RAD
        row[22] = g["ar"]() * DEG_PER_RAD
        row[23] = g["rud"]() * DEG_PER_RAD
        row[24] = g["rpm"]()
        if k == n_steps:
            break
        sim.step()
    return log, "ok", ""


def _loop_compiled(scenario, sim, autopilot, sched, adaptive, log, n_steps, timed=(), noise=None):
    """The same loop with :func:`acrc_jsb.kernels.control_step` doing all the arithmetic.

    Per step, Python only reads the 18 JSBSim nodes (in JSBSim's units), calls the kernel once,
    writes the four commands when the controller ran, and steps JSBSim.
    """
    from ..control import kernels as KN

    reads = [sim.node(p).get_double_value for p in sim.state_props]
    to_si = np.array([p.to_si for p in sim.state_props])
    set_thr, set_de = sim.throttle_setter(), sim.node(sim.commands["elevator"]).set_double_value
    set_da, set_dr = sim.node(sim.commands["aileron"]).set_double_value, sim.node(sim.commands["rudder"]).set_double_value
    ctl = KN.pack_controller(autopilot.gains, autopilot.trim, autopilot.dt_s, to_si, sim.full_scale_deg)
    b = ctl[KN.C_B:KN.C_B + KN.B_SIZE]
    if adaptive is not None:
        bufs = KN.RetrofitBuffers(adaptive)
        bufs.adopt(adaptive)
        work, idx = bufs.work, bufs.idx
    else:
        work, idx = np.zeros(1), np.zeros(KN.I_SIZE, dtype=np.int64)
    every = scenario.steps_per_control
    dt = scenario.dt_s
    step = KN.control_step
    isfinite = math.isfinite
    env = Envelope(scenario.profile)
    inside = env.inside_raw
    c_cmd = KN.C_CMD
    ev = Events(timed)
    if noise is None:
        noise = np.zeros((1, 18))
    else:
        ctl[KN.C_NOISE] = 1.0
    o_thr, o_de, o_da, o_dr = (KN.C_O + i for i in (KN.O_THRCMD, KN.O_DECMD, KN.O_DA, KN.O_DR))
    for k in range(n_steps + 1):
        t = k * dt
        raw = tuple([r() for r in reads])
        if not (inside(raw[0], raw[1], raw[3]) and isfinite(raw[9])):
            return log[:k], "diverged", env.reason(t, raw[0] * 0.3048, raw[1] * 0.3048, raw[3]) or \
                f"non-finite state at t = {t:.2f} s"
        if t + 1e-9 >= ev.next_t:
            ev.fire(t)
        control = k % every == 0
        if control:
            sched.update(t)
            ctl[c_cmd] = sched.altitude_m
            ctl[c_cmd + 1] = sched.speed_mps
            ctl[c_cmd + 2] = sched.heading_rad
        step(raw, ctl, work, idx, log, noise, k, t, control, k == 0)
        if control:
            set_thr(ctl[o_thr])
            set_de(ctl[o_de])
            set_da(ctl[o_da])
            set_dr(ctl[o_dr])
        if k == n_steps:
            break
        sim.step()
    autopilot.state.int_h_m_s, autopilot.state.int_v_m = b[KN.B_INTH], b[KN.B_INTV]
    autopilot.state.r_lowpass_radps, autopilot.state.h_ref_m = b[KN.B_RLP], b[KN.B_HREF]
    return log, "ok", ""


def fly(scenario, controller="baseline", dp: DesignPoint | None = None, compiled=None):
    """Fly one controller through the scenario; return a :class:`RunResult`.

    ``baseline`` is the autopilot alone; ``acrc`` and ``nn`` add their adaptive element
    (:mod:`acrc_jsb.adaptive`), whose increments are added to the baseline's elevator and throttle
    commands before the actuators. ``compiled`` chooses the numba control step
    (:mod:`acrc_jsb.kernels`) or the Python reference; by default the compiled one where numba is
    installed. Both give the same timeseries.
    """
    from ..control import adaptive as AD
    from ..control import kernels as KN

    wall0 = time.perf_counter()
    if dp is None:
        dp = design_point(scenario)
    sim = Simulator(scenario.aircraft, scenario.aircraft_dir, scenario.dt_s)
    ini = scenario.initial
    tp = sim.trim(ini.altitude_m, ini.speed_kmh, ini.heading_deg)
    sim.move_trim_to_commands()
    control_dt = 1.0 / scenario.control_hz
    autopilot = make_baseline(scenario, dp, control_dt)
    sched = CommandSchedule(scenario)
    adaptive = AD.make(controller, scenario, control_dt)
    n_steps = int(round(scenario.duration_s * scenario.sim_hz))
    cols = BASE_COLUMNS + (tuple(adaptive.columns) if adaptive is not None else ())
    log = np.full((n_steps + 1, len(cols)), np.nan)
    if adaptive is not None:
        adaptive.reset(scenario, dp, sim)
    from ..sim import disturbances as DS

    cond = scenario.conditions or DS.Conditions()
    DS.start(sim, cond)
    timed = DS.events(sim, cond)
    noise = DS.noise_array(cond, n_steps + 1)
    use_compiled = KN.AVAILABLE if compiled is None else (compiled and KN.AVAILABLE)
    loop = _loop_compiled if use_compiled else _loop_python
    try:
        log, status, reason = loop(scenario, sim, autopilot, sched, adaptive, log, n_steps, timed, noise)
    except KeyboardInterrupt:
        done = int(np.sum(~np.isnan(log[:, 0])))
        log, status, reason = log[:done], "interrupted", f"interrupted by the user at t = {done * scenario.dt_s:.2f} s"
    df = pd.DataFrame(log, columns=cols)
    # Heading: JSBSim gives 0..360 deg; unwrap so a turn through north stays continuous, and put
    # the command on the same branch.
    if len(df):
        hdg = np.degrees(np.unwrap(np.radians(df["heading_deg"].to_numpy())))
        df["heading_deg"] = hdg - 360.0 * np.round(hdg[0] / 360.0)
        turns = np.round((df["heading_deg"] - df["heading_cmd_deg"]) / 360.0)
        df["heading_cmd_deg"] = df["heading_cmd_deg"] + 360.0 * turns
    extra = {}
    if status != "ok":
        extra["ended_at_s"] = round(max(len(df) - 1, 0) * scenario.dt_s, 6)
    if adaptive is not None:
        extra.update({"adaptive_parameters": adaptive.approx.n_params,
                      "adaptive_param_norm_final": adaptive.approx.param_norm()})
    return RunResult(controller=controller, timeseries=df, status=status, reason=reason, initial_trim=tp,
                     wall_time_s=time.perf_counter() - wall0, extra=extra)
