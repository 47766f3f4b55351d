"""The adaptive-element interface: what the built-in ``acrc`` and ``nn`` elements, and any element
brought from outside the package, implement.

The retrofit's error machinery (:mod:`acrc_jsb.control.retrofit`) runs the linear model of Eq. 13
beside the plant, filters the error (Eqs. 14-16) and projects it onto the controls; an element
only maps its inputs to increments and adapts on that projected error. Everything around it (the
model, the protections, the authority bound, the delay, the logs, the outputs, the studies) is the
harness's and is the same for every element.

**Naming an element.** A controller name, wherever the built-in ones go (``--controllers``, a
scenario's ``[controllers] run``, the ``[controllers.NAME]`` table of its settings, ``--set
NAME.KEY=VALUE``, the output files ``timeseries_NAME.csv``), stands for (:func:`element_class`):

* ``acrc`` or ``nn``, the built-in elements;
* a short name that an installed package registers in the entry-point group
  ``acrc_jsb.elements`` (in its ``pyproject.toml``: ``[project.entry-points."acrc_jsb.elements"]``
  ``rbf = "rbf_element:RBFElement"``; ``examples/rbf_element`` does this);
* ``module:Class``, any importable module (on ``sys.path`` or ``PYTHONPATH``; the Dask workers of
  ``sweep``, ``evaluate`` and ``margins`` inherit the environment), e.g.
  ``--controllers baseline,rbf_element:RBFElement`` and ``[controllers."rbf_element:RBFElement"]``.

A scenario's table for such an element is accepted where the scenario flies it (its ``run`` list,
or ``--controllers``).

**Settings.** ``SETTINGS``, a dict of :mod:`acrc_jsb.schema` fields (``Number``, ``ListOf``,
``Text``, ``Boolean``: type, unit, range, default, doc), declares the element's own keys; the
machinery's keys (:data:`RETROFIT_SETTINGS`: ``inputs``, ``intervals``, ``k_obs``, ``channels``,
``authority_deg``, ``delay_s``, ...) are accepted beside them in the same table. Both are validated
like the built-in ones (an unknown key, a wrong type or a value out of range is the project's
one-line error, exit status 2), and :meth:`AdaptiveElement.check_settings` may add cross-field
checks (anything else it raises, ``sys.exit()`` included, is that one-line error too; it is given
copies of the settings, so what it changes in them changes nothing that flies). The
declarations are checked when the element is named: an own key may not have a machinery key's
name, each needs a default inside its own declaration (or ``schema.REQUIRED``), and
``LEARNING_RATES`` and ``ACTS_ONLY_IF`` name declared settings. A subclass of a built-in element
runs on the interpreted path, so that its own methods are the ones called. ``ACTS_ONLY_IF``
names own settings that act only when the others allow (``{key: (acts, why)}``, ``acts(settings)
-> bool``); such a key given where it would not act is refused. ``LEARNING_RATES`` names the
settings (numbers, or lists of numbers) that ``acrc-jsb margins`` multiplies to find the gain
margin. An element without a profile table gets the
schema's machinery defaults (``k_obs`` 0.1 rad/s), not the ones the airframe profile ships for
``acrc`` and ``nn`` (``[retrofit.acrc]``: ``k_obs`` 1): set them in the scenario's table.

**The protocol.** For every flight the harness makes a new element, ``cls(settings, retrofit)``:
``settings`` its own keys, ``retrofit`` the machinery's (defaults filled in; ``retrofit["inputs"]``
the input names, ``retrofit["intervals"]`` one ``[low, high]`` per input in SI, the airframe
profile's where the scenario gives none). Then, each control step (``control_hz``), in this order:

1. ``u = element.evaluate(x)``. ``x``: a float array of the element's inputs, in the order of
   ``inputs``, in SI (``Vt`` true airspeed [m/s], ``q`` pitch rate [rad/s], ``alpha`` [rad],
   ``theta`` [rad]), as the controllers measure them (with the scenario's sensor noise) and
   low-passed at ``input_filter_radps``; not mapped: mapping them onto ``intervals`` (e.g. to
   [-1, 1], Eq. 9) is the element's. Returns ``u``, shape (2,), in control units: ``[elevator
   (normalised: 1 = the airframe's full scale, 30 deg on the UAV; positive trailing edge down),
   throttle (0-1)]``, both increments on the baseline's commands. The harness then delays
   (``delay_s``), bounds (``authority_deg``, ``authority_throttle``), fades (alpha and airspeed
   protection) and masks (``channels``) them before adding them to the baseline's commands.
2. the harness decides which channels may adapt: ``active[j]`` is 1.0 where channel ``j`` is
   enabled and not held by the authority bound, the protections, or (``freeze_when_saturated``)
   a command at its stop; 0.0 otherwise.
3. ``element.update(s, dt, active)``. ``s``: shape (2,), the matched filtered error
   s = (b^T P b)^-1 b^T P e_f in the same control units as ``u`` (elevator normalised, throttle),
   each channel already scaled by its ``channel_rates`` factor; e_f = W(s) e with e = x_T - x_L,
   the plant minus the linear model (its rate with ``error_signal = "error_rate"``). ``dt``: the
   control period [s]. Adapt on the active channels only. The sign
   that makes the error decay, with ``u = -Theta^T phi(x)``, is ``Theta_dot = +Gamma phi s^T``
   (derived in :mod:`acrc_jsb.control.retrofit`; the paper's printed minus is positive feedback).

and for the logs ``element.n_params`` (int) and ``element.param_norm()`` (float, logged each step
as ``adaptive_param_norm``; ``metrics.json`` adds both as ``adaptive_parameters`` and
``adaptive_param_norm_final``). Both are checked, and so is ``u``: a count that is not a whole
number of 0 or more, a norm that is not a finite number of 0 or more (NaN), or an increment that
is not two finite real numbers fails the element's flight, as an exception it raises does (a
``KeyboardInterrupt`` it raises itself, with no signal, too: only a signal interrupts the run);
the other controllers still fly. The arrays given are the element's to keep or change (copies), and
so are ``settings`` and ``retrofit``: an element that changes them (its authority, its channels)
changes nothing the harness flies.
Anything random must come from a seeded setting (a setting named ``seed`` is shifted per seed of
a sweep), so that the same inputs give the same outputs. An element without a compiled kernel
runs on the interpreted path (``KIND = KIND_PYTHON``, the default): the machinery around it stays
compiled and the element is called from Python (``examples/rbf_element``, 26 Gaussians in numpy:
about 35 us per step, where the built-in elements cost about 0.2 us compiled).
"""
from __future__ import annotations

import contextlib
import copy
import math
import os

import numpy as np

from ..schema import Boolean, ListOf, Number, Table, Text, interval

CHANNELS = ("elevator", "throttle")
# element inputs: setting name -> what is measured (acrc_jsb.control.signals.MEASUREMENTS)
INPUTS = {"Vt": "airspeed_mps", "q": "q_radps", "alpha": "alpha_rad", "theta": "theta_rad"}
# compiled-kernel capacities (fixed-size memory of the compiled step, like a flight program's)
MAX_INPUTS = 4
# kernel kinds: no retrofit, the two built-in compiled elements, an element called from Python
KIND_NONE, KIND_ACRC, KIND_NN, KIND_PYTHON = 0, 1, 2, 3

RETROFIT_SETTINGS = {
    "inputs": ListOf(default=["Vt", "q"], item=Text(choices=tuple(INPUTS)), min_len=1, max_len=MAX_INPUTS,
                     unique=True, doc="what the element approximates on (the paper: Vt and q)"),
    # +-1e4 in SI: beyond any airspeed [m/s] or angle and rate [rad, rad/s] a UAV flies, and far from
    # where hi - lo overflows
    "intervals": ListOf(item=interval(None, -1e4, 1e4), min_len=1, max_len=MAX_INPUTS, unit="SI of each input",
                        doc="each input's [low, high], mapped to [-1, 1] (Eq. 9) and clamped; default: the "
                            "airframe profile's (Vt 0.6-1.4 x the design speed, q +-0.6 rad/s)"),
    "input_filter_radps": Number(1.0, lo=0.0, hi=1000.0, unit="rad/s",
                                 doc="a first-order low-pass on the element's inputs at this bandwidth (0: none): "
                                     "what the element may learn as a function of them is then slower than the "
                                     "short period"),
    "lambda": Number(10.0, lo=0.0, above=True, hi=1000.0, unit="rad/s",
                     doc="the error filter W(s) = lambda/(s + lambda), Eqs. 15-16 (the paper: 10)"),
    "error_signal": Text("error", choices=("error", "error_rate"),
                         doc="what W(s) filters: the error x_T - x_L (the project's reading) or its rate, "
                             "y_T dot - y_L dot (Eq. 15 as printed)"),
    "throttle_direction": Text("rpm", choices=("rpm", "quasi_static"),
                               doc="where the throttle increment is taken to act in the matched projection: on "
                                   "the propeller's rpm (where it structurally acts) or on the airframe once the "
                                   "propeller has spun up"),
    "channels": ListOf(default=["elevator"], item=Text(choices=CHANNELS), min_len=1, max_len=2, unique=True,
                       doc="the commands the increment is added to"),
    "channel_rates": ListOf(default=[1.0, 0.1], item=Number(lo=0.0, hi=100.0), min_len=2, max_len=2,
                            unit="1", doc="a factor on the learning rate of each channel (elevator, throttle): "
                                          "the matched error of channel j is scaled by it before the element adapts"),
    "authority_deg": Number(8.0, lo=0.0, hi=90.0, unit="deg",
                            doc="the elevator increment is held within +-this (bounded authority: it can take no "
                                "more than this from the baseline); no adaptation while it is held there"),
    "authority_throttle": Number(1.0, lo=0.0, hi=1.0, unit="0-1", doc="the same for the throttle increment"),
    "alpha_protection_deg": ListOf(item=Number(lo=-90.0, hi=90.0), min_len=2, max_len=2, increasing=True,
                                   unit="deg", doc="the alpha range where the linear model holds: beyond it the "
                                   "elevator increment that would take alpha further out fades away (default: the "
                                   "profile's envelope alpha range narrowed by 5 deg below and 8 deg above)"),
    "alpha_protection_band_deg": Number(3.0, lo=0.1, hi=30.0, unit="deg",
                                        doc="the alpha over which that increment fades to nothing"),
    "airspeed_protection_kmh": ListOf(item=Number(lo=0.0, hi=3000.0), min_len=2, max_len=2, unit="km/h",
                                      doc="[start, zero]: below start no adaptation on the elevator and the nose-up "
                                          "increment fades, to nothing at zero (default: 1.15 and 1.05 times the "
                                          "profile's minimum speed)"),
    "freeze_when_saturated": Boolean(True, doc="no adaptation on a channel while its total command is at a stop"),
    "k_obs": Number(0.1, lo=1e-3, hi=100.0, unit="rad/s",   # below 1e-3 the Lyapunov solve is ill-conditioned
                    doc="output injection k (x_T - x_L) of the series-parallel linear model"),
    "delay_s": Number(0.0, lo=0.0, hi=0.5, unit="s",
                      doc="a pure delay on the adaptive increment (what acrc-jsb margins searches)"),
}


class AdaptiveElement:
    """Base class of an adaptive element (see the module docstring for the protocol).

    Subclasses set ``SETTINGS`` (their own keys; the retrofit's keys above are shared by all and
    handed over as ``retrofit``), ``LEARNING_RATES``, a one-line ``description`` and implement
    ``n_params``, :meth:`evaluate`, :meth:`update` and :meth:`param_norm`; ``KIND`` is for the
    built-in compiled kernels only. ``self.u`` is a (2,) array an element may return from
    :meth:`evaluate`.
    """

    SETTINGS: dict = {}
    LEARNING_RATES: tuple = ()
    # {key: (acts(settings) -> bool, why)}: an own setting that does nothing unless the others allow;
    # given where it would not act, it is refused (nothing silently ignored)
    ACTS_ONLY_IF: dict = {}
    KIND = KIND_PYTHON
    description = ""

    def __init__(self, settings: dict, retrofit: dict):
        self.settings = settings
        self.retrofit = retrofit
        self.u = np.zeros(2)

    @classmethod
    def check_settings(cls, source, prefix, settings, retrofit):
        """Cross-field checks beyond the declared ranges (raise the project's one-line error). It is
        given copies of the settings: what it changes in them changes nothing that flies."""

    @property
    def n_params(self) -> int:
        """How many parameters the element adapts."""
        raise NotImplementedError

    def evaluate(self, x) -> np.ndarray:
        """The increments u (2,) [elevator normalised, throttle 0-1] for the inputs x (SI, in the
        order of ``inputs``)."""
        raise NotImplementedError

    def update(self, s, dt, active) -> None:
        """Adapt on the matched error s (2,) [control units] over dt [s], on the channels where
        active (2,) is 1.0; called after :meth:`evaluate` with the same step's inputs."""
        raise NotImplementedError

    def param_norm(self) -> float:
        """The parameters' Euclidean norm (logged; its growth is how drift shows)."""
        raise NotImplementedError


@contextlib.contextmanager
def own_code(what):
    """Around an element's own code (``what`` names it): a KeyboardInterrupt the element raises
    itself, with no signal, is its failure (:class:`acrc_jsb.errors.ElementError`), not Ctrl-C; a
    signal's interrupt passes as it is."""
    from ..interrupts import is_signal

    try:
        yield
    except KeyboardInterrupt as exc:
        if is_signal(exc):
            raise
        raise stray_interrupt(what, exc) from None


def stray_interrupt(what, exc):
    """The element's failure that a KeyboardInterrupt raised by its own code (``what``), not by a
    signal, stands for."""
    from ..errors import ElementError

    return ElementError(f"{what} raised {type(exc).__name__} itself, with no signal: a failure of the element, "
                        "not an interrupt")


def kernel_kind(el):
    """The compiled kernel element ``el`` runs on: a built-in element's own for its exact class; any
    other, a subclass of a built-in included (its overrides must be the ones called), runs on the
    interpreted path (KIND_PYTHON)."""
    cls = type(el)
    return cls.KIND if (cls.__module__, cls.__name__) in BUILTIN.values() else KIND_PYTHON


def checked_increment(u, t_s):
    """An element's ``evaluate()``: two finite real numbers (a vector of shape (2,): a (2, 1) or
    (1, 2) array is a sign of a law that mixed up its shapes), or :class:`ElementError`. A masked
    array with an entry masked is none: its data there is whatever the array held, and was flown."""
    a = np.asarray(u)
    if a.dtype.kind in "iuf" and a.shape == (2,) and not (np.ma.isMaskedArray(u) and np.ma.getmaskarray(u).any()):
        with np.errstate(over="ignore"):
            a = a.astype(np.float64)         # as flown: a long double beyond the largest float is inf
        if bool(np.all(np.isfinite(a))):
            return a
    from ..errors import ElementError, shown

    masked = " (a masked entry is none)" if np.ma.isMaskedArray(u) and np.ma.getmaskarray(u).any() else ""
    raise ElementError(f"the element's evaluate() returned {shown(u)} at t = {t_s:.3f} s: it must be two finite real "
                       f"numbers, [elevator, throttle] (a vector of shape (2,)){masked}")


def guarded(source, prefix, what, call):
    """Run an element's own declaration or check (``what``) while its settings are validated:
    the project's own errors and a signal pass as they are; anything else it raises (an error, a
    ``sys.exit()``, a ``KeyboardInterrupt`` of its own) is the one-line error of bad input."""
    from ..errors import AcrcError, ExitRefused, ScenarioError, described
    from ..interrupts import is_signal
    from ..process_state import no_exit

    try:
        with no_exit(f"the element's {what}"):     # an os._exit(0) there ended the program, status 0
            return call()
    except ExitRefused as exc:
        where = f"{source}: {prefix.rstrip('.')}" if prefix else source
        raise ScenarioError(f"{where}: {exc}") from None
    except AcrcError:
        raise
    except BaseException as exc:          # noqa: B036 (an element's sys.exit() or its own BaseException)
        if isinstance(exc, KeyboardInterrupt) and is_signal(exc):
            raise
        where = f"{source}: {prefix.rstrip('.')}" if prefix else source
        raise ScenarioError(f"{where}: the element's {what} failed: {described(exc)}") from None


def checked_norm(norm, t_s):
    """An element's ``param_norm()``: a finite number of 0 or more, or :class:`ElementError`."""
    value = _as(float, norm, (int, float, np.integer, np.floating))
    if value is not None and 0.0 <= value < math.inf:
        return value
    from ..errors import ElementError, shown

    raise ElementError(f"the element's param_norm() returned {shown(norm)} at t = {t_s:.3f} s: it must be a finite "
                       "number, 0 or more (the parameters' Euclidean norm)")


def _as(kind, value, types):
    """``kind(value)`` for a number of ``types`` (never a boolean), or None: the value converted is
    the one checked and used, so a subclass whose ``__float__`` or ``__int__`` lies is caught."""
    if not isinstance(value, types) or isinstance(value, (bool, np.bool_)):
        return None
    try:
        out = kind(value)
    except Exception:              # noqa: BLE001 a conversion that raises: not a number
        return None
    return out if type(out) is kind else None


def checked_count(n):
    """An element's ``n_params``: a whole number from 0 to :data:`MAX_PARAMS`, or :class:`ElementError`."""
    value = _as(int, n, (int, np.integer))
    if value is not None and 0 <= value <= MAX_PARAMS:
        return value
    from ..errors import ElementError, shown

    raise ElementError(f"the element's n_params is {shown(n)[:60]}: it must be a whole number from 0 to "
                       f"{MAX_PARAMS} (how many parameters it adapts)")


MAX_PARAMS = 2 ** 53     # a count every JSON reader takes exactly (a double's integers); no memory holds more


def layer(under, over, interval_of=None):
    """Settings ``over`` laid over ``under`` (a scenario's over its airframe's, ``--set`` over a
    scenario's). Intervals belong to the inputs they were given with: where ``over`` changes
    ``inputs`` without giving ``intervals``, each input keeps the interval ``under`` gave it (the
    same inputs reordered keep theirs: the profile's were dropped unseen), and an input ``under``
    did not have takes ``interval_of(input)`` (its default); without ``interval_of``, the intervals
    go and every input's default applies."""
    out = {**under, **over}
    default = RETROFIT_SETTINGS["inputs"].default
    was = list(under.get("inputs", default))
    if "inputs" in over and "intervals" not in over and list(over["inputs"]) != was:
        out.pop("intervals", None)
        given = under.get("intervals")
        if isinstance(given, list) and isinstance(over["inputs"], list) and len(given) == len(was) and \
                all(isinstance(n, str) for n in over["inputs"]):
            carried = dict(zip(was, given))
            if all(n in carried for n in over["inputs"]) or interval_of is not None:
                out["intervals"] = [carried[n] if n in carried else interval_of(n) for n in over["inputs"]]
    return out


def acts(cls, own, key):
    """Whether own setting ``key`` of element ``cls`` acts, given its settings ``own``."""
    return key in cls.SETTINGS and (key not in cls.ACTS_ONLY_IF or bool(guarded(
        f"element {cls.__module__}:{cls.__qualname__}", "", f"ACTS_ONLY_IF[{key!r}]",
        lambda: bool(cls.ACTS_ONLY_IF[key][0](own)))))


REQUIRED_METHODS = ("n_params", "evaluate", "update", "param_norm")   # what an element must define


def schema_for(element_cls):
    """The whole ``[controllers.NAME]`` table of an element: the retrofit's keys and its own."""
    return Table(fields={**RETROFIT_SETTINGS, **element_cls.SETTINGS})


# the built-in elements, by the controller name a scenario or the command line uses
BUILTIN = {"acrc": ("acrc_jsb.control.acrc", "ChebyshevElement"),
           "nn": ("acrc_jsb.control.network", "NetworkElement")}


ENTRY_POINT_GROUP = "acrc_jsb.elements"


NAME_MAX_BYTES = 200   # a controller's name in a file name: .heatmap_rms_NAME.png.XXXXXXXX.acrc-part within 255


def element_class(name, source="<controllers>", field="controllers.run", unknown=None):
    """The element class a controller name stands for: ``acrc``, ``nn``, an element registered by an
    installed package under the entry-point group ``acrc_jsb.elements``, or ``module:Class``.
    ``unknown``: ``(names, words)``, what an unknown name is told is near and allowed (margins and
    tune: the adaptive elements alone), instead of every controller."""
    import importlib
    from importlib import metadata

    from ..errors import described, did_you_mean, field_error
    from ..interrupts import reraise_signal
    from ..process_state import kept

    if name in BUILTIN:
        module, attr = BUILTIN[name]
        return getattr(importlib.import_module(module), attr)
    size = len(str(name).encode("utf-8", "surrogatepass"))
    if size > NAME_MAX_BYTES:
        raise field_error(source, field, f"{str(name)[:40]}...", f"is {size} "
                          f"bytes long; a controller's name is at most {NAME_MAX_BYTES} (it names its output files, "
                          f"timeseries_NAME.csv and the heat maps, which the file system limits to 255)")
    try:
        registered = {ep.name: ep for ep in metadata.entry_points(group=ENTRY_POINT_GROUP)}
    except Exception:                      # a broken installation's metadata: only the other ways
        registered = {}
    if name in registered:
        import re

        if not re.fullmatch(r"[A-Za-z0-9_][A-Za-z0-9_.+-]*", name):     # it names output files: never a path
            raise field_error(source, field, name, "is registered (entry point group acrc_jsb.elements) under a "
                                                   "name that is not a plain name: letters, digits and _ . + -, "
                                                   "not starting with '.' or '-', no '/' or space; register it "
                                                   "under one, or name it module:Class")
        try:
            with kept(f"{name}: its module, imported,"):
                cls = registered[name].load()
        except BaseException as exc:     # noqa: B036 a module that calls sys.exit() or raises its own BaseException
            reraise_signal(exc)
            raise field_error(source, field, name, f"the element registered as {name!r} cannot be loaded: "
                                                   f"{described(exc)}") from None
    elif ":" in name:
        module, _, attr = name.partition(":")
        try:
            with kept(f"{name}: its module, imported,"):
                mod = importlib.import_module(module)
        except BaseException as exc:     # noqa: B036 an import error, any error the module raises, sys.exit(), its own
            reraise_signal(exc)
            raise field_error(source, field, name, f"cannot import module {module!r}: {described(exc)}") from None
        cls = getattr(mod, attr, None)
        if cls is None:
            raise field_error(source, field, name, f"module {module!r} has no {attr!r}")
    else:
        known = ["baseline", *BUILTIN, *registered]
        near, words = unknown or (known, f"{', '.join(known)}, or module:Class of an adaptive element")
        raise field_error(source, field, name, f"unknown controller; {did_you_mean(name, near)}allowed: {words}")
    if not (isinstance(cls, type) and issubclass(cls, AdaptiveElement)):
        raise field_error(source, field, name, "is not a subclass of acrc_jsb.control.element.AdaptiveElement")
    import inspect

    from .. import schema as S

    missing = sorted(set(getattr(cls, "__abstractmethods__", ())) | {
        m for m in REQUIRED_METHODS if getattr(cls, m, None) is getattr(AdaptiveElement, m)})
    if inspect.isabstract(cls) or missing:
        raise field_error(source, field, name, f"is abstract: it does not define {', '.join(missing)}")
    declared = getattr(cls, "SETTINGS", None)
    if not isinstance(declared, dict):
        raise field_error(source, field, name, "its SETTINGS must be a dict of acrc_jsb.schema fields")
    for key, f in declared.items():
        if not isinstance(key, str) or not isinstance(f, S.Field):
            raise field_error(source, field, name, f"its SETTINGS[{key!r}] = {f!r} is not an acrc_jsb.schema field "
                                                   "(Number, Boolean, Text, ListOf, ...)")
    _check_declarations(cls, declared, lambda why: field_error(source, field, name, why))
    _remember_source(cls)
    return cls


_SOURCE_AT_IMPORT = {}      # {module file: SHA-256 of its bytes when this process first made the element}


def _module_file(cls):
    import sys

    f = getattr(sys.modules.get(cls.__module__), "__file__", None)
    return os.path.abspath(f) if f and os.path.isfile(f) else None


def _remember_source(cls):
    import hashlib

    f = _module_file(cls)
    if f is not None and f not in _SOURCE_AT_IMPORT:
        with open(f, "rb") as fh:
            _SOURCE_AT_IMPORT[f] = hashlib.sha256(fh.read()).hexdigest()


def module_files(controllers):
    """The files of the modules the plug-in elements among ``controllers`` come from (not the
    built-ins, whose code is the package's): inputs of a study, whose fingerprint and workers' checks
    take them in, so that an element edited between a study and its --resume is another study."""
    return list(dict.fromkeys(seen[0] for seen in map(source_at_import, controllers) if seen is not None))


def source_at_import(controller):
    """(module file, SHA-256 of its bytes when this process first made the element) of a plug-in
    element, or None: the code it flies, which a file edited since no longer is."""
    if controller == "baseline" or controller in BUILTIN:
        return None
    f = _module_file(element_class(controller))
    return (f, _SOURCE_AT_IMPORT.get(f)) if f is not None else None


def _check_declarations(cls, declared, bad):
    """An element's declarations agree with themselves and leave the machinery's keys alone (``bad``
    makes the one-line error from what is wrong)."""
    from .. import schema as S

    for key, f in declared.items():
        if key in RETROFIT_SETTINGS:
            raise bad(f"its SETTINGS[{key!r}] has the name of a key of the harness's machinery (acrc_jsb.control."
                      "element.RETROFIT_SETTINGS), which it would replace; name it otherwise")
        if f.default is S.ABSENT and not isinstance(f, S.Table):
            raise bad(f"its SETTINGS[{key!r}] declares no default; give one (or schema.REQUIRED, for a key every "
                      "table must give)")
        if f.default not in (S.ABSENT, S.REQUIRED):
            try:
                f.check(f.default)
            except S.Invalid as exc:
                raise bad(f"its SETTINGS[{key!r}] default {f.default!r} is outside its own declaration: {exc}") from None
    rates = getattr(cls, "LEARNING_RATES", ())
    # a learning rate is a real number: margins scales it by real factors (a whole-number one failed
    # the gain search on a value of its own making, 9.99999999)
    real = (lambda f: isinstance(f, S.Number) and not f.integer)
    numbers = (lambda f: real(f) or (isinstance(f, S.ListOf) and real(f.item)))
    if not isinstance(rates, (tuple, list)) or any(not isinstance(k, str) or k not in declared or not numbers(declared[k])
                                                   for k in rates):
        raise bad(f"its LEARNING_RATES = {rates!r} must name settings it declares in SETTINGS, each a Number that is "
                  "not integer=True, or a ListOf such numbers (margins scales the learning rates by real factors)")
    acts = getattr(cls, "ACTS_ONLY_IF", {})
    if not isinstance(acts, dict) or any(
            k not in declared or not (isinstance(v, tuple) and len(v) == 2 and callable(v[0]) and isinstance(v[1], str))
            for k, v in acts.items()):
        raise bad(f"its ACTS_ONLY_IF = {acts!r} must map settings it declares to (acts(settings) -> bool, why)")
    if not callable(getattr(cls, "check_settings", None)):
        raise bad("its check_settings is not callable")


def check_delay(source, prefix, retro, control_hz):
    """``delay_s`` is flown as a whole number of control steps: one that is not is refused rather
    than silently rounded (0.004 s at 100 Hz would be flown as no delay at all)."""
    from ..errors import field_error
    from ..schema import step_time, whole_steps

    d = float(retro.get("delay_s", 0.0))
    steps = d * control_hz
    if whole_steps(d, control_hz) is None:
        raise field_error(source, prefix + "delay_s", retro["delay_s"],
                          f"must be a whole number of control steps (1/control_hz = {1.0 / control_hz:g} s): "
                          f"{step_time(math.floor(steps), control_hz)} or {step_time(math.ceil(steps), control_hz)}")


def leakage_step(cls, own, control_hz):
    """(dt gamma sigma, the largest learning rate, its name) of a built-in law's sigma-modification
    as it is stepped (explicit Euler, Eq. 21: Theta += -dt Gamma sigma Theta, and so for the
    network's W and V), or None where the element's law is not a built-in one or has no leakage. At
    1 or more each step flips the parameters' sign; past 2 they grow without bound (sigma = 70
    with gamma 3 at 100 Hz: 2.1, a parameter norm of 3e30 in 10 s)."""
    if getattr(cls, "KIND", KIND_PYTHON) == KIND_PYTHON or not own.get("sigma"):
        return None
    rates = [(v, k) for k in cls.LEARNING_RATES for v in (own[k] if isinstance(own[k], list) else [own[k]])]
    rate, name = max(rates)
    return rate * own["sigma"] / control_hz, rate, name


def default_interval(input_name, profile, design_speed_kmh):
    """An input's interval where a scenario gives none: the airframe profile's."""
    import math

    cheb = profile["chebyshev"]
    if input_name == "Vt":
        vt = cheb["vt_mps"]
        if vt is None:
            v = design_speed_kmh / 3.6
            vt = [0.6 * v, 1.4 * v]
        return [float(vt[0]), float(vt[1])]
    if input_name == "q":
        return [float(x) for x in cheb["q_radps"]]
    if input_name == "alpha":
        return [math.radians(x) for x in profile["envelope"]["alpha_deg"]]
    return [-0.5, 0.5]                   # theta, rad


def reachable(input_name, profile):
    """(low, high, unit, why) that an input cannot leave in flight: the profile's envelope for the
    airspeed and alpha (beyond it a run has diverged), +-90 deg for the pitch attitude; None for
    the pitch rate, which nothing bounds."""
    import math

    env = profile["envelope"]
    if input_name == "Vt":
        return env["speed_kmh"][0] / 3.6, env["speed_kmh"][1] / 3.6, "m/s", "the profile's envelope.speed_kmh"
    if input_name == "alpha":
        return (math.radians(env["alpha_deg"][0]), math.radians(env["alpha_deg"][1]), "rad",
                "the profile's envelope.alpha_deg")
    if input_name == "theta":
        return -math.pi / 2, math.pi / 2, "rad", "a pitch attitude within +-90 deg"
    return None


# An interval this many times wider than all its input can reach leaves the input a tenth of it or
# less: the polynomials see it nearly constant, as an alpha interval written in degrees for radians
# ([-15, 20] against the envelope's 0.61 rad) does, flown as if fine.
WIDEST_OVER_REACH = 10.0


def check_reached(source, prefix, inputs, intervals, profile):
    """An input's interval wholly outside what the input can reach (:func:`reachable`; a Vt given in
    km/h) holds the input at one end for the whole flight, so which interval it is changes nothing:
    refused; so is one more than :data:`WIDEST_OVER_REACH` times as wide as that reach (degrees
    written for radians)."""
    from ..errors import field_error

    for j, (name, (lo, hi)) in enumerate(zip(inputs, intervals)):
        reach = reachable(name, profile)
        if reach is not None and (hi <= reach[0] or lo >= reach[1]):
            raise field_error(source, prefix + "intervals", intervals, f"intervals[{j}] = [{lo:g}, {hi:g}] for {name} "
                              f"lies wholly outside the {reach[0]:.4g} to {reach[1]:.4g} {reach[2]} that {name} can "
                              f"reach ({reach[3]}), so the input is held at one end for the whole flight "
                              f"and the interval changes nothing; give it in {reach[2]}, overlapping that range")
        if reach is not None and hi - lo > WIDEST_OVER_REACH * (reach[1] - reach[0]):
            raise field_error(source, prefix + "intervals", intervals, f"intervals[{j}] = [{lo:g}, {hi:g}] for {name} "
                              f"is {(hi - lo) / (reach[1] - reach[0]):.0f} times as wide as the {reach[0]:.4g} to "
                              f"{reach[1]:.4g} {reach[2]} that {name} can reach ({reach[3]}), so the input moves over "
                              f"a tenth of it or less and the polynomials see it nearly constant; give it in "
                              f"{reach[2]}, about that range")


def settings(cls, source, prefix, table, profile, design_speed_kmh, airframe=True, inherited=(), overridable=False):
    """Validate a ``[controllers.NAME]`` table for element ``cls``; return (own, retrofit) settings.

    Intervals left out default to the airframe profile's, one per input. ``airframe``: the element
    flies the profile's airframe, so an interval its input can never enter is refused (False for
    an element made alone, on a plant of the caller's: :func:`make` without a profile).
    ``inherited``: {key: (source, prefix)} of the keys of ``table`` that are the airframe's
    defaults (its profile's ``[retrofit.NAME]``), not the table's own: one that a setting of the
    table's own leaves with nothing to do (the profile's ``authority_throttle`` where the scenario
    adapts the elevator alone) is a default set aside, not an error of the table's; one that keeps
    a channel the table adapts from acting is named where it was given. ``overridable``: the table
    may yet have settings laid over it (a scenario as it loads, before ``--set`` or the API's
    ``settings``), so learning rates that are all 0 only by the element's declared defaults are
    left for the table as flown to answer (:func:`acrc_jsb.studies.runner.element_settings`).
    """
    from ..errors import field_error

    full = schema_for(cls).validate(source, prefix, table)
    whole, inherited = table, dict(inherited)
    table = {k: v for k, v in table.items() if k not in inherited}    # what the checks below judge
    retro = {k: full[k] for k in RETROFIT_SETTINGS if k in full}
    own = {k: full[k] for k in cls.SETTINGS}
    if "intervals" not in retro:
        retro["intervals"] = [default_interval(n, profile, design_speed_kmh) for n in retro["inputs"]]
    if "airspeed_protection_kmh" not in retro:
        v_min = float(profile["envelope"]["speed_kmh"][0])
        retro["airspeed_protection_kmh"] = [1.15 * v_min, 1.05 * v_min]
    elif not retro["airspeed_protection_kmh"][0] > retro["airspeed_protection_kmh"][1]:
        raise field_error(source, prefix + "airspeed_protection_kmh", retro["airspeed_protection_kmh"],
                          "[start, zero] with start above zero")
    if "alpha_protection_deg" not in retro:
        lo, hi = profile["envelope"]["alpha_deg"]
        retro["alpha_protection_deg"] = [float(lo) + 5.0, float(hi) - 8.0]
        if not retro["alpha_protection_deg"][0] < retro["alpha_protection_deg"][1]:
            raise field_error(source, prefix + "alpha_protection_deg", None,
                              f"the default, the envelope's alpha_deg [{lo:g}, {hi:g}] narrowed by 5 and 8 deg, is "
                              "empty (the element would never act); give alpha_protection_deg = [low, high], or "
                              "widen the profile's envelope.alpha_deg")
    if "elevator" not in retro["channels"]:     # the same for the elevator's own settings
        given = [k for k in ("authority_deg", "alpha_protection_deg", "alpha_protection_band_deg",
                             "airspeed_protection_kmh") if k in table]
        if "channel_rates" in table and table["channel_rates"][0] != RETROFIT_SETTINGS["channel_rates"].default[0]:
            given.append("channel_rates")
        if given:
            raise field_error(source, prefix + given[0], table[given[0]], "sets the elevator channel, which does not "
                              f"adapt here (channels = {retro['channels']}); add \"elevator\" to channels or leave "
                              "it out")
    if "throttle" not in retro["channels"]:     # settings of a channel that does not adapt would do nothing
        given = [k for k in ("authority_throttle", "throttle_direction") if k in table]
        if "channel_rates" in table and table["channel_rates"][1] != RETROFIT_SETTINGS["channel_rates"].default[1]:
            given.append("channel_rates")
        if given:
            raise field_error(source, prefix + given[0], table[given[0]], "sets the throttle channel, which does not "
                              f"adapt here (channels = {retro['channels']}); add \"throttle\" to channels or leave "
                              "it out")
    for j, channel in enumerate(CHANNELS):          # an adapting channel that could never act
        if channel not in retro["channels"]:
            continue
        authority = "authority_deg" if channel == "elevator" else "authority_throttle"
        for key, value, why in (("channel_rates", retro["channel_rates"][j], f"its {channel} rate is 0, so the "
                                 f"{channel} never adapts"),
                                (authority, retro[authority], f"it holds the {channel} increment at 0")):
            if (value == 0) and key in whole:
                src, pre = inherited.get(key, (source, prefix))
                raise field_error(src, pre + key, whole[key], f"{why}, and the {channel} adapts here "
                                  f"(channels = {retro['channels']}); leave {channel} out of channels instead")
    rates = [v for k in cls.LEARNING_RATES for v in (own[k] if isinstance(own[k], list) else [own[k]])]
    given = next((k for k in cls.LEARNING_RATES if k in table or k in inherited), None)
    if rates and all(v == 0 for v in rates) and (given is not None or not overridable):
        # (zero by the declaration alone, in a table settings may yet be laid over: the table as flown answers)
        given = next((k for k in cls.LEARNING_RATES if k in table), None)
        src, pre = source, prefix
        if given is None:                # not the table's: the profile's default, or the element's declared one
            given = next((k for k in cls.LEARNING_RATES if k in inherited), cls.LEARNING_RATES[0])
            src, pre = inherited.get(given, (f"{cls.__module__}:{cls.__qualname__}'s declared default (its "
                                             f"SETTINGS, not given in {source})", ""))
        raise field_error(src, pre + given, table.get(given, own[given]), "every learning rate "
                          f"({', '.join(cls.LEARNING_RATES)}) is 0: the element would never adapt and would fly "
                          "as the baseline; give a rate above 0")
    if len(retro["intervals"]) != len(retro["inputs"]):
        raise field_error(source, prefix + "intervals", retro["intervals"], "one [low, high] pair per input")
    if "intervals" in table and airframe:    # the profile's own are checked against its envelope as it loads
        check_reached(source, prefix, retro["inputs"], retro["intervals"], profile)
    for key, (acts, why) in cls.ACTS_ONLY_IF.items():
        if key in table and not guarded(source, prefix, f"ACTS_ONLY_IF[{key!r}]", lambda: bool(acts(own))):
            raise field_error(source, prefix + key, table[key], f"does nothing here: {why}; leave it out")
    # given copies: what a check changes (the harness's authority, channels) changes nothing flown
    guarded(source, prefix, "check_settings",
            lambda: cls.check_settings(source, prefix, copy.deepcopy(own), copy.deepcopy(retro)))
    return own, retro


def make(name, table=None, profile=None, design_speed_kmh=120.0, source="<settings>"):
    """An element by controller name from a settings table (as under ``[controllers.NAME]``).

    Without ``intervals`` in the table, ``profile`` (an airframe profile) supplies them; the
    paper's UAV's are used where no profile is given.
    """
    airframe = profile is not None
    if profile is None:
        profile = {"chebyshev": {"vt_mps": [20.0, 45.0], "q_radps": [-0.6, 0.6]},
                   "envelope": {"alpha_deg": [-15.0, 20.0], "speed_kmh": [75.0, 160.0]}}
    cls = element_class(name)
    own, retro = settings(cls, source, f"controllers.{name}.", dict(table or {}), profile, design_speed_kmh,
                          airframe)
    return cls(own, retro)
