"""The command line: ``acrc-jsb run | reproduce | regression | bench | sweep | trim | list | design``.

Errors of the project (:class:`acrc_jsb.errors.AcrcError`) are printed as one line on stderr with
exit status 2; ``--debug`` shows the traceback instead.
"""
from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

from . import schema as S
from .errors import SMALLEST_FLOAT, AcrcError, ScenarioError, reads_as_zero
from .sim.airframe import DEFAULT_AIRCRAFT

# Every numeric command-line option, declared once: checked before anything runs. The bounds are
# what the tool can do in one sitting, not physics: more than 100 seeds or 64 workers is a typo on
# any machine this runs on; --duration-s has a scenario's duration_s bounds (10 h at most: 3.6 M
# rows of timeseries, about 2 GB, is what one flight's memory can hold).
OPTIONS = {
    "altitude_m": S.Number(lo=-400.0, hi=30000.0, unit="m"),
    "speed_kmh": S.Number(lo=0.0, above=True, hi=4000.0, unit="km/h"),
    "duration_s": S.Number(lo=0.1, hi=36000.0, unit="s"),
    "seeds": S.Number(lo=1, hi=100, integer=True),
    "workers": S.Number(lo=0, hi=64, integer=True),
    "scheduler_timeout": S.Number(lo=0.0, above=True, hi=600.0, unit="s"),
    "repeats": S.Number(lo=1, hi=1000, integer=True),
}


def _check_options(args):
    """The one-line error for the first numeric option outside :data:`OPTIONS`, and for an option
    that would be ignored: ``--force`` of ``design`` and ``bench`` replaces the ``--json`` file only,
    and ``run``'s the ``--out`` folder only (a default one is new every time)."""
    if args.command in ("design", "bench") and getattr(args, "force", False) and not getattr(args, "json", None):
        raise ScenarioError(f"--force: {args.command} writes nothing but its --json FILE, and none is given; "
                            "--force applies to --json only")
    if args.command == "run" and getattr(args, "force", False) and getattr(args, "out", None) is None:
        raise ScenarioError("--force: without --out every run writes a new folder (runs/<scenario>/<time>), so "
                            "there is nothing to replace; give --out DIR with it, or leave --force out")
    for key, what in (("aircraft", "an aircraft's name"), ("aircraft_dir", "a folder, or leave it out")):
        value = getattr(args, key, None)            # the option's name, not the field it stands in for
        if isinstance(value, str) and not value.strip():
            raise ScenarioError(f"--{key.replace('_', '-')} = {value!r}: is empty; give {what}")
    for key, f in OPTIONS.items():
        value = getattr(args, key, None)
        if value is None or isinstance(value, str):          # absent, or a grid (sweep parses those)
            continue
        try:
            f.check(value)
        except S.Invalid as exc:
            raise ScenarioError(f"--{key.replace('_', '-')} = {value!r}: {exc}") from None


def _controllers(text, example="baseline,acrc", elements=None):
    """The names of ``--controllers``; ``example`` is what the command takes, and ``elements`` (margins
    and tune: ``(names, words)``, the adaptive elements alone) what an unknown name is told is
    allowed instead of every controller, the baseline among them."""
    items = [c.strip() for c in text.split(",")]
    if not any(items):
        raise ScenarioError(f"--controllers = {text!r}: give a comma-separated list such as {example}")
    if not all(items):
        raise ScenarioError(f"--controllers = {text!r}: an empty name between commas; give names such as "
                            f"{example}")
    twice = sorted({c for c in items if items.count(c) > 1})
    if twice:
        raise ScenarioError(f"--controllers = {text!r}: names {twice[0]!r} twice; give each controller once")
    from .control import element as EL

    for c in items:                  # a name the command line gave: blamed on it, not on a scenario file
        if c == "baseline" and elements:
            _elements_only(items, elements[1])
        if c != "baseline":
            EL.element_class(c, "the command line", "--controllers", unknown=elements)
    return items


def _elements_only(controllers, allowed=None):
    """The margins and the tuning act on adaptive elements; the baseline is what they are added to
    (``allowed``: what the command takes instead; the tuning's grid covers the built-in ones only)."""
    if "baseline" in controllers:
        raise ScenarioError(f"--controllers = {','.join(controllers)!r}: the baseline is the reference, not an "
                            f"adaptive element; give {allowed or MARGINS_TAKE}")
    return controllers


def _settings_overrides(items):
    """``--set acrc.gamma=[1, 1]`` (repeatable) as {controller: {key: value}}, values read as TOML."""
    import tomllib

    out = {}
    for item in items or []:
        name, eq, value = item.partition("=")
        name = name.strip()
        colon = name.find(":")               # module:Class of a dotted module (pkg.mod:Class.KEY): the
        cut = name.find(".", colon + 1) if colon >= 0 else name.find(".")     # name ends after the class
        ctl, dot, key = (name[:cut], ".", name[cut + 1:]) if cut >= 0 else (name, "", "")
        if not eq or not dot or not ctl or not key:
            raise ScenarioError(f"--set = {item!r}: give CONTROLLER.KEY=VALUE, for example acrc.gamma=[1.0, 1.0]")
        from .errors import ReadsAsZero, reads_as_zero_words, toml_float

        try:
            doc = tomllib.loads(f"v = {value.strip()}", parse_float=toml_float)
            if list(doc) != ["v"]:            # "4\nx = 5": more than one value, the rest would be dropped
                raise tomllib.TOMLDecodeError("more than one value")
            v = doc["v"]
        except ReadsAsZero as exc:
            raise ScenarioError(f"--set = {item!r}: {reads_as_zero_words(exc)}") from None
        except (tomllib.TOMLDecodeError, RecursionError):
            raise ScenarioError(f"--set = {item!r}: the value {value.strip()!r} is not a TOML value "
                                "(a number, true/false, a quoted string or a [list])") from None
        if key.strip() in out.get(ctl, {}):
            raise ScenarioError(f"--set = {item!r}: {ctl}.{key.strip()} is set twice; set it once")
        out.setdefault(ctl, {})[key.strip()] = v
    return out


def _refuse_blank(option, value, what):
    """An output path given empty or of blanks alone (a slip, never a name meant) is the one line;
    one not given (None) is no matter here."""
    if value is not None and not value.strip():
        n = len(value)
        raise ScenarioError(f"{option} = {value!r}: give {what}"
                            + (f" ({n} blank character{'s' if n > 1 else ''} alone {'are' if n > 1 else 'is'} no name)"
                               if n else ""))


def _run_folder(sc, args):
    """Where a run writes: ``--out``, or a folder of its own under ``runs/<scenario>/`` named by the
    UTC time (``runs/<scenario>/latest`` points at the newest)."""
    _refuse_blank("--out", args.out, "a folder")
    if args.out:
        return Path(args.out), None
    import datetime

    base = Path("runs") / (sc.name if args.aircraft is None else f"{sc.name}_{sc.aircraft}")
    stamp = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%dT%H-%M-%SZ")
    return base / stamp, base                    # taken already: _claim adds -2, -3, ...


def _claim(results, out, base, force):
    """Claim the run's folder. A default one (``base`` given) that another run started in the same
    second claimed first becomes ``<time>-2``, ``<time>-3``, ...: every run a folder of its own."""
    if base is None:
        return results.Destination(out, force)
    from .errors import OutputError

    stamp = out.name
    for k in range(2, 1000):
        try:
            return results.Destination(out, force)
        except OutputError:
            if not (out.exists() or (out.parent / f".{out.name}.lock").exists()):
                raise                             # not taken by another run: the error stands
        out = base / f"{stamp}-{k}"
    return results.Destination(out, force)


def _point_latest(base, target):
    """``base/latest`` -> ``target`` (a relative symbolic link, replaced atomically). A ``latest``
    that is not a link (a user's file or folder) is left alone, with a warning."""
    import os

    import re

    link = base / "latest"
    ours = r"\d{4}-\d\d-\d\dT\d\d-\d\d-\d\dZ(-\d+)?"          # a sibling run folder, as _run_folder names them
    if (link.exists() or link.is_symlink()) and not (link.is_symlink() and re.fullmatch(ours, os.readlink(link))):
        print(f"acrc-jsb: warning: {link} is not a link this tool made, so it is left as it is", file=sys.stderr)
        return
    tmp = base / f".latest.{os.getpid()}"
    try:
        tmp.unlink(missing_ok=True)
        os.symlink(target.name, tmp)
        os.replace(tmp, link)
    except OSError:                       # no symbolic links here: say it in a file instead
        tmp.unlink(missing_ok=True)
        note = base / "latest.txt"
        if not note.exists() or note.read_text().strip().startswith(target.name[:4]):
            note.write_text(target.name + "\n")


def _command_line():
    import shlex

    return "acrc-jsb " + " ".join(shlex.quote(a) for a in sys.argv[1:])


def cmd_run(args):
    from .errors import exit_status_of_interrupt
    from .outputs import results
    from .studies import runner, scenario

    sc = scenario.load(args.scenario, controllers=_controllers(args.controllers) if args.controllers is not None else None,
                       aircraft=args.aircraft, aircraft_dir=args.aircraft_dir)
    if args.duration_s is not None:
        sc = scenario.with_duration(sc, args.duration_s)
    for w in sc.warnings:
        print(f"acrc-jsb: warning: {w}", file=sys.stderr)
    out, base = _run_folder(sc, args)
    if base is None:                                      # a folder in the way: before the trims (a default
        results.check_not_reproduce_part(out, args.force)   # one is never in the way: _claim picks a free name)
        results.check_destination(out, args.force)
        if args.force:
            results.warn_force_changes_nothing(out)
    dp = runner.preflight(sc)                            # bad input: before anything is written
    from .interrupts import deferred, interrupt_for

    pending = []
    with deferred(pending):              # a signal while the folder is claimed: honoured below, not lost
        dest = _claim(results, out, base, args.force)       # claimed before anything flies
        out = dest.out
        flown, doc, flying = [], None, not pending
        interrupt = interrupt_for(pending[0]) if pending else None
    # one loop from the flights to the folder, so that a signal at any statement between them lands
    # in its handler: what is in `flown` is kept, and written (again, if the writer was interrupted
    # before it held signals back)
    while doc is None:
        try:
            if flying:
                flying = False
                for p in dest.cleaned:
                    print(f"acrc-jsb: removed {p}, left by a run that died", file=sys.stderr)
                try:
                    interrupt = runner.fly_all(sc, flown, echo=lambda line: print(line, file=sys.stderr),
                                               progress=True, dp=dp)
                except KeyboardInterrupt:
                    raise
                except BaseException:
                    dest.abandon()
                    raise
            # a signal after the last flight ended, before the folder: the run is whole, and written as such
            whole = {r.controller for r in flown} == set(sc.controllers) and \
                all(r.status != "interrupted" for r in flown)
            doc = results.write_run(dest, sc, runner.fill_not_flown(sc, flown), plots=not args.no_plots,
                                    partial=interrupt is not None and not whole, command_line=_command_line())
        except KeyboardInterrupt as exc:  # between two statements of the flight, or before the writer held
            interrupt = interrupt or exc  # signals back
            flying = False
            doc = getattr(exc, "written", None) or dest.written
    args.written_run = doc               # the folder is in place: a signal from here on says so
    try:
        if base is not None and doc.get("complete"):
            _point_latest(base, Path(doc["written_to"]))
        print(results.comparison_table(doc))
        print(f"written to {doc['written_to']}")
    except KeyboardInterrupt as exc:
        interrupt = interrupt or exc
    if interrupt is not None:
        what = "every flight had ended: the whole run" if doc.get("complete") else "what was flown"
        print(f"acrc-jsb: interrupted; {what} is in {doc['written_to']}", file=sys.stderr)
        return exit_status_of_interrupt(interrupt)
    faulted = [r for r in flown if r.model_fault]
    if faulted:                          # the aircraft's fault, not the controllers': a runtime fault
        from .errors import EXIT_RUNTIME_FAULT

        names = ", ".join(r.controller for r in faulted)
        print(f"acrc-jsb: error: {' '.join(faulted[0].reason.split())} (a fault of the aircraft model, not of the "
              f"controllers: {names} failed so; the flights are in {doc['written_to']})", file=sys.stderr)
        return EXIT_RUNTIME_FAULT
    return 0


def cmd_reproduce(args):
    from .studies import reproduce

    _refuse_blank("--out", args.out, "a folder")
    out = Path(args.out) if args.out else Path("runs") / "reproduce"
    args.resolved_out = out              # where an interrupt's message points
    found = reproduce.run(out, quick=args.quick, plots=not args.no_plots, force=args.force)
    held = sum(1 for c in found if c.holds)
    print(f"{held} of {len(found)} claims hold; written to {out / 'claims.md'}")
    return 0


def cmd_regression(args):
    from .studies import regression

    failed = False
    refs = {} if args.update else {case: regression.load_reference(case) for case in regression.CASES}   # before flying
    if args.update:                          # every case flown before any reference is replaced
        for path in regression.write_references({case: regression.current_metrics(case) for case in regression.CASES}):
            print(f"wrote {path}")
        return 0
    for case in regression.CASES:
        cur = regression.current_metrics(case)
        problems, table = regression.compare(case, refs[case], cur)
        print(table)
        for p in problems:
            print(f"FAIL {p}")
        failed |= bool(problems)
    return 1 if failed else 0


def cmd_bench(args):
    from .studies import bench

    _json_destination(args.json, args.force)
    doc = bench.run(quick=args.quick)
    print(bench.table(doc))
    if args.json:
        _write_json_output(args.json, doc, args)
        print(f"written to {args.json}")
    return 0


def cmd_sweep(args):
    _study_args(args)
    from .studies import scenario, sweep

    sc = scenario.load(args.scenario, controllers=_controllers(args.controllers) if args.controllers is not None else None,
                       aircraft=args.aircraft, aircraft_dir=args.aircraft_dir, start_moved=True)
    from .studies.runner import check_airframe

    for w in sc.warnings:                 # as run gives them (the scenario's own list given again too: the
        print(f"acrc-jsb: warning: {w}", file=sys.stderr)    # grid is flown for the same controllers)
    check_airframe(sc)
    altitudes = sweep.parse_grid(args.altitude_m, "--altitude-m")
    speeds = sweep.parse_grid(args.speed_kmh, "--speed-kmh")
    from .sim.airframe import check_in_envelope

    for a in altitudes:
        check_in_envelope(sc.profile, sc.aircraft, "--altitude-m", altitude_m=a, strict=True)
    for v in speeds:
        check_in_envelope(sc.profile, sc.aircraft, "--speed-kmh", speed_kmh=v, strict=True)
    if args.seeds > 1:
        from .control.element import acts
        from .studies.runner import element_settings

        seeded = [c for c in sc.controllers if c != "baseline" and acts(*element_settings(sc, c)[:2], "seed")]
        if not (sc.conditions.turbulence or sc.conditions.sensor_noise or seeded):
            raise ScenarioError(f"{sc.source}: --seeds = {args.seeds}: nothing in this scenario is random (no "
                                "turbulence, no sensor noise, no element with a random start), so every seed would "
                                "fly the same; give --seeds 1")
        if not (sc.conditions.turbulence or sc.conditions.sensor_noise):
            same = [c for c in sc.controllers if c not in seeded]
            if same:                      # the seeds act only through the elements' random starts
                sweep.check_seeds(sc, sc.controllers, args.seeds)     # a bad seed: its one line, no warning first
                print(f"acrc-jsb: warning: {sc.source}: --seeds = {args.seeds}: only the random start of "
                      f"{', '.join(seeded)} is seeded (no turbulence, no sensor noise), so {', '.join(same)} "
                      f"{'fly' if len(same) > 1 else 'flies'} the same in every seed", file=sys.stderr)
    for w in sweep.turbulence_warnings(sc, altitudes, speeds):
        print(f"acrc-jsb: warning: {w}", file=sys.stderr)
    for w in sweep.moved_command_warnings(sc, altitudes, speeds):
        print(f"acrc-jsb: warning: {w}", file=sys.stderr)
    n = len(altitudes) * len(speeds) * len(sc.controllers) * args.seeds
    if n > sweep.MAX_FLIGHTS:
        raise ScenarioError(f"--altitude-m x --speed-kmh x controllers x --seeds = {n} flights: at most "
                            f"{sweep.MAX_FLIGHTS} (about an hour on two workers); make the grid coarser")
    out = Path(args.out) if args.out else Path("runs") / f"sweep_{sc.name}"
    args.resolved_out = out          # where an interrupt's message points
    _not_reproduce_part(out, args.force)
    t0 = time.perf_counter()
    records = sweep.run(sc.source, out, altitudes, speeds, sc.controllers, seeds=args.seeds, workers=args.workers,
                        scheduler=args.scheduler, scheduler_timeout=args.scheduler_timeout, resume=args.resume,
                        force=args.force, aircraft=args.aircraft,
                        aircraft_dir=args.aircraft_dir)
    ok = sum(1 for r in records if r.get("status") == "ok")
    cells = len(altitudes) * len(speeds)     # a cell is a point of the grid; each flies every controller and seed
    print(f"{cells} cell{'s' if cells != 1 else ''}, {len(records)} flight{'s' if len(records) != 1 else ''} ({ok} ok) in {time.perf_counter() - t0:.1f} "
          f"s; written to {out}: sweep.csv, heat maps, worst.md")
    return _model_fault_status(records, out) or 0


def _model_fault_status(records, out, what="the study is written to", unit="flight"):
    """Exit status 3, said in one line, where a study's flights met the aircraft model failing in
    mid-flight (recorded ``failed`` with :class:`~acrc_jsb.errors.ModelFault`'s reason, here or in a
    worker): the model's fault, not the controllers', as ``run`` says it; None where none did.
    ``out`` None: nothing was written (a single scenario's margins, printed)."""
    from .errors import EXIT_RUNTIME_FAULT, is_model_fault_reason

    faulted = [r for r in records if r.get("status") == "failed" and is_model_fault_reason(r.get("reason"))]
    if not faulted:
        return None
    names = ", ".join(dict.fromkeys(str(r.get("controller")) for r in faulted))
    print(f"acrc-jsb: error: {' '.join(str(faulted[0]['reason']).split())} (a fault of the aircraft model, not of the "
          f"controllers: {len(faulted)} {unit}{('es' if unit.endswith('h') else 's') if len(faulted) > 1 else ''} of {names} failed so"
          f"{f'; {what} {out}' if out is not None else ''})", file=sys.stderr)
    return EXIT_RUNTIME_FAULT


EVALUATED = ("baseline", "acrc", "nn")     # evaluate's controllers where --controllers is not given
ELEMENTS = ("acrc", "nn")                  # margins' and tune's
MARGINS_TAKE = "acrc, nn or module:Class of an element"      # what margins and tune take, in words
TUNE_TAKES = "acrc, nn or both (the tuning grid covers these)"


def _warn_default_controllers(args, resolved, default, why=""):
    """A ``--controllers`` that resolves to the command's own default changes nothing: said, as run
    says of the scenario's own list."""
    if args.controllers is not None and list(resolved) == list(default):
        print(f"acrc-jsb: warning: --controllers {args.controllers}: is {args.command}'s default "
              f"({','.join(default)}){' ' + why if why else ''}, so giving it changes nothing", file=sys.stderr)


def cmd_evaluate(args):
    _study_args(args)
    from .studies import evaluation

    controllers = _controllers(args.controllers) if args.controllers is not None else list(EVALUATED)
    _warn_default_controllers(args, ["baseline", *(c for c in controllers if c != "baseline")], EVALUATED,
                              "(the baseline flies in every study)")
    out = Path(args.out) if args.out else Path("runs") / f"evaluate_{Path(args.suite).stem}"
    args.resolved_out = out          # where an interrupt's message points
    _not_reproduce_part(out, args.force)
    t0 = time.perf_counter()
    df, v = evaluation.run(args.suite, out, controllers, workers=args.workers, scheduler=args.scheduler,
                           scheduler_timeout=args.scheduler_timeout, resume=args.resume, force=args.force,
                           settings=_settings_overrides(args.set))
    print(f"{len(df)} flights in {time.perf_counter() - t0:.1f} s; written to {out}: summary.csv, summary.md, suite.png")
    for c, r in v.items():
        print(f"  {c}: {'HARM' if r['harm'] else 'no harm'}: {r['completed']} of {r['flights']} flights completed "
              f"where the baseline did; worst RMS ratio {evaluation.worst_text(r)}, median "
              f"{evaluation.median_text(r)}")
    if not v:                        # a study of the baseline alone: its flights, and no verdict to give
        print("  no retrofit judged: only the baseline flew (--controllers baseline); give acrc, nn or module:Class "
              "of an element to judge one against it")
    faulted = _model_fault_status(df.to_dict("records") if "reason" in df else [], out)
    return faulted or (1 if any(r["harm"] for r in v.values()) else 0)


def cmd_margins(args):
    for opt, value in (("--suite", args.suite), ("--scenario", args.scenario)):
        if value is not None and not value.strip():
            raise ScenarioError(f"{opt} = {value!r}: is empty; give a name or a path to a .toml file")
    if not args.suite:
        given = [(f"--{k.replace('_', '-')}", getattr(args, k)) for k in ("out", "resume", "force", "workers",
                                                                        "scheduler", "scheduler_timeout")
                 if getattr(args, k) is not None and getattr(args, k) is not False]      # 0 workers is given
        given = [g for g in given if not (g[0] == "--force" and args.json)]   # --force may replace the --json file
        if given:
            shown = ", ".join(opt if value is True else f"{opt} {value!r}" for opt, value in given)
            raise ScenarioError(f"{shown}: given with --scenario, they apply to --suite only (a single scenario "
                                "is searched here, in this process, and printed)")
    _study_args(args)
    from .studies import margins
    from .studies import suite as SU

    out = (Path(args.out) if args.out else Path("runs") / f"margins_{Path(args.suite).stem}") if args.suite else None
    if out is not None and args.json:        # before the --json file's own checks: the clash is the reason
        from .outputs.results import part_of

        clash = part_of(out, args.json)
        if clash:
            raise ScenarioError(f"--json = {args.json!r}, --out = {str(out)!r}: the --json file would be {clash}; "
                                "give a --json file outside it (nothing was run)")
    _json_destination(args.json, args.force, os.path.abspath(out) if args.resume and out is not None else None,
                      force_also=[(out, "folder")] if out is not None else ())   # (one --force for both)

    controllers = _elements_only(_controllers(args.controllers, "acrc,nn", (ELEMENTS, MARGINS_TAKE))
                                 if args.controllers is not None else list(ELEMENTS))
    _warn_default_controllers(args, controllers, ELEMENTS)
    if args.scenario and args.suite:
        raise ScenarioError(f"--scenario = {args.scenario!r}, --suite = {args.suite!r}: give one of them")
    from .control.element import element_class

    for c in controllers:               # before anything flies: what the gain margin scales
        if not element_class(c, "--controllers", "--controllers").LEARNING_RATES:
            raise ScenarioError(f"--controllers = {c!r}: declares no LEARNING_RATES, so there is no gain margin to "
                                "search (the factor scales them); give the element a LEARNING_RATES tuple")
    t0 = time.perf_counter()
    if args.suite:
        args.resolved_out = out          # where an interrupt's message points
        _not_reproduce_part(out, args.force)
        per, verdict, recs = margins.run(args.suite, out, controllers, workers=args.workers, scheduler=args.scheduler,
                                   scheduler_timeout=args.scheduler_timeout, resume=args.resume, force=args.force,
                                   force_also=[(args.json, "file")] if args.json else ())
        print(f"written to {out}: margins.md, margins.json, margins.csv")
    else:
        s = SU.single(args.scenario or "case2")
        SU.check_airframes(s)
        SU.check(s, controllers, variants=margins.VARIANTS)     # what run checks, before anything flies (calm)
        margins.check_no_delay(s, controllers)
        todo = margins.tasks_of(s, controllers)
        recs = []
        for t in todo:
            recs.append(margins.search(t))
        per, verdict = margins.summary(recs)
        for r in recs:
            if r.get("status") != "ok":
                print(f"  {r['controller']} {r['margin']}: {r['status']}: {r.get('reason', '')}")
        if args.json:                    # each search's record too: one that failed is there with its reason
            searches = [{k: r.get(k) for k in ("controller", "margin", "status", "margin_value", "bounded", "flights",
                                               "reason")} for r in recs]
            _write_json_output(args.json, {"scenario": s.name, "margins": per, "verdict": verdict,
                                   "aims": {"gain": margins.TARGET_GAIN, "delay_s": margins.TARGET_DELAY_S},
                                   "searches": searches}, args)
    for c, per_c in per.items():
        for scen, m in per_c.items():
            g = m.get("gain", float("nan"))
            d = m.get("delay_s", float("nan"))
            print(f"  {c:6s} {scen:30s} gain margin {'>= ' if m.get('gain_bounded') else ''}{g:.3g}, "
                  f"delay margin {'>= ' if m.get('delay_s_bounded') else ''}{d * 1000:.0f} ms")
    for c, v in verdict.items():
        print(f"  {c}: {margins.verdict_text(v, 'gain')}, {margins.verdict_text(v, 'delay_s')}")
    print(f"({time.perf_counter() - t0:.1f} s)")
    if args.json and args.suite:
        _write_json_output(args.json, {"suite": args.suite, "out": os.path.abspath(out), "margins": per,
                                       "verdict": verdict}, args)   # its folder: what a --resume of it replaces
    if out is not None:                  # (a search is its one "flight": its record, as the others' are)
        return _model_fault_status(recs, out, unit="search") or 0
    return _model_fault_status(recs, args.json, "each search's record, its reason too, is written to", unit="search") or 0


def cmd_tune(args):
    _study_args(args)
    from .studies import tuning

    elements = _elements_only(_controllers(args.controllers, "acrc,nn", (ELEMENTS, TUNE_TAKES))
                              if args.controllers is not None else list(ELEMENTS), TUNE_TAKES)
    _warn_default_controllers(args, elements, ELEMENTS)
    out = Path(args.out) if args.out else Path("runs") / f"tune_{Path(args.suite).stem}"
    args.resolved_out = out          # where an interrupt's message points
    _not_reproduce_part(out, args.force)
    t0 = time.perf_counter()
    result, records = tuning.run(args.suite, out, elements, workers=args.workers, scheduler=args.scheduler,
                        scheduler_timeout=args.scheduler_timeout, resume=args.resume, force=args.force)
    for e, (df, best, how) in result.items():
        print(f"  {e}: {best['candidate']} ({how}; {int(df.feasible.sum())} of {len(df)} feasible; mean ratio "
              f"{best['mean_ratio']:.3f}, worst {best['worst_ratio']:.3f})")
    print(f"({time.perf_counter() - t0:.0f} s) written to {out}: tuning.md, candidates.csv, tuned.toml")
    return _model_fault_status(records, out) or 0


def cmd_trim(args):
    from .sim.airframe import check_in_envelope
    from .sim.jsbsim_adapter import Simulator

    if args.aircraft == DEFAULT_AIRCRAFT:    # the airframe trimmed without it: giving it changes nothing
        print(f"acrc-jsb: warning: --aircraft {args.aircraft}: is the default aircraft, so giving it changes nothing",
              file=sys.stderr)
    args.aircraft = args.aircraft if args.aircraft is not None else DEFAULT_AIRCRAFT
    try:
        sim = Simulator(args.aircraft, args.aircraft_dir, 1.0 / 100)
    except AcrcError as exc:                 # the folder's refusal names the option given, as run's does
        if args.aircraft_dir is None or getattr(exc, "names_its_file", False) or "aircraft_dir = " not in str(exc):
            raise
        from .sim.airframe import folder_as_option

        raise type(exc)(folder_as_option(str(exc))) from None
    from .sim.airframe import found_without

    if args.aircraft_dir is not None and found_without(sim.airframe, args.aircraft, None):
        print(f"acrc-jsb: warning: --aircraft-dir {args.aircraft_dir}: finds the airframe trimmed without it "
              f"({sim.airframe.xml_path}), so giving it changes nothing", file=sys.stderr)
    check_in_envelope(sim.profile, args.aircraft, "--altitude-m", altitude_m=args.altitude_m,
                      profile_source=sim.airframe.profile_source)
    check_in_envelope(sim.profile, args.aircraft, "--speed-kmh", speed_kmh=args.speed_kmh,
                      profile_source=sim.airframe.profile_source)
    tp = sim.trim(args.altitude_m, args.speed_kmh)
    d = tp.as_dict()                     # read before the check flies the model on
    sim.check_elevator_scale()           # the elevator's degrees below are the profile's scale
    print(f"trim of {args.aircraft} at {args.altitude_m:g} m, {args.speed_kmh:g} km/h (level, wings level)")
    for key, unit in (("alpha_deg", "deg"), ("theta_deg", "deg"), ("elevator_deg", "deg, TE down"),
                      ("throttle_norm", "0-1"), ("engine_rpm", "rpm"), ("power_kw", "kW, used"),
                      ("power_available_kw", "kW, at full throttle here"),
                      ("aileron_deg", "deg"), ("rudder_deg", "deg"), ("bank_deg", "deg")):
        if d[key] is None:
            print(f"  {key:18s} {'-':>10s}  [{unit}: this aircraft's files do not compute it]")
        else:
            print(f"  {key:18s} {d[key]:10.4f}  [{unit}]")
    lo, hi = sim.profile["envelope"]["alpha_deg"]
    if not lo < d["alpha_deg"] < hi:                 # a trim is a question; a flight from here would end at once
        print(f"note: alpha {d['alpha_deg']:.2f} deg is outside {args.aircraft}'s envelope alpha_deg [{lo:g}, {hi:g}] "
              "(its profile's [envelope]): a flight started here ends at t = 0, and run refuses it")
    return 0


def cmd_list(args):
    from .sim import airframe
    from .studies import scenario

    print("scenarios:")
    names = scenario.list_scenarios()
    width = max(len(n) for n in names)
    for name in names:
        try:
            desc = scenario.load(name).description
        except AcrcError as exc:
            desc = f"(invalid: {exc})"
        print(f"  {name:{width}s}  {desc}")
    print("aircraft in the repository:")
    for name in airframe.list_aircraft(repo_only=True):
        print(f"  {name}")
    print("stock JSBSim aircraft with a built-in profile: " + ", ".join(sorted(airframe.BUILTIN)))
    print("(other powered fixed-wing JSBSim models can be tried with the default profile: acrc-jsb list --all)")
    if args.all:
        stock = [n for n in airframe.list_aircraft() if n not in airframe.list_aircraft(repo_only=True)]
        why = {n: airframe.why_not_flyable(n) for n in stock}
        print("JSBSim models with an engine, lift and the three moments (may be tried with --aircraft; "
              "a trim at the profile's design point decides):")
        print("  " + ", ".join(n for n in stock if not why[n]))
        print("JSBSim models the harness cannot fly:")
        for n in stock:
            if why[n]:
                print(f"  {n}: {why[n]}")
    return 0


MODE_LABELS = {"short_period": "short period", "phugoid": "phugoid", "propeller": "propeller (rpm)",
               "altitude": "altitude", "dutch_roll": "Dutch roll", "roll": "roll subsidence", "spiral": "spiral",
               "heading": "heading"}


def _mode_text(m):
    lam = m["eigenvalue"]
    if abs(lam.imag) > 1e-6:
        return f"wn {m['wn_radps']:7.3f} rad/s  zeta {m['zeta']:6.3f}"
    if abs(lam.real) < 1e-4:
        return f"{lam.real:+.2e} /s  (neutral)"
    kind = "stable" if lam.real < 0 else "UNSTABLE"
    return f"{lam.real:+8.4f} /s  (time constant {1 / abs(lam.real):.2f} s, {kind})"


def _margin_text(name, m):
    gm_up, gm_lo = m["gain_margin_db"], m["lower_gain_margin_db"]
    up = "beyond x100" if gm_up == float("inf") else f"+{gm_up:.1f} dB"
    lo = "any smaller gain" if gm_lo == float("inf") else f"-{gm_lo:.1f} dB"
    gains = f"stable for loop gains from {lo} to {up}"
    if not m["crossover_radps"] == m["crossover_radps"]:        # NaN: no crossover
        return f"  {name:26s} loop gain below 1 at every frequency (no crossover, no phase margin); {gains}"
    return (f"  {name:26s} phase margin {m['phase_margin_deg']:5.1f} deg at {m['crossover_radps']:.2f} rad/s, "
            f"delay margin {m['delay_margin_s'] * 1000:.0f} ms; {gains}")


def cmd_design(args):
    from .control import design
    from .studies import fidelity, runner, scenario

    _json_destination(args.json, args.force)
    sc = scenario.load(args.scenario or "nominal", aircraft=args.aircraft, aircraft_dir=args.aircraft_dir,
                       design_only=True)
    cond = sc.conditions
    given = [] if cond is None or cond.empty else \
        [k for k, v in (("faults", cond.faults), ("wind", cond.wind), ("gust", cond.gust),
                        ("turbulence", cond.turbulence), ("sensor noise", cond.sensor_noise)) if v]
    given += ["[[commands]] steps"] if sc.commands and args.scenario else []   # (the default's are not the user's;
    # its start and duration, which every scenario has, are not said)
    given += [f"[controllers.{c}] settings" for c, table in sc.settings.items()     # an element's own table
              if c != "baseline" and any((c, k) not in sc.origins for k in table)]
    if given:                                   # design flies the design point alone: they change nothing here
        print(f"acrc-jsb: warning: {sc.source}: design reads the scenario's aircraft, design point and baseline "
              f"alone: its {', '.join(given)} change nothing here (run flies them)", file=sys.stderr)
    for w in sc.warnings:            # its --aircraft that changes nothing, as run says (the others are of
        if ": --aircraft" in w:      # what design does not fly: its steps, its disturbances)
            print(f"acrc-jsb: warning: {w}", file=sys.stderr)
    dp = runner.design_point(sc)
    gains = runner.make_baseline(sc, dp, 1.0 / sc.control_hz).gains
    tp = dp.trim.as_dict()
    print(f"aircraft: {sc.aircraft}, baseline design: {sc.profile['baseline']['design']}")
    print(f"design point: {sc.design_point.altitude_m:g} m, {sc.design_point.speed_kmh:g} km/h: alpha "
          f"{tp['alpha_deg']:.2f} deg, elevator {tp['elevator_deg']:.2f} deg, throttle {dp.trim.throttle_norm:.3f}")
    print("gains:")
    for k, v in vars(gains).items():
        print(f"  {k:28s} {v:.4g}" if isinstance(v, float) else f"  {k:28s} {v}")
    modes = design.named_modes(dp.airframe)
    print("open-loop modes of the airframe (the propeller's rpm a state):")
    for key in ("short_period", "phugoid", "propeller", "altitude", "dutch_roll", "roll", "spiral", "heading"):
        if key in modes:
            print(f"  {MODE_LABELS[key]:18s} {_mode_text(modes[key])}")
    A, _ = design.closed_loop(dp.airframe, gains)
    print("closed-loop modes with the baseline (wn [rad/s], zeta):")
    rows = [(wn, z) for lam, wn, z in design.eigen_summary(A) if lam.imag >= 0]
    print("  " + ", ".join(f"{wn:.3g}/{z:.2f}" for wn, z in rows))
    print("loop margins, each loop broken at its actuator input, the others closed:")
    margins = design.loop_margins(dp.airframe, gains)
    for act, label in (("thr_norm", "throttle (speed)"), ("de_norm", "elevator (pitch, altitude)"),
                       ("da_norm", "aileron (bank, heading)"), ("dr_norm", "rudder (yaw damper)")):
        print(_margin_text(label, margins[act]))
    check = None
    if not args.no_check:
        check = fidelity.report(sc, dp, gains)
        print("the linear model against the nonlinear one (longitudinal controls fixed, wings held level; "
              f"bounds: wn within {check['bounds']['wn_relative']:.0%}, zeta within {check['bounds']['zeta_absolute']}):")
        for key in ("phugoid", "short_period"):
            m = check["modes"][key]

            def f(x):
                return "not identified" if x is None else f"wn {x['wn_radps']:.3f} zeta {x['zeta']:.3f}"
            print(f"  {MODE_LABELS[key]:13s} linear {f(m['linear'])}; nonlinear {f(m['nonlinear'])} "
                  f"({'within' if m['eigenvalue_within_bounds'] else 'outside'} the bounds); the same identification on the "
                  f"linear model's response {f(m['linear_fit'])} ({'within' if m['fit_within_bounds'] else 'outside'})")
        st = check["throttle_step"]
        print(f"  throttle step {fidelity.STEP_THROTTLE}: airspeed change at "
              + ", ".join(f"{t:g} s {n:+.3f} / {lv:+.3f} m/s" for t, n, lv in
                          zip(st["times_s"], st["nonlinear_dv_mps"], st["linear_dv_mps"]))
              + f" (nonlinear / linear; largest difference {max(st['error_over_peak']):.0%} of the peak change, "
                f"{'within' if st['within_bounds'] else 'outside'} {check['bounds']['step_relative']:.0%})")
    if args.json:
        doc = {"aircraft": sc.aircraft, "design_point": {"altitude_m": sc.design_point.altitude_m,
                                                         "speed_kmh": sc.design_point.speed_kmh},
               "trim": tp, "gains": {k: v for k, v in vars(gains).items()},
               "open_loop_modes": modes, "margins": margins}
        if check is not None:
            doc["modes"] = check["modes"]
            doc["throttle_step"] = check["throttle_step"]
        _write_json_output(args.json, doc, args)
        print(f"written to {args.json}")
    return 0


def _given_once(parser, namespace, action, option_string):
    """Refuse an option or flag given a second time: an error, not a silent replacement."""
    seen = namespace.__dict__.setdefault("_given_once", set())
    if action.dest in seen:
        parser.error(f"{option_string} given twice; give it once")
    seen.add(action.dest)


class _Once(argparse._StoreAction):
    """An option that takes a value, given at most once."""

    def __call__(self, parser, namespace, values, option_string=None):
        _given_once(parser, namespace, self, option_string)
        super().__call__(parser, namespace, values, option_string)


class _OnceFlag(argparse._StoreTrueAction):
    """A flag given at most once: ``--force --force`` is a slip, said so."""

    def __call__(self, parser, namespace, values, option_string=None):
        _given_once(parser, namespace, self, option_string)
        super().__call__(parser, namespace, values, option_string)


class _Parser(argparse.ArgumentParser):
    """Errors of the command line itself in the project's one line, exit status 2."""

    def __init__(self, *a, **k):
        super().__init__(*a, **k)
        self.register("action", None, _Once)
        self.register("action", "store", _Once)
        self.register("action", "store_true", _OnceFlag)

    def error(self, message):
        self.exit(2, f"acrc-jsb: error: {self.prog}: {message} (see {self.prog} --help)\n")

    def parse_args(self, args=None, namespace=None):
        """As argparse's, but words left over are the chosen command's error (its own --help)."""
        words = list(sys.argv[1:] if args is None else args)
        parsed, extras = self.parse_known_args(words, namespace)
        if extras:
            command = getattr(parsed, "command", None)
            chosen = next((action.choices.get(command) for action in self._actions
                           if isinstance(action, argparse._SubParsersAction)), None)
            before = command in words and any(w in words[:words.index(command)] for w in extras)
            (self if before or chosen is None else chosen).error(f"unrecognized arguments: {' '.join(extras)}")
        return parsed


class _Help(argparse.HelpFormatter):
    """Every option's real default in its help, where it has one and the help does not say it."""

    def _get_help_string(self, action):
        text = action.help or ""
        if action.default in (None, False, argparse.SUPPRESS) or "default" in text or not action.option_strings:
            return text
        return f"{text} (default: %(default)s)" if text else "default: %(default)s"


_HELP = {"formatter_class": _Help}


def _study_options(parser, out_default, what, condition=""):
    """The options every resumable study shares: where it runs, where it writes, resuming."""
    parser.add_argument("--workers", type=_int, help=f"{condition}local Dask worker processes (default 2; 0: serial)")
    parser.add_argument("--scheduler", help=f"{condition}address of an existing Dask scheduler, for example "
                                            "tcp://host:8786 (instead of --workers)")
    parser.add_argument("--scheduler-timeout", type=_float, help="seconds to reach --scheduler (default 5)")
    parser.add_argument("--out", help=f"{condition}output folder (default {out_default})")
    parser.add_argument("--resume", action="store_true", help=f"finish an interrupted {what} in --out")
    parser.add_argument("--force", action="store_true", help="start again in an existing --out written by the same command")


def _plain(kind):
    """A number option read by ``kind`` (int or float), without the digit-group underscores and the
    non-ASCII digits Python would take: ``--duration-s 3_0`` is 30, a typo of 3.0 more often than a plan."""
    import argparse

    def read(text):
        if "_" in text or not text.isascii():       # '3_0' is 30; '٢' is 2: TOML and --set refuse both
            raise argparse.ArgumentTypeError(f"invalid {kind.__name__} value: {text!r} (plain ASCII digits, no "
                                             "underscores)")
        value = kind(text)
        if kind is float and reads_as_zero(text):       # 1e-400: said as given, not flown as 0
            raise argparse.ArgumentTypeError(f"invalid float value: {text!r} (so small that it reads as 0: below "
                                             f"the smallest float, about {SMALLEST_FLOAT:.1e})")
        if kind is float and value in (float("inf"), float("-inf")) and "inf" not in text.lower():     # 1e400: said as given,
            raise argparse.ArgumentTypeError(f"invalid float value: {text!r} (beyond the largest float "  # not as inf
                                             f"in magnitude, about {sys.float_info.max:.1e})")
        return value
    read.__name__ = kind.__name__              # argparse names it in its "invalid float value" message
    return read


_int, _float = _plain(int), _plain(float)


# tcp only: tls, ucx and websockets need a security or transport configuration this tool does not take
SCHEDULER_ADDRESS = r"tcp://[^\s/]+(:\d+)?/?|(\[[0-9A-Fa-f:.]+\]|[A-Za-z0-9._\-]+):\d+"   # host:port as Dask reads it


def _json_destination(path, force, resumed=None, again=False, force_also=()):
    """A ``--json FILE`` checked before the work: not a folder, its folder there, and not replacing
    an existing file without --force; with ``resumed``, the folder of the study ``margins --suite
    --resume`` finishes (which --force cannot go with: it would start the study again), the result
    that study wrote is replaced, as it writes its result again (another command's or study's is
    not)."""
    from .errors import OutputError

    if path is None:
        return
    p = Path(path)
    from .outputs.results import check_name

    check_name(p, "--json")
    _refuse_blank("--json", path, "a file name")
    if p.is_dir() or path.endswith(("/", os.sep)):
        raise OutputError(f"{p}: --json = {path!r}: give a file name, not a folder")
    if not p.parent.is_dir():
        raise OutputError(f"{p.parent}: --json = {path!r}: its folder does not exist (nothing was run)")
    from .outputs.results import cannot_write_words, check_parent, unchangeable

    check_parent(p.parent, path, "--json")    # before the probe: one written there could not be removed
    try:                                   # written to, not asked (os.access says yes to root, /proc, ...)
        import tempfile

        with tempfile.NamedTemporaryFile(dir=p.parent, prefix=f".{p.name}.probe-"):
            pass
    except OSError as exc:
        raise OutputError(f"{p.parent}: --json = {path!r}: its folder cannot be written: "
                          f"{cannot_write_words(p.parent, exc)} (nothing was run)") from None
    import stat

    try:
        mode = os.lstat(p).st_mode
    except FileNotFoundError:
        if force and not again:          # (said once, before the work, not as it is checked again)
            from .outputs.results import warn_force_changes_nothing

            warn_force_changes_nothing(p, "file", also=force_also)
        return
    except OSError as exc:
        raise OutputError(f"{p}: --json = {path!r}: cannot be looked at: {exc.strerror or exc} (nothing was run)") \
            from None
    if not stat.S_ISREG(mode):                 # a link, a device, a pipe, a socket: never replaced, not even --force
        what = "a symbolic link" if stat.S_ISLNK(mode) else "not a regular file (a device, a pipe or a socket)"
        raise OutputError(f"{p}: --json = {path!r}: is {what}, which acrc-jsb does not replace; give a new file "
                          "name (nothing was run)")
    if unchangeable(p):
        raise OutputError(f"{p}: --json = {path!r}: is {unchangeable(p)} (chattr), so it cannot be replaced; give a "
                          "new file name (nothing was run)")
    from .outputs.results import is_mount_point

    if is_mount_point(p):
        raise OutputError(f"{p}: --json = {path!r}: is a mount point, so it cannot be replaced; give a new file name "
                          "(nothing was run)")
    from .outputs.results import read_json

    read = read_json(p)                         # --force replaces a file this tool wrote, not any file
    old = read if isinstance(read, dict) else {}
    ours = str(old.get("written_by", "")).startswith("acrc-jsb")
    this_study = old.get("written_by") == "acrc-jsb margins" and old.get("out") == resumed
    if resumed is not None and not force:
        if this_study:
            return
        raise OutputError(f"{p}: --json = {path!r}: already exists and is not the result of the study in {resumed} "
                          "(another command's or study's, or no acrc-jsb result), so the resumed study does not "
                          "replace it; give a new file name (nothing was run)")
    if not force:
        raise OutputError(f"{p}: --json = {path!r}: already exists; pass --force to replace it (nothing was run)")
    if not ours:
        why = ("it has no \"written_by\": another command's own output, such as a study's spec, or not this tool's"
               if read is not None else "it cannot be read as JSON: not UTF-8, not JSON, or nested deeper than a "
               "decoder reaches, where this tool writes a plain table")
        raise OutputError(f"{p}: --json = {path!r}: --force: is no --json result of acrc-jsb ({why}), so it is not "
                          "replaced; give a new file name (nothing was run)")


def _write_json_output(path, doc, args):
    """A --json document, marked as this tool's (what a later --force may replace). Its destination
    is checked again first: one that changed during the work (its folder removed, the file replaced
    by a user's, a pipe or a link) is a runtime fault, exit 3, not bad input "(nothing was run)"."""
    from .errors import OutputError, RuntimeFault
    from .outputs.results import write_json

    try:
        resumed = getattr(args, "resume", False) and getattr(args, "resolved_out", None) is not None
        _json_destination(path, getattr(args, "force", False), os.path.abspath(args.resolved_out) if resumed else None,
                          again=True)
    except OutputError as exc:
        text = str(exc).replace(" (nothing was run)", "")
        raise RuntimeFault(f"{text}; it changed while the work ran, which was done but is not written: rerun") \
            from None
    write_json(path, {"written_by": f"acrc-jsb {args.command}", **doc})


def _parses_as_address(address):
    """Whether Dask reads ``address`` as a host and a port it could connect to (``tcp://[::1``, a
    port beyond 65535, no host, a host that is neither an IP address nor a host name: bad input, not a
    scheduler that did not answer)."""
    from distributed.comm import parse_address
    from distributed.comm.addressing import parse_host_port

    import ipaddress
    import re

    try:
        _, loc = parse_address(address)          # tcp: the only scheme SCHEDULER_ADDRESS lets through
        host, port = parse_host_port(loc)        # a port given: Dask connects to none it would fill in
        if not 0 < int(port) < 65536:
            return False
    except (ValueError, TypeError):
        return False
    # the port as a port is written (٣, 1_0, +1 and 01 were read as numbers by int())
    if not re.fullmatch(r"[1-9][0-9]{0,4}", loc.rsplit(":", 1)[-1].rstrip("/")):
        return False
    try:                                         # an IP address, or a host name (tcp://:8786 and tcp://[::zz]:99
        ipaddress.ip_address(host)               # were waited on as schedulers that did not answer)
        return True
    except ValueError:
        if re.fullmatch(r"[0-9.]+", host):       # dotted digits: an IPv4 address or nothing (999.1.1.1)
            return False
        label = r"[A-Za-z0-9_]([A-Za-z0-9_-]{0,61}[A-Za-z0-9_])?"
        return len(host) <= 253 and re.fullmatch(rf"{label}(\.{label})*\.?", host) is not None


def _not_reproduce_part(out, force):
    from .outputs.results import check_not_reproduce_part

    check_not_reproduce_part(out, force)


def _study_args(args):
    """The study options checked together (one line for a combination that cannot be meant) and
    their defaults filled in: 2 workers, 5 s to reach a scheduler."""
    import re

    if args.scheduler is not None:
        if not re.fullmatch(SCHEDULER_ADDRESS, args.scheduler) or not _parses_as_address(args.scheduler):
            raise ScenarioError(f"--scheduler = {args.scheduler!r}: give a Dask scheduler's address, for example "
                                "tcp://127.0.0.1:8786 (tcp, a port from 1 to 65535; tls, ucx and websockets need a "
                                "configuration acrc-jsb does not take)")
        if args.workers is not None:
            raise ScenarioError(f"--workers = {args.workers}, --scheduler = {args.scheduler!r}: give one of them "
                                "(the scheduler's own workers fly the tasks)")
    elif args.scheduler_timeout is not None:
        raise ScenarioError(f"--scheduler-timeout = {args.scheduler_timeout:g}: applies to --scheduler only")
    if getattr(args, "resume", False) and getattr(args, "force", False):
        raise ScenarioError("--resume, --force: give one of them (--resume finishes the study in the folder, "
                            "--force starts it again)")
    _refuse_blank("--out", args.out, "a folder")
    args.workers = 2 if args.workers is None else args.workers
    args.scheduler_timeout = 5.0 if args.scheduler_timeout is None else args.scheduler_timeout
    return args


def build_parser():
    p = _Parser(prog="acrc-jsb", description="Retrofit a baseline autopilot with an adaptive "
                                "Chebyshev element (or a neural network) and fly it in JSBSim.")
    p.add_argument("--debug", action="store_true", help="show tracebacks")
    sub = p.add_subparsers(dest="command", required=True)
    r = sub.add_parser("run", **_HELP, help="fly a scenario with one or more controllers")
    r.add_argument("--scenario", required=True, help="a name in scenarios/ or a path to a .toml file")
    r.add_argument("--controllers", help="comma-separated, overrides the scenario's list")
    r.add_argument("--out", help="output folder (default: a new runs/<scenario>/<UTC time>/, or "
                   "runs/<scenario>_<aircraft>/<UTC time>/ with --aircraft; <...>/latest points at the newest)")
    r.add_argument("--no-plots", action="store_true", help="skip the PNG figures")
    r.add_argument("--force", action="store_true", help="replace an existing --out folder that acrc-jsb wrote")
    r.add_argument("--duration-s", type=_float, help="fly this long instead of the scenario's duration_s")
    r.add_argument("--aircraft", help="fly this airframe instead of the scenario's (repo, --aircraft-dir or JSBSim's)")
    r.add_argument("--aircraft-dir", help="folder holding NAME/NAME.xml (and NAME/profile.toml)")
    r.set_defaults(func=cmd_run)
    rp = sub.add_parser("reproduce", **_HELP, help="fly both paper cases, the order sweep and the timing; write claims.md")
    rp.add_argument("--out", help="output folder (default runs/reproduce)")
    rp.add_argument("--no-plots", action="store_true", help="skip the PNG figures (the cases' and the suite's)")
    rp.add_argument("--force", action="store_true", help="replace existing case folders")
    rp.add_argument("--quick", action="store_true", help="orders 1, 5, 6, 10 only and shorter timing")
    rp.set_defaults(func=cmd_reproduce)
    rg = sub.add_parser("regression", **_HELP, help="compare case 1 and 2 altitude-error metrics with tests/reference")
    rg.add_argument("--update", action="store_true", help="rewrite the reference metrics on purpose")
    rg.set_defaults(func=cmd_regression)
    b = sub.add_parser("bench", **_HELP, help="costs side by side: raw JSBSim, closed loop, elements, sizes, a whole run")
    b.add_argument("--quick", action="store_true", help="fewer repeats and sizes (a smoke test)")
    b.add_argument("--json", help="also write the results to this file")
    b.add_argument("--force", action="store_true", help="replace an existing --json file")
    b.set_defaults(func=cmd_bench)
    sw = sub.add_parser("sweep", **_HELP, help="fly a scenario over an altitude x speed grid on Dask")
    sw.add_argument("--scenario", required=True)
    sw.add_argument("--altitude-m", required=True, help="lo:hi:n, for example 200:3500:8")
    sw.add_argument("--speed-kmh", required=True, help="lo:hi:n, for example 90:130:5")
    sw.add_argument("--controllers")
    sw.add_argument("--seeds", type=_int, default=1, help="seeds per cell (turbulence, noise, network init)")
    _study_options(sw, "runs/sweep_<scenario>", "sweep", "")
    sw.add_argument("--aircraft")
    sw.add_argument("--aircraft-dir")
    sw.set_defaults(func=cmd_sweep)
    ev = sub.add_parser("evaluate", **_HELP, help="fly an evaluation suite with every controller; verdicts on harm")
    ev.add_argument("--suite", default="default", help="a name in scenarios/suites/ or a path")
    ev.add_argument("--controllers", help="comma-separated (default baseline,acrc,nn; the baseline is always flown)")
    _study_options(ev, "runs/evaluate_<suite>", "evaluation", "")
    ev.add_argument("--set", action="append", metavar="CONTROLLER.KEY=VALUE",
                    help="override a controller setting in every scenario (repeatable), e.g. acrc.order=3")
    ev.set_defaults(func=cmd_evaluate)
    mg = sub.add_parser("margins", **_HELP, help="the adaptive loop's gain and time-delay margins, by bisection in simulation")
    mg.add_argument("--scenario", help="one scenario (default case2)")
    mg.add_argument("--suite", help="every scenario of a suite instead (written to --out)")
    mg.add_argument("--controllers", help="comma-separated adaptive elements (default acrc,nn)")
    mg.add_argument("--json", help="also write the margins to this file")
    _study_options(mg, "runs/margins_<suite>", "margin search", "with --suite: ")
    mg.set_defaults(func=cmd_margins)
    tu = sub.add_parser("tune", **_HELP, help="tune both adaptive elements by one protocol on a suite's tuning part")
    tu.add_argument("--suite", default="default", help="a name in scenarios/suites/ or a path")
    tu.add_argument("--controllers", help="comma-separated elements (default acrc,nn)")
    _study_options(tu, "runs/tune_<suite>", "tuning", "")
    tu.set_defaults(func=cmd_tune)
    t = sub.add_parser("trim", **_HELP, help="trim the aircraft in level flight and print the solution")
    t.add_argument("--altitude-m", type=_float, required=True)
    t.add_argument("--speed-kmh", type=_float, required=True)
    t.add_argument("--aircraft", default=None, help=f"a name in aircraft/, --aircraft-dir or JSBSim's (default "
                   f"{DEFAULT_AIRCRAFT})")
    t.add_argument("--aircraft-dir", default=None, help="folder holding NAME/NAME.xml")
    t.set_defaults(func=cmd_trim)
    ls = sub.add_parser("list", **_HELP, help="list the scenarios and aircraft")
    ls.add_argument("--all", action="store_true", help="also list every bundled JSBSim aircraft")
    ls.set_defaults(func=cmd_list)
    d = sub.add_parser("design", **_HELP, help="print the baseline's gains, modes and loop margins at its design point")
    d.add_argument("--scenario", help="whose aircraft and design point (default nominal)")
    d.add_argument("--aircraft")
    d.add_argument("--aircraft-dir")
    d.add_argument("--json", help="also write gains, margins and the modes (linear and identified) to this file")
    d.add_argument("--force", action="store_true", help="replace an existing --json file")
    d.add_argument("--no-check", action="store_true",
                   help="skip the check of the linear model against the nonlinear one (about 5 s)")
    d.set_defaults(func=cmd_design)
    return p


def _closed_streams_to_devnull():
    """A job started with stdout or stderr closed (``nohup ... >&-``, a daemon): Python then has
    ``sys.stdout = None``, and JSBSim writes to file descriptor 1 anyway. Both are pointed at the
    null device, so the run flies and writes its folder; what it would have printed goes nowhere."""
    import os

    closed = []
    for name, fd in (("stdout", 1), ("stderr", 2)):
        if getattr(sys, name) is not None:
            continue
        closed.append(name)
        try:
            os.fstat(fd)
        except OSError:
            null = os.open(os.devnull, os.O_WRONLY)
            if null != fd:
                os.dup2(null, fd)
                os.close(null)
        setattr(sys, name, open(fd, "w", closefd=False))
    return closed


def _help_printed(closed):
    """The status of ``--help`` once argparse has printed it: 0, or the one line and status of a
    command whose result is what it prints, where stdout was closed (2) or failed (3)."""
    if "stdout" in closed:
        print("acrc-jsb: error: stdout is closed (acrc-jsb --help >&-), and what --help gives is what it prints; "
              "give it a file, a pipe or /dev/null", file=sys.stderr)
        return 2
    try:
        sys.stdout.flush()
        failed = getattr(sys.stdout, "failed", None)     # a write that failed, which argparse swallowed
        if failed is not None:
            raise failed
    except BrokenPipeError:             # a reader that went away: as main's, nothing to say
        return 0
    except (OSError, ValueError) as exc:
        why = getattr(exc, "strerror", None) or exc
        print(f"acrc-jsb: error: stdout: cannot be written ({why}), and what --help gives is what it prints; give "
              "it a file on a device with room, a pipe or /dev/null", file=sys.stderr)
        return 3
    return 0


def _prints_only(args):
    """Whether what ``args``' command gives is what it prints (nothing written to a file or folder)."""
    if args.command in ("list", "trim"):
        return True
    if args.command in ("design", "bench") or (args.command == "margins" and getattr(args, "scenario", None)):
        return not getattr(args, "json", None)
    return False


class _Diagnostics:
    """stderr for the console script: progress, warnings and the one-line errors are diagnostics,
    and one that cannot be written (``2>/dev/full``, a reader gone) costs nothing: the run goes on,
    keeps what it flew and exits with the status it would have had. What is written to a stream
    that has failed once goes nowhere.

    Warnings are held while the command checks its inputs (:meth:`hold`): a refusal that comes
    later (bad input) is then the one line it promises (:meth:`drop_held`), and the warnings are
    written, in order, with the first line that is no warning (a progress line, an error of another
    kind, a plug-in's), before the command's first result on stdout, or as it ends (:meth:`release`)."""

    WARNING = "acrc-jsb: warning: "

    def __init__(self, stream):
        self._stream = stream
        self._held = None            # the text held back (complete warning lines, then a partial one)

    def hold(self):
        if self._held is None:
            self._held = ""

    def drop_held(self):
        """Forget the warnings held (a refusal follows); text after them that is no warning is kept."""
        if self._held is not None:
            lines = self._held.splitlines(keepends=True)
            self._held = "".join(line for line in lines if not (line.endswith("\n") and
                                                                line.startswith(self.WARNING)))
            self.release()

    def release(self):
        held, self._held = self._held, None
        if held:
            self._write(held)

    def _write(self, text):
        if self._stream is not None:
            try:
                return self._stream.write(text)
            except (OSError, ValueError):
                self._stream = None
        return len(text)

    def write(self, text):
        if self._held is None:
            return self._write(text)
        self._held += text
        lines = self._held.splitlines(keepends=True)
        for line in lines:           # a line that is no warning (or cannot become one) ends the holding
            whole = line.endswith("\n")
            if (whole and not line.startswith(self.WARNING)) or \
                    (not whole and not self.WARNING.startswith(line[:len(self.WARNING)])):
                self.release()
                break
        return len(text)

    def flush(self):
        if self._held is not None:
            return
        if self._stream is not None:
            try:
                self._stream.flush()
            except (OSError, ValueError):
                self._stream = None

    def __getattr__(self, name):                # fileno, isatty, encoding, ...: the stream's own
        return getattr(self._stream if self._stream is not None else sys.__stderr__, name)


class _Results:
    """stdout for the console script, where what a command gives goes. One that fails on a write
    (``>/dev/full``) is named, not taken for a file of the run's: for a command whose whole result
    is what it prints (:func:`_prints_only`) it is a runtime fault, one line and exit 3; for a run
    or a study, whose outputs are its folder, a warning, as a closed stdout is, and the rest it
    would print goes nowhere. A reader that went away (a broken pipe) is :func:`main`'s, as before."""

    def __init__(self, stream, prints_only):
        self._stream, self.prints_only, self.failed = stream, prints_only, None

    def _fail(self, exc):
        from .errors import RuntimeFault

        self.failed = exc
        why = exc.strerror or exc
        if self.prints_only is None:     # before the command is known (argparse's --help): recorded only
            return
        if self.prints_only:
            raise RuntimeFault(f"stdout: cannot be written ({why}), and what this command gives is what it "
                               "prints; give it a file on a device with room, a pipe or /dev/null") from None
        print(f"acrc-jsb: warning: stdout: cannot be written ({why}): what this command prints is lost; its "
              "outputs are still written", file=sys.stderr)

    def _do(self, call, *a):
        if self.failed is not None:
            return None
        try:
            return call(*a)
        except BrokenPipeError:
            raise
        except (OSError, ValueError) as exc:
            if isinstance(exc, ValueError):      # closed under us: as a closed stdout
                exc = OSError(0, "it is closed")
            self._fail(exc)
        return None

    def write(self, text):
        if text and isinstance(sys.stderr, _Diagnostics):      # the command gives its result: the work began,
            sys.stderr.release()                              # and its warnings come before it, as they came
        out = self._do(self._stream.write, text)
        return len(text) if out is None else out

    def flush(self):
        self._do(self._stream.flush)

    def __getattr__(self, name):                # fileno, isatty, encoding, ...: the stream's own
        return getattr(self._stream, name)


def _negative_values_attached(argv):
    """``--opt -inf`` / ``--opt -1e3`` / ``--altitude-m -100:200:3`` as ``--opt=VALUE``: argparse takes
    a value that starts with '-' for an option unless it reads as a plain negative number, and would
    answer "expected one argument" instead of naming the value."""
    import re

    value = re.compile(r"^-(\d|\.\d|inf|nan)", re.IGNORECASE)
    out, i = [], 0
    while i < len(argv):
        tok = argv[i]
        if tok == "--":
            out.extend(argv[i:])
            break
        if tok.startswith("--") and "=" not in tok and i + 1 < len(argv) and value.match(argv[i + 1]):
            out.append(f"{tok}={argv[i + 1]}")
            i += 2
            continue
        out.append(tok)
        i += 1
    return out


_parsed = []         # the console script's parsed command line, for a signal that arrives around main


def _unraisable(u):
    """An exception Python can only ignore (a plug-in's ``__del__`` that raises): one line, not its
    traceback; what flew is unchanged."""
    from . import interrupts
    from .errors import described, shown

    intr = interrupts.interrupt_in_chain(u.exc_value)
    if intr is not None and interrupts.is_signal(intr):     # a signal that landed in a __del__: not lost
        interrupts.note_swallowed(intr)
        return
    print(f"acrc-jsb: warning: an exception in {shown(u.object)} was ignored: {described(u.exc_value)}",
          file=sys.stderr)


def main(argv=None, _ending=False):
    closed = _closed_streams_to_devnull()
    if _ending:
        for stream in (sys.stdout, sys.stderr):   # a path the stream cannot encode (PYTHONIOENCODING=ascii)
            try:                                   # is printed escaped, never a traceback after the work
                stream.reconfigure(errors="backslashreplace")
            except (AttributeError, ValueError, OSError):
                pass
    if _ending and not isinstance(sys.stderr, _Diagnostics):
        sys.stderr = _Diagnostics(sys.stderr)
    if _ending:
        sys.stderr.hold()            # until the inputs are judged: a refusal is then one line
    if _ending and "stdout" not in closed and not isinstance(sys.stdout, _Results):
        sys.stdout = _Results(sys.stdout, None)      # what the command is, known once parsed
    parser = build_parser()
    try:
        args = parser.parse_args(_negative_values_attached(list(sys.argv[1:] if argv is None else argv)))
    except SystemExit as exc:
        if _ending:
            sys.stderr.release()
        if _ending and exc.code in (0, None):       # --help: what it gives is what it prints (argparse
            return _help_printed(closed)            # itself says nothing of a stdout that fails)
        raise
    if _ending:
        _parsed.append(args)
        if args.debug:               # a traceback to read: everything said as it comes
            sys.stderr.release()
        if isinstance(sys.stdout, _Results):
            sys.stdout.prints_only = _prints_only(args)
        if args.command not in ("list", "trim", "design"):     # the others may draw figures
            _scratch.extend(f for f in [_matplotlib_scratch()] if f is not None)
    from . import interrupts
    from .errors import EXIT_BAD_INPUT, EXIT_RUNTIME_FAULT, RuntimeFault

    signals = 0 if _ending else interrupts.raised_count()     # (the console script's: from its first moment)
    previous = interrupts.install()         # SIGTERM keeps what was flown, as Ctrl-C does
    hook, sys.unraisablehook = sys.unraisablehook, _unraisable
    try:
        from .control.jit import check_environment, environment_warnings

        check_environment()
        for w in environment_warnings():
            print(f"acrc-jsb: warning: {w}", file=sys.stderr)
        _check_options(args)
        if "stdout" in closed:           # started with >&-: what is printed goes nowhere
            if _prints_only(args):
                raise ScenarioError(f"stdout is closed (acrc-jsb {args.command} >&-), and what {args.command} gives "
                                    "is what it prints; give it a file, a pipe or /dev/null")
            print("acrc-jsb: warning: stdout is closed: what this command prints is lost; its outputs are still "
                  "written", file=sys.stderr)
        status = args.func(args)
        if _ending:
            sys.stdout.flush()           # what it printed, written now: a stdout that fails is said here
        late = interrupts.take_swallowed()      # one no point of the command could honour: said, not lost
        if late is None and status in (0, 1):   # one a library took for an error of its own and went on
            late = interrupts.swallowed_since(signals)    # from (an `except ImportError:` around an import)
        if late is not None and status in (0, 1):
            print("acrc-jsb: interrupted as the work ended; everything was flown and written", file=sys.stderr)
            from .errors import exit_status_of_interrupt

            return exit_status_of_interrupt(late)
        return status
    except AcrcError as exc:
        if args.debug:                   # the traceback, then the same line and status as without
            import traceback

            traceback.print_exc()
        from .errors import one_line as joined

        one_line = joined(exc)           # JSBSim's own messages may span lines
        if isinstance(sys.stderr, _Diagnostics) and not isinstance(exc, RuntimeFault):
            sys.stderr.drop_held()       # bad input is one line: the warnings held before it are moot
        print(f"acrc-jsb: error: {one_line}", file=sys.stderr)
        return EXIT_RUNTIME_FAULT if isinstance(exc, RuntimeFault) else EXIT_BAD_INPUT
    except KeyboardInterrupt as exc:
        return _interrupted(args, exc)
    except BrokenPipeError:          # the reader (head, less) closed the pipe: nothing more to say
        import os

        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0
    except OSError as exc:           # a write the checks could not foresee (the disk filled meanwhile)
        if args.debug:
            import traceback

            traceback.print_exc()
        where = exc.filename or "acrc-jsb"
        import errno

        if exc.errno == errno.ENAMETOOLONG:     # a path given (a scenario, an aircraft, a suite): bad input
            if isinstance(sys.stderr, _Diagnostics):
                sys.stderr.drop_held()
            from .errors import name_too_long

            print(f"acrc-jsb: error: {name_too_long(where, exc.strerror or exc)}; give a shorter one", file=sys.stderr)
            return EXIT_BAD_INPUT
        print(f"acrc-jsb: error: {where}: {exc.strerror or exc} (a runtime fault; what was complete is kept)",
              file=sys.stderr)
        from .errors import EXIT_RUNTIME_FAULT as status

        return status
    except Exception as exc:         # a signal inside an import or a class body arrives wrapped (RuntimeError),
        intr = interrupts.interrupt_behind(exc, signals)    # or turned into an ImportError with no chain
        if intr is None:
            raise
        return _interrupted(args, intr)
    finally:
        if _ending:              # the process ends now: a late signal has nothing left to interrupt
            if isinstance(sys.stderr, _Diagnostics):
                sys.stderr.release()
            import signal

            for sig in interrupts.SIGNALS:
                signal.signal(sig, signal.SIG_IGN)
        else:
            interrupts.restore(previous)
            sys.unraisablehook = hook


def _interrupted(args, exc):
    from .errors import exit_status_of_interrupt

    out = getattr(args, "resolved_out", None)
    there = out is not None and Path(out).is_dir()
    # a resumed study had its records before it began (its record may be being repaired right now)
    recorded = there and (any(Path(out).glob("*.jsonl")) or bool(getattr(args, "resume", False)))
    written = getattr(args, "written_run", None)    # a run whose folder was in place when the signal came
    if written is not None:
        what = "every flight had ended: the whole run" if written.get("complete") else "what was flown"
        tail = f"; {what} is in {written['written_to']}"
    elif getattr(exc, "outputs_written", False):     # held back while a study wrote its outputs: all are new
        tail = f"; every flight had ended, and the study's outputs are all written in {out}"
    elif args.command == "reproduce":
        tail = (f"; the finished cases are kept in {out} (a case in flight as CASE.partial); rerun with --force to "
                "start again" if there else "")
    elif recorded:
        tail = f"; what was finished is recorded in {out}: rerun with --resume"
    elif getattr(args, "resume", False):     # interrupted before its folder was looked at: untouched
        given = getattr(args, "out", None)
        tail = f"; what the study had recorded{' in ' + str(given) if given else ''} is kept: rerun with --resume"
    elif args.command in ("sweep", "evaluate", "margins", "tune"):
        tail = (f"; nothing was recorded yet in {out}: rerun with --resume, or --force" if there else
                "; nothing was recorded yet")
    else:
        tail = ""
    print("acrc-jsb: interrupted" + tail, file=sys.stderr)
    return exit_status_of_interrupt(exc)


def _stray_threads():
    """The names of the threads still running that the interpreter would wait for at its exit (not
    daemons, nor the workers of a thread pool, which the interpreter stops itself): acrc-jsb leaves
    none (its Dask clients are closed), so they are a plug-in's."""
    import threading
    from concurrent.futures import thread as pool

    pooled = set(getattr(pool, "_threads_queues", {}))     # stopped and joined at exit by concurrent.futures
    return [t.name for t in threading.enumerate()
            if t is not threading.main_thread() and not t.daemon and t.is_alive() and t not in pooled]


_scratch = []        # the temporary folders of this process's matplotlib, removed by entry() as it ends
_mpl_before = []     # MPLCONFIGDIR as the console script started


def _matplotlib_scratch():
    """A temporary folder for matplotlib's configuration and font cache, set as ``MPLCONFIGDIR``,
    where its own (``$XDG_CONFIG_HOME/matplotlib``, ``$XDG_CACHE_HOME/matplotlib``) cannot be
    written, or None. Matplotlib would make one itself, warn twice, and remove it by an exit
    function, which the console script's ``os._exit`` skips: a /tmp/matplotlib-* was left by every
    run. :func:`entry` removes this one as it ends."""
    import os
    import tempfile
    from pathlib import Path

    if not sys.platform.startswith("linux"):
        return None

    def writable(path):                  # as matplotlib makes it (mkdir -p), and a file written there:
        try:                             # os.access says yes to root anywhere, /proc included
            p = Path(path).resolve()
            p.mkdir(parents=True, exist_ok=True)
            probe = p / f".acrc-jsb-probe-{os.getpid()}"
            probe.write_bytes(b"")
            probe.unlink()
            return True
        except (OSError, RuntimeError):
            return False

    given = os.environ.get("MPLCONFIGDIR")
    if given:                            # the user's: used where it can be, else said once and replaced
        if writable(given):
            return None
        shown = given if len(given) <= 200 else f"{given[:120]}...({len(given)} characters)"
        print(f"acrc-jsb: warning: {shown} (from MPLCONFIGDIR): matplotlib's cache cannot be written there; a "
              "temporary folder is used instead, removed as the run ends (set MPLCONFIGDIR to a folder you can "
              "write, or unset it)", file=sys.stderr)

    try:
        home = Path.home()
    except RuntimeError:                 # no home folder to be found
        home = None
    config = os.environ.get("XDG_CONFIG_HOME") or (home / ".config" if home else None)
    cache = os.environ.get("XDG_CACHE_HOME") or (home / ".cache" if home else None)
    if not given and config and cache and writable(Path(config) / "matplotlib") and \
            writable(Path(cache) / "matplotlib"):
        return None
    try:
        folder = tempfile.mkdtemp(prefix="acrc-jsb-matplotlib-")
    except OSError:
        return None
    os.environ["MPLCONFIGDIR"] = folder
    return folder


def entry():
    """The console script: :func:`main`, then, with everything written and the streams flushed, an
    immediate exit with its status (0, 2, 3, 130, 143 or 129). The interpreter's own shutdown is
    skipped: a signal that landed inside an import or a native library's call can leave it in a
    state where finalising aborts (SIGABRT) or re-raises the signal (exit -2); a thread that is not
    ours (a plug-in's) would be waited for for ever; and an exit function that code not ours
    registered (a plug-in's ``atexit.register(os._exit, 0)``) would replace the status, so that it
    no longer said what happened. The locks a study holds are released first, as at a normal exit;
    the studies close their Dask clients and clusters themselves."""
    import os

    from . import interrupts

    leave = os._exit                     # the real one, whatever a signal left behind in a plug-in's window
    _mpl_before.append(os.environ.get("MPLCONFIGDIR"))
    interrupts.install()                 # from the first moment the program is ours, not only in main
    try:
        status = main(_ending=True)
    except BaseException as exc:         # a signal before main's own handling began (parsing the command line)
        intr = interrupts.interrupt_in_chain(exc)
        if intr is None:
            raise
        if _parsed:                      # or in the moment between main's work and its return
            status = _interrupted(_parsed[-1], intr)
        else:
            from .errors import exit_status_of_interrupt

            print("acrc-jsb: interrupted; nothing was flown yet", file=sys.stderr)
            status = exit_status_of_interrupt(intr)
    stray = _stray_threads()
    if stray:                            # a plug-in's thread: the interpreter would wait for it for ever
        try:
            print(f"acrc-jsb: warning: a thread that is not acrc-jsb's ({', '.join(stray)}) is still running; "
                  "exiting without waiting for it", file=sys.stderr)
        except (OSError, ValueError):
            pass
    results = sys.modules.get("acrc_jsb.outputs.results")
    if results is not None:              # the locks a study holds, released as at a normal exit
        results.release_held()
    made = os.environ.get("MPLCONFIGDIR")     # one matplotlib made itself all the same (its exit function,
    if made and made not in _scratch and _mpl_before and made != _mpl_before[0]:   # which removes it, is skipped)
        import tempfile

        if Path(made).name.startswith("matplotlib-") and Path(made).parent == Path(tempfile.gettempdir()):
            _scratch.append(made)
    for scratch in _scratch:             # the exit functions that would remove it are skipped
        import shutil

        shutil.rmtree(scratch, ignore_errors=True)
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (OSError, ValueError):
            pass
    leave(status)


if __name__ == "__main__":
    sys.exit(entry())
