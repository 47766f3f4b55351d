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

The law is written once, :func:`autopilot_law`, on an ``AUTOPILOT`` record (gains, trim, state
and outputs by name); the compiled control step (:mod:`acrc_jsb.control.step`) and
:class:`BaselineAutopilot` both call it.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace

import numpy as np

from .. import schema as S
from .jit import arg, njit, records
from .signals import COMMAND, MEAS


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

    def with_overrides(self, overrides, source="gains", prefix=""):
        """These gains with ``overrides`` laid over them, each checked against :data:`GAIN_SCHEMA`
        (errors read ``source: prefix + key = value: what is allowed``)."""
        from ..errors import ScenarioError

        checked = GAIN_SCHEMA.validate(source, prefix, overrides, fill=False, cls=ScenarioError)
        out = replace(self, **checked)
        for switch, needs in (("altitude_integrator", ("ki_h_rad_per_m_s", "altitude_integral_limit_rad")),
                              ("speed_integrator", ("ki_v_per_m", "speed_integral_limit_norm"))):
            given = [k for k in needs if k in checked]
            if getattr(out, switch) is False and given:     # the integrator is off (here or under these): its
                where = "" if switch in checked else " (in the gains these are laid over)"   # gains do nothing
                raise ScenarioError(f"{source}: {prefix}{given[0]} = {checked[given[0]]!r}: acts on the integrator "
                                    f"that {switch} = false{where} switches off; leave it out")
        for gain, limit in (("ki_h_rad_per_m_s", "altitude_integral_limit_rad"), ("ki_v_per_m", "speed_integral_limit_norm")):
            if limit in checked and getattr(out, gain) == 0.0:     # a bound on an integral that is never added
                where = "" if gain in checked else " (in the gains these are laid over)"
                raise ScenarioError(f"{source}: {prefix}{limit} = {checked[limit]!r}: bounds an integrator whose gain "
                                    f"{gain} is 0{where}, so it changes nothing; leave it out")
        # a filter, a limit or an outer loop's gain on a path whose every gain is 0 (autopilot_law): the
        # bank command reaches the ailerons through k_phi alone, the pitch command the elevator through
        # k_theta alone
        ki_h = ("ki_h_rad_per_m_s",) if out.altitude_integrator else ()
        altitude_loop = ("k_h_rad_per_m", "ki_h_rad_per_m_s", "k_hdot_rad_per_mps", "altitude_cmd_tau_s",
                         "theta_cmd_limit_rad", "altitude_integral_limit_rad")
        for shapers, gains in ((("washout_tau_s",), ("k_r_s",)), (("phi_cmd_limit_rad",), ("k_psi",)),
                               (("k_psi", "phi_cmd_limit_rad"), ("k_phi",)),
                               (("altitude_cmd_tau_s",), ("k_h_rad_per_m", *ki_h)),
                               (("theta_cmd_limit_rad",), ("k_h_rad_per_m", "k_hdot_rad_per_mps", *ki_h)),
                               (altitude_loop, ("k_theta",))):
            given = [k for k in shapers if k in checked and k not in gains]
            if given and all(getattr(out, g) == 0.0 for g in gains):
                shaper = given[0]
                where = "" if all(g in checked for g in gains) else " (with the gains these are laid over)"
                raise ScenarioError(f"{source}: {prefix}{shaper} = {checked[shaper]!r}: shapes a path whose "
                                    f"gain{'s' if len(gains) > 1 else ''} {', '.join(gains)} "
                                    f"{'are' if len(gains) > 1 else 'is'} 0{where}, so it changes nothing; leave it out")
        return out

    def open_loops(self):
        """{command: the gains at 0 that keep it from every surface} for each command of
        :func:`autopilot_law` that reaches none: the airspeed through the throttle (``k_v_per_mps``
        or the integrator), the altitude through the pitch command and ``k_theta``, the heading
        through the bank command and ``k_phi``. A step in such a command would command nothing."""
        out = {}
        if self.k_v_per_mps == 0.0 and not (self.speed_integrator and self.ki_v_per_m != 0.0):
            out["speed"] = "k_v_per_mps" + (" and ki_v_per_m" if self.speed_integrator else "")
        if self.k_theta == 0.0:
            out["altitude"] = "k_theta"
        elif self.k_h_rad_per_m == 0.0 and not (self.altitude_integrator and self.ki_h_rad_per_m_s != 0.0):
            out["altitude"] = "k_h_rad_per_m" + (" and ki_h_rad_per_m_s" if self.altitude_integrator else "")
        if self.k_phi == 0.0 or self.k_psi == 0.0:
            out["heading"] = "k_phi" if self.k_phi == 0.0 else "k_psi"
        return out


# Bounds on the gains. A loop gain may have either sign (an automatic design for another airframe
# may flip one where its control convention is the opposite); beyond +-1000 it saturates its
# command at a thousandth of a unit of error, which no loop of this kind is designed to do. Time
# constants are positive and at most 1000 s (longer than any flight the harness flies); angle
# limits at most 90 deg; the speed integrator's share of the throttle at most its whole range.
GAIN_LIMIT = 1000.0


def _gain(unit, doc):
    return S.Number(lo=-GAIN_LIMIT, hi=GAIN_LIMIT, unit=unit, doc=doc)


def _positive(hi, unit, doc):
    return S.Number(lo=0.0, above=True, hi=hi, unit=unit, doc=doc)


def _gain_schema():
    fields_ = {
        "k_v_per_mps": _gain("1/(m/s)", "throttle per m/s of speed error"),
        "ki_v_per_m": _gain("1/m", "throttle per m of integrated speed error"),
        "k_h_rad_per_m": _gain("rad/m", "pitch command per m of altitude error"),
        "ki_h_rad_per_m_s": _gain("rad/(m s)", "pitch command per m s of integrated altitude error"),
        "k_hdot_rad_per_mps": _gain("rad/(m/s)", "pitch command per m/s of climb rate"),
        "altitude_cmd_tau_s": _positive(1000.0, "s", "time constant of the first-order prefilter on the altitude command"),
        "k_theta": _gain("1/rad", "elevator (norm) per rad of pitch error"),
        "k_q_s": _gain("s/rad", "elevator (norm) per rad/s of pitch rate"),
        "k_psi": _gain("rad/rad", "bank command (rad) per rad of heading error"),
        "k_phi": _gain("1/rad", "aileron (norm) per rad of bank error"),
        "k_p_s": _gain("s/rad", "aileron (norm) per rad/s of roll rate"),
        "k_r_s": _gain("s/rad", "rudder (norm) per rad/s of washed-out yaw rate"),
        "washout_tau_s": _positive(1000.0, "s", "yaw-damper washout time constant"),
        "theta_cmd_limit_rad": _positive(math.pi / 2, "rad", "|theta_cmd - theta0|, the pitch command's limit about the trim"),
        "phi_cmd_limit_rad": _positive(math.pi / 2, "rad", "|phi_cmd|, the bank command's limit"),
        "altitude_integrator": S.Boolean(doc="integral action in the altitude loop"),
        "speed_integrator": S.Boolean(doc="integral action in the speed loop"),
        "altitude_integral_limit_rad": _positive(
            math.pi / 2, "rad", "anti-windup: the altitude integrator's contribution is held within +-this (of pitch)"),
        "speed_integral_limit_norm": _positive(
            1.0, "norm", "anti-windup: the speed integrator's contribution is held within +-this (of throttle)"),
    }
    defaults = BaselineGains()
    return S.Table(fields={k: replace(f, default=getattr(defaults, k)) for k, f in fields_.items()},
                   doc="the baseline autopilot's gains (BaselineGains)")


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



GAIN_FIELDS = tuple(f.name for f in fields(BaselineGains))
TRIM_FIELDS = ("theta0_rad", "elevator0_norm", "aileron0_norm", "rudder0_norm", "throttle0_norm")
STATE_FIELDS = ("int_h_m_s", "int_v_m", "h_ref_m", "r_lowpass_radps", "initialised")
OUTPUT_FIELDS = ("throttle_norm", "elevator_norm", "aileron_norm", "rudder_norm", "theta_cmd_rad", "phi_cmd_rad")
# gains (booleans as 1.0 / 0.0), the design trim, the step, the autopilot's own states, its outputs
AUTOPILOT = np.dtype([(n, np.float64) for n in GAIN_FIELDS + TRIM_FIELDS + ("dt_s",) + STATE_FIELDS + OUTPUT_FIELDS])


@njit
def _clip(x, lo, hi):
    return lo if x < lo else hi if x > hi else x


@njit
def autopilot_law(ap_rec, m_rec, cmd_rec):
    """One control period of the baseline (the laws of the module docstring), outputs in ``ap``.

    ``ap_rec``: AUTOPILOT record (gains, trim, state, outputs); ``m_rec``: what it measures (MEAS);
    ``cmd_rec``: the altitude, airspeed and heading commands (COMMAND).
    """
    ap = ap_rec[0]
    m = m_rec[0]
    cmd = cmd_rec[0]
    dt = ap.dt_s
    if ap.initialised == 0.0:
        ap.r_lowpass_radps = m.r_radps
        ap.h_ref_m = cmd.altitude_m
        ap.initialised = 1.0
    # speed -> throttle (PI), the integrator clamped so that its contribution stays bounded
    e_v = cmd.airspeed_mps - m.airspeed_mps
    thr = ap.throttle0_norm + ap.k_v_per_mps * e_v
    if ap.speed_integrator != 0.0:
        lim = ap.speed_integral_limit_norm / abs(ap.ki_v_per_m) if ap.ki_v_per_m != 0.0 else 0.0
        ap.int_v_m = _clip(ap.int_v_m + e_v * dt, -lim, lim)
        thr += ap.ki_v_per_m * ap.int_v_m
    # altitude -> pitch attitude (PI on the prefiltered command, climb-rate damping)
    ap.h_ref_m += dt / (ap.altitude_cmd_tau_s + dt) * (cmd.altitude_m - ap.h_ref_m)
    e_h = ap.h_ref_m - m.altitude_m
    d_theta = ap.k_h_rad_per_m * e_h - ap.k_hdot_rad_per_mps * m.climb_rate_mps
    if ap.altitude_integrator != 0.0:
        lim = ap.altitude_integral_limit_rad / abs(ap.ki_h_rad_per_m_s) if ap.ki_h_rad_per_m_s != 0.0 else 0.0
        ap.int_h_m_s = _clip(ap.int_h_m_s + e_h * dt, -lim, lim)
        d_theta += ap.ki_h_rad_per_m_s * ap.int_h_m_s
    d_theta = _clip(d_theta, -ap.theta_cmd_limit_rad, ap.theta_cmd_limit_rad)
    theta_cmd = ap.theta0_rad + d_theta
    # pitch attitude -> elevator, pitch-rate damping (positive elevator is nose down)
    de = ap.elevator0_norm - ap.k_theta * (theta_cmd - m.theta_rad) + ap.k_q_s * m.q_radps
    # heading -> bank -> aileron, the heading error wrapped to [-180, 180) deg
    e_psi = math.radians((math.degrees(cmd.heading_rad - m.psi_rad) + 180.0) % 360.0 - 180.0)
    phi_cmd = _clip(ap.k_psi * e_psi, -ap.phi_cmd_limit_rad, ap.phi_cmd_limit_rad)
    da = ap.aileron0_norm + ap.k_phi * (phi_cmd - m.phi_rad) - ap.k_p_s * m.p_radps
    # yaw damper on washed-out yaw rate: r_w = r - lowpass(r)
    ap.r_lowpass_radps += dt / (ap.washout_tau_s + dt) * (m.r_radps - ap.r_lowpass_radps)
    dr = ap.rudder0_norm + ap.k_r_s * (m.r_radps - ap.r_lowpass_radps)
    ap.throttle_norm = thr
    ap.elevator_norm = de
    ap.aileron_norm = da
    ap.rudder_norm = dr
    ap.theta_cmd_rad = theta_cmd
    ap.phi_cmd_rad = phi_cmd


def pack(gains: BaselineGains, trim: DesignTrim, dt_s, out=None):
    """Fill an AUTOPILOT record (a fresh one, or ``out``) with the gains and trim; states zeroed."""
    rec = records(AUTOPILOT) if out is None else out
    r = rec[0]
    for name in GAIN_FIELDS:
        setattr(r, name, float(getattr(gains, name)))
    for name, value in zip(TRIM_FIELDS, (trim.theta_rad, trim.elevator_norm, trim.aileron_norm, trim.rudder_norm,
                                         trim.throttle_norm)):
        setattr(r, name, value)
    r.dt_s = dt_s
    for name in STATE_FIELDS + OUTPUT_FIELDS:
        setattr(r, name, 0.0)
    return rec


class BaselineAutopilot:
    """The fixed-gain classical autopilot as an object: gains, trim and its AUTOPILOT record.

    :meth:`step` runs :func:`autopilot_law` once from Python (the runner's compiled step calls the
    same law on its own copy of the record).
    """

    def __init__(self, gains: BaselineGains, trim: DesignTrim, dt_s):
        self.gains, self.trim, self.dt_s = gains, trim, float(dt_s)
        self.record = pack(gains, trim, self.dt_s)
        self._m = records(MEAS)
        self._cmd = records(COMMAND)

    def reset(self):
        pack(self.gains, self.trim, self.dt_s, self.record)

    def step(self, measurements, altitude_cmd_m, airspeed_cmd_mps, heading_cmd_rad):
        """One control period from a mapping of measurements (MEAS names, SI); returns the outputs."""
        m = self._m[0]
        for name in MEAS.names:
            setattr(m, name, float(measurements.get(name, 0.0)))
        c = self._cmd[0]
        c.altitude_m, c.airspeed_mps, c.heading_rad = altitude_cmd_m, airspeed_cmd_mps, heading_cmd_rad
        autopilot_law(arg(self.record), arg(self._m), arg(self._cmd))
        r = self.record[0]
        return {name: float(getattr(r, name)) for name in OUTPUT_FIELDS}


GAIN_SCHEMA = _gain_schema()           # one declaration of every gain: type, unit, range, default, meaning
