"""Evaluation suites: which scenarios, in which variants and seeds, judged how.

A suite is a TOML file (``scenarios/suites/NAME.toml``, or any path) listing scenarios; each is
flown calm and with turbulence (``variants``), the turbulent variant over the suite's ``seeds``,
by every controller. Every (scenario, variant, seed, controller) is one task
(:mod:`acrc_jsb.studies.tasks`), flown by :func:`fly_task`. ``part`` splits the suite for the fair
tuning (:mod:`acrc_jsb.studies.tuning`): ``tuning`` scenarios are what a tuning sees, ``held_out``
what judges it.
"""
from __future__ import annotations

import dataclasses
import functools
import os
import re
import sys
from pathlib import Path

import numpy as np

from .. import schema as S
from ..errors import AcrcError, ScenarioError, did_you_mean
from .tasks import RECORD_FIELDS

SUITE_DIR = Path(__file__).resolve().parents[2] / "scenarios" / "suites"
VARIANTS = ("calm", "turbulent")
PARTS = ("tuning", "held_out")
MAX_SEEDS = 100
TURBULENCE = S.Table(fields={
    "severity": S.Number(4, lo=1, hi=7, integer=True, doc="MIL-F-8785C probability-of-exceedance row (4: moderate)"),
    "windspeed_20ft_mps": S.Number(15.0, lo=0.0, hi=50.0, unit="m/s", doc="wind speed at 20 ft"),
})
ENTRY = S.Table(fields={
    "scenario": S.Text(S.REQUIRED, max_len=4096, doc="a name in scenarios/ or a path to a scenario file"),
    "part": S.Text("held_out", choices=PARTS, doc="what the tuning may see (tuning) and what judges it (held_out)"),
    "variants": S.ListOf(default=list(VARIANTS), item=S.Text(choices=VARIANTS), min_len=1, max_len=2, unique=True,
                         doc="calm, and with the suite's turbulence over its seeds"),
    "duration_s": S.Number(S.ABSENT, lo=0.1, hi=36000.0, unit="s", doc="fly this long instead of the scenario's own"),
    "passes": S.ListOf(item=S.ListOf(item=S.Number(lo=0.0), min_len=2, max_len=2, increasing=True), min_len=2,
                       max_len=2, unit="s", doc="two time windows flying the same manoeuvre: the second scored "
                                               "against the first (second_pass_over_first_pass)"),
})
SUITE = S.Table(fields={
    "name": S.Text(S.ABSENT, pattern=r"[A-Za-z0-9][A-Za-z0-9_.-]{0,63}", pattern_doc="an identifier"),
    "description": S.Text("", max_len=500, pattern=S.ONE_LINE, pattern_doc=S.ONE_LINE_DOC),
    "seeds": S.ListOf(default=[1, 2, 3], item=S.Number(lo=0, hi=2**31 - 1, integer=True), min_len=1,
                      max_len=MAX_SEEDS, unique=True, doc=f"the turbulent variant's seeds (at most {MAX_SEEDS})"),
    "turbulence": TURBULENCE,
    "scenarios": S.ListOf(S.REQUIRED, item=ENTRY, min_len=1, max_len=200),
})
METRICS = ("altitude_error_rms_m", "altitude_error_max_abs_m", "airspeed_max_dev_kmh", "alpha_max_dev_deg",
           "elevator_max_abs_deg")
TASK_FIELDS = ("key", "scenario", "part", "variant", "seed", "controller")     # a task's, in its record
RECORD_KEYS = TASK_FIELDS + RECORD_FIELDS + METRICS + ("second_pass_over_first_pass",)    # all a flight's record holds


@dataclasses.dataclass(frozen=True)
class Suite:
    name: str
    source: str
    description: str
    seeds: tuple
    turbulence: dict
    entries: tuple             # validated ENTRY tables, each with the scenario's resolved path
    turbulence_given: tuple = ()   # the turbulence keys the file gives (the others are defaults)


def list_suites():
    return sorted(p.stem for p in SUITE_DIR.glob("*.toml") if p.is_file())


def resolve(name_or_path):
    from .scenario import resolve_file

    return resolve_file(name_or_path, SUITE_DIR, "--suite", "suite", list_suites())


def load(name_or_path):
    """Read and validate a suite, and every scenario it names."""
    from . import scenario

    path = resolve(name_or_path)
    src = str(path)
    raw = scenario.read_toml(path)
    d = SUITE.validate(src, "", raw)
    given = [k for k in ("seeds", "turbulence") if k in raw]
    if given and not any("turbulent" in e["variants"] for e in d["scenarios"]):
        raise ScenarioError(f"{src}: {given[0]} = {raw[given[0]]!r}: only turbulent variants use it, and no scenario "
                            "here is flown turbulent; add \"turbulent\" to a scenario's variants or leave it out")
    entries = []
    for k, e in enumerate(d["scenarios"]):
        try:
            sc = scenario.load(e["scenario"] if Path(e["scenario"]).suffix != ".toml" or Path(e["scenario"]).is_absolute()
                               else str(path.parent / e["scenario"]))
        except AcrcError as exc:
            raise ScenarioError(f"{src}: scenarios[{k}].scenario = {e['scenario']!r}: {' '.join(str(exc).split())}") \
                from None
        if "duration_s" in e:
            sc = scenario.with_duration(sc, e["duration_s"], f"scenarios[{k}].duration_s", src)
        if "passes" in e and min(hi - lo for lo, hi in e["passes"]) < MIN_PASS_S:
            raise ScenarioError(f"{src}: scenarios[{k}].passes = {e['passes']!r}: a pass shorter than {MIN_PASS_S:g} s; "
                                "an RMS over so few samples compares nothing (a pass holds a whole manoeuvre)")
        if "passes" in e and e["passes"][1][0] < e["passes"][0][1]:
            raise ScenarioError(f"{src}: scenarios[{k}].passes = {e['passes']!r}: the second pass starts before the "
                                "first ends; two passes of one manoeuvre do not overlap")
        if "passes" in e and e["passes"][1][1] > sc.duration_s:
            raise ScenarioError(f"{src}: scenarios[{k}].passes = {e['passes']!r}: the second pass ends after the "
                                f"flight ({sc.duration_s:g} s)")
        if "passes" in e and abs((e["passes"][1][1] - e["passes"][1][0]) - (e["passes"][0][1] - e["passes"][0][0])) > 1e-9:
            raise ScenarioError(f"{src}: scenarios[{k}].passes = {e['passes']!r}: the two passes last "
                                f"{e['passes'][0][1] - e['passes'][0][0]:g} and {e['passes'][1][1] - e['passes'][1][0]:g} s; "
                                "two passes of one manoeuvre last as long (their RMS ratio compares them)")
        entries.append({**e, "source": sc.source, "label": sc.name})
    labels = [e["label"] for e in entries]
    if len(set(labels)) != len(labels):      # a study's records are keyed by the scenario's name
        twice = next(lab for lab in labels if labels.count(lab) > 1)
        i, j = [k for k, lab in enumerate(labels) if lab == twice][:2]
        same = entries[i]["source"] == entries[j]["source"]
        raise ScenarioError(f"{src}: scenarios[{j}].scenario = {d['scenarios'][j]['scenario']!r}: "
                            + (f"is scenarios[{i}]'s too; list a scenario once" if same else
                               f"is named {twice!r} (its name, or its file's name), as scenarios[{i}]'s "
                               f"({entries[i]['source']}) is; a suite's scenarios have names of their own "
                               "(the records are keyed by them): give one a name = of its own"))
    return Suite(name=d.get("name", path.stem), source=src, description=d["description"], seeds=tuple(d["seeds"]),
                 turbulence=d["turbulence"], entries=tuple(entries),
                 turbulence_given=tuple(raw["turbulence"]) if isinstance(raw.get("turbulence"), dict) else ())


def input_digests(suite, controllers=()):
    """{path: SHA-256} of :func:`input_files`, read once: a study's spec holds their fingerprint
    (:func:`tasks.digest`) and each of its tasks checks that they have not changed."""
    from .tasks import file_digests

    return file_digests(input_files(suite, controllers))


def input_files(suite, controllers=()):
    """The suite's file, every scenario it names, the aircraft each flies (XML, profile, engines,
    systems) and the modules of the plug-in elements among ``controllers``: what a study of it reads
    (its fingerprint; what each worker checks it sees)."""
    from ..control.element import module_files
    from ..sim import airframe as AF
    from . import scenario

    files = [suite.source]
    for e in suite.entries:
        sc = scenario.load(e["source"])
        files += [e["source"], *AF.model_files(AF.find(sc.aircraft, sc.aircraft_dir))]
    return files + module_files(controllers)


def tasks_of(suite, controllers, parts=PARTS, settings=None, tag=""):
    """Every (scenario, variant, seed, controller) of the suite as a task dict.

    ``settings``: {controller: {key: value}} laid over each scenario's own settings (the tuning's
    and the margins' candidates); ``tag`` makes the keys of such a variant unique.
    """
    out = []
    for e in suite.entries:
        if e["part"] not in parts:
            continue
        for variant in e["variants"]:
            for seed in (suite.seeds if variant == "turbulent" else (0,)):
                for c in controllers:
                    key = f"{e['label']}/{variant}/s{seed}/{c}{tag}"
                    # the absolute path: a worker started in another folder reads the same file
                    task = {"key": key, "scenario": e["label"], "source": os.path.abspath(e["source"]),
                            "part": e["part"],
                            "variant": variant, "seed": seed, "controller": c,
                            "duration_s": e.get("duration_s"), "passes": e.get("passes"),
                            "turbulence": suite.turbulence, "settings": (settings or {}).get(c, {})}
                    if c != "baseline" and (settings or {}).get("baseline"):
                        # the baseline's gains are those of the autopilot under every retrofit too
                        task["baseline_settings"] = settings["baseline"]
                    out.append(task)
    return out


def files_key(source, **load):
    """A fingerprint of what a scenario's design and start rest on: its file and its aircraft's
    (:func:`acrc_jsb.sim.airframe.model_files`), as they are now. The key of the caches below, so
    that a file edited in a long-lived process (a notebook's, a Dask worker's between studies) is
    read again rather than its first reading reused. ``load``: :func:`scenario.load`'s options."""
    from . import scenario, tasks

    sc = scenario.load(source, **load)
    return tasks.model_digest(sc.aircraft, sc.aircraft_dir, source)


def _design(source):
    return _design_of(source, files_key(source))


@functools.lru_cache(maxsize=32)
def _design_of(source, key):
    from . import runner, scenario

    return runner.design_point(scenario.load(source))


def _start_checked(source):
    """What ``acrc-jsb run`` checks with JSBSim before anything flies, for a suite's scenario: its
    start trims (an untrimmable one is bad input here as there), and its faults fit this aircraft
    (their properties, the payload a mass change takes off). Returns the start's trim point."""
    return _start_checked_of(source, files_key(source))


@functools.lru_cache(maxsize=32)
def _start_checked_of(source, key):
    from . import runner, scenario
    from ..sim import disturbances as DS

    sc = scenario.load(source)
    sim = runner.Simulator(sc.aircraft, sc.aircraft_dir, sc.dt_s)
    tp = runner.trim_start(sim, sc)
    DS.check(sim, sc.conditions, sc.source)
    return tp


def scenario_of(task, origin=None):
    """The scenario a task flies: its duration, turbulence and seed, and its settings over the file's."""
    from . import runner, scenario

    sc = scenario.load(task["source"])
    if task.get("duration_s"):
        sc = scenario.with_duration(sc, task["duration_s"])
    cond = sc.conditions
    seed = int(task["seed"])
    if task["variant"] == "turbulent":
        cond = dataclasses.replace(cond, turbulence={**task["turbulence"], "seed": seed})
    elif cond.turbulence:                   # calm is calm: a scenario's own turbulence is not flown here
        cond = dataclasses.replace(cond, turbulence=None)
    if cond.sensor_noise and seed:
        cond = dataclasses.replace(cond, sensor_noise=dict(cond.sensor_noise, seed=int(cond.sensor_noise.get("seed", 0))
                                                           + seed))
    overrides = {task["controller"]: task.get("settings") or {}}
    if task.get("baseline_settings"):
        overrides["baseline"] = task["baseline_settings"]
    return runner.with_settings(dataclasses.replace(sc, conditions=cond), overrides, origin)


def _check_shifted_noise_seed(suite, task):
    """The turbulent variant shifts a scenario's sensor-noise seed by each of the suite's seeds
    (:func:`scenario_of`): the largest shifted seed must still be one (as ``sweep --seeds`` checks)."""
    from . import scenario
    from ..sim import disturbances as DS

    noise = scenario.load(task["source"]).conditions.sensor_noise
    if not noise:
        return
    own, top = int(noise.get("seed", 0)), max(suite.seeds)
    if own + top > DS.SEED["hi"]:
        raise ScenarioError(f"{suite.source}: seeds = {list(suite.seeds)}: {task['source']}: "
                            f"disturbances.sensor_noise.seed = {own} is shifted to {own + top} in the turbulent "
                            f"variant: allowed up to {DS.SEED['hi']}; lower the seed or the suite's seeds")


DROPPED = "not flown, being later"        # scenario.with_duration's warning


def check_airframes(suite):
    """Every scenario's aircraft loads and evaluates (:func:`runner.check_airframe`)."""
    from . import runner, scenario

    for e in suite.entries:
        runner.check_airframe(scenario.load(e["source"]))


def unflown_tables(sc, controllers):
    """The warnings for a scenario's own ``[controllers.NAME]`` table of a built-in element that the
    study does not fly (its ``controllers``, not the scenario's own ``run``): checked as if flown,
    it changes nothing here, as ``run`` warns for the scenario's own list."""
    from ..control import element as EL

    out = []
    for name in [*EL.BUILTIN, *(n for n in sc.settings if n not in EL.BUILTIN and n != "baseline")]:
        own = [k for k in sc.settings.get(name, {}) if (name, k) not in sc.origins]   # not the profile's
        if own and name not in controllers:
            shown = name if re.fullmatch(r"[A-Za-z0-9_]+", name) else f'"{name}"'
            out.append(f"{sc.source}: controllers.{shown} ({', '.join(own)}): {name} is not flown in this study "
                       f"(controllers {', '.join(controllers)}), so its settings change nothing here")
    return out


def _set_in_force(suite, controllers, settings, variants):
    """{(controller, key): value} of the ``--set`` values that equal what every flight of the
    suite flies without them (the scenario's, its profile's, the default): ``--set nn.seed=1``
    flew byte-identically; the baseline's gains (``baseline.gains.KEY``) where the profile gives
    them by hand (``design = 'fixed'``: an automatic design's are not known before the design is
    flown, and are not judged). A gain that shapes a command no step changes is refused elsewhere
    (:data:`runner.COMMAND_SHAPERS`)."""
    from ..control.baseline import BaselineGains
    from . import runner, scenario

    same = {(n, k): v for n, t in settings.items() if n != "baseline" for k, v in t.items()}
    same.update({("baseline", f"gains.{k}"): v for k, v in settings.get("baseline", {}).get("gains", {}).items()})
    for source in dict.fromkeys(t["source"] for t in tasks_of(suite, controllers) if t["variant"] in variants):
        sc = scenario.load(source)
        prof = sc.profile.get("baseline", {"design": "fixed", "gains": {}})
        for (n, k) in list(same):
            if n == "baseline":
                gains = BaselineGains().with_overrides(prof.get("gains", {})).with_overrides(
                    sc.settings.get("baseline", {}).get("gains", {}))
                if prof["design"] != "fixed" or getattr(gains, k.split(".", 1)[1]) != same[(n, k)]:
                    del same[(n, k)]
                continue
            if n not in sc.settings and n not in controllers:
                continue
            try:
                _, own, retro = runner.element_settings(sc, n)
            except AcrcError:             # the file alone cannot fly it (a plug-in's declared rates all 0):
                del same[(n, k)]          # nothing is in force for the --set to equal; the --set is judged
                continue
            if {**retro, **own}.get(k, object()) != same[(n, k)]:
                del same[(n, k)]
        if not same:
            break
    return same


def check(suite, controllers, settings=None, variants=VARIANTS):
    """Before anything flies: every controller known and every setting valid, in every scenario of
    the suite (its own settings with ``settings`` over them, as each task flies them); an unknown
    controller or key, a value out of range, or settings for a controller not flown, is the
    project's one-line error. Only the ``variants`` a study flies are checked (``margins``: calm).
    Returns ``settings`` as validated (:func:`runner.check_overrides`), without those in force in
    every flight already (said in a warning)."""
    not_flown = [c for c in settings or {} if c not in controllers and c != "baseline"]   # the baseline flies under all
    if not_flown:
        raise ScenarioError(f"{suite.source}: --set {not_flown[0]}.KEY: {not_flown[0]!r} is not flown; "
                            f"{did_you_mean(not_flown[0], controllers)}flown: {', '.join(controllers)}")
    from . import runner, scenario

    settings = runner.check_overrides(settings or {}, "--set")
    shared = settings.get("baseline", {}).get("gains", {})     # laid over every scenario: judged over all
    acts = {g: False for g in runner.COMMAND_SHAPERS if g in shared}    # in some flight of the suite
    seen, warned, turb_checked, turb_warned, severity_inert, turbulent = set(), set(), set(), set(), [], set()
    turb = suite.turbulence
    for task in (t for t in tasks_of(suite, controllers, settings=settings) if t["variant"] in variants):
        # each scenario's turbulent variant once (its calm one comes first, and is no check of it)
        if (task["source"], task["controller"]) in seen and \
                (task["variant"] != "turbulent" or task["source"] in turb_checked):
            continue
        seen.add((task["source"], task["controller"]))
        sc = scenario_of(task, "--set" if settings else None)
        if task["variant"] == "turbulent":
            turb_checked.add(task["source"])
            _check_shifted_noise_seed(suite, task)
        runner.check_airframe(sc)
        start = _start_checked(task["source"])
        runner.check_controllers(sc, [task["controller"]], _design(task["source"]), start.alpha_rad,
                                 shared_gains=shared, flown=controllers, start_trim=start)
        for gain in acts:
            acts[gain] = acts[gain] or gain not in runner.inert_command_shapers(sc, [gain])
        if task["source"] not in warned:
            warned.add(task["source"])
            if scenario.load(task["source"]).conditions.turbulence:
                how = ("the calm variant flies calm, the turbulent one the suite's turbulence" if "turbulent" in variants
                       else "every flight here is calm")          # (margins: each search is flown calm)
                print(f"acrc-jsb: warning: {suite.source}: {task['scenario']}: its own turbulence is not flown: {how}",
                      file=sys.stderr)
            for w in (w for w in sc.warnings if DROPPED in w or scenario.SAME_DURATION in w):   # the suite's duration_s
                print(f"acrc-jsb: warning: {suite.source}: {task['scenario']}: {w}", file=sys.stderr)
            for w in unflown_tables(scenario.load(task["source"]), controllers):    # the scenario's file, named
                print(f"acrc-jsb: warning: {w}", file=sys.stderr)
        absent = scenario.absent_turbulence(turb, scenario.flown_altitudes_m(sc.initial, sc.commands)) \
            if task["variant"] == "turbulent" else ""
        if absent:
            raise ScenarioError(f"{suite.source}: turbulence = {turb!r}: for {task['scenario']}, {absent}")
        low = scenario.calm_turbulence(turb, sc.initial.altitude_m) if task["variant"] == "turbulent" else ""
        if task["variant"] == "turbulent":
            turbulent.add(task["scenario"])
        if low and task["source"] not in turb_warned:
            turb_warned.add(task["source"])
            if "severity changes nothing" in low:            # said once, for all of them, below
                severity_inert.append(task["scenario"])
            else:
                print(f"acrc-jsb: warning: {suite.source}: turbulence: its turbulent variant flies nearly or wholly "
                      f"calm for {task['scenario']}: {low}", file=sys.stderr)
    in_force = _set_in_force(suite, controllers, settings, variants) if settings else {}
    for (name, key), value in in_force.items():
        print(f"acrc-jsb: warning: --set {name}.{key} = {value!r}: is the value in force in every flight of "
              f"{suite.source} already, so it changes nothing", file=sys.stderr)
    for gain in (g for g, a in acts.items() if not a):
        command, field = runner.COMMAND_SHAPERS[gain]
        raise ScenarioError(f"--set baseline.gains.{gain} = {shared[gain]!r}: shapes the {command} command, which no "
                            f"step of any flight of {suite.source} changes (no command gives {field}), so it changes "
                            "nothing; leave it out")
    if "severity" in suite.turbulence_given and severity_inert and set(severity_inert) == turbulent:
        # a severity the file gives that acts in none of its turbulent flights (one that acts in some acts)
        print(f"acrc-jsb: warning: {suite.source}: turbulence.severity changes nothing where "
              f"{', '.join(severity_inert)} fly (below 1000 ft, 305 m, JSBSim's MIL-F-8785C model takes the intensity "
              "from windspeed_20ft_mps alone)", file=sys.stderr)
    return _without(settings, in_force)


def _without(settings, in_force):
    """``settings`` without the ``--set`` values that are in force already (:func:`_set_in_force`):
    a study given them is the study not given them (its spec, which a ``--resume`` compares, and its
    flights), as the warning says."""
    if not in_force or not settings:
        return settings
    import copy

    out = copy.deepcopy(settings)
    for name, key in in_force:
        if name == "baseline" and key.startswith("gains."):
            out.get("baseline", {}).get("gains", {}).pop(key.split(".", 1)[1], None)
            if "baseline" in out and not out["baseline"].get("gains"):
                out["baseline"].pop("gains", None)
        else:
            out.get(name, {}).pop(key, None)
        if name in out and not out[name]:
            del out[name]
    return out


MIN_PASS_S = 1.0          # the shortest pass window: 100 samples at 100 Hz


def pass_ratio(df, passes):
    """Altitude-error RMS in the second window over that in the first (< 1: it remembered)."""
    t = df["time_s"].to_numpy()
    e = df["altitude_error_m"].to_numpy()
    rms = [float(np.sqrt(np.mean(e[(t >= lo) & (t < hi)] ** 2))) for lo, hi in passes]
    return rms[1] / rms[0] if rms[0] > 0 else float("nan")


def fly_task(task):
    """Fly one task; return its record (never raises for a flight that cannot be flown)."""
    import time

    from ..outputs.metrics import summarize
    from . import runner

    t0 = time.perf_counter()
    rec = {k: task[k] for k in TASK_FIELDS}
    try:                          # what is laid over the file is named as itself (a warning after the flight)
        origin = None if not task.get("settings") else \
            f"the tuning's candidate {task['candidate']}" if "candidate" in task else "--set"
        sc = scenario_of(task, origin)
        r = runner.fly(sc, task["controller"], dp=_design(task["source"]))
        rec["status"], rec["reason"] = r.status, r.reason
        if len(r.timeseries) > 1:
            m = summarize(r.timeseries)
            rec.update({k: m[k] for k in METRICS})
            if task.get("passes") and r.status == "ok":
                rec["second_pass_over_first_pass"] = pass_ratio(r.timeseries, task["passes"])
    except BaseException as exc:  # noqa: B036 an element's own failure (its sys.exit() too): recorded, the others still fly
        from .tasks import failure_of

        rec["status"], rec["reason"] = failure_of(exc, task["controller"])
    rec["wall_s"] = round(time.perf_counter() - t0, 3)
    return rec


def single(scenario_name, variants=("calm",)):
    """A suite of one scenario (``acrc-jsb margins --scenario S``)."""
    from . import scenario

    sc = scenario.load(scenario_name)
    entry = {"scenario": scenario_name, "part": "held_out", "variants": list(variants), "source": sc.source,
             "label": sc.name}
    return Suite(name=sc.name, source=sc.source, description=sc.description, seeds=(1,),
                 turbulence=TURBULENCE.defaults(), entries=(entry,))
