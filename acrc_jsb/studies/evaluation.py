"""``acrc-jsb evaluate``: a suite flown by every controller, and the verdicts: does a retrofit help,
and does it do harm?

Do no harm, the first property of a retrofit: wherever the baseline completes a flight, each
retrofit must complete it too (not diverge, not fail) with an altitude-error RMS at most
:data:`HARM_RATIO` times the baseline's. :func:`verdicts` checks every flight of the suite; a
single flight that breaks it is harm.

Outputs in ``DIR``: ``tasks.jsonl`` (the record, resumable), ``suite.json`` (what was asked),
``summary.csv`` (one row per task, with each flight's ratio to the baseline's), ``summary.md`` (a
table per scenario and the verdicts) and ``suite.png`` (the controllers across the suite).
"""
from __future__ import annotations

import math
import os

import numpy as np

from . import suite as SU
from . import tasks

HARM_RATIO = 1.05
COLUMNS = ("scenario", "part", "variant", "seed", "controller", "status", *SU.METRICS, "second_pass_over_first_pass",
           "ratio_to_baseline", "reason", "wall_s")
OUTPUTS = ("tasks.jsonl", "suite.json", "summary.csv", "summary.md", "suite.png")


def table(records):
    """The records as one DataFrame, with each flight's RMS over the baseline's same flight."""
    df = tasks.frame(records, SU.RECORD_KEYS)
    for c in COLUMNS:
        if c not in df:
            df[c] = np.nan
    base = df[df.controller == "baseline"].set_index(["scenario", "variant", "seed"])
    ok_base = base[base.status == "ok"]["altitude_error_rms_m"]

    def ratio(row):
        k = (row.scenario, row.variant, row.seed)
        if row.status != "ok" or k not in ok_base.index or not ok_base.loc[k] > 0:   # (an RMS of 0: no flight's)
            return np.nan
        with np.errstate(over="ignore"):         # an RMS so small (a record's) that no ratio is finite: none
            r = float(row.altitude_error_rms_m) / float(ok_base.loc[k])
        return r if math.isfinite(r) else np.nan
    df["ratio_to_baseline"] = df.apply(ratio, axis=1)
    return df[list(COLUMNS)].sort_values(["scenario", "variant", "seed", "controller"]).reset_index(drop=True)


def verdicts(df, controllers=None):
    """Per controller: {"harm": bool, "flights", "completed_where_baseline_did", "diverged", "failed",
    "worst_ratio", "worst_flight", "median_ratio", "mean_ratio", "better_than_baseline"}.

    A flight the baseline does not complete judges no one; a retrofit that does not complete a
    flight the baseline completes, or exceeds :data:`HARM_RATIO` of its RMS, does harm.
    """
    base = df[df.controller == "baseline"].set_index(["scenario", "variant", "seed"]).status
    out = {}
    for c in controllers or sorted(set(df.controller) - {"baseline"}):
        sub = df[df.controller == c]
        judged = sub[[base.get((r.scenario, r.variant, r.seed)) == "ok" for r in sub.itertuples()]]
        bad = judged[judged.status != "ok"]
        ratios = judged.ratio_to_baseline.dropna()
        worst = judged.loc[ratios.idxmax()] if len(ratios) else None
        harm = len(bad) > 0 or (len(ratios) and ratios.max() > HARM_RATIO)
        out[c] = {"harm": bool(harm), "flights": int(len(judged)), "completed": int(len(judged) - len(bad)),
                  "diverged": int((judged.status == "diverged").sum()), "failed": int((judged.status == "failed").sum()),
                  "worst_ratio": float(ratios.max()) if len(ratios) else math.nan,
                  "worst_flight": (f"{worst.scenario}/{worst.variant}/seed {worst.seed}" if worst is not None else ""),
                  "median_ratio": float(ratios.median()) if len(ratios) else math.nan,
                  "mean_ratio": float(ratios.mean()) if len(ratios) else math.nan,
                  "better_than_baseline": int((ratios < 1.0).sum()),
                  "not_completed": [f"{r.scenario}/{r.variant}/seed {r.seed}: {r.status}: {r.reason}"
                                    for r in bad.itertuples()]}
    return out


def worst_text(r):
    """The verdict's worst ratio and its flight, or why there is none."""
    if not r["flights"]:
        return "none (the baseline completed no flight, so nothing is judged)"
    if math.isnan(r["worst_ratio"]):
        return "none (no flight completed by both)"
    return f"{r['worst_ratio']:.3f} ({r['worst_flight']})"


def median_text(r):
    return "-" if math.isnan(r["median_ratio"]) else f"{r['median_ratio']:.3f}"


def markdown(df, suite, controllers):
    lines = [f"# Suite {suite.name}", "", suite.description, "",
             f"Altitude-error RMS [m] per flight, and each retrofit's over the baseline's (do no harm: every "
             f"flight the baseline completes, completed, at most {HARM_RATIO:g} times its RMS).", ""]
    v = verdicts(df, [c for c in controllers if c != "baseline"])
    lines += ["## Verdicts", ""]
    lines += ["No retrofit was judged: only the baseline flew.", ""] if not v else \
        ["| controller | do no harm | flights judged | not completed | worst ratio (flight) | "
         "median ratio | better than the baseline |", "| --- | --- | --- | --- | --- | --- | --- |"]
    for c, r in v.items():
        lines.append(f"| {c} | {'**harm**' if r['harm'] else 'no harm'} | {r['flights']} | "
                     f"{r['flights'] - r['completed']} | {worst_text(r)} | "
                     f"{median_text(r)} | {r['better_than_baseline']} of {r['flights']} |")
    for c, r in v.items():
        for why in r["not_completed"]:
            lines.append(f"- {c}: {why}")
    lines.append("")
    for name, sub in df.groupby("scenario", sort=False):
        part = sub.part.iloc[0]
        lines += [f"## {name} ({part})", "", "| variant | seed | " + " | ".join(controllers) + " |",
                  "| --- | --- | " + " | ".join("---" for _ in controllers) + " |"]
        for (variant, seed), g in sub.groupby(["variant", "seed"]):
            cells = []
            for c in controllers:
                row = g[g.controller == c]
                if not len(row):
                    cells.append("-")
                    continue
                row = row.iloc[0]
                if row.status != "ok":
                    cells.append(f"{row.status}")
                elif c == "baseline":
                    cells.append(f"{row.altitude_error_rms_m:.3f}")
                elif math.isnan(row.ratio_to_baseline):      # the baseline did not complete this flight
                    cells.append(f"{row.altitude_error_rms_m:.3f} (no ratio: the baseline did not complete)")
                else:
                    cells.append(f"{row.altitude_error_rms_m:.3f} ({row.ratio_to_baseline:.3f})")
            lines.append(f"| {variant} | {seed} | " + " | ".join(cells) + " |")
        passes = sub.dropna(subset=["second_pass_over_first_pass"])
        if len(passes):
            lines.append("")
            lines.append("Second pass over first (altitude-error RMS; below 1: it remembered): " + ", ".join(
                f"{c} {passes[passes.controller == c].second_pass_over_first_pass.median():.3f}"
                for c in controllers if len(passes[passes.controller == c])))
        lines.append("")
    return "\n".join(lines) + "\n"


def write_outputs(out, records, suite, controllers, plots=True):
    """summary.csv, summary.md and, with ``plots``, suite.png (without, one of an earlier study in
    the folder is removed: it would show other numbers)."""
    from ..outputs.results import replace_figure, replace_file, replace_text

    df = table(records)
    replace_file(out / "summary.csv", lambda tmp: df.to_csv(tmp, index=False, float_format="%.6g"))
    replace_text(out / "summary.md", markdown(df, suite, controllers))
    if not plots:
        (out / "suite.png").unlink(missing_ok=True)
        return df
    from ..outputs import plotting

    fig = plotting.suite_figure(df, controllers, HARM_RATIO, title=f"suite {suite.name}")
    replace_figure(out / "suite.png", fig)
    plotting.close(fig)
    return df


def run(suite_name, out_dir, controllers=("baseline", "acrc", "nn"), workers=2, scheduler=None,
        scheduler_timeout=5.0, resume=False, force=False, progress=True, parts=SU.PARTS, settings=None,
        plots=True):
    """Fly (or finish flying) a suite; return (DataFrame of the tasks, verdicts)."""
    from .sweep import prepare_folder

    s = SU.load(suite_name)
    controllers = list(controllers)
    if "baseline" not in controllers:
        controllers = ["baseline", *controllers]          # the reference every verdict needs
    settings = SU.check(s, controllers, settings)    # as validated: [1, 2] and [1.0, 2.0] are one study
    from ..outputs.results import out_path

    out = out_path(out_dir)                  # new/../o2 is o2: never taken for absent
    inputs = SU.input_digests(s, controllers)    # read once: the spec's fingerprint and each task's check
    spec = {"kind": "acrc-jsb evaluate", "suite": os.path.abspath(s.source), "controllers": controllers, "parts": list(parts),
            "settings": settings or {}, "inputs_sha256": tasks.digest(inputs)}
    tasks.reach(scheduler, scheduler_timeout)
    prepare_folder(out, spec, "suite.json", resume, force, OUTPUTS)
    todo = SU.tasks_of(s, controllers, parts, settings=settings)
    done = tasks.run(todo, SU.fly_task, tasks.Record(out / "tasks.jsonl"), workers=workers, scheduler=scheduler,
                     inputs=inputs, controllers=controllers,
                     valid=lambda r: "status" in r and tasks.finite_or_none(
                         r, SU.METRICS + ("second_pass_over_first_pass", "wall_s"), needed=SU.METRICS,
                         fields=SU.RECORD_KEYS, required=SU.TASK_FIELDS + tasks.RECORD_FIELDS),
                     scheduler_timeout=scheduler_timeout, progress=progress, what="flights", resume=resume)
    records = [done[t["key"]] for t in todo]
    df = tasks.write_whole(lambda: write_outputs(out, records, s, controllers, plots))
    return df, verdicts(df, [c for c in controllers if c != "baseline"])
