"""The baseline's design model: the airframe linearized at the design point, closed by the baseline.

:func:`airframe_model` takes the airframe's rows of the linearization
(:mod:`acrc_jsb.sim.linearization`: finite differences of the nonlinear model, the propeller's rpm a
state), in SI deviation coordinates about the design trim; :func:`closed_loop` adds the actuators
that the linearization bypasses (surfaces 20/(s + 20), throttle 10/(s + 10)).
:func:`closed_loop` closes it with the baseline's linear laws (limits inactive), giving the nominal
closed loop: the reference the retrofit makes the plant follow (Eq. 5 and 13 of the paper).
:func:`loop_margins` breaks each loop at its actuator input and reports its margins, computed by
python-control.

State order of the closed loop (all deviations from the design trim):
``Vt [m/s], alpha, theta, q, h [m], beta, phi, p, psi, r, rpm, de, thr, da, dr, int_h, int_v,
r_lp, h_ref [m]``.
Inputs: ``h_cmd [m], V_cmd [m/s], psi_cmd [rad]`` deviations.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .baseline import BaselineGains

AIRFRAME_STATES = ("Vt", "Alpha", "Theta", "Q", "Alt", "Beta", "Phi", "P", "Psi", "R", "Rpm")
STATE_NAMES = ("Vt_mps", "alpha_rad", "theta_rad", "q_radps", "h_m", "beta_rad", "phi_rad", "p_radps",
               "psi_rad", "r_radps", "rpm", "de_norm", "thr_norm", "da_norm", "dr_norm", "int_h_m_s", "int_v_m",
               "r_lp_radps", "h_ref_m")
IDX = {n: i for i, n in enumerate(STATE_NAMES)}
N_AIR = len(AIRFRAME_STATES)
SURFACE_LAG_RADPS = 20.0     # the paper's 20/(s + 20)
THROTTLE_LAG_RADPS = 10.0    # systems/split_surface_actuators.xml
ACTUATOR_LAGS_RADPS = {"thr_norm": THROTTLE_LAG_RADPS, "da_norm": SURFACE_LAG_RADPS, "de_norm": SURFACE_LAG_RADPS,
                       "dr_norm": SURFACE_LAG_RADPS}
MARGIN_FREQUENCIES_RADPS = np.logspace(-3, 3, 3000)   # where the loops' crossovers are looked for
GAIN_RANGE = 100.0           # gain margins beyond x100 (or below /100) are reported as inf


@dataclass
class LinearAirframe:
    """Airframe A (11 x 11, :data:`AIRFRAME_STATES`, the propeller's rpm last) and B (11 x 4:
    throttle, aileron, elevator, rudder positions, normalised) in SI deviation coordinates."""

    A: np.ndarray
    B: np.ndarray

    def quasi_static(self):
        """(A, B) on the first ten states with the rpm at its steady state (residualised): how the
        throttle acts on the airframe once the propeller has spun up, for the loop-by-loop design."""
        k = AIRFRAME_STATES.index("Rpm")
        keep = [i for i in range(N_AIR) if i != k]
        a22 = self.A[k, k]
        if not a22 < 0:
            raise ValueError(f"the propeller's rpm mode is not stable (A[rpm, rpm] = {a22:g} /s)")
        A = self.A[np.ix_(keep, keep)] - np.outer(self.A[keep, k], self.A[k, keep]) / a22
        B = self.B[keep] - np.outer(self.A[keep, k], self.B[k]) / a22
        return A, B


def airframe_model(A_lin, B_lin, names, inputs):
    """The airframe's rows and columns of a linearization (:func:`acrc_jsb.sim.linearization.linearize`),
    in the order of :data:`AIRFRAME_STATES` and (throttle, aileron, elevator, rudder)."""
    idx = [names.index(n) for n in AIRFRAME_STATES]
    order = [inputs.index(n) for n in ("ThtlCmd", "DaCmd", "DeCmd", "DrCmd")]
    return LinearAirframe(A=A_lin[np.ix_(idx, idx)], B=B_lin[np.ix_(idx, order)])


def closed_loop(air: LinearAirframe, g: BaselineGains):
    """The nominal closed loop ``x_dot = Acl x + Bcl r``, ``r = [h_cmd, V_cmd, psi_cmd]``."""
    n = len(STATE_NAMES)
    A = np.zeros((n, n))
    Bc = np.zeros((n, 3))
    i = IDX
    # airframe driven by actuator positions (thr, da, de, dr columns of B)
    A[:N_AIR, :N_AIR] = air.A
    A[:N_AIR, i["thr_norm"]] = air.B[:, 0]
    A[:N_AIR, i["da_norm"]] = air.B[:, 1]
    A[:N_AIR, i["de_norm"]] = air.B[:, 2]
    A[:N_AIR, i["dr_norm"]] = air.B[:, 3]
    K = controller_matrices(air, g)
    # actuators: pos_dot = w (cmd - pos)
    for act, w in ACTUATOR_LAGS_RADPS.items():
        row = i[act]
        A[row, :] += w * K["u_x"][act]
        Bc[row, :] += w * K["u_r"][act]
        A[row, row] -= w
    # controller states
    A += K["z_x"]
    Bc += K["z_r"]
    return A, Bc


def controller_matrices(air: LinearAirframe, g: BaselineGains):
    """Linear form of :class:`acrc_jsb.baseline.BaselineAutopilot` (limits inactive).

    Returns the command of each actuator as a row over the closed-loop state (``u_x``) and over the
    reference (``u_r``), and the controller-state derivatives (``z_x``, ``z_r``).
    """
    n = len(STATE_NAMES)
    i = IDX
    row = lambda: np.zeros(n)  # noqa: E731
    # climb rate, linear: hdot = row of A for h (V (theta - alpha) plus small terms)
    hdot = np.zeros(n)
    hdot[:N_AIR] = air.A[i["h_m"], :N_AIR]
    u_x = {k: row() for k in ("thr_norm", "da_norm", "de_norm", "dr_norm")}
    u_r = {k: np.zeros(3) for k in u_x}
    # speed: thr = Kv (Vc - V) + KiV int_v
    u_x["thr_norm"][i["Vt_mps"]] = -g.k_v_per_mps
    u_r["thr_norm"][1] = g.k_v_per_mps
    if g.speed_integrator:
        u_x["thr_norm"][i["int_v_m"]] = g.ki_v_per_m
    # altitude -> theta_cmd = Kh (hc - h) + Kih int_h - Khdot hdot
    th_x = -g.k_h_rad_per_m * np.eye(n)[i["h_m"]] - g.k_hdot_rad_per_mps * hdot
    th_x = th_x + g.k_h_rad_per_m * np.eye(n)[i["h_ref_m"]]
    th_r = np.zeros(3)
    if g.altitude_integrator:
        th_x = th_x + g.ki_h_rad_per_m_s * np.eye(n)[i["int_h_m_s"]]
    # de = -Ktheta (theta_cmd - theta) + Kq q
    u_x["de_norm"] = -g.k_theta * th_x + g.k_theta * np.eye(n)[i["theta_rad"]] + g.k_q_s * np.eye(n)[i["q_radps"]]
    u_r["de_norm"] = -g.k_theta * th_r
    # heading: phi_cmd = Kpsi (psic - psi); da = Kphi (phi_cmd - phi) - Kp p
    u_x["da_norm"][i["psi_rad"]] = -g.k_phi * g.k_psi
    u_x["da_norm"][i["phi_rad"]] = -g.k_phi
    u_x["da_norm"][i["p_radps"]] = -g.k_p_s
    u_r["da_norm"][2] = g.k_phi * g.k_psi
    # yaw damper: dr = Kr (r - r_lp), r_lp_dot = (r - r_lp)/tau
    u_x["dr_norm"][i["r_radps"]] = g.k_r_s
    u_x["dr_norm"][i["r_lp_radps"]] = -g.k_r_s
    z_x = np.zeros((n, n))
    z_r = np.zeros((n, 3))
    if g.altitude_integrator:
        z_x[i["int_h_m_s"], i["h_m"]] = -1.0
        z_x[i["int_h_m_s"], i["h_ref_m"]] = 1.0
    if g.speed_integrator:
        z_x[i["int_v_m"], i["Vt_mps"]] = -1.0
        z_r[i["int_v_m"], 1] = 1.0
    z_x[i["h_ref_m"], i["h_ref_m"]] = -1.0 / g.altitude_cmd_tau_s
    z_r[i["h_ref_m"], 0] = 1.0 / g.altitude_cmd_tau_s
    z_x[i["r_lp_radps"], i["r_radps"]] = 1.0 / g.washout_tau_s
    z_x[i["r_lp_radps"], i["r_lp_radps"]] = -1.0 / g.washout_tau_s
    return {"u_x": u_x, "u_r": u_r, "z_x": z_x, "z_r": z_r}


def loop_margins(air: LinearAirframe, g: BaselineGains):
    """Margins of each loop broken at its actuator input, every other loop closed.

    Returns {actuator: {"phase_margin_deg", "crossover_radps", "delay_margin_s", "gain_margin_db",
    "lower_gain_margin_db"}} for ``thr_norm``, ``da_norm``, ``de_norm``, ``dr_norm``. What is ours
    is where each loop is broken (:func:`broken_loop`); the margins are python-control's
    (:func:`control.stability_margins` on the loop's frequency response over
    :data:`MARGIN_FREQUENCIES_RADPS`). Phase margin [deg] and crossover [rad/s] at the gain
    crossover with the smallest phase margin; the delay margin [s], the smallest phase margin over
    crossover of any crossover (the pure delay that brings it to -180 deg); the gain margins the
    factors by which the loop's gain can grow (``gain_margin_db``) or shrink
    (``lower_gain_margin_db``, for loops that integrators make conditionally stable) before the
    closed loop goes unstable, inf where none is within :data:`GAIN_RANGE` (with first-order
    actuators and no transport delay the continuous-time loops have no finite upper gain margin,
    so the delay margin is the telling number). No crossover: phase margin and delay margin inf,
    crossover NaN.
    """
    A, _ = closed_loop(air, g)
    K = controller_matrices(air, g)
    return {act: _margins(broken_loop(A, K, act)) for act in ACTUATOR_LAGS_RADPS}


def broken_loop(A, K, act):
    """The loop transfer L(s) at actuator ``act``: -(what the controller commands it) / (an input
    injected at its actuator input), from the closed loop ``A`` with that loop's feedback removed
    and every other loop closed. ``K``: :func:`controller_matrices`."""
    import control  # here, not at the top: it takes about a second to import, and every flight imports us

    lag = ACTUATOR_LAGS_RADPS[act]
    r = IDX[act]
    open_loop = A.copy()
    open_loop[r, :] -= lag * K["u_x"][act]
    b = np.zeros((len(A), 1))
    b[r, 0] = lag
    return control.ss(open_loop, b, -K["u_x"][act][None, :], 0.0)


def _margins(loop):
    """The margins of one loop transfer (see :func:`loop_margins`)."""
    import control

    gm, pm_deg, _, _, wgc, _ = control.stability_margins(control.frequency_response(loop, MARGIN_FREQUENCIES_RADPS),
                                                         returnall=True)
    out = {"phase_margin_deg": float("inf"), "crossover_radps": float("nan"), "delay_margin_s": float("inf")}
    if len(pm_deg):
        k = int(np.argmin(pm_deg))
        out.update(phase_margin_deg=float(pm_deg[k]), crossover_radps=float(wgc[k]),
                   delay_margin_s=float(np.min(np.radians(pm_deg) / wgc)))
    up = [k for k in gm if 1.0 < k <= GAIN_RANGE]
    down = [k for k in gm if 1.0 / GAIN_RANGE <= k < 1.0]
    out["gain_margin_db"] = float(20.0 * np.log10(min(up))) if up else float("inf")
    out["lower_gain_margin_db"] = float(-20.0 * np.log10(max(down))) if down else float("inf")
    return out


def eigen_summary(A):
    """Eigenvalues with natural frequency and damping, slowest first."""
    ev = np.linalg.eigvals(A)
    rows = []
    for lam in sorted(ev, key=lambda z: abs(z)):
        wn = abs(lam)
        zeta = -lam.real / wn if wn > 0 else 1.0
        rows.append((lam, wn, zeta))
    return rows


LONGITUDINAL = ("Vt", "Alpha", "Theta", "Q", "Alt", "Rpm")
LATERAL = ("Beta", "Phi", "P", "Psi", "R")


def _mode(lam):
    wn = float(abs(lam))
    return {"eigenvalue": complex(lam), "wn_radps": wn, "zeta": float(-lam.real / wn) if wn > 0 else 1.0}


def named_modes(air: LinearAirframe):
    """The open-loop airframe's modes by name: {name: {"eigenvalue", "wn_radps", "zeta"}}.

    Longitudinal (Vt, alpha, theta, q, h, rpm): the faster oscillatory pair is the short period,
    the slower the phugoid; the real mode near the propeller's A[rpm, rpm] is the propeller; the
    one nearest zero is the altitude mode. Lateral (beta, phi, p, psi, r): the oscillatory pair is
    the Dutch roll, the fastest real mode the roll subsidence, the next the spiral (negative:
    stable); the one nearest zero is the heading. A pair that is not oscillatory where one is
    expected is named by its slowest root.
    """
    out = {}
    lon = [AIRFRAME_STATES.index(n) for n in LONGITUDINAL]
    ev = sorted(np.linalg.eigvals(air.A[np.ix_(lon, lon)]), key=abs)
    osc = sorted([e for e in ev if e.imag > 1e-6], key=abs)
    real = sorted([e for e in ev if abs(e.imag) <= 1e-6], key=abs)
    if len(osc) >= 2:
        out["phugoid"], out["short_period"] = _mode(osc[0]), _mode(osc[-1])
    elif len(osc) == 1:
        out["short_period"] = _mode(osc[0])
    if real:
        out["altitude"] = _mode(real[0])
    k = AIRFRAME_STATES.index("Rpm")
    if len(real) > 1:
        out["propeller"] = _mode(min(real[1:], key=lambda e: abs(e.real - air.A[k, k])))
    lat = [AIRFRAME_STATES.index(n) for n in LATERAL]
    ev = sorted(np.linalg.eigvals(air.A[np.ix_(lat, lat)]), key=abs)
    osc = [e for e in ev if e.imag > 1e-6]
    real = sorted([e for e in ev if abs(e.imag) <= 1e-6], key=abs)
    if osc:
        out["dutch_roll"] = _mode(max(osc, key=abs))
    if real:
        out["heading"] = _mode(real[0])
    if len(real) >= 3:
        out["spiral"], out["roll"] = _mode(real[1]), _mode(real[-1])
    elif len(real) == 2:
        out["roll"] = _mode(real[1])
    return out


def auto_gains(air: LinearAirframe, speed_mps, base: BaselineGains | None = None):
    """Design the baseline's gains from the linearization at the design point, loop by loop.

    Method (classical successive loop closure with time-scale separation, each loop placed by
    pole placement on its reduced model; the derivatives are read off JSBSim's A and B, so the
    signs of the aircraft's control conventions come with them):

    * pitch attitude with rate damping: q_dot = M_q q + M_de de, de = -K_theta (theta_c - theta)
      + K_q q gives s^2 - (M_q + M_de K_q) s - M_de K_theta: placed at w_theta = 1.2 w_sp (the
      open-loop short period), limited to [1.5, 8] rad/s (8: 0.4 of the 20 rad/s actuator), with
      damping 0.8;
    * altitude on pitch (h_dot ~ V theta with a fast pitch loop): w_h = w_theta / 12, damping 1.0:
      K_h = w_h^2 / V, K_hdot = 2 w_h / V, K_ih = K_h w_h / 5; command prefilter 2 / w_h;
    * speed on throttle (V_dot = X_thr thr): w_v = 0.6 rad/s: K_v = w_v / X_thr, K_iv = K_v w_v / 4;
    * bank with roll-rate damping (p_dot = L_p p + L_da da): w_phi = min(6, max(2, |L_p|)) rad/s,
      damping 0.9: K_phi = w_phi^2 / L_da, K_p = (2 zeta w_phi + L_p) / L_da;
    * heading on bank (psi_dot = g / V phi): w_psi = min(0.35, w_phi / 10): K_psi = w_psi V / g;
    * yaw damper on washed-out r (r_dot = N_r r + N_dr dr): adds 0.4 w_dr to 2 zeta w of the Dutch
      roll: K_r = -0.4 w_dr / N_dr.

    The result is checked on the whole linear closed loop: if it is not stable, every bandwidth is
    lowered by 20 % and the design repeated (up to five times).
    """
    import dataclasses

    from ..units import STANDARD_GRAVITY_MPS2

    base = base or BaselineGains()
    A, B = air.quasi_static()          # the loop-by-loop design sees the propeller at steady state
    ia, iq = AIRFRAME_STATES.index("Alpha"), AIRFRAME_STATES.index("Q")
    iv, ip, ir = AIRFRAME_STATES.index("Vt"), AIRFRAME_STATES.index("P"), AIRFRAME_STATES.index("R")
    ib = AIRFRAME_STATES.index("Beta")
    M_de, M_q = B[iq, 2], A[iq, iq]
    L_da, L_p = B[ip, 1], A[ip, ip]
    N_dr = B[ir, 3]
    X_thr = B[iv, 0]
    if min(abs(M_de), abs(L_da), abs(N_dr), abs(X_thr)) < 1e-6:
        raise ValueError("a control has no effect in the linearization (check the profile's command properties)")
    w_sp = float(np.max(np.abs(np.linalg.eigvals(A[np.ix_([ia, iq], [ia, iq])]))))
    lat = [ib, AIRFRAME_STATES.index("Phi"), ip, ir]
    w_dr = float(np.max(np.abs(np.linalg.eigvals(A[np.ix_(lat, lat)]).imag)))
    w_dr = w_dr if w_dr > 0.1 else 1.0
    scale = 1.0
    for _ in range(6):
        w_th = float(np.clip(1.2 * w_sp, 1.5, 8.0)) * scale
        z_th = 0.8
        w_h = w_th / 12.0
        w_v = 0.6 * scale
        w_phi = float(min(6.0, max(2.0, abs(L_p)))) * scale
        z_phi = 0.9
        w_psi = min(0.35, w_phi / 10.0)
        g = dataclasses.replace(
            base,
            k_theta=-w_th**2 / M_de, k_q_s=-(2 * z_th * w_th + M_q) / M_de,
            k_h_rad_per_m=w_h**2 / speed_mps, k_hdot_rad_per_mps=2.0 * w_h / speed_mps,
            ki_h_rad_per_m_s=w_h**3 / speed_mps / 5.0, altitude_cmd_tau_s=2.0 / w_h,
            k_v_per_mps=w_v / X_thr, ki_v_per_m=w_v**2 / X_thr / 4.0,
            k_phi=w_phi**2 / L_da, k_p_s=(2 * z_phi * w_phi + L_p) / L_da,
            k_psi=w_psi * speed_mps / STANDARD_GRAVITY_MPS2, k_r_s=-0.4 * w_dr / N_dr)
        Acl, _ = closed_loop(air, g)
        if np.max(np.linalg.eigvals(Acl).real) < -1e-3:
            return g
        scale *= 0.8
    raise ValueError("no stable baseline found by the automatic design (bandwidths lowered five times)")
