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
                  of a normalised command); limit_deg, rate_limit_degps (what the actuators allow)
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
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

from ..errors import AircraftError, did_you_mean, field_error, unknown_key

REPO_ROOT = Path(__file__).resolve().parents[2]
REPO_AIRCRAFT = REPO_ROOT / "aircraft"
REPO_SYSTEMS = REPO_ROOT / "systems"

DEFAULTS = {
    "commands": {"throttle": ["fcs/throttle-cmd-norm"], "elevator": "fcs/elevator-cmd-norm",
                 "aileron": "fcs/aileron-cmd-norm", "rudder": "fcs/rudder-cmd-norm"},
    "surfaces": {"elevator_left": "fcs/elevator-pos-deg", "elevator_right": "fcs/elevator-pos-deg",
                 "aileron_left": "fcs/left-aileron-pos-deg", "aileron_right": "fcs/right-aileron-pos-deg",
                 "rudder": "fcs/rudder-pos-deg", "throttle": "fcs/throttle-pos-norm",
                 "full_scale_deg": 30.0, "limit_deg": 30.0, "rate_limit_degps": 60.0},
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
    "c172x": {"engine": {"set": {"fcs/mixture-cmd-norm": 1.0}, "spin_up_throttle": 0.6},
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


def _jsbsim_root():
    import jsbsim

    return Path(jsbsim.get_default_root_dir())


def _merge(base, over, source, prefix=""):
    out = copy.deepcopy(base)
    for key, val in over.items():
        if key not in base:
            raise unknown_key(source, prefix + key, val, base, what="unknown profile key", cls=AircraftError)
        if isinstance(base[key], dict) and key not in ("set", "gains", "acrc", "nn"):
            if not isinstance(val, dict):
                raise field_error(source, prefix + key, val, "must be a table", AircraftError)
            out[key] = _merge(base[key], val, source, prefix + key + ".")
        else:
            out[key] = copy.deepcopy(val)
    return out


def _check_profile(p, source):
    for sect, key in (("design_point", "altitude_m"), ("design_point", "speed_kmh")):
        v = p[sect][key]
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            raise field_error(source, f"{sect}.{key}", v, "must be a number", AircraftError)
    for sect, key in (("envelope", "altitude_m"), ("envelope", "speed_kmh"), ("envelope", "alpha_deg"),
                      ("chebyshev", "q_radps")):
        v = p[sect][key]
        if not (isinstance(v, list) and len(v) == 2 and all(isinstance(x, (int, float)) for x in v) and v[1] > v[0]):
            raise field_error(source, f"{sect}.{key}", v, "must be [low, high] with high > low", AircraftError)
    if p["baseline"]["design"] not in ("auto", "fixed"):
        raise field_error(source, "baseline.design", p["baseline"]["design"], "allowed: auto, fixed", AircraftError)
    thr = p["commands"]["throttle"]
    if isinstance(thr, str):
        p["commands"]["throttle"] = [thr]
    return p


def load_profile(name, folder, builtin=None):
    path = folder / name / "profile.toml"
    base = _merge(DEFAULTS, builtin or {}, f"built-in profile of {name}")
    if path.is_file():
        try:
            doc = tomllib.loads(path.read_text(encoding="utf-8"))
        except tomllib.TOMLDecodeError as exc:
            raise AircraftError(f"{path}: not valid TOML: {exc}") from None
        doc.pop("name", None)
        return _check_profile(_merge(base, doc, str(path)), str(path)), str(path)
    return _check_profile(base, "defaults"), ("built-in" if builtin else "defaults")


def find(name, aircraft_dir=None):
    """Locate an aircraft and its profile; raise :class:`AircraftError` naming what was searched."""
    searched = []
    candidates = []
    if aircraft_dir is not None:
        candidates.append(("user", Path(aircraft_dir), REPO_ROOT))
    candidates.append(("repository", REPO_AIRCRAFT, REPO_ROOT))
    jroot = _jsbsim_root()
    candidates.append(("jsbsim", jroot / "aircraft", jroot))
    for source, folder, root in candidates:
        xml = folder / name / f"{name}.xml"
        searched.append(str(folder))
        if xml.is_file():
            builtin = BUILTIN.get(name) if source == "jsbsim" else None
            profile, psrc = load_profile(name, folder, builtin)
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
        if f.is_dir():
            names.update(p.name for p in f.iterdir() if (p / f"{p.name}.xml").is_file())
    return sorted(names)
