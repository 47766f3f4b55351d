"""``acrc-jsb reproduce``: the paper's claims, measured, in the project's defaults and in the paper's
own configuration.

* both cases flown by the three controllers twice: with the shipped defaults (``case1``,
  ``case2``) and in the paper's configuration (``paper_case1``, ``paper_case2``: both channels, its
  gains, none of the protections, a baseline without altitude integral action); each run written
  as ``acrc-jsb run`` writes it, and the case claims judged on each;
* the Chebyshev order swept 1-10 in both cases and in two state-dependent suite scenarios;
* the evaluation suite (``--quick``: the quick one), for the claims only a suite decides: ACRC on
  par with the network, both improving on the baseline;
* the elements' cost, as the paper timed its function-approximation modules.

Everything lands in ``DIR`` (default ``runs/reproduce``), the table in ``DIR/claims.md``.
"""
from __future__ import annotations

import dataclasses
import os
import shutil

from . import claims, evaluation, runner, scenario

CASES = (("defaults", "case1"), ("defaults", "case2"), ("paper", "paper_case1"), ("paper", "paper_case2"))
ORDER_SCENARIOS = ("case1", "case2", "suite_cg_aft", "suite_pitch_damping")


def order_sweep(name, orders):
    from ..outputs.metrics import summarize

    sc = scenario.load(name)
    dp = runner.design_point(sc)
    rms, status = {}, {}
    for n in orders:
        st = {k: dict(v) for k, v in sc.settings.items()}
        st["acrc"]["order"] = n
        r = runner.fly(dataclasses.replace(sc, settings=st), "acrc", dp=dp)
        status[n] = r.status
        rms[n] = summarize(r.timeseries)["altitude_error_rms_m"] if len(r.timeseries) > 1 else float("nan")
    return rms, status


def _check_folders(out, cases, suite_folder, force):
    """Everything ``reproduce`` will write is checked before anything flies: ``out`` a folder of its
    own, each case folder free (or, with --force, written by this tool), the suite's folder free or
    this tool's, and claims.md not something else."""
    from ..errors import OutputError
    from ..outputs import results

    if str(out) in ("", ".", "/") or out.name in ("", ".", ".."):
        raise OutputError(f"{out}: --out = {str(out)!r}: give a folder of its own (not '.', '..' or '/')")
    results.check_name(out)
    if out.is_symlink():
        raise OutputError(f"{out}: --out = {str(out)!r}: {results.link_words(out)} (nothing was run)")
    results.refuse_dangling_parent(out, out)
    if out.is_dir() and any(out.iterdir()) and results.marker_kind(out) != "reproduce":
        # a folder of the user's, or another command's: reproduce writes into a folder of its own only
        raise OutputError(f"{out}: --out = {str(out)!r}: already holds what acrc-jsb reproduce did not write "
                          f"(no {results.MARKER} of reproduce in it); give a new or empty folder (nothing was run)")
    for p in [out, *out.parents]:
        if p.exists():
            if not p.is_dir():
                raise OutputError(f"{p}: --out = {str(out)!r}: is {results._what_is(p)}, not a folder (nothing was "
                                  "run)")
            results.check_parent(p, out)       # where its folders and files are renamed into place
            try:                             # made and removed, not asked (os.access says yes to root)
                import tempfile

                os.rmdir(tempfile.mkdtemp(prefix=f".{out.name}.probe-", dir=p))
            except OSError as exc:
                raise OutputError(f"{p}: --out = {str(out)!r}: cannot be written: "
                                  f"{results.cannot_write_words(p, exc)} (nothing was run)") from None
            break
    if force:
        results.warn_force_changes_nothing(out)
    for name in cases:
        results.check_destination(out / name, force)
    suite = out / suite_folder
    if suite.is_symlink() or (suite.exists() and not suite.is_dir()):
        raise OutputError(f"{suite}: --out = {str(out)!r}: {suite_folder} is in the way (not a folder); give "
                          "another --out (nothing was run)")
    if suite.exists() and any(suite.iterdir()):
        if not force:
            raise OutputError(f"{suite}: --out = {str(out)!r}: already exists; pass --force to replace it (nothing "
                              "was run)")
        if results.marker_kind(suite) != "acrc-jsb evaluate":
            raise OutputError(f"{suite}: --force: was not written by acrc-jsb evaluate (no {results.MARKER} of an "
                              "evaluation in it), so it is not replaced; give another --out (nothing was run)")
        why = results._why_not_removable(suite)
        if why:
            raise OutputError(f"{suite}: --force: {why} (nothing was run)")
    for p in (out / "claims.md", out / results.MARKER):
        bad = results.unchangeable(p) if p.is_file() else None
        if bad:
            raise OutputError(f"{p}: --out = {str(out)!r}: is {bad} (chattr), so it cannot be replaced; give another "
                              "--out (nothing was run)")
    claims = out / "claims.md"
    if claims.is_symlink() or (claims.exists() and not claims.is_file()):
        raise OutputError(f"{claims}: is not a file; give another --out (nothing was run)")
    if claims.exists() and not force:
        raise OutputError(f"{claims}: --out = {str(out)!r}: already exists; pass --force to replace it (nothing "
                          "was run)")
    if claims.exists() and not (results.marker_kind(out) == "reproduce" and results.written_as_marked(out, "claims.md")):
        raise OutputError(f"{claims}: --force: is not the claims.md acrc-jsb reproduce wrote (its folder's "
                          f"{results.MARKER} records another, or none), so it is not replaced; give another --out "
                          "(nothing was run)")


def run(out_dir, quick=False, plots=True, force=False, echo=print, workers=2):
    from ..outputs import results

    out = results.out_path(out_dir)
    suite_name = "quick" if quick else "default"
    _check_folders(out, [name for _, name in CASES], f"suite_{suite_name}", force)
    fresh = not out.exists() or (out.is_dir() and not any(out.iterdir()))
    created = results._missing_parents(out)      # deepest first: undone where nothing lands in them
    from ..errors import OutputError

    try:
        out.mkdir(parents=True, exist_ok=True)
        if fresh:
            results.mark(out, "reproduce")     # a folder of its own: a later --force may replace its claims.md
    except OSError as exc:                     # a full disk: the folders made here do not stay behind
        _undo(out, fresh, created)
        raise OutputError(f"{out}: --out = {str(out)!r}: cannot be created: {results.cannot_write_words(out, exc)} "
                          "(nothing was run)") from None
    try:
        return _run(out, quick, plots, force, echo, workers, suite_name, fresh)
    except BaseException:
        _undo(out, fresh, created)             # only where nothing but its own marker is in it
        raise


def _undo(out, fresh, created):
    """What a reproduce that wrote nothing made: its marker, its folder and the parents it created."""
    from ..outputs import results

    if fresh and out.is_dir() and not [p for p in out.iterdir() if p.name != results.MARKER]:
        (out / results.MARKER).unlink(missing_ok=True)
        results.remove_empty(created)


def _run(out, quick, plots, force, echo, workers, suite_name, fresh):
    from ..outputs import results
    from .bench import element_costs

    ours = fresh or results.marker_kind(out) == "reproduce"
    old_claims = out / "claims.md"
    if not (force and old_claims.is_file() and not old_claims.is_symlink()):
        old_claims = None                    # none to replace (_check_folders: one of ours, if any)
    dropped = False
    found = []
    for config, name in CASES:
        sc = scenario.load(name, controllers=["baseline", "acrc", "nn"])
        dp = runner.design_point(sc)
        dest = results.Destination(out / name, force)      # claimed before it flies, as a run's folder is
        runs = []
        try:
            interrupt = runner.fly_all(sc, runs, dp=dp)
        except BaseException:
            dest.abandon()
            raise
        if interrupt is not None:           # what this case flew is kept, as run keeps it: NAME.partial
            doc = results.write_run(dest, sc, runs, plots=False, partial=True)
            removed = " (the previous claims.md was removed when its first case was replaced)" if dropped else ""
            echo(f"interrupted: what {name} flew is in {doc['written_to']}; the finished cases are in {out}{removed}")
            raise interrupt
        try:
            doc = results.write_run(dest, sc, runs, plots=plots)
        finally:
            if dest.written is not None and old_claims is not None:
                # the previous claims judge the case folders now being replaced: never left beside
                # new ones (an interrupted --force); its replacement is written once every case is
                old_claims.unlink(missing_ok=True)
                old_claims, dropped = None, True
        stale = out / f"{name}.partial"           # an interrupted reproduce's case, now flown whole: --force replaces it
        if force and stale.is_dir() and not stale.is_symlink() and results.written_by_us(stale) \
                and results._why_force_may_not_replace(stale) is None:
            shutil.rmtree(stale)
        echo(results.comparison_table(doc))
        case = name.replace("paper_", "")
        unflown = [r for r in runs if r.status != "ok" or len(r.timeseries) < 2]
        if unflown:                          # nothing to judge the case's claims on: said so, not guessed
            found.append(claims.Claim(case, "the case's claims", "not measured: " + "; ".join(
                f"{r.controller} {r.status} ({r.reason})" for r in unflown), None, config=config))
        else:
            found += claims.case_claims(case, {r.controller: r.timeseries for r in runs}, config)
    orders = (1, 5, 6, 10) if quick else range(1, 11)
    for name in ORDER_SCENARIOS[:2] if quick else ORDER_SCENARIOS:
        rms, status = order_sweep(name, orders)
        found.append(claims.order_claim(name, rms, status))
    suite = out / f"suite_{suite_name}"         # an old one replaced (checked to be evaluate's); none: nothing to
    df, verdicts = evaluation.run(suite_name, suite, workers=workers, progress=True, plots=plots,   # force
                                  force=suite.is_dir())
    found += claims.suite_claims(verdicts, df, suite_name)
    raw = element_costs(calls=500 if quick else 2000, repeats=7 if quick else 15)
    tag = "inner" if "chebyshev_inner" in raw else "called"      # as the paper: the modules alone
    found.append(claims.speed_claim({"chebyshev": raw[f"chebyshev_{tag}"], "network": raw[f"network_{tag}"]}))
    text = claims.markdown(found, "# The paper's claims, measured\n\nWritten by `acrc-jsb reproduce`; each case's "
                                  "figures and metrics in its folder (`case1/`, `paper_case1/`, ...), the suite in "
                                  f"`suite_{suite_name}/`. Configuration `defaults`: the shipped settings; `paper`: "
                                  "the paper's own (scenarios/paper_case*.toml).")
    from ..outputs.results import replace_text

    replace_text(out / "claims.md", text)
    if ours:                               # what a later --force may replace: this claims.md, byte for byte
        results.mark(out, "reproduce", digests=("claims.md",))
    return found
