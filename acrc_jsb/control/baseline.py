"""The baseline autopilot: a classical design, fixed gains, trim feed-forward from the design point.

Loops (all SI inside; commands normalised as JSBSim's ``fcs/*-cmd-norm``, 1 = 30 deg):

* speed -> throttle, PI:            thr = thr0 + Kv eV + KiV int(eV),              eV = V_cmd - V
* altitude -> pitch attitude, PI with climb-rate damping:
                                    theta_cmd = theta0 + Kh eh + Kih int(eh) - Khdot hdot,  eh = h_ref - h
  where h_ref is the altitude command through a first-order prefilter 1/(tau s + 1), started at the
  command: it takes the overshoot of the PI zero out of the response to a command step, and
  leaves the hold (a constant command) untouched
* pitch attitude -> elevator, with pitch-rate damping (positive elevator is nose down):
                                    de = de0 - Ktheta (theta_cmd - theta) + Kq q
* heading -> bank -> ailerons:      phi_cmd = Kpsi wrap(psi_cmd - psi), limited;  da = da0 + Kphi (phi_cmd - phi) - Kp p
* rudder, yaw damper on washed-out yaw rate (positive rudder is trailing edge left, yaw left):
                                    dr = dr0 + Kr r_washout

``thr0, theta0, de0, da0, dr0`` are the trim at the design point, never the trim of the condition
being flown (the paper's cases: the autopilot knows only its nominal design). The gains and how
they were chosen are in :mod:`acrc_jsb.control.design` and the README.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, fields, replace

from ..units import wrap_deg


@dataclass(frozen=True)
class BaselineGains:
    """Gains in SI per normalised command (elevator, aileron, rudder: 1 = the profile's full scale).

    The defaults are the hand design for the paper's UAV at 200 m / 120 km/h. Signs follow the laws
    in the module docstring; an automatic design for another airframe (``acrc_jsb.control.design.auto_gains``)
    may make a gain negative where that airframe's control convention is the opposite.
    """

    k_v_per_mps: float = 0.12            # throttle per m/s of speed error
    ki_v_per_m: float = 0.03             # throttle per m of integrated speed error
    k_h_rad_per_m: float = 0.012         # pitch command per m of altitude error
    ki_h_rad_per_m_s: float = 0.0008     # pitch command per m s of integrated altitude error
    k_hdot_rad_per_mps: float = 0.04     # pitch command per m/s of climb rate
    altitude_cmd_tau_s: float = 3.0      # first-order prefilter on the altitude command
    k_theta: float = 2.5                 # elevator (norm) per rad of pitch error
    k_q_s: float = 0.35                  # elevator (norm) per rad/s of pitch rate
    k_psi: float = 1.2                   # bank command (rad) per rad of heading error
    k_phi: float = 1.5                   # aileron (norm) per rad of bank error
    k_p_s: float = 0.30                  # aileron (norm) per rad/s of roll rate
    k_r_s: float = 0.15                  # rudder (norm) per rad/s of washed-out yaw rate
    washout_tau_s: float = 1.0           # yaw-damper washout time constant
    theta_cmd_limit_rad: float = math.radians(15.0)   # |theta_cmd - theta0|
    phi_cmd_limit_rad: float = math.radians(25.0)
    altitude_integrator: bool = True
    speed_integrator: bool = True
    # Anti-windup: each integrator's contribution is bounded (conditional clamping).
    altitude_integral_limit_rad: float = math.radians(12.0)
    speed_integral_limit_norm: float = 0.5

    def with_overrides(self, overrides, source="gains"):
        from ..errors import did_you_mean, field_error

        names = {f.name for f in fields(self)}
        for key, val in overrides.items():
            if key not in names:
                near = did_you_mean(key, sorted(names)).strip()
                hint = f" ({near})" if near else ""
                raise field_error(source, key, val, f"unknown baseline gain{hint}")
            if isinstance(getattr(self, key), bool) != isinstance(val, bool) or not isinstance(val, (int, float)):
                raise field_error(source, key, val, f"must be a {type(getattr(self, key)).__name__}")
            if not isinstance(val, bool) and not math.isfinite(val):
                raise field_error(source, key, val, "must be a finite number")
            if key.endswith(("_tau_s", "_limit_rad", "_limit_norm")) and not val > 0:
                raise field_error(source, key, val, "must be positive")
        return replace(self, **overrides)


@dataclass(frozen=True)
class DesignTrim:
    """The trim at the design point that the baseline feeds forward (SI, normalised commands)."""

    theta_rad: float
    elevator_norm: float
    aileron_norm: float
    rudder_norm: float
    throttle_norm: float

    @classmethod
    def from_trim_point(cls, tp):
        return cls(tp.theta_rad, tp.elevator_norm, tp.aileron_norm, tp.rudder_norm, tp.throttle_norm)


@dataclass
class Measurements:
    """What the autopilot measures, SI."""

    altitude_m: float = 0.0
    climb_rate_mps: float = 0.0
    airspeed_mps: float = 0.0
    theta_rad: float = 0.0
    q_radps: float = 0.0
    phi_rad: float = 0.0
    p_radps: float = 0.0
    psi_rad: float = 0.0
    r_radps: float = 0.0
    alpha_rad: float = 0.0


@dataclass
class BaselineState:
    """The autopilot's own states: two integrators and the washout filter."""

    int_h_m_s: float = 0.0
    int_v_m: float = 0.0
    h_ref_m: float = 0.0
    r_lowpass_radps: float = 0.0
    initialised: bool = False


@dataclass
class BaselineOutput:
    throttle_norm: float = 0.0
    elevator_norm: float = 0.0
    aileron_norm: float = 0.0
    rudder_norm: float = 0.0
    theta_cmd_rad: float = 0.0
    phi_cmd_rad: float = 0.0


def _clip(x, lo, hi):
    return lo if x < lo else hi if x > hi else x


@dataclass
class BaselineAutopilot:
    """Fixed-gain classical autopilot; :meth:`step` is called once per control period."""

    gains: BaselineGains
    trim: DesignTrim
    dt_s: float
    state: BaselineState = field(default_factory=BaselineState)

    def reset(self):
        self.state = BaselineState()

    def step(self, m: Measurements, h_cmd_m, v_cmd_mps, psi_cmd_rad, out: BaselineOutput):
        g, t, s, dt = self.gains, self.trim, self.state, self.dt_s
        if not s.initialised:
            s.r_lowpass_radps = m.r_radps
            s.h_ref_m = h_cmd_m
            s.initialised = True
        # speed -> throttle (PI)
        e_v = v_cmd_mps - m.airspeed_mps
        if g.speed_integrator:
            lim = g.speed_integral_limit_norm / g.ki_v_per_m if g.ki_v_per_m > 0 else 0.0
            s.int_v_m = _clip(s.int_v_m + e_v * dt, -lim, lim)
        thr = t.throttle_norm + g.k_v_per_mps * e_v + (g.ki_v_per_m * s.int_v_m if g.speed_integrator else 0.0)
        # altitude -> pitch attitude (PI + climb-rate damping)
        s.h_ref_m += dt / (g.altitude_cmd_tau_s + dt) * (h_cmd_m - s.h_ref_m)
        e_h = s.h_ref_m - m.altitude_m
        if g.altitude_integrator:
            lim = g.altitude_integral_limit_rad / g.ki_h_rad_per_m_s if g.ki_h_rad_per_m_s > 0 else 0.0
            s.int_h_m_s = _clip(s.int_h_m_s + e_h * dt, -lim, lim)
        d_theta = g.k_h_rad_per_m * e_h - g.k_hdot_rad_per_mps * m.climb_rate_mps
        if g.altitude_integrator:
            d_theta += g.ki_h_rad_per_m_s * s.int_h_m_s
        d_theta = _clip(d_theta, -g.theta_cmd_limit_rad, g.theta_cmd_limit_rad)
        theta_cmd = t.theta_rad + d_theta
        # pitch attitude -> elevator, pitch-rate damping
        de = t.elevator_norm - g.k_theta * (theta_cmd - m.theta_rad) + g.k_q_s * m.q_radps
        # heading -> bank -> aileron
        e_psi = math.radians(wrap_deg(math.degrees(psi_cmd_rad - m.psi_rad)))
        phi_cmd = _clip(g.k_psi * e_psi, -g.phi_cmd_limit_rad, g.phi_cmd_limit_rad)
        da = t.aileron_norm + g.k_phi * (phi_cmd - m.phi_rad) - g.k_p_s * m.p_radps
        # yaw damper on washed-out yaw rate: r_w = r - lowpass(r)
        a = dt / (g.washout_tau_s + dt)
        s.r_lowpass_radps += a * (m.r_radps - s.r_lowpass_radps)
        dr = t.rudder_norm + g.k_r_s * (m.r_radps - s.r_lowpass_radps)
        out.throttle_norm = thr
        out.elevator_norm = de
        out.aileron_norm = da
        out.rudder_norm = dr
        out.theta_cmd_rad = theta_cmd
        out.phi_cmd_rad = phi_cmd
        return out
