"""Figures: one PNG per response, every controller overlaid. Reads results, computes nothing.

Each function takes ``{controller: DataFrame}`` and returns the matplotlib figure it drew; the
caller saves it. No ``show()``: the tool runs headless.
"""
from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

STYLE = {"baseline": dict(color="#444444", ls="--", label="baseline"),
         "acrc": dict(color="#d62728", ls="-", label="ACRC (Chebyshev)"),
         "nn": dict(color="#1f77b4", ls="-.", label="neural network")}

# (file stem, column, y label, command column or None); the paper's Figs. 3-11 and 13-21.
RESPONSES = (
    ("altitude", "altitude_m", "altitude [m]", "altitude_cmd_m"),
    ("altitude_error", "altitude_error_m", "altitude error, command - altitude [m]", None),
    ("velocity", "airspeed_kmh", "true airspeed [km/h]", "airspeed_cmd_kmh"),
    ("alpha", "alpha_deg", "angle of attack [deg]", None),
    ("pitch_rate", "pitch_rate_degps", "pitch rate [deg/s]", None),
    ("pitch", "pitch_deg", "pitch angle [deg]", None),
    ("throttle", "throttle_norm", "throttle (after its lag) [0-1]", None),
    ("elevator_left", "elevator_left_deg", "left elevator [deg, TE down]", None),
    ("elevator_right", "elevator_right_deg", "right elevator [deg, TE down]", None),
    ("heading", "heading_deg", "heading [deg]", "heading_cmd_deg"),
    ("bank", "bank_deg", "bank angle [deg]", None),
)


# The adaptive signals (the paper's Figs. 12 and 22) and what drives them: adaptive controllers only.
ADAPTIVE = (
    ("adaptive_elevator", "u_ad_elevator_deg", "adaptive elevator signal u_ad [deg]"),
    ("adaptive_throttle", "u_ad_throttle_norm", "adaptive throttle signal u_ad [norm]"),
    ("model_error_altitude", "model_error_altitude_m", "plant - linear model, altitude [m]"),
    ("matched_error_elevator", "matched_error_elevator_deg", "matched filtered error, elevator [deg]"),
    ("adaptive_param_norm", "adaptive_param_norm", "norm of the adaptive parameters [-]"),
)


def _style(name):
    return STYLE.get(name, dict(label=name))


def response_figure(runs, column, ylabel, command=None, title=""):
    fig, ax = plt.subplots(figsize=(7.5, 4.0), dpi=110)
    for name, df in runs.items():
        if column in df:
            ax.plot(df["time_s"], df[column], lw=1.4, **_style(name))
    if command is not None:
        first = next(iter(runs.values()))
        if command in first:
            ax.plot(first["time_s"], first[command], color="k", lw=0.8, ls=":", label="command")
    ax.set_xlabel("time [s]")
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize=8)
    fig.tight_layout()
    return fig


def save_all(runs, out_dir, scenario_name):
    """Write every response figure; return the file names written."""
    written = []
    for stem, column, ylabel, command in RESPONSES:
        fig = response_figure(runs, column, ylabel, command, title=f"{scenario_name}: {stem.replace('_', ' ')}")
        path = out_dir / f"{stem}.png"
        fig.savefig(path)
        plt.close(fig)
        written.append(path.name)
    adaptive = {k: v for k, v in runs.items() if "u_ad_elevator_deg" in v}
    if adaptive:
        for stem, column, ylabel in ADAPTIVE:
            fig = response_figure(adaptive, column, ylabel, title=f"{scenario_name}: {stem.replace('_', ' ')}")
            path = out_dir / f"{stem}.png"
            fig.savefig(path)
            plt.close(fig)
            written.append(path.name)
    return written


def close(fig):
    plt.close(fig)


def suite_figure(df, controllers, harm_ratio, title=""):
    """Each retrofit's altitude-error RMS over the baseline's, per scenario: the median of its
    flights as a dot, every flight as a small mark, flights not completed as a red x at the top;
    1 and the harm threshold drawn across. The axis is zoomed on the ratios, not started at 0."""
    import numpy as np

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
    fig.tight_layout()
    return fig
