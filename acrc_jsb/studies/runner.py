"""The fixed-rate closed loop: JSBSim stepped at ``sim_hz``, the controller run at ``control_hz``.

Each run: trim at the design point (the baseline's feed-forward and design model), then trim at the
scenario's initial condition, hand the trim solution to the stick commands, and fly the schedule.
Every simulation step is logged into a preallocated array; the result is a pandas DataFrame in
the output units of the timeseries contract (deg, km/h, m, norm).
"""
from __future__ import annotations

import copy
import math
import sys
import time
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from .. import schema as S
from ..control import element as EL
from ..control import reference_model as RM
from ..control.baseline import BaselineAutopilot, BaselineGains, DesignTrim
from ..control.design import LinearAirframe, airframe_model
from ..control.retrofit import Retrofit
from ..control.signals import ADAPTIVE_COLUMNS, BASE_COLUMNS
from ..control.step import PARAMS_NOT_FINITE, Controller, compile_all, new_log
from ..sim.jsbsim_adapter import Simulator, TrimPoint
from ..units import DEG_PER_RAD, KMH_PER_MPS, MPS_PER_KMH


@dataclass
class DesignPoint:
    """What the baseline knows: its design trim and the airframe linearized there."""

    trim: TrimPoint
    airframe: LinearAirframe

    @property
    def feed_forward(self):
        return DesignTrim.from_trim_point(self.trim)


def _trim_in_envelope(scenario, tp, where):
    """A trim whose alpha lies outside the profile's envelope would be flown as diverged at t = 0:
    the condition is outside the envelope, refused."""
    from ..errors import AircraftError

    lo, hi = scenario.profile["envelope"]["alpha_deg"]
    alpha_deg = math.degrees(tp.alpha_rad)
    if not lo < alpha_deg < hi:
        raise AircraftError(f"{where}: trims at alpha {alpha_deg:.2f} deg, outside {scenario.aircraft}'s envelope "
                            f"alpha_deg [{S.number_text(lo)}, {S.number_text(hi)}] (its profile's [envelope]), so every "
                            "flight would end at t = 0; widen envelope.alpha_deg, or fly another condition")


def _wind_in_envelope(scenario, tp, where):
    """A steady wind is set at t = 0, on a start trimmed in still air: the air the aircraft then
    meets is its trimmed velocity less the wind, in body axes. Where that puts the airspeed or alpha
    outside the profile's envelope, every flight would end at its first step (as diverged): the
    scenario is refused, as a start trimmed outside the envelope is."""
    from ..errors import field_error

    w = scenario.conditions.wind
    if not w:
        return
    psi, th, ph = math.radians(scenario.initial.heading_deg), tp.theta_rad, tp.phi_rad
    cp, sp, ct, st, cf, sf = math.cos(psi), math.sin(psi), math.cos(th), math.sin(th), math.cos(ph), math.sin(ph)
    ned_to_body = np.array([[ct * cp, ct * sp, -st],
                            [sf * st * cp - cf * sp, sf * st * sp + cf * cp, sf * ct],
                            [cf * st * cp + sf * sp, cf * st * sp - sf * cp, cf * ct]])
    wind_ned = np.array([float(w.get(k, 0.0)) for k in ("north_mps", "east_mps", "down_mps")])
    air = (tp.airspeed_mps * np.array([math.cos(tp.alpha_rad), 0.0, math.sin(tp.alpha_rad)])
           - ned_to_body @ wind_ned)
    speed_mps, alpha_rad = float(np.linalg.norm(air)), math.atan2(air[2], air[0])
    env = Envelope(scenario.profile)
    for name, x, (lo, hi), unit, k, key in (
            ("airspeed", speed_mps, env.v_mps, "km/h", KMH_PER_MPS, "speed_kmh"),
            ("alpha", alpha_rad, env.alpha, "deg", DEG_PER_RAD, "alpha_deg")):
        if not lo <= x <= hi:
            raise field_error(where, "disturbances.wind", w,
                              f"set at t = 0 on the start trimmed in still air ({tp.airspeed_kmh:.1f} km/h, alpha "
                              f"{math.degrees(tp.alpha_rad):.2f} deg), it puts the {name} at {x * k:.1f} {unit}, "
                              f"outside {scenario.aircraft}'s envelope {key} [{lo * k:g}, {hi * k:g}] (its profile's "
                              "[envelope]), so every flight would end at its first step; give a wind the aircraft "
                              "can meet, or another start")


def design_point(scenario):
    """Trim and linearize at the scenario's design point (done once per scenario)."""
    from ..errors import TrimError

    sim = Simulator(scenario.aircraft, scenario.aircraft_dir, scenario.dt_s)
    dp = scenario.design_point
    prof = sim.airframe.profile["design_point"]
    own = (float(prof["altitude_m"]), float(prof["speed_kmh"])) == (dp.altitude_m, dp.speed_kmh)
    try:
        tp = sim.trim(dp.altitude_m, dp.speed_kmh, dp.heading_deg)
    except TrimError as exc:          # the design point, which is no condition the scenario flies: named
        where = f"{sim.airframe.profile_source}: design_point" if own else f"{scenario.source}: design_point"
        raise TrimError(f"{where} (where the baseline and the linear model are designed): {exc}") from None
    _trim_in_envelope(scenario, tp, f"{sim.airframe.profile_source}: design_point")
    A, B, names, inputs = sim.linearize()
    sim.check_elevator_scale()            # last: it flies the model on from the trim
    try:
        model = airframe_model(A, B, names, inputs)
    except ValueError as exc:             # a linearization the design cannot use (an unstable rpm mode)
        from ..errors import AircraftError

        raise AircraftError(f"{sim.xml_path}: linearized at the design point ({dp.altitude_m:g} m, {dp.speed_kmh:g} "
                            f"km/h): {exc}; the baseline cannot be designed there") from None
    return DesignPoint(trim=tp, airframe=model)


@dataclass
class RunResult:
    controller: str
    timeseries: pd.DataFrame
    status: str = "ok"
    reason: str = ""
    initial_trim: TrimPoint | None = None
    wall_time_s: float = 0.0
    loop_time_s: float = 0.0            # the fixed-rate loop alone (no model loading, no trim): what bench times
    loop_steps: int = 0
    extra: dict = field(default_factory=dict)
    model_fault: bool = False           # failed because the aircraft model could not be evaluated (ModelFault)


def empty_timeseries():
    return pd.DataFrame(columns=list(BASE_COLUMNS))


class CommandSchedule:
    """Piecewise-constant commands; starts at the initial condition. ``next_t`` is when they next change."""

    def __init__(self, scenario):
        ini = scenario.initial
        self._steps = sorted(scenario.commands, key=lambda c: c.time_s)
        self._k = 0
        self.altitude_m = ini.altitude_m
        self.speed_mps = ini.speed_kmh * MPS_PER_KMH
        self.heading_rad = math.radians(ini.heading_deg)
        self.next_t = self._steps[0].time_s if self._steps else float("inf")

    def update(self, t_s):
        steps = self._steps
        while self._k < len(steps) and steps[self._k].time_s <= t_s + 1e-9:
            c = steps[self._k]
            if c.altitude_m is not None:
                self.altitude_m = c.altitude_m
            if c.speed_kmh is not None:
                self.speed_mps = c.speed_kmh * MPS_PER_KMH
            if c.heading_deg is not None:
                self.heading_rad = math.radians(c.heading_deg)
            self._k += 1
        self.next_t = steps[self._k].time_s if self._k < len(steps) else float("inf")


def baseline_gains(scenario, dp: DesignPoint, source=None):
    """The baseline's gains: the profile's design method, then the profile's and the scenario's
    hand-set overrides, in that order (errors in the latter name ``source``, by default the
    scenario's file)."""
    prof = scenario.profile.get("baseline", {"design": "fixed", "gains": {}})
    gains = BaselineGains()
    if prof["design"] == "auto":
        from ..control.design import auto_gains
        from ..errors import AircraftError

        try:
            gains = auto_gains(dp.airframe, dp.trim.airspeed_mps)
        except ValueError as exc:         # an airframe the loop-by-loop design cannot close: said, not a traceback
            d = scenario.design_point
            raise AircraftError(f"{scenario.profile_source}: baseline.design "
                                f"= 'auto': {exc}, for {scenario.aircraft} at its design point ({d.altitude_m:g} m, "
                                f"{d.speed_kmh:g} km/h); give the gains by hand ([baseline] design = 'fixed' and "
                                "[baseline.gains] in its profile.toml), or another design point") from None
    gains = gains.with_overrides(prof.get("gains", {}), f"{scenario.aircraft} profile", "baseline.gains.")
    return gains.with_overrides(scenario.settings.get("baseline", {}).get("gains", {}),
                                source or str(scenario.source), "controllers.baseline.gains.")


def make_baseline(scenario, dp: DesignPoint, dt_s):
    return BaselineAutopilot(gains=baseline_gains(scenario, dp), trim=dp.feed_forward, dt_s=dt_s)


class Envelope:
    """The airframe's flight envelope (its profile); leaving it ends a run as ``diverged``."""

    def __init__(self, profile):
        env = profile.get("envelope", {"altitude_m": [-1e9, 1e9], "speed_kmh": [0, 1e9], "alpha_deg": [-180, 180]})
        self.h = tuple(env["altitude_m"])
        self.v_mps = tuple(x * MPS_PER_KMH for x in env["speed_kmh"])
        self.alpha = tuple(math.radians(x) for x in env["alpha_deg"])

    def reason(self, t, h_m, v_mps, alpha_rad):
        """Why a state is outside (NaN and infinity included)."""
        if not all(math.isfinite(x) for x in (h_m, v_mps, alpha_rad)):
            return f"non-finite state at t = {t:.2f} s"
        checks = (("altitude", h_m, self.h, "m", 1.0), ("airspeed", v_mps, self.v_mps, "km/h", KMH_PER_MPS),
                  ("alpha", alpha_rad, self.alpha, "deg", DEG_PER_RAD))
        for name, x, (lo, hi), unit, k in checks:
            if not lo <= x <= hi:
                return (f"{name} {x * k:.1f} {unit} left the envelope [{lo * k:g}, {hi * k:g}] {unit} "
                        f"at t = {t:.2f} s")
        return ""


class Events:
    """Timed actions (gusts, faults) fired once each when their time comes."""

    def __init__(self, timed):
        self.timed = list(timed)
        self.k = 0
        self.next_t = self.timed[0][0] if self.timed else float("inf")

    def fire(self, t):
        while self.k < len(self.timed) and self.timed[self.k][0] <= t + 1e-9:
            self.timed[self.k][1]()
            self.k += 1
        self.next_t = self.timed[self.k][0] if self.k < len(self.timed) else float("inf")


def element_settings(scenario, controller):
    """(element class, its own settings, the retrofit's) of an adaptive controller in this scenario:
    its ``[controllers.NAME]`` table (empty for an element the scenario does not mention), validated,
    with the defaults filled in."""
    cls = EL.element_class(controller, scenario.source, "controllers")
    inherited = {k: origin for (c, k), origin in scenario.origins.items()    # the profile's defaults
                 if c == controller and origin[1].startswith("retrofit.")}
    own, retro = EL.settings(cls, scenario.source, f"controllers.{controller}.", scenario.settings.get(controller, {}),
                             scenario.profile, scenario.design_point.speed_kmh, inherited=inherited)
    EL.check_delay(scenario.source, f"controllers.{controller}.", retro, scenario.control_hz)
    step = EL.leakage_step(cls, own, scenario.control_hz)
    if step is not None and step[0] >= 1.0:
        from ..errors import ScenarioError

        h, rate, name = step
        if (controller, "sigma") in scenario.origins or "sigma" in scenario.settings.get(controller, {}):
            where = scenario.named(controller, "sigma")
        else:
            where = f"{scenario.profile_source}: retrofit.{controller}.sigma"
        raise ScenarioError(f"{where} = {own['sigma']!r}: with the learning rate {name} = {rate:g} and the control "
                            f"step 1/control_hz = {1.0 / scenario.control_hz:g} s, the leakage's step dt*{name}*sigma "
                            f"is {h:.3g}, 1 or more: each step would flip the adapted parameters' sign, and past 2 "
                            f"make them grow without bound; allowed below {scenario.control_hz / rate:.4g} here")
    return cls, own, retro


def check_overrides(overrides, origin):
    """Each value of ``overrides`` ({controller: {key: value}}) against its declaration alone, the
    error naming where it came from (``--set``, the API's ``settings``) rather than the scenario
    file it is laid over; what only the whole table can say is left to :func:`with_settings`.
    Returns the overrides as validated (``[1, 2]`` for a list of reals is ``[1.0, 2.0]``): what a
    study's spec records, so that one resumed with the same values written another way is the same
    study."""
    from ..control.baseline import GAIN_SCHEMA
    from ..errors import ScenarioError

    checked = {}
    for name, table in overrides.items():
        if isinstance(table, dict) and not table or (name == "baseline" and table.get("gains") == {}):
            empty = f"{name} = {{}}" if not table else f"{name}.gains = {{}}"
            raise ScenarioError(f"{origin}: {empty}: sets nothing, so it changes nothing; give a key and a value, "
                                "or leave it out")
        if name == "baseline":
            from ..errors import unknown_key
            from ..schema import toml_text

            for key, value in table.items():
                if key.startswith("gains."):          # --set baseline.gains.k_theta=3: the table's form
                    raise ScenarioError(f"{origin}: baseline.{key} = {value!r}: the baseline's settings are one "
                                        "table, gains; write --set "
                                        f"'baseline.gains={{{key[6:]} = {toml_text(value)}}}'")
                if key != "gains":
                    raise unknown_key(origin, f"baseline.{key}", value, ["gains"])
            if "gains" in table and not isinstance(table["gains"], dict):
                raise ScenarioError(f"{origin}: baseline.gains = {table['gains']!r}: must be a table of gains "
                                    "({name: value})")
            if "gains" in table:
                BaselineGains().with_overrides(table["gains"], origin, "baseline.gains.")
                checked[name] = {"gains": GAIN_SCHEMA.validate(origin, "baseline.gains.", table["gains"], fill=False,
                                                               cls=ScenarioError)}
            continue
        cls = EL.element_class(name, origin, "controller")      # a key of the settings or --set, not a list
        checked[name] = EL.schema_for(cls).validate(origin, f"{name}.", table, fill=False)
    return checked


def with_settings(scenario, overrides, origin=None):
    """The scenario with ``overrides`` ({controller: {key: value}}, as ``--set`` gives them) laid over
    its controllers' settings, each overridden table validated as the scenario's own are: an unknown
    controller or key, or a value out of range, is the project's one-line error. With ``origin``
    (``"--set"``), an error that the file alone does not have is blamed on it."""
    import dataclasses

    from ..errors import AcrcError, ScenarioError, unknown_key

    settings = {name: dict(table) for name, table in scenario.settings.items()}
    for name, table in overrides.items():
        if name == "baseline":                  # gains laid over the scenario's, one by one
            under = settings.get(name, {})
            settings[name] = {**under, **table, **({"gains": {**under.get("gains", {}), **table["gains"]}}
                                                   if isinstance(table.get("gains"), dict) else {})}
        else:
            settings[name] = EL.layer(settings.get(name, {}), table, lambda n: EL.default_interval(
                n, scenario.profile, scenario.design_point.speed_kmh))
    origins = dict(scenario.origins)
    for name, table in overrides.items():          # what is laid over now is named as its own
        for key in table:
            if origin:
                origins[(name, key)] = (f"{origin} (over {scenario.source})", f"controllers.{name}.")
            else:
                origins.pop((name, key), None)
    out = dataclasses.replace(scenario, settings=settings, origins=origins)
    for name in overrides:
        if name != "baseline":
            try:
                element_settings(out, name)
            except ScenarioError as exc:
                if origin is None or not overrides[name]:
                    raise
                try:
                    element_settings(scenario, name)
                except AcrcError:                # the file's own error, whatever was set over it, unless
                    if not any(f"controllers.{name}.{key} = " in str(exc) for key in overrides[name]):
                        raise exc from None      # it names a value set over it (equal to the file's)
                text, head, named = str(exc), f"{scenario.source}: ", f"{origin} (over {scenario.source}): "
                if text.startswith(named):       # it names the --set already
                    raise
                raise ScenarioError(f"{named}{text[len(head):] if text.startswith(head) else text}") from None
            continue
        for key, value in settings["baseline"].items():
            if key != "gains":
                raise unknown_key(scenario.source, f"controllers.baseline.{key}", value, ["gains"])
        BaselineGains().with_overrides(settings["baseline"].get("gains", {}), str(scenario.source),
                                       "controllers.baseline.gains.")
    if origin:                          # what the file left to the table as flown (a plug-in's declared rates
        for name in out.controllers:    # all 0: scenario.load defers that), for those nothing was laid over
            if name != "baseline" and name not in overrides:
                element_settings(out, name)
    return out


def make_retrofit(controller, scenario, dp: DesignPoint, sim, dt_s):
    """The retrofit of an adaptive controller, reset for this flight (None for the baseline)."""
    if controller == "baseline":
        return None
    cls, own, retro = element_settings(scenario, controller)
    from ..interrupts import handlers_kept, raised_count, swallowed_since

    signals = raised_count()
    with EL.own_code(f"{controller}: the element, made,"), handlers_kept(f"{controller}: the element, made,"):   # its signals stay the harness's
        element = cls(copy.deepcopy(own), copy.deepcopy(retro))     # its own copies: the harness's stay as validated
        EL.checked_count(element.n_params)
    swallowed = swallowed_since(signals)          # a signal the element's constructor caught and went on from
    if swallowed is not None:
        raise swallowed
    retrofit = Retrofit(element, retro, dt_s)
    model = RM.build(dp.airframe, dt_s, float(retro["k_obs"]), retro["throttle_direction"])
    t = dp.trim
    x0 = RM.trim_state(model.states, t)
    limit_norm = min(1.0, float(sim.profile["surfaces"]["limit_deg"]) / sim.full_scale_deg)
    retrofit.reset(model, x0, scenario.initial.altitude_m, t.airspeed_mps, sim.full_scale_deg, limit_norm)
    return retrofit


def _loop(sim, ctrl, sched, events, log, noise, n_steps, every, dt, progress=None):
    """The fixed-rate loop: read, step the controller, write the commands, step JSBSim.

    Returns (rows written, status, reason). Per step Python reads the measured properties into a
    tuple, makes one call into the control step and, on control steps, writes four commands.
    ``progress`` (a :class:`acrc_jsb.studies.tasks.Progress` counting simulated seconds) is told
    once per simulated second.
    """
    tick = int(round(1.0 / dt))
    next_tick = tick if progress is not None else n_steps + 2
    read = sim.reader()
    write = sim.command_writer()
    run = sim.fdm.run
    sim.flight_start_s = sim.time_s          # the flight's t = 0, for a model that fails in mid-flight
    step = ctrl.step_function(read(), log, noise)
    ctl, flat = ctrl.memory()
    ctrl.set_command(sched.altitude_m, sched.speed_mps, sched.heading_rad)
    next_command, next_event = sched.next_t - 1e-9, events.next_t - 1e-9
    for k in range(n_steps + 1):
        t = k * dt
        control = k % every == 0
        if control and t >= next_command:
            sched.update(t)
            ctrl.set_command(sched.altitude_m, sched.speed_mps, sched.heading_rad)
            next_command = sched.next_t - 1e-9
        if t >= next_event:
            events.fire(t)
            next_event = events.next_t - 1e-9
        status, thr, de, da, dr = step(read(), ctl, flat, log, noise, k, t, control)
        if status:
            return k, "diverged", (f"the element's adapted parameters are no longer finite at t = {t:.2f} s (the "
                                   "adaptation diverged)" if status == PARAMS_NOT_FINITE else "")
        if control:
            write(thr, de, da, dr)
        if k == n_steps:
            break
        if k >= next_tick:
            progress.step()
            next_tick += tick
        try:                     # (no cost in the loop where nothing is raised)
            ran = run()
        except Exception as exc:     # noqa: BLE001 JSBSim's own, from a part of the model
            sim.raise_model_failed(exc)
        if not ran:
            sim.raise_stopped()
    return n_steps + 1, "ok", ""


def timeseries(log, rows, adaptive):
    """The log's first ``rows`` rows as the timeseries table (adaptive columns only where flown)."""
    df = pd.DataFrame(np.asarray(log[:rows]))
    if not adaptive:
        df = df.drop(columns=list(ADAPTIVE_COLUMNS))
    # Heading: JSBSim gives 0..360 deg; unwrap so a turn through north stays continuous, and put
    # the command on the same branch.
    if len(df):
        hdg = np.degrees(np.unwrap(np.radians(df["heading_deg"].to_numpy())))
        df["heading_deg"] = hdg - 360.0 * np.round(hdg[0] / 360.0)
        turns = np.round((df["heading_deg"] - df["heading_cmd_deg"]) / 360.0)
        df["heading_cmd_deg"] = df["heading_cmd_deg"] + 360.0 * turns
    return df


LONG_FLIGHT_S = 60.0         # a flight longer than this (simulated) shows a progress bar on a terminal


def fly(scenario, controller="baseline", dp: DesignPoint | None = None, progress=False):
    """Fly one controller through the scenario; return a :class:`RunResult`.

    ``baseline`` is the autopilot alone; an adaptive controller (``acrc``, ``nn``, or an element
    brought from outside, :func:`acrc_jsb.control.element.element_class`) adds its element, whose
    increments are added to the baseline's elevator and throttle commands before the actuators.
    The control step is compiled where numba is installed (compiled once and cached, before the
    clock starts), interpreted where not; both give the same timeseries. With ``progress``, a flight
    longer than a minute of simulated time shows a bar on stderr where stderr is a terminal.

    Ctrl-C or SIGTERM, and an element's failure in mid-flight, are raised with what was flown
    attached (``exc.partial``, a :class:`RunResult` marked interrupted or failed); a signal an element
    caught and went on from is raised again. The working folder is what it was before the flight.
    """
    from ..process_state import kept

    with kept(f"{controller}: the element"):
        return _fly(scenario, controller, dp, progress)


def _fly(scenario, controller, dp, progress):
    from ..errors import AcrcError, ModelFault, described, text_of
    from ..interrupts import interrupt_in_chain, is_signal
    from ..sim import disturbances as DS

    compile_all()
    wall0 = time.perf_counter()
    if dp is None:
        dp = design_point(scenario)
    sim = Simulator(scenario.aircraft, scenario.aircraft_dir, scenario.dt_s)
    ini = scenario.initial
    tp = sim.trim(ini.altitude_m, ini.speed_kmh, ini.heading_deg)
    # a start trimmed outside the envelope's alpha (a sweep's cell, a study's task): its record says
    # so ("untrimmable"), rather than a flight "diverged at t = 0" (a run refuses it in preflight)
    _trim_in_envelope(scenario, tp, f"{scenario.source}: the start at {ini.altitude_m:g} m, {ini.speed_kmh:g} km/h")
    sim.move_trim_to_commands()
    control_dt = 1.0 / scenario.control_hz
    autopilot = make_baseline(scenario, dp, control_dt)
    sched = CommandSchedule(scenario)
    retrofit = make_retrofit(controller, scenario, dp, sim, control_dt)
    n_steps = int(round(scenario.duration_s * scenario.sim_hz))
    cond = scenario.conditions or DS.Conditions()
    DS.start(sim, cond)
    events = Events(DS.events(sim, cond))
    noise = DS.noise_array(cond, n_steps + 1)
    env = Envelope(scenario.profile)
    ctrl = Controller(autopilot, retrofit, sim.to_si(), (env.h, env.v_mps, env.alpha), sim.full_scale_deg,
                      noise_on=noise is not None)
    log = new_log(n_steps + 1)
    noise = noise if noise is not None else np.zeros((1, len(sim.measured)))
    interrupt, failure, bar = None, None, None
    if progress and scenario.duration_s > LONG_FLIGHT_S:
        from .tasks import Progress

        bar = Progress(int(scenario.duration_s), what=f"s simulated ({controller})")
        bar = bar if bar.enabled else None
    loop0 = time.perf_counter()
    try:
        with np.errstate(over="ignore", invalid="ignore"):   # as the compiled step: a flight that overflows
            rows, status, reason = _loop(sim, ctrl, sched, events, log, noise, n_steps,   # ends "diverged"
                                         scenario.steps_per_control, scenario.dt_s, bar)
    except KeyboardInterrupt as exc:        # Ctrl-C or SIGTERM: what was flown is kept, then re-raised
        interrupt = exc
        rows = int(np.sum(~np.isnan(log["time_s"])))
        status, reason = "interrupted", _interrupted_after(rows, scenario.dt_s)
    except BaseException as exc:   # noqa: B036 an element's failure mid-flight: what was flown is kept, then re-raised
        rows = int(np.sum(~np.isnan(log["time_s"])))
        intr = interrupt_in_chain(exc)
        if intr is not None and is_signal(intr):       # a signal the element wrapped in an exception of its own
            interrupt, status, reason = intr, "interrupted", _interrupted_after(rows, scenario.dt_s)
        else:
            failure, status = exc, "failed"
            reason = text_of(exc) if isinstance(exc, AcrcError) else f"an exception while flying: {described(exc)}"
    finally:
        loop_s = time.perf_counter() - loop0
        if bar is not None:
            bar.close()
    if status == "diverged":
        m = ctrl.ctl[0].meas
        t = rows * scenario.dt_s
        reason = reason or env.reason(t, m.altitude_m, m.airspeed_mps, m.alpha_rad) or \
            f"non-finite state at t = {t:.2f} s"
    df = timeseries(log, rows, retrofit is not None)
    if retrofit is not None and failure is None and interrupt is None:
        warn_dead_zone_never_left(scenario, controller, retrofit.element, df, sim.full_scale_deg)
    extra = {}
    if status != "ok":
        extra["ended_at_s"] = round(max(len(df) - 1, 0) * scenario.dt_s, 6)
    if retrofit is not None and failure is None and interrupt is None:
        el = retrofit.element
        with EL.own_code(f"{controller}: after the flight, the element"):
            norm = el.param_norm()            # a built-in's may be NaN after a divergence (null in metrics.json)
            extra.update({"adaptive_parameters": EL.checked_count(el.n_params), "adaptive_param_norm_final":
                          EL.checked_norm(norm, rows * scenario.dt_s) if EL.kernel_kind(el) == EL.KIND_PYTHON else norm})
    result = RunResult(controller=controller, timeseries=df, status=status, reason=reason, initial_trim=tp,
                       wall_time_s=time.perf_counter() - wall0, loop_time_s=loop_s, loop_steps=rows, extra=extra,
                       model_fault=isinstance(failure, ModelFault))
    if interrupt is not None:
        interrupt.partial = result
        raise interrupt
    if failure is not None:
        try:                             # what was flown, for the caller that keeps timeseries (a run)
            failure.partial = result
        except Exception:                # noqa: BLE001 an exception that takes no attributes: its flight is not kept
            pass
        raise failure
    return result


def _interrupted_after(rows, dt):
    """An interrupted flight's reason, naming the time of the last row it kept (its ``ended_at_s``)."""
    return f"interrupted after t = {(rows - 1) * dt:.2f} s" if rows > 0 else "interrupted before its first step"


def not_flown(controller, why):
    """The result of a controller that did not fly (a failure of its own, or an interrupt before it)."""
    status = "interrupted" if why.startswith("interrupted") else "failed"
    return RunResult(controller=controller, timeseries=empty_timeseries(), status=status, reason=why)


_AIRFRAMES_CHECKED = set()     # (aircraft, folder, dt, its files' digest) this process has loaded once


def check_airframe(scenario):
    """Load the scenario's aircraft once (per aircraft, folder, rate and files' bytes in this
    process): a model JSBSim cannot load or evaluate, or a profile property it lacks, is the
    one-line error here, before a study claims its folder or hands a flight to a worker."""
    from . import tasks

    key = (scenario.aircraft, str(scenario.aircraft_dir), scenario.dt_s,
           tasks.model_digest(scenario.aircraft, scenario.aircraft_dir))
    if key not in _AIRFRAMES_CHECKED:
        Simulator(scenario.aircraft, scenario.aircraft_dir, scenario.dt_s)
        _AIRFRAMES_CHECKED.add(key)


def preflight(scenario):
    """What is checked before anything flies or is written: the design point (trimmed and
    linearized), the initial condition trimmed, the faults' properties and payload on this
    aircraft. Returns the design point; a bad input raises the project's one-line error."""
    from ..sim import disturbances as DS

    dp = design_point(scenario)
    sim = Simulator(scenario.aircraft, scenario.aircraft_dir, scenario.dt_s)
    tp = trim_start(sim, scenario)
    DS.check(sim, scenario.conditions, scenario.source)
    check_controllers(scenario, scenario.controllers, dp, tp.alpha_rad, start_trim=tp)
    return dp


def trim_start(sim, scenario):
    """The trim where the scenario's flight starts; one that JSBSim cannot find is the scenario's
    ``initial`` at fault, and the error names it."""
    from ..errors import AcrcError

    ini = scenario.initial
    try:
        tp = sim.trim(ini.altitude_m, ini.speed_kmh, ini.heading_deg)
    except AcrcError as exc:
        raise type(exc)(f"{scenario.source}: initial: {exc}") from None
    _trim_in_envelope(scenario, tp, f"{scenario.source}: initial")
    _wind_in_envelope(scenario, tp, scenario.source)
    return tp


# the baseline's gains that shape a command only, with the command whose steps they shape: where no
# step of it is flown, the gain changes nothing (autopilot_law starts the prefilter at the command)
COMMAND_SHAPERS = {"altitude_cmd_tau_s": ("altitude", "altitude_m")}


def inert_command_shapers(scenario, given):
    """The command-only gains among ``given`` (gain names) whose command the scenario never steps:
    {gain: (command, the commands' field that steps it)}."""
    return {g: COMMAND_SHAPERS[g] for g in given if g in COMMAND_SHAPERS
            and all(getattr(c, COMMAND_SHAPERS[g][1]) is None for c in scenario.commands)}


# what reads each measurement the sensor noise may disturb: the baseline's gains on it (autopilot_law;
# the altitude and speed integrators count where they are on), and the shipped elements (their
# inputs, protections and linear model read the airspeed, alpha, pitch attitude and rate, altitude); a
# plug-in element may read anything. (alpha, which only the elements read: the scenario's own warning)
NOISE_READERS = {"altitude_m": ("k_h_rad_per_m", "ki_h_rad_per_m_s"), "airspeed_mps": ("k_v_per_mps", "ki_v_per_m"),
                 "climb_rate_mps": ("k_hdot_rad_per_mps",), "theta_rad": ("k_theta",),
                 "q_radps": ("k_q_s",), "phi_rad": ("k_phi",), "p_radps": ("k_p_s",), "r_radps": ("k_r_s",),
                 "psi_rad": ("k_psi",)}
ELEMENT_READS = ("airspeed_mps", "alpha_rad", "theta_rad", "q_radps", "altitude_m")   # (the linear model's error
# reads the altitude too: its altitude state against the measured one, model_error_altitude_m)
# the gain that takes a reader's command on to a surface: the altitude and climb-rate loops make a
# pitch command, which k_theta alone turns into elevator; the heading loop a bank command, k_phi's
THROUGH = {"altitude_m": "k_theta", "climb_rate_mps": "k_theta", "psi_rad": "k_phi"}
_NOISE_WARNED = set()


def unread_noise(scenario, controllers, gains):
    """The sensor-noise channels with a deviation that nothing flown reads (:data:`NOISE_READERS`),
    or whose reading no surface feels (:data:`THROUGH` at 0: only the logged command moves)."""
    noise = scenario.conditions.sensor_noise or {}
    off = {"ki_h_rad_per_m_s": not gains.altitude_integrator, "ki_v_per_m": not gains.speed_integrator}
    if any(c != "baseline" and c not in EL.BUILTIN for c in controllers):
        return []                                   # a plug-in's reads are its own
    elements = any(c != "baseline" for c in controllers)
    return [k for k, readers in NOISE_READERS.items() if noise.get(k, 0.0) > 0
            and not (elements and k in ELEMENT_READS)
            and (all(getattr(gains, g) == 0.0 or off.get(g, False) for g in readers)
                 or (k in THROUGH and getattr(gains, THROUGH[k]) == 0.0))]


def check_controllers(scenario, controllers, dp, alpha_rad, shared_gains=(), flown=None, start_trim=None):
    """What only the whole flight can say about its controllers' settings: the scenario's baseline
    gains over the profile's (an integrator's gain where the profile switches it off), and an
    element's protections and delay that would keep it from ever acting (an alpha protection that
    excludes the trim alpha ``alpha_rad``, skipped where it is None; an airspeed protection that
    starts above every airspeed flown; a delay that outlasts the flight), and a baseline gain that
    shapes a command the flight never steps (:data:`COMMAND_SHAPERS`; ``shared_gains``: those laid
    over every scenario of a study, judged by the study over all of them), and, as a warning, sensor
    noise that nothing ``flown`` reads (by default the scenario's controllers), and an elevator stop
    (the profile's ``surfaces.limit_deg``) within the elevator's trim deflection at the design point
    or at the flight's start (``start_trim``, its trim point, where known), which would hold an element that
    freezes when saturated off from the first step. Each error names where the value was given (the
    scenario, its profile, ``--set``, the API's settings)."""
    from . import scenario as SC
    from ..errors import ScenarioError

    gains = baseline_gains(scenario, dp, scenario.origin_of("baseline", "gains")[0])
    open_loops = gains.open_loops()
    for j, c in enumerate(scenario.commands):     # every controller flies over the baseline's loops
        for command, value in (("speed", c.speed_kmh), ("altitude", c.altitude_m), ("heading", c.heading_deg)):
            if value is not None and command in open_loops:
                zero = open_loops[command]
                raise ScenarioError(f"{scenario.source}: commands[{j}]: steps the {command}, but the baseline's "
                                    f"{command} loop is open ({zero} {'are' if ' and ' in zero else 'is'} 0 in the "
                                    "gains flown), so the step commands nothing; give the gain, or leave the step out")
    for k in unread_noise(scenario, flown or scenario.controllers, gains):
        if (str(scenario.source), k) not in _NOISE_WARNED:
            _NOISE_WARNED.add((str(scenario.source), k))
            readers = " or ".join(NOISE_READERS[k])
            through = THROUGH.get(k)
            if through and getattr(gains, through) == 0.0:     # read, into a command no surface follows
                how = (f"nothing flown here feels it (the baseline reads it through {readers} into a "
                       f"{'pitch' if through == 'k_theta' else 'bank'} command, which {through} = 0 in the gains "
                       "flown takes to no surface")
            else:
                how = f"nothing flown here reads it (the baseline through {readers}, 0 in the gains flown"
            print(f"acrc-jsb: warning: {scenario.source}: disturbances.sensor_noise.{k}: {how}"
                  f"{'' if k in ELEMENT_READS else '; the elements do not read it'}), so it changes nothing",
                  file=sys.stderr)
    own = scenario.settings.get("baseline", {}).get("gains", {})
    for gain, (command, key) in inert_command_shapers(scenario, [g for g in own if g not in shared_gains]).items():
        raise ScenarioError(f"{scenario.named('baseline', 'gains')}.{gain} = {own[gain]!r}: shapes the {command} "
                            f"command, which no step of the flight changes (no command gives {key}), so it changes "
                            f"nothing; leave it out, or step the {command}")
    ini = scenario.initial
    alpha_deg = None if alpha_rad is None else math.degrees(alpha_rad)
    speeds_kmh = [ini.speed_kmh] + [c.speed_kmh for c in scenario.commands if c.speed_kmh is not None]
    last_s = SC.last_event_s(scenario.duration_s, scenario.control_hz)
    retros = {}
    for c in controllers:              # protections and delays that would keep the element from ever acting
        if c == "baseline":
            continue
        retro = retros[c] = element_settings(scenario, c)[2]
        lo, hi = retro["alpha_protection_deg"]
        given = (c, "alpha_protection_deg") in scenario.origins or "alpha_protection_deg" in scenario.settings.get(c, {})
        if "elevator" in retro["channels"] and alpha_deg is not None and not lo < alpha_deg < hi and not given:
            raise _default_refused(scenario, c, "alpha_deg", "alpha_protection_deg",
                                   f"alpha protection of {c}, this range narrowed by 5 and 8 deg ([{lo:g}, {hi:g}]), "
                                   f"excludes the trim alpha where the flight starts ({alpha_deg:.2f} deg)")
        if "elevator" in retro["channels"] and alpha_deg is not None and not lo < alpha_deg < hi:
            raise ScenarioError(f"{scenario.named(c, 'alpha_protection_deg')} = [{S.number_text(lo)}, "
                                f"{S.number_text(hi)}]: excludes the trim alpha where the flight starts "
                                f"({alpha_deg:.2f} deg), so the element would never act; widen it")
        stop_deg = float(scenario.profile["surfaces"]["limit_deg"])
        for where, tp in (("at the design point", dp.trim), ("where the flight starts", start_trim)):
            trim_deg = abs(tp.elevator_norm) * tp.full_scale_deg if tp is not None else 0.0
            if "elevator" in retro["channels"] and retro["freeze_when_saturated"] and trim_deg >= stop_deg:
                raise ScenarioError(f"{scenario.profile_source}: "
                                    f"surfaces.limit_deg = {stop_deg:g}: the elevator's stop is within its trim "
                                    f"deflection {where} ({trim_deg:.3g} deg), so {c}'s elevator is held as "
                                    "saturated from the start (freeze_when_saturated) and never adapts; give the "
                                    "elevator's real stop")
        env_lo, env_hi = scenario.profile["envelope"]["alpha_deg"]
        if "alpha_protection_band_deg" in scenario.settings.get(c, {}) and "elevator" in retro["channels"] and \
                lo <= env_lo and hi >= env_hi:     # the flight stops at the envelope's alpha before the fade
            raise ScenarioError(f"{scenario.named(c, 'alpha_protection_band_deg')} = "
                                f"{S.number_text(retro['alpha_protection_band_deg'])}: the alpha protection "
                                f"[{S.number_text(lo)}, {S.number_text(hi)}] deg holds the whole envelope's alpha range "
                                f"[{S.number_text(env_lo)}, {S.number_text(env_hi)}], so it never engages "
                                "and its band changes nothing; leave it out, or narrow the protection")
        start = retro["airspeed_protection_kmh"][0]
        given = (c, "airspeed_protection_kmh") in scenario.origins or \
            "airspeed_protection_kmh" in scenario.settings.get(c, {})
        if "elevator" in retro["channels"] and start >= max(speeds_kmh) and not given:
            v_lo = scenario.profile["envelope"]["speed_kmh"][0]
            raise _default_refused(scenario, c, "speed_kmh", "airspeed_protection_kmh",
                                   f"airspeed protection of {c}, 1.15 and 1.05 times its lower end ([{1.15 * v_lo:g}, "
                                   f"{1.05 * v_lo:g}] km/h), starts at or above every airspeed the flight is flown at "
                                   f"(at most {max(speeds_kmh):g} km/h)")
        if "elevator" in retro["channels"] and start >= max(speeds_kmh):
            raise ScenarioError(f"{scenario.named(c, 'airspeed_protection_kmh')} = {retro['airspeed_protection_kmh']}: "
                                f"starts at or above every airspeed the flight is flown at (at most "
                                f"{max(speeds_kmh):g} km/h), and below its start the elevator does not adapt, so the "
                                "element would never act; lower it")
        if retro["delay_s"] > 0 and retro["delay_s"] >= last_s:
            raise ScenarioError(f"{scenario.named(c, 'delay_s')} = {retro['delay_s']:g}: the increment would first "
                                f"reach the aircraft after the flight's last control steps (duration_s "
                                f"{scenario.duration_s:g}), so it would never act; give less, or fly longer")
        warn_still_inputs(scenario, c)
    warn_unused_chebyshev(scenario, retros)


_DEAD_ZONE_WARNED = set()


def warn_dead_zone_never_left(scenario, controller, element, df, full_scale_deg):
    """A warning, once per scenario and controller in this process, where the element's dead-zone
    held its adaptation off for the whole flight: the matched error's norm never reached
    ``deadzone`` (10 control units, 300 deg of elevator, flew byte-identical to 0.1, and to the
    baseline). Only the flight can tell: the matched error depends on it."""
    dz = (getattr(element, "settings", None) or {}).get("deadzone", 0.0)
    dz = float(dz) if isinstance(dz, (int, float)) else 0.0
    if dz <= 0 or df.empty or "matched_error_throttle_norm" not in df:
        return
    s = np.hypot(df["matched_error_elevator_deg"].to_numpy() / full_scale_deg, df["matched_error_throttle_norm"].to_numpy())
    peak = float(np.nanmax(s)) if np.isfinite(s).any() else 0.0
    if peak >= dz or (str(scenario.source), controller) in _DEAD_ZONE_WARNED:
        return
    _DEAD_ZONE_WARNED.add((str(scenario.source), controller))
    print(f"acrc-jsb: warning: {scenario.named(controller, 'deadzone')} = {dz:g}: the matched error's norm stayed below "
          f"it for the whole flight (at most {peak:.3g} control units), so {controller}'s adaptation never ran (its "
          "parameters never learned; it flew as it started); lower it", file=sys.stderr)


_CHEBYSHEV_WARNED = set()

CHEBYSHEV_INPUTS = {"vt_mps": "Vt", "q_radps": "q"}      # a profile's [chebyshev] key: the input it bounds


def warn_unused_chebyshev(scenario, retros):
    """A warning, once per profile and key in this process, for a profile's ``[chebyshev]`` interval
    that no adaptive controller flown here uses: each has its own interval for that input (its
    ``[retrofit.NAME]`` or the scenario's ``intervals``) or does not take the input. It is the
    default interval of an element whose settings give none (a plug-in's, or inputs changed
    without intervals), so it acts elsewhere; an edit of it changed nothing flown (the shipped
    profile's [retrofit.acrc] and [retrofit.nn] give intervals). Values equal to a flown
    controller's interval, or left at the defaults, are not warned about. ``retros``: {controller:
    its retrofit settings} of the adaptive controllers flown (:func:`element_settings`)."""
    from ..sim import airframe as AF

    adaptive = list(retros)
    if not adaptive:
        return
    cheb = scenario.profile["chebyshev"]
    for key, name in CHEBYSHEV_INPUTS.items():
        if cheb[key] == AF.DEFAULTS["chebyshev"][key]:
            continue
        value = EL.default_interval(name, scenario.profile, scenario.design_point.speed_kmh)
        own, aside = {}, False
        for c, retro in retros.items():     # each flown element's retrofit settings, as check_controllers made them
            mine = {k: scenario.origin_of(c, k)[1].startswith("retrofit.") for k in ("inputs", "intervals")}
            if name in retro["inputs"] and mine["intervals"]:        # the profile's [retrofit.NAME] sets it aside
                own[c] = [float(x) for x in retro["intervals"][list(retro["inputs"]).index(name)]]
            elif name in retro["inputs"] or not mine["inputs"]:      # the scenario's (or --set's) own intervals or
                aside = True                                        # inputs: a profile serves every scenario, and
                break                                               # is not blamed for this one's choice
        if aside or any(iv == value for iv in own.values()):
            continue
        psrc = scenario.profile_source
        if (psrc, key) in _CHEBYSHEV_WARNED:
            continue
        _CHEBYSHEV_WARNED.add((psrc, key))
        used = "; ".join(f"{c} flies {iv} from its own intervals" for c, iv in own.items()) or \
            f"{' and '.join(adaptive)} do not take {name} as an input"
        print(f"acrc-jsb: warning: {psrc}: chebyshev.{key} = {cheb[key]}: no controller flown here uses it ({used}), "
              f"so it changes nothing here; it is the default {name} interval of an element whose settings give "
              "none (a plug-in's)", file=sys.stderr)


def _default_refused(scenario, controller, envelope_key, field, why):
    """The error for a protection left at its default, which the profile's envelope sets, that
    would keep the element from ever acting: it names the envelope, which the user wrote, not the
    scenario's field, which nobody wrote."""
    from ..errors import ScenarioError

    env = scenario.profile["envelope"][envelope_key]
    return ScenarioError(f"{scenario.profile_source}: envelope.{envelope_key} "
                         f"= [{env[0]:g}, {env[1]:g}]: the default {why}, so the element would never act; widen the "
                         f"envelope, or give {controller}'s {field}")


_STILL_WARNED = set()


def warn_still_inputs(scenario, controller):
    """A warning, once per scenario and controller in this process, for an ACRC input whose learning
    rate is 0 while another's is not (``gamma = [0.0, 3.0]``): that input's polynomials never adapt,
    so its interval changes nothing flown. Not refused: the constant term adapts at the rates' mean,
    which the 0 lowers, and an input cannot be left out alone with its interval kept."""
    from ..control.acrc import ChebyshevElement

    cls, own, retro = element_settings(scenario, controller)
    if not issubclass(cls, ChebyshevElement) or (str(scenario.source), controller) in _STILL_WARNED:
        return
    gamma = own["gamma"]
    still = [i for i, g in enumerate(gamma) if g == 0]
    if still and len(still) < len(gamma):
        _STILL_WARNED.add((str(scenario.source), controller))
        names = ", ".join(f"{retro['inputs'][i]} (intervals[{i}] = {retro['intervals'][i]})" for i in still)
        print(f"acrc-jsb: warning: {scenario.named(controller, 'gamma')} = {gamma}: the rate of {names} is 0, so its "
              "polynomials never adapt and its interval changes nothing flown (the constant term adapts at the rates' "
              "mean); give it a rate, or leave the input out", file=sys.stderr)


def fly_all(scenario, flown, echo=None, progress=False, dp=None):
    """Fly every controller of the scenario, one after the other, appending each result to the
    caller's list ``flown`` as soon as it exists; a controller's own failure is recorded and the
    others still fly. Returns None, or on Ctrl-C or SIGTERM the interrupt, with ``flown`` holding
    what was flown (the interrupted flight's part included, the rest marked as not flown). The list
    is the caller's so that nothing flown is lost even to a signal between two statements here.
    ``dp``: the design point from :func:`preflight` (found here when not given)."""
    from ..control.jit import check_environment
    from ..errors import AcrcError, ModelFault, described, text_of
    from ..interrupts import interrupt_in_chain, is_signal, take_swallowed

    check_environment()                 # a kernel variable that cannot be read: before anything flies
    interrupt = None
    try:
        dp = dp if dp is not None else preflight(scenario)
    except KeyboardInterrupt as exc:
        dp, interrupt = None, exc
    for name in scenario.controllers:
        if interrupt is not None:
            break
        try:
            r = fly(scenario, name, dp=dp, progress=progress)
        except KeyboardInterrupt as exc:
            if is_signal(exc):
                interrupt = exc
                r = getattr(exc, "partial", None) or not_flown(name, "interrupted before it flew")
            else:                                # an element's own raise: its failure
                r = not_flown(name, str(EL.stray_interrupt(f"{name}: the element", exc)))
        except BaseException as exc:   # noqa: B036 one controller's failure (an element's sys.exit(), GeneratorExit or own BaseException too) does not stop the others
            intr = interrupt_in_chain(exc)
            if intr is not None and is_signal(intr):     # a signal inside a native call, arrived wrapped
                interrupt = intr
                r = _partial_of(intr) or not_flown(name, "interrupted before it flew")
            else:
                r = _partial_of(exc) or not_flown(name, text_of(exc) if isinstance(exc, AcrcError) else
                                         f"an exception while flying: {described(exc)}")
                r.model_fault = r.model_fault or isinstance(exc, ModelFault)
        flown.append(r)
        interrupt = interrupt or take_swallowed()     # a signal that landed in a __del__ during the flight
        if echo:
            flown_s = float(r.timeseries["time_s"].iloc[-1]) if len(r.timeseries) else 0.0
            echo(f"  {name}: {r.status}{' (' + r.reason + ')' if r.reason else ''}, {flown_s:g} of "
                 f"{scenario.duration_s:g} s simulated in {r.wall_time_s:.2f} s")
    fill_not_flown(scenario, flown)
    return interrupt


def _partial_of(exc):
    """What was flown before ``exc`` ended a flight (:func:`fly` attaches it), or None."""
    try:
        r = getattr(exc, "partial", None)
    except Exception:          # noqa: BLE001 an exception class of an element's own, with an odd __getattr__
        return None
    return r if isinstance(r, RunResult) else None


def fill_not_flown(scenario, flown):
    """Append a 'not flown' result for every controller of the scenario that ``flown`` lacks."""
    have = {r.controller for r in flown}
    flown.extend(not_flown(name, "interrupted before it flew") for name in scenario.controllers if name not in have)
    return flown
