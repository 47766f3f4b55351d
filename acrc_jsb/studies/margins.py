"""``acrc-jsb margins``: the adaptive loop's margins, found by bisection in simulation.

Adaptive elements are nonlinear and time-varying, so the gain and phase margins of a linear design
do not apply to them; adaptive-control verification (NASA's IRAC work; Nguyen, "Hybrid adaptive
flight control"; shared/notes/adaptive.md) reports instead, per flight:

* the **gain margin**: the smallest factor on the element's learning rates (its
  ``LEARNING_RATES`` settings) at which the flight goes unstable, searched up to
  :data:`GAIN_MAX`, or to the largest factor the rates' declared ranges allow where that is less
  (every flight of the search is of settings the element accepts; a margin bounded there says so);
* the **time-delay margin**: the smallest pure delay on the adaptive increment (the retrofit's
  ``delay_s``) at which it goes unstable, searched up to :data:`DELAY_MAX_S`.

A flight is unstable when it does not complete (it leaves the envelope, or fails), or when it ends
in a limit cycle: a pitch-rate RMS over its last quarter above :data:`LIMIT_CYCLE_FACTOR` times the
baseline's in the same window plus :data:`LIMIT_CYCLE_FLOOR_DEGPS`. The search assumes that once
unstable, a flight stays unstable at larger factors and delays (checked at the ends of the range).
"""
from __future__ import annotations

import math
import os
import sys

import numpy as np

from . import suite as SU
from . import tasks
from ..errors import ScenarioError

GAIN_MAX = 100.0
DELAY_MAX_S = 0.5
GAIN_TOLERANCE = 0.05          # relative, on the factor
DELAY_TOLERANCE_S = 0.004
LIMIT_CYCLE_FACTOR = 3.0
LIMIT_CYCLE_FLOOR_DEGPS = 2.0
TARGET_GAIN = 5.0              # the aims the defaults are held to
TARGET_DELAY_S = 0.040
OUTPUTS = ("tasks.jsonl", "margins.json", "margins.csv", "margins.md")


def scaled(settings, element_cls, factor):
    """The element's settings with every learning rate multiplied by ``factor``."""
    out = dict(settings)
    for k in element_cls.LEARNING_RATES:
        v = out[k]
        out[k] = [x * factor for x in v] if isinstance(v, list) else v * factor
    return out


def largest_factor(settings, element_cls):
    """The largest factor on the learning rates that their declared ranges allow (``GAIN_MAX`` at
    most): the gain search goes no further, so every flight it makes is of settings the element
    accepts, and a margin bounded there says it is the declaration's end, not a measured one."""
    from ..schema import ListOf, Number

    most = GAIN_MAX
    for k in element_cls.LEARNING_RATES:
        field = element_cls.SETTINGS.get(k)
        field = field.item if isinstance(field, ListOf) else field
        if not isinstance(field, Number) or field.hi is None:
            continue
        v = settings[k]
        for x in (v if isinstance(v, list) else [v]):
            if x > 0:
                most = min(most, field.hi / x * (1.0 - 1e-9))     # never past the end by a rounding
    return most


def _last_quarter_q_rms(df):
    n = len(df)
    q = df["pitch_rate_degps"].to_numpy()[3 * n // 4:]
    return float(np.sqrt(np.mean(q ** 2))) if len(q) else math.nan


def unstable(run, baseline_q_rms):
    """(is it unstable, why). A flight the aircraft model failed in (JSBSim could not evaluate a
    part of it) says nothing of the loop's stability: it is raised as the model's fault."""
    model_fault(run)
    if run.status != "ok":
        return True, f"{run.status}: {run.reason}"
    qr = _last_quarter_q_rms(run.timeseries)
    limit = LIMIT_CYCLE_FACTOR * baseline_q_rms + LIMIT_CYCLE_FLOOR_DEGPS
    if qr > limit:
        return True, f"limit cycle: pitch-rate RMS {qr:.1f} deg/s over the last quarter (limit {limit:.1f})"
    return False, ""


def model_fault(run):
    """``run`` as flown, unless the aircraft model failed in it (:class:`~acrc_jsb.errors.ModelFault`):
    raised, so that the search or check records it as the model's, which its command exits 3 on."""
    from ..errors import ModelFault

    if run.model_fault:
        raise ModelFault(run.reason)
    return run


def search(task):
    """One margin of one element in one flight: the bisection, as a task record."""
    import time

    from . import runner

    t0 = time.perf_counter()
    rec = {k: task[k] for k in SEARCH_FIELDS}
    try:
        sc = SU.scenario_of(task)
        dp = SU._design(task["source"])
        base = model_fault(runner.fly(sc, "baseline", dp=dp))
        if base.status != "ok":
            rec.update(status="baseline_did_not_complete", reason=base.reason)
            return rec
        bq = _last_quarter_q_rms(base.timeseries)
        name = task["controller"]
        cls, own, _ = runner.element_settings(sc, name)
        if task["margin"] == "gain" and not cls.LEARNING_RATES:
            raise ScenarioError(f"{sc.source}: controllers = {name!r}: declares no LEARNING_RATES, so it has no "
                                "gain margin to search")
        rates = {k: own[k] for k in cls.LEARNING_RATES}

        step_s = 1.0 / sc.control_hz             # a delay is flown in whole control steps

        def fly(value):
            change = scaled(rates, cls, value) if task["margin"] == "gain" else {"delay_s": value}
            return unstable(runner.fly(runner.with_settings(sc, {name: change}), name, dp=dp), bq)

        if task["margin"] == "gain":
            lo, hi, tol = 1.0, largest_factor(rates, cls), lambda a, b: b / a - 1 <= GAIN_TOLERANCE
            mid = lambda a, b: math.sqrt(a * b)   # noqa: E731
        else:
            # bisection over whole control steps, down to one step or DELAY_TOLERANCE_S
            lo, hi = 0.0, math.floor(DELAY_MAX_S / step_s + 1e-9) * step_s
            tol = lambda a, b: round((b - a) / step_s) <= max(1, int(DELAY_TOLERANCE_S / step_s))   # noqa: E731
            mid = lambda a, b: round(0.5 * (a + b) / step_s) * step_s   # noqa: E731
        flights = 0
        bad, why = fly(lo)
        flights += 1
        if bad:                                   # unstable already at the nominal setting
            rec.update(status="ok", margin_value=lo, bounded=False, reason=f"unstable at the nominal setting: {why}")
        else:
            bad, why = fly(hi)
            flights += 1
            if not bad:
                end = "" if task["margin"] != "gain" or hi >= GAIN_MAX else \
                    " (the largest factor the learning rates' declared ranges allow)"
                rec.update(status="ok", margin_value=hi, bounded=True, reason=f"stable up to {hi:g}{end}")
            else:
                last_why = why
                while not tol(lo, hi):
                    m = mid(lo, hi)
                    bad, why = fly(m)
                    flights += 1
                    if bad:
                        hi, last_why = m, why
                    else:
                        lo = m
                rec.update(status="ok", margin_value=hi, bounded=False, reason=last_why)
        rec["flights"] = flights
    except BaseException as exc:  # noqa: B036 an element's own failure (its sys.exit() too): recorded, the others searched
        status, reason = tasks.failure_of(exc, task["controller"], untrimmable=False)
        rec.update(status=status, reason=reason)
    rec["wall_s"] = round(time.perf_counter() - t0, 3)
    return rec


SEARCH_FIELDS = ("key", "scenario", "variant", "seed", "controller", "margin")     # a search's, in its record
RECORD_KEYS = SEARCH_FIELDS + tasks.RECORD_FIELDS + ("margin_value", "bounded", "flights")   # all its record holds


SEARCHED = {"gain": (1.0, GAIN_MAX), "delay": (0.0, DELAY_MAX_S)}     # what a search's margin can be
# a bisection's flights: its two ends and about log2(range / tolerance) between them (7 for either
# search), far below this
MAX_SEARCH_FLIGHTS = 64


def valid_record(rec):
    """A resumed margin record as :func:`search` writes it: a status it writes; where "ok" a margin
    within what its search covers (a gain factor from 1 to :data:`GAIN_MAX`, a delay from 0 to
    :data:`DELAY_MAX_S`), ``bounded`` true or false and a whole count of flights; where not, no
    margin at all (a search that failed, or whose baseline did not complete, found none)."""
    if not tasks.finite_or_none(rec, ("margin_value", "wall_s"), statuses=tasks.MARGIN_STATUSES,
                                fields=RECORD_KEYS, required=SEARCH_FIELDS + tasks.RECORD_FIELDS) or "status" not in rec:
        return False
    if rec["status"] != "ok":
        return all(rec.get(k) is None for k in ("margin_value", "bounded", "flights"))
    lo, hi = SEARCHED.get(rec.get("margin"), (None, None))
    value, bounded, flights, reason = rec.get("margin_value"), rec.get("bounded"), rec.get("flights"), rec.get("reason")
    if not (lo is not None and value is not None and lo <= value <= hi and isinstance(bounded, bool) and
            isinstance(flights, int) and not isinstance(flights, bool) and isinstance(reason, str)):
        return False
    if bounded:                          # stable at the search's end: two flights, and the reason says where
        return flights == 2 and reason.startswith(f"stable up to {value:g}")
    if value == lo:                      # unstable at the nominal setting: one flight
        return flights == 1 and reason.startswith("unstable at the nominal setting")
    return 2 <= flights <= MAX_SEARCH_FLIGHTS and not reason.startswith(("stable up to", "unstable at the nominal"))


def check_no_delay(suite, controllers, parts=("tuning", "held_out"), what="margins"):
    """The delay margin is the pure delay on the increment that the loop tolerates, searched from
    none (and the tuning's delay check flies :data:`TARGET_DELAY_S`): a delay already in force in a
    scenario (its own ``delay_s``, or its profile's) would be replaced, and the margin read as if on
    top of it, so it is refused, naming where it was given."""
    from . import scenario

    for e in suite.entries:
        if e["part"] not in parts:
            continue
        sc = scenario.load(e["source"])
        for c in controllers:
            d = sc.settings.get(c, {}).get("delay_s", 0.0)
            if float(d) != 0.0:
                raise ScenarioError(f"{sc.named(c, 'delay_s')} = {d!r}: {what} flies the delay on the increment "
                                    "itself (the delay margin is searched from none), so this one would be "
                                    "replaced; leave delay_s out of the scenarios it flies")


VARIANTS = ("calm",)     # a margin is searched in calm air: turbulence would blur where the loop goes unstable


def tasks_of(suite, controllers, margins=("gain", "delay"), variants=VARIANTS):
    out = []
    for e in suite.entries:
        for variant in [v for v in e["variants"] if v in variants]:
            seeds = suite.seeds[:1] if variant == "turbulent" else (0,)
            for seed in seeds:
                for c in controllers:
                    for m in margins:
                        out.append({"key": f"{e['label']}/{variant}/s{seed}/{c}/{m}", "scenario": e["label"],
                                    "source": os.path.abspath(e["source"]), "part": e["part"], "variant": variant,
                                    "seed": seed, "controller": c, "margin": m, "duration_s": e.get("duration_s"),
                                    "passes": None, "turbulence": suite.turbulence, "settings": {}})
    return out


def summary(records):
    """{controller: {scenario: {"gain": value, "delay_s": value, ...}}} and the aims' verdicts."""
    out = {}
    for r in records:
        if r.get("status") != "ok":
            continue
        e = out.setdefault(r["controller"], {}).setdefault(r["scenario"], {})
        key = "gain" if r["margin"] == "gain" else "delay_s"
        e[key] = r["margin_value"]
        e[key + "_bounded"] = r.get("bounded", False)
        e[key + "_reason"] = r.get("reason", "")
    verdict = {}
    for c, per in out.items():
        verdict[c] = {}
        for key, (met_key, target) in AIMS.items():
            found = [(v[key], v[key + "_bounded"]) for v in per.values() if key in v]
            low = min((x for x, _ in found), default=math.nan)
            verdict[c][f"min_{key}"] = low
            verdict[c][f"min_{key}_bounded"] = any(b for x, b in found if x == low)
            verdict[c][met_key] = _aim(found, target)
    return out, verdict


AIMS = {"gain": ("gain_aim_met", TARGET_GAIN), "delay_s": ("delay_aim_met", TARGET_DELAY_S)}   # verdict keys


def _aim(found, target):
    """Whether every (margin, bounded) of ``found`` meets ``target``: True, False, or None where
    the ones below it are only bounds (stable as far as the search could go: the learning rates'
    declared ranges end first), so the aim is not known, not failed."""
    if not found:
        return False
    target = target * (1.0 - 1e-6)       # a search's end is kept 1e-9 short of a declared range's (largest_factor):
    if all(x >= target for x, _ in found):     # stable there is stable at the aim the range allows, not short of it
        return True
    return False if any(x < target and not b for x, b in found) else None


def verdict_text(v, key):
    """The smallest margin of a verdict and its aim, as the command line and margins.md say it:
    ``smallest gain margin at least 1 (aim 5: not known: ...)``."""
    low, bounded, met = v[f"min_{key}"], v[f"min_{key}_bounded"], v[AIMS[key][0]]
    if key == "gain":
        what, value, aim = "gain margin", f"{low:.3g}", f"{TARGET_GAIN:g}"
    else:
        what, value, aim = "delay margin", f"{low * 1000:.0f} ms", f"{TARGET_DELAY_S * 1000:.0f} ms"
    said = "met" if met else "NOT met" if met is False else \
        "not known: stable as far as the search could go, which is short of the aim"
    return f"smallest {what} {'at least ' if bounded else ''}{value} (aim {aim}: {said})"


def markdown(records, per, verdict):
    lines = ["# Adaptive-loop margins", "",
             f"Gain margin: the smallest factor on the element's learning rates at which the flight goes unstable "
             f"(searched up to {GAIN_MAX:g}; 'at least' where it never did). Time-delay margin: the smallest pure "
             f"delay on the adaptive increment at which it goes unstable (searched up to {DELAY_MAX_S * 1000:.0f} ms). "
             f"Aims: gain margin at least {TARGET_GAIN:g}, delay margin at least {TARGET_DELAY_S * 1000:.0f} ms, "
             "in every scenario.", ""]
    for c, v in verdict.items():
        lines += [f"## {c}: {verdict_text(v, 'gain')}, {verdict_text(v, 'delay_s')}", "",
                  "| scenario | gain margin | delay margin [ms] | what went unstable |", "| --- | --- | --- | --- |"]
        for s, m in per.get(c, {}).items():
            g = m.get("gain", math.nan)
            d = m.get("delay_s", math.nan)
            gtxt = f"at least {g:g}" if m.get("gain_bounded") else f"{g:.3g}"
            dtxt = f"at least {d * 1000:.0f}" if m.get("delay_s_bounded") else f"{d * 1000:.0f}"
            why = "; ".join(x for x in (m.get("gain_reason", "") if not m.get("gain_bounded") else "",
                                        m.get("delay_s_reason", "") if not m.get("delay_s_bounded") else "") if x)
            lines.append(f"| {s} | {gtxt} | {dtxt} | {why[:160]} |")
        lines.append("")
    bad = [r for r in records if r.get("status") != "ok"]
    for r in bad:
        lines.append(f"- {r['key']}: {r['status']}: {r.get('reason', '')}")
    return "\n".join(lines) + "\n"


def run(suite_name, out_dir, controllers=("acrc", "nn"), workers=2, scheduler=None, scheduler_timeout=5.0,
        resume=False, force=False, progress=True, force_also=()):
    from .sweep import prepare_folder

    s = SU.load(suite_name)
    SU.check(s, controllers, variants=VARIANTS)
    turbulent = [e["label"] for e in s.entries if "turbulent" in e["variants"]]
    if turbulent:                            # the suite's seeds and turbulence act in no margin search
        print(f"acrc-jsb: warning: {s.source}: margins searches each scenario calm: the turbulent variant of "
              f"{', '.join(turbulent)} (its seeds and the suite's turbulence) is not flown", file=sys.stderr)
    check_no_delay(s, controllers)
    from ..outputs.results import out_path

    out = out_path(out_dir)                  # new/../o2 is o2: never taken for absent
    inputs = SU.input_digests(s, controllers)    # read once: the spec's fingerprint and each task's check
    spec = {"kind": "acrc-jsb margins", "suite": os.path.abspath(s.source), "controllers": list(controllers),
            "inputs_sha256": tasks.digest(inputs)}
    tasks.reach(scheduler, scheduler_timeout)
    prepare_folder(out, spec, "margins_spec.json", resume, force, OUTPUTS, force_also=force_also)
    todo = tasks_of(s, controllers)
    done = tasks.run(todo, search, tasks.Record(out / "tasks.jsonl"), workers=workers, scheduler=scheduler,
                     inputs=inputs, controllers=controllers,
                     valid=valid_record, scheduler_timeout=scheduler_timeout, progress=progress, what="margin searches",
                     resume=resume)
    records = [done[t["key"]] for t in todo]
    per, verdict = summary(records)
    tasks.write_whole(lambda: write_outputs(out, records, s, per, verdict))
    return per, verdict, records


def write_outputs(out, records, suite, per, verdict):
    from ..outputs.results import replace_file, replace_text, write_json

    write_json(out / "margins.json", {"suite": suite.name, "margins": per, "verdict": verdict,
                                      "aims": {"gain": TARGET_GAIN, "delay_s": TARGET_DELAY_S}})
    replace_file(out / "margins.csv", lambda tmp: tasks.frame(records, RECORD_KEYS).to_csv(
        tmp, index=False, float_format="%.6g"))
    replace_text(out / "margins.md", markdown(records, per, verdict))
