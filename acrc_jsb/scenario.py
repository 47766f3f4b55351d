"""Scenarios: one declarative TOML file per case, read with the standard library and validated.

A scenario names the aircraft, the rates, the duration, the design point of the baseline, the
initial condition (trimmed there), a schedule of commands and the controllers to fly. Every
problem is reported as ``file: field = value: what is allowed`` (:class:`ScenarioError`).
"""
from __future__ import annotations

import difflib
import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

from .errors import ScenarioError, field_error

SCENARIO_DIR = Path(__file__).resolve().parent.parent / "scenarios"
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
    "design_point": (dict, None, None, True),
    "initial": (dict, None, None, True),
    "commands": (list, None, None, False),
    "controllers": (dict, None, None, False),
}
_RATES = {"sim_hz": (_NUM, 20.0, 1000.0, False), "control_hz": (_NUM, 1.0, 1000.0, False)}
_POINT = {"altitude_m": (_NUM, -400.0, 20000.0, True), "speed_kmh": (_NUM, 1.0, 3000.0, True),
          "heading_deg": (_NUM, -360.0, 360.0, False)}
_COMMAND = {"time_s": (_NUM, 0.0, None, True), "altitude_m": (_NUM, -400.0, 20000.0, False),
            "speed_kmh": (_NUM, 1.0, 3000.0, False), "heading_deg": (_NUM, -360.0, 360.0, False)}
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
            near = difflib.get_close_matches(key, schema, n=1)
            hint = f"did you mean {near[0]!r}?" if near else f"allowed keys: {', '.join(schema)}"
            raise field_error(source, prefix + key, val, f"unknown key; {hint}")
        typ, lo, hi, _ = schema[key]
        if typ is _NUM:
            if isinstance(val, bool) or not isinstance(val, _NUM):
                raise field_error(source, prefix + key, val, "must be a number")
            if not math.isfinite(val):
                raise field_error(source, prefix + key, val, "must be finite")
            if (lo is not None and val < lo) or (hi is not None and val > hi):
                raise field_error(source, prefix + key, val,
                                  f"allowed {lo if lo is not None else '-inf'} to {hi if hi is not None else 'inf'}")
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
        near = difflib.get_close_matches(str(name_or_path), known, n=1)
        hint = f"did you mean {near[0]!r}? " if near else ""
        raise ScenarioError(f"{SCENARIO_DIR}: scenario = {str(name_or_path)!r}: no such scenario; "
                            f"{hint}allowed: {', '.join(known)} or a path to a .toml file")
    return cand


def list_scenarios():
    return sorted(p.stem for p in SCENARIO_DIR.glob("*.toml"))


def _point(source, prefix, table):
    check_table(source, prefix, table, _POINT)
    return FlightPoint(float(table["altitude_m"]), float(table["speed_kmh"]), float(table.get("heading_deg", 0.0)))


def load(name_or_path, controllers=None):
    """Read and validate a scenario; ``controllers`` overrides its ``[controllers] run`` list."""
    path = resolve(name_or_path)
    source = str(path)
    try:
        doc = tomllib.loads(path.read_text(encoding="utf-8"))
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(f"{source}: not valid TOML: {exc}") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ScenarioError(f"{source}: cannot be read: {exc}") from None
    return from_document(doc, source, default_name=path.stem, controllers=controllers)


def from_document(doc, source="<scenario>", default_name="scenario", controllers=None):
    check_table(source, "", doc, _TOP)
    rates = check_table(source, "rates.", doc.get("rates", {}), _RATES)
    sim_hz = float(rates.get("sim_hz", 100.0))
    control_hz = float(rates.get("control_hz", sim_hz))
    ratio = sim_hz / control_hz
    if abs(ratio - round(ratio)) > 1e-9 or round(ratio) < 1:
        raise field_error(source, "rates.control_hz", control_hz,
                          f"sim_hz ({sim_hz:g}) must be a whole multiple of control_hz")
    design = _point(source, "design_point.", doc["design_point"])
    initial = _point(source, "initial.", doc["initial"])
    duration = float(doc["duration_s"])
    steps = []
    raw = doc.get("commands", [])
    for k, item in enumerate(raw):
        check_table(source, f"commands[{k}].", item, _COMMAND)
        if float(item["time_s"]) > duration:
            raise field_error(source, f"commands[{k}].time_s", item["time_s"],
                              f"must not exceed duration_s ({duration:g})")
        steps.append(CommandStep(float(item["time_s"]), *(float(item[f]) if f in item else None
                                                           for f in ("altitude_m", "speed_kmh", "heading_deg"))))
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
            near = difflib.get_close_matches(str(c), CONTROLLERS, n=1)
            hint = f"did you mean {near[0]!r}? " if near else ""
            raise field_error(source, src_field, c, f"unknown controller; {hint}allowed: {', '.join(CONTROLLERS)}")
    if len(set(run)) != len(run):
        raise field_error(source, src_field, run, "names a controller twice")
    settings = {k: dict(ctl.get(k, {})) for k in CONTROLLERS}
    check_table(source, "controllers.baseline.", settings["baseline"], {"gains": (dict, None, None, False)})
    from .baseline import BaselineGains

    BaselineGains().with_overrides(settings["baseline"].get("gains", {}), f"{source}: controllers.baseline.gains")
    from .adaptive import chebyshev_settings, network_settings

    chebyshev_settings(source, settings["acrc"])
    network_settings(source, settings["nn"])
    return Scenario(
        name=str(doc.get("name", default_name)), source=source, description=str(doc.get("description", "")),
        aircraft=str(doc.get("aircraft", "bwb_uav")), aircraft_dir=doc.get("aircraft_dir"),
        sim_hz=sim_hz, control_hz=control_hz, duration_s=duration, design_point=design, initial=initial,
        commands=tuple(steps), controllers=tuple(run), settings=settings)
