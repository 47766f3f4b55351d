"""Disturbances and faults of a scenario: what is set at the start and what happens at given times.

Scenario keys (all optional):

    [disturbances]
    turbulence = { severity = 4, windspeed_20ft_mps = 15.0, seed = 1 }
        JSBSim's MIL-F-8785C (Dryden) turbulence, ``atmosphere/turb-type`` 3; severity 1-7 is the
        probability-of-exceedance row (3 light, 4 moderate, 6 severe), the wind speed at 20 ft sets
        the low-altitude intensity; seed: ``atmosphere/randomseed`` (same seed, same series).
    wind = { north_mps = 0.0, east_mps = 0.0, down_mps = 0.0 }      steady wind
    gust = { time_s = 20.0, magnitude_mps = 5.0, rise_s = 1.0, steady_s = 2.0, fall_s = 1.0,
             direction = [0.0, 0.0, 1.0] }
        JSBSim's 1-cos gust, in body axes (x forward, z down), from time_s
    sensor_noise = { seed = 1, altitude_m = 0.5, airspeed_mps = 0.3, climb_rate_mps = 0.1,
                     alpha_rad = 0.002, q_radps = 0.005, theta_rad = 0.002, p_radps = 0.005,
                     r_radps = 0.005, phi_rad = 0.002, psi_rad = 0.002 }
        seeded white Gaussian noise (standard deviations) on what the controllers measure; the
        timeseries log the true state

    [[faults]]             from time_s on
    kind = "elevator_effectiveness", factor = 0.5, side = "both" | "left" | "right"
    kind = "elevator_stuck", side = "left" | "right"          (the actuator freezes where it is)
    kind = "cg_shift", shift_m = 0.05                          (aft positive; moves the payload)
    kind = "mass_change", delta_kg = -3.0                      (the payload)
    kind = "engine_power", factor = 0.5                        (fraction of the power available)
    kind = "pitch_damping", factor = 0.3                       (Cmq times this: a loss of pitch damping)

Faults act through properties the airframe must have: ``fault/elevator-<side>-effectiveness``,
``fault/engine-power-factor`` and ``fault/pitch-damping-factor`` (declared by
``systems/split_surface_actuators.xml``), the
actuators' ``fcs/elevator-<side>-actuator/malfunction/fail_stuck``, and the first point mass; an
airframe without them is told so when the run starts.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from . import properties as P
from ..errors import AircraftError, field_error, unknown_key
from ..units import M_PER_FT

_NUM = (int, float)
TURBULENCE = {"severity": (1, 7), "windspeed_20ft_mps": (0.0, 50.0), "seed": (0, 2**31 - 1)}
WIND = {"north_mps": (-50.0, 50.0), "east_mps": (-50.0, 50.0), "down_mps": (-20.0, 20.0)}
GUST = {"time_s": (0.0, 1e6), "magnitude_mps": (0.0, 50.0), "rise_s": (0.01, 60.0), "steady_s": (0.0, 600.0),
        "fall_s": (0.01, 60.0), "direction": None}
NOISE = {"seed": (0, 2**31 - 1), "altitude_m": (0, 100), "airspeed_mps": (0, 20), "climb_rate_mps": (0, 20),
         "alpha_rad": (0, 0.5), "q_radps": (0, 1), "theta_rad": (0, 0.5), "p_radps": (0, 1), "r_radps": (0, 1),
         "phi_rad": (0, 0.5), "psi_rad": (0, 0.5)}
# noisy channels: their index in the measurement vector (acrc_jsb.properties.STATE order)
NOISE_INDEX = {"altitude_m": 0, "airspeed_mps": 1, "climb_rate_mps": 2, "alpha_rad": 3, "p_radps": 5, "q_radps": 6,
               "r_radps": 7, "phi_rad": 8, "theta_rad": 9, "psi_rad": 10}
FAULTS = {
    "elevator_effectiveness": {"time_s": (0.0, 1e6), "factor": (0.0, 1.0), "side": ("both", "left", "right")},
    "elevator_stuck": {"time_s": (0.0, 1e6), "side": ("left", "right")},
    "cg_shift": {"time_s": (0.0, 1e6), "shift_m": (-1.0, 1.0)},
    "mass_change": {"time_s": (0.0, 1e6), "delta_kg": (-1e4, 1e4)},
    "engine_power": {"time_s": (0.0, 1e6), "factor": (0.0, 1.0)},
    "pitch_damping": {"time_s": (0.0, 1e6), "factor": (0.0, 1.0)},
}
LB_PER_KG = 2.2046226218
IN_PER_M = 1.0 / 0.0254


def _check(source, prefix, table, schema, required=()):
    if not isinstance(table, dict):
        raise field_error(source, prefix.rstrip("."), table, "must be a table")
    for k, v in table.items():
        if k not in schema:
            raise unknown_key(source, prefix + k, v, schema)
        rng = schema[k]
        if rng is None and k != "direction":
            if not isinstance(v, dict):
                raise field_error(source, prefix + k, v, "must be a table, for example { key = value }")
            continue
        if k == "direction":
            if not (isinstance(v, list) and len(v) == 3 and all(isinstance(x, _NUM) and not isinstance(x, bool) for x in v)
                    and any(v)):
                raise field_error(source, prefix + k, v, "must be a non-zero [x, y, z] in body axes")
        elif isinstance(rng, tuple) and rng and isinstance(rng[0], str):
            if v not in rng:
                raise field_error(source, prefix + k, v, f"allowed: {', '.join(rng)}")
        else:
            if isinstance(v, bool) or not isinstance(v, _NUM) or not np.isfinite(v):
                raise field_error(source, prefix + k, v, "must be a number")
            if not rng[0] <= v <= rng[1]:
                raise field_error(source, prefix + k, v, f"allowed {rng[0]:g} to {rng[1]:g}")
            if k in ("seed", "severity") and int(v) != v:
                raise field_error(source, prefix + k, v, "must be a whole number")
    for k in required:
        if k not in table:
            raise field_error(source, prefix + k, None, "is required")
    return table


@dataclass(frozen=True)
class Conditions:
    turbulence: dict | None = None
    wind: dict | None = None
    gust: dict | None = None
    sensor_noise: dict | None = None
    faults: tuple = field(default_factory=tuple)

    @property
    def empty(self):
        return not (self.turbulence or self.wind or self.gust or self.sensor_noise or self.faults)


def parse(source, disturbances, faults):
    """Validate the ``[disturbances]`` table and the ``[[faults]]`` list of a scenario."""
    d = _check(source, "disturbances.", disturbances or {},
               {"turbulence": None, "wind": None, "gust": None, "sensor_noise": None})
    turb = _check(source, "disturbances.turbulence.", d["turbulence"], TURBULENCE, ("severity",)) if "turbulence" in d else None
    wind = _check(source, "disturbances.wind.", d["wind"], WIND) if "wind" in d else None
    gust = _check(source, "disturbances.gust.", d["gust"], GUST, ("time_s", "magnitude_mps")) if "gust" in d else None
    noise = _check(source, "disturbances.sensor_noise.", d["sensor_noise"], NOISE) if "sensor_noise" in d else None
    if not isinstance(faults, list):
        raise field_error(source, "faults", faults, "must be a list of tables ([[faults]])")
    out = []
    for k, f in enumerate(faults):
        prefix = f"faults[{k}]."
        if not isinstance(f, dict):
            raise field_error(source, prefix.rstrip("."), f, "must be a table")
        kind = f.get("kind")
        if kind not in FAULTS:
            raise field_error(source, prefix + "kind", kind, f"allowed: {', '.join(FAULTS)}")
        rest = {x: v for x, v in f.items() if x != "kind"}
        req = [x for x in FAULTS[kind] if x != "side" or kind == "elevator_stuck"]
        _check(source, prefix, rest, FAULTS[kind], req if kind != "elevator_effectiveness" else ("time_s", "factor"))
        out.append({"kind": kind, **rest})
    return Conditions(turb, wind, gust, noise, tuple(sorted(out, key=lambda f: f["time_s"])))


def noise_array(cond: Conditions, n_rows):
    """Seeded measurement noise, one row per simulation step, SI, in the measurement-vector order."""
    if not cond.sensor_noise:
        return None
    sn = cond.sensor_noise
    rng = np.random.default_rng(int(sn.get("seed", 0)))
    out = np.zeros((n_rows, 18))
    for name, col in NOISE_INDEX.items():       # fixed order: the same seed gives the same noise
        std = float(sn.get(name, 0.0))
        draw = rng.standard_normal(n_rows)
        if std > 0:
            out[:, col] = std * draw
    return out


def _prop(name, what):
    return P.Prop(name, "-", "-", 1.0, what)


def start(sim, cond: Conditions):
    """Set what holds from t = 0 (after the trim): turbulence and steady wind."""
    if cond.turbulence:
        t = cond.turbulence
        sim.set(_prop("atmosphere/randomseed", "turbulence seed"), float(t.get("seed", 0)))
        sim.set(_prop("atmosphere/turb-type", "turbulence model"), 3.0)
        sim.set(_prop("atmosphere/turbulence/milspec/windspeed_at_20ft_AGL-fps", "wind at 20 ft"),
                float(t.get("windspeed_20ft_mps", 0.0)) / M_PER_FT)
        sim.set(_prop("atmosphere/turbulence/milspec/severity", "severity"), float(t["severity"]))
    if cond.wind:
        w = cond.wind
        for key, prop in (("north_mps", "atmosphere/wind-north-fps"), ("east_mps", "atmosphere/wind-east-fps"),
                          ("down_mps", "atmosphere/wind-down-fps")):
            sim.set(_prop(prop, "steady wind"), float(w.get(key, 0.0)) / M_PER_FT)


def events(sim, cond: Conditions):
    """The timed actions of a run: a sorted list of (time_s, function)."""
    out = []
    if cond.gust:
        g = cond.gust
        d = np.asarray(g.get("direction", [0.0, 0.0, 1.0]), float)
        d = d / np.linalg.norm(d)

        def gust(g=g, d=d):
            for name, v in (("startup-duration-sec", g.get("rise_s", 1.0)), ("steady-duration-sec", g.get("steady_s", 2.0)),
                            ("end-duration-sec", g.get("fall_s", 1.0)),
                            ("magnitude-ft_sec", g["magnitude_mps"] / M_PER_FT), ("frame", 1.0),
                            ("X-velocity-ft_sec", d[0]), ("Y-velocity-ft_sec", d[1]), ("Z-velocity-ft_sec", d[2])):
                sim.set(_prop(f"atmosphere/cosine-gust/{name}", "1-cos gust"), float(v))
            sim.set(_prop("atmosphere/cosine-gust/start", "1-cos gust"), 1.0)
        out.append((float(g["time_s"]), gust))
    for f in cond.faults:
        out.append((float(f["time_s"]), _fault_action(sim, f)))
    return sorted(out, key=lambda e: e[0])


def _fault_action(sim, f):
    kind = f["kind"]
    need = []
    if kind == "elevator_effectiveness":
        sides = ("left", "right") if f.get("side", "both") == "both" else (f["side"],)
        need = [_prop(f"fault/elevator-{s}-effectiveness", "elevator effectiveness") for s in sides]

        def act():
            for p in need:
                sim.set(p, float(f["factor"]))
    elif kind == "elevator_stuck":
        need = [_prop(f"fcs/elevator-{f['side']}-actuator/malfunction/fail_stuck", "stuck elevator")]

        def act():
            sim.set(need[0], 1.0)
    elif kind in ("engine_power", "pitch_damping"):
        need = [_prop("fault/engine-power-factor" if kind == "engine_power" else "fault/pitch-damping-factor",
                      "engine power available" if kind == "engine_power" else "pitch damping")]

        def act():
            sim.set(need[0], float(f["factor"]))
    elif kind == "mass_change":
        need = [_prop("inertia/pointmass-weight-lbs[0]", "payload weight")]

        def act():
            w = sim.get(need[0]) + float(f["delta_kg"]) * LB_PER_KG
            if w < 0:
                raise AircraftError(f"{sim.xml_path}: mass_change delta_kg = {f['delta_kg']}: more than the payload")
            sim.set(need[0], w)
    else:  # cg_shift: move the payload so that the CG moves by shift_m
        need = [_prop("inertia/pointmass-weight-lbs[0]", "payload weight"),
                _prop("inertia/pointmass-location-X-inches[0]", "payload position"),
                _prop("inertia/weight-lbs", "total weight")]

        def act():
            m_total, m_p = sim.get(need[2]), sim.get(need[0])
            if m_p <= 0:
                raise AircraftError(f"{sim.xml_path}: cg_shift needs a payload point mass with weight")
            sim.set(need[1], sim.get(need[1]) + float(f["shift_m"]) * IN_PER_M * m_total / m_p)
    for p in need:
        if not sim.has(p):
            raise AircraftError(f"{sim.xml_path}: fault {kind!r} needs the property {p.name!r}, which this "
                                "aircraft does not have (see acrc_jsb/disturbances.py)")
    return act
