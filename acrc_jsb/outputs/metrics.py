"""Metrics of one timeseries: pure functions of arrays, no JSBSim, no plotting.

The contract keys (``metrics.json``): ``altitude_error_rms_m``, ``altitude_error_max_abs_m``,
``altitude_error_final_abs_m`` (mean |error| over the last 10 s), ``airspeed_max_dev_kmh`` (largest
|airspeed - command|), ``alpha_max_dev_deg`` (largest |alpha - alpha at t = 0|, the deviation from
the trim of the condition flown).
"""
from __future__ import annotations

import numpy as np

FINAL_WINDOW_S = 10.0


def altitude_metrics(t_s, error_m, final_window_s=FINAL_WINDOW_S):
    t_s = np.asarray(t_s, float)
    e = np.asarray(error_m, float)
    final = t_s >= t_s[-1] - final_window_s
    return {
        "altitude_error_rms_m": float(np.sqrt(np.mean(e**2))),
        "altitude_error_max_abs_m": float(np.max(np.abs(e))),
        "altitude_error_final_abs_m": float(np.mean(np.abs(e[final]))),
    }


def step_response(t_s, y, t_step_s, y_before, y_after):
    """Overshoot [fraction of the step] and 90 % rise time [s] of a step at ``t_step_s``."""
    t_s = np.asarray(t_s, float)
    y = np.asarray(y, float)
    after = t_s >= t_step_s
    size = y_after - y_before
    x = (y[after] - y_before) / size
    overshoot = max(0.0, float(np.max(x) - 1.0))
    k = np.argmax(x >= 0.9)
    rise = float(t_s[after][k] - t_step_s) if x[k] >= 0.9 else float("nan")
    return {"overshoot": overshoot, "rise_time_90_s": rise}


def settling_time(t_s, error, band):
    """Last time |error| leaves ``band`` (0 if it never does); NaN if it ends outside."""
    t_s = np.asarray(t_s, float)
    outside = np.abs(np.asarray(error, float)) > band
    if outside[-1]:
        return float("nan")
    if not outside.any():
        return 0.0
    return float(t_s[np.nonzero(outside)[0][-1] + 1])


def summarize(df):
    """All metrics of one controller's timeseries (a DataFrame in the output units)."""
    t = df["time_s"].to_numpy()
    out = altitude_metrics(t, df["altitude_error_m"].to_numpy())
    dv = df["airspeed_kmh"].to_numpy() - df["airspeed_cmd_kmh"].to_numpy()
    alpha = df["alpha_deg"].to_numpy()
    out["airspeed_max_dev_kmh"] = float(np.max(np.abs(dv)))
    out["airspeed_error_rms_kmh"] = float(np.sqrt(np.mean(dv**2)))
    out["alpha_max_dev_deg"] = float(np.max(np.abs(alpha - alpha[0])))
    out["pitch_rate_max_abs_degps"] = float(np.max(np.abs(df["pitch_rate_degps"].to_numpy())))
    el = df["elevator_left_deg"].to_numpy()
    out["elevator_max_abs_deg"] = float(np.max(np.abs(el)))
    out["elevator_max_dev_deg"] = float(np.max(np.abs(el - el[0])))
    out["altitude_settling_time_1m_s"] = settling_time(t, df["altitude_error_m"].to_numpy(), 1.0)
    if "adaptive_param_norm" in df:
        n = df["adaptive_param_norm"].to_numpy()
        out["adaptive_param_norm_max"] = float(np.max(n))
    return out
