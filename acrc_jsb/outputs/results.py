"""Writing a run's outputs: timeseries CSVs, ``metrics.json`` and figures, all or nothing.

Everything is written into a temporary folder beside the destination and moved into place only
when complete, so an existing output folder is never replaced by a partial result.
"""
from __future__ import annotations

import json
import math
import os
import shutil
import tempfile
from pathlib import Path

from . import plotting
from ..errors import OutputError
from .metrics import summarize


def strict(x):
    """``x`` with every NaN and infinity replaced by None, so that strict JSON parsers read it."""
    if isinstance(x, dict):
        return {k: strict(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [strict(v) for v in x]
    if isinstance(x, complex):
        return {"re": strict(x.real), "im": strict(x.imag)}
    if isinstance(x, float) and not math.isfinite(x):
        return None
    if hasattr(x, "item") and not isinstance(x, (str, bytes)):     # numpy scalars
        return strict(x.item())
    return x


def dumps(doc):
    """Strict JSON text (no NaN, no infinity), indented."""
    return json.dumps(strict(doc), indent=2, allow_nan=False) + "\n"


def write_json(path, doc):
    """Write ``doc`` as strict JSON, atomically (a temporary file renamed into place)."""
    path = Path(path)
    tmp = path.with_name(f".{path.name}.tmp")
    tmp.write_text(dumps(doc))
    os.replace(tmp, path)


def check_destination(out_dir, force):
    """Refuse to replace an existing folder unless forced; refuse a file in the way always."""
    out_dir = Path(out_dir)
    if out_dir.exists() and not out_dir.is_dir():
        raise OutputError(f"{out_dir}: --out = {str(out_dir)!r}: is a file; give a folder")
    if out_dir.exists() and not force:
        raise OutputError(f"{out_dir}: --out = {str(out_dir)!r}: already exists; pass --force to replace it "
                          "(nothing was run or written)")


def metrics_document(scenario, results, partial=False):
    doc = {"scenario": scenario.name, "source": Path(scenario.source).name, "aircraft": scenario.aircraft,
           "complete": not partial, "controllers": {}}
    for r in results:
        m = {"status": r.status}
        if r.reason:
            m["reason"] = r.reason
        if len(r.timeseries):
            m.update(summarize(r.timeseries))
        m.update(r.extra)
        doc["controllers"][r.controller] = m
    return doc


def write_run(out_dir, scenario, results, plots=True, force=True, partial=False):
    """Write everything for one scenario run into ``out_dir`` atomically; return the metrics.

    With ``partial`` (an interrupted run), ``metrics.json`` says ``"complete": false`` and the
    folder's name gets a ``.partial`` suffix, so it can never be taken for a finished run.
    """
    out_dir = Path(out_dir)
    if partial:
        out_dir = out_dir.with_name(out_dir.name + ".partial")
    check_destination(out_dir, force or partial)
    out_dir.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{out_dir.name}.", dir=out_dir.parent))
    try:
        for r in results:
            r.timeseries.to_csv(tmp / f"timeseries_{r.controller}.csv", index=False, float_format="%.9g")
        doc = metrics_document(scenario, results, partial)
        (tmp / "metrics.json").write_text(dumps(doc))
        if plots:
            runs = {r.controller: r.timeseries for r in results if len(r.timeseries)}
            plotting.save_all(runs, tmp, scenario.name)
        if out_dir.exists():
            old = out_dir.parent / f".{out_dir.name}.old"
            if old.exists():
                shutil.rmtree(old)
            out_dir.rename(old)
            tmp.rename(out_dir)
            shutil.rmtree(old)
        else:
            tmp.rename(out_dir)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    doc["written_to"] = str(out_dir)
    return doc


def comparison_table(doc):
    """A short text table of the main metrics, one row per controller."""
    keys = (("status", "status", "{}"), ("altitude_error_rms_m", "h err RMS [m]", "{:.3f}"),
            ("altitude_error_max_abs_m", "h err max [m]", "{:.3f}"),
            ("altitude_error_final_abs_m", "h err last 10 s [m]", "{:.3f}"),
            ("airspeed_max_dev_kmh", "V dev max [km/h]", "{:.3f}"),
            ("alpha_max_dev_deg", "alpha dev max [deg]", "{:.3f}"))
    header = ["controller"] + [k[1] for k in keys]
    rows = [header]
    for name, m in doc["controllers"].items():
        rows.append([name] + [fmt.format(m[k]) if k in m else "-" for k, _, fmt in keys])
    widths = [max(len(r[i]) for r in rows) for i in range(len(header))]
    lines = ["  ".join(c.rjust(w) if i else c.ljust(w) for i, (c, w) in enumerate(zip(r, widths))) for r in rows]
    lines.insert(1, "-" * len(lines[0]))
    notes = [f"  {name}: {m['status']}: {m['reason']}" for name, m in doc["controllers"].items() if m.get("reason")]
    head = f"scenario {doc['scenario']} ({doc.get('aircraft', '')})" + ("" if doc.get("complete", True) else ", PARTIAL")
    return head + "\n" + "\n".join(lines + notes)
