"""The linear model of Eq. 13, run beside the plant, and the error system the retrofit adapts on.

Reading (README, "The retrofit"): Eq. 13 drives the linear model with the baseline's own command,
x_L_dot = A x_L + b u_ec, so that x_T - x_L sees only what the linear design model leaves out
(f_U) and what the adaptive element adds (b u_ad), Eq. 14. A here is the airframe linearized at the
design point with the actuators added; it is not Hurwitz (altitude integrates, Assumption 2), so
the model carries an output injection k (x_T - x_L), a series-parallel model:

    x_L_dot = (A - k I) x_L + B u_ec + k x_T,        e_dot = (A - k I) e + f_U - b b+ f_hat

whose error system is Hurwitz for any k > 0 here (the neutral mode is altitude). k = 0.1 rad/s
(a 10 s time constant, slower than the phugoid) only removes the drift of the neutral mode and
keeps the model close to Eq. 13 as written; a faster injection makes the model follow the plant
and hides the mismatch the element should learn (case 2 altitude-error RMS: k 0.05 -> 2.92 m,
0.1 -> 2.96, 0.5 -> 3.15, 2 -> 3.46, 5 -> 3.72; baseline 4.30). The
nominal-closed-loop reading (the linearized airframe under its own baseline, driven by the
commands) was flown first and failed: its error includes the controller's integrator states, and
the matched projection then has a null space in which an 18 m altitude error persisted with zero
adaptation signal (case 2: altitude-error RMS 18.6 m against the baseline's 4.3 m).

States, deviations from the design trim (altitude about the initial command):
    x = [Vt m/s, alpha rad, theta rad, q rad/s, h m, rpm, de norm, thr norm]
``b``: where the retrofit's elevator and throttle act on the airframe (JSBSim's B columns; the
20/(s + 20) actuator lag is fast beside the adaptation and left out of the projection).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.linalg import solve_continuous_lyapunov

from . import design as D
from .filters import zoh

STATES = ("Vt_mps", "alpha_rad", "theta_rad", "q_radps", "h_m", "rpm", "de_norm", "thr_norm")
AIR = ("Vt", "Alpha", "Theta", "Q", "Alt", "Rpm")
# Sizes that make one unit of each error comparable (Q = diag(1/scale^2)): 1 m/s, 1 deg, 1 deg,
# 1 deg/s, 1 m, 50 rpm (the steady rpm change of 0.01 of throttle), 1 deg of elevator, 0.01 of
# throttle.
ERROR_SCALE = np.array([1.0, np.radians(1), np.radians(1), np.radians(1), 1.0, 50.0, 1.0 / 30.0, 0.01])


@dataclass
class ErrorModel:
    A: np.ndarray          # airframe + propeller + actuators, n x n (continuous)
    B: np.ndarray          # baseline commands [de, thr] into the actuators, n x 2
    b: np.ndarray          # retrofit directions on the airframe, n x 2
    k_obs: float
    Ad: np.ndarray         # discrete (A - k I)
    Bd: np.ndarray         # discrete [B, k I]
    P: np.ndarray          # (A - kI)^T P + P (A - kI) = -Q
    dt_s: float
    states: tuple = STATES

    def matched_gain(self):
        """L = (b^T P b)^-1 b^T P: the control-space (matched) part of a state error."""
        btp = self.b.T @ self.P
        return np.linalg.solve(btp @ self.b, btp)

    @property
    def b_pinv(self):
        return np.linalg.pinv(self.b)


def trim_state(states, trim):
    """The design trim of each model state (the point the deviations are taken about)."""
    values = {"Vt_mps": trim.airspeed_mps, "alpha_rad": trim.alpha_rad, "theta_rad": trim.theta_rad, "q_radps": 0.0,
              "h_m": 0.0, "rpm": trim.engine_rpm, "de_norm": trim.elevator_norm, "thr_norm": trim.throttle_norm}
    return np.array([values[s] for s in states])


def build(airframe: D.LinearAirframe, dt_s, k_obs=0.1, throttle_direction="rpm"):
    """The error model of Eq. 13 at the design point: airframe (with the propeller) and actuators.

    ``throttle_direction``: where the retrofit's throttle increment is taken to act, for the
    matched projection: ``"rpm"``, where it structurally acts (the propeller's torque balance), or
    ``"quasi_static"``, where it acts once the propeller has spun up (on the airspeed, as the
    quasi-static model without an rpm state had it).
    """
    na = len(AIR)
    n = len(STATES)
    idx = [D.AIRFRAME_STATES.index(s) for s in AIR]
    ide, ithr = STATES.index("de_norm"), STATES.index("thr_norm")
    A = np.zeros((n, n))
    A[:na, :na] = airframe.A[np.ix_(idx, idx)]
    A[:, STATES.index("h_m")] = 0.0                 # no density gradient: the model knows one point
    A[:na, ide] = airframe.B[idx, 2]                # elevator position drives the airframe
    A[:na, ithr] = airframe.B[idx, 0]               # throttle position (through the propeller)
    A[ide, ide] = -D.SURFACE_LAG_RADPS
    A[ithr, ithr] = -D.THROTTLE_LAG_RADPS
    B = np.zeros((n, 2))
    B[ide, 0] = D.SURFACE_LAG_RADPS
    B[ithr, 1] = D.THROTTLE_LAG_RADPS
    b = np.zeros((n, 2))
    b[:na, 0] = airframe.B[idx, 2]
    b[:na, 1] = airframe.B[idx, 0]
    if throttle_direction == "quasi_static":
        k = AIR.index("Rpm")
        b[:na, 1] = b[:na, 1] - A[:na, k] * b[k, 1] / A[k, k]
        b[k, 1] = 0.0
    F = A - k_obs * np.eye(n)
    if np.max(np.linalg.eigvals(F).real) >= 0:
        raise ValueError(f"k_obs = {k_obs}: the error system A - k I is not Hurwitz")
    P = solve_continuous_lyapunov(F.T, -np.diag(1.0 / ERROR_SCALE**2))
    Ad, Bd = zoh(F, np.hstack([B, k_obs * np.eye(n)]), dt_s)
    return ErrorModel(A=A, B=B, b=b, k_obs=k_obs, Ad=Ad, Bd=Bd, P=P, dt_s=dt_s)
