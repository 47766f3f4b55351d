"""``acrc-jsb tune``: one tuning protocol, the same budget for both elements, judged on what it never saw.

The protocol (the README's "A fair comparison"):

1. **Candidates.** For each element, the same grid of :data:`GRID` dimensions, each with the same
   number of values: its learning rates (a factor on the paper's gamma = 3.0: the Chebyshev
   element's ``gamma``, the network's ``gamma_w`` and ``gamma_v``), its size (Chebyshev order;
   hidden neurons), the pitch-rate input's interval, and the linear model's output injection
   ``k_obs``. Both start from no knowledge (Theta = 0, W = 0; the network's V from its seeded
   random draw, as published); the retrofit machinery around them (bounded authority, alpha and
   airspeed protection, input filter, channel rates) is the same for both and not tuned. A tuning
   scenario that sets a tuned key itself is refused (:func:`check_own_settings`).
2. **Tuning flights.** Every candidate flies the suite's ``tuning`` part (every variant and seed),
   and, for the margin aims, each calm tuning scenario once with its learning rates times
   :data:`acrc_jsb.studies.margins.TARGET_GAIN` and once with a
   :data:`acrc_jsb.studies.margins.TARGET_DELAY_S` delay on its increment.
3. **Choice.** Feasible: no harm on any tuning flight (it completes where the baseline does, with
   an RMS at most 1.05 times the baseline's) and stable in every margin flight. Among the feasible,
   the lowest mean RMS over the baseline's; if none is feasible, the one whose worst ratio is
   lowest (reported as such).
4. **Held out.** The chosen candidates are shipped as the defaults (``aircraft/bwb_uav/profile.toml``)
   and judged by ``acrc-jsb evaluate`` on the whole suite, whose ``held_out`` part the tuning
   never saw.
"""
from __future__ import annotations

import itertools
import math
import os

from . import evaluation
from . import margins as MG
from . import suite as SU
from . import tasks

PAPER_GAMMA = 3.0
# dimension: (the settings it sets, per element), values; every element gets the same budget
GRID = {
    "learning_rate_factor": (0.1, 0.3, 1.0),
    "size": {"acrc": ("order", (3, 5)), "nn": ("hidden", (5, 10))},
    "q_half_interval_radps": (0.6, 1.2),
    "k_obs_radps": (0.3, 1.0),
}
OUTPUTS = ("tasks.jsonl", "tune_spec.json", "candidates.csv", "tuning.md", "tuned.toml")


def candidates(element):
    """The grid of one element as a list of (label, settings)."""
    size_key, sizes = GRID["size"][element]
    out = []
    for lr, size, qh, k in itertools.product(GRID["learning_rate_factor"], sizes, GRID["q_half_interval_radps"],
                                             GRID["k_obs_radps"]):
        g = PAPER_GAMMA * lr
        s = {size_key: size, "intervals": None, "q_half_interval_radps": qh, "k_obs": k}
        if element == "acrc":
            s["gamma"] = [g, g]
        else:
            s["gamma_w"] = s["gamma_v"] = g
        out.append((f"lr{lr:g}_{size_key}{size}_q{qh:g}_k{k:g}", s))
    return out


def tuned_keys(element):
    """The element settings every candidate sets (so a scenario's own value of one would not be flown)."""
    keys = set(candidates(element)[0][1]) - {"q_half_interval_radps"}   # the q half-interval sets intervals
    return sorted(keys | {"inputs"})


def check_own_settings(suite, elements):
    """A tuning scenario that sets, in its own [controllers.NAME] table, a key the candidates choose
    is refused: the tuning would fly the candidate's value in its place, and the author's value would
    be lost without a word. Its other settings (authority, protections, ...) are flown as written."""
    from ..errors import ScenarioError, shown
    from . import scenario

    for entry in suite.entries:
        if entry["part"] != "tuning":
            continue
        sc = scenario.load(entry["source"])
        for e in elements:
            own = [k for k in tuned_keys(e) if k in sc.settings.get(e, {}) and (e, k) not in sc.origins]
            if own:
                k = own[0]
                raise ScenarioError(
                    f"{sc.source}: controllers.{e}.{k} = {shown(sc.settings[e][k])}: a tuning scenario "
                    f"(part = \"tuning\" in {suite.source}) may not set what the tuning chooses for {e} "
                    f"({', '.join(tuned_keys(e))}); remove it from the scenario, or mark the scenario "
                    "part = \"held_out\"")


def _settings_for(task, raw):
    """The candidate's settings for this task's scenario (the q interval on the scenario's Vt one)."""
    from ..control.element import default_interval
    from . import scenario

    sc = scenario.load(task["source"])
    vt = default_interval("Vt", sc.profile, sc.design_point.speed_kmh)
    s = {k: v for k, v in raw.items() if k not in ("intervals", "q_half_interval_radps")}
    s["intervals"] = [vt, [-raw["q_half_interval_radps"], raw["q_half_interval_radps"]]]
    s["inputs"] = ["Vt", "q"]
    return s


def fly(task):
    """A tuning flight: a suite flight, or a margin check (``task['check']`` = gain or delay)."""
    from ..control.element import element_class
    from . import runner

    # the baseline's reference flight flies the baseline as it is: a candidate's settings are an element's
    settings = {} if task["controller"] == "baseline" else _settings_for(task, task["candidate_settings"])
    task = dict(task, settings=settings)
    if task.get("check") is None:
        rec = SU.fly_task(task)
    else:
        import dataclasses

        rec = {k: task[k] for k in SU.TASK_FIELDS}
        try:
            sc = SU.scenario_of(task)
            dp = SU._design(task["source"])
            base = MG.model_fault(runner.fly(sc, "baseline", dp=dp))
            name = task["controller"]
            st = {k: dict(v) for k, v in sc.settings.items()}
            if task["check"] == "gain":
                st[name] = {**st[name], **MG.scaled({k: st[name][k] for k in element_class(name).LEARNING_RATES},
                                                    element_class(name), MG.TARGET_GAIN)}
            else:
                st[name] = {**st[name], "delay_s": MG.TARGET_DELAY_S}
            bad, why = MG.unstable(runner.fly(dataclasses.replace(sc, settings=st), name, dp=dp),
                                   MG._last_quarter_q_rms(base.timeseries))
            rec.update(status="unstable" if bad else "ok", reason=why)
        except BaseException as exc:  # noqa: B036 an element's own failure: recorded, the other candidates flown
            status, reason = tasks.failure_of(exc, task["controller"], untrimmable=False)
            rec.update(status=status, reason=reason)
    rec["candidate"] = task["candidate"]
    rec["check"] = task.get("check")
    return rec


def valid_check(rec):
    """A margin check's record as :func:`fly` writes it: no flight's metric and no wall_s (it writes
    neither), and a reason where it went unstable, none where it stayed stable."""
    if any(k in rec for k in (*SU.METRICS, "second_pass_over_first_pass", "wall_s")):
        return False
    return bool(rec.get("reason")) == (rec.get("status") != "ok")


def tasks_of(s, element):
    out = []
    base = SU.tasks_of(s, ["baseline"], parts=("tuning",))
    out += [dict(t, key=t["key"] + "/base", candidate="baseline", candidate_settings={"q_half_interval_radps": 0.6},
                 check=None) for t in base]
    for label, raw in candidates(element):
        for t in SU.tasks_of(s, [element], parts=("tuning",)):
            out.append(dict(t, key=f"{t['key']}/{label}", candidate=label, candidate_settings=raw, check=None))
        for t in SU.tasks_of(s, [element], parts=("tuning",)):
            if t["variant"] != "calm":
                continue
            for check in ("gain", "delay"):
                out.append(dict(t, key=f"{t['key']}/{label}/{check}", candidate=label, candidate_settings=raw,
                                check=check))
    return out


def choose(records, element):
    """Per candidate: feasible?, mean and worst RMS ratio on the tuning flights; the choice."""
    import pandas as pd

    from ..errors import RuntimeFault

    flights = [r for r in records if r.get("check") is None]
    base = {(r["scenario"], r["variant"], r["seed"]): r for r in flights if r["candidate"] == "baseline"}
    if base and not any(b.get("status") == "ok" for b in base.values()):
        # nothing to compare with: a choice now would be arbitrary, so none is made
        b = next(iter(base.values()))
        raise RuntimeFault(f"tuning: the baseline's reference flight completed in no tuning scenario (first: "
                           f"{b['scenario']}: {b.get('status')}: {b.get('reason', '')}); no candidate can be judged")
    rows = []
    for label, raw in candidates(element):
        mine = [r for r in flights if r["candidate"] == label]
        ratios, harm = [], []
        for r in mine:
            b = base[(r["scenario"], r["variant"], r["seed"])]
            if b.get("status") != "ok":
                continue
            if r.get("status") != "ok":
                harm.append(f"{r['scenario']}/{r['variant']}/{r['seed']}: {r.get('status')}")
                ratios.append(math.inf)
                continue
            q = r["altitude_error_rms_m"] / b["altitude_error_rms_m"]
            ratios.append(q)
            if q > evaluation.HARM_RATIO:
                harm.append(f"{r['scenario']}/{r['variant']}/{r['seed']}: ratio {q:.3f}")
        checks = [r for r in records if r.get("check") and r["candidate"] == label]
        unstable = [f"{r['scenario']} x{MG.TARGET_GAIN:g} gain" if r["check"] == "gain"
                    else f"{r['scenario']} {MG.TARGET_DELAY_S * 1000:.0f} ms" for r in checks if r["status"] != "ok"]
        finite = [q for q in ratios if math.isfinite(q)]
        rows.append({"candidate": label, **{k: v for k, v in raw.items() if k != "intervals"},
                     "feasible": not harm and not unstable, "mean_ratio": sum(finite) / len(finite) if finite else math.inf,
                     "worst_ratio": max(ratios) if ratios else math.inf, "harm": "; ".join(harm),
                     "margin_failures": "; ".join(unstable)})
    df = pd.DataFrame(rows)
    feas = df[df.feasible]
    if len(feas):
        best = feas.sort_values(["mean_ratio", "worst_ratio"]).iloc[0]
        how = "the lowest mean ratio among the feasible candidates"
    else:
        best = df.sort_values(["worst_ratio", "mean_ratio"]).iloc[0]
        how = "NO candidate is feasible: the lowest worst ratio"
    return df, best, how


def run(suite_name, out_dir, elements=("acrc", "nn"), workers=2, scheduler=None, scheduler_timeout=5.0,
        resume=False, force=False, progress=True):
    """Tune every element by the protocol; return {element: (table, chosen row, how it was chosen)}
    and the flights' records."""
    from .sweep import prepare_folder

    from ..errors import ScenarioError, did_you_mean

    for e in elements:
        if e not in GRID["size"]:
            raise ScenarioError(f"--controllers = {e!r}: the tuning grid covers {', '.join(GRID['size'])} only "
                                f"(their sizes: order, hidden); {did_you_mean(e, GRID['size'])}"
                                "another element is tuned by hand, or by adding its grid here")
    s = SU.load(suite_name)
    if not any(e["part"] == "tuning" for e in s.entries):
        raise ScenarioError(f"{s.source}: scenarios: no scenario has part = \"tuning\", so the tuning has "
                            "nothing to fly; mark the scenarios it may see with part = \"tuning\"")
    SU.check_airframes(s)
    SU.check(s, ["baseline", *elements])     # what run checks, before anything flies (the defaults' settings)
    check_own_settings(s, elements)
    MG.check_no_delay(s, elements, parts=("tuning",), what="tune's delay check")
    from ..outputs.results import out_path

    out = out_path(out_dir)                  # new/../o2 is o2: never taken for absent
    inputs = SU.input_digests(s, elements)    # read once: the spec's fingerprint and each task's check
    spec = {"kind": "acrc-jsb tune", "suite": os.path.abspath(s.source), "elements": list(elements), "grid": {
        k: (v if not isinstance(v, dict) else {e: list(x[1]) for e, x in v.items()}) for k, v in GRID.items()},
        "inputs_sha256": tasks.digest(inputs)}
    tasks.reach(scheduler, scheduler_timeout)
    prepare_folder(out, spec, "tune_spec.json", resume, force, OUTPUTS)
    todo = []
    for e in elements:
        todo += [t for t in tasks_of(s, e) if not (t["candidate"] == "baseline" and e != elements[0])]
    done = tasks.run(todo, fly, tasks.Record(out / "tasks.jsonl"), workers=workers, scheduler=scheduler,
                     inputs=inputs, controllers=elements,
                     valid=lambda r: "status" in r and tasks.finite_or_none(
                         r, SU.METRICS + ("second_pass_over_first_pass", "wall_s"),
                         needed=SU.METRICS if r.get("check") is None else (),
                         statuses=tasks.FLIGHT_STATUSES if r.get("check") is None else tasks.CHECK_STATUSES,
                         fields=SU.RECORD_KEYS + ("candidate", "check"),
                         required=SU.TASK_FIELDS + ("candidate", "check", "status", "reason") +
                         (("wall_s",) if r.get("check") is None else ())) and (      # (a check times nothing)
                         r.get("check") is None or valid_check(r)),
                     scheduler_timeout=scheduler_timeout, progress=progress, what="tuning flights",
                     resume=resume)
    records = [done[t["key"]] for t in todo]
    result, frames = {}, []
    for e in elements:
        df, best, how = choose(records, e)
        df.insert(0, "element", e)
        frames.append(df)
        result[e] = (df, best, how)
    import pandas as pd

    from ..outputs.results import replace_file, replace_text

    table = pd.concat(frames)

    def write():
        replace_file(out / "candidates.csv", lambda tmp: table.to_csv(tmp, index=False, float_format="%.6g"))
        replace_text(out / "tuning.md", markdown(result, s))
        replace_text(out / "tuned.toml", tuned_toml(result, s))
    tasks.write_whole(write)
    return result, records


def shipped_settings(element, best, suite):
    """The chosen candidate as the settings a profile ships (TOML values; Vt's interval the profile's)."""
    from ..control.element import default_interval
    from . import scenario

    sc = scenario.load(suite.entries[0]["source"])
    vt = default_interval("Vt", sc.profile, sc.design_point.speed_kmh)
    size_key = GRID["size"][element][0]
    qh = float(best["q_half_interval_radps"])
    out = {size_key: int(best[size_key]), "k_obs": float(best["k_obs"]), "intervals": [vt, [-qh, qh]]}
    if element == "acrc":
        g = float(best["gamma"][0]) if isinstance(best["gamma"], list) else float(best["gamma"])
        out["gamma"] = [g, g]
    else:
        out["gamma_w"] = float(best["gamma_w"])
        out["gamma_v"] = float(best["gamma_v"])
    return out


def tuned_toml(result, suite):
    lines = [f"# written by acrc-jsb tune on suite {suite.name}: the chosen candidates, as a profile ships them", ""]
    for e, (_, best, how) in result.items():
        lines.append(f"[retrofit.{e}]   # {how}: {best['candidate']}")
        for k, v in shipped_settings(e, best, suite).items():
            lines.append(f"{k} = {v!r}".replace("'", '"'))
        lines.append("")
    return "\n".join(lines)


def markdown(result, suite):
    lines = [f"# Tuning on suite {suite.name}", "",
             "One protocol and one budget for both elements (acrc_jsb/studies/tuning.py): "
             f"{len(candidates('acrc'))} candidates each, flown on the tuning part of the suite (every variant and "
             f"seed) and checked at {MG.TARGET_GAIN:g} times their learning rates and with a "
             f"{MG.TARGET_DELAY_S * 1000:.0f} ms delay on their increment.", ""]
    for e, (df, best, how) in result.items():
        lines += [f"## {e}: chosen {best['candidate']} ({how})", "",
                  f"{int(df.feasible.sum())} of {len(df)} candidates feasible. Mean RMS ratio {best['mean_ratio']:.3f}, "
                  f"worst {best['worst_ratio']:.3f} on the tuning flights.", "",
                  "| candidate | feasible | mean ratio | worst ratio | harm | margin failures |",
                  "| --- | --- | --- | --- | --- | --- |"]
        for r in df.sort_values("mean_ratio").itertuples():
            lines.append(f"| {r.candidate} | {'yes' if r.feasible else 'no'} | {r.mean_ratio:.3f} | {r.worst_ratio:.3f} | "
                         f"{(r.harm or '')[:80]} | {(r.margin_failures or '')[:80]} |")
        lines.append("")
    return "\n".join(lines) + "\n"
