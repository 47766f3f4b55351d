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
    kind = "cg_shift", shift_m = 0.05                          (aft positive; moves the payload,
                                                                so Iyy grows: +24 % for these 5 cm)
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
from .. import schema as S
from ..control.signals import MEAS_INDEX
from ..errors import AircraftError, did_you_mean, field_error
from ..units import DEG_PER_RAD, M_PER_FT

N = S.Number
SEED = dict(lo=0, hi=2**31 - 1, integer=True)
TURBULENCE = S.Table(fields={
    "severity": N(S.REQUIRED, lo=1, hi=7, integer=True, doc="MIL-F-8785C probability-of-exceedance row: 3 light, "
                                                            "4 moderate, 6 severe"),
    "windspeed_20ft_mps": N(0.0, lo=0.0, hi=50.0, unit="m/s", doc="wind speed at 20 ft (the low-altitude intensity)"),
    "seed": N(0, doc="atmosphere/randomseed: the same seed, the same series", **SEED),
})
WIND = S.Table(fields={
    "north_mps": N(0.0, lo=-50.0, hi=50.0, unit="m/s", doc="steady wind towards the north"),
    "east_mps": N(0.0, lo=-50.0, hi=50.0, unit="m/s", doc="steady wind towards the east"),
    "down_mps": N(0.0, lo=-20.0, hi=20.0, unit="m/s", doc="steady wind downwards"),
})
GUST = S.Table(fields={
    "time_s": N(S.REQUIRED, lo=0.0, hi=1e6, unit="s", doc="when the gust starts: a whole number of control steps"),
    "magnitude_mps": N(S.REQUIRED, lo=0.0, hi=50.0, unit="m/s", doc="its peak"),
    "rise_s": N(1.0, lo=0.01, hi=60.0, unit="s", doc="1-cos rise"),
    "steady_s": N(2.0, lo=0.0, hi=600.0, unit="s", doc="held at its peak"),
    "fall_s": N(1.0, lo=0.01, hi=60.0, unit="s", doc="1-cos fall: at least two simulation steps (JSBSim samples it "
                                                    "at the steps; a shorter one is a drop)"),
    "direction": S.ListOf(default=[0.0, 0.0, 1.0], item=N(lo=-1e3, hi=1e3, resolution=0.0), min_len=3, max_len=3,
                          doc="body axes (x forward, z down), not all zero (only its direction counts: no resolution)"),
})
# (the order fixes which draw each channel gets: the same seed gives the same noise)
NOISE_CHANNELS = {"altitude_m": 100.0, "airspeed_mps": 20.0, "climb_rate_mps": 20.0, "alpha_rad": 0.5, "p_radps": 1.0,
                  "q_radps": 1.0, "r_radps": 1.0, "phi_rad": 0.5, "theta_rad": 0.5, "psi_rad": 0.5}
NOISE_UNITS = {"m": "m", "mps": "m/s", "rad": "rad", "radps": "rad/s"}     # the key's suffix, written out
NOISE = S.Table(fields={"seed": N(0, doc="the noise's seed", **SEED), **{
    k: N(0.0, lo=0.0, hi=hi, unit=NOISE_UNITS[k.rsplit("_", 1)[-1]],
         doc=f"standard deviation on the measured {k.rsplit('_', 1)[0].replace('_', ' ')}, drawn anew each simulation step")
    for k, hi in NOISE_CHANNELS.items()}})
DISTURBANCES = S.Table(fields={
    "turbulence": S.Table(fields=TURBULENCE.fields, omit_when_absent=True, doc="JSBSim's MIL-F-8785C (Dryden)"),
    "wind": S.Table(fields=WIND.fields, omit_when_absent=True),
    "gust": S.Table(fields=GUST.fields, omit_when_absent=True, doc="JSBSim's 1-cos gust"),
    "sensor_noise": S.Table(fields=NOISE.fields, omit_when_absent=True,
                            doc="seeded white noise on what the controllers measure (the timeseries log the truth)"),
})
# noisy channels: their index in the measurement vector
NOISE_INDEX = {k: MEAS_INDEX[k] for k in NOISE_CHANNELS}
WHEN = N(S.REQUIRED, lo=0.0, hi=1e6, unit="s",
         doc="from this time on: a whole number of control steps, at least two before duration_s")
FAULTS = {
    "elevator_effectiveness": S.Table(fields={"time_s": WHEN, "factor": N(S.REQUIRED, lo=0.0, hi=1.0, doc="what is left"),
                                             "side": S.Text("both", choices=("both", "left", "right"))}),
    "elevator_stuck": S.Table(fields={"time_s": WHEN, "side": S.Text(S.REQUIRED, choices=("left", "right"),
                                                                     doc="it freezes where it is")}),
    "cg_shift": S.Table(fields={"time_s": WHEN, "shift_m": N(S.REQUIRED, lo=-1.0, hi=1.0, unit="m",
                                                             doc="aft positive: the payload moves, so Iyy grows with it (+24 % for 5 cm on "
                                                                 "bwb_uav), and no further than half the wing span")}),
    "mass_change": S.Table(fields={"time_s": WHEN, "delta_kg": N(S.REQUIRED, lo=-1e4, hi=1e4, unit="kg",
                                                                 doc="the payload's change (the payload: the point mass "
                                                                     "named payload, else the airframe's first, such as the "
                                                                     "c172x's PILOT)")}),
    "engine_power": S.Table(fields={"time_s": WHEN, "factor": N(S.REQUIRED, lo=0.0, hi=1.0,
                                                                 doc="the fraction of the power available")}),
    "pitch_damping": S.Table(fields={"time_s": WHEN, "factor": N(S.REQUIRED, lo=0.0, hi=1.0,
                                                                  doc="Cmq times this: a loss of pitch damping")}),
}


@dataclass(frozen=True)
class Conditions:
    turbulence: dict | None = None
    wind: dict | None = None
    gust: dict | None = None
    sensor_noise: dict | None = None
    faults: tuple = field(default_factory=tuple)         # in time order
    written_at: tuple = field(default_factory=tuple)     # each one's index in the scenario's [[faults]]

    def index(self, k):
        """Where the ``k``-th fault in time order is in the scenario (``faults[index]``)."""
        return self.written_at[k] if k < len(self.written_at) else k

    @property
    def empty(self):
        return not (self.turbulence or self.wind or self.gust or self.sensor_noise or self.faults)


def parse(source, disturbances, faults):
    """Validate the ``[disturbances]`` table and the ``[[faults]]`` list of a scenario."""
    d = DISTURBANCES.validate(source, "disturbances.", disturbances or {})
    sn = d.get("sensor_noise")
    if sn is not None and not any(sn.get(k, 0.0) > 0 for k in NOISE_CHANNELS):
        raise field_error(source, "disturbances.sensor_noise", disturbances["sensor_noise"], "sets no standard deviation, so it adds no noise; "
                          f"give one of {', '.join(NOISE_CHANNELS)} above 0, or leave the table out")
    w = d.get("wind")
    if w is not None and not any(w.get(k, 0.0) != 0.0 for k in WIND.fields):
        raise field_error(source, "disturbances.wind", w, "sets no wind (every component 0), so it changes nothing; "
                          f"give one of {', '.join(WIND.fields)} other than 0, or leave the table out")
    g = d.get("gust")
    if g is not None and not g["magnitude_mps"] > 0:
        raise field_error(source, "disturbances.gust.magnitude_mps", g["magnitude_mps"],
                          "must be above 0 (a gust of 0 is no gust; leave the table out)")
    if g is not None and not any(float(x) != 0.0 for x in g["direction"]):
        raise field_error(source, "disturbances.gust.direction", g["direction"],
                          "must be a non-zero [x, y, z] in body axes (only its direction counts)")
    if g is not None:                      # only its direction counts: a part a billionth of the largest is none
        largest = max(abs(float(x)) for x in g["direction"])
        fine = next((j for j, x in enumerate(g["direction"]) if 0.0 < abs(float(x)) < 1e-9 * largest), None)
        if fine is not None:
            raise field_error(source, "disturbances.gust.direction", g["direction"],
                              f"direction[{fine}] = {g['direction'][fine]!r} is under a billionth of the largest "
                              "component, so it turns the gust by nothing; give 0 there, or a larger part")
    if not isinstance(faults, list):
        raise field_error(source, "faults", faults, "must be a list of tables ([[faults]])")
    out = []
    for k, f in enumerate(faults):
        prefix = f"faults[{k}]."
        if not isinstance(f, dict):
            raise field_error(source, prefix.rstrip("."), f, "must be a table")
        kind = f.get("kind")
        if not isinstance(kind, str) or kind not in FAULTS:
            raise field_error(source, prefix + "kind", kind, f"{did_you_mean(str(kind), FAULTS)}allowed: {', '.join(FAULTS)}")
        rest = FAULTS[kind].validate(source, prefix, {x: v for x, v in f.items() if x != "kind"})
        no_change = {"mass_change": ("delta_kg", 0.0), "cg_shift": ("shift_m", 0.0)}   # factors: below, in order
        if kind in no_change and rest[no_change[kind][0]] == no_change[kind][1]:
            key, value = no_change[kind]
            raise field_error(source, prefix + key, rest[key], f"{key} = {value:g} changes nothing: a {kind} fault "
                              "must change the aircraft; leave it out")
        if kind == "elevator_stuck" and any(o["kind"] == kind and o.get("side") == rest.get("side") for o in out):
            raise field_error(source, prefix + "side", rest.get("side"), "that elevator is stuck by an earlier fault "
                              "already; a second one changes nothing")
        out.append({"kind": kind, **rest})
        for j, other in enumerate(out[:-1]):     # the later would silently replace the earlier
            sides = {other.get("side"), rest.get("side")}
            overlap = len(sides) == 1 or "both" in sides          # "both" acts on each side too
            if other["kind"] == kind and S.same_time(other["time_s"], rest["time_s"]) and overlap:
                raise field_error(source, prefix + "time_s", rest["time_s"],
                                  f"faults[{j}] is a {kind} fault at the same time; give one")
    written_at = tuple(sorted(range(len(out)), key=lambda i: out[i]["time_s"]))
    faults = tuple(out[i] for i in written_at)
    in_force = {}                   # a factor fault sets its factor (mass and CG faults add): one that sets
    for f in faults:                # the factor already in force changes nothing
        if "factor" not in f:
            continue
        sides = ("left", "right") if f["kind"] == "elevator_effectiveness" and f.get("side", "both") == "both" else \
            (f.get("side"),) if f["kind"] == "elevator_effectiveness" else (None,)
        if all(abs(in_force.get((f["kind"], side), 1.0) - f["factor"]) < S.RESOLUTION for side in sides):
            k = out.index(f)
            raise field_error(source, f"faults[{k}].factor", f["factor"], (
                f"an earlier {f['kind']} fault has set it to {f['factor']:g} already" if any(
                    (f["kind"], side) in in_force for side in sides) else
                f"factor = {f['factor']:g} changes nothing: a {f['kind']} fault must change the aircraft") +
                ", so this one changes nothing; leave it out")
        in_force.update({(f["kind"], side): f["factor"] for side in sides})
    return Conditions(d.get("turbulence"), d.get("wind"), g, d.get("sensor_noise"), faults, written_at)


def noise_array(cond: Conditions, n_rows):
    """Seeded measurement noise, one row per simulation step, SI, in the measurement-vector order."""
    if not cond.sensor_noise:
        return None
    sn = cond.sensor_noise
    rng = np.random.default_rng(int(sn.get("seed", 0)))
    out = np.zeros((n_rows, len(MEAS_INDEX)))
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
        d = d / np.max(np.abs(d))              # scaled first: the norm of [1e-170, 0, 0] squares to 0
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


def _check_stuck_sides_logged(sim, cond, where):
    """A one-side ``elevator_stuck`` fault the log could not show is refused: on ``sim`` trimmed at
    the profile's design point, that side stuck and the command stepped, the profile's logged
    position of that side must move less than half as far as the other's. Both sides logged from
    one property, the same surface in two units (``-pos-rad`` of the left as the right), or the
    sides swapped would show the stuck surface moving. (An effectiveness fault changes the
    surface's moments, not its position: any log shows it as it is.)"""
    from ..errors import AcrcError

    sides = sorted({f["side"] for f in cond.faults if f["kind"] == "elevator_stuck" and f.get("side", "both") != "both"})
    for side in sides:
        dp = sim.profile["design_point"]
        try:
            sim.trim(float(dp["altitude_m"]), float(dp["speed_kmh"]), 0.0)
            moved = sim.elevator_moves_with_one_stuck(_prop(f"fcs/elevator-{side}-actuator/malfunction/fail_stuck",
                                                            "stuck elevator"))
        except AcrcError:                   # the design point's own trouble is named where it is designed
            continue
        this, other = (moved[0], moved[1]) if side == "left" else (moved[1], moved[0])
        if abs(this) >= 0.5 * abs(other):
            j = next(i for i, f in enumerate(cond.faults) if f["kind"] == "elevator_stuck" and f.get("side") == side)
            names = {k: sim.positions[f"elevator_{k}"].name for k in ("left", "right")}
            other_side = "right" if side == "left" else "left"
            raise AircraftError(
                f"{where}: faults[{cond.index(j)}].side = {side!r}: the log could not show that side stuck apart from "
                f"the other: with it stuck at the design point and the command stepped, surfaces.elevator_{side} "
                f"({names[side]!r}) moved {abs(this) * DEG_PER_RAD:.3g} deg and surfaces.elevator_{other_side} "
                f"({names[other_side]!r}) {abs(other) * DEG_PER_RAD:.3g} deg (the stuck side should stay, the other "
                "move); give each side the position its own actuator writes (its <output>)")


def check(sim, cond: Conditions, source=None):
    """Bad input found before anything flies: every fault's properties exist on this aircraft (by
    building the actions), the payload can lose what the mass changes take off it, and a CG shift
    keeps the payload on the airframe. ``sim`` is a scratch model: the mass and CG faults are applied
    to it. Errors name ``source`` (the scenario holding the faults) and the aircraft."""
    where = f"{source} (aircraft {sim.xml_path.stem})" if source else str(sim.xml_path)
    for j, f in enumerate(cond.faults):      # a property the fault needs: named as the scenario's field
        need = _missing_property(sim, f)
        if need is not None:
            raise AircraftError(f"{where}: faults[{cond.index(j)}].kind = {f['kind']!r}: needs the property "
                                f"{need!r}, which {sim.xml_path.name} does not have; give a fault this aircraft "
                                "models, or an aircraft that has the property")
    _check_stuck_sides_logged(sim, cond, where)
    events(sim, cond)
    i, name = payload_of(sim.xml_path)
    weight = P.pointmass_weight(i)
    payload_kg = sim.get(weight) if sim.has(weight) else 0.0
    left = payload_kg
    for j, f in enumerate(cond.faults):
        k = cond.index(j)
        if f["kind"] == "mass_change":
            left += float(f["delta_kg"])
            if left < 0:
                raise AircraftError(f"{where}: faults[{k}].delta_kg = {f['delta_kg']:.10g}: takes off more than "
                                    f"the payload ({payload_kg:.10g} kg, point mass {i}{name}); allowed down to "
                                    f"{-(left - float(f['delta_kg'])):.10g} kg")
        elif f["kind"] == "cg_shift" and payload_kg <= 0:
            raise AircraftError(f"{where}: faults[{k}].kind = 'cg_shift': needs a payload point mass with "
                                "weight, which this aircraft does not have")
    _check_payload_moves(sim, cond, where)


def payload_of(xml_path):
    """(index, ", 'NAME'") of the point mass the mass and CG faults act on: the one named "payload"
    (any case) in the aircraft's mass balance, else the first (index 0, as JSBSim numbers them in
    the XML's order: the c172x's PILOT). The mass balance is read where JSBSim reads it (moved out
    with ``file=``, its own file, after any point masses written inline), and read each time: a
    file edited in a long-lived process is read as it is now."""
    from .airframe import xml_root
    from .model_checks import section_of

    root = xml_root(xml_path)
    if root is None:
        return 0, ""
    section = section_of(xml_path, root, "mass_balance").element
    masses = section.findall("pointmass") if section is not None else []
    names = [m.get("name", "") for m in masses]
    i = next((k for k, n in enumerate(names) if n.strip().lower() == "payload"), 0)
    return i, (f", {names[i]!r}" if i < len(names) and names[i] else "")


def payload_move_m(total_kg, payload_kg, shift_m):
    """How far the payload moves for the CG to move ``shift_m``: the whole mass over the payload's."""
    return shift_m * total_kg / payload_kg


def _check_payload_moves(sim, cond, where):
    """A CG shift is flown as the payload moving, so the pitch inertia grows with it (the shipped 5 cm
    on the UAV's 3 kg of 55: the payload goes 0.92 m aft, Iyy +24 %). Here the mass and CG faults are
    applied in order to ``sim`` (a scratch model: its masses change) with JSBSim's own mass
    balance; a shift that would take the payload further than half the wing span from where it
    started (a light payload after a mass change) is refused, not flown with a vast inertia."""
    moves = [(cond.index(j), f) for j, f in enumerate(cond.faults) if f["kind"] in ("mass_change", "cg_shift")]
    if not any(f["kind"] == "cg_shift" for _, f in moves) or not sim.has(P.WINGSPAN):
        return
    i, _ = payload_of(sim.xml_path)
    x = P.pointmass_x(i)
    x0, iyy0, reach = sim.get(x), sim.get(P.IYY), 0.5 * sim.get(P.WINGSPAN)
    for k, f in moves:
        payload_kg = sim.get(P.pointmass_weight(i))
        if f["kind"] == "cg_shift" and not payload_kg > 0:
            raise AircraftError(f"{where}: faults[{k}].kind = 'cg_shift': the mass changes before it leave no payload "
                                "to move (a CG shift is flown as the payload moving); shift the CG before, or take "
                                "less payload off")
        _fault_action(sim, f)()
        sim.run_ic()                         # JSBSim's mass balance: the CG, the weight and Iyy anew
        moved = sim.get(x) - x0
        if f["kind"] == "cg_shift" and abs(moved) > reach:
            raise AircraftError(
                f"{where}: faults[{k}].shift_m = {f['shift_m']:g}: a CG shift moves the payload ({payload_kg:.3g} kg "
                f"then), which would have to go {moved:+.2f} m from where it started, beyond half the wing span "
                f"({reach:.2f} m), and raise Iyy {sim.get(P.IYY) / iyy0:.3g}-fold; shift less, or take less payload "
                "off before it")


class MissingProperty(AircraftError):
    """A fault needs a property the aircraft does not have (``name``)."""

    def __init__(self, text, name):
        super().__init__(text)
        self.name = name


def _missing_property(sim, f):
    """The first property fault ``f`` needs that the aircraft lacks (its name), or None."""
    try:
        _fault_action(sim, f)
    except MissingProperty as exc:
        return exc.name
    return None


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
        need = [P.pointmass_weight(payload_of(sim.xml_path)[0])]

        def act():
            w = sim.get(need[0]) + float(f["delta_kg"])
            if w < 0:
                raise AircraftError(f"{sim.xml_path}: mass_change delta_kg = {f['delta_kg']}: more than the payload")
            sim.set(need[0], w)
    else:  # cg_shift: move the payload so that the CG moves by shift_m
        i = payload_of(sim.xml_path)[0]
        need = [P.pointmass_weight(i), P.pointmass_x(i), P.TOTAL_WEIGHT]

        def act():
            m_p = sim.get(need[0])
            if m_p <= 0:
                raise AircraftError(f"{sim.xml_path}: cg_shift needs a payload point mass with weight")
            sim.set(need[1], sim.get(need[1]) + payload_move_m(sim.get(need[2]), m_p, float(f["shift_m"])))
    for p in need:
        if not sim.has(p):
            raise MissingProperty(f"{sim.xml_path}: fault {kind!r} needs the property {p.name!r}, which this "
                                  "aircraft does not have (see acrc_jsb/sim/disturbances.py)", p.name)
    return act
