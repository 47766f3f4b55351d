"""The CI gate on altitude-error metrics: committed reference metrics against a fresh run.

``acrc-jsb regression`` flies case 1 and case 2 with the three controllers and compares each
controller's altitude-error metrics with ``tests/reference/metrics_<case>.json``; it fails, with a
table of reference against current, when one moves by more than the tolerance, or when ACRC's
altitude-error RMS is not below the baseline's. ``acrc-jsb regression --update`` rewrites the
references on purpose (after a deliberate change to the model or the laws; say why in the commit),
both once both cases are flown: interrupted, it leaves the old set.
"""
from __future__ import annotations

import json
from pathlib import Path

from ..outputs import results
from . import runner, scenario

REFERENCE_DIR = Path(__file__).resolve().parents[2] / "tests" / "reference"
CASES = ("case1", "case2")
KEYS = ("altitude_error_rms_m", "altitude_error_max_abs_m", "altitude_error_final_abs_m")
REL_TOL = 0.02       # 2 % of the reference ...
ABS_TOL_M = 0.02     # ... or 2 cm, whichever is larger: floating-point noise across platforms is far below


def reference_path(case):
    return REFERENCE_DIR / f"metrics_{case}.json"


def current_metrics(case):
    sc = scenario.load(case)
    dp = runner.design_point(sc)
    runs = [runner.fly(sc, c, dp=dp) for c in sc.controllers]
    return results.metrics_document(sc, runs)


def compare(case, reference, current):
    """Return (problems, table): every moved metric and a table of reference against current."""
    problems = []
    rows = [("controller", "metric", "reference", "current", "change", "")]
    for ctl, ref in reference["controllers"].items():
        cur = current["controllers"].get(ctl)
        if cur is None:
            problems.append(f"{case}: controller {ctl} missing from the current run")
            continue
        for k in KEYS:
            r, c = ref[k], cur[k]
            tol = max(REL_TOL * abs(r), ABS_TOL_M)
            bad = abs(c - r) > tol
            if bad:
                problems.append(f"{case}: {ctl} {k} moved from {r:.4f} to {c:.4f} (tolerance {tol:.4f})")
            rows.append((ctl, k, f"{r:.4f}", f"{c:.4f}", f"{c - r:+.4f}", "MOVED" if bad else ""))
    cur = current["controllers"]
    if "acrc" in cur and "baseline" in cur and not cur["acrc"]["altitude_error_rms_m"] < cur["baseline"]["altitude_error_rms_m"]:
        problems.append(f"{case}: ACRC altitude-error RMS {cur['acrc']['altitude_error_rms_m']:.4f} m is not below "
                        f"the baseline's {cur['baseline']['altitude_error_rms_m']:.4f} m")
    widths = [max(len(r[i]) for r in rows) for i in range(len(rows[0]))]
    table = "\n".join("  ".join(c.ljust(w) for c, w in zip(r, widths)).rstrip() for r in rows)
    return problems, f"{case}\n{table}"


def write_references(docs):
    """Replace the references of every case in ``docs`` ({case: metrics document}), called once all
    of them are flown: the references are one set, so a signal while they are written is raised after
    the last (an interrupted --update leaves the old set or the new one, never half of each)."""
    from ..interrupts import deferred
    from ..outputs.results import replace_text

    REFERENCE_DIR.mkdir(parents=True, exist_ok=True)
    written = []
    with deferred():
        for case, doc in docs.items():
            keep = {"scenario": doc["scenario"], "tolerance": {"relative": REL_TOL, "absolute_m": ABS_TOL_M},
                    "controllers": {c: {k: m[k] for k in KEYS} for c, m in doc["controllers"].items()}}
            written.append(replace_text(reference_path(case), json.dumps(keep, indent=2) + "\n"))
    return written


def load_reference(case):
    """The committed reference of ``case``, checked like any input: strict JSON (no NaN), every
    controller's metrics finite numbers. A missing or broken file is bad input (exit 2), never a
    metric that moved (exit 1) or a gate that passes on NaN."""
    import math

    from ..errors import ScenarioError

    path = reference_path(case)

    def refuse(what):
        raise ScenarioError(f"{path}: {what}; regenerate it with acrc-jsb regression --update")

    def no_constant(name):
        raise ValueError(f"{name} is not strict JSON")

    def once(pairs):                         # a key given twice: which one the gate checks cannot be known
        keys = [k for k, _ in pairs]
        twice = next((k for k in keys if keys.count(k) > 1), None)
        if twice is not None:
            raise ValueError(f"the key {twice!r} is given twice in one table")
        return dict(pairs)

    try:
        doc = json.loads(path.read_text(encoding="utf-8"), parse_constant=no_constant, object_pairs_hook=once)
    except FileNotFoundError:
        refuse("no such reference file")
    except (OSError, UnicodeDecodeError, ValueError) as exc:
        refuse(f"cannot be read as strict JSON: {' '.join(str(exc).split())}")
    except RecursionError:
        refuse("cannot be read as strict JSON: nested deeper than its decoder reaches")
    if not isinstance(doc, dict):
        refuse("must be a table")
    extra = sorted(set(doc) - {"scenario", "tolerance", "controllers"})
    if extra:                                # what --update never writes, and the gate would never read
        refuse(f"{extra[0]} = {doc[extra[0]]!r}: unknown key; a reference holds scenario, tolerance and controllers")
    if doc.get("scenario") != case:
        refuse(f"scenario = {doc.get('scenario')!r}: must be {case!r}, the case this file is the reference of")
    tol = doc.get("tolerance")
    if tol != {"relative": REL_TOL, "absolute_m": ABS_TOL_M}:
        # the gate's tolerance is the code's; the file records it, so an edit of it is not a silent no-op
        refuse(f"tolerance = {tol!r}: must be the gate's, {{'relative': {REL_TOL}, 'absolute_m': {ABS_TOL_M}}} "
               "(acrc_jsb/studies/regression.py)")
    ctls = doc.get("controllers")
    flown = list(scenario.load(case).controllers)
    if not isinstance(ctls, dict) or sorted(ctls) != sorted(flown):
        refuse(f"controllers = {sorted(ctls) if isinstance(ctls, dict) else ctls!r}: must hold the metrics of "
               f"exactly the controllers {case} flies ({', '.join(flown)})")
    for ctl, m in ctls.items():
        extra = sorted(set(m) - set(KEYS)) if isinstance(m, dict) else []
        if extra:                            # a metric the gate does not compare would pass whatever it says
            refuse(f"controllers.{ctl}.{extra[0]} = {m[extra[0]]!r}: not a metric the gate compares; it compares "
                   f"{', '.join(KEYS)}")
        for k in KEYS:
            v = m.get(k) if isinstance(m, dict) else None
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v < 0:
                refuse(f"controllers.{ctl}.{k} = {v!r}: must be a finite number, 0 or more")
    return doc
