"""One page per run, ``report.html``: what was flown, how each controller did, and every figure.

The page is self-contained: the figures are inline (base64 PNG data URIs), the style sheet is in
the page, and there is no script, no web font and no address outside it. Its Content-Security-Policy
forbids every request but ``data:`` images, so it opens from disk, mailed or archived, with no
server and no network, and looks the same everywhere. Every text taken from a scenario or a
metrics document is HTML-escaped.

:func:`write_report` writes it; :func:`render` is the page as text (pure, for tests);
:func:`condition_text` is the flight condition in words, for the page and the figures' titles.
"""
from __future__ import annotations

import base64
import html
import importlib.metadata
import platform
import shlex
from datetime import datetime, timezone
from pathlib import Path

from .. import __version__

# the summary table: (metric key, column heading, format); every metric is in the full table below it
SUMMARY = (("altitude_error_rms_m", "altitude error RMS [m]", "{:.3f}"),
           ("altitude_error_max_abs_m", "altitude error max [m]", "{:.3f}"),
           ("altitude_error_final_abs_m", "altitude error, last 10 s [m]", "{:.3f}"),
           ("airspeed_max_dev_kmh", "airspeed deviation max [km/h]", "{:.3f}"),
           ("alpha_max_dev_deg", "alpha deviation max [deg]", "{:.3f}"))
LEAD_FIGURE = "overview"        # drawn across the page, before the others

CSS = """
body { font-family: system-ui, -apple-system, "Segoe UI", Roboto, "Helvetica Neue", Arial, sans-serif;
       margin: 2rem auto; max-width: 80rem; padding: 0 1.5rem; color: #1d1d1f; line-height: 1.45; }
h1 { font-size: 1.6rem; margin-bottom: 0.2rem; }
h2 { font-size: 1.2rem; margin-top: 2rem; border-bottom: 1px solid #ddd; padding-bottom: 0.2rem; }
.description { font-size: 1.05rem; margin-top: 0; color: #333; }
.partial { background: #fff3cd; border: 1px solid #e0c060; padding: 0.5rem 0.8rem; border-radius: 4px; }
dl.facts { display: grid; grid-template-columns: max-content 1fr; gap: 0.25rem 1.2rem; }
dl.facts dt { font-weight: 600; color: #555; }
dl.facts dd { margin: 0; }
.wide { overflow-x: auto; }
table { border-collapse: collapse; font-size: 0.92rem; margin: 0.5rem 0; }
th, td { border: 1px solid #d0d0d0; padding: 0.3rem 0.6rem; text-align: left; vertical-align: top; }
th { background: #f3f3f5; }
td.num { text-align: right; font-variant-numeric: tabular-nums; }
.status { font-weight: 600; padding: 0.05rem 0.45rem; border-radius: 3px; white-space: nowrap; }
.status-ok { background: #d8f0dc; color: #14531f; }
.status-bad { background: #f8d7da; color: #7a1620; }
code, pre { font-family: ui-monospace, "SFMono-Regular", Menlo, Consolas, monospace; font-size: 0.88rem; }
pre { background: #f6f6f8; border: 1px solid #e0e0e0; padding: 0.4rem 0.7rem; margin: 0; white-space: pre-wrap;
      word-break: break-all; }
.figures { display: grid; grid-template-columns: repeat(auto-fill, minmax(30rem, 1fr)); gap: 1rem; }
figure { margin: 0; }
figure img { width: 100%; height: auto; border: 1px solid #e4e4e4; }
figure.lead { margin-bottom: 1rem; }
figcaption { font-size: 0.85rem; color: #555; text-align: center; }
footer { margin-top: 2.5rem; font-size: 0.85rem; color: #666; }
@media print { body { margin: 0; max-width: none; } figure { break-inside: avoid; } }
"""
# no request but inline images: the page must need nothing outside itself
CSP = "default-src 'none'; img-src data:; style-src 'unsafe-inline'"


def _e(text):
    """``text`` HTML-escaped, quotes included."""
    return html.escape(str(text), quote=True)


def _number(x):
    """A flight-condition number: at most one decimal, none where whole (95.00000001 -> '95')."""
    return f"{round(float(x), 1):g}"


def _point(p, heading=False):
    text = f"{_number(p.altitude_m)} m, {_number(p.speed_kmh)} km/h"
    if heading and p.heading_deg:
        text += f", heading {_number(p.heading_deg)} deg"
    return text


def condition_text(scenario):
    """The flight condition in words: '3000 m, 95 km/h (designed at 200 m, 120 km/h)'."""
    return f"{_point(scenario.initial, heading=True)} (designed at {_point(scenario.design_point)})"


def _command_text(step):
    """A command step in words: 'from 10 s: altitude 3020 m, airspeed 100 km/h'."""
    parts = [f"{name} {_number(v)} {unit}" for name, v, unit in
             (("altitude", step.altitude_m, "m"), ("airspeed", step.speed_kmh, "km/h"),
              ("heading", step.heading_deg, "deg")) if v is not None]
    return f"from {step.time_s:g} s: {', '.join(parts)}"


def _conditions_text(conditions):
    """The disturbances and faults in one line each, or an empty list where there are none."""
    if conditions is None or conditions.empty:
        return []
    lines = [f"{name}: {_settings_text(getattr(conditions, name))}"
             for name in ("turbulence", "wind", "gust", "sensor_noise") if getattr(conditions, name)]
    lines += [f"fault: {_settings_text(f)}" for f in conditions.faults]
    return lines


def _settings_text(table):
    return ", ".join(f"{k} = {v}" for k, v in table.items())


def versions():
    """The versions that made the run: acrc-jsb, JSBSim, Python."""
    return {"acrc-jsb": __version__, "JSBSim": importlib.metadata.version("jsbsim"),
            "Python": platform.python_version()}


def _value(v):
    """A metric as table text."""
    if v is None:
        return "-"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float):
        return f"{v:.0f}" if abs(v) >= 1e4 else f"{v:#.4g}"
    return str(v)


def _status(m):
    """A controller's status badge, with its reason where it has one."""
    status = m.get("status", "unknown")
    badge = f'<span class="status status-{"ok" if status == "ok" else "bad"}">{_e(status)}</span>'
    return badge + (f" {_e(m['reason'])}" if m.get("reason") else "")


def summary_table(doc):
    """One row per controller: its status (and reason) and the main metrics."""
    head = "".join(f"<th>{_e(h)}</th>" for h in ["controller", "status"] + [s[1] for s in SUMMARY])
    rows = []
    for name, m in doc["controllers"].items():
        cells = "".join(f'<td class="num">{_e(fmt.format(m[k]) if m.get(k) is not None else "-")}</td>'
                        for k, _, fmt in SUMMARY)
        rows.append(f'<tr data-controller="{_e(name)}"><th scope="row">{_e(name)}</th>'
                    f"<td>{_status(m)}</td>{cells}</tr>")
    return f'<div class="wide"><table class="summary"><thead><tr>{head}</tr></thead><tbody>{"".join(rows)}</tbody></table></div>'


def metrics_table(doc):
    """Every metric of every controller: one row per metric, one column per controller."""
    names = list(doc["controllers"])
    keys = list(dict.fromkeys(k for m in doc["controllers"].values() for k in m if k not in ("status", "reason")))
    head = "".join(f"<th>{_e(n)}</th>" for n in ["metric"] + names)
    rows = ["<tr><th scope=\"row\"><code>{}</code></th>{}</tr>".format(
        _e(k), "".join(f'<td class="num">{_e(_value(doc["controllers"][n].get(k)))}</td>' for n in names))
        for k in keys]
    return f'<div class="wide"><table class="metrics"><thead><tr>{head}</tr></thead><tbody>{"".join(rows)}</tbody></table></div>'


def _facts(pairs):
    return '<dl class="facts">' + "".join(f"<dt>{_e(k)}</dt><dd>{v}</dd>" for k, v in pairs) + "</dl>"


def scenario_facts(doc, scenario):
    """What was flown: condition, aircraft, file, duration, rates, commands, disturbances."""
    commands = "<br>".join(_e(_command_text(c)) for c in scenario.commands) or "hold the initial condition"
    pairs = [("flight condition", _e(condition_text(scenario))),
             ("aircraft", _e(doc.get("aircraft", scenario.aircraft))),
             ("scenario file", f"<code>{_e(doc.get('source', Path(scenario.source).name))}</code>"),
             ("duration", _e(f"{scenario.duration_s:g} s")),
             ("rates", _e(f"JSBSim {scenario.sim_hz:g} Hz, controllers {scenario.control_hz:g} Hz")),
             ("commands", commands)]
    conditions = _conditions_text(scenario.conditions)
    if conditions:
        pairs.append(("disturbances and faults", "<br>".join(_e(c) for c in conditions)))
    pairs.append(("controllers", _e(", ".join(doc["controllers"]))))
    return _facts(pairs)


def _figure(name, png):
    stem = Path(name).stem
    uri = "data:image/png;base64," + base64.b64encode(png).decode("ascii")
    cls = ' class="lead"' if stem == LEAD_FIGURE else ""
    caption = _e(stem.replace("_", " "))
    return f'<figure{cls}><img src="{uri}" alt="{caption}"><figcaption>{caption}</figcaption></figure>'


def figures_html(figures):
    """The lead figure across the page, the others in a grid; ``figures`` maps file names to PNG bytes."""
    lead = [_figure(n, b) for n, b in figures.items() if Path(n).stem == LEAD_FIGURE]
    rest = [_figure(n, b) for n, b in figures.items() if Path(n).stem != LEAD_FIGURE]
    return "".join(lead) + (f'<div class="figures">{"".join(rest)}</div>' if rest else "")


def render(doc, scenario, command_line, figures, generated=None):
    """The report as HTML text. ``figures`` maps file names to PNG bytes; ``command_line`` is a
    string or an argument list; ``generated`` a UTC datetime (default: now)."""
    generated = generated or datetime.now(timezone.utc)
    if not isinstance(command_line, str):
        command_line = shlex.join(str(a) for a in command_line)
    name = doc.get("scenario", scenario.name)
    partial = "" if doc.get("complete", True) else (
        '<p class="partial"><strong>Partial run:</strong> interrupted before every controller had flown; '
        "the metrics below are of what was flown.</p>")
    versions_html = _facts([(k, f"<code>{_e(v)}</code>") for k, v in versions().items()]
                           + [("command line", f"<pre><code>{_e(command_line)}</code></pre>"),
                              ("generated", _e(generated.astimezone(timezone.utc).strftime("%Y-%m-%d %H:%M:%S UTC")))])
    body = (f"<h1>acrc-jsb run: {_e(name)}</h1>"
            f'<p class="description">{_e(scenario.description) or "(no description)"}</p>{partial}'
            f"{scenario_facts(doc, scenario)}"
            f"<h2>Results</h2>{summary_table(doc)}"
            f"<h2>Figures</h2>{figures_html(figures) or '<p>No figures were drawn (--no-plots).</p>'}"
            f"<h2>All metrics</h2>{metrics_table(doc)}"
            f"<h2>Provenance</h2>{versions_html}"
            "<footer>Written by acrc-jsb; this page is self-contained (figures inline, no network).</footer>")
    return ("<!DOCTYPE html>\n"
            f'<html lang="en"><head><meta charset="utf-8">'
            f'<meta http-equiv="Content-Security-Policy" content="{CSP}">'
            '<meta name="viewport" content="width=device-width, initial-scale=1">'
            f"<title>{_e(name)}: {_e(condition_text(scenario))} - acrc-jsb</title>"
            f"<style>{CSS}</style></head>\n<body>{body}</body></html>\n")


def write_report(folder, doc, scenario, command_line, figures):
    """Write ``folder/report.html`` for a run; return its path.

    ``doc`` is the run's metrics document (``metrics.json``), ``scenario`` the
    :class:`~acrc_jsb.studies.scenario.Scenario` flown, ``command_line`` the command that made the
    run (a string or an argument list), ``figures`` the PNG files to include, in order: names in
    ``folder`` (as :func:`acrc_jsb.outputs.plotting.save_all` returns them) or paths.
    """
    folder = Path(folder)
    pngs = {Path(f).name: (folder / f).read_bytes() for f in figures}
    path = folder / "report.html"
    # surrogateescape: a path the locale could not decode (LANG=C, a non-ASCII folder) is written
    # back as the bytes it was; written beside and moved into place, so it is whole or absent
    from .results import replace_file

    text = render(doc, scenario, command_line, pngs)
    return replace_file(path, lambda tmp: tmp.write_text(_as_utf8(text), encoding="utf-8"))


def _as_utf8(text):
    """The page's text as UTF-8 it declares: a path that reached Python as surrogates (LANG=C, a
    folder named naïve) is given back as the characters its bytes were; bytes that are no UTF-8 at
    all (a name holding 0xff) are shown escaped, \\xff, never written raw."""
    return text.encode("utf-8", "surrogateescape").decode("utf-8", "backslashreplace")
