"""Envelope sweeps: every cell of an altitude x speed grid, per controller and seed, as a Dask task.

``acrc-jsb sweep --scenario case1 --altitude-m 200:3500:8 --speed-kmh 90:130:5`` flies the scenario
with its initial condition (and its commands' reference) moved to each grid point, everything else
as the scenario says (design point, baseline, retrofit, disturbances, faults). Tasks run on a local
Dask cluster of worker processes, or on an existing cluster given its scheduler address.

Every finished cell is appended at once to ``DIR/cells.jsonl`` (:class:`acrc_jsb.studies.tasks.Record`:
one JSON object a line, flushed and synced), so an interrupted sweep resumed with ``--resume``
loses no finished cell and repeats none.
At the end the cells become ``DIR/sweep.csv`` (one row per cell, controller and seed), heat maps
and ``DIR/worst.md``.
"""
from __future__ import annotations

import dataclasses
import fnmatch
import functools
import glob
import json
import math
import os
import shutil
import sys
import time
from pathlib import Path
from functools import lru_cache

import numpy as np

from . import tasks
from .. import schema as S
from ..errors import OutputError, ScenarioError

METRIC_KEYS = ("altitude_error_rms_m", "altitude_error_max_abs_m", "altitude_error_final_abs_m",
               "airspeed_max_dev_kmh", "alpha_max_dev_deg")
CELL_FIELDS = ("key", "altitude_m", "speed_kmh", "controller", "seed")   # a cell's, in its record
RECORD_KEYS = CELL_FIELDS + tasks.RECORD_FIELDS + METRIC_KEYS           # all a cell's record holds


# At most this many flights in one sweep: 20 000 flights of 80 s are about an hour on two workers;
# a grid beyond it is a typo (a step of 0.1 km/h) more often than a plan.
MAX_FLIGHTS = 20000


def parse_grid(text, field):
    """``lo:hi:n`` -> n evenly spaced values (n = 1 gives lo)."""
    parts = text.split(":")
    try:
        if len(parts) != 3 or "_" in text or not text.isascii():   # 3_0 would be read as 30
            raise ValueError
        lo, hi, n = float(parts[0]), float(parts[1]), int(parts[2])
    except ValueError:
        raise ScenarioError(f"{field} = {text!r}: give lo:hi:n, for example 200:3500:8") from None
    from ..errors import SMALLEST_FLOAT, reads_as_zero

    tiny = next((p for p in parts[:2] if reads_as_zero(p)), None)
    if tiny is not None:                 # 1e-400: said as given, not flown as 0
        raise ScenarioError(f"{field} = {text!r}: {tiny} is so small that it reads as 0 (below the smallest float, "
                            f"about {SMALLEST_FLOAT:.1e}); give it as 0, or the number meant")
    if not (math.isfinite(lo) and math.isfinite(hi)):
        raise ScenarioError(f"{field} = {text!r}: lo and hi must be finite")
    fine = next((p for p, v in zip(parts, (lo, hi)) if not S.within_rounding(round(v, GRID_DECIMALS), v)), None)
    if fine is not None:                 # flown as written, or refused: never rounded in silence
        raise ScenarioError(f"{field} = {text!r}: {fine} is finer than a grid point is flown "
                            f"({GRID_DECIMALS} decimals); give it to {GRID_DECIMALS} decimals at most")
    if n < 1 or n > 200 or hi < lo:
        raise ScenarioError(f"{field} = {text!r}: need lo <= hi and 1 <= n <= 200")
    if n == 1 and hi != lo:
        raise ScenarioError(f"{field} = {text!r}: n = 1 flies lo only; give {parts[0]}:{parts[0]}:1, or n of 2 or more")
    # a cell is recorded under its key: points closer than the key's resolution would share one.
    # Judged as written, within a float's rounding of the difference (1000.001 - 1000 is 0.00099999999997...)
    if n > 1 and (hi - lo) / (n - 1) < KEY_RESOLUTION - S.STEP_ULPS * math.ulp(max(abs(lo), abs(hi))):
        raise ScenarioError(f"{field} = {text!r}: points {(hi - lo) / (n - 1):g} apart; they must be at least "
                            f"{KEY_RESOLUTION:g} apart (lo < hi for n > 1)")
    points = [round(float(v), GRID_DECIMALS) for v in np.linspace(lo, hi, n)]     # (lo and hi: as written)
    if len({f"{v:.3f}" for v in points}) < n:      # (the key's own rounding: never two cells under one)
        raise ScenarioError(f"{field} = {text!r}: points {(hi - lo) / (n - 1):g} apart round to one record key "
                            f"({KEY_RESOLUTION:g} of a metre or km/h); give them further apart")
    return points


KEY_RESOLUTION = 0.001          # the cell key's resolution, in m and in km/h (three decimals)
GRID_DECIMALS = 6               # a grid point is flown to six decimals (lo and hi must be written so)


def distinct_labels(values):
    """Tick labels of a heat map's rows or columns, to the fewest decimals that tell every one
    apart (200 and 671 m to none; 1000 and 1000.002 m, two cells, to three, not both '1000')."""
    for digits in range(7):
        labels = [f"{v:.{digits}f}" for v in values]
        if len(set(labels)) == len(labels):
            return labels
    return [S.number_text(v) for v in values]


def cell_key(alt, spd, controller, seed):
    return f"h{alt:.3f}_v{spd:.3f}_{controller}_s{seed}"


def cells(altitudes, speeds, controllers, seeds):
    return [dict(altitude_m=a, speed_kmh=v, controller=c, seed=s, key=cell_key(a, v, c, s))
            for a in altitudes for v in speeds for c in controllers for s in range(seeds)]


def _seeded(sc, seed, controller):
    """The scenario with every random thing shifted by the cell's seed: turbulence, sensor noise, and
    the controller's own ``seed`` setting where its element has one (the network's random start)."""
    from . import runner

    if seed == 0:
        return sc
    cond = sc.conditions
    turb = dict(cond.turbulence, seed=int(cond.turbulence.get("seed", 0)) + seed) if cond.turbulence else None
    noise = dict(cond.sensor_noise, seed=int(cond.sensor_noise.get("seed", 0)) + seed) if cond.sensor_noise else None
    sc = dataclasses.replace(sc, conditions=dataclasses.replace(cond, turbulence=turb, sensor_noise=noise))
    if controller == "baseline":
        return sc
    from ..control.element import acts

    cls, own, _ = runner.element_settings(sc, controller)
    return runner.with_settings(sc, {controller: {"seed": own["seed"] + seed}}) if acts(cls, own, "seed") else sc


def _design(source, aircraft, aircraft_dir, controllers):
    from .suite import files_key

    key = files_key(source, controllers=controllers, aircraft=aircraft, start_moved=True, aircraft_dir=aircraft_dir)
    return _design_of(source, aircraft, aircraft_dir, controllers, key)


@lru_cache(maxsize=8)
def _design_of(source, aircraft, aircraft_dir, controllers, key):
    """The design point of a sweep's scenario, once per ``key`` (:func:`acrc_jsb.studies.suite.files_key`:
    its files' bytes)."""
    from . import runner, scenario

    return runner.design_point(scenario.load(source, controllers=controllers, aircraft=aircraft, start_moved=True,
                                             aircraft_dir=aircraft_dir))


def cell_scenario(sc, altitude_m, speed_kmh):
    """The scenario flown from a cell of the grid: its start there, its commands moved with it."""
    ini = sc.initial
    dh = altitude_m - ini.altitude_m
    return dataclasses.replace(
        sc, initial=dataclasses.replace(ini, altitude_m=altitude_m, speed_kmh=speed_kmh),
        commands=tuple(dataclasses.replace(c, altitude_m=None if c.altitude_m is None else c.altitude_m + dh,
                                           speed_kmh=None if c.speed_kmh is None else
                                           c.speed_kmh * speed_kmh / ini.speed_kmh)
                       for c in sc.commands))


def turbulence_warnings(sc, altitudes, speeds):
    """The scenario's turbulence judged where the sweep flies it, in its cells (each cell's start and
    its commands moved with it), not at the scenario's own start (loaded with ``start_moved``):
    refused where it has no intensity in any cell, warned of where it acts only in part."""
    from . import scenario

    flights = [scenario.flown_altitudes_m(c.initial, c.commands)
               for c in (cell_scenario(sc, a, speeds[0]) for a in altitudes)]
    return scenario.turbulence_judged(sc.source, sc.conditions.turbulence, flights, None,
                                      edges=(min(altitudes), max(altitudes)))


def check_seeds(sc, controllers, seeds):
    """``--seeds`` shifts every seed of the scenario (turbulence, sensor noise, an element's own) by
    the cell's: the last cell's must be seeds too, and an element's shifted seed an integer."""
    from . import runner
    from ..control.element import acts
    from ..errors import text_of
    from ..sim import disturbances as DS

    last = seeds - 1
    if last < 1:
        return
    cond = sc.conditions
    for name, table in (("turbulence", cond.turbulence), ("sensor_noise", cond.sensor_noise)):
        if table and int(table.get("seed", 0)) + last > DS.SEED["hi"]:
            raise ScenarioError(f"--seeds = {seeds}: {sc.source}: disturbances.{name}.seed = {table.get('seed', 0)} "
                                f"is shifted to {int(table.get('seed', 0)) + last} in the last cells: allowed up to "
                                f"{DS.SEED['hi']}; lower the seed or --seeds")
    for c in controllers:
        if c == "baseline":
            continue
        cls, own, _ = runner.element_settings(sc, c)
        if "seed" not in own or not acts(cls, own, "seed"):
            continue
        if not isinstance(own["seed"], int) or isinstance(own["seed"], bool):
            raise ScenarioError(f"--seeds = {seeds}: {sc.source}: controllers.{c}.seed = {own['seed']!r}: --seeds "
                                "shifts an element's integer seed, and this one is not an integer; give --seeds 1")
        try:
            _seeded(sc, last, c)
        except ScenarioError as exc:
            raise ScenarioError(f"--seeds = {seeds}: in the last cells {text_of(exc)}; lower the seed or --seeds") \
                from None


def check_before_flying(sc, altitudes, speeds, controllers, dp, seeds=1):
    """What ``acrc-jsb run`` checks before anything flies, for every cell at once: the faults on this
    aircraft (their properties, the payload a mass change takes off), the baseline's gains over
    the profile's, and an element that would never act in any cell (its airspeed protection above
    the fastest cell's airspeeds, a delay beyond the flight). A cell that does not trim is a
    result of the sweep (its map of the envelope), not bad input."""
    from . import runner
    from ..sim import disturbances as DS

    _check_moved_commands(sc, altitudes, speeds)
    sim = runner.Simulator(sc.aircraft, sc.aircraft_dir, sc.dt_s)
    DS.check(sim, sc.conditions, sc.source)
    runner.check_controllers(cell_scenario(sc, altitudes[0], max(speeds)), controllers, dp, None, flown=controllers)
    check_seeds(sc, controllers, seeds)


def _check_moved_commands(sc, altitudes, speeds):
    """A cell moves the scenario's commands with its start (:func:`cell_scenario`): in the lowest,
    highest, slowest and fastest cells every one must still be a command ``run`` would take."""
    from . import scenario as SC

    for alt, flag in ((min(altitudes), "--altitude-m"), (max(altitudes), "--altitude-m")):
        for spd, sflag in ((min(speeds), "--speed-kmh"), (max(speeds), "--speed-kmh")):
            moved = cell_scenario(sc, alt, spd)
            for j, c in enumerate(moved.commands):
                for key, value, by in (("altitude_m", c.altitude_m, flag), ("speed_kmh", c.speed_kmh, sflag)):
                    if value is None:
                        continue
                    try:
                        SC.COMMAND.fields[key].check(value)
                    except S.Invalid as exc:
                        raise ScenarioError(f"{by}: the cell at {alt:g} m and {spd:g} km/h moves {sc.source}'s "
                                            f"commands[{j}] to {key} = {value:g}, which is not allowed: {exc}; "
                                            "narrow the grid or change the step") from None


def moved_command_warnings(sc, altitudes, speeds):
    """The warning ``run`` gives for a command outside the envelope, for the commands as the grid's
    lowest, highest, slowest and fastest cells move them (each command once, at its worst cell). A
    command moved out of what ``run`` takes at all is the error of :func:`_check_moved_commands`."""
    _check_moved_commands(sc, altitudes, speeds)
    env, out = sc.profile["envelope"], {}
    for alt in (min(altitudes), max(altitudes)):
        for spd in (min(speeds), max(speeds)):
            for j, c in enumerate(cell_scenario(sc, alt, spd).commands):
                for key, value, (lo, hi), unit in (("altitude", c.altitude_m, env["altitude_m"], "m"),
                                                   ("airspeed", c.speed_kmh, env["speed_kmh"], "km/h")):
                    if value is not None and not lo <= value <= hi and (j, key) not in out:
                        out[(j, key)] = (f"{sc.source}: commands[{j}]: in the cell at {alt:g} m and {spd:g} km/h, "
                                         f"the {key} {value:g} {unit} is outside {sc.aircraft}'s envelope "
                                         f"[{S.number_text(lo)}, {S.number_text(hi)}] {unit}: a flight that reaches "
                                         "it ends as diverged")
    return list(out.values())


def run_cell(source, aircraft, aircraft_dir, cell, controllers=None):
    """Fly one cell; return its record (never raises for a flight that cannot be flown).

    ``controllers``: the sweep's (a tuple), with which the scenario is loaded as the command line
    loaded it (None: the scenario's own)."""
    from . import runner, scenario
    from ..outputs.metrics import summarize

    t0 = time.perf_counter()
    rec = {k: cell[k] for k in CELL_FIELDS}
    try:
        sc = scenario.load(source, controllers=controllers, aircraft=aircraft, aircraft_dir=aircraft_dir,
                           start_moved=True)
        sc = _seeded(cell_scenario(sc, cell["altitude_m"], cell["speed_kmh"]), int(cell["seed"]), cell["controller"])
        r = runner.fly(sc, cell["controller"], dp=_design(source, aircraft, aircraft_dir, controllers))
        rec["status"] = r.status
        rec["reason"] = r.reason
        if len(r.timeseries):
            m = summarize(r.timeseries)
            rec.update({k: m[k] for k in METRIC_KEYS})
    except BaseException as exc:  # noqa: B036 an element's own failure (its sys.exit() too): recorded, the other cells flown
        rec["status"], rec["reason"] = tasks.failure_of(exc, cell["controller"])
    rec["wall_s"] = round(time.perf_counter() - t0, 3)
    return rec


Record = tasks.Record


def run(source, out_dir, altitudes, speeds, controllers, seeds=1, workers=2, scheduler=None, resume=False,
        force=False, aircraft=None, aircraft_dir=None, progress=True, scheduler_timeout=5.0):
    """Run (or resume) a sweep; return the list of records of every cell."""
    from ..outputs.results import out_path

    out = out_path(out_dir)                  # new/../o2 is o2: never taken for absent
    rec = Record(out / "cells.jsonl")
    from ..sim import airframe as AF
    from . import scenario as SC

    sc = SC.load(source, controllers=tuple(controllers), aircraft=aircraft, aircraft_dir=aircraft_dir,
                 start_moved=True)
    af = AF.find(sc.aircraft, sc.aircraft_dir)
    from ..control.element import module_files

    # read once: the spec's and each task's; a plug-in element's module is an input as the files are
    inputs = tasks.file_digests([sc.source, *AF.model_files(af), *module_files(controllers)])
    # absolute paths: the same file however it was named, and one a worker elsewhere reads
    source = os.path.abspath(sc.source)
    aircraft_dir = None if aircraft_dir is None else os.path.abspath(aircraft_dir)
    spec = {"kind": "acrc-jsb sweep", "scenario": source, "aircraft": None if aircraft == sc.own_aircraft else aircraft,   # (its own: as not given)
            "aircraft_dir": os.path.abspath(af.aircraft_dir), "altitudes_m": altitudes, "speeds_kmh": speeds,
            "controllers": list(controllers), "seeds": seeds, "inputs_sha256": tasks.digest(inputs)}
    check_before_flying(sc, altitudes, speeds, controllers, _design(source, aircraft, aircraft_dir, tuple(controllers)),
                        seeds)
    tasks.reach(scheduler, scheduler_timeout)
    if force and out.is_dir():           # a heat map the new sweep draws that the old one did not: the user's
        old = set(old_outputs(out))
        for stem in heatmap_stems(controllers):
            name = f"{stem}.png"
            if (out / name).exists() and not any(fnmatch.fnmatchcase(name, pattern) for pattern in old):
                raise OutputError(f"{out / name}: --force: the sweep in this folder did not draw it, and this one "
                                  "would replace it; move it away or give another --out (nothing was run)")
    drawn = tuple(glob.escape(f"{stem}.png") for stem in heatmap_stems(controllers))   # what a resume writes too
    prepare_folder(out, spec, "sweep.json", resume, force, old_outputs(out) if force else OUTPUTS + drawn,
                   parts=old_outputs(out))
    todo_all = cells(altitudes, speeds, controllers, seeds)
    fly_cell = functools.partial(_cell_task, source, aircraft, aircraft_dir, tuple(controllers))
    done = tasks.run(todo_all, fly_cell, rec, workers=workers, scheduler=scheduler, scheduler_timeout=scheduler_timeout,
                     inputs=inputs, controllers=controllers,
                     valid=lambda r: "status" in r and tasks.finite_or_none(r, METRIC_KEYS + ("wall_s",),
                                                                             needed=METRIC_KEYS, fields=RECORD_KEYS,
                                                                             required=CELL_FIELDS + tasks.RECORD_FIELDS),
                     progress=progress, what="flights", resume=resume)     # (a cell flies each controller and seed)
    records = [done[c["key"]] for c in todo_all]
    tasks.write_whole(lambda: write_outputs(out, records, altitudes, speeds, controllers))
    return records


# what a sweep writes, besides the heat maps (:func:`heatmap_stems`): removed by --force
OUTPUTS = ("cells.jsonl", "sweep.json", "sweep.csv", "worst.md")


def heatmap_stems(controllers):
    """The names (without .png) of the heat maps a sweep of ``controllers`` draws."""
    stems = [f"heatmap_rms_{c}" for c in controllers]
    if "acrc" in controllers:
        stems += [f"heatmap_acrc_vs_{other}" for other in ("baseline", "nn") if other in controllers]
    return stems


def old_outputs(out):
    """What ``--force`` removes from the sweep in ``out``: its files and the heat maps of the
    controllers its sweep.json names, exactly (a user's heatmap_holiday.png beside them was
    removed by a heatmap_*.png); where sweep.json cannot be read, any heat map a sweep's names
    could be."""
    from ..outputs.results import read_json

    old = read_json(Path(out) / "sweep.json")
    old = old.get("controllers") if isinstance(old, dict) else None
    if isinstance(old, list) and all(isinstance(c, str) for c in old):
        return OUTPUTS + tuple(glob.escape(f"{s}.png") for s in heatmap_stems(old))
    return OUTPUTS + ("heatmap_rms_*.png", "heatmap_acrc_vs_baseline.png", "heatmap_acrc_vs_nn.png")


def _cell_task(source, aircraft, aircraft_dir, controllers, cell):
    return run_cell(source, aircraft, aircraft_dir, cell, controllers)


def prepare_folder(out, spec, spec_name, resume, force, outputs, parts=None, force_also=()):
    """The output folder of a resumable study: new, resumed (the same spec) or started again.

    ``spec`` is what defines the study (written to ``spec_name``); resuming a folder that holds
    another study, or one whose spec cannot be read, is a one-line error; ``force`` removes every
    output the study writes (``outputs``, glob patterns) and nothing else, and only in a folder this
    tool wrote (its marker). The folder is locked for this process's life: a second study into it,
    resumed or not, is refused while this one runs. Nothing is created before every check passed.
    A file of ``parts`` (glob patterns, by default ``outputs``) that a study killed as it wrote it
    left half-written (:func:`acrc_jsb.outputs.results.replace_file`'s temporary name) is removed.
    """
    from ..outputs import results as R

    try:
        return _prepare(R, R.out_path(out), spec, spec_name, resume, force, outputs,
                        outputs if parts is None else parts, force_also)
    except OSError as exc:                   # the path that failed (a parent that could not be made, ...)
        raise OutputError(f"{exc.filename or out}: --out = {str(out)!r}: cannot be written: "
                          f"{R.cannot_write_words(exc.filename or out, exc)} (nothing was run)") from None


def _spec_missing(R, out, spec_name, kind):
    """Why a folder without its spec is no study to finish or replace, as its marker tells it: one
    whose marker names this very kind of study lost its spec (deleted, or never written whole)."""
    if R.written_by_us(out):
        return (f"its {R.MARKER} says {kind!r}, but its {spec_name}, which says which study it holds, is missing "
                "(removed, or never written)")
    return f"this folder was not written by this command ({spec_name} is missing)"


def _prepare(R, out, spec, spec_name, resume, force, outputs, parts, force_also=()):
    spec_path = out / spec_name
    # the code it was begun with is part of it: another acrc-jsb version would finish it with other numbers
    spec = json.loads(R.dumps({**spec, "code_sha256": tasks.code_digest()}))   # as written and read back
    R.check_name(out)
    if str(out) in ("", ".", "/") or out.name in ("", ".", ".."):
        raise OutputError(f"{out}: --out = {str(out)!r}: give a folder of its own (not '.', '..' or '/')")
    if out.is_symlink():                     # never written, resumed or cleared through a link
        raise OutputError(f"{out}: --out = {str(out)!r}: {R.link_words(out)} (nothing was run)")
    R.refuse_dangling_parent(out, out)
    if out.exists() and not out.is_dir():
        raise OutputError(f"{out}: --out = {str(out)!r}: is {R._what_is(out)}; give a folder")
    if out.is_dir():                         # its records, marker and tables are renamed into place there
        R.check_parent(out, out)
    if out.exists() and not (resume or force):
        kind_there = R.marker_kind(out) if R.written_by_us(out) else None
        if kind_there is not None and kind_there != spec.get("kind", "study"):
            raise OutputError(f"{out}: --out = {str(out)!r}: already exists and holds an acrc-jsb "
                              f"{str(kind_there).replace('acrc-jsb ', '')}, which this command neither finishes nor "
                              "replaces; give another --out (nothing was run)")
        if not R.written_by_us(out) and any(out.iterdir()):
            odd = R.marker_not_a_file(out)
            raise OutputError(f"{out}: --out = {str(out)!r}: already exists and was not written by acrc-jsb ("
                              f"{f'its {R.MARKER} is {odd}, not the marker file this tool writes' if odd else f'no {R.MARKER} in it'}"
                              "), so it is neither finished nor replaced; give another --out (nothing was run)")
        raise OutputError(f"{out}: --out = {str(out)!r}: already exists; pass --resume to finish it or "
                          "--force to start again (nothing was run)")
    if out.exists() and spec_path.exists() and not spec_path.is_file():
        raise OutputError(f"{spec_path}: is not a file; give a new --out")
    kind = spec.get("kind", "study")
    odd = R.marker_not_a_file(out) if (resume or force) and out.is_dir() else None
    if odd:
        raise OutputError(f"{out / R.MARKER}: --{'resume' if resume else 'force'}: is {odd}, not the marker file this "
                          "tool writes, so nothing in the folder is used or removed; give a new --out")
    if (resume or force) and out.is_dir() and R.written_by_us(out) and R.marker_kind(out) != kind:
        found = R.marker_kind(out)
        raise OutputError(f"{out / R.MARKER}: --{'resume' if resume else 'force'}: this folder's marker says "
                          f"{'it holds ' + repr(found) if isinstance(found, str) else 'nothing this tool wrote (it cannot be read)'}"
                          f", not {kind!r}, so nothing in it is used or removed; give a new --out")
    # what the study would read, append to, replace or remove: its own files only (a user's link there,
    # symbolic or hard, is the user's; on --resume, a file that cannot be renamed over is found now)
    if (resume or force) and out.is_dir():
        for pattern in (*outputs, spec_name, R.MARKER):
            for p in sorted(out.glob(pattern)):
                what = ("a symbolic link to no file" if p.is_symlink() and not p.is_file() else R._linked(p)
                        or ("" if p.is_file() else "a folder" if p.is_dir() else R._what_is(p)))
                if what:
                    raise OutputError(f"{p}: --{'resume' if resume else 'force'}: is {what}, not a file this study "
                                      "writes, so nothing in the folder is used or removed; give a new --out")
                flag = R.unchangeable(p) if resume else None   # (--force: the folder's removal says it)
                if flag:
                    raise OutputError(f"{p}: --resume: is {flag} (chattr), so what the resumed study writes cannot "
                                      "be renamed into its place; clear the flag, or give a new --out (nothing was "
                                      "run)")
    if resume and out.exists() and spec_path.exists() and not R.written_by_us(out):
        raise OutputError(f"{out}: --resume: this folder was not written by this command (it holds {spec_name} but "
                          f"no {R.MARKER}), so nothing in it is used or rewritten; give a new --out")
    if resume and out.exists():
        if spec_path.exists():
            try:
                old = json.loads(spec_path.read_text(encoding="utf-8"))
            except (ValueError, RecursionError) as exc:     # (UnicodeDecodeError is a ValueError)
                why = ("not UTF-8" if isinstance(exc, UnicodeDecodeError) else "not JSON" if isinstance(exc, ValueError)
                       else "nested deeper than a decoder reaches, where this tool writes a plain table")
                raise OutputError(f"{spec_path}: --resume: cannot be read as JSON ({why}); give a new --out, "
                                  "or --force to start again") from None
            def same(a, b):                  # as written: true is no 1, 1 is no "1"
                return json.dumps(a, sort_keys=True) == json.dumps(b, sort_keys=True)
            if not same(old, spec):
                what = old.get("kind", "something else") if isinstance(old, dict) else "something else"
                changed = [k for k in [*spec, *(k for k in old if k not in spec)] if not same(old.get(k), spec.get(k))] \
                    if isinstance(old, dict) else []
                raise OutputError(f"{spec_path}: --resume: this folder holds a different study ({what}; differs "
                                  f"in {', '.join(changed) or 'kind'}); give the same arguments and input files, "
                                  "or a new --out")
        elif any(out.iterdir()):
            raise OutputError(f"{out}: --resume: {_spec_missing(R, out, spec_name, kind)}, so nothing in it is used or "
                              "rewritten; give a new --out")
    if force and not resume:
        R.warn_force_changes_nothing(out, also=force_also)
    if force and out.exists() and not resume and any(out.iterdir()):
        if not (spec_path.is_file() and R.written_by_us(out)):
            what = (_spec_missing(R, out, spec_name, kind) if R.written_by_us(out) else
                    f"this folder was not written by this command (it holds {spec_name} but no {R.MARKER})"
                    if spec_path.is_file() else
                    f"this folder was not written by this command (no {spec_name} and no {R.MARKER} in it)")
            raise OutputError(f"{out}: --force: {what}, so nothing in it is removed; give a new --out")
        why = R._why_not_removable(out)          # found before anything of the old study is removed
        if why:
            raise OutputError(f"{out}: --force: {why.replace('it is not replaced', 'nothing in it is removed')} "
                              "(nothing was run or removed)")
    parent = out.parent
    if parent.exists() and not parent.is_dir():
        raise OutputError(f"{parent}: --out = {str(out)!r}: its parent is not a folder (nothing was run)")
    existing = next((p for p in [parent, *parent.parents] if p.exists()), None)
    if existing is not None:
        R.check_parent(existing, out)
    parents = R._missing_parents(parent)     # deepest first: what this claim makes, and undoes if it fails
    lock, made = parent / f".{out.name}.lock", False
    try:
        parent.mkdir(parents=True, exist_ok=True)
        R.take_lock(lock, out, hold_for_process=True)
        for p in R.clean_dead(out):          # a run that died into this name: its temporary folder
            print(f"acrc-jsb: removed {p}, left by a run that died", file=sys.stderr)
        if (resume or force) and out.is_dir() and R.written_by_us(out):    # ours, and locked by us now
            for p in R.clean_parts(out, (*parts, spec_name, R.MARKER)):   # half-written by a study killed then
                print(f"acrc-jsb: removed {p}, left half-written by a study that died", file=sys.stderr)
        if force and out.exists() and not resume:
            for pattern in outputs:
                for p in out.glob(pattern):
                    if p.is_file():
                        p.unlink()
        if not out.exists():
            out.mkdir()
            made = True
        R.mark(out, spec.get("kind", "study"))
        R.write_json(spec_path, spec)
    except BaseException:   # a full disk, a signal: nothing this claim made stays behind (nobody else's goes)
        if made:
            shutil.rmtree(out, ignore_errors=True)
        R.give_up_lock(lock)
        R.remove_empty(parents)
        raise


def write_outputs(out, records, altitudes, speeds, controllers):
    import pandas as pd

    cols = ["altitude_m", "speed_kmh", "controller", "seed", "status", *METRIC_KEYS, "reason", "wall_s"]
    df = pd.DataFrame(records)
    for c in cols:
        if c not in df:
            df[c] = np.nan
    df = df[cols].sort_values(["altitude_m", "speed_kmh", "controller", "seed"])
    from ..outputs.results import replace_file, replace_text

    shown = df.assign(altitude_m=df.altitude_m.map(S.number_text), speed_kmh=df.speed_kmh.map(S.number_text))
    # a cell's coordinates as flown (1000.002 m is not 1000 m), the metrics to six digits
    replace_file(out / "sweep.csv", lambda tmp: shown.to_csv(tmp, index=False, float_format="%.6g"))
    heatmaps(out, df, altitudes, speeds, controllers)
    replace_text(out / "worst.md", worst(df, controllers))
    return df


def _grid(df, altitudes, speeds, controller, key="altitude_error_rms_m"):
    g = np.full((len(altitudes), len(speeds)), np.nan)
    sub = df[(df.controller == controller) & (df.status == "ok")].groupby(["altitude_m", "speed_kmh"])[key].mean()
    for (a, v), val in sub.items():
        g[altitudes.index(a), speeds.index(v)] = val
    return g


def heatmaps(out, df, altitudes, speeds, controllers):
    os.environ["MPLBACKEND"] = "Agg"          # drawn to files: whatever MPLBACKEND said
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from ..outputs import plotting
    from ..outputs.results import replace_figure

    grids = {c: _grid(df, altitudes, speeds, c) for c in controllers}
    maps = []
    for stem in heatmap_stems(controllers):
        if stem.startswith("heatmap_rms_"):
            c = stem[len("heatmap_rms_"):]
            maps.append((stem, grids[c], f"{c}: altitude-error RMS [m]", "viridis"))
        else:
            other = stem[len("heatmap_acrc_vs_"):]
            with np.errstate(divide="ignore", invalid="ignore", over="ignore"):   # an RMS of 0, or so small
                imp = np.where(grids[other] > 0, 100.0 * (grids[other] - grids["acrc"]) / grids[other], np.nan)
            imp = np.where(np.isfinite(imp), imp, np.nan)   # (a record's) that no percentage is finite: none
            maps.append((stem, imp, f"ACRC improvement over {other} [% of its RMS]", "RdBu"))
    for stem, g, title, cmap in maps:
        fig, ax = plt.subplots(figsize=(6.5, 4.5), dpi=110)
        kw = {}
        if cmap == "RdBu":
            lim = np.nanmax(np.abs(g)) if np.isfinite(g).any() else 1.0
            kw = dict(vmin=-lim, vmax=lim)
        im = ax.imshow(g, origin="lower", aspect="auto", cmap=cmap, interpolation="nearest", **kw)
        ax.set_yticks(range(len(altitudes)))
        ax.set_yticklabels(distinct_labels(altitudes))
        ax.set_xticks(range(len(speeds)))
        ax.set_xticklabels(distinct_labels(speeds))
        ax.set_xlabel("speed [km/h]")
        ax.set_ylabel("altitude [m]")
        ax.set_title(title)
        for i in range(len(altitudes)):
            for j in range(len(speeds)):
                if np.isfinite(g[i, j]):
                    ax.text(j, i, f"{g[i, j]:.2g}", ha="center", va="center", fontsize=7, color="k")
                else:      # not flown to the end: untrimmable, diverged or failed
                    ax.text(j, i, "x", ha="center", va="center", fontsize=8, color="r")
        fig.colorbar(im, ax=ax)
        plotting.tight(fig)
        replace_figure(out / f"{stem}.png", fig)
        plt.close(fig)


def worst(df, controllers, n=5):
    lines = ["# Worst cells", ""]
    bad = df[df.status != "ok"]
    if len(bad):
        lines += [f"{len(bad)} flight{'s' if len(bad) > 1 else ''} did not complete (a cell's controller and seed "
                  "each):", ""]
        for _, r in bad.head(20).iterrows():
            lines.append(f"- {S.number_text(r.altitude_m)} m, {S.number_text(r.speed_kmh)} km/h, {r.controller} seed "
                         f"{r.seed}: {r.status}: {r.reason}")
        lines.append("")
    ok = df[df.status == "ok"]
    for c in controllers:
        sub = ok[ok.controller == c].sort_values("altitude_error_rms_m", ascending=False).head(n)
        lines += [f"## {c}: largest altitude-error RMS", "", "| altitude [m] | speed [km/h] | seed | RMS [m] | max [m] |",
                  "| --- | --- | --- | --- | --- |"]
        lines += [f"| {S.number_text(r.altitude_m)} | {S.number_text(r.speed_kmh)} | {r.seed} | {r.altitude_error_rms_m:.3f} | "
                  f"{r.altitude_error_max_abs_m:.3f} |" for _, r in sub.iterrows()]
        lines.append("")
    if "acrc" in controllers and "baseline" in controllers:
        p = ok.pivot_table(index=["altitude_m", "speed_kmh", "seed"], columns="controller",
                           values="altitude_error_rms_m").dropna()
        if len(p) and {"baseline", "acrc"} <= set(p.columns):    # (one with no cell flown whole: nothing to set beside)
            p["gain"] = p["baseline"] - p["acrc"]
            lines += ["## Where ACRC helps least (baseline RMS - ACRC RMS)", "",
                      "| altitude [m] | speed [km/h] | seed | baseline [m] | ACRC [m] |", "| --- | --- | --- | --- | --- |"]
            for (a, v, s), r in p.sort_values("gain").head(n).iterrows():
                lines.append(f"| {S.number_text(a)} | {S.number_text(v)} | {s} | {r['baseline']:.3f} | {r['acrc']:.3f} |")
    return "\n".join(lines) + "\n"
