"""The compiled control step: baseline, adaptive element and logging in one numba call.

The Python classes (:class:`acrc_jsb.baseline.BaselineAutopilot`, :class:`acrc_jsb.adaptive.Retrofit`
and its approximators) are the reference implementation; this module does the same arithmetic,
step for step, in explicit loops that numba compiles (``pip install -e '.[fast]'``). Why: with
small arrays the cost of a step is Python's and numpy's per-call overhead, not arithmetic, and
numba's own call overhead grows with the number of arguments (about 0.45 us for 4 arrays, 2.5 us
for 30, measured here). So everything the kernel touches lives in a few flat float64 buffers with
fixed offsets, like an embedded flight program's memory map, and one call per step does it all.
The Python objects keep numpy views into the same buffers, so they see every update.

Without numba, or with ``ACRC_JSB_KERNEL=numpy``, the runner uses the Python reference path;
``tests/test_kernels.py`` checks that both give the same timeseries.
"""
from __future__ import annotations

import math
import os

import numpy as np

try:  # pragma: no cover - depends on the installation
    if os.environ.get("ACRC_JSB_KERNEL", "auto") == "numpy":
        raise ImportError("the numpy reference path was requested")
    from numba import njit

    AVAILABLE = True
except ImportError:
    AVAILABLE = False

    def njit(*args, **kwargs):
        def wrap(f):
            return f
        return wrap(args[0]) if args and callable(args[0]) else wrap

DEG = 180.0 / math.pi
KMH = 3.6

# --- measurement vector: the order of acrc_jsb.properties.STATE, in SI ---------------------------
M_H, M_V, M_HDOT, M_ALPHA, M_BETA, M_P, M_Q, M_R, M_PHI, M_THETA, M_PSI, M_RPM, M_THR, M_EL, M_ER, M_AL, M_AR, M_RUD = range(18)
# --- baseline buffer ------------------------------------------------------------------------------
(B_KV, B_KIV, B_KH, B_KIH, B_KHDOT, B_TAUH, B_KTHETA, B_KQ, B_KPSI, B_KPHI, B_KP, B_KR, B_TAUW, B_THLIM, B_PHILIM,
 B_ALTINT, B_SPDINT, B_ALTLIM, B_SPDLIM, B_THETA0, B_DE0, B_DA0, B_DR0, B_THR0, B_DT,
 B_INTH, B_INTV, B_RLP, B_HREF, B_INIT, B_SIZE) = range(31)
# --- baseline output ------------------------------------------------------------------------------
O_THR, O_DE, O_DA, O_DR, O_THETACMD, O_PHICMD, O_THRCMD, O_DECMD, O_SIZE = range(9)
# --- retrofit offsets (idx) -----------------------------------------------------------------------
(I_XT, I_XL, I_EF, I_L, I_AD, I_BD, I_W, I_TMP, I_S, I_MASK, I_ACTIVE, I_U, I_X0, I_XIN, I_LO, I_HI,
 I_P0, I_P1, I_P2, I_P3, I_P4, I_P5, I_P6, I_NX, I_NIN, I_N1, I_N2, I_KIND, I_SIZE) = range(29)
# --- the controller buffer: baseline, its outputs, the commands, unit factors, measurements -----
C_B = 0
C_O = C_B + B_SIZE
C_CMD = C_O + O_SIZE
C_TOSI = C_CMD + 3
C_M = C_TOSI + 18
C_FS = C_M + 18          # degrees of a unit normalised surface command
C_NOISE = C_FS + 1       # 1: add the row of the noise array to what the controllers measure
C_MN = C_NOISE + 1       # the measured (noisy) vector
C_SIZE = C_MN + 18
# scalars inside the work buffer, at idx[I_X0] + 7 + k
S_AF, S_DT, S_H0, S_V0, S_FREEZE, S_GW, S_GV, S_KAPPA, S_FSRAD, S_DELIM, S_SIGMA, S_PROJ, S_DZ = range(13)
N_SCALARS = 13
KIND_NONE, KIND_CHEBYSHEV, KIND_NETWORK = 0, 1, 2
# element inputs by name, as indices into the measurement vector
INPUT_INDEX = {"Vt": M_V, "q": M_Q, "alpha": M_ALPHA, "theta": M_THETA}


def pack_controller(gains, trim, dt_s, to_si, full_scale_deg):
    """The controller buffer: baseline gains, trim and state, outputs, commands, unit factors."""
    c = np.zeros(C_SIZE)
    c[C_TOSI:C_TOSI + 18] = to_si
    c[C_FS] = full_scale_deg
    c[C_B:C_B + B_SIZE] = pack_baseline(gains, trim, dt_s)
    return c


def pack_baseline(gains, trim, dt_s):
    b = np.zeros(B_SIZE)
    b[[B_KV, B_KIV, B_KH, B_KIH, B_KHDOT, B_TAUH, B_KTHETA, B_KQ, B_KPSI, B_KPHI, B_KP, B_KR, B_TAUW, B_THLIM,
       B_PHILIM, B_ALTINT, B_SPDINT, B_ALTLIM, B_SPDLIM]] = [
        gains.k_v_per_mps, gains.ki_v_per_m, gains.k_h_rad_per_m, gains.ki_h_rad_per_m_s, gains.k_hdot_rad_per_mps,
        gains.altitude_cmd_tau_s, gains.k_theta, gains.k_q_s, gains.k_psi, gains.k_phi, gains.k_p_s, gains.k_r_s,
        gains.washout_tau_s, gains.theta_cmd_limit_rad, gains.phi_cmd_limit_rad, float(gains.altitude_integrator),
        float(gains.speed_integrator), gains.altitude_integral_limit_rad, gains.speed_integral_limit_norm]
    b[[B_THETA0, B_DE0, B_DA0, B_DR0, B_THR0, B_DT]] = [trim.theta_rad, trim.elevator_norm, trim.aileron_norm,
                                                       trim.rudder_norm, trim.throttle_norm, dt_s]
    return b


class RetrofitBuffers:
    """One float64 buffer and an offset table for everything a retrofit step touches.

    ``adopt`` re-points the retrofit's numpy arrays (model state, filter, parameters) at views of
    the buffer, so the reference objects and the kernel share memory.
    """

    def __init__(self, retrofit):
        a = retrofit.approx
        n = len(retrofit.x0)
        parts = []
        idx = np.zeros(I_SIZE, dtype=np.int64)

        def add(slot, arr):
            idx[slot] = sum(p.size for p in parts)
            parts.append(np.ascontiguousarray(arr, dtype=float).ravel())

        add(I_XT, np.zeros(n))
        add(I_XL, np.zeros(n))
        add(I_EF, retrofit.filter.y)
        add(I_L, retrofit.L)
        add(I_AD, retrofit.model.Ad)
        add(I_BD, retrofit.model.Bd)
        add(I_W, np.zeros(retrofit.model.Bd.shape[1]))
        add(I_TMP, np.zeros(n))
        add(I_S, np.zeros(2))
        add(I_MASK, retrofit.mask)
        add(I_ACTIVE, np.zeros(2))
        add(I_U, np.zeros(2))
        scal = np.zeros(N_SCALARS)
        scal[[S_AF, S_DT, S_H0, S_V0, S_FREEZE, S_FSRAD, S_DELIM, S_SIGMA, S_KAPPA, S_PROJ, S_DZ]] = [
            retrofit.filter.a, retrofit.dt_s, retrofit.h0, retrofit.v0, float(retrofit.freeze), retrofit.full_scale_rad,
            retrofit.elevator_limit_norm, a.sigma, a.kappa, a.proj, a.deadzone]
        add(I_X0, np.concatenate([retrofit.x0, scal]))
        add(I_XIN, np.zeros(len(retrofit.inputs)))
        if a.kind == "acrc":
            ivs = a.basis.intervals
            add(I_LO, [iv[0] for iv in ivs])
            add(I_HI, [iv[1] for iv in ivs])
            add(I_P0, a.theta)
            add(I_P1, a.basis.phi)
            add(I_P2, a.gamma)
            add(I_P3, np.zeros(a.basis.order + 1))
            idx[I_N1] = a.basis.order
            idx[I_N2] = a.basis.size
            idx[I_KIND] = KIND_CHEBYSHEV
        else:
            add(I_LO, [iv[0] for iv in a.intervals])
            add(I_HI, [iv[1] for iv in a.intervals])
            add(I_P0, a.V)
            add(I_P1, a.W)
            add(I_P2, a.xbar)
            add(I_P3, a.sbar)
            add(I_P4, a.dsig)
            add(I_P5, a.z)
            add(I_P6, a.a)
            idx[I_N1] = a.V.shape[0] - 1
            idx[I_N2] = a.V.shape[1]
            idx[I_KIND] = KIND_NETWORK
        self.work = np.concatenate(parts)
        if a.kind != "acrc":
            base = idx[I_X0] + n
            self.work[base + S_GW], self.work[base + S_GV] = a.gw, a.gv
        idx[I_NX] = n
        idx[I_NIN] = len(retrofit.inputs)
        # the element's inputs, as indices into the measurement vector, follow the offset table
        self.idx = np.concatenate([idx, [INPUT_INDEX[name] for name in retrofit.cfg["inputs"]]]).astype(np.int64)

    def view(self, slot, shape):
        start = self.idx[slot]
        size = int(np.prod(shape))
        return self.work[start:start + size].reshape(shape)

    def adopt(self, retrofit):
        """Make the retrofit's numpy state arrays views of the buffer."""
        a = retrofit.approx
        n = len(retrofit.x0)
        retrofit.filter.y = self.view(I_EF, (n,))
        if a.kind == "acrc":
            a.theta = self.view(I_P0, a.theta.shape)
            a.basis.phi = self.view(I_P1, a.basis.phi.shape)
        else:
            a.V = self.view(I_P0, a.V.shape)
            a.W = self.view(I_P1, a.W.shape)


@njit(cache=True)
def _clip(x, lo, hi):
    return lo if x < lo else hi if x > hi else x


@njit(cache=True)
def baseline_step(m, cmd, b, o):
    """:meth:`acrc_jsb.baseline.BaselineAutopilot.step`, the same operations in the same order."""
    dt = b[B_DT]
    if b[B_INIT] == 0.0:
        b[B_RLP] = m[M_R]
        b[B_HREF] = cmd[0]
        b[B_INIT] = 1.0
    e_v = cmd[1] - m[M_V]
    if b[B_SPDINT] != 0.0:
        lim = b[B_SPDLIM] / b[B_KIV] if b[B_KIV] > 0 else 0.0
        b[B_INTV] = _clip(b[B_INTV] + e_v * dt, -lim, lim)
    thr = b[B_THR0] + b[B_KV] * e_v + (b[B_KIV] * b[B_INTV] if b[B_SPDINT] != 0.0 else 0.0)
    b[B_HREF] += dt / (b[B_TAUH] + dt) * (cmd[0] - b[B_HREF])
    e_h = b[B_HREF] - m[M_H]
    if b[B_ALTINT] != 0.0:
        lim = b[B_ALTLIM] / b[B_KIH] if b[B_KIH] > 0 else 0.0
        b[B_INTH] = _clip(b[B_INTH] + e_h * dt, -lim, lim)
    d_theta = b[B_KH] * e_h - b[B_KHDOT] * m[M_HDOT]
    if b[B_ALTINT] != 0.0:
        d_theta += b[B_KIH] * b[B_INTH]
    d_theta = _clip(d_theta, -b[B_THLIM], b[B_THLIM])
    theta_cmd = b[B_THETA0] + d_theta
    de = b[B_DE0] - b[B_KTHETA] * (theta_cmd - m[M_THETA]) + b[B_KQ] * m[M_Q]
    x = math.degrees(cmd[2] - m[M_PSI])
    e_psi = math.radians((x + 180.0) % 360.0 - 180.0)
    phi_cmd = _clip(b[B_KPSI] * e_psi, -b[B_PHILIM], b[B_PHILIM])
    da = b[B_DA0] + b[B_KPHI] * (phi_cmd - m[M_PHI]) - b[B_KP] * m[M_P]
    a = dt / (b[B_TAUW] + dt)
    b[B_RLP] += a * (m[M_R] - b[B_RLP])
    dr = b[B_DR0] + b[B_KR] * (m[M_R] - b[B_RLP])
    o[O_THR] = thr
    o[O_DE] = de
    o[O_DA] = da
    o[O_DR] = dr
    o[O_THETACMD] = theta_cmd
    o[O_PHICMD] = phi_cmd


@njit(cache=True)
def _mask(mask, freeze, de_abs, thr_abs, u0, u1, active, de_limit=1.0):
    active[0] = mask[0]
    active[1] = mask[1]
    if freeze:
        if abs(de_abs + u0) >= de_limit:
            active[0] = 0.0
        thr = thr_abs + u1
        if thr <= 0.0 or thr >= 1.0:
            active[1] = 0.0


@njit(cache=True)
def _active_error(s, active, dz):
    """The matched error on the active channels, its norm, and the dead-zone (zero below dz)."""
    s0 = s[0] * active[0]
    s1 = s[1] * active[1]
    ns = math.sqrt(s0 * s0 + s1 * s1)
    if ns < dz:
        return 0.0, 0.0, 0.0
    return s0, s1, ns


@njit(cache=True)
def chebyshev_element(xin, lo, hi, order, gamma, theta, phi, tbuf, s, mask, freeze, de_abs, thr_abs, active, u, dt,
                      de_limit=1.0, sigma=0.0, kappa=0.0, proj=0.0, dz=0.0):
    """The Chebyshev element alone: u = -Theta^T phi(x) (Eqs. 6, 9, 12), then Theta += dt Gamma phi
    s^T on the active channels (Eq. 21). Returns the squared parameter norm."""
    phi[0] = 1.0
    for i in range(xin.shape[0]):
        t = 2.0 * (xin[i] - lo[i]) / (hi[i] - lo[i]) - 1.0
        if t < -1.0:
            t = -1.0
        elif t > 1.0:
            t = 1.0
        tbuf[0] = 1.0
        tbuf[1] = t
        for n in range(2, order + 1):
            tbuf[n] = 2.0 * t * tbuf[n - 1] - tbuf[n - 2]
        for n in range(1, order + 1):
            phi[i * order + n] = tbuf[n]
    nb = phi.shape[0]
    for j in range(2):
        acc = 0.0
        for k in range(nb):
            acc += phi[k] * theta[k, j]
        u[j] = -acc
    _mask(mask, freeze, de_abs, thr_abs, u[0], u[1], active, de_limit)
    s0, s1, ns = _active_error(s, active, dz)
    leak = sigma + kappa * ns
    ss = 0.0
    for k in range(nb):
        g = dt * gamma[k]
        theta[k, 0] += g * (phi[k] * s0 - leak * theta[k, 0])
        theta[k, 1] += g * (phi[k] * s1 - leak * theta[k, 1])
        ss += theta[k, 0] * theta[k, 0] + theta[k, 1] * theta[k, 1]
    if proj > 0.0 and ss > proj * proj:
        f = proj / math.sqrt(ss)
        for k in range(nb):
            theta[k, 0] *= f
            theta[k, 1] *= f
        ss = proj * proj
    return ss


@njit(cache=True)
def network_element(xin, lo, hi, a_act, V, W, xbar, sbar, dsig, z, gw, gv, kappa, s, mask, freeze, de_abs, thr_abs,
                    active, u, dt, de_limit=1.0, sigma=0.0, proj=0.0, dz=0.0):
    """The network element alone: u = -W^T sigma_bar(V^T x_bar), then the e-modified weight laws
    on the active channels. Returns the squared parameter norm."""
    n1 = xin.shape[0]
    n2 = z.shape[0]
    xbar[0] = 1.0
    for i in range(n1):
        t = 2.0 * (xin[i] - lo[i]) / (hi[i] - lo[i]) - 1.0
        if t < -1.0:
            t = -1.0
        elif t > 1.0:
            t = 1.0
        xbar[1 + i] = t
    sbar[0] = 1.0
    for h in range(n2):
        acc = 0.0
        for i in range(n1 + 1):
            acc += xbar[i] * V[i, h]
        z[h] = acc
        sg = 1.0 / (1.0 + math.exp(-a_act[h] * acc))
        sbar[1 + h] = sg
        dsig[h] = a_act[h] * sg * (1.0 - sg)
    for j in range(2):
        acc = 0.0
        for h in range(n2 + 1):
            acc += sbar[h] * W[h, j]
        u[j] = -acc
    _mask(mask, freeze, de_abs, thr_abs, u[0], u[1], active, de_limit)
    s0, s1, ns = _active_error(s, active, dz)
    leak = kappa * ns + sigma
    # V update uses W before its own update (as the numpy reference does)
    for h in range(n2):
        ws = (W[1 + h, 0] * s0 + W[1 + h, 1] * s1) * dsig[h]
        for i in range(n1 + 1):
            V[i, h] += dt * gv * (xbar[i] * ws - leak * V[i, h])
    # W update: (sigma_bar - sigma_bar' V^T x_bar) s^T - kappa |s| W, z from before the V step
    for h in range(n2 + 1):
        lin = 0.0 if h == 0 else dsig[h - 1] * z[h - 1]
        c = sbar[h] - lin
        W[h, 0] += dt * gw * (c * s0 - leak * W[h, 0])
        W[h, 1] += dt * gw * (c * s1 - leak * W[h, 1])
    ss = 0.0
    for h in range(n2 + 1):
        ss += W[h, 0] * W[h, 0] + W[h, 1] * W[h, 1]
    for i in range(n1 + 1):
        for h in range(n2):
            ss += V[i, h] * V[i, h]
    if proj > 0.0 and ss > proj * proj:
        f = proj / math.sqrt(ss)
        for h in range(n2 + 1):
            W[h, 0] *= f
            W[h, 1] *= f
        for i in range(n1 + 1):
            for h in range(n2):
                V[i, h] *= f
        ss = proj * proj
    return ss


@njit(cache=True)
def _retrofit(m, o, work, idx, row, k0, first):
    """:meth:`acrc_jsb.adaptive.Retrofit.step` on the flat buffers; increments land in work[U]."""
    n = idx[I_NX]
    xT = work[idx[I_XT]:idx[I_XT] + n]
    xL = work[idx[I_XL]:idx[I_XL] + n]
    ef = work[idx[I_EF]:idx[I_EF] + n]
    L = work[idx[I_L]:idx[I_L] + 2 * n].reshape((2, n))
    Ad = work[idx[I_AD]:idx[I_AD] + n * n].reshape((n, n))
    nw = n + 2
    Bd = work[idx[I_BD]:idx[I_BD] + n * nw].reshape((n, nw))
    w = work[idx[I_W]:idx[I_W] + nw]
    tmp = work[idx[I_TMP]:idx[I_TMP] + n]
    s = work[idx[I_S]:idx[I_S] + 2]
    mask = work[idx[I_MASK]:idx[I_MASK] + 2]
    active = work[idx[I_ACTIVE]:idx[I_ACTIVE] + 2]
    u = work[idx[I_U]:idx[I_U] + 2]
    x0 = work[idx[I_X0]:idx[I_X0] + n]
    sc = work[idx[I_X0] + n:idx[I_X0] + n + N_SCALARS]
    nin = idx[I_NIN]
    xin = work[idx[I_XIN]:idx[I_XIN] + nin]
    lo = work[idx[I_LO]:idx[I_LO] + nin]
    hi = work[idx[I_HI]:idx[I_HI] + nin]
    # plant state in deviation coordinates (Retrofit._plant_state)
    xT[0] = m[M_V]
    xT[1] = m[M_ALPHA]
    xT[2] = m[M_THETA]
    xT[3] = m[M_Q]
    xT[4] = m[M_H] - sc[S_H0]
    xT[5] = 0.5 * (m[M_EL] + m[M_ER]) / sc[S_FSRAD]
    xT[6] = m[M_THR]
    for i in range(n):
        xT[i] -= x0[i]
    if first:
        for i in range(n):
            xL[i] = xT[i]
    e0 = xT[0] - xL[0]
    e1 = xT[1] - xL[1]
    e4 = xT[4] - xL[4]
    xl0 = xL[0]
    xl4 = xL[4]
    a_f = sc[S_AF]
    for i in range(n):
        ef[i] = a_f * ef[i] + (1.0 - a_f) * (xT[i] - xL[i])
    for j in range(2):
        acc = 0.0
        for i in range(n):
            acc += L[j, i] * ef[i]
        s[j] = acc
    for i in range(nin):
        xin[i] = m[idx[I_SIZE + i]]
    freeze = sc[S_FREEZE] != 0.0
    dt = sc[S_DT]
    if idx[I_KIND] == KIND_CHEBYSHEV:
        order = idx[I_N1]
        nb = idx[I_N2]
        theta = work[idx[I_P0]:idx[I_P0] + 2 * nb].reshape((nb, 2))
        phi = work[idx[I_P1]:idx[I_P1] + nb]
        gamma = work[idx[I_P2]:idx[I_P2] + nb]
        tbuf = work[idx[I_P3]:idx[I_P3] + order + 1]
        ss = chebyshev_element(xin, lo, hi, order, gamma, theta, phi, tbuf, s, mask, freeze, o[O_DE], o[O_THR],
                               active, u, dt, sc[S_DELIM], sc[S_SIGMA], sc[S_KAPPA], sc[S_PROJ], sc[S_DZ])
    else:
        n1 = idx[I_N1]
        n2 = idx[I_N2]
        V = work[idx[I_P0]:idx[I_P0] + (n1 + 1) * n2].reshape((n1 + 1, n2))
        W = work[idx[I_P1]:idx[I_P1] + (n2 + 1) * 2].reshape((n2 + 1, 2))
        xbar = work[idx[I_P2]:idx[I_P2] + n1 + 1]
        sbar = work[idx[I_P3]:idx[I_P3] + n2 + 1]
        dsig = work[idx[I_P4]:idx[I_P4] + n2]
        z = work[idx[I_P5]:idx[I_P5] + n2]
        a_act = work[idx[I_P6]:idx[I_P6] + n2]
        ss = network_element(xin, lo, hi, a_act, V, W, xbar, sbar, dsig, z, sc[S_GW], sc[S_GV], sc[S_KAPPA], s, mask,
                             freeze, o[O_DE], o[O_THR], active, u, dt, sc[S_DELIM], sc[S_SIGMA], sc[S_PROJ], sc[S_DZ])
    # log (Retrofit.columns)
    row[k0 + 0] = u[0] * mask[0] * sc[S_FSRAD] * DEG
    row[k0 + 1] = u[1] * mask[1]
    row[k0 + 2] = xl4 + sc[S_H0]
    row[k0 + 3] = (xl0 + sc[S_V0]) * KMH
    row[k0 + 4] = e4
    row[k0 + 5] = e0 * KMH
    row[k0 + 6] = math.degrees(e1)
    row[k0 + 7] = s[0] * sc[S_FSRAD] * DEG
    row[k0 + 8] = s[1]
    row[k0 + 9] = math.sqrt(ss)
    # advance the linear model with the baseline's command (deviation) and the plant state
    w[0] = o[O_DE] - x0[5]
    w[1] = o[O_THR] - x0[6]
    for i in range(n):
        w[2 + i] = xT[i]
    for i in range(n):
        acc = 0.0
        for k in range(n):
            acc += Ad[i, k] * xL[k]
        for k in range(nw):
            acc += Bd[i, k] * w[k]
        tmp[i] = acc
    for i in range(n):
        xL[i] = tmp[i]


@njit(cache=True)
def control_step(raw, ctl, work, idx, log, noise, k, t, control, first):
    """One simulation step: convert the measurements, run the controller when ``control``, log.

    ``raw`` is the tuple of JSBSim's values in its own units (acrc_jsb.properties.STATE order);
    ``ctl`` the controller buffer (:func:`pack_controller`); the controllers see the measurements
    plus ``noise[k]`` where sensor noise is on, the log the true state. The commands to write land in
    ctl[C_O + O_THRCMD], ctl[C_O + O_DECMD], ctl[C_O + O_DA], ctl[C_O + O_DR].
    """
    b = ctl[C_B:C_B + B_SIZE]
    o = ctl[C_O:C_O + O_SIZE]
    cmd = ctl[C_CMD:C_CMD + 3]
    to_si = ctl[C_TOSI:C_TOSI + 18]
    m = ctl[C_M:C_M + 18]
    for i in range(18):
        m[i] = raw[i] * to_si[i]
    mc = m
    if ctl[C_NOISE] != 0.0:
        mc = ctl[C_MN:C_MN + 18]
        for i in range(18):
            mc[i] = m[i] + noise[k, i]
    row = log[k]
    if control:
        baseline_step(mc, cmd, b, o)
        d_de = 0.0
        d_thr = 0.0
        if idx[I_KIND] != KIND_NONE:
            _retrofit(mc, o, work, idx, row, row.shape[0] - 10, first)
            u = work[idx[I_U]:idx[I_U] + 2]
            mask = work[idx[I_MASK]:idx[I_MASK] + 2]
            d_de = u[0] * mask[0]
            d_thr = u[1] * mask[1]
        o[O_THRCMD] = o[O_THR] + d_thr
        o[O_DECMD] = o[O_DE] + d_de
    row[0] = t
    row[1] = m[M_H]
    row[2] = cmd[0]
    row[3] = cmd[0] - m[M_H]
    row[4] = m[M_V] * KMH
    row[5] = cmd[1] * KMH
    row[6] = m[M_ALPHA] * DEG
    row[7] = m[M_BETA] * DEG
    row[8] = m[M_Q] * DEG
    row[9] = m[M_THETA] * DEG
    row[10] = o[O_THETACMD] * DEG
    row[11] = m[M_PSI] * DEG
    row[12] = cmd[2] * DEG
    row[13] = m[M_PHI] * DEG
    row[14] = o[O_PHICMD] * DEG
    row[15] = m[M_HDOT]
    row[16] = m[M_THR]
    row[17] = o[O_THRCMD]
    row[18] = m[M_EL] * DEG
    row[19] = m[M_ER] * DEG
    row[20] = o[O_DECMD] * ctl[C_FS]
    row[21] = m[M_AL] * DEG
    row[22] = m[M_AR] * DEG
    row[23] = m[M_RUD] * DEG
    row[24] = m[M_RPM]


@njit(cache=True)
def repeat_chebyshev_element(n, xin, lo, hi, order, gamma, theta, phi, tbuf, s, mask, active, u, dt):
    """n evaluations + updates in compiled code: the element's own cost, without call overhead."""
    acc = 0.0
    for _ in range(n):
        acc += chebyshev_element(xin, lo, hi, order, gamma, theta, phi, tbuf, s, mask, True, 0.0, 0.2, active, u, dt,
                                 1.0, 0.0, 0.0, 0.0, 0.0)
    return acc


@njit(cache=True)
def repeat_network_element(n, xin, lo, hi, a_act, V, W, xbar, sbar, dsig, z, gw, gv, kappa, s, mask, active, u, dt):
    """n evaluations + updates of the network element in compiled code."""
    acc = 0.0
    for _ in range(n):
        acc += network_element(xin, lo, hi, a_act, V, W, xbar, sbar, dsig, z, gw, gv, kappa, s, mask, True, 0.0, 0.2,
                               active, u, dt, 1.0, 0.0, 0.0, 0.0)
    return acc
