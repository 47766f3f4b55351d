"""Every JSBSim property the project reads or writes, in one place, with its unit.

``Prop.to_si`` multiplies the JSBSim value into the SI unit in ``si_unit``; the adapter divides by it
when writing. Nothing outside :mod:`acrc_jsb.jsbsim_adapter` names a JSBSim property string.
"""
from dataclasses import dataclass

from ..units import KG_M2_PER_SLUG_FT2, KG_PER_LB, M_PER_FT, M_PER_IN, RAD_PER_DEG, W_PER_HP


@dataclass(frozen=True)
class Prop:
    name: str          # JSBSim property path
    jsbsim_unit: str
    si_unit: str
    to_si: float       # SI value = JSBSim value * to_si
    description: str


def _p(name, jsb_unit, si_unit, to_si, description):
    return Prop(name, jsb_unit, si_unit, to_si, description)


# --- state (read) -------------------------------------------------------------------------------
ALTITUDE = _p("position/h-sl-ft", "ft", "m", M_PER_FT, "altitude above mean sea level")
AIRSPEED = _p("velocities/vt-fps", "ft/s", "m/s", M_PER_FT, "true airspeed")
CLIMB_RATE = _p("velocities/h-dot-fps", "ft/s", "m/s", M_PER_FT, "rate of climb")
ALPHA = _p("aero/alpha-rad", "rad", "rad", 1.0, "angle of attack")
BETA = _p("aero/beta-rad", "rad", "rad", 1.0, "sideslip angle")
P_RATE = _p("velocities/p-rad_sec", "rad/s", "rad/s", 1.0, "body roll rate")
Q_RATE = _p("velocities/q-rad_sec", "rad/s", "rad/s", 1.0, "body pitch rate")
R_RATE = _p("velocities/r-rad_sec", "rad/s", "rad/s", 1.0, "body yaw rate")
PHI = _p("attitude/phi-rad", "rad", "rad", 1.0, "bank angle")
THETA = _p("attitude/theta-rad", "rad", "rad", 1.0, "pitch angle")
PSI = _p("attitude/psi-rad", "rad", "rad", 1.0, "true heading, 0 to 2 pi")
U_BODY = _p("velocities/u-fps", "ft/s", "m/s", M_PER_FT, "body x velocity")
V_BODY = _p("velocities/v-fps", "ft/s", "m/s", M_PER_FT, "body y velocity")
W_BODY = _p("velocities/w-fps", "ft/s", "m/s", M_PER_FT, "body z velocity")
UDOT = _p("accelerations/udot-ft_sec2", "ft/s2", "m/s2", M_PER_FT, "body x acceleration")
VDOT = _p("accelerations/vdot-ft_sec2", "ft/s2", "m/s2", M_PER_FT, "body y acceleration")
WDOT = _p("accelerations/wdot-ft_sec2", "ft/s2", "m/s2", M_PER_FT, "body z acceleration")
PDOT = _p("accelerations/pdot-rad_sec2", "rad/s2", "rad/s2", 1.0, "roll acceleration")
QDOT = _p("accelerations/qdot-rad_sec2", "rad/s2", "rad/s2", 1.0, "pitch acceleration")
RDOT = _p("accelerations/rdot-rad_sec2", "rad/s2", "rad/s2", 1.0, "yaw acceleration")
PHI_DOT = _p("velocities/phidot-rad_sec", "rad/s", "rad/s", 1.0, "bank angle rate")
THETA_DOT = _p("velocities/thetadot-rad_sec", "rad/s", "rad/s", 1.0, "pitch angle rate")
PSI_DOT = _p("velocities/psidot-rad_sec", "rad/s", "rad/s", 1.0, "heading rate")
SIM_TIME = _p("simulation/sim-time-sec", "s", "s", 1.0, "simulation time")
ENGINE_RPM = _p("propulsion/engine/engine-rpm", "rpm", "rpm", 1.0, "engine shaft speed")
ENGINE_POWER = _p("propulsion/engine/power-hp", "hp", "W", W_PER_HP, "engine shaft power")
POWER_AVAILABLE_NORM = _p("propulsion/power-available-norm", "1", "1", 1.0,
                          "fraction of the engines' rated power available here (systems/normally_aspirated_engine.xml)")
FUEL = _p("propulsion/tank[0]/contents-lbs", "lbm", "kg", 0.45359237, "fuel in the first tank")
THRUST = _p("propulsion/engine/thrust-lbs", "lbf", "N", 4.4482216153, "propeller thrust")
MASS = _p("inertia/mass-slugs", "slug", "kg", 14.593902937, "total mass")

# --- controls (write) ---------------------------------------------------------------------------
THROTTLE_CMD = _p("fcs/throttle-cmd-norm", "norm", "norm", 1.0, "throttle command, 0 to 1")
ELEVATOR_CMD = _p("fcs/elevator-cmd-norm", "norm", "norm", 1.0, "elevator command, 1 = 30 deg TE down")
AILERON_CMD = _p("fcs/aileron-cmd-norm", "norm", "norm", 1.0, "aileron command, 1 = 30 deg, roll right")
RUDDER_CMD = _p("fcs/rudder-cmd-norm", "norm", "norm", 1.0, "rudder command, 1 = 30 deg TE left")
PITCH_TRIM_CMD = _p("fcs/pitch-trim-cmd-norm", "norm", "norm", 1.0, "pitch trim, where the trimmer leaves its solution")
ROLL_TRIM_CMD = _p("fcs/roll-trim-cmd-norm", "norm", "norm", 1.0, "roll trim")
YAW_TRIM_CMD = _p("fcs/yaw-trim-cmd-norm", "norm", "norm", 1.0, "yaw trim")

# --- positions after the actuators (read): the paper's UAV; other airframes name theirs in their
# profile (acrc_jsb/sim/airframe.py) ---------------------------------------------------------------
THROTTLE_POS = _p("fcs/throttle-pos-norm", "norm", "norm", 1.0, "throttle after its lag")
ELEVATOR_LEFT_POS = _p("fcs/elevator-left-pos-deg", "deg", "rad", RAD_PER_DEG, "left elevator, TE down")
ELEVATOR_RIGHT_POS = _p("fcs/elevator-right-pos-deg", "deg", "rad", RAD_PER_DEG, "right elevator, TE down")
AILERON_LEFT_POS = _p("fcs/aileron-left-pos-deg", "deg", "rad", RAD_PER_DEG, "left aileron, TE down")
AILERON_RIGHT_POS = _p("fcs/aileron-right-pos-deg", "deg", "rad", RAD_PER_DEG, "right aileron, TE down")
RUDDER_POS = _p("fcs/rudder-pos-deg", "deg", "rad", RAD_PER_DEG, "rudders, TE left")

# --- initial conditions and engine --------------------------------------------------------------
IC_ALTITUDE = _p("ic/h-sl-ft", "ft", "m", M_PER_FT, "initial altitude")
IC_AIRSPEED = _p("ic/vt-fps", "ft/s", "m/s", M_PER_FT, "initial true airspeed")
IC_GAMMA = _p("ic/gamma-deg", "deg", "rad", RAD_PER_DEG, "initial flight-path angle")
IC_HEADING = _p("ic/psi-true-deg", "deg", "rad", RAD_PER_DEG, "initial heading")
IC_ALPHA = _p("ic/alpha-rad", "rad", "rad", 1.0, "initial angle of attack")
IC_BETA = _p("ic/beta-rad", "rad", "rad", 1.0, "initial sideslip")
IC_THETA = _p("ic/theta-rad", "rad", "rad", 1.0, "initial pitch angle")
IC_PHI = _p("ic/phi-rad", "rad", "rad", 1.0, "initial bank angle")
IC_PSI = _p("ic/psi-true-rad", "rad", "rad", 1.0, "initial heading")
IC_P = _p("ic/p-rad_sec", "rad/s", "rad/s", 1.0, "initial roll rate")
IC_Q = _p("ic/q-rad_sec", "rad/s", "rad/s", 1.0, "initial pitch rate")
IC_R = _p("ic/r-rad_sec", "rad/s", "rad/s", 1.0, "initial yaw rate")
IC_TERRAIN = _p("ic/terrain-elevation-ft", "ft", "m", M_PER_FT, "terrain elevation")
ENGINE_SET_RUNNING = _p("propulsion/set-running", "flag", "flag", 1.0, "-1 starts every engine")
TOTAL_WEIGHT = _p("inertia/weight-lbs", "lbs", "kg", KG_PER_LB, "the aircraft's weight")
EMPTY_WEIGHT = _p("inertia/empty-weight-lbs", "lbs", "kg", KG_PER_LB, "the empty weight (<mass_balance><emptywt>)")


CG_X = _p("inertia/cg-x-in", "in", "m", M_PER_IN, "the centre of gravity's x (structural frame, aft positive)")
IYY = _p("inertia/iyy-slugs_ft2", "slug ft2", "kg m2", KG_M2_PER_SLUG_FT2, "the pitch moment of inertia about the CG")
WINGSPAN = _p("metrics/bw-ft", "ft", "m", M_PER_FT, "the wing span")
WING_AREA = _p("metrics/Sw-sqft", "ft2", "m2", M_PER_FT ** 2, "the wing's reference area")
CHORD = _p("metrics/cbarw-ft", "ft", "m", M_PER_FT, "the wing's mean chord")


def pointmass_weight(i):
    """The weight of the model's point mass ``i`` (its payload, ballast), in kg."""
    return _p(f"inertia/pointmass-weight-lbs[{i}]", "lbs", "kg", KG_PER_LB, f"point mass {i}'s weight")


def pointmass_x(i):
    """The x of the model's point mass ``i`` (structural frame, aft positive), in m."""
    return _p(f"inertia/pointmass-location-X-inches[{i}]", "in", "m", M_PER_IN, f"point mass {i}'s x")

# what the controllers measure (acrc_jsb.control.signals.MEASUREMENTS); the surface and throttle
# positions are the profile's (acrc_jsb.sim.airframe), these are the paper's UAV's
MEASURED = {
    "altitude_m": ALTITUDE, "airspeed_mps": AIRSPEED, "climb_rate_mps": CLIMB_RATE, "alpha_rad": ALPHA,
    "beta_rad": BETA, "p_radps": P_RATE, "q_radps": Q_RATE, "r_radps": R_RATE, "phi_rad": PHI, "theta_rad": THETA,
    "psi_rad": PSI, "engine_rpm": ENGINE_RPM, "throttle_pos_norm": THROTTLE_POS,
    "elevator_left_rad": ELEVATOR_LEFT_POS, "elevator_right_rad": ELEVATOR_RIGHT_POS,
    "aileron_left_rad": AILERON_LEFT_POS, "aileron_right_rad": AILERON_RIGHT_POS, "rudder_rad": RUDDER_POS}
# the profile's [surfaces] key of each position measurement
POSITION_KEYS = {"throttle_pos_norm": "throttle", "elevator_left_rad": "elevator_left",
                 "elevator_right_rad": "elevator_right", "aileron_left_rad": "aileron_left",
                 "aileron_right_rad": "aileron_right", "rudder_rad": "rudder"}
CONTROLS = (THROTTLE_CMD, ELEVATOR_CMD, AILERON_CMD, RUDDER_CMD)
TRIMS = (PITCH_TRIM_CMD, ROLL_TRIM_CMD, YAW_TRIM_CMD)
