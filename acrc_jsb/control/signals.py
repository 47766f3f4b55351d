"""What the controllers measure, what they are commanded, and what every step logs: named records.

``MEASUREMENTS`` is the one declaration of the measurement vector, in SI (the adapter reads the
matching JSBSim properties in this order, :data:`acrc_jsb.sim.properties.MEASURED`). ``LOG`` is
the row of the timeseries contract, in output units (deg, km/h, m, norm); its adaptive columns are
left out of a baseline-only run's table.
"""
from __future__ import annotations

import numpy as np

F8 = np.float64

# name (SI unit in the suffix), in the order the adapter reads them
MEASUREMENTS = (
    "altitude_m", "airspeed_mps", "climb_rate_mps", "alpha_rad", "beta_rad", "p_radps", "q_radps", "r_radps",
    "phi_rad", "theta_rad", "psi_rad", "engine_rpm", "throttle_pos_norm", "elevator_left_rad",
    "elevator_right_rad", "aileron_left_rad", "aileron_right_rad", "rudder_rad")
MEAS = np.dtype([(n, F8) for n in MEASUREMENTS])
N_MEAS = len(MEASUREMENTS)
MEAS_INDEX = {n: i for i, n in enumerate(MEASUREMENTS)}

# the autopilot's commands, SI
COMMAND = np.dtype([("altitude_m", F8), ("airspeed_mps", F8), ("heading_rad", F8)])

# the flight envelope of the airframe (its profile), SI: leaving it ends a run as "diverged"
ENVELOPE = np.dtype([("altitude_lo_m", F8), ("altitude_hi_m", F8), ("airspeed_lo_mps", F8),
                     ("airspeed_hi_mps", F8), ("alpha_lo_rad", F8), ("alpha_hi_rad", F8)])

BASE_COLUMNS = (
    "time_s", "altitude_m", "altitude_cmd_m", "altitude_error_m", "airspeed_kmh", "airspeed_cmd_kmh",
    "alpha_deg", "beta_deg", "pitch_rate_degps", "pitch_deg", "pitch_cmd_deg", "heading_deg",
    "heading_cmd_deg", "bank_deg", "bank_cmd_deg", "climb_rate_mps", "throttle_norm", "throttle_cmd_norm",
    "elevator_left_deg", "elevator_right_deg", "elevator_cmd_deg", "aileron_left_deg", "aileron_right_deg",
    "rudder_deg", "engine_rpm")
ADAPTIVE_COLUMNS = (
    "u_ad_elevator_deg", "u_ad_throttle_norm", "model_altitude_m", "model_airspeed_kmh",
    "model_error_altitude_m", "model_error_airspeed_kmh", "model_error_alpha_deg",
    "matched_error_elevator_deg", "matched_error_throttle_norm", "adaptive_param_norm")
LOG = np.dtype([(n, F8) for n in BASE_COLUMNS + ADAPTIVE_COLUMNS])


def offset(dtype, field):
    """Where ``field`` of a structured dtype made only of float64 starts, in float64 words."""
    return dtype.fields[field][1] // 8
