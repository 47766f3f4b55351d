"""The airframe linearized by finite differences of the nonlinear model, the propeller's rpm a state.

Why not JSBSim's own ``FGLinearization``: after every perturbation it drives the propeller to its
steady state (``FGPropulsion::GetSteadyState``), so its rpm row and column are numerical noise
(A[rpm, rpm] = +0.009 for the paper's UAV, where the propeller's real mode is -1.2 /s), the
throttle acts on the airframe without the propeller's lag, and the airspeed column carries the
steady-state solver's tolerance: A[Vt, Vt] came out -0.296 /s where the derivative at a fixed
propeller speed is -0.194 /s, which made the linear phugoid four times too damped (zeta 0.39 against
0.11 in the nonlinear model's own response).

Here every derivative is taken on the nonlinear model itself, with the actuators passed through
(JSBSim's trim status, as in its own linearization):

* a state is perturbed through the initial condition (``ic/...``) and ``run_ic``; the propeller's
  rpm survives ``run_ic``, so it is held at its value;
* the rpm is perturbed by spinning the propeller to its steady state at a slightly different
  airspeed (the throttle, and so a piston engine's manifold pressure, unchanged), then putting
  the airframe back at the trim;
* a control is perturbed through its command. The throttle's effect on the rpm is taken from the
  steady states instead, B[rpm, thr] = -A[rpm, rpm] d rpm_ss / d thr: a piston engine's throttle
  acts through its manifold's lag (JSBSim's c172x: no rpm change in the first step at all), which a
  one-step derivative would miss; the model keeps the steady-state gain and leaves the lag out
  (for the paper's UAV's electric engine the two agree: 6100 rpm/s per unit throttle either way);
* the state derivative is read back: V, alpha, beta rates from the body accelerations, p, q, r
  rates and the Euler rates from JSBSim, the climb rate, and the rpm rate from one step.

The read-back deviations of every experiment (each + and -) form a least-squares problem for A and
B together, so a perturbation that moves a second state (the initial-condition solver keeps some
quantities and derives others) is accounted for instead of mistaken for a derivative.
"""
from __future__ import annotations

import math

import numpy as np

from . import properties as P

STATES = ("Vt", "Alpha", "Theta", "Q", "Alt", "Beta", "Phi", "P", "Psi", "R", "Rpm")
UNITS = ("m/s", "rad", "rad", "rad/s", "m", "rad", "rad", "rad/s", "rad", "rad/s", "rpm")
INPUTS = ("ThtlCmd", "DaCmd", "DeCmd", "DrCmd")
# perturbation sizes: small beside the flight, large beside the trim's residuals
STEP = {"Vt": 0.3, "Alpha": 0.003, "Theta": 0.003, "Q": 0.003, "Alt": 10.0, "Beta": 0.003, "Phi": 0.003,
        "P": 0.003, "Psi": 0.01, "R": 0.003}
RPM_SPIN_VT_STEP = 1.0          # the airspeed offset [m/s] whose steady state perturbs the rpm
INPUT_STEP = 0.01               # normalised command


def _state(sim):
    """The state vector in SI (rpm in rpm) as JSBSim holds it now."""
    g = sim.get
    return np.array([g(P.AIRSPEED), g(P.ALPHA), g(P.THETA), g(P.Q_RATE), g(P.ALTITUDE), g(P.BETA), g(P.PHI),
                     g(P.P_RATE), g(P.PSI), g(P.R_RATE), g(P.ENGINE_RPM)])


def _derivative(sim):
    """The state derivative at the state just initialised (SI; the rpm rate from one step)."""
    g = sim.get
    u, v, w = g(P.U_BODY), g(P.V_BODY), g(P.W_BODY)
    ud, vd, wd = g(P.UDOT), g(P.VDOT), g(P.WDOT)
    vt = math.sqrt(u * u + v * v + w * w)
    vt_dot = (u * ud + v * vd + w * wd) / vt
    alpha_dot = (u * wd - w * ud) / (u * u + w * w)
    beta_dot = (vd * vt - v * vt_dot) / (vt * math.sqrt(u * u + w * w))
    rpm0 = g(P.ENGINE_RPM)
    out = np.array([vt_dot, alpha_dot, g(P.THETA_DOT), g(P.QDOT), g(P.CLIMB_RATE), beta_dot, g(P.PHI_DOT),
                    g(P.PDOT), g(P.PSI_DOT), g(P.RDOT), 0.0])
    sim.step()                          # the propeller integrates its torque balance explicitly
    out[-1] = (g(P.ENGINE_RPM) - rpm0) / sim.dt_s
    return out


class _Experiment:
    """Set a perturbed state or command, initialise, read the state, the inputs and the derivative."""

    def __init__(self, sim):
        self.sim = sim
        self.x0 = _state(sim)
        self.commands = [sim.commands[c] for c in ("aileron", "elevator", "rudder")]
        self.u0 = np.array([sim.get(sim.throttle_cmds[0])] + [sim.get(c) for c in self.commands])

    def _set_ic(self, x):
        sim = self.sim
        for prop, value in ((P.IC_AIRSPEED, x[0]), (P.IC_ALPHA, x[1]), (P.IC_THETA, x[2]), (P.IC_Q, x[3]),
                            (P.IC_ALTITUDE, x[4]), (P.IC_BETA, x[5]), (P.IC_PHI, x[6]), (P.IC_P, x[7]),
                            (P.IC_PSI, x[8]), (P.IC_R, x[9])):
            sim.set(prop, value)

    def _set_inputs(self, u):
        self.sim.set_throttle(u[0])
        for prop, value in zip(self.commands, u[1:]):
            self.sim.set(prop, value)

    def spin(self, dvt=0.0, dthr=0.0):
        """The propeller at its steady state with the airframe at the trim plus ``dvt`` [m/s] and
        the throttle at the trim plus ``dthr``; returns that rpm."""
        x = self.x0.copy()
        x[0] += dvt
        self._set_ic(x)
        self._set_inputs(self.u0 + np.array([dthr, 0.0, 0.0, 0.0]))
        self.sim.run_ic()
        self.sim.fdm.get_propulsion().get_steady_state()
        return self.sim.get(P.ENGINE_RPM)

    def run(self, dx=None, du=None, spin_vt=0.0):
        sim, fdm = self.sim, self.sim.fdm
        fdm.set_trim_status(True)       # the actuators pass their commands through
        try:
            self.spin(spin_vt)
            x = self.x0.copy()
            if dx is not None:
                x[: len(dx)] += dx
            u = self.u0 + (du if du is not None else 0.0)
            self._set_ic(x)
            self._set_inputs(u)
            sim.run_ic()
            state = _state(sim)
            inputs = np.array([sim.get(sim.throttle_cmds[0])] + [sim.get(c) for c in self.commands])
            return state - self.x0, inputs - self.u0, _derivative(sim)
        finally:
            fdm.set_trim_status(False)

    def restore(self):
        """Back to the trim: state, commands, propeller."""
        self.sim.fdm.set_trim_status(True)
        try:
            self._set_ic(self.x0)
            self._set_inputs(self.u0)
            self.sim.run_ic()
            self.sim.fdm.get_propulsion().get_steady_state()
        finally:
            self.sim.fdm.set_trim_status(False)


def linearize(sim):
    """``(A, B, states, inputs)`` about the current trim, SI (rpm in rpm), actuators bypassed.

    ``sim`` must have just been trimmed, with the trim moved to the stick commands or not (the
    perturbations are taken about whatever the commands are). The model is left at the trim.
    """
    ex = _Experiment(sim)
    base_dx, base_du, xdot0 = ex.run()
    rows_x, rows_u, rows_d = [], [], []

    def record(dx=None, du=None, spin=0.0):
        ddx, ddu, d = ex.run(dx, du, spin_vt=spin)
        rows_x.append(ddx - base_dx)
        rows_u.append(ddu - base_du)
        rows_d.append(d - xdot0)

    n = len(STATES)
    for i, name in enumerate(STATES[:-1]):
        for sign in (1.0, -1.0):
            dx = np.zeros(n - 1)
            dx[i] = sign * STEP[name]
            record(dx=dx)
    for sign in (1.0, -1.0):
        record(spin=sign * RPM_SPIN_VT_STEP)
    for j in range(len(INPUTS)):
        for sign in (1.0, -1.0):
            du = np.zeros(len(INPUTS))
            du[j] = sign * INPUT_STEP
            record(du=du)
    X = np.hstack([np.array(rows_x), np.array(rows_u)])
    D = np.array(rows_d)
    sol, *_ = np.linalg.lstsq(X, D, rcond=None)
    A, B = sol[:n].T.copy(), sol[n:].T.copy()
    sim.fdm.set_trim_status(True)
    try:
        gain = (ex.spin(dthr=INPUT_STEP) - ex.spin(dthr=-INPUT_STEP)) / (2 * INPUT_STEP)
    finally:
        sim.fdm.set_trim_status(False)
    k = STATES.index("Rpm")
    B[k, INPUTS.index("ThtlCmd")] = -A[k, k] * gain
    ex.restore()
    return A, B, list(STATES), list(INPUTS)
