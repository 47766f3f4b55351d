"""The one place that talks to JSBSim.

Loads an aircraft with the time step set first, trims, linearizes, steps, and reads and writes
through cached property nodes in SI units (:mod:`acrc_jsb.properties`). JSBSim's boolean returns
and its silent creation of unknown properties become exceptions of :mod:`acrc_jsb.errors`.
"""
from __future__ import annotations

import contextlib
import os
import re
import sys
import threading
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from . import properties as P
from ..control.signals import MEASUREMENTS
from ..errors import MODEL_FAULT_WORDS, AircraftError, ModelFault, SimulationError, TrimError
from ..interrupts import reraise_signal
from ..units import DEG_PER_RAD, KG_M2_PER_SLUG_FT2, KMH_PER_MPS, M_PER_FT, MPS_PER_KMH

from . import airframe as AF
from . import model_checks as MC
from ..units import RAD_PER_DEG

REPO_ROOT = AF.REPO_ROOT
AIRCRAFT_DIR = AF.REPO_AIRCRAFT
SYSTEMS_DIR = AF.REPO_SYSTEMS


UNSAFE_TO_DESTROY = []     # FGFDMExec objects of models that failed to load: never destroyed in this process


def keep_undestroyed(fdm):
    """Keep ``fdm`` from ever being destroyed in this process: JSBSim 1.3 does not survive tearing
    down a model whose load failed part-way (an engine file it could not read: a segmentation
    fault) or one whose destructor throws. Listed, and given one reference more than anything
    holds, so that not even the interpreter's exit, which clears this module's list (a test
    session, a script using the API), destroys it; the console script leaves by ``os._exit``."""
    import ctypes

    UNSAFE_TO_DESTROY.append(fdm)
    ctypes.pythonapi.Py_IncRef(ctypes.py_object(fdm))


_THREAD = threading.local()


def _jsbsim():
    import jsbsim

    jsbsim.FGJSBBase().debug_lvl = 0
    if not getattr(_THREAD, "logger_set", False):
        # JSBSim's logger is per thread (thread_local in its FGLog.cpp): importing the module gives
        # the importing thread its Python DefaultLogger, which prints through sys.stdout (hidden and
        # captured by _quiet_stdout); any other thread had JSBSim's console logger, whose warnings
        # ("Property ... is already defined") went to std::cerr, through every quieting.
        _THREAD.logger = _logger_class(jsbsim)()      # (kept alive here: JSBSim holds it by pointer)
        jsbsim.set_logger(_THREAD.logger)
        _THREAD.logger_set = True
    return jsbsim


def _logger_class(jsbsim):
    """JSBSim's log records, written through sys.stdout as its DefaultLogger writes them, where
    they are asked for: within :func:`_quiet_stdout` (whose sink reads them: the reason for a model
    it cannot load) or with ``ACRC_JSB_DEBUG``. Elsewhere (a flight's steps) they are kept, the
    last one only, not printed: a model part that fails in mid-flight printed its "In file ...:
    line N" and JSBSim's message among the run's results on stdout; :class:`ModelFault` says it."""
    class Logger(jsbsim.FGLogger):
        def __init__(self):
            super().__init__()
            self.text, self.last = "", ""

        def set_level(self, level):
            self.text = ""

        def file_location(self, filename, line):
            self.text += f"\nIn file {filename}: line {line}\n"

        def message(self, text):
            self.text += text

        def format(self, fmt):
            pass

        def flush(self):
            text, self.text = self.text, ""
            if text.strip():
                self.last = text
            from ..control.jit import debug_on

            if text and (getattr(_THREAD, "quiet", 0) > 0 or debug_on()):
                try:
                    sys.stdout.write(text if text.endswith("\n") else text + "\n")
                except (OSError, ValueError):       # (a stdout that failed: said where the run writes)
                    pass
    return Logger


@contextlib.contextmanager
def _quiet_stdout(captured=None):
    """JSBSim prints from C++ to file descriptor 1, and (its Python module) through sys.stdout:
    hide both unless debugging. With a list ``captured``, what it printed is appended to it (the
    reason it gives for a model it cannot load)."""
    from ..control.jit import debug_on

    if debug_on():
        yield
        return
    import contextlib
    import sys
    import tempfile

    sys.stdout.flush()
    saved = os.dup(1)
    sink = tempfile.TemporaryFile("w+", errors="replace") if captured is not None else open(os.devnull, "w")
    _THREAD.quiet = getattr(_THREAD, "quiet", 0) + 1         # JSBSim's log records, into the sink
    try:
        with sink, contextlib.redirect_stdout(sink):
            os.dup2(sink.fileno(), 1)
            try:
                yield
            finally:
                _flush_c_stdio()           # JSBSim's buffered std::cout, into the sink
                if captured is not None:
                    sink.flush()
                    sink.seek(0)
                    captured.append(sink.read())
    finally:
        _THREAD.quiet -= 1
        os.dup2(saved, 1)
        os.close(saved)


def _jsbsim_says(text, lines=4):
    """The last lines JSBSim printed, without its colour codes, as one line."""
    import re

    plain = [ln.strip() for ln in re.sub(r"\x1b\[[0-9;]*m", "", text).splitlines() if ln.strip()]
    plain = [ln for ln in plain if not ln.startswith(("JSBSim", "[JSBSim", "JSBSim startup"))]
    return "; ".join(plain[-lines:])


def _flush_c_stdio():
    """fflush(NULL): what C++ wrote to a buffered stdout leaves now, not after stdout is restored."""
    try:
        import ctypes

        ctypes.CDLL(None).fflush(None)
    except (OSError, AttributeError, TypeError):     # no C library by that name here: nothing to flush
        pass


@dataclass(frozen=True)
class TrimPoint:
    """A steady, level, wings-level flight condition found by JSBSim's trimmer (SI units)."""

    altitude_m: float
    airspeed_mps: float
    alpha_rad: float
    theta_rad: float
    elevator_norm: float       # total elevator command (stick + trim), 1 = 30 deg TE down
    aileron_norm: float
    rudder_norm: float
    throttle_norm: float
    engine_rpm: float
    power_w: float
    phi_rad: float
    full_scale_deg: float = 30.0     # degrees of a unit normalised surface command
    power_available_w: float | None = None   # at full throttle, where the model computes it

    @property
    def airspeed_kmh(self):
        return self.airspeed_mps * KMH_PER_MPS

    def as_dict(self):
        return {
            "altitude_m": self.altitude_m, "airspeed_kmh": self.airspeed_kmh,
            "alpha_deg": self.alpha_rad * DEG_PER_RAD, "theta_deg": self.theta_rad * DEG_PER_RAD,
            "elevator_deg": self.elevator_norm * self.full_scale_deg,
            "aileron_deg": self.aileron_norm * self.full_scale_deg,
            "rudder_deg": self.rudder_norm * self.full_scale_deg,
            "throttle_norm": self.throttle_norm, "engine_rpm": self.engine_rpm,
            "power_kw": self.power_w / 1000.0, "bank_deg": self.phi_rad * DEG_PER_RAD,
            "power_available_kw": None if self.power_available_w is None else self.power_available_w / 1000.0,
        }


def position_prop(name, full_scale_deg, what):
    """A surface or throttle position property of a profile, with its factor to SI (rad, norm)."""
    if name.endswith("-deg"):
        return P.Prop(name, "deg", "rad", RAD_PER_DEG, what)
    if name.endswith("-rad"):
        return P.Prop(name, "rad", "rad", 1.0, what)
    if name.endswith("-norm"):
        k = 1.0 if what == "throttle" else full_scale_deg * RAD_PER_DEG
        return P.Prop(name, "norm", "rad" if k != 1.0 else "norm", k, what)
    raise AircraftError(f"profile: surfaces.{what} = {name!r}: the property name must end in -deg, -rad or -norm")


def _set_paths(fdm, af, aircraft, dt_s):
    """Where JSBSim reads the model's files from, and its time step, before it loads the model."""
    fdm.set_debug_level(0)
    if af.source != "jsbsim":
        folder = af.aircraft_dir
        fdm.set_aircraft_path(str(folder))
        engines = folder / aircraft / "Engines"
        fdm.set_engine_path(str(engines if engines.is_dir() else af.root / "engine"))
        fdm.set_systems_path(str(SYSTEMS_DIR))
    # dt before loading: filter and actuator coefficients are computed at load time.
    fdm.set_dt(dt_s)


_LOADS_SAFELY = set()           # the models (by their files' contents) a child process has loaded

NOT_A_NUMBER = re.compile(r"(?:Expecting a numeric attribute value, but got|This number is too large): ([^\n]*)")
NO_NUMBER = "Expected numeric value, but got no data"          # JSBSim's words for a number it cannot read, or lacks
ONLY_SPACES = "but only got spaces"
EMPTY_ELEMENT = re.compile(r"The element <([\w.-]+)> must either contain a value number or a property name")
NOT_A_NAME = "name must begin with alpha or '_'"     # a component's number JSBSim took for a property's name


def _where_not_a_number(af, said):
    """Where the text JSBSim took for no number stands in the model's files (``said``: JSBSim's
    "Expecting a numeric attribute value, but got: X", "This number is too large: X", or
    "Expected numeric value, but got no data", which name neither the element nor the file), as
    ``" (<ixx> in FILE, line N holds 'X'; ...)"``; "" where JSBSim said otherwise or no file holds it."""
    m = NOT_A_NUMBER.search(said)
    blank = ONLY_SPACES in said
    tag = EMPTY_ELEMENT.search(said)
    if (m is None and NO_NUMBER not in said and not blank and tag is None and NOT_A_NAME not in said) or \
            af.source == "jsbsim":
        return ""
    xml = [p for p in AF.model_files(af) if Path(p).suffix == ".xml"]
    if tag is not None:                  # an empty <gain>, <min>: that element, with nothing in it
        found = MC.numbers_jsbsim_cannot_read(xml, empty_tag=tag.group(1))
    else:
        found = MC.numbers_jsbsim_cannot_read(xml, value=m.group(1) if m else None,
                                              empty=m is None and not blank, blank=blank)
    return f" ({MC.number_words(found)})" if found else ""


# the components FGFCS::Load makes of a channel's elements (JSBSim 1.3.3); it passes over any other
# with "Unknown FCS component: NAME" on its log, and loads the model without it
FCS_COMPONENTS = ("lag_filter", "lead_lag_filter", "washout_filter", "second_order_filter", "integrator", "summer",
                  "pure_gain", "scheduled_gain", "aerosurface_scale", "switch", "kinematic", "deadband",
                  "fcs_function", "pid", "sensor", "accelerometer", "magnetometer", "gyro", "actuator",
                  "waypoint_heading", "waypoint_distance", "angle", "distributor", "linear_actuator")
UNKNOWN_COMPONENT = re.compile(r"In file (.+?): line (\d+)\s*\n\s*Unknown FCS component: (\S+)")


def _check_components_known(said):
    """Refuse a channel's element that JSBSim made no component of (``said``: what it printed as it
    loaded the model, "In file F: line N" then "Unknown FCS component: NAME"): it loads the model
    without it, so a misspelt ``<fcs_functoin>`` or a ``<property>`` declared inside a channel
    changes nothing, in silence. A description in a channel is the words it is (JSBSim says the
    same of it)."""
    from ..errors import did_you_mean

    for path, line, name in UNKNOWN_COMPONENT.findall(said):
        if name in ("documentation", "description"):
            continue
        where = ("; a <property> is declared at the top of its <system>, outside the channels" if name == "property"
                 else f"; {did_you_mean(name, FCS_COMPONENTS).strip() or 'it makes ' + ', '.join(FCS_COMPONENTS)}")
        raise AircraftError(f"{path}, line {line}: <{name}> in a <channel>: JSBSim makes no component of it (\"Unknown "
                            f"FCS component\") and loads the model without it, so it changes nothing{where}")


PASSED_OVER = re.compile(r"ignor|unknown|unrecogni|invalid|not supported|deprecated|missing", re.I)
_PASSED_OVER_WARNED = set()


def _warn_passed_over(af, said):
    """Warn, once per model's text and process, of what JSBSim said, as it loaded a model of the
    user's, that it passes over ("<clipto> is ignored", "Test IGNORED", "Engine location
    ignored", "unrecognized LOGIC token"): the model flies without it. JSBSim's own words, with
    the file and the line it names."""
    plain = re.sub(r"\x1b\[[0-9;]*m", "", said)
    for block in re.split(r"\n\s*\n", plain):
        m = re.match(r"\s*In file (.+?): line (\d+)\s*\n(.*)", block, re.S)
        where, text = (f"{m.group(1)}, line {m.group(2)}", m.group(3)) if m else (str(af.xml_path), block)
        words = " ".join(text.split())
        if not words or not PASSED_OVER.search(words) or "Unknown FCS component" in words:
            continue
        key = (where, words)
        if key in _PASSED_OVER_WARNED:
            continue
        _PASSED_OVER_WARNED.add(key)
        print(f"acrc-jsb: warning: {where}: JSBSim, loading the model, says \"{words}\": what it passes over "
              "changes nothing in the flight; correct it, or leave it out", file=sys.stderr)


_WRITTEN_CHECKED = set()          # the models (by their files' contents) whose numbers were read as written


def _check_numbers_as_written(af):
    """:func:`model_checks.check_numbers_as_written` over a model of the user's, once per its files'
    contents in this process."""
    if af.source == "jsbsim":
        return
    xml = [p for p in AF.model_files(af) if Path(p).suffix == ".xml"]
    key = _files_digest(xml)
    if key not in _WRITTEN_CHECKED:
        MC.check_numbers_as_written(xml)
        _WRITTEN_CHECKED.add(key)


def _files_digest(paths, head=b""):
    """SHA-256 (hex) of ``head`` and of each file's bytes, in order (an unreadable one as such)."""
    import hashlib

    h = hashlib.sha256(head)
    for path in paths:
        try:
            h.update(hashlib.sha256(Path(path).read_bytes()).digest())
        except OSError:
            h.update(b"(unreadable)")
    return h.hexdigest()


def check_loads_safely(af, aircraft, dt_s):
    """JSBSim 1.3 crashes the process (a segmentation fault, exit 139, often with nothing said) on
    some model files it cannot read, such as a propeller's ``<diameter unit="XX">``: the first load
    of a model that is not one of JSBSim's own is tried in a child process, and a crash there is the
    one-line error. A model that loaded is remembered by its files' contents (and JSBSim's version
    and the rate), in this process and in the per-user cache, so it is tried once."""
    if af.source == "jsbsim":
        return
    import subprocess

    import jsbsim

    key = _files_digest(AF.model_files(af), f"{jsbsim.__version__}|{aircraft}|{dt_s!r}".encode())[:32]
    from ..control.jit import cache_dir

    marker = cache_dir() / "models-loaded" / key
    if key in _LOADS_SAFELY or marker.is_file():
        _LOADS_SAFELY.add(key)
        return
    code = ("import sys\nfrom acrc_jsb.sim.jsbsim_adapter import _load_in_child\n"
            "_load_in_child(sys.argv[1], sys.argv[2] or None, float(sys.argv[3]))\n")
    try:
        p = subprocess.run([sys.executable, "-c", code, aircraft, str(af.aircraft_dir), repr(dt_s)],
                           stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                           timeout=300, env={**os.environ, "PYTHONFAULTHANDLER": ""})
    except (OSError, subprocess.SubprocessError):      # no child to try it in: loaded here, as before
        return
    if p.returncode < 0:
        import signal

        try:
            name = signal.Signals(-p.returncode).name
        except ValueError:
            name = f"signal {-p.returncode}"
        said = _jsbsim_says(p.stderr.decode(errors="replace"))
        found = MC.numbers_jsbsim_cannot_read([f for f in AF.model_files(af) if Path(f).suffix == ".xml"], empty=True)
        if found:                        # what it could not read, where it stands
            raise AircraftError(f"{af.xml_path}: JSBSim crashes loading it ({name}): {MC.number_words(found)}"
                                f"{': ' + said if said else ''}; correct it")
        raise AircraftError(f"{af.xml_path}: JSBSim crashes loading it ({name}): one of its files (this XML, an "
                            "engine, a propeller, a system) holds something JSBSim cannot read, such as a unit it does not "
                            "know (unit=\"XX\") or a value that is no number"
                            f"{': ' + said if said else ''}; correct it")
    if p.returncode == 0:
        _LOADS_SAFELY.add(key)
        try:
            marker.parent.mkdir(parents=True, exist_ok=True)
            marker.write_text("loaded\n")
        except OSError:                 # a cache that cannot be written: tried again next time
            pass
    # any other ending (JSBSim refused the model): the load here gives the reason, as before


def _load_in_child(aircraft, aircraft_dir, dt_s):
    """:func:`check_loads_safely`'s child: load the model and leave without destroying it (exit 0
    loaded, 1 refused); a crash is the child's alone."""
    import jsbsim

    af = AF.find(aircraft, aircraft_dir)
    fdm = jsbsim.FGFDMExec(str(af.root))
    _set_paths(fdm, af, aircraft, dt_s)
    null = os.open(os.devnull, os.O_WRONLY)
    os.dup2(null, 1)
    try:
        ok = fdm.load_model(aircraft)
    except Exception:          # noqa: BLE001 refused: the parent's own load says why
        ok = False
    sys.stderr.flush()
    os._exit(0 if ok else 1)


_SETTINGS_JUDGED = set()     # (xml, dt, name, value) of engine.set properties found to act, in this process

SETTING_DRIFT_REL = 0.01     # how far an engine.set value may move in the 1 s spin-up and still be the one set

REFERENCE_DT_S = 0.01        # the rate every shipped scenario flies at, where the trims are known to work


class Simulator:
    """A JSBSim executive with one aircraft loaded, at a fixed time step."""

    def __init__(self, aircraft="bwb_uav", aircraft_dir=None, dt_s=0.01):
        if not (0.0 < dt_s <= 0.05):
            raise SimulationError(f"dt_s = {dt_s!r}: allowed 0 < dt <= 0.05 s")
        jsbsim = _jsbsim()
        af = AF.find(aircraft, aircraft_dir)
        AF.check_openable(af)           # a pipe where JSBSim reads a file would block it for ever
        _check_numbers_as_written(af)   # what JSBSim would read as 0, in silence
        check_loads_safely(af, aircraft, dt_s)   # a file JSBSim crashes on: one line, not a segmentation fault
        folder = af.aircraft_dir
        self.airframe = af
        self.profile = af.profile
        self.aircraft = aircraft
        self.dt_s = float(dt_s)
        self.flight_start_s = None      # JSBSim's clock as a flight's t = 0 (the runner's loop sets it)
        self._jsbsim = jsbsim
        self.fdm = jsbsim.FGFDMExec(str(af.root))
        self._unevaluated = False      # loaded, but JSBSim could not evaluate it
        self._judge_settings = True    # whether a trim judges the profile's engine.set (not on its own comparison)
        self._spin_up_throttle = None  # the spin-up throttle of a diagnosis (_trims_at), over the profile's
        try:
            self._load(jsbsim, af, folder, aircraft)
        except BaseException:
            # JSBSim 1.3 does not survive tearing down a model whose load failed part-way (an engine
            # or propeller file with a unit it does not know: a segmentation fault) or one with a
            # property a function reads and nothing defines (its destructor throws, and the process
            # aborts): such a model is kept, never destroyed, and the console script leaves without
            # finalising it
            keep_undestroyed(self.fdm)
            raise

    def _load(self, jsbsim, af, folder, aircraft):
        _set_paths(self.fdm, af, aircraft, self.dt_s)
        said = []
        try:
            with _quiet_stdout(said):
                ok = self.fdm.load_model(aircraft)
        except Exception as exc:  # JSBSim raises on malformed XML (a signal inside it arrives wrapped)
            reraise_signal(exc)
            raise AircraftError(f"{folder / aircraft / (aircraft + '.xml')}: cannot be loaded: {exc}"
                                f"{_where_not_a_number(af, str(exc))}") from None
        if not ok:
            why = _jsbsim_says("".join(said))
            raise AircraftError(f"{folder / aircraft / (aircraft + '.xml')}: JSBSim could not load it: "
                                f"{why or 'it gave no reason (a missing engine, propeller or system file?)'}"
                                f"{_where_not_a_number(af, ''.join(said))}")
        if af.source != "jsbsim":
            _check_components_known("".join(said))
            _warn_passed_over(af, "".join(said))
        self._silence_outputs()            # before anything runs: a stock model's own output files
        try:                               # a property the model reads and nothing defines: JSBSim finds it
            with _quiet_stdout():          # only when it first evaluates the model
                self.fdm.run_ic()
        except Exception as exc:
            reraise_signal(exc)
            self._unevaluated = True
            raise AircraftError(f"{folder / aircraft / (aircraft + '.xml')}: JSBSim cannot evaluate this model: "
                                f"{' '.join(str(exc).split())}") from None
        self.xml_path = af.xml_path
        self._pm = self.fdm.get_property_manager()
        self._nodes = {}
        self.n_engines = self.fdm.get_propulsion().get_num_engines()
        surf = self.profile["surfaces"]
        fs = float(surf["full_scale_deg"])
        self.full_scale_deg = fs
        self.positions = {k: position_prop(surf[k], fs, k) for k in
                          ("throttle", "elevator_left", "elevator_right", "aileron_left", "aileron_right", "rudder")}
        cmds = self.profile["commands"]
        self.throttle_cmds = [P.Prop(n, "norm", "norm", 1.0, "throttle command") for n in cmds["throttle"]]
        self.commands = {"elevator": P.Prop(cmds["elevator"], "norm", "norm", 1.0, "elevator command"),
                         "aileron": P.Prop(cmds["aileron"], "norm", "norm", 1.0, "aileron command"),
                         "rudder": P.Prop(cmds["rudder"], "norm", "norm", 1.0, "rudder command")}
        named = ([(f"surfaces.{k}", p) for k, p in self.positions.items()] +
                 [(f"commands.throttle[{i}]", p) for i, p in enumerate(self.throttle_cmds)] +
                 [(f"commands.{k}", p) for k, p in self.commands.items()] +
                 [(f"engine.set.{k!r}", P.Prop(k, "-", "-", 1.0, "engine setting")) for k in self.profile["engine"]["set"]])
        for where, prop in named:          # every profile property must exist: fail now, naming the profile
            given = self.profile["engine"]["set"][prop.name] if where.startswith("engine.set.") else prop.name
            try:
                found = self.has(prop)
            except RuntimeError as exc:    # a name JSBSim cannot parse ("tank[-1]", "elev["): its own words
                raise AircraftError(f"{af.profile_source}: {where} = {given!r}: JSBSim cannot read {prop.name!r} as "
                                    f"a property name ({' '.join(str(exc).split())}); name one it has") from None
            if not found:
                raise AircraftError(f"{af.profile_source}: {where} = {given!r}: {self.xml_path.name} has no property "
                                    f"{prop.name!r} (its XML and systems define what it has); name one it has")
        whose = {}                         # two names of one property ("tank" and "tank[0]"): the second one wins
        for name, value in self.profile["engine"]["set"].items():
            full = self.node(P.Prop(name, "-", "-", 1.0, "engine setting")).get_fully_qualified_name()
            if full in whose:
                raise AircraftError(f"{af.profile_source}: engine.set.{name!r} = {value!r}: names the property "
                                    f"engine.set.{whose[full]!r} names too (JSBSim reads both as "
                                    f"{full.removeprefix('/fdm/jsbsim/')!r}), so one of them would be lost; give it "
                                    "once")
            whose[full] = name
        if af.profile_path_given:          # a profile file's own engine.set: one the model holds already is nothing
            for name, value in self.profile["engine"]["set"].items():
                held = self.get(P.Prop(name, "-", "-", 1.0, "engine setting"))
                if abs(held - float(value)) <= 1e-12 * max(1.0, abs(float(value))):
                    raise AircraftError(f"{af.profile_source}: engine.set.{name!r} = {value!r}: {self.xml_path.name} "
                                        f"holds {held:g} there as it loads, so the setting changes nothing; leave "
                                        "it out, or give another value")
        points_kg = 0.0
        for i in range(64):                # masses JSBSim takes as written: a negative one is no aircraft
            mass = P.pointmass_weight(i)
            if not self.has(mass):
                break
            if not self.get(mass) >= 0.0:
                raise AircraftError(f"{self.xml_path}: point mass {i} weighs {self.get(mass):g} kg; a mass must not "
                                    "be negative")
            points_kg += self.get(mass)
        if self.has(P.TOTAL_WEIGHT) and not self.get(P.TOTAL_WEIGHT) > 0.0:
            raise AircraftError(f"{self.xml_path}: the aircraft weighs {self.get(P.TOTAL_WEIGHT):g} kg; it must "
                                "weigh something")
        found = MC.check_physical(af.xml_path, AF.systems_folder(af))
        empty_kg = self.get(P.EMPTY_WEIGHT) if self.has(P.EMPTY_WEIGHT) else 0.0
        MC.warn_no_empty_weight(found, self.get(P.TOTAL_WEIGHT), empty_kg)
        import warnings

        with warnings.catch_warnings():    # JSBSim's module hands J over as numpy's deprecated matrix class
            warnings.simplefilter("ignore", PendingDeprecationWarning)
            inertia = np.array(self.fdm.get_mass_balance().get_J(), dtype=float) * KG_M2_PER_SLUG_FT2
        total_kg = self.get(P.TOTAL_WEIGHT) if self.has(P.TOTAL_WEIGHT) else empty_kg + points_kg
        MC.check_loaded(found, self.get(P.MASS), inertia, self.get(P.WING_AREA), self.get(P.WINGSPAN),
                        self.get(P.CHORD), mass_parts_kg=(empty_kg, points_kg, max(total_kg - empty_kg - points_kg, 0.0)))
        # what the controllers measure, in the order of acrc_jsb.control.signals.MEASUREMENTS, with
        # this airframe's surface positions
        self.measured = tuple(self.positions[P.POSITION_KEYS[name]] if name in P.POSITION_KEYS else P.MEASURED[name]
                              for name in MEASUREMENTS)

    # --- properties ---------------------------------------------------------------------------
    def node(self, prop: P.Prop):
        """The cached node of a property that must already exist (never creates one)."""
        n = self._nodes.get(prop.name)
        if n is None:
            n = self._pm.get_node(prop.name, False)
            if n is None:
                raise AircraftError(f"{self.xml_path}: property {prop.name!r} ({prop.description}) "
                                    "does not exist in this model")
            self._nodes[prop.name] = n
        return n

    def has(self, prop: P.Prop):
        return self._pm.hasNode(prop.name)

    def get(self, prop: P.Prop):
        """Read a property in its SI unit."""
        return self.node(prop).get_double_value() * prop.to_si

    def set(self, prop: P.Prop, value_si):
        """Write a property given in its SI unit."""
        self.node(prop).set_double_value(value_si / prop.to_si)

    def getter(self, prop: P.Prop):
        """A zero-argument function returning the property in SI, for the per-step loop."""
        get = self.node(prop).get_double_value
        k = prop.to_si
        if k == 1.0:
            return get
        return lambda: get() * k

    def setter(self, prop: P.Prop):
        set_ = self.node(prop).set_double_value
        k = 1.0 / prop.to_si
        if k == 1.0:
            return set_
        return lambda v: set_(v * k)

    def reader(self):
        """A function returning every measured property (JSBSim's units) as one tuple.

        The tuple is built by an explicit display of the node getters, generated once: measured
        here it costs 1.2 us for 18 properties, against 2.9 us for a comprehension over them.
        """
        getters = {f"g{i}": self.node(p).get_double_value for i, p in enumerate(self.measured)}
        src = "def read():\n    return (" + ", ".join(f"{g}()" for g in getters) + ",)\n"
        exec(src, getters)      # noqa: S102 - generated from our own names only
        return getters["read"]

    def to_si(self):
        """The factor of each measured property from JSBSim's unit to SI."""
        return np.array([p.to_si for p in self.measured])

    def command_writer(self):
        """``write(throttle, elevator, aileron, rudder)``: the four normalised commands."""
        thr = self.throttle_setter()
        de, da, dr = (self.node(self.commands[c]).set_double_value for c in ("elevator", "aileron", "rudder"))

        def write(t, e, a, r):
            thr(t)
            de(e)
            da(a)
            dr(r)
        return write

    def raise_stopped(self):
        raise SimulationError(f"{self.xml_path}: JSBSim stopped at t = {self.time_s:.3f} s")

    # --- running ------------------------------------------------------------------------------
    def run_ic(self):
        try:
            with _quiet_stdout():
                ok = self.fdm.run_ic()
        except Exception as exc:  # JSBSim raises on undefined properties used in the model: its fault
            reraise_signal(exc)
            raise ModelFault(f"{self.xml_path}: {MODEL_FAULT_WORDS} (as its initial conditions are set, at "
                             f"t = {self.time_s:g} s): {' '.join(str(exc).split())}") from None
        if not ok:
            raise SimulationError(f"{self.xml_path}: JSBSim refused the initial conditions")

    def step(self):
        try:
            ran = self.fdm.run()
        except Exception as exc:
            self.raise_model_failed(exc)
        if not ran:
            self.raise_stopped()

    def raise_model_failed(self, exc):
        """JSBSim's exception from a step (``fdm.run``): a property a part of the model reads only once
        it runs (a channel an engine.set or the flight switches on) that nothing defines. The
        model's fault, raised as one line (:class:`ModelFault`); a signal inside the call, as it is."""
        reraise_signal(exc)
        keep_undestroyed(self.fdm)      # its destructor would throw, and the process abort
        import re

        said = " ".join(str(exc).split())
        last = getattr(getattr(_THREAD, "logger", None), "last", "") or ""     # JSBSim's record of it, if it
        where = re.search(r"In file (.+): line (\d+)", last) if said and said in " ".join(last.split()) else None
        at = (f"at t = {self.time_s - self.flight_start_s:.2f} s of the flight" if self.flight_start_s is not None
              else f"t = {self.time_s:g} s")
        raise ModelFault(f"{self.xml_path}: {MODEL_FAULT_WORDS} ({at}"
                         f"{f'; {where.group(1)}, line {where.group(2)}' if where else ''}): {said}") from None

    @property
    def time_s(self):
        return self.fdm.get_sim_time()

    def start_engines(self):
        self.set(P.ENGINE_SET_RUNNING, -1)

    def set_initial_condition(self, altitude_m, airspeed_kmh, heading_deg=0.0, terrain_m=None):
        """Level flight at the given altitude, true airspeed and heading."""
        if terrain_m is None:
            # The ground stays well below: the tool flies in the air, not on the runway.
            terrain_m = min(0.0, altitude_m - 500.0)
        self.set(P.IC_TERRAIN, terrain_m)
        self.set(P.IC_ALTITUDE, altitude_m)
        self.set(P.IC_AIRSPEED, airspeed_kmh * MPS_PER_KMH)
        self.set(P.IC_GAMMA, 0.0)
        self.set(P.IC_HEADING, np.radians(heading_deg))

    def _engine_setting_lost(self, rel_tol):
        """(name, value, what JSBSim holds) of the first ``engine.set`` property not holding its
        value within ``rel_tol``, or None."""
        for name, value in self.profile["engine"]["set"].items():
            held = self.get(P.Prop(name, "-", "-", 1.0, "engine setting from the profile"))
            if not abs(held - float(value)) <= rel_tol * max(1.0, abs(float(value))):
                return name, value, held
        return None

    def trim(self, altitude_m, airspeed_kmh, heading_deg=0.0):
        """Trim in steady, level, wings-level flight; raise :class:`TrimError` where impossible.

        The engine is started and the propeller spun up at a mid throttle before the trim, so that
        the first step does not divide by a zero shaft speed; the controls are zeroed first so that
        nothing from an earlier trim leaks in.
        """
        if self.n_engines < 1:
            raise AircraftError(f"{self.xml_path}: has no engine: the trim's throttle and the speed loop need one")
        for prop in P.CONTROLS + P.TRIMS:
            self.set(prop, 0.0)
        self.set_initial_condition(altitude_m, airspeed_kmh, heading_deg)
        self.run_ic()
        for name, value in self.profile["engine"]["set"].items():
            self.set(P.Prop(name, "-", "-", 1.0, "engine setting from the profile"), float(value))
        lost = self._engine_setting_lost(1e-12)
        if lost:
            name, value, held = lost
            raise AircraftError(f"{self.airframe.profile_source}: engine.set.{name!r} = {value!r}: JSBSim keeps "
                                f"{name!r} at {held:g}: the model does not let it be set to this value (a property "
                                "read-only or computed by it, or one it holds within a limit, such as a tank's "
                                "capacity); name one it takes, give a value within its limit, or leave it out")
        self.start_engines()
        self.set_throttle(self._spin_up_throttle if self._spin_up_throttle is not None else
                          float(self.profile["engine"]["spin_up_throttle"]))
        with _quiet_stdout():              # JSBSim's own lines of a model it cannot run: the one line below says it
            for _ in range(int(round(1.0 / self.dt_s))):
                self.step()
        self.set_initial_condition(altitude_m, airspeed_kmh, heading_deg)
        self.run_ic()
        try:
            with _quiet_stdout():
                self.fdm.do_trim(1)
        except self._jsbsim.TrimFailureError:
            if self.dt_s > REFERENCE_DT_S * (1 + 1e-9) and self._trims_at(REFERENCE_DT_S, altitude_m, airspeed_kmh,
                                                                          heading_deg):
                raise TrimError(f"{self.xml_path}: trim at altitude_m = {altitude_m:g}, airspeed_kmh = "
                                f"{airspeed_kmh:g} at {1 / self.dt_s:g} Hz: JSBSim's trimmer finds no steady state "
                                f"at this rate, though it finds one at {1 / REFERENCE_DT_S:g} Hz: the rate is the "
                                f"cause; raise rates.sim_hz (towards {1 / REFERENCE_DT_S:g} Hz)") from None
            envelope = self.profile["envelope"]
            inside = all(lo <= v <= hi for v, (lo, hi) in ((altitude_m, envelope["altitude_m"]),
                                                             (airspeed_kmh, envelope["speed_kmh"])))
            spin_up = float(self.profile["engine"]["spin_up_throttle"])
            if self._spin_up_throttle is None and spin_up < AF.DEFAULTS["engine"]["spin_up_throttle"] and \
                    self._trims_at(self.dt_s, altitude_m, airspeed_kmh, heading_deg,
                                   spin_up_throttle=AF.DEFAULTS["engine"]["spin_up_throttle"]):
                raise TrimError(f"{self.airframe.profile_source}: engine.spin_up_throttle = {spin_up:g}: the trim at "
                                f"altitude_m = {altitude_m:g}, airspeed_kmh = {airspeed_kmh:g} finds no steady level "
                                "flight after a spin-up at this throttle, though it finds one after a spin-up at "
                                f"{AF.DEFAULTS['engine']['spin_up_throttle']:g}: the spin-up is the cause (the "
                                "propeller must be turning when JSBSim's trimmer starts); give more") from None
            lacks = AF.why_not_flyable(self.aircraft, self.airframe.aircraft_dir)
            if lacks:                       # a model without what the harness flies with: that is the cause
                raise TrimError(f"{self.xml_path}: trim at altitude_m = {altitude_m:g}, airspeed_kmh = "
                                f"{airspeed_kmh:g}: JSBSim finds no steady level flight there, and the model has "
                                f"not what the harness flies with ({lacks}: an engine, lift and the three moments "
                                "are needed; 'acrc-jsb list --all' names the models that have them)") from None
            raise TrimError(f"{self.xml_path}: trim at altitude_m = {altitude_m:g}, airspeed_kmh = "
                            f"{airspeed_kmh:g}: JSBSim finds no steady level flight there "
                            + ("(too slow to stay below stall, or beyond the engine's power, for the model as its "
                               f"files give it, though {AF.envelope_words(self.airframe.profile_source)} holds this condition: near the "
                               "envelope's edge, or the model's weight, inertia, geometry, aerodynamics or engine "
                               "are not those of the airframe the envelope was written for)" if inside else
                               "(outside the flight envelope: too slow to stay below stall, or beyond the engine's "
                               "power)")) from None
        # flown 1 s and trimmed since it was set: a value the model recomputes is gone; one it
        # integrates (a tank's contents, burnt in the 1 s spin-up) has moved by a little only
        lost = self._engine_setting_lost(SETTING_DRIFT_REL)
        if lost:
            name, value, held = lost
            raise AircraftError(f"{self.airframe.profile_source}: engine.set.{name!r} = {value!r}: the model "
                                f"recomputes {name!r} as it flies ({held:g} after the trim), so the setting "
                                "changes nothing; name a property the model only reads, or leave it out")
        elevator = self.get(P.ELEVATOR_CMD) + self.get(P.PITCH_TRIM_CMD)
        aileron = self.get(P.AILERON_CMD) + self.get(P.ROLL_TRIM_CMD)
        rudder = self.get(P.RUDDER_CMD) + self.get(P.YAW_TRIM_CMD)
        alpha = self.get(P.ALPHA)
        if abs(alpha) > np.radians(30) or abs(elevator) > 1.0:
            raise TrimError(f"{self.xml_path}: trim at altitude_m = {altitude_m:g}, airspeed_kmh = "
                            f"{airspeed_kmh:g}: the solution (alpha {np.degrees(alpha):.1f} deg, elevator "
                            f"{elevator * self.full_scale_deg:.1f} deg) is not a flyable steady state")
        point = TrimPoint(
            altitude_m=self.get(P.ALTITUDE), airspeed_mps=self.get(P.AIRSPEED), alpha_rad=alpha,
            theta_rad=self.get(P.THETA), elevator_norm=elevator, aileron_norm=aileron,
            rudder_norm=rudder, throttle_norm=self.get(self.throttle_cmds[0]),
            engine_rpm=self.get(P.ENGINE_RPM), power_w=self.get(P.ENGINE_POWER), phi_rad=self.get(P.PHI),
            full_scale_deg=self.full_scale_deg,
            power_available_w=self.power_available_w())
        if self._judge_settings and self.airframe.profile_path_given:
            self._refuse_settings_without_effect(point, altitude_m, airspeed_kmh, heading_deg)
        return point

    def _refuse_settings_without_effect(self, point, altitude_m, airspeed_kmh, heading_deg):
        """A profile file's ``engine.set`` property that none of the XML files JSBSim loads reads
        (:func:`acrc_jsb.sim.airframe.loaded_files`, ``names_in_model``, ``reads_name``), and whose
        value leaves this trim bit for bit as it is without it, is one nothing reads (JSBSim ties
        ``fcs/flap-cmd-norm`` and ``gear/gear-cmd-norm`` for every model; a model without flaps or
        gear reads neither): refused, as it would fly the model unchanged. A property a loaded XML
        reads may act only in a manoeuvre (a damper's gain): it is not judged (a comment, the file's
        header, an output or a bare declaration naming it is no reading). The trim is flown again
        without each judged property, on a model of its own, once per process."""
        settings = self.profile["engine"]["set"]
        if not settings:
            return
        texts = None
        for name, value in settings.items():
            key = (str(self.xml_path), self.dt_s, name, float(value))
            if key in _SETTINGS_JUDGED:
                continue
            if texts is None:      # what the model's files may read a name from (not a comment, not its header)
                texts = [t for path in AF.loaded_files(self.airframe) for t in AF.names_in_model(path)]
            if any(AF.reads_name(text, name) for text in texts):
                _SETTINGS_JUDGED.add(key)
                continue
            other = Simulator(self.aircraft, self.airframe.aircraft_dir, self.dt_s)
            other._judge_settings = False
            other.profile = {**self.profile, "engine": {**self.profile["engine"],
                                                        "set": {k: v for k, v in settings.items() if k != name}}}
            try:
                same = other.trim(altitude_m, airspeed_kmh, heading_deg).as_dict() == point.as_dict()
            except TrimError:      # it trims with the setting only: the setting acts
                same = False
            if same:
                raise AircraftError(f"{self.airframe.profile_source}: engine.set.{name!r} = {value!r}: nothing in "
                                    f"{self.xml_path.name} or its files reads {name!r} (no XML names it, and the "
                                    f"trim at altitude_m = {altitude_m:g}, airspeed_kmh = {airspeed_kmh:g} is the "
                                    "same to the last bit without it), so the setting changes nothing; name a "
                                    "property the model reads, or leave it out")
            _SETTINGS_JUDGED.add(key)

    def power_available_w(self):
        """The shaft power available at full throttle here: the engines' rated power, from their own
        files (:func:`acrc_jsb.sim.airframe.rated_power_w`), times the fraction the model leaves
        available (the power lapse with altitude and the fault hook); None where the model computes
        no such fraction or its engines are not electric."""
        if not hasattr(self, "_rated_w"):
            self._rated_w = AF.rated_power_w(self.airframe)
        if self._rated_w is None or not self.has(P.POWER_AVAILABLE_NORM):
            return None
        return self._rated_w * self.get(P.POWER_AVAILABLE_NORM)

    def _silence_outputs(self):
        """Stock models carry <output> elements (the c172x's JSBout172B.csv): JSBSim would create
        their files in its own root at the first initial condition, disabled or not. Each is sent
        to the null device, so a run writes nothing outside its output folder."""
        import os

        self.fdm.disable_output()
        for k in range(64):
            if not self.fdm.get_output_filename(k):
                break
            self.fdm.set_output_filename(k, os.devnull)

    def _trims_at(self, dt_s, altitude_m, airspeed_kmh, heading_deg, spin_up_throttle=None):
        """Whether the same aircraft trims at the same condition at another step, or after a spin-up
        at another throttle (a diagnosis)."""
        try:
            other = Simulator(self.aircraft, self.airframe.aircraft_dir, dt_s)
            other._spin_up_throttle = spin_up_throttle
            other.trim(altitude_m, airspeed_kmh, heading_deg)
        except TrimError:
            return False
        return True

    def set_throttle(self, value):
        for prop in self.throttle_cmds:
            self.set(prop, value)

    def throttle_setter(self):
        """One function writing every engine's throttle command."""
        setters = [self.node(p).set_double_value for p in self.throttle_cmds]
        if len(setters) == 1:
            return setters[0]

        def set_all(v):
            for s in setters:
                s(v)
        return set_all

    def move_trim_to_commands(self):
        """Put the trimmer's solution into the stick commands and zero the trim channels.

        The trimmer leaves its pitch solution in ``fcs/pitch-trim-cmd-norm``; leaving it there would
        add the case's trim to every command as free feed-forward. After this the plant's only
        control inputs are the four standard commands, which the controller writes every step.
        """
        for cmd, trim in ((P.ELEVATOR_CMD, P.PITCH_TRIM_CMD), (P.AILERON_CMD, P.ROLL_TRIM_CMD),
                          (P.RUDDER_CMD, P.YAW_TRIM_CMD)):
            self.set(cmd, self.get(cmd) + self.get(trim))
            self.set(trim, 0.0)

    SCALE_PROBE_S = 2.0            # each side of the probe held at least this long: the actuators settle
    SCALE_SETTLE_MAX_S = 10.0      # and longer, to this, while a slow actuator (a rate limit, a lag) still moves
    SCALE_TOLERANCE = 1.5          # a model's deflection per unit command within this factor of the profile's

    def elevator_scales_deg(self):
        """Each logged elevator side's deflection per unit command in the model [deg, signed: the
        position's change with the command's], ``{key: deg}`` for the sides the profile names in deg
        or rad (``-norm`` cannot say; empty where neither is), measured about the current (trimmed)
        state: the command stepped to +p and to -p about where it is, each held
        :data:`SCALE_PROBE_S` and then until the positions settle (to :data:`SCALE_SETTLE_MAX_S`;
        a side still moving then is refused as too slow), the position's change over 2 p. ``p`` is
        0.5, or less so the probe stays inside ``surfaces.limit_deg``. The flight goes on from
        there, so it is the last thing done with this simulator."""
        keys = [k for k in ("elevator_left", "elevator_right") if self.positions[k].jsbsim_unit in ("deg", "rad")]
        if not keys:
            return {}
        p = self._probe_step()
        cmd = self.commands["elevator"]
        base = self.get(cmd)
        seen = []
        for value in (base + p, base - p):
            self.set(cmd, value)
            start = {k: self.get(self.positions[k]) for k in keys}
            self._hold(self.SCALE_PROBE_S)
            held_s, chunk = self.SCALE_PROBE_S, max(1, int(round(0.1 / self.dt_s)))
            while True:                # settled: its last 0.1 s moved it by a ten-thousandth of its step
                before = {k: self.get(self.positions[k]) for k in keys}
                self._hold(chunk * self.dt_s)
                now = {k: self.get(self.positions[k]) for k in keys}
                moving = {k: abs(now[k] - before[k]) for k in keys
                          if abs(now[k] - before[k]) > 1e-4 * abs(now[k] - start[k]) + 1e-12}
                held_s += chunk * self.dt_s
                if not moving:
                    break
                if held_s >= self.SCALE_SETTLE_MAX_S:
                    k = next(iter(moving))
                    raise AircraftError(
                        f"{self.airframe.profile_source}: surfaces.{k} = {self.positions[k].name!r}: still "
                        f"moving {moving[k] * DEG_PER_RAD / (chunk * self.dt_s):.3g} deg/s {held_s:.3g} s after a "
                        f"step of the elevator command in {self.xml_path.name} (measured about a trim): its "
                        "actuator (a rate limit or lag) is too slow for its deflection per unit command to be "
                        "measured, or for the autopilot to fly; give the model an elevator that settles within "
                        f"{self.SCALE_SETTLE_MAX_S:g} s")
            seen.append(now)
        self.set(cmd, base)
        return {k: (seen[0][k] - seen[1][k]) / (2 * p) * DEG_PER_RAD for k in keys}

    def _probe_step(self):
        """The elevator probe's command step: 0.5, or less so the probe stays inside
        ``surfaces.limit_deg``."""
        return min(0.5, 0.5 * float(self.profile["surfaces"]["limit_deg"]) / self.full_scale_deg)

    def _hold(self, seconds):
        """Fly on ``seconds`` with the commands as they are (JSBSim's own lines hidden: a model that
        cannot run from here is step's one line)."""
        with _quiet_stdout():
            for _ in range(int(round(seconds / self.dt_s))):
                self.step()

    def elevator_scale_deg(self):
        """The elevator's deflection per unit command [deg], :meth:`elevator_scales_deg` averaged over
        the sides (None where the profile names neither in deg or rad)."""
        scales = self.elevator_scales_deg()
        return float(np.mean(np.abs(list(scales.values())))) if scales else None

    def elevator_moves_with_one_stuck(self, stuck):
        """How far the profile's two logged elevator positions move [rad], ``(left, right)``, when
        the property ``stuck`` is set (one side's actuator held) and the command is stepped as in
        :meth:`elevator_scale_deg`, about the current (trimmed) state. What the log would show of
        one side stuck. The model is flown on from there: a scratch model's job."""
        left, right = self.positions["elevator_left"], self.positions["elevator_right"]
        before = self.get(left), self.get(right)
        self.set(stuck, 1.0)
        cmd = self.commands["elevator"]
        self.set(cmd, self.get(cmd) + self._probe_step())
        self._hold(self.SCALE_PROBE_S)
        return self.get(left) - before[0], self.get(right) - before[1]

    def _sides_named(self, keys):
        """``elevator_left = 'x', elevator_right = 'y'`` of the sides ``keys``, one property for both
        sides named once."""
        named, shown = [], set()
        for k in keys:
            if self.positions[k].name not in shown:
                shown.add(self.positions[k].name)
                named.append(f"{k} = {self.positions[k].name!r}")
        return ", ".join(named)

    def check_elevator_scale(self):
        """The profile's elevator positions and ``surfaces.full_scale_deg`` against the model, side
        by side (:meth:`elevator_scales_deg`): a side that does not move with the command is a
        property the model has but never drives, named; beyond :data:`SCALE_TOLERANCE` either way,
        every degree the harness converts (the logged command, an element's ``authority_deg``, the
        design model's input) would be wrong by that factor, so it is refused. The stock models'
        nonlinear maps (the c172x's -28/+23 deg, a hysteresis) stay well inside."""
        signed = self.elevator_scales_deg()
        scales = {k: abs(v) for k, v in signed.items()}
        fs = self.full_scale_deg
        still = [k for k, v in scales.items() if v < 1e-3 * fs]
        if still:
            moved = [k for k in scales if k not in still]
            other = (f", where {self.positions[moved[0]].name} moves {scales[moved[0]]:.3g} deg per unit command"
                     if moved else "")
            raise AircraftError(f"{self.airframe.profile_source}: surfaces.{self._sides_named(still)}: does not move with the "
                                f"elevator command in {self.xml_path.name} ({scales[still[0]]:.3g} deg per unit "
                                f"command, measured about a trim{other}); name the positions the model's elevator "
                                "actuators write (their <output>)")
        if len(signed) == 2 and signed["elevator_left"] * signed["elevator_right"] < 0:
            k = "elevator_left" if signed["elevator_left"] < 0 else "elevator_right"
            ok = "elevator_right" if k == "elevator_left" else "elevator_left"
            raise AircraftError(f"{self.airframe.profile_source}: surfaces.{k} = {self.positions[k].name!r}: moves "
                                f"{signed[k]:.3g} deg per unit elevator command in {self.xml_path.name} (measured "
                                f"about a trim), against {signed[ok]:+.3g} for surfaces.{ok} "
                                f"({self.positions[ok].name}): the two sides of the one elevator command would be "
                                "logged moving opposite ways; name the position each side's actuator writes (its "
                                "<output>), with the sign of the deflection")
        backwards = [k for k, v in signed.items() if v < 0]
        if backwards:                       # both sides (one alone is said above): the log's sign is the command's
            k = backwards[0]
            raise AircraftError(f"{self.airframe.profile_source}: surfaces.{self._sides_named(backwards)}: "
                                f"moves {signed[k]:.3g} deg per unit elevator command in {self.xml_path.name} (measured "
                                "about a trim), against the command: the log's elevator columns are trailing edge down "
                                "positive, as the command is (JSBSim's convention); name the positions the model's "
                                "elevator actuators write (their <output>), not their negatives, or, where these are "
                                "those, the model reverses the command between fcs/elevator-cmd-norm and its "
                                "actuators (a negative gain in its systems): give it the sign JSBSim's convention has")
        off = [k for k, v in scales.items() if not fs / self.SCALE_TOLERANCE <= v <= fs * self.SCALE_TOLERANCE]
        if off and len(off) < len(scales):  # one side off where the other agrees: that side's position or actuator
            k, ok = off[0], next(k for k in scales if k not in off)
            raise AircraftError(f"{self.airframe.profile_source}: surfaces.{k} = {self.positions[k].name!r}: moves "
                                f"{scales[k]:.3g} deg per unit elevator command in {self.xml_path.name} (measured about "
                                f"a trim), where surfaces.{ok} ({self.positions[ok].name}) moves {scales[ok]:.3g} and "
                                f"surfaces.full_scale_deg is {fs:g}: the harness flies both sides on one command, "
                                "its degrees the same on each; name the position each side's actuator writes (its "
                                "<output>), or give the model's two elevator actuators the same gain, travel and "
                                "rate")
        if off:
            k = off[0]
            raise AircraftError(f"{self.airframe.profile_source}: surfaces.full_scale_deg = {fs:g}: a unit elevator "
                                f"command moves {self.positions[k].name} by {scales[k]:.3g} deg in "
                                f"{self.xml_path.name} (measured about a trim), not {fs:g}; give the model's "
                                "deflection per unit command")

    def linearize(self):
        """The airframe linearized about the current (trimmed) state, SI, the propeller's rpm a state.

        Returns ``(A, B, state_names, input_names)`` (:mod:`acrc_jsb.sim.linearization`: finite
        differences of the nonlinear model; states Vt m/s, angles rad, rates rad/s, altitude m, rpm;
        inputs the four normalised commands, actuators bypassed). The model is left at the trim.
        """
        from .linearization import linearize

        with _quiet_stdout():
            return linearize(self)

    def linearize_jsbsim(self):
        """JSBSim's own ``FGLinearization`` about the current state, in SI units, for comparison.

        Its rpm row is meaningless and its airspeed column carries the propeller steady-state
        solver's tolerance (:mod:`acrc_jsb.sim.linearization`). The executive's time step, which it
        leaves at zero, is restored.
        """
        with _quiet_stdout():
            lin = self._jsbsim.FGLinearization(self.fdm)
        A = np.array(lin.system_matrix, float)
        B = np.array(lin.input_matrix, float)
        names = list(lin.x_names)
        units = list(lin.x_units)
        inputs = list(lin.u_names)
        self.fdm.set_dt(self.dt_s)
        scale = np.array([M_PER_FT if u.strip() in ("ft", "ft/s") else 1.0 for u in units])
        S = np.diag(scale)
        Si = np.diag(1.0 / scale)
        return S @ A @ Si, S @ B, names, inputs
