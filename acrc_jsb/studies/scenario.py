"""Scenarios: one declarative TOML file per case, read with the standard library and validated.

A scenario names the aircraft, the rates, the duration, the design point of the baseline, the
initial condition (trimmed there), a schedule of commands and the controllers to fly. Every
problem is reported as ``file: field = value: what is allowed`` (:class:`ScenarioError`).
"""
from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

from ..errors import AcrcError, ScenarioError, did_you_mean, field_error, unknown_key

SCENARIO_DIR = Path(__file__).resolve().parents[2] / "scenarios"
CONTROLLERS = ("baseline", "acrc", "nn")


@dataclass(frozen=True)
class FlightPoint:
    altitude_m: float
    speed_kmh: float
    heading_deg: float = 0.0


@dataclass(frozen=True)
class CommandStep:
    """From ``time_s`` on, the named commands take these values (None: unchanged)."""

    time_s: float
    altitude_m: float | None = None
    speed_kmh: float | None = None
    heading_deg: float | None = None


@dataclass(frozen=True)
class Scenario:
    name: str
    source: str
    description: str
    aircraft: str
    aircraft_dir: str | None
    sim_hz: float
    control_hz: float
    duration_s: float
    design_point: FlightPoint
    initial: FlightPoint
    commands: tuple[CommandStep, ...]
    controllers: tuple[str, ...]
    settings: dict = field(default_factory=dict)   # per controller: its [controllers.NAME] table
    profile: dict = field(default_factory=dict)    # the airframe's profile (acrc_jsb.airframe)
    conditions: object = None                       # disturbances and faults (acrc_jsb.disturbances)

    @property
    def dt_s(self):
        return 1.0 / self.sim_hz

    @property
    def steps_per_control(self):
        return int(round(self.sim_hz / self.control_hz))


# --- the schema -----------------------------------------------------------------------------------
# field: (type, lower, upper, required). Bounds are inclusive; None means unbounded.
_NUM = (int, float)
_TOP = {
    "name": (str, None, None, False),
    "description": (str, None, None, False),
    "aircraft": (str, None, None, False),
    "aircraft_dir": (str, None, None, False),
    "duration_s": (_NUM, 0.1, 36000.0, True),
    "rates": (dict, None, None, False),
    "design_point": (dict, None, None, False),
    "initial": (dict, None, None, True),
    "commands": (list, None, None, False),
    "controllers": (dict, None, None, False),
    "disturbances": (dict, None, None, False),
    "faults": (list, None, None, False),
}
_RATES = {"sim_hz": (_NUM, 20.0, 1000.0, False), "control_hz": (_NUM, 1.0, 1000.0, False)}
_POINT = {"altitude_m": (_NUM, -400.0, 20000.0, True), "speed_kmh": (_NUM, 1.0, 3000.0, True),
          "heading_deg": (_NUM, -360.0, 360.0, False)}
# Conditions and commands may be stated absolutely (altitude_m, speed_kmh) or relative to the
# airframe's design point (altitude_offset_m, speed_factor), so any airframe can fly a case.
_RELATIVE = {"altitude_offset_m": (_NUM, -5000.0, 20000.0, False), "speed_factor": (_NUM, 0.1, 10.0, False)}
_INITIAL = {**{k: (t, lo, hi, False) for k, (t, lo, hi, _) in _POINT.items()}, **_RELATIVE}
_COMMAND = {"time_s": (_NUM, 0.0, None, True), "altitude_m": (_NUM, -400.0, 20000.0, False),
            "speed_kmh": (_NUM, 1.0, 3000.0, False), "heading_deg": (_NUM, -360.0, 360.0, False), **_RELATIVE}
_CONTROLLERS = {"run": (list, None, None, False), **{c: (dict, None, None, False) for c in CONTROLLERS}}


def _type_name(t):
    if t is _NUM:
        return "a number"
    return {str: "a string", dict: "a table", list: "a list", bool: "true or false"}.get(t, str(t))


def check_table(source, prefix, table, schema):
    """Check keys, types and bounds of one TOML table against ``schema``; return it."""
    if not isinstance(table, dict):
        raise field_error(source, prefix.rstrip("."), table, "must be a table")
    for key, val in table.items():
        if key not in schema:
            raise unknown_key(source, prefix + key, val, schema, allowed="allowed keys")
        typ, lo, hi, _ = schema[key]
        if typ is _NUM:
            if isinstance(val, bool) or not isinstance(val, _NUM):
                raise field_error(source, prefix + key, val, "must be a number")
            if not math.isfinite(val):
                raise field_error(source, prefix + key, val, "must be finite")
            if (lo is not None and val < lo) or (hi is not None and val > hi):
                raise field_error(source, prefix + key, val,
                                  f"allowed {format(lo, 'g') if lo is not None else '-inf'} to "
                                  f"{format(hi, 'g') if hi is not None else 'inf'}")
        elif not isinstance(val, typ) or (typ is not bool and isinstance(val, bool)):
            raise field_error(source, prefix + key, val, f"must be {_type_name(typ)}")
    for key, (_, _, _, required) in schema.items():
        if required and key not in table:
            raise field_error(source, prefix + key, None, "is required")
    return table


def resolve(name_or_path):
    """A scenario by name (``scenarios/NAME.toml``) or by path."""
    p = Path(name_or_path)
    if p.suffix == ".toml" or p.exists():
        if not p.is_file():
            raise ScenarioError(f"{p}: scenario = {str(name_or_path)!r}: no such file")
        return p
    cand = SCENARIO_DIR / f"{name_or_path}.toml"
    if not cand.is_file():
        known = list_scenarios()
        hint = did_you_mean(name_or_path, known)
        raise ScenarioError(f"{SCENARIO_DIR}: scenario = {str(name_or_path)!r}: no such scenario; "
                            f"{hint}allowed: {', '.join(known)} or a path to a .toml file")
    return cand


def with_duration(sc, duration_s):
    """The scenario flown for ``duration_s`` (the command line's --duration-s), events beyond it dropped."""
    import dataclasses

    if not (isinstance(duration_s, (int, float)) and math.isfinite(duration_s) and 0.1 <= duration_s <= 36000):
        raise ScenarioError(f"{sc.source}: --duration-s = {duration_s!r}: allowed 0.1 to 36000")
    faults = tuple(f for f in sc.conditions.faults if f["time_s"] <= duration_s)
    return dataclasses.replace(sc, duration_s=float(duration_s),
                               commands=tuple(c for c in sc.commands if c.time_s <= duration_s),
                               conditions=dataclasses.replace(sc.conditions, faults=faults))


def default_intervals(profile, design):
    """Chebyshev (and network) input intervals from the profile: Vt and q; Vt defaults to
    0.6 to 1.4 times the design speed."""
    vt = profile["chebyshev"]["vt_mps"]
    if vt is None:
        v = design.speed_kmh / 3.6
        vt = [0.6 * v, 1.4 * v]
    return [list(map(float, vt)), list(map(float, profile["chebyshev"]["q_radps"]))]


def list_scenarios():
    return sorted(p.stem for p in SCENARIO_DIR.glob("*.toml"))


def _resolve(source, prefix, table, design, need):
    """Absolute or design-point-relative altitude and speed of a table (None where absent)."""
    out = {}
    for abs_key, rel_key, rel in (("altitude_m", "altitude_offset_m", lambda v: design.altitude_m + v),
                                  ("speed_kmh", "speed_factor", lambda v: design.speed_kmh * v)):
        if abs_key in table and rel_key in table:
            raise field_error(source, prefix + rel_key, table[rel_key], f"give {abs_key} or {rel_key}, not both")
        if abs_key in table:
            out[abs_key] = float(table[abs_key])
        elif rel_key in table:
            out[abs_key] = round(float(rel(table[rel_key])), 9)
        elif need:
            raise field_error(source, prefix + abs_key, None, f"is required (or {rel_key})")
        else:
            out[abs_key] = None
    return out


def _point(source, prefix, table):
    check_table(source, prefix, table, _POINT)
    return FlightPoint(float(table["altitude_m"]), float(table["speed_kmh"]), float(table.get("heading_deg", 0.0)))


def load(name_or_path, controllers=None, aircraft=None, aircraft_dir=None):
    """Read and validate a scenario; ``controllers``, ``aircraft`` and ``aircraft_dir`` override it."""
    path = resolve(name_or_path)
    source = str(path)
    try:
        doc = tomllib.loads(path.read_text(encoding="utf-8"))
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(f"{source}: not valid TOML: {exc}") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ScenarioError(f"{source}: cannot be read: {exc}") from None
    return from_document(doc, source, default_name=path.stem, controllers=controllers, aircraft=aircraft,
                         aircraft_dir=aircraft_dir)


def from_document(doc, source="<scenario>", default_name="scenario", controllers=None, aircraft=None,
                  aircraft_dir=None):
    check_table(source, "", doc, _TOP)
    rates = check_table(source, "rates.", doc.get("rates", {}), _RATES)
    sim_hz = float(rates.get("sim_hz", 100.0))
    control_hz = float(rates.get("control_hz", sim_hz))
    ratio = sim_hz / control_hz
    if abs(ratio - round(ratio)) > 1e-9 or round(ratio) < 1:
        raise field_error(source, "rates.control_hz", control_hz,
                          f"sim_hz ({sim_hz:g}) must be a whole multiple of control_hz")
    from ..sim import airframe as AF

    ac_name = aircraft if aircraft is not None else str(doc.get("aircraft", "bwb_uav"))
    ac_dir = aircraft_dir if aircraft_dir is not None else doc.get("aircraft_dir")
    try:
        af = AF.find(ac_name, ac_dir)
    except AcrcError as exc:
        raise ScenarioError(f"{source}: aircraft = {ac_name!r}: {exc}") from None
    if "design_point" in doc:
        design = _point(source, "design_point.", doc["design_point"])
    else:
        d = af.design_point
        design = FlightPoint(float(d["altitude_m"]), float(d["speed_kmh"]), 0.0)
    check_table(source, "initial.", doc["initial"], _INITIAL)
    ini = _resolve(source, "initial.", doc["initial"], design, need=True)
    initial = FlightPoint(ini["altitude_m"], ini["speed_kmh"], float(doc["initial"].get("heading_deg", 0.0)))
    duration = float(doc["duration_s"])
    steps = []
    raw = doc.get("commands", [])
    for k, item in enumerate(raw):
        check_table(source, f"commands[{k}].", item, _COMMAND)
        if float(item["time_s"]) > duration:
            raise field_error(source, f"commands[{k}].time_s", item["time_s"],
                              f"must not exceed duration_s ({duration:g})")
        c = _resolve(source, f"commands[{k}].", item, design, need=False)
        steps.append(CommandStep(float(item["time_s"]), c["altitude_m"], c["speed_kmh"],
                                 float(item["heading_deg"]) if "heading_deg" in item else None))
    times = [c.time_s for c in steps]
    if times != sorted(times):
        raise field_error(source, "commands", times, "time_s must not decrease from one step to the next")
    ctl = check_table(source, "controllers.", doc.get("controllers", {}), _CONTROLLERS)
    run = ctl.get("run", ["baseline"])
    if controllers is not None:
        run, src_field = list(controllers), "--controllers"
    else:
        src_field = "controllers.run"
    if not run:
        raise field_error(source, src_field, run, f"name at least one of {', '.join(CONTROLLERS)}")
    for c in run:
        if c not in CONTROLLERS:
            hint = did_you_mean(c, CONTROLLERS)
            raise field_error(source, src_field, c, f"unknown controller; {hint}allowed: {', '.join(CONTROLLERS)}")
    if len(set(run)) != len(run):
        raise field_error(source, src_field, run, "names a controller twice")
    settings = {k: dict(ctl.get(k, {})) for k in CONTROLLERS}
    for k in ("acrc", "nn"):     # the airframe's defaults first, the scenario's settings over them
        settings[k] = {**af.profile["retrofit"].get(k, {}), **settings[k]}
    check_table(source, "controllers.baseline.", settings["baseline"], {"gains": (dict, None, None, False)})
    from ..control.baseline import BaselineGains

    BaselineGains().with_overrides(settings["baseline"].get("gains", {}), f"{source}: controllers.baseline.gains")
    from ..control import element as EL

    for c in ("acrc", "nn"):     # every element table is checked, flown or not
        EL.settings(EL.element_class(c), source, f"controllers.{c}.", settings[c], af.profile, design.speed_kmh)
    from ..sim.disturbances import parse as parse_conditions

    conditions = parse_conditions(source, doc.get("disturbances", {}), doc.get("faults", []))
    for k, f in enumerate(conditions.faults):
        if f["time_s"] > duration:
            raise field_error(source, f"faults[{k}].time_s", f["time_s"], f"must not exceed duration_s ({duration:g})")
    return Scenario(
        name=str(doc.get("name", default_name)), source=source, description=str(doc.get("description", "")),
        aircraft=ac_name, aircraft_dir=str(ac_dir) if ac_dir is not None else None, profile=af.profile,
        sim_hz=sim_hz, control_hz=control_hz, duration_s=duration, design_point=design, initial=initial,
        commands=tuple(steps), controllers=tuple(run), settings=settings, conditions=conditions)
