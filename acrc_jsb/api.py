"""A Python API for notebooks and scripts: load a scenario, change its settings, fly it, read the
result as pandas DataFrames and dicts, and write it as ``acrc-jsb run`` does (``docs/api.md``).

    from acrc_jsb import api

    flight = api.Flight("case2", settings={"acrc": {"order": 5}}, controllers=["baseline", "acrc"])
    result = flight.fly()
    result.timeseries["acrc"]                      # DataFrame: the columns of timeseries_acrc.csv
    result.metrics["acrc"]["altitude_error_rms_m"]   # dict: the entries of metrics.json
    result.write("runs/case2_order5")

A thin layer over :mod:`acrc_jsb.studies.scenario` (loading, validation, ``with_duration``),
:mod:`acrc_jsb.studies.runner` (``with_settings``, ``fly_all``) and
:mod:`acrc_jsb.outputs.results` (``metrics_document``, ``write_run``): the same flights, the same
validation (a bad input raises :class:`acrc_jsb.errors.AcrcError` with the command line's one-line
message) and the same files as the command line.
"""
from __future__ import annotations

import threading
from dataclasses import dataclass

from .outputs import results
from .studies import runner
from .studies import scenario as SC

_FLYING = threading.Lock()     # one flight at a time in a process (Flight.fly): JSBSim's output is quieted process-wide


def _check_arguments(scenario, settings, controllers, duration_s, aircraft, aircraft_dir):
    """The arguments' types, in the project's one-line error (what a file would get)."""
    import math
    import numbers
    import os

    from .errors import ScenarioError

    def bad(name, value, allowed):
        raise ScenarioError(f"api.Flight: {name} = {value!r}: {allowed}")

    if not isinstance(scenario, (str, os.PathLike)):
        bad("scenario", scenario, "must be a scenario's name or a path to its file")
    if settings is not None:
        if not isinstance(settings, dict):
            bad("settings", settings, "must be a dict {controller: {key: value}}")
        for name, table in settings.items():
            if not isinstance(name, str):
                bad("settings", settings, f"its key {name!r} must be a controller's name (a str), such as 'acrc'")
            if not isinstance(table, dict):
                bad(f"settings[{name!r}]", table, "must be a dict {key: value} of that controller's settings")
    if controllers is not None and (isinstance(controllers, str) or not isinstance(controllers, (list, tuple))
                                    or not all(isinstance(c, str) for c in controllers)):
        bad("controllers", controllers, "must be a list of controller names, such as ['baseline', 'acrc']")
    if controllers is not None and (not controllers or len(set(controllers)) != len(controllers)):
        bad("controllers", controllers, "must name at least one controller, each once")
    if duration_s is not None and (isinstance(duration_s, bool) or not isinstance(duration_s, numbers.Real)):
        bad("duration_s", duration_s, "must be a number of seconds")
    if duration_s is not None:
        try:
            finite = math.isfinite(float(duration_s))
        except OverflowError:                  # 10**400: no float holds it
            finite = False
        if not finite or not 0.1 <= float(duration_s) <= 36000:
            bad("duration_s", duration_s, "allowed 0.1 to 36000 s")
    for name, value in (("aircraft", aircraft), ("aircraft_dir", aircraft_dir)):
        if value is not None and not isinstance(value, (str, os.PathLike)):
            bad(name, value, "must be a name or a path" if name == "aircraft_dir" else "must be a name")
        if isinstance(value, str) and not value.strip():
            bad(name, value, "must not be empty (None: the scenario's own)")


MAX_SETTINGS_DEPTH = 16     # a settings table, a controller's, a list of intervals, a pair: 4 deep; far below Python's recursion


def _refuse_uncopyable(settings):
    """The first value of ``settings`` that cannot be copied (a generator, an open file), in the
    project's one-line error, naming where it is."""
    import copy

    from .errors import ScenarioError

    def walk(value, where, depth=0):
        if isinstance(value, (dict, list, tuple)) and depth > MAX_SETTINGS_DEPTH:
            raise ScenarioError(f"api.Flight settings: {where}: is nested more than {MAX_SETTINGS_DEPTH} deep (or holds "
                                "itself), where a setting is a number, a text, or a list of them or of lists (the "
                                "intervals); give the value itself")
        if isinstance(value, dict):
            for k, v in value.items():
                walk(v, f"{where}.{k}" if where else str(k), depth + 1)
        elif isinstance(value, (list, tuple)):
            for i, v in enumerate(value):
                walk(v, f"{where}[{i}]", depth + 1)
        else:
            try:
                copy.deepcopy(value)
            except Exception:                   # noqa: BLE001 whatever the value's own copying raises
                raise ScenarioError(f"api.Flight settings: {where} = {value!r}: cannot be kept as given (it cannot "
                                    "be copied); give a number, a text, a list or a dict") from None
    walk(settings, "")


def _api_words(text, controllers, aircraft=None, aircraft_dir=None):
    """A loader's warning in this API's words: its ``controllers``, ``aircraft`` and ``aircraft_dir``
    arguments where the command line's options are named."""
    import re

    for option, name, value in (("--aircraft", "aircraft", aircraft), ("--aircraft-dir", "aircraft_dir", aircraft_dir)):
        if value is not None:
            text = text.replace(f": {option} {value}: ", f": {name} = {value!r}: ")
    if controllers is not None:
        text = text.replace(f": --controllers {','.join(controllers)}: ", f": controllers = {list(controllers)!r}: ")
        text = text.replace("(--controllers = ", "(controllers = ")
        text = re.sub(r"\(--controllers \.\.\.,([^)]*)\)", lambda m: f"(controllers = [..., {m.group(1)!r}])", text)
    return text


class Flight:
    """A scenario ready to fly.

    ``scenario``: a name in ``scenarios/`` or a path to a scenario file. ``settings``: {controller:
    {key: value}} over the scenario's ``[controllers.NAME]`` tables (``{"acrc": {"order": 5}}``,
    ``{"baseline": {"gains": {"k_theta": 3.0}}}``), validated like them. ``controllers``: the
    controllers to fly instead of the scenario's ``run`` list (built-in names, an element's
    registered name, or ``module:Class``). ``duration_s``: fly this long instead (events beyond it
    dropped). ``aircraft``, ``aircraft_dir``: another airframe, as ``--aircraft`` and
    ``--aircraft-dir``.
    """

    def __init__(self, scenario, settings=None, controllers=None, duration_s=None, aircraft=None, aircraft_dir=None):
        _check_arguments(scenario, settings, controllers, duration_s, aircraft, aircraft_dir)
        import copy

        try:                                    # what was checked is what flies: the caller's dict may change later
            settings = copy.deepcopy(settings)
        except Exception:                       # noqa: BLE001 a value that cannot be kept as given (a generator)
            _refuse_uncopyable(settings)
            raise
        try:
            sc = SC.load(scenario, controllers=controllers, aircraft=aircraft, aircraft_dir=aircraft_dir)
        except OSError as exc:                    # a name too long for the file system: a path given, bad input
            import errno

            if exc.errno != errno.ENAMETOOLONG:
                raise
            from .errors import name_too_long

            raise SC.ScenarioError(f"api.Flight: a path given, {name_too_long(exc.filename, exc.strerror)}") from None
        except SC.ScenarioError as exc:          # the loader speaks of the command line's options: these are ours
            text = str(exc)
            if not text.startswith("the command line: "):
                raise
            raise SC.ScenarioError("api.Flight: " + text[len("the command line: "):].replace(
                "--aircraft-dir = ", "aircraft_dir = ").replace("--aircraft = ", "aircraft = ").replace(
                "--aircraft-dir", "aircraft_dir").replace("--controllers = ", "controllers = ")) from None
        if duration_s is not None:
            sc = SC.with_duration(sc, float(duration_s), "duration_s", "api.Flight")
        runner.check_overrides(settings or {}, "api.Flight settings")
        not_flown = [c for c in settings or {} if c not in sc.controllers and c != "baseline"]
        if not_flown:                          # as evaluate --set: a setting that would do nothing is refused
            from .errors import ScenarioError

            raise ScenarioError(f"api.Flight: settings[{not_flown[0]!r}]: {not_flown[0]!r} is not flown; flown: "
                                f"{', '.join(sc.controllers)}")
        self.scenario = runner.with_settings(sc, settings or {}, "api.Flight settings")
        import warnings

        for w in sc.warnings:       # what acrc-jsb run prints on stderr: a step left out, low turbulence, ...
            warnings.warn(_api_words(w, controllers, aircraft, aircraft_dir), stacklevel=2)

    @property
    def controllers(self):
        """The controllers :meth:`fly` flies, in order."""
        return list(self.scenario.controllers)

    def fly(self):
        """Fly every controller, one after the other; return a :class:`Result`.

        A controller that fails or diverges is recorded in its result (``status``, ``reason``)
        and the others still fly, as with ``acrc-jsb run`` (a ``KeyboardInterrupt`` an element raises
        itself, too: while it flies, Ctrl-C's is told apart by its signal). On Ctrl-C the interrupt is
        raised with what was flown as its ``partial`` :class:`Result`.
        """
        from .interrupts import tagged_ctrl_c

        if not _FLYING.acquire(blocking=False):
            from .errors import ScenarioError

            raise ScenarioError("Flight.fly: another flight is flying in this process (from another thread); the "
                                "harness quiets JSBSim's output for the whole process while it loads, so flights "
                                "run one at a time here: fly in processes for parallel flights (acrc-jsb evaluate, "
                                "sweep, or a process pool)")
        flown = []
        try:
            with tagged_ctrl_c():              # an element's own KeyboardInterrupt then fails it alone
                interrupt = runner.fly_all(self.scenario, flown)
        finally:
            _FLYING.release()
        if interrupt is not None:
            interrupt.partial = Result(self.scenario, tuple(flown))
            raise interrupt
        return Result(self.scenario, tuple(flown))


@dataclass(frozen=True)
class Result:
    """What a :class:`Flight` flew: the scenario as flown and one
    :class:`acrc_jsb.studies.runner.RunResult` per controller (``runs``)."""

    scenario: SC.Scenario
    runs: tuple

    @property
    def timeseries(self):
        """{controller: DataFrame}, one row per simulation step, in the units of the timeseries
        files (README, "Reading the outputs"); the adaptive columns (``u_ad_elevator_deg``, ...)
        for the adaptive controllers."""
        return {r.controller: r.timeseries for r in self.runs}

    @property
    def metrics(self):
        """{controller: {metric: value}}: ``status`` and the metrics of ``metrics.json``."""
        return results.metrics_document(self.scenario, list(self.runs))["controllers"]

    def write(self, out_dir, plots=True, force=False):
        """Write the timeseries, ``metrics.json`` and (``plots``) the figures into ``out_dir`` as
        ``acrc-jsb run --out DIR`` does, all or nothing; an existing folder is replaced only with
        ``force``. Returns the metrics document, with ``written_to``. A result that holds an
        interrupted flight (an interrupt's ``partial``) is written as ``run`` writes one: to
        ``out_dir.partial``, its metrics saying ``"complete": false``."""
        import os

        from .errors import ScenarioError

        if not isinstance(out_dir, (str, os.PathLike)) or not str(out_dir).strip():
            raise ScenarioError(f"Result.write: out_dir = {out_dir!r}: must be a folder's path")
        for name, value in (("plots", plots), ("force", force)):
            if not isinstance(value, bool):
                raise ScenarioError(f"Result.write: {name} = {value!r}: must be True or False")
        from .errors import OutputError

        empty = results.nothing_to_replace(out_dir) if force else ""
        if empty:
            import warnings

            warnings.warn(f"Result.write: force=True: {out_dir} {empty}, so there is nothing to replace and giving it "
                          "changes nothing", stacklevel=2)
        try:
            partial = any(r.status == "interrupted" for r in self.runs)
            return results.write_run(out_dir, self.scenario, list(self.runs), plots=plots, force=force,
                                     partial=partial)
        except OutputError as exc:             # the command line's words for the API's arguments
            raise OutputError(str(exc).replace("--out = ", "out_dir = ").replace("--out:", "out_dir:")
                              .replace("pass --force", "pass force=True")
                              .replace("--force:", "force=True:").replace("another --out", "another out_dir")
                              .replace("(nothing was run or written)", "(nothing was written)")
                              .replace("(nothing was run)", "(nothing was written)")) from None
