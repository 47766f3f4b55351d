"""Scenarios: one declarative TOML file per case, read with the standard library and validated.

A scenario names the aircraft, the rates, the duration, the design point of the baseline, the
initial condition (trimmed there), a schedule of commands and the controllers to fly. Every
problem is reported as ``file: field = value: what is allowed`` (:class:`ScenarioError`).
"""
from __future__ import annotations

import math
import re
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

from .. import schema as S
from ..errors import AcrcError, ScenarioError, did_you_mean, field_error, unknown_key
from ..sim.airframe import DEFAULT_AIRCRAFT

SCENARIO_DIR = Path(__file__).resolve().parents[2] / "scenarios"
TURBULENCE_HIGH_ALTITUDE_M = 609.6      # 2000 ft: above it MIL-F-8785C's intensity comes from the severity alone
TURBULENCE_LOW_ALTITUDE_M = 304.8       # 1000 ft: below it, from the 20 ft wind speed alone
# where a severity's high-altitude intensity falls to zero: MIL-F-8785C Fig. 10 (the probability-of-
# exceedance table JSBSim's milspec model interpolates), rows 1e-1 and 1e-2: 0 from 7500 and 15000 ft
TURBULENCE_NONE_ABOVE_M = {1: 2286.0, 2: 4572.0}
CONTROLLERS = ("baseline", "acrc", "nn")          # the built-in ones; elements may also be module:Class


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
    warnings: tuple = ()                            # flown as written, but worth a line on stderr
    # (controller, key) -> (source, prefix) of a setting given elsewhere than the scenario's own
    # [controllers.NAME] table (the profile's [retrofit.NAME], --set, the API): errors name it
    origins: dict = field(default_factory=dict)
    own_aircraft: str = ""      # the file's aircraft key (or the default), which a --aircraft may override

    def origin_of(self, controller, key):
        """(source, prefix) where a controller's setting was given."""
        return self.origins.get((controller, key), (str(self.source), f"controllers.{controller}."))

    def named(self, controller, key):
        """``source: field`` of a controller's setting, where it was given."""
        src, prefix = self.origin_of(controller, key)
        return f"{src}: {prefix}{key}"

    @property
    def profile_source(self):
        """Where the airframe's profile comes from (its profile.toml, a built-in one, the defaults), as
        a message names it."""
        from ..sim import airframe as AF

        return AF.find(self.aircraft, self.aircraft_dir).profile_source

    @property
    def dt_s(self):
        return 1.0 / self.sim_hz

    @property
    def steps_per_control(self):
        return int(round(self.sim_hz / self.control_hz))


# --- the schema -----------------------------------------------------------------------------------
IDENTIFIER = r"[A-Za-z0-9][A-Za-z0-9_.-]{0,63}"
IDENTIFIER_DOC = ("ASCII letters, digits, '_', '.' and '-', starting with a letter or digit, at most 64 characters, "
                  "not a path")
ALTITUDE = dict(lo=-400.0, hi=20000.0, unit="m")
SPEED = dict(lo=1.0, hi=3000.0, unit="km/h")
HEADING = dict(lo=-360.0, hi=360.0, unit="deg")
RATES = S.Table(fields={
    "sim_hz": S.Number(100.0, lo=20.0, hi=1000.0, unit="Hz", doc="JSBSim's rate"),
    "control_hz": S.Number(S.ABSENT, lo=1.0, hi=1000.0, unit="Hz",
                           doc="the controllers' rate, sim_hz divided by a whole number, as written within a "
                               "float's rounding (a third of 100 Hz is 33.333333333333336) (default: sim_hz)"),
})
POINT = S.Table(fields={
    "altitude_m": S.Number(S.REQUIRED, doc="altitude above mean sea level", **ALTITUDE),
    "speed_kmh": S.Number(S.REQUIRED, doc="true airspeed", **SPEED),
    "heading_deg": S.Number(0.0, doc="true heading", **HEADING),
})
INITIAL = S.Table(fields={
    "altitude_m": S.Number(doc="altitude above mean sea level (or altitude_above_design_m)", **ALTITUDE),
    "altitude_above_design_m": S.Number(lo=-5000.0, hi=20000.0, unit="m",
                                        doc="altitude relative to the design point's (a case any airframe can fly)"),
    "speed_kmh": S.Number(doc="true airspeed (or speed_factor_of_design)", **SPEED),
    "speed_factor_of_design": S.Number(lo=0.1, hi=10.0, unit="1", doc="true airspeed as a multiple of the design point's"),
    "heading_deg": S.Number(0.0, doc="true heading", **HEADING),
})
COMMAND = S.Table(fields={
    "time_s": S.Number(S.REQUIRED, lo=0.0, hi=36000.0, unit="s", doc="from this time on: a whole number of control steps, at least two before duration_s"),
    "altitude_m": S.Number(doc="commanded altitude above mean sea level", **ALTITUDE),
    "altitude_change_m": S.Number(lo=-20000.0, hi=20000.0, unit="m",
                                  doc="commanded altitude relative to the initial altitude (+30: 30 m above where "
                                      "the flight started)"),
    "speed_kmh": S.Number(doc="commanded true airspeed", **SPEED),
    "speed_factor_of_initial": S.Number(lo=0.1, hi=10.0, unit="1",
                                        doc="commanded airspeed as a multiple of the initial airspeed"),
    "heading_deg": S.Number(doc="commanded true heading", **HEADING),
    "heading_change_deg": S.Number(lo=-360.0, hi=360.0, unit="deg", doc="commanded heading relative to the initial"),
})
CONTROLLERS_TABLE = S.Table(open_keys=True, fields={
    "run": S.ListOf(default=["baseline"], item=S.Text(max_len=200), max_len=16,
                    doc="the controllers flown, in order: baseline, acrc, nn, or module:Class of an element"),
})
TOP = S.Table(fields={
    "name": S.Text(S.ABSENT, max_len=64, pattern=IDENTIFIER, pattern_doc=IDENTIFIER_DOC,
                   doc="the scenario's name (default: the file's); it names the output folder under runs/"),
    "description": S.Text("", max_len=500, pattern=S.ONE_LINE, pattern_doc=S.ONE_LINE_DOC,
                          doc="one line on what is flown"),
    "aircraft": S.Text(DEFAULT_AIRCRAFT, max_len=64, pattern=IDENTIFIER, pattern_doc=IDENTIFIER_DOC, doc="the airframe"),
    "aircraft_dir": S.Text(S.ABSENT, max_len=4096, doc="a folder holding AIRCRAFT/AIRCRAFT.xml (searched first); a relative one is beside this file"),
    "duration_s": S.Number(S.REQUIRED, lo=0.1, hi=36000.0, unit="s", doc="how long to fly"),
    "rates": RATES,
    "design_point": S.Table(fields=POINT.fields, omit_when_absent=True,
                            doc="where the baseline is designed (default: the airframe profile's)"),
    "initial": S.Table(default=S.REQUIRED, fields=INITIAL.fields),
    "commands": S.ListOf(default=[], item=COMMAND, max_len=10000, doc="piecewise-constant commands"),
    "controllers": CONTROLLERS_TABLE,
    "disturbances": S.Table(open_keys=True, fields={}, omit_when_absent=True, doc="acrc_jsb/sim/disturbances.py"),
    "faults": S.ListOf(default=[], item=S.Table(open_keys=True, fields={}), max_len=100,
                       doc="acrc_jsb/sim/disturbances.py"),
})
# keys of earlier versions, and what replaced them (the old relative keys were relative to the
# design point even in commands, which flew a "+30 m step" at 2000 m to 230 m)
RENAMED = {"initial": {"altitude_offset_m": "altitude_above_design_m", "speed_factor": "speed_factor_of_design"},
           "commands": {"altitude_offset_m": "altitude_change_m (relative to the initial altitude) or altitude_m",
                        "speed_factor": "speed_factor_of_initial (relative to the initial airspeed) or speed_kmh"}}
# a command this far from the initial condition is flown, with a warning on stderr
WARN_ALTITUDE_CHANGE_M = 1000.0
WARN_SPEED_CHANGE_KMH = 40.0


def resolve_file(name_or_path, folder, field, kind, known):
    """A TOML file by name (``folder/NAME.toml``) or by path; the one-line error names ``field``
    and the nearest of ``known``. Shared by scenarios and suites."""
    if not str(name_or_path).strip():
        raise ScenarioError(f"{field} = {str(name_or_path)!r}: is empty; give a name ({', '.join(known)}) or a "
                            "path to a .toml file")
    p = Path(name_or_path)
    if p.suffix == ".toml" or p.exists() or "/" in str(name_or_path):          # a path, not a name
        if not p.is_file():
            what = "is a folder" if p.is_dir() else "is not a regular file" if p.exists() else "no such file"
            raise ScenarioError(f"{p}: {field} = {str(name_or_path)!r}: {what}; give a .toml file")
        return p
    cand = folder / f"{name_or_path}.toml"
    if not cand.is_file():
        raise ScenarioError(f"{folder}: {field} = {str(name_or_path)!r}: no such {kind}; "
                            f"{did_you_mean(name_or_path, known)}allowed: {', '.join(known)} or a path to a .toml file")
    return cand


def resolve(name_or_path):
    """A scenario by name (``scenarios/NAME.toml``) or by path."""
    return resolve_file(name_or_path, SCENARIO_DIR, "scenario", "scenario", list_scenarios())


EVENT_STEPS_BEFORE_END = 2   # a change to the aircraft (a fault) shows in the logged states two steps on


def last_event_s(duration_s, control_hz):
    """The latest time an event (a command, a fault, a gust) may have and still act on what is
    logged: two control steps before the end. A command is seen at the next step, but a fault that
    changes the aircraft (its mass, CG, damping or effectiveness) shows in the states one step later."""
    return duration_s - EVENT_STEPS_BEFORE_END / control_hz + 1e-9


def _too_late(duration_s, control_hz):
    return (f"must be at least {EVENT_STEPS_BEFORE_END} control steps (1/control_hz = {1.0 / control_hz:g} s) "
            f"before duration_s ({duration_s:g}): later, it would act on nothing the flight logs")


GUST_FALL_MIN_STEPS = 2     # a gust's fall is sampled at the simulation steps: shorter, it is a drop


def check_gust_fall(source, gust, sim_hz):
    """A gust's ``fall_s`` shorter than two simulation steps is refused: JSBSim samples the 1-cos
    fall at the steps, and such a fall flies as a drop (at 100 Hz, 0.015, 0.019 and 0.02 s fly
    identical timeseries; 0.01 s another), so its value says what is not flown. Its rise and
    steady part do not do this (0.01, 0.015 and 0.019 s of rise each fly differently)."""
    fall = float(gust.get("fall_s", 1.0))
    least = GUST_FALL_MIN_STEPS / sim_hz
    if fall < least and S.whole_steps(fall, sim_hz) != GUST_FALL_MIN_STEPS:
        raise field_error(source, "disturbances.gust.fall_s", gust.get("fall_s"),
                          f"shorter than {GUST_FALL_MIN_STEPS} simulation steps (1/sim_hz = {1.0 / sim_hz:g} s): "
                          f"JSBSim samples the fall at the steps, so it is a drop, not a 1-cos fall (at 100 Hz one of "
                          f"0.015 s flies as one of 0.02 s does); give at least {S.step_time(GUST_FALL_MIN_STEPS, sim_hz)}")


def gust_beyond_end(source, gust, duration_s):
    """Warnings for a gust's ``steady_s`` or ``fall_s`` given whose part begins after the flight
    ends (a rise of 60 s from 8 s in a 10 s flight): what it says changes nothing flown."""
    if not gust:
        return []
    steady_from = gust["time_s"] + gust.get("rise_s", 1.0)
    out = []
    for key, begins, part in (("steady_s", steady_from, "steady part"),
                              ("fall_s", steady_from + gust.get("steady_s", 2.0), "fall")):
        if key in gust and begins > duration_s + 1e-9:
            out.append(f"{source}: disturbances.gust.{key} = {gust[key]:g}: the gust's {part} would begin at "
                       f"t = {begins:g} s, after the flight ends ({duration_s:g} s), so it changes nothing")
    return out


SAME_DURATION = "is the scenario's own"      # with_duration's warning for a duration that changes nothing
SAME_CONTROLLERS = "is the scenario's own controllers.run"     # from_document's, for --controllers


def with_duration(sc, duration_s, field="--duration-s", source=None):
    """The scenario flown for ``duration_s`` (the command line's --duration-s), events beyond it dropped."""
    import dataclasses

    if isinstance(duration_s, bool) or not (isinstance(duration_s, (int, float)) and math.isfinite(duration_s)
                                            and 0.1 <= duration_s <= 36000):
        raise ScenarioError(f"{source or sc.source}: {field} = {duration_s!r}: allowed 0.1 to 36000")
    check_whole_steps(source or sc.source, field, duration_s, sc.sim_hz)
    last = last_event_s(duration_s, sc.control_hz)       # an event later than this would act on nothing
    kept = [k for k, f in enumerate(sc.conditions.faults) if f["time_s"] <= last]
    faults = tuple(sc.conditions.faults[k] for k in kept)
    gust = sc.conditions.gust if sc.conditions.gust and sc.conditions.gust["time_s"] <= last else None
    dropped = [f"commands at {c.time_s:g} s" for c in sc.commands if c.time_s > last]
    dropped += [f"faults[{sc.conditions.index(k)}] ({f['kind']}) at {f['time_s']:g} s"
                for k, f in enumerate(sc.conditions.faults) if f["time_s"] > last]
    if sc.conditions.gust and gust is None:
        dropped.append(f"the gust at {sc.conditions.gust['time_s']:g} s")
    warnings = sc.warnings + ((f"{sc.source}: duration {duration_s:g} s: " + ", ".join(dropped) + " not flown, being "
                               f"later than two control steps before its end ({last - 1e-9:g} s)",) if dropped else ())
    warnings += tuple(w for w in gust_beyond_end(sc.source, gust, float(duration_s)) if w not in warnings)
    if S.whole_steps(float(duration_s), sc.sim_hz) == S.whole_steps(sc.duration_s, sc.sim_hz):   # the own: nothing
        warnings += (f"{sc.source}: duration {duration_s:g} s: {SAME_DURATION} (its duration_s), so giving it changes "
                     "nothing",)
    return dataclasses.replace(sc, duration_s=float(duration_s),
                               commands=tuple(c for c in sc.commands if c.time_s <= last),
                               conditions=dataclasses.replace(sc.conditions, faults=faults, gust=gust, written_at=tuple(
                                   sc.conditions.index(k) for k in kept)),
                               warnings=warnings)


def calm_turbulence(turbulence, altitude_m):
    """Why ``turbulence`` (a turbulence table, or None) is weaker, absent or partly inert at
    ``altitude_m``, or "". JSBSim's MIL-F-8785C model: the lightest severities have no intensity high
    up (:data:`TURBULENCE_NONE_ABOVE_M`); below 2000 ft the intensity comes from the 20 ft wind speed
    (wholly below 1000 ft, where the severity changes nothing), so a wind speed of 0 flies nearly
    or wholly calm there."""
    if not turbulence:
        return ""
    top = TURBULENCE_NONE_ABOVE_M.get(int(turbulence.get("severity", 0)))
    if top is not None and altitude_m >= top:
        return (f"severity {int(turbulence['severity'])} has no intensity at {altitude_m:g} m (JSBSim's MIL-F-8785C "
                f"table falls to zero at {top:g} m for it): the turbulence is absent; give a higher severity")
    if turbulence.get("windspeed_20ft_mps") and altitude_m < TURBULENCE_LOW_ALTITUDE_M:
        return (f"at {altitude_m:g} m, below 1000 ft (305 m), JSBSim's MIL-F-8785C model takes the intensity from "
                "windspeed_20ft_mps alone: severity changes nothing here")
    if turbulence.get("windspeed_20ft_mps") or altitude_m >= TURBULENCE_HIGH_ALTITUDE_M:
        return ""
    return (f"windspeed_20ft_mps is 0, and at {altitude_m:g} m, below 2000 ft (610 m), JSBSim's MIL-F-8785C model "
            "takes the intensity from it (wholly below 1000 ft, 305 m), not from the severity: the turbulence is "
            "weaker or absent; give windspeed_20ft_mps (15 m/s is moderate)")


def flown_altitudes_m(initial, commands):
    """The altitudes a flight is flown at: the initial one and every one commanded."""
    return [initial.altitude_m, *(c.altitude_m for c in commands if c.altitude_m is not None)]


def turbulence_judged(source, turb, flights, where_m, edges=None):
    """The warnings of a turbulence that acts only in part where it is flown, after refusing one
    that has no intensity anywhere: ``flights`` lists each flight's altitudes (:func:`flown_altitudes_m`;
    a sweep's, one per altitude of its grid), ``where_m`` is the start (a sweep: its grid's edges
    ``edges``) at which :func:`calm_turbulence` is judged."""
    if not turb:
        return []
    out = []
    every = [a for flight in flights for a in flight]
    if turb.get("windspeed_20ft_mps") and all(a > TURBULENCE_HIGH_ALTITUDE_M for a in every):
        at = (f"at {where_m:g} m, and every altitude commanded" if edges is None else
              f"in every cell of the grid ({min(every):g} to {max(every):g} m, its commands included)")
        out.append(f"{source}: disturbances.turbulence: windspeed_20ft_mps acts only below 2000 ft (610 m); {at}, "
                   "the intensity comes from the severity alone, so it changes nothing here")
    absent = absent_turbulence(turb, every)
    if absent:
        if edges is not None:
            absent = absent.replace("every altitude the flight is flown at", "every altitude the grid's cells are "
                                                                              "flown at")
        raise field_error(source, "disturbances.turbulence", turb, absent)
    lows = [calm_turbulence(turb, a) for a in ([where_m] if edges is None else edges)]
    low = "; ".join(dict.fromkeys(w for w in lows if w))
    if low:
        at = "" if edges is None else ", at the grid's edges"
        out.append(f"{source}: disturbances.turbulence{at}: {low}")
    return out


def absent_turbulence(turbulence, altitudes_m):
    """Why ``turbulence`` has no intensity at all at every one of ``altitudes_m`` (a flight's
    initial and commanded altitudes), or "": a turbulence that would change nothing in the flight
    (JSBSim's MIL-F-8785C model: zero below 1000 ft with a 20 ft wind speed of 0, and zero high up
    for the lightest severities), refused where :func:`calm_turbulence` only warns of a weaker one."""
    if not turbulence or not altitudes_m:
        return ""
    top = TURBULENCE_NONE_ABOVE_M.get(int(turbulence.get("severity", 0)))
    low = not turbulence.get("windspeed_20ft_mps")

    def none_at(a):
        return (top is not None and a >= top) or (low and a < TURBULENCE_LOW_ALTITUDE_M)

    if not all(none_at(a) for a in altitudes_m):
        return ""
    where = ", ".join(f"{a:g}" for a in dict.fromkeys(altitudes_m))
    low_why = low and any(a < TURBULENCE_LOW_ALTITUDE_M for a in altitudes_m)
    high_why = top is not None and any(a >= top for a in altitudes_m)
    why = "; ".join(w for w in (
        "below 1000 ft (305 m) it comes from windspeed_20ft_mps alone, here 0" if low_why else "",
        f"severity {int(turbulence.get('severity', 0))} falls to zero at {top:g} m" if high_why else "") if w)
    fix = " or ".join(w for w in ("give windspeed_20ft_mps (15 m/s is moderate)" if low_why else "",
                                  "give a higher severity" if high_why else "") if w)
    return (f"it has no intensity at {where} m, every altitude the flight is flown at (JSBSim's MIL-F-8785C model: "
            f"{why}), so it would change nothing: {fix}")


def check_whole_steps(source, field, duration_s, sim_hz):
    """A duration is flown in whole simulation steps: one that is not is refused, not rounded."""
    steps = duration_s * sim_hz
    if S.whole_steps(duration_s, sim_hz) is None:
        raise field_error(source, field, duration_s, f"must be a whole number of simulation steps (1/sim_hz = "
                                                     f"{1.0 / sim_hz:g} s): {S.step_time(math.floor(steps), sim_hz)} or "
                                                     f"{S.step_time(math.ceil(steps), sim_hz)}")


def check_on_control_steps(source, field, time_s, control_hz, latest_s=None):
    """An event (a command, a fault, a gust) happens at a control step: the controllers see a
    command, and a change to the aircraft shows, only there. One between two steps is refused,
    not moved to the next (two within one step would cancel unseen). The steps suggested are
    those the event may have: none after ``latest_s`` (:func:`last_event_s`)."""
    steps = time_s * control_hz
    if S.whole_steps(time_s, control_hz) is None:
        near = [n for n in (math.floor(steps), math.ceil(steps)) if latest_s is None or n / control_hz <= latest_s]
        shown = " or ".join(S.step_time(n, control_hz) for n in near) if near else \
            f"{S.step_time(math.floor(latest_s * control_hz), control_hz)}, the latest an event may have (two control steps " \
            "before duration_s)"
        raise field_error(source, field, time_s, f"must be a whole number of control steps (1/control_hz = "
                                                 f"{1.0 / control_hz:g} s), where the controllers see it: {shown}")


def list_scenarios():
    return sorted(p.stem for p in SCENARIO_DIR.glob("*.toml") if p.is_file())


def _either(source, prefix, table, abs_key, rel_key, rel, need):
    if abs_key in table and rel_key in table:
        raise field_error(source, prefix + rel_key, table[rel_key], f"give {abs_key} or {rel_key}, not both")
    if abs_key in table:
        return float(table[abs_key])
    if rel_key in table:
        return round(float(rel(table[rel_key])), 9)
    if need:
        raise ScenarioError(f"{source}: {prefix}{abs_key} = (not given): is required (or {rel_key})")
    return None


def _renamed(source, prefix, table, renamed):
    for old, new in renamed.items():
        if old in table:
            raise field_error(source, prefix + old, table[old], f"renamed: use {new}")


def _beside(source, folder):
    """A scenario's own relative ``aircraft_dir``, read beside the scenario file."""
    if folder is not None and not Path(folder).expanduser().is_absolute() and Path(source).is_file():
        return str(Path(source).resolve().parent / folder)
    return folder


def load(name_or_path, controllers=None, aircraft=None, aircraft_dir=None, start_moved=False, design_only=False):
    """Read and validate a scenario; ``controllers``, ``aircraft`` and ``aircraft_dir`` override it.
    With ``start_moved`` (a sweep, which flies it from the cells of its grid), what depends on the
    altitudes flown (the turbulence's intensity there) is left for the caller to judge over them.
    With ``design_only`` (``design``, which flies none of it), the start is not judged against the
    envelope: a design point on its edge, where a start that follows it may not be, is designed."""
    path = resolve(name_or_path)
    source = str(path)
    doc = read_toml(path, ScenarioError)
    return from_document(doc, source, default_name=path.stem, controllers=controllers, aircraft=aircraft,
                         aircraft_dir=aircraft_dir, start_moved=start_moved, design_only=design_only)


def read_toml(path, cls=ScenarioError):
    """A TOML file as a dict; every problem reading or parsing it is one line of ``cls``."""
    from ..errors import ReadsAsZero, reads_as_zero_words, toml_float

    text = None
    try:
        text = Path(path).read_text(encoding="utf-8-sig")       # -sig: a byte-order mark is read past
        return tomllib.loads(text, parse_float=toml_float)
    except ReadsAsZero as exc:                        # 1e-400: named with its line, as written
        lit = str(exc)
        at = text.find(lit)
        raise cls(f"{path}, line {text.count(chr(10), 0, at) + 1}: {reads_as_zero_words(lit)}") from None
    except tomllib.TOMLDecodeError as exc:
        raise cls(f"{path}: not valid TOML: {exc}") from None
    except RecursionError:
        raise cls(f"{path}: not valid TOML: nested too deeply") from None
    except UnicodeDecodeError as exc:
        raise cls(f"{path}: cannot be read: not UTF-8 text ({exc.reason} at byte {exc.start})") from None
    except OSError as exc:
        raise cls(f"{path}: cannot be read: {exc.strerror or exc}") from None


def _no_empty_table(source, prefix, doc, cls=ScenarioError):
    """An empty table anywhere in a scenario (``[controllers.acrc]``, ``[rates]``, ...) or a profile
    (``engine.set = {}``) sets nothing, so it changes nothing: refused, as an empty ``--set`` table
    is (one that needs a key says which)."""
    for key, val in doc.items():
        if isinstance(val, dict):
            if not val:
                raise field_error(source, f"{prefix}{key}", val, "sets nothing, so it changes nothing; give a key "
                                  "and a value, or leave it out", cls)
            _no_empty_table(source, f"{prefix}{key}.", val, cls)


def from_document(doc, source="<scenario>", default_name="scenario", controllers=None, aircraft=None,
                  aircraft_dir=None, start_moved=False, design_only=False):
    from ..control import element as EL
    from ..sim import airframe as AF

    if isinstance(doc, dict):
        for key in ("initial",):
            if isinstance(doc.get(key), dict):
                _renamed(source, f"{key}.", doc[key], RENAMED[key])
        for k, item in enumerate(doc.get("commands", []) if isinstance(doc.get("commands"), list) else []):
            if isinstance(item, dict):
                _renamed(source, f"commands[{k}].", item, RENAMED["commands"])
    d = TOP.validate(source, "", doc)
    sim_hz = float(d["rates"]["sim_hz"])
    control_hz = float(d["rates"].get("control_hz", sim_hz))
    if S.whole_multiple(sim_hz, control_hz) is None:
        ratio = sim_hz / control_hz
        near = [sim_hz / n for n in dict.fromkeys((math.floor(ratio), math.ceil(ratio))) if n >= 1]
        raise field_error(source, "rates.control_hz", control_hz,
                          f"sim_hz ({S.number_text(sim_hz)}) must be a whole multiple of control_hz" +
                          (f": {' or '.join(S.number_text(h) for h in near)} would be"
                           if near else ""))
    ac_name = aircraft if aircraft is not None else d["aircraft"]
    ac_dir = aircraft_dir if aircraft_dir is not None else d.get("aircraft_dir")
    for fname, value in (("--aircraft" if aircraft is not None else "aircraft", ac_name),
                         ("--aircraft-dir" if aircraft_dir is not None else "aircraft_dir", ac_dir)):
        if value is not None and not str(value).strip():
            raise field_error("the command line" if fname.startswith("--") else source, fname, value,
                              "is empty; give a name" if "dir" not in fname else
                              "is empty; give a folder, or leave it out")
    if aircraft is not None and not re.fullmatch(IDENTIFIER, str(aircraft)):      # as the file's own key
        raise field_error("the command line", "--aircraft", aircraft, f"{IDENTIFIER_DOC} (a folder is given with "
                          "--aircraft-dir)")
    own_dir = _beside(source, d.get("aircraft_dir"))          # a scenario's own: beside the scenario file
    if aircraft_dir is None:
        ac_dir = own_dir
    try:
        af = AF.find(ac_name, ac_dir)
    except AcrcError as exc:
        text = ' '.join(str(exc).split())
        if getattr(exc, "names_its_file", False):     # the profile's own fault: its file and field
            raise ScenarioError(text) from None
        if "aircraft_dir = " in text:           # the folder's fault: named as the folder
            where = "the command line" if aircraft_dir is not None else source
            raise ScenarioError(f"{where}: " + (AF.folder_as_option(text) if aircraft_dir is not None else text)) \
                from None
        field = "--aircraft" if aircraft is not None else "aircraft"
        where = "the command line" if aircraft is not None or aircraft_dir is not None else source
        raise ScenarioError(f"{where}: {field} = {ac_name!r}: {text}") from None
    if "design_point" in d:
        p = d["design_point"]
        design = FlightPoint(p["altitude_m"], p["speed_kmh"], p["heading_deg"])
    else:
        p = af.design_point
        design = FlightPoint(float(p["altitude_m"]), float(p["speed_kmh"]), 0.0)
    ini = d["initial"]
    initial = FlightPoint(
        _either(source, "initial.", ini, "altitude_m", "altitude_above_design_m", lambda v: design.altitude_m + v, True),
        _either(source, "initial.", ini, "speed_kmh", "speed_factor_of_design", lambda v: design.speed_kmh * v, True),
        ini["heading_deg"])
    envelope = dict(source=source, profile_source=af.profile_source)
    if "design_point" in d:
        AF.check_in_envelope(af.profile, ac_name, "design_point.altitude_m", altitude_m=design.altitude_m, **envelope)
        AF.check_in_envelope(af.profile, ac_name, "design_point.speed_kmh", speed_kmh=design.speed_kmh, **envelope)

    def written(key, rel_key):               # the key the file holds, and what a relative one resolves to
        return f"initial.{rel_key} = {ini[rel_key]!r} resolves to initial.{key}" if rel_key in ini else f"initial.{key}"
    if not design_only:
        AF.check_in_envelope(af.profile, ac_name, written("altitude_m", "altitude_above_design_m"),
                             altitude_m=initial.altitude_m, strict=True, **envelope)
        AF.check_in_envelope(af.profile, ac_name, written("speed_kmh", "speed_factor_of_design"),
                             speed_kmh=initial.speed_kmh, strict=True, **envelope)
    duration = float(d["duration_s"])
    check_whole_steps(source, "duration_s", duration, sim_hz)
    steps, warnings = [], []
    if aircraft is not None and aircraft == d["aircraft"]:     # the file's own name: nothing
        warnings.append(f"{source}: --aircraft {aircraft}: is the scenario's own aircraft (its aircraft key, or the "
                        "default), so giving it changes nothing")
    if aircraft_dir is not None and AF.found_without(af, ac_name, own_dir):   # the folder changes nothing
        warnings.append(f"{source}: --aircraft-dir {aircraft_dir}: finds the airframe the scenario flies without "
                        f"it ({af.xml_path.resolve()}), so giving it changes nothing")
    env = af.profile["envelope"]
    last = last_event_s(duration, control_hz)
    for k, item in enumerate(d["commands"]):
        prefix = f"commands[{k}]."
        if item["time_s"] > last:
            raise field_error(source, prefix + "time_s", item["time_s"], _too_late(duration, control_hz))
        check_on_control_steps(source, prefix + "time_s", item["time_s"], control_hz, last)
        h = _either(source, prefix, item, "altitude_m", "altitude_change_m", lambda v: initial.altitude_m + v, False)
        v = _either(source, prefix, item, "speed_kmh", "speed_factor_of_initial", lambda f: initial.speed_kmh * f, False)
        psi = _either(source, prefix, item, "heading_deg", "heading_change_deg", lambda c: initial.heading_deg + c, False)
        for key, value, rel_key in (("altitude_m", h, "altitude_change_m"), ("speed_kmh", v, "speed_factor_of_initial")):
            if value is not None and rel_key in item:     # what a relative key resolves to: as if written
                try:
                    COMMAND.fields[key].check(value)
                except S.Invalid as exc:
                    raise field_error(source, prefix + rel_key, item[rel_key],
                                      f"resolves to {key} = {value:g}, which is not allowed: {exc}") from None
        if h is not None and item["time_s"] < 1.0 / control_hz:
            # the autopilot's altitude prefilter starts at the command it first sees: a step then is not prefiltered
            raise field_error(source, prefix + "time_s", item["time_s"], f"an altitude step before the first control "
                              f"step after the start ({1.0 / control_hz:g} s) would skip the altitude command's "
                              "prefilter; give it at that time or later, or start the flight there (initial)")
        if h is None and v is None and psi is None:
            raise field_error(source, prefix.rstrip("."), item, "sets no command; give altitude, speed or heading "
                              "(docs/scenarios.md, [[commands]]), or leave the step out")
        steps.append(CommandStep(float(item["time_s"]), h, v, psi))
        if h is not None and not env["altitude_m"][0] <= h <= env["altitude_m"][1]:
            warnings.append(f"{source}: {prefix.rstrip('.')}: altitude {h:g} m is outside {ac_name}'s envelope "
                            f"{env['altitude_m']} m: a flight that reaches it leaves the envelope and ends as "
                            "diverged")
        if v is not None and not env["speed_kmh"][0] <= v <= env["speed_kmh"][1]:
            warnings.append(f"{source}: {prefix.rstrip('.')}: airspeed {v:g} km/h is outside {ac_name}'s envelope "
                            f"{env['speed_kmh']} km/h: a flight that reaches it leaves the envelope and ends as "
                            "diverged")
        if h is not None and abs(h - initial.altitude_m) > WARN_ALTITUDE_CHANGE_M:
            warnings.append(f"{source}: {prefix.rstrip('.')}: altitude {h:g} m is {h - initial.altitude_m:+g} m from the initial "
                            f"{initial.altitude_m:g} m (more than {WARN_ALTITUDE_CHANGE_M:g} m; for a step relative to "
                            "the start use altitude_change_m)")
        if v is not None and abs(v - initial.speed_kmh) > WARN_SPEED_CHANGE_KMH:
            warnings.append(f"{source}: {prefix.rstrip('.')}: airspeed {v:g} km/h is {v - initial.speed_kmh:+g} km/h from the "
                            f"initial {initial.speed_kmh:g} km/h (more than {WARN_SPEED_CHANGE_KMH:g} km/h)")
    times = [c.time_s for c in steps]
    if times != sorted(times):
        raise field_error(source, "commands", times, "time_s must not decrease from one step to the next")
    for j in range(1, len(steps)):               # the later step would silently replace the earlier's command
        a, b = steps[j - 1], steps[j]
        both = [k for k in ("altitude_m", "speed_kmh", "heading_deg")
                if S.same_time(a.time_s, b.time_s) and getattr(a, k) is not None and getattr(b, k) is not None]
        if both:
            raise field_error(source, f"commands[{j}].time_s", b.time_s,
                              f"commands[{j - 1}] sets the {both[0].split('_')[0]} command at the same time; give one")
    in_force = {"altitude_m": initial.altitude_m, "speed_kmh": initial.speed_kmh, "heading_deg": initial.heading_deg}
    for j, step in enumerate(steps):             # a step that commands only what is in force changes nothing
        given = {k: getattr(step, k) for k in in_force if getattr(step, k) is not None}
        # the same within the field's resolution (a billionth of its range): 200.000001 m after 200 m is 200 m
        same = all(abs(((v - in_force[k] + 180.0) % 360.0) - 180.0 if k == "heading_deg" else v - in_force[k])
                   < max(COMMAND.fields[k].finest or 0.0, 1e-9) for k, v in given.items())
        if same:
            shown = ", ".join(f"{k} {in_force[k]:g}" for k in given)
            raise field_error(source, f"commands[{j}]", d["commands"][j], f"commands what is already in force at "
                              f"{step.time_s:g} s ({shown}), so it changes nothing; leave the step out")
        in_force.update(given)
    ctl = d["controllers"]
    run, src_field = (list(controllers), "--controllers") if controllers is not None else (ctl["run"], "controllers.run")
    run_source = "the command line" if controllers is not None else source     # where the list was given
    # the file's own list is judged whether or not --controllers stands in for it (a bad one is bad input)
    for lst, where, fld in ([(ctl["run"], source, "controllers.run")] if controllers is not None else []) + \
            [(run, run_source, src_field)]:
        if not lst:
            raise field_error(where, fld, lst, "name at least one controller (baseline, acrc, nn, ...)")
        if len(set(lst)) != len(lst):
            raise field_error(where, fld, lst, "names a controller twice")
        for c in lst:
            if c != "baseline":
                EL.element_class(c, where, fld)          # a known element, or one that can be imported
    tables = {k: v for k, v in ctl.items() if k != "run"}
    for k, v in tables.items():
        if not isinstance(v, dict):
            raise field_error(source, f"controllers.{k}", v, "must be a table")
    if controllers is not None and list(controllers) == list(ctl["run"]):   # its own list, or the default
        warnings.append(f"{source}: --controllers {','.join(run)}: {SAME_CONTROLLERS}, so giving it changes nothing")
    # a plug-in's table the file's list does not fly: kept and checked as a built-in's is (a study's
    # --controllers flies it: margins of module:Class read its settings here)
    unflown = [k for k in tables if ":" in k and k not in run and k not in EL.BUILTIN]
    for name in unflown:
        EL.element_class(name, source, f"controllers.{name}")     # importable, or its one line
    for name in [*EL.BUILTIN, *unflown]:   # checked as if flown (a run with --controllers flies it), but not flown here
        if tables.get(name) and name not in run:
            warnings.append(f"{source}: controllers.{name}: {name} is not flown here ({src_field} = {run}), so its "
                            f"settings change nothing in this run; they act where it flies (--controllers ...,{name})")
    settings = {"baseline": dict(tables.get("baseline", {}))}
    for name in list(EL.BUILTIN) + [c for c in run if c not in EL.BUILTIN and c != "baseline"] + unflown:
        # the airframe's defaults first, the scenario's settings over them
        settings[name] = EL.layer(af.profile["retrofit"].get(name, {}), tables.get(name, {}),
                                  lambda n: EL.default_interval(n, af.profile, design.speed_kmh))
    for k in tables:
        if k not in settings:
            hint = did_you_mean(k, list(settings))
            shown_key = k if re.fullmatch(r"[A-Za-z0-9_.:]+", k) else repr(k)    # a stray space made visible
            raise field_error(source, f"controllers.{shown_key}", tables[k], f"a table for a controller that is not flown "
                              f"or known; {hint}known: {', '.join(settings)}")
    check_table(source, "controllers.baseline.", settings["baseline"], {"gains": (dict, None, None, False)})
    from ..control.baseline import BaselineGains

    BaselineGains().with_overrides(settings["baseline"].get("gains", {}), str(source), "controllers.baseline.gains.")
    for c in settings:                 # every element table is checked, flown or not
        if c != "baseline":
            inherited = {k: (af.profile_source, f"retrofit.{c}.") for k in settings[c] if k not in tables.get(c, {})}
            _, retro = EL.settings(EL.element_class(c, source, "controllers"), source, f"controllers.{c}.",
                                   settings[c], af.profile, design.speed_kmh, inherited=inherited,
                                   overridable=True)
            if "delay_s" in tables.get(c, {}) or "delay_s" not in af.profile["retrofit"].get(c, {}):
                EL.check_delay(source, f"controllers.{c}.", retro, control_hz)
            else:                              # the airframe's default: its profile is named
                EL.check_delay(f"{af.xml_path.parent / 'profile.toml'} (at control_hz {control_hz:g} of {source})",
                               f"retrofit.{c}.", retro, control_hz)
    from ..sim.disturbances import parse as parse_conditions

    conditions = parse_conditions(source, doc.get("disturbances", {}), doc.get("faults", []))
    for j, f in enumerate(conditions.faults):
        check_on_control_steps(source, f"faults[{conditions.index(j)}].time_s", f["time_s"], control_hz, last)
    if conditions.gust:
        check_on_control_steps(source, "disturbances.gust.time_s", conditions.gust["time_s"], control_hz, last)
        check_gust_fall(source, conditions.gust, sim_hz)
    if not start_moved:          # a sweep judges these over its grid's altitudes (sweep.turbulence_judged)
        warnings += turbulence_judged(source, conditions.turbulence, [flown_altitudes_m(initial, steps)],
                                      initial.altitude_m)
    noise = conditions.sensor_noise or {}
    if noise.get("alpha_rad", 0.0) > 0 and all(c == "baseline" for c in run):
        # only the retrofit measures alpha (its protection, an input): the baseline's loops do not
        warnings.append(f"{source}: disturbances.sensor_noise.alpha_rad: only the adaptive elements read alpha, and "
                        "only the baseline flies here, so it changes nothing")
    for k, f in enumerate(conditions.faults):
        if f["time_s"] > last:
            raise field_error(source, f"faults[{k}].time_s", f["time_s"], _too_late(duration, control_hz))
    if conditions.gust and conditions.gust["time_s"] > last:
        raise field_error(source, "disturbances.gust.time_s", conditions.gust["time_s"], _too_late(duration, control_hz))
    warnings += gust_beyond_end(source, conditions.gust, duration)
    _no_empty_table(source, "", doc)       # last: a misspelt one is an unknown key first
    return Scenario(
        name=str(d.get("name", _identifier(default_name))), source=source, description=d["description"],
        aircraft=ac_name, aircraft_dir=str(ac_dir) if ac_dir is not None else None, profile=af.profile,
        sim_hz=sim_hz, control_hz=control_hz, duration_s=duration, design_point=design, initial=initial,
        commands=tuple(steps), controllers=tuple(run), settings=settings, conditions=conditions,
        warnings=tuple(warnings), own_aircraft=d["aircraft"], origins={
            (name, k): (af.profile_source, f"retrofit.{name}.") for name, t in af.profile["retrofit"].items()
            for k in t if name in settings and k not in tables.get(name, {})})


def _identifier(name):
    """A file's stem as a scenario name: characters outside IDENTIFIER replaced by '_'."""
    import re

    out = re.sub(r"[^A-Za-z0-9_.-]", "_", str(name))[:64].lstrip(".-_") or "scenario"
    return out


def check_table(source, prefix, table, schema):
    """Check the keys and types of a small table given as {key: (type, lo, hi, required)}."""
    if not isinstance(table, dict):
        raise field_error(source, prefix.rstrip("."), table, "must be a table")
    for key, val in table.items():
        if key not in schema:
            raise unknown_key(source, prefix + key, val, schema, allowed="allowed keys")
        typ = schema[key][0]
        if not isinstance(val, typ):
            raise field_error(source, prefix + key, val, f"must be a {'table' if typ is dict else typ.__name__}")
    return table
