"""Figures: one PNG per response and one overview page, every controller overlaid. Reads results;
computes nothing but the axes' limits.

Each function takes ``{controller: DataFrame}`` and returns the matplotlib figure it drew; the
caller saves it. No ``show()``: the tool runs headless.

- **Titles** name the scenario and its flight condition (``condition``, a text such as
  :func:`acrc_jsb.outputs.report.condition_text` gives: "case2: 3000 m, 95 km/h (designed at
  200 m, 120 km/h): altitude").
- **Commands** are drawn dotted wherever the timeseries has a command column (altitude, airspeed,
  heading, pitch, bank, throttle, elevators): once, in black, where every controller was given the
  same (the scenario's schedule); else each controller's own in its colour (the autopilot's inner
  commands, such as ``pitch_cmd_deg``, differ from one controller to the next).
- **The start-up transient.** A run starts from the trim of the initial condition while the
  autopilot, designed elsewhere, takes over: in its first second the elevator jumps and the pitch
  rate reaches -28 deg/s in case 2, against a few deg/s for the rest of the flight. Autoscaled, that
  second flattens everything after it. So each axis' y-range is set by the curves after
  ``STARTUP_S`` (2 s); where the whole range is more than ``CLIP_RATIO`` times that, the transient
  is clipped and marked: the first 2 s shaded, a triangle on the top or bottom edge at each
  clipped extreme (in the curve's colour), and the transient's full range written in the shaded
  corner. Chosen over a second, zoomed panel because it keeps one panel per figure (the paper's
  figures, and a compact overview), the transient's numbers stay on the page (and in
  ``metrics.json``, e.g. ``pitch_rate_max_abs_degps``), and where the transient hides nothing the
  figure is autoscaled as before.
- **Adaptive figures** are drawn for the adaptive controllers only, and a figure whose signal is
  zero (or absent) in every run is left out: a channel that does not adapt, such as the throttle
  when only the elevator channel is on, gives no ``adaptive_throttle.png``.
- **overview.png**: altitude error, airspeed, angle of attack, elevator, adaptive increment and
  parameter norm on one page, one legend, for a report.
"""
from __future__ import annotations

import os
import re
from pathlib import Path

# figures are drawn to files, never shown: the file backend, whatever MPLBACKEND says (an unknown
# one would stop matplotlib's import, and a run with it)
os.environ["MPLBACKEND"] = "Agg"
import matplotlib  # noqa: E402
import numpy as np  # noqa: E402

matplotlib.use("Agg")
import matplotlib.pyplot as plt

STYLE = {"baseline": {"color": "#444444", "ls": "--", "label": "baseline"},
         "acrc": {"color": "#d62728", "ls": "-", "label": "ACRC (Chebyshev)"},
         "nn": {"color": "#1f77b4", "ls": "-.", "label": "neural network"}}

# (file stem, column, y label, command column or None); the paper's Figs. 3-11 and 13-21.
RESPONSES = (
    ("altitude", "altitude_m", "altitude [m]", "altitude_cmd_m"),
    ("altitude_error", "altitude_error_m", "altitude error, command - altitude [m]", None),
    ("velocity", "airspeed_kmh", "true airspeed [km/h]", "airspeed_cmd_kmh"),
    ("alpha", "alpha_deg", "angle of attack [deg]", None),
    ("pitch_rate", "pitch_rate_degps", "pitch rate [deg/s]", None),
    ("pitch", "pitch_deg", "pitch angle [deg]", "pitch_cmd_deg"),
    ("throttle", "throttle_norm", "throttle (after its lag) [0-1]", "throttle_cmd_norm"),
    ("elevator_left", "elevator_left_deg", "left elevator [deg, TE down]", "elevator_cmd_deg"),
    ("elevator_right", "elevator_right_deg", "right elevator [deg, TE down]", "elevator_cmd_deg"),
    ("heading", "heading_deg", "heading [deg]", "heading_cmd_deg"),
    ("bank", "bank_deg", "bank angle [deg]", "bank_cmd_deg"),
)

# The adaptive signals (the paper's Figs. 12 and 22) and what drives them: adaptive controllers only.
ADAPTIVE = (
    ("adaptive_elevator", "u_ad_elevator_deg", "adaptive elevator signal u_ad [deg]"),
    ("adaptive_throttle", "u_ad_throttle_norm", "adaptive throttle signal u_ad [norm]"),
    ("model_error_altitude", "model_error_altitude_m", "plant - linear model, altitude [m]"),
    ("matched_error_elevator", "matched_error_elevator_deg", "matched filtered error, elevator [deg]"),
    ("adaptive_param_norm", "adaptive_param_norm", "norm of the adaptive parameters [-]"),
)

# The overview page, row by row: (column, y label, command column or None, adaptive only).
OVERVIEW = (
    ("altitude_error_m", "altitude error [m]", None, False),
    ("airspeed_kmh", "true airspeed [km/h]", "airspeed_cmd_kmh", False),
    ("alpha_deg", "angle of attack [deg]", None, False),
    ("elevator_left_deg", "elevator (left) [deg, TE down]", None, False),
    ("u_ad_elevator_deg", "adaptive elevator increment [deg]", None, True),
    ("adaptive_param_norm", "adaptive parameter norm [-]", None, True),
)

STARTUP_S = 2.0            # the start-up transient: the y-range is set by what follows it
CLIP_RATIO = 3.0           # clip where the start-up would squeeze the rest into a third of the axis or less
MIN_SPAN_FRACTION = 0.05   # the later part's axis spans at least this fraction of the whole range
PAD_FRACTION = 0.08        # margin above and below the later part's range
NOTE_ROOM_FRACTION = 0.2   # more room on top where clipped, for the note on the start-up
MATCH_TOL = 1e-9           # commands this close in every run are one command


def _style(name):
    return STYLE.get(name, {"label": name})


def _label(name):
    return _style(name).get("label", name)


def figure_title(scenario_name, condition, what):
    """The figure title: the scenario, its flight condition where given, and what is drawn."""
    parts = [scenario_name, condition, what.replace("_", " ")]
    return ": ".join(p for p in parts if p)


def _unit(ylabel):
    """The unit in a label's last brackets ('pitch rate [deg/s]' -> 'deg/s'), or ''."""
    found = re.findall(r"\[([^\]]*)\]", ylabel)
    return found[-1].split(",")[0].strip() if found else ""


def steady_limits(curves, startup_s=STARTUP_S):
    """The y-limits ``(lo, hi)`` set by the curves after ``startup_s``, or None where autoscaling
    hides nothing (the start-up stays within ``CLIP_RATIO`` of them) or nothing follows it.

    ``curves`` is a sequence of ``(time_s, y)`` arrays.
    """
    every = [y[np.isfinite(y)] for _, y in curves]
    late = [y[(t >= startup_s) & np.isfinite(y)] for t, y in curves]
    every, late = [y for y in every if len(y)], [y for y in late if len(y)]
    if not late:
        return None
    lo_all, hi_all = min(y.min() for y in every), max(y.max() for y in every)
    lo, hi = min(y.min() for y in late), max(y.max() for y in late)
    span = max(hi - lo, MIN_SPAN_FRACTION * (hi_all - lo_all))
    mid = 0.5 * (lo + hi)
    lo, hi = mid - 0.5 * span - PAD_FRACTION * span, mid + 0.5 * span + PAD_FRACTION * span
    if hi_all - lo_all <= CLIP_RATIO * (hi - lo):
        return None
    return float(lo), float(hi)


def _shared_command(runs, command):
    """The command every run was given, as (time_s, values) of the longest run, or None where
    they differ (a shorter run, one that diverged, must match the longest over its length)."""
    have = [df for df in runs.values() if command in df and len(df)]
    longest = max(have, key=len)
    ref = longest[command].to_numpy(float)
    for df in have:
        y = df[command].to_numpy(float)
        if not np.allclose(y, ref[:len(y)], atol=MATCH_TOL, rtol=0.0, equal_nan=True):
            return None
    return longest["time_s"].to_numpy(float), ref


def _draw_commands(ax, runs, command):
    """Draw ``command`` dotted: one black line where shared, else one per controller; return the lines."""
    if not any(command in df and len(df) for df in runs.values()):
        return []
    shared = _shared_command(runs, command)
    if shared is not None:
        return ax.plot(*shared, color="k", lw=0.9, ls=":", label="command")
    lines = []
    for name, df in runs.items():
        if command in df:
            color = _style(name).get("color")
            lines += ax.plot(df["time_s"], df[command], color=color, lw=0.9, ls=":",
                             label=f"{_label(name)} command")
    return lines


def _mark_clipped(ax, lines, limits, unit):
    """Clip the axis to ``limits`` (with room on top for a note), shade the start-up, mark each
    clipped extreme on the edge it leaves by and write the start-up's whole range."""
    lo, hi = limits[0], limits[1] + NOTE_ROOM_FRACTION * (limits[1] - limits[0])
    t0 = min(float(np.nanmin(ln.get_xdata())) for ln in lines)
    ax.axvspan(t0, STARTUP_S, color="0.88", zorder=0, lw=0)
    y_all = []
    for ln in lines:
        t, y = np.asarray(ln.get_xdata(), float), np.asarray(ln.get_ydata(), float)
        for edge, beyond, marker in ((hi, y > hi, "^"), (lo, y < lo, "v")):
            if beyond.any():
                i = np.flatnonzero(beyond)[np.argmax(np.abs(y[beyond] - edge))]
                ax.plot(t[i], edge, marker, color=ln.get_color(), ms=6, clip_on=False, zorder=6)
        y_all.append(y[np.isfinite(y)])
    y_all = np.concatenate(y_all)
    ax.set_ylim(lo, hi)
    ax.text(0.01, 0.97, f"start-up ({STARTUP_S:g} s, shaded) clipped:\n{y_all.min():.3g} to {y_all.max():.3g} {unit}",
            transform=ax.transAxes, ha="left", va="top", fontsize=7, zorder=7,
            bbox={"boxstyle": "round,pad=0.25", "fc": "white", "ec": "0.7", "alpha": 0.9})


def draw_panel(ax, runs, column, ylabel, command=None):
    """One response on ``ax``: every controller, the command where there is one, the start-up
    clipped where it would hide the rest."""
    lines = []
    for name, df in runs.items():
        if column in df and len(df):
            lines += ax.plot(df["time_s"], df[column], lw=1.4, **_style(name))
    if command is not None:
        lines += _draw_commands(ax, runs, command)
    ax.set_ylabel(ylabel)
    ax.grid(True, alpha=0.3)
    limits = steady_limits([(np.asarray(ln.get_xdata(), float), np.asarray(ln.get_ydata(), float)) for ln in lines])
    if limits is not None:
        _mark_clipped(ax, lines, limits, _unit(ylabel))


def response_figure(runs, column, ylabel, command=None, title=""):
    """One response in a figure of its own (:func:`draw_panel`), titled, with its legend."""
    fig, ax = plt.subplots(figsize=(7.5, 4.0), dpi=110)
    draw_panel(ax, runs, column, ylabel, command)
    ax.set_xlabel("time [s]")
    ax.set_title(title, fontsize=10)
    if ax.lines:
        ax.legend(loc="best", fontsize=8)
    tight(fig)
    return fig


def adapts(runs, column):
    """Whether ``column`` is non-zero somewhere in some run (a channel that adapts)."""
    return any(column in df and bool((df[column].fillna(0.0) != 0.0).any()) for df in runs.values())


def overview_figure(runs, title=""):
    """One page for a report: the responses of :data:`OVERVIEW` in a 3 x 2 grid, one legend."""
    adaptive = {k: v for k, v in runs.items() if "u_ad_elevator_deg" in v}
    fig, axes = plt.subplots(3, 2, figsize=(11.0, 8.2), dpi=110, sharex=True)
    for ax, (column, ylabel, command, adaptive_only) in zip(axes.flat, OVERVIEW):
        if adaptive_only and not adaptive:
            ax.text(0.5, 0.5, "no adaptive controller in this run", transform=ax.transAxes,
                    ha="center", va="center", color="0.4")
            ax.set_ylabel(ylabel)
            ax.set_yticks([])
            continue
        draw_panel(ax, adaptive if adaptive_only else runs, column, ylabel, command)
    for ax in axes[-1]:
        ax.set_xlabel("time [s]")
    handles = {}
    for ax in axes.flat:
        for h, lab in zip(*ax.get_legend_handles_labels()):
            handles.setdefault(lab, h)
    fig.suptitle(title, fontsize=12)
    fig.legend(handles.values(), handles.keys(), loc="upper center", bbox_to_anchor=(0.5, 0.96),
               ncol=max(len(handles), 1), fontsize=9, frameon=False)
    tight(fig, rect=(0.0, 0.0, 1.0, 0.935))
    return fig


def tight(fig, **kw):
    """``fig.tight_layout``; where it cannot fit (long controller names) the layout stays as it is,
    without matplotlib's two-line UserWarning on stderr."""
    import warnings

    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message="Tight layout not applied", category=UserWarning)
        fig.tight_layout(**kw)


def _save(fig, path):
    fig.savefig(path)
    plt.close(fig)
    return path.name


PLOT_MAX = 1e100     # beyond it a value cannot share an axis with anything (its span overflows)


def plottable(runs):
    """``runs`` with every value beyond :data:`PLOT_MAX` in magnitude (finite, from an element that
    is not ours: a parameter norm of 1.7e308) left out as NaN, and the (controller, column) pairs
    that had one: their axes overflowed, and every figure of every controller was lost."""
    out, dropped = {}, []
    for name, df in runs.items():
        cols = [c for c in df.columns if df[c].dtype.kind == "f"]
        huge = [c for c in cols if (np.abs(df[c].to_numpy()) > PLOT_MAX).any()]
        if huge:
            df = df.copy()
            for c in huge:
                df.loc[np.abs(df[c].to_numpy()) > PLOT_MAX, c] = np.nan
            dropped += [(name, c) for c in huge]
        out[name] = df
    return out, dropped


def save_all(runs, out_dir, scenario_name, condition=""):
    """Write the overview and every response figure into ``out_dir``; return the file names
    written, the overview first. ``condition`` (the flight condition as text) goes in every title.
    Values no axis can hold are left out, with one line on stderr naming them (:func:`plottable`)."""
    import sys

    out_dir = Path(out_dir)
    runs, dropped = plottable(runs)
    if dropped:
        print(f"acrc-jsb: warning: the figures leave out values beyond {PLOT_MAX:g} in magnitude (the CSVs hold them): "
              + ", ".join(f"{n} {c}" for n, c in dropped), file=sys.stderr)
    with np.errstate(all="ignore"):
        return _save_all(runs, out_dir, scenario_name, condition)


def _save_all(runs, out_dir, scenario_name, condition):
    overview = overview_figure(runs, figure_title(scenario_name, condition, "overview"))
    written = [_save(overview, out_dir / "overview.png")]
    for stem, column, ylabel, command in RESPONSES:
        fig = response_figure(runs, column, ylabel, command, title=figure_title(scenario_name, condition, stem))
        written.append(_save(fig, out_dir / f"{stem}.png"))
    adaptive = {k: v for k, v in runs.items() if "u_ad_elevator_deg" in v}
    for stem, column, ylabel in ADAPTIVE:
        if adapts(adaptive, column):
            fig = response_figure(adaptive, column, ylabel, title=figure_title(scenario_name, condition, stem))
            written.append(_save(fig, out_dir / f"{stem}.png"))
    return written


def close(fig):
    plt.close(fig)


def suite_figure(df, controllers, harm_ratio, title=""):
    """Each retrofit's altitude-error RMS over the baseline's, per scenario: the median of its
    flights as a dot, every flight as a small mark, flights not completed as a red x at the top;
    1 and the harm threshold drawn across. The axis is zoomed on the ratios, not started at 0."""
    retro = [c for c in controllers if c != "baseline"]
    names = list(dict.fromkeys(df.scenario))
    fig, ax = plt.subplots(figsize=(max(7.5, 0.9 * len(names) + 2), 4.6), dpi=110)
    width = 0.6 / max(len(retro), 1)
    ratios = df[df.controller.isin(retro)].ratio_to_baseline.dropna()
    top = max(harm_ratio + 0.03, float(ratios.max()) + 0.02 if len(ratios) else harm_ratio + 0.03)
    bottom = max(0.0, float(ratios.min()) - 0.03) if len(ratios) else 0.0
    for j, c in enumerate(retro):
        st = _style(c)
        for i, name in enumerate(names):
            sub = df[(df.scenario == name) & (df.controller == c)]
            r = sub.ratio_to_baseline.dropna()
            x = i + (j - (len(retro) - 1) / 2) * width
            if len(r):
                ax.plot([x] * len(r), r, "_", color=st.get("color"), ms=8, alpha=0.6)
                ax.plot(x, r.median(), "o", color=st.get("color"), ms=7, label=st.get("label", c) if i == 0 else None)
            base_ok = df[(df.scenario == name) & (df.controller == "baseline")].status.eq("ok").any()
            if base_ok and (sub.status != "ok").any():
                ax.plot(x, top - 0.01, "rx", ms=9, mew=2, label="not completed" if i == 0 and j == 0 else None)
    ax.axhline(1.0, color="k", lw=0.8)
    ax.axhline(harm_ratio, color="r", lw=0.8, ls="--", label=f"harm: {harm_ratio:g} x the baseline")
    ax.set_ylim(bottom, top)
    ax.set_xticks(np.arange(len(names)))
    ax.set_xticklabels([n.replace("suite_", "") for n in names], rotation=30, ha="right", fontsize=8)
    ax.set_ylabel("altitude-error RMS over the baseline's")
    ax.set_title(title or "the controllers across the suite")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8, loc="lower left")
    tight(fig)
    return fig
