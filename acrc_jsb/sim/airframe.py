"""Airframes: where an aircraft's files are and the small profile that tells the harness how to fly it.

An aircraft is found, in this order, in a user's folder (``--aircraft-dir PATH`` or
``aircraft_dir`` in a scenario), in the repository's ``aircraft/``, or among JSBSim's bundled
aircraft (``c172x``, ``pa28``, ...). Its profile is ``profile.toml`` beside the XML, or a built-in
one for the stock aircraft listed in :data:`BUILTIN`; without either, the defaults below (JSBSim's
standard command and position properties) are used.

Profile keys (all optional; units in the names):

    [commands]    throttle = ["fcs/throttle-cmd-norm", ...] (one per engine), elevator, aileron, rudder
    [surfaces]    positions to log: elevator_left, elevator_right, aileron_left, aileron_right, rudder,
                  throttle (property names ending -deg, -rad or -norm); full_scale_deg (deg per unit
                  of a normalised command); limit_deg (the elevator's stop as the retrofit sees it;
                  the actuators' limits are the XML's)
    [engine]      spin_up_throttle; set = {property = value} written before the engines start
    [design_point] altitude_m, speed_kmh: where the baseline is designed
    [envelope]    altitude_m = [lo, hi], speed_kmh = [lo, hi], alpha_deg = [lo, hi]
    [chebyshev]   vt_mps = [lo, hi], q_radps = [lo, hi]: the approximator's input intervals
    [baseline]    design = "auto" (from the linearization, acrc_jsb.control.design.auto_gains) or "fixed"
                  (the hand design in acrc_jsb.baseline); [baseline.gains] overrides either
    [retrofit]    [retrofit.acrc] and [retrofit.nn]: this airframe's defaults for the adaptive
                  elements (the scenario's [controllers.acrc] / [controllers.nn] still win)
"""
from __future__ import annotations

import copy
import math
import re
import sys
from dataclasses import dataclass, field
from pathlib import Path

from .. import schema as S
from ..errors import AcrcError, AircraftError, did_you_mean, field_error

REPO_ROOT = Path(__file__).resolve().parents[2]
REPO_AIRCRAFT = REPO_ROOT / "aircraft"
REPO_SYSTEMS = REPO_ROOT / "systems"
DEFAULT_AIRCRAFT = "bwb_uav"     # the paper's UAV: what a scenario, trim and design fly unless told otherwise

DEFAULTS = {
    "commands": {"throttle": ["fcs/throttle-cmd-norm"], "elevator": "fcs/elevator-cmd-norm",
                 "aileron": "fcs/aileron-cmd-norm", "rudder": "fcs/rudder-cmd-norm"},
    "surfaces": {"elevator_left": "fcs/elevator-pos-deg", "elevator_right": "fcs/elevator-pos-deg",
                 "aileron_left": "fcs/left-aileron-pos-deg", "aileron_right": "fcs/right-aileron-pos-deg",
                 "rudder": "fcs/rudder-pos-deg", "throttle": "fcs/throttle-pos-norm",
                 "full_scale_deg": 30.0, "limit_deg": 30.0},
    # full_scale_deg: the elevator's deflection for a unit command; limit_deg: its stop
    "engine": {"spin_up_throttle": 0.3, "set": {}},
    "design_point": {"altitude_m": 1000.0, "speed_kmh": 180.0},
    "envelope": {"altitude_m": [0.0, 4000.0], "speed_kmh": [60.0, 400.0], "alpha_deg": [-20.0, 25.0]},
    "chebyshev": {"vt_mps": None, "q_radps": [-0.6, 0.6]},
    "baseline": {"design": "auto", "gains": {}},
    # The adaptive elements' defaults on an airframe other than the paper's: gamma 1 and an
    # output injection of 1 rad/s, for both elements alike. The paper's gamma 3 and our k_obs
    # 0.1 rad/s belong to its UAV and its 20/(s + 20) actuators (aircraft/bwb_uav/profile.toml);
    # stock JSBSim models have other actuators (the c172x's elevator: a 60 rad/s lag with a 0.05
    # rad hysteresis; the J3Cub's: +-8 deg of travel), and with the paper's values both elements
    # diverge on them (c172x case 1: altitude-error RMS 54 m, u_ad swinging by hundreds of deg;
    # J3Cub: the elevator bangs between its stops and the parameters grow). Measured, case 1,
    # altitude-error RMS with these values: c172x baseline 1.68 m, ACRC 1.24 m, network 1.26 m;
    # J3Cub baseline 1.08 m, ACRC 0.96 m, network 0.98 m.
    "retrofit": {"acrc": {"gamma": [1.0, 1.0], "k_obs": 1.0},
                 "nn": {"gamma_w": 1.0, "gamma_v": 1.0, "k_obs": 1.0}},
}

# Stock JSBSim aircraft flown in the tests and the README (design points chosen in cruise, with
# room below for the paper's speed reductions of 17 % and 21 % and its climbs of 800 m and 2800 m).
BUILTIN = {
    # Cessna 172 (tricycle, high wing). Its elevator maps a command of -1..1 to -28..23 deg
    # (25.5 on average), through a 60 rad/s lag with a 0.05 rad hysteresis, clipped at 0.34 rad.
    # No mixture setting: its own "Automatic Mixture Control" system writes fcs/mixture-cmd-norm
    # every step (P_amb / P_std / 1.3, 0.887 at 1000 m), so a set value would change nothing.
    "c172x": {"engine": {"set": {}, "spin_up_throttle": 0.6},
              "design_point": {"altitude_m": 1000.0, "speed_kmh": 180.0},
              "envelope": {"altitude_m": [0.0, 4500.0], "speed_kmh": [100.0, 240.0], "alpha_deg": [-10.0, 18.0]},
              "surfaces": {"full_scale_deg": 25.5, "limit_deg": 19.5}},
    # Piper J-3 Cub (tailwheel, high wing, tandem). Elevator +-0.14 rad (8 deg) per unit command.
    "J3Cub": {"engine": {"set": {"fcs/mixture-cmd-norm": 1.0}, "spin_up_throttle": 0.6},
              "design_point": {"altitude_m": 300.0, "speed_kmh": 120.0},
              "envelope": {"altitude_m": [0.0, 3000.0], "speed_kmh": [70.0, 150.0], "alpha_deg": [-10.0, 18.0]},
              "surfaces": {"full_scale_deg": 8.0, "limit_deg": 8.0}},
}


@dataclass(frozen=True)
class Airframe:
    name: str
    source: str                 # "user", "repository" or "jsbsim"
    root: Path                  # JSBSim root directory for FGFDMExec
    aircraft_dir: Path          # folder holding NAME/NAME.xml
    xml_path: Path
    profile: dict = field(repr=False)
    profile_source: str = "defaults"

    @property
    def design_point(self):
        return self.profile["design_point"]

    @property
    def profile_path_given(self):
        """Whether the profile is a profile.toml file (not the defaults, nor a built-in one)."""
        return not self.profile_source.startswith(("the built-in profile", "the defaults"))


def _jsbsim_root():
    import jsbsim

    return Path(jsbsim.get_default_root_dir())


def search_roots():
    """{what: folder} where :func:`find` looks for an aircraft not in a given ``aircraft_dir``: the
    repository's and JSBSim's. A process whose folders differ flies other files for the same name."""
    return {"the repository's aircraft": str(REPO_AIRCRAFT), "JSBSim's aircraft": str(_jsbsim_root() / "aircraft")}


# what the harness writes itself, after engine.set (jsbsim_adapter.Simulator.trim, the commands,
# the scenario's faults and disturbances): every initial condition, the controls and trims, every
# throttle command, the engines' start, the fault properties and the atmosphere's (wind, gusts,
# turbulence: acrc_jsb.sim.disturbances; they are the scenario's, and the trim resets the wind)
HARNESS_SETS = (r"ic/.*|fcs/(throttle|elevator|aileron|rudder)-cmd-norm(\[\d+\])?|fcs/(pitch|roll|yaw)-trim-cmd-norm"
                r"|propulsion/(engine(\[\d+\])?/)?set-running|fault/.*|atmosphere/.*")
# JSBSim's own settings of the run, which the harness drives or relies on: its time and rate, the
# trim, a reset, a pause or an end, its output, each model's switch, and its integrators and gravity
# model (an integrator 0, "none", froze the aircraft, 99 is none of JSBSim's and flew as 0; the trims,
# the linear models and the reference results are JSBSim's defaults), and the hold-down, which holds
# the aircraft where it is: set by a profile they stop, freeze or bypass what is flown
SIMULATION_CONTROLS = r"forces/hold-down|simulation/.*"
# an actuator's failure switches (JSBSim's FGActuator): a scenario's [[faults]] fail a surface, at a
# time of its own and named in the results; set by a profile, one failed every flight unnamed
# (a stuck left elevator, which the elevator's scale then measured as half the full scale)
ACTUATOR_FAILURES = r".*/malfunction/(fail_zero|fail_hardover|fail_stuck)"
def plain_name(name):
    """A property's name as JSBSim reads it: ``x[0]`` (or ``x[00]``) is ``x``."""
    return re.sub(r"\[0+\]", "", name)


_PROPERTY = r"[A-Za-z_][A-Za-z0-9_\-]*(/[A-Za-z0-9_\-\[\]]+)*"
_POSITION = _PROPERTY + r"-(deg|rad|norm)"


def _property(doc, position=False):
    return S.Text(doc=doc, pattern=_POSITION if position else _PROPERTY, max_len=200,
                  pattern_doc="a JSBSim property name" + (" ending -deg, -rad or -norm" if position else ""))


# One declaration of what a profile may hold (the module docstring says what each key means). The
# ranges are what a JSBSim airframe can meaningfully have, not this UAV's: they catch a typo (a
# speed in m/s where km/h belongs, a throttle of 30) and leave every real aircraft room.
PROFILE_SCHEMA = S.Table(fields={
    "name": S.Text(doc="the aircraft's name (informative: its folder's and XML's, or refused)"),
    "commands": S.Table(fields={
        "throttle": S.ListOf(item=_property("throttle command"), min_len=1, max_len=16, unique=True,
                             doc="one throttle command per engine"),
        "elevator": _property("elevator command, -1 to 1"),
        "aileron": _property("aileron command, -1 to 1"),
        "rudder": _property("rudder command, -1 to 1")}),
    "surfaces": S.Table(fields={
        **{k: _property(f"{k.replace('_', ' ')} position to log", position=True)
           for k in ("elevator_left", "elevator_right", "aileron_left", "aileron_right", "rudder", "throttle")},
        "full_scale_deg": S.Number(lo=0.0, above=True, hi=90.0, unit="deg", doc="deflection of a unit command"),
        "limit_deg": S.Number(lo=0.0, above=True, hi=90.0, unit="deg",
                              doc="the elevator's stop as the retrofit sees it (freeze_when_saturated); the "
                                  "actuators' own position and rate limits are the aircraft XML's")}),
    "engine": S.Table(fields={
        "spin_up_throttle": S.Number(lo=0.0, above=True, hi=1.0,
                                     doc="throttle that spins the propeller up before the trim (0 would not)"),
        "set": S.Table(open_keys=True, doc="JSBSim properties written before the engines start")}),
    "design_point": S.Table(fields={
        "altitude_m": S.Number(lo=-400.0, hi=30000.0, unit="m", doc="where the baseline is designed"),
        "speed_kmh": S.Number(lo=0.0, above=True, hi=4000.0, unit="km/h", doc="its true airspeed")}),
    "envelope": S.Table(fields={
        "altitude_m": S.interval(None, -400.0, 30000.0, unit="m", doc="beyond it a run has diverged"),
        "speed_kmh": S.interval(None, 0.0, 4000.0, unit="km/h", doc="beyond it a run has diverged"),
        "alpha_deg": S.interval(None, -90.0, 90.0, unit="deg", doc="beyond it a run has diverged")}),
    "chebyshev": S.Table(fields={
        "vt_mps": S.interval(None, 0.0, 1200.0, unit="m/s", doc="the approximator's airspeed interval"),
        "q_radps": S.interval(None, -10.0, 10.0, unit="rad/s", doc="its pitch-rate interval")}),
    "baseline": S.Table(fields={
        "design": S.Text(choices=("auto", "fixed"), doc="gains from the linearization, or the hand design"),
        "gains": S.Table(open_keys=True, doc="gain overrides (acrc_jsb.control.baseline.BaselineGains)")}),
    "retrofit": S.Table(open_keys=True, doc="[retrofit.NAME]: this airframe's defaults for element NAME"),
})


def _merge(base, over, prefix=""):
    """``over`` (checked against the schema already) over ``base``; tables merge key by key."""
    out = copy.deepcopy(base)
    for key, val in over.items():
        if isinstance(out.get(key), dict) and isinstance(val, dict) and key not in ("set", "gains"):
            out[key] = _merge(out[key], val, prefix + key + ".")
        else:
            out[key] = copy.deepcopy(val)
    return out


def _checked(doc, source):
    """A profile document checked against :data:`PROFILE_SCHEMA` (nothing filled in)."""
    doc = copy.deepcopy(doc)
    thr = doc.get("commands", {}).get("throttle") if isinstance(doc.get("commands"), dict) else None
    if isinstance(thr, str):                       # one engine: a name instead of a list of one
        doc["commands"]["throttle"] = [thr]
    out = PROFILE_SCHEMA.validate(source, "", doc, fill=False, cls=AircraftError)
    for table, what in (("engine.set", "a number"), ("baseline.gains", "a number or true/false")):
        sect, key = table.split(".")
        for name, val in out.get(sect, {}).get(key, {}).items():
            number = isinstance(val, (int, float)) and not (isinstance(val, bool) and table == "engine.set")
            try:                       # a 400-digit integer is no float: not a number JSBSim can take
                finite = number and math.isfinite(float(val))
            except OverflowError:      # beyond every float: no number JSBSim can take
                finite = number = False
            if not finite:             # nan and inf are TOML numbers: not finite ones
                beyond = "" if not number or isinstance(val, bool) or math.isnan(float(val)) else \
                    f" (inf, or a number beyond the largest float, about {sys.float_info.max:.1e}, which reads as inf)"
                raise field_error(source, f"{table}.{name!r}" if table == "engine.set" else f"{table}.{name}", val,
                                  f"must be {what}" if not number or isinstance(val, bool) else
                                  "must be finite" + beyond, AircraftError)
            if table == "engine.set" and re.search(r"(contents|weight|mass)[^/]*$", name) and float(val) < 0:
                raise field_error(source, f"{table}.{name!r}", val, "is a quantity of matter (a tank's contents, a "
                                  "weight), which cannot be negative; give 0 or more", AircraftError)
            if table == "engine.set" and not re.fullmatch(_PROPERTY, name):
                raise field_error(source, f"{table}.{name!r}", val, "the key must be a JSBSim property name "
                                  "(letters, digits, _ and -, parts joined by /)", AircraftError)
            plain = plain_name(name)                    # JSBSim reads x[0] as x: refused as x is
            if table == "engine.set" and re.fullmatch(SIMULATION_CONTROLS, plain):
                raise field_error(source, f"{table}.{name!r}", val, "is one of JSBSim's settings of the run "
                                  "(its time, trim, reset, pause, end, output, a model switched off, its integrators "
                                  "and gravity model, or the hold-down that holds the aircraft still), which "
                                  "acrc-jsb drives or flies at JSBSim's defaults; a value here would stop, freeze or "
                                  "bypass the flight, or fly other physics than its trims and results rest on; "
                                  "leave it out", AircraftError)
            if table == "engine.set" and re.fullmatch(ACTUATOR_FAILURES, plain):
                raise field_error(source, f"{table}.{name!r}", val, "is an actuator's failure switch, which would "
                                  "fail it in every flight, unnamed in the results; a scenario's [[faults]] "
                                  "(elevator_stuck, ...) fail a surface at a time of their own; leave it out",
                                  AircraftError)
            if table == "engine.set" and re.fullmatch(HARNESS_SETS, plain):
                raise field_error(source, f"{table}.{name!r}", val, "acrc-jsb sets this property itself (the "
                                  "initial condition, the engines' start, the trim or the commands), so a value here "
                                  "would change nothing; leave it out", AircraftError)
    for name, val in out.get("retrofit", {}).items():
        if not isinstance(val, dict):
            raise field_error(source, f"retrofit.{name}", val, "must be a table of an element's settings",
                              AircraftError)
    return out


def _check_profile(p, source):
    """What the schema cannot say alone: the design point lies in the envelope, and the elevator's
    stop is within the full scale of its command (the command is clipped there: beyond it a stop
    would change nothing)."""
    cmds = p["commands"]
    roles = [(f"commands.throttle[{i}]", t) for i, t in enumerate(cmds["throttle"])] + \
        [(f"commands.{k}", cmds[k]) for k in ("elevator", "aileron", "rudder")]
    for i, (role, name) in enumerate(roles):         # x[0] is x to JSBSim: one property
        other = next((r for r, n in roles[:i] if plain_name(n) == plain_name(name)), None)
        if other:                     # one property written for two commands: one of them is lost
            raise field_error(source, role, name, f"is also {other}: each command needs a property of its own",
                              AircraftError)
    written = {plain_name(name) for _, name in roles}
    for name, val in p["engine"]["set"].items():
        if plain_name(name) in written:     # the profile's own command names: written every control step
            raise field_error(source, f"engine.set.{name!r}", val, "is one of this profile's commands, which "
                              "acrc-jsb writes itself (the trim, then every control step), so a value here would "
                              "change nothing; leave it out", AircraftError)
    surf = p["surfaces"]
    if not surf["throttle"].endswith("-norm"):      # logged and used as a 0-1 position: a -deg one is no throttle
        raise field_error(source, "surfaces.throttle", surf["throttle"], "must be a normalised position (a name "
                          "ending in -norm, 0 to 1), as the throttle is logged and used", AircraftError)
    # a position logged for two surfaces would log one of them as the other (both sides of one
    # surface may share one: a single elevator)
    groups = [("elevator_left", "elevator_right"), ("aileron_left", "aileron_right"), ("rudder",), ("throttle",)]
    for i, group in enumerate(groups):
        for key in group:
            other = next((k for g in groups[:i] for k in g if surf[k] == surf[key]), None)
            if other:
                raise field_error(source, f"surfaces.{key}", surf[key], f"is also surfaces.{other}: each surface "
                                  "needs a position of its own (only a surface's left and right may share one)",
                                  AircraftError)
    if surf["limit_deg"] > surf["full_scale_deg"]:
        raise field_error(source, "surfaces.limit_deg", surf["limit_deg"], f"must be at most full_scale_deg = "
                          f"{surf['full_scale_deg']:g}: a command stops at full scale, so a stop beyond it changes "
                          "nothing", AircraftError)
    env, dp = p["envelope"], p["design_point"]
    for key in ("altitude_m", "speed_kmh"):
        lo, hi = env[key]
        if not lo <= dp[key] <= hi:
            raise field_error(source, f"design_point.{key}", dp[key],
                              f"must lie in envelope.{key} = [{S.number_text(lo)}, {S.number_text(hi)}]", AircraftError)
    vt = p["chebyshev"]["vt_mps"]
    v_lo, v_hi = (x / 3.6 for x in env["speed_kmh"])
    if vt is not None and (vt[1] <= v_lo or vt[0] >= v_hi):      # the elements' default Vt interval
        raise field_error(source, "chebyshev.vt_mps", vt, f"lies wholly outside the airspeeds of envelope.speed_kmh "
                          f"({v_lo:.4g} to {v_hi:.4g} m/s), so the input would be held at one end for the whole "
                          "flight; give it in m/s, overlapping that range", AircraftError)
    from ..control.element import WIDEST_OVER_REACH

    if vt is not None and vt[1] - vt[0] > WIDEST_OVER_REACH * (v_hi - v_lo):    # as an element's own interval
        raise field_error(source, "chebyshev.vt_mps", vt, f"is {(vt[1] - vt[0]) / (v_hi - v_lo):.0f} times as wide "
                          f"as the airspeeds of envelope.speed_kmh ({v_lo:.4g} to {v_hi:.4g} m/s), so Vt would move "
                          "over a tenth of it or less and the polynomials see it nearly constant; give it in m/s, "
                          "about that range", AircraftError)
    return p


def check_in_envelope(profile, aircraft, field, altitude_m=None, speed_kmh=None, source=None, strict=False,
                      profile_source=None):
    """Refuse a flight condition outside the profile's envelope, naming the envelope (and, with
    ``profile_source``, a built-in profile or the defaults as such: a stock model has no profile
    file). ``strict`` (where a flight starts): its edges are refused too, since a run that leaves
    the envelope ends as diverged, and one trimmed on its edge leaves it in the first step."""
    whose = envelope_words(profile_source, "its profile's [envelope]")
    for key, value, unit in (("altitude_m", altitude_m, "m"), ("speed_kmh", speed_kmh, "km/h")):
        if value is None:
            continue
        lo, hi = profile["envelope"][key]
        # on an edge: within a billionth of the envelope's scale (its range or its edges' size), as
        # 4499.9999999 m of [0, 4500] or 159.9999999 km/h of [75, 160], which left it in the first
        # step as the edge itself does
        near = S.RESOLUTION * max(hi - lo, abs(lo), abs(hi))
        on_edge = strict and lo <= value <= hi and min(value - lo, hi - value) < near
        if not lo <= value <= hi or on_edge:
            where = f"{source}: " if source else ""
            edge = (f" (within {near:.2g} {unit} of one, a billionth of its scale)" if on_edge and value not in (lo, hi)
                    else "")
            place = "on the edge of" if lo <= value <= hi else "outside"
            # the value as read, exactly (4499.999999999999, not 4500; 170.0 is 170)
            raise AircraftError(f"{where}{field} = {S.number_text(value)}: {place} {aircraft}'s envelope, {key} from "
                                f"{S.number_text(lo)} to {S.number_text(hi)} {unit} ({whose}"
                                f"{'; a flight starts inside its edges, not on them' + edge if strict else ''})")


def envelope_words(profile_source, of_a_file="the profile's [envelope]"):
    """Whose [envelope] a condition is judged by, in a message: a stock model's built-in profile or
    the defaults named as such (there is no file), else ``of_a_file``."""
    builtin = profile_source is not None and str(profile_source).startswith(("the built-in profile", "the defaults"))
    return f"the [envelope] of {profile_source}" if builtin else of_a_file


def load_profile(name, folder, builtin=None):
    from ..studies.scenario import _no_empty_table, read_toml

    path = folder / name / "profile.toml"
    base = _merge(DEFAULTS, _checked(builtin or {}, f"built-in profile of {name}"))
    if path.exists() and not path.is_file():
        raise AircraftError(f"{path}: is not a file; a profile is a TOML file beside the XML")
    if path.is_file():
        raw = read_toml(path, AircraftError)
        doc = _checked(raw, str(path))
        _no_empty_table(str(path), "", raw, AircraftError)      # after: a misspelt one is an unknown key first
        given = doc.pop("name", None)
        if given is not None and given != name:     # informative: it names the aircraft, or is refused
            raise AircraftError(f"{path}: name = {given!r}: this is the profile of {name!r} (the XML it is beside); "
                                f"give {name!r} or leave name out")
        prof = _check_profile(_merge(base, doc), str(path))
        _check_retrofit(prof, str(path))
        _check_gains(prof, str(path))
        return prof, str(path)
    # no profile.toml: the messages name what is flown instead, and where a profile would go
    psrc = f"{'the built-in profile of ' + name if builtin else 'the defaults'} (no {path})"
    return _check_profile(base, psrc), psrc


def _check_gains(profile, source):
    """[baseline.gains]: each a gain the baseline has, with a value it accepts."""
    from ..control.baseline import BaselineGains

    BaselineGains().with_overrides(profile["baseline"]["gains"], str(source), "baseline.gains.")


def _check_retrofit(profile, source):
    """Each [retrofit.NAME] table is a valid settings table of element NAME, named in this file."""
    from ..control import element as EL
    from ..errors import ScenarioError

    try:
        for name, table in profile["retrofit"].items():
            if name == "baseline":         # the baseline has no element: its gains are under [baseline]
                raise AircraftError(f"{source}: retrofit.baseline: the baseline is no adaptive element; its "
                                    "gains belong under [baseline] gains, and [retrofit.NAME] to an element "
                                    "(acrc, nn, module:Class)")
            cls = EL.element_class(name, source, f"retrofit.{name}")
            EL.settings(cls, source, f"retrofit.{name}.", table, profile, profile["design_point"]["speed_kmh"])
    except ScenarioError as exc:           # the same message, as the aircraft's error it is
        raise AircraftError(str(exc)) from None


def model_files(af):
    """Every file that defines how ``af`` flies: its XML, its profile, the XML beside it (engines,
    propellers), the systems JSBSim reads from its root, and every file an XML of these names with
    a ``file`` attribute wherever it lies (a thruster at ``../../../shared/prop`` was read, and left
    out of the fingerprint). A study's fingerprint covers them."""
    return _walk(af)[0]


def found_without(af, name, aircraft_dir):
    """Whether ``name`` is found as ``af`` with ``aircraft_dir`` (the folder searched without a given
    ``--aircraft-dir``): the same files, each resolved, that JSBSim loads (:func:`loaded_files`)
    and the same profile. Then the option that found ``af`` changes nothing. A folder that links
    the XML alone to the other's is no such airframe: its own profile.toml and engine are flown."""
    def files_of(a):
        profile = a.xml_path.parent / "profile.toml"
        return ([p.resolve() for p in loaded_files(a)], profile.resolve() if profile.is_file() else None,
                a.source == "jsbsim")
    try:
        other = find(name, aircraft_dir)
        return other.xml_path.resolve() == af.xml_path.resolve() and files_of(other) == files_of(af)
    except (AcrcError, OSError):            # not found without it: the option acts
        return False


def systems_folder(af):
    """The systems folder JSBSim is given for ``af`` (jsbsim_adapter._set_paths): JSBSim's own for a
    stock model, the repository's ``systems/`` for every other."""
    return Path(af.root) / "systems" if af.source == "jsbsim" else REPO_SYSTEMS


def loaded_files(af):
    """The XML files JSBSim loads for ``af``: its XML and, from it on, the file each element's
    ``file`` attribute names, found as JSBSim finds it (FGModel, FGPropulsion and FGFCS's
    ``FindFullPathName``): beside the XML first, then its ``Engines`` (an engine, a thruster, the
    propulsion) or ``Systems`` folder (a system, the flight control, the autopilot), then the
    engine or systems path it was given; ``.xml`` added to a name without it. The first found is
    the one loaded: a copy elsewhere, and an XML in the folder that nothing refers to, are not."""
    folder = af.xml_path.parent
    systems_path = systems_folder(af)
    if af.source == "jsbsim":
        engine_path = Path(af.root) / "engine"
    else:                                     # jsbsim_adapter._set_paths
        engine_path = folder / "Engines" if (folder / "Engines").is_dir() else Path(af.root) / "engine"
    order = {"propulsion": [folder, folder / "Engines", engine_path],
             "fcs": [folder, folder / "Systems", systems_path]}
    kind = {"engine": "propulsion", "thruster": "propulsion", "propulsion": "propulsion",
            "system": "fcs", "flight_control": "fcs", "autopilot": "fcs"}
    files, todo = [af.xml_path], [af.xml_path]
    seen = {af.xml_path.resolve()}
    while todo and len(seen) < 1000:
        root = xml_root(todo.pop())
        for e in ([] if root is None else root.iter()):
            ref = e.get("file") if isinstance(e.tag, str) and e.tag in FOLLOWED_TAGS else None
            if not ref:
                continue
            name = ref if ref.endswith(".xml") else ref + ".xml"
            found = next((b / name for b in order.get(kind.get(e.tag), [folder]) if (b / name).is_file()), None)
            if found is not None and found.resolve() not in seen:
                seen.add(found.resolve())
                files.append(found)
                todo.append(found)
    return files


def check_openable(af):
    """Before JSBSim loads ``af``: a file its XML refers to (an engine, a propeller, a system, a
    section moved out with ``file=``) that is there but is no regular file (a named pipe, a device)
    would have JSBSim wait on it for ever; refused, naming it and the XML that refers to it."""
    _, specials, unreadable = _walk(af)
    if unreadable:                         # bad input, as an unreadable file is: not a fault while running
        path, xml, exc = unreadable[0]
        raise AircraftError(f"{path}: cannot be looked at ({getattr(exc, 'strerror', None) or exc}), where JSBSim "
                            f"would look for a file {xml} refers to; give a file this user can read there, or move "
                            "what is in the way")
    if specials:
        path, xml = specials[0]
        raise AircraftError(f"{path}: is {'a named pipe' if path.is_fifo() else 'not a regular file'}, which "
                            f"{xml.name} refers to; JSBSim would wait on it for ever; give a file")


def _walk(af):
    """(files, specials, unreadable): :func:`model_files`; (path, the XML that refers to it) for each
    path JSBSim would look at for a reference that exists but is neither a regular file nor a
    folder; and (path, XML, the error) for each that cannot even be looked at."""
    folder = af.xml_path.parent
    files = [af.xml_path, folder / "profile.toml", *sorted(p for p in folder.rglob("*.xml") if p.is_file())]
    systems = Path(af.root) / "systems"
    if af.source != "jsbsim" and systems.is_dir():
        files += sorted(p for p in systems.glob("*.xml") if p.is_file())
    seen = {p.resolve() for p in files}
    todo = [p for p in files if p.suffix == ".xml" and p.is_file()]     # a pipe named *.xml would block
    bases = [folder, folder / "Engines", folder / "Systems", Path(af.root) / "engine", systems]
    specials, unreadable = [], []
    while todo and len(seen) < 1000:       # the files JSBSim would look in for each reference
        xml = todo.pop()
        for ref in _file_references(xml):
            for base in bases:
                for cand in (base / ref, base / f"{ref}.xml"):
                    try:
                        cand.exists()
                    except OSError as exc:     # a folder it lies in this user may not enter (/proc/1/root)
                        unreadable.append((cand, xml, exc))
                        continue
                    if cand.exists() and not (cand.is_file() or cand.is_dir()):
                        specials.append((cand, xml))
                    if cand.is_file() and cand.resolve() not in seen:
                        seen.add(cand.resolve())
                        files.append(cand)
                        if cand.suffix == ".xml":
                            todo.append(cand)
    return files, specials, unreadable


def xml_root(path):
    """The root element of a model's XML file as JSBSim reads it, or None where it cannot be read
    (JSBSim then says so itself when it loads the model). JSBSim's reader leaves an entity it
    does not know unexpanded (a DOCTYPE's ``SYSTEM`` entity: ``&xx;`` read as nothing), where
    ElementTree refuses the file; every reading of the model (the files it refers to, whose pipes
    would block JSBSim, the engine's power, the properties it reads) then saw none: such a file is
    read again without its DOCTYPE and those references."""
    import xml.etree.ElementTree as ET

    try:
        return ET.parse(str(path)).getroot()
    except (ET.ParseError, OSError, ValueError, RecursionError):
        pass
    try:
        raw = Path(path).read_bytes()
    except OSError:
        return None
    text = re.sub(rb"<!DOCTYPE[^\[>]*(\[.*?\])?\s*>", b"", raw, count=1, flags=re.S)
    if text == raw:
        return None
    text = re.sub(rb"&(?!(amp|lt|gt|quot|apos|#[0-9]+|#x[0-9A-Fa-f]+);)[A-Za-z_][A-Za-z0-9_.\-]*;", b"", text)
    try:
        return ET.fromstring(text)
    except (ET.ParseError, ValueError, RecursionError):
        return None


def _file_references(xml):
    """The ``file`` attributes of an XML file's elements (engines, thrusters, systems), or none
    where it cannot be read."""
    root = xml_root(xml)
    return [] if root is None else [e.get("file") for e in root.iter() if e.get("file")]


# a model file's parts that describe it or write its properties, and never read them: the file
# header, descriptions, and outputs (a component's <output>, an <output> file's <property> list)
DESCRIPTIVE_TAGS = ("fileheader", "description", "documentation", "output")
# the elements within which a <property> is read (a function's argument); anywhere else it declares
# one with its start value (<property value="0.0">fcs/x</property> at the top of a system, the
# aerodynamics, the propulsion, an engine's file), or is a distributor's output: no reading
READING_TAGS = ("function",)
# the attributes JSBSim reads a property name from: a switch's test and default, a channel's switch
READ_ATTRIBUTES = ("value", "execute")
# the elements whose file= JSBSim follows (FGFDMExec and FGModelLoader: a section moved out of the
# aircraft's XML, an engine and its thruster, a system); any other element's file= is not loaded
FOLLOWED_TAGS = ("engine", "thruster", "system", "flight_control", "autopilot", "aerodynamics", "propulsion",
                 "mass_balance", "ground_reactions", "metrics", "external_reactions", "buoyant_forces")


def reads_name(text, name):
    """Whether ``text`` (of :func:`names_in_model`) names the property ``name`` as a whole, not as
    part of another (``fcs/probe2-norm`` in ``fcs/probe2-norm-x``); ``x[0]`` and ``x`` are one."""
    plain, t = plain_name(name).lstrip("/"), plain_name(text)
    return re.search(r"(?:^|[^A-Za-z0-9_/.\[\]])/?" + re.escape(plain) + r"(?![A-Za-z0-9_\-/\[\]])", t) is not None


def names_in_model(path):
    """Every text and :data:`READ_ATTRIBUTES` value of an XML file's elements, outside its
    descriptive parts (the file header: author, notes, references), its outputs and its comments,
    a ``<property>``'s only within a function: what JSBSim may read a property name from (an
    ``<input>``, a function's ``<property>``, a switch's test and default, a channel's ``execute``);
    an empty list where it cannot be read."""
    root = xml_root(path)
    if root is None:
        return []
    out = []
    stack = [(root, False)]               # walked without recursion: an element nested thousands deep too
    while stack:
        e, in_function = stack.pop()
        if isinstance(e, str):            # a child's tail, in its place after the child
            out.append(e)
            continue
        if not isinstance(e.tag, str) or e.tag in DESCRIPTIVE_TAGS:
            continue
        out.extend(e.get(a) for a in READ_ATTRIBUTES if e.get(a))    # a distributor case's value= too
        if e.tag == "property" and not in_function:     # its text: a declaration or an output, no reading
            continue
        if e.text and e.text.strip():
            out.append(e.text)
        later = []
        for c in e:
            later.append((c, in_function or e.tag in READING_TAGS))
            if c.tail and c.tail.strip():
                later.append((c.tail, in_function))
        stack.extend(reversed(later))
    return out


ELECTRIC_POWER_UNITS_W = {"WATTS": 1.0, "HP": 745.699872}    # what JSBSim converts an <electric_engine>'s <power> from


def rated_power_w(af):
    """The shaft power at full throttle of the model's engines, from their own files: the sum of
    each ``<electric_engine>``'s ``<power>`` (JSBSim's FGElectric: watts where no unit is given; its
    shaft power is throttle x this). None where an engine is of another kind (a piston engine's
    full-throttle power depends on its state), or a file cannot be read: nothing is reported then."""
    root = xml_root(af.xml_path)
    if root is None:
        return None
    engines = root.findall("propulsion/engine")
    folder = af.xml_path.parent
    total = 0.0
    for engine in engines:
        ref = engine.get("file")
        if not ref:
            return None
        path = next((c for base in (folder / "Engines", folder, Path(af.root) / "engine")
                     for c in (base / f"{ref}.xml", base / ref) if c.is_file()), None)
        root = xml_root(path) if path is not None else None
        if root is None or root.tag != "electric_engine":
            return None
        power = root.find("power")
        if power is None:
            total += 745.7                      # FGElectric's own default
            continue
        scale = ELECTRIC_POWER_UNITS_W.get((power.get("unit") or "WATTS").upper())
        try:
            value = float(power.text)
        except (TypeError, ValueError):
            return None
        if scale is None or not math.isfinite(value):
            return None
        total += value * scale
    return total if engines else None


def _is_file(path):
    """Whether ``path`` is a file, False where it cannot even be looked at (a folder under /proc
    this user may not enter: Path.is_file raises PermissionError there)."""
    try:
        return path.is_file()
    except PermissionError:              # (a name too long is said as such, by whoever opens it)
        return False


def _is_dir(path):
    """Whether ``path`` is a folder, False where it cannot even be looked at."""
    try:
        return path.is_dir()
    except PermissionError:
        return False


def folder_as_option(text):
    """A refusal of :func:`find`'s ``aircraft_dir``, where the folder was given as ``--aircraft-dir``:
    the option named, not the scenario key it stands in for."""
    return text.replace("aircraft_dir = ", "--aircraft-dir = ", 1).replace("leave aircraft_dir out",
                                                                           "leave --aircraft-dir out")


def find(name, aircraft_dir=None):
    """Locate an aircraft and its profile; raise :class:`AircraftError` naming what was searched."""
    searched = []
    candidates = []
    if not str(name).strip():
        raise AircraftError(f"aircraft = {name!r}: is empty; give an aircraft's name")
    if aircraft_dir is not None and not str(aircraft_dir).strip():
        raise AircraftError(f"aircraft_dir = {str(aircraft_dir)!r}: is empty; give a folder, or leave it out")
    if aircraft_dir is not None:
        user = Path(aircraft_dir).expanduser()
        try:
            user.is_dir()
        except OSError as exc:           # not even looked at (/proc/1/root): bad input, as one not there
            raise AircraftError(f"{user}: aircraft_dir = {str(aircraft_dir)!r}: cannot be read "
                                f"({exc.strerror or exc}); give a folder you can read that holds NAME/NAME.xml") \
                from None
        if not user.is_dir():
            raise AircraftError(f"{user}: aircraft_dir = {str(aircraft_dir)!r}: "
                                f"{'is not a folder' if user.exists() else 'does not exist'}; give the folder "
                                "that holds NAME/NAME.xml")
        try:
            entries = sorted(user.iterdir())
        except OSError as exc:           # a folder that cannot be read is no folder of aircraft: bad input
            raise AircraftError(f"{user}: aircraft_dir = {str(aircraft_dir)!r}: cannot be read ({exc.strerror or exc}); "
                                "give a folder you can read that holds NAME/NAME.xml") from None
        if _is_file(user / f"{name}.xml") and not _is_file(user / name / f"{name}.xml"):
            raise AircraftError(f"{user}: aircraft_dir = {str(aircraft_dir)!r}: is the aircraft's own folder; give "
                                f"the folder that holds it, {str(user.resolve().parent)!r} (it holds NAME/NAME.xml)")
        try:
            (user / name).is_dir()
        except OSError as exc:           # a link to a folder this user may not enter
            raise AircraftError(f"{user / name}: aircraft_dir = {str(aircraft_dir)!r}: its {name} cannot be read "
                                f"({exc.strerror or exc}); give a folder you can read that holds {name}/{name}.xml") \
                from None
        if not _is_file(user / name / f"{name}.xml") and not _is_dir(user / name):
            # a folder given to find the aircraft in that does not hold it would change nothing
            held = sorted(p.name for p in entries if _is_file(p / f"{p.name}.xml"))
            raise AircraftError(f"{user}: aircraft_dir = {str(aircraft_dir)!r}: holds no {name}/{name}.xml"
                                f" ({'it holds ' + ', '.join(held) if held else 'it holds no aircraft'}); give the "
                                "folder that holds the aircraft, or leave aircraft_dir out to fly the "
                                "repository's or JSBSim's")
        if user.resolve() != (_jsbsim_root() / "aircraft").resolve():   # JSBSim's own: its models, laid out as
            candidates.append(("user", user.resolve(), REPO_ROOT))     # its own (engines in its engine/)
    candidates.append(("repository", REPO_AIRCRAFT, REPO_ROOT))
    jroot = _jsbsim_root()
    candidates.append(("jsbsim", jroot / "aircraft", jroot))
    for source, folder, root in candidates:
        xml = folder / name / f"{name}.xml"
        searched.append(str(folder))
        if source == "user" and _is_dir(folder / name) and not _is_file(xml):
            # the user's folder has this aircraft but not its model: never fly another of the same name
            raise AircraftError(f"{xml}: aircraft_dir = {str(aircraft_dir)!r}: {folder / name} has no model file "
                                f"{name}.xml ({'not a file' if xml.exists() else 'missing'}); a folder NAME/ in "
                                "aircraft_dir must hold NAME/NAME.xml")
        if _is_file(xml):
            builtin = BUILTIN.get(name) if source == "jsbsim" else None
            try:
                profile, psrc = load_profile(name, folder, builtin)
            except AcrcError as exc:         # names the profile's own file and field: said as it is
                exc.names_its_file = True
                raise
            return Airframe(name=name, source=source, root=root, aircraft_dir=folder, xml_path=xml,
                            profile=profile, profile_source=psrc)
    known = sorted(list_aircraft(aircraft_dir))
    hint = did_you_mean(name, known)
    raise AircraftError(f"{searched[0]}: aircraft = {name!r}: not found in {', '.join(searched)}; {hint}"
                        f"the repository has: {', '.join(list_aircraft(None, repo_only=True)) or 'none'}")


def list_aircraft(aircraft_dir=None, repo_only=False):
    folders = [REPO_AIRCRAFT] if repo_only else [REPO_AIRCRAFT, _jsbsim_root() / "aircraft"]
    if aircraft_dir is not None and not repo_only:
        folders.insert(0, Path(aircraft_dir))
    names = set()
    for f in folders:
        try:
            names.update(p.name for p in f.iterdir() if _is_file(p / f"{p.name}.xml"))
        except OSError:                  # not a folder, or one this user cannot read: it holds none
            pass
    return sorted(names)


NEEDED_AXES = ("LIFT", "PITCH", "ROLL", "YAW")


def why_not_flyable(name, aircraft_dir=None):
    """"" where the model has what the harness needs to trim and fly it (an engine for the trim's
    throttle and the speed loop, lift and the three moments for the autopilot), else why not.
    Read from the XML alone: a model that passes may still fail to trim at its design point."""
    for folder in ([Path(aircraft_dir)] if aircraft_dir else []) + [REPO_AIRCRAFT, _jsbsim_root() / "aircraft"]:
        xml = folder / name / f"{name}.xml"
        if xml.is_file():
            break
    else:
        return "not found"
    root = xml_root(xml)
    if root is None:
        return "its XML does not parse"
    if root.tag != "fdm_config":
        return "not a JSBSim aircraft (no <fdm_config>)"
    from .model_checks import section_of            # each section where JSBSim reads it (file= too)

    propulsion = section_of(xml, root, "propulsion")
    if propulsion.element is None and (root.find("propulsion") is not None):
        return f"its propulsion file {root.find('propulsion').get('file')} cannot be read"
    if propulsion.element is None or not propulsion.element.findall("engine"):
        return "no engine"
    aero = section_of(xml, root, "aerodynamics").element
    if aero is None and root.find("aerodynamics") is not None:
        return f"its aerodynamics file {root.find('aerodynamics').get('file')} cannot be read"
    axes = {a.get("name", "").upper() for a in (aero.findall("axis") if aero is not None else [])}
    missing = [a for a in NEEDED_AXES if a not in axes]
    return f"no {', '.join(missing)} axis" if missing else ""
