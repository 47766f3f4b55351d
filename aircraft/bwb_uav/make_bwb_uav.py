#!/usr/bin/env python3
"""Generate ``bwb_uav.xml``: the paper's blended-wing-body pusher UAV as a JSBSim model.

Run ``python aircraft/bwb_uav/make_bwb_uav.py`` after changing a number here; the test suite
checks that the committed XML is what this script writes (``tests/test_aircraft.py``).

Every number below carries its source. The geometry and masses are the paper's Table 1 (Shin, Min
and Tahk, J. Aerosp. Eng., "Retrofit Flight Control Using an Adaptive Chebyshev Function
Approximator"); the wing area, which the paper does not give, is chosen here from the sizing of its
three flight points (see ``WING_AREA_M2``). Aerodynamic coefficients are non-dimensional published
small-UAV values applied to this geometry; the full-envelope (+-180 deg) shape follows the
sigmoid blend of Beard and McLain (2012) into flat-plate behaviour as in Selig (2014).
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
M_TO_FT = 1.0 / 0.3048
M_TO_IN = 1.0 / 0.0254
KG_TO_LB = 2.2046226218
KGM2_TO_SLUGFT2 = 0.7375621493

# ---------------------------------------------------------------------------------------------
# Geometry and mass: paper Table 1 (span 3.0 m, fuselage 2.5 m, height 0.56 m, empty 50 kg,
# maximum take-off 55 kg).
SPAN_M = 3.0
FUSELAGE_LENGTH_M = 2.5
HEIGHT_M = 0.56
EMPTY_MASS_KG = 50.0
MTOW_KG = 55.0
# Wing area (not in the paper). Level flight needs CL*S = W / qbar: 0.81 m^2 at 200 m/120 km/h,
# 1.26 m^2 at 1000 m/100 km/h and 1.71 m^2 at 3000 m/95 km/h (shared aero-data sizing). A blended
# wing body of 3.0 m span and 2.5 m length carries a large centre body; S = 2.2 m^2 (mean chord
# 0.73 m, aspect ratio 4.1) puts case 2 at CL 0.78, 0.71 of the CLmax of 1.09 below, and keeps
# 90 km/h flyable at 3500 m (CL 0.91, 0.83 CLmax). Stall speed at 55 kg: 69 km/h at sea level,
# 80 km/h at 3000 m; so 60 km/h cannot be flown anywhere in the envelope.
WING_AREA_M2 = 2.2
MAC_M = 0.75                      # mean aerodynamic chord of a tapered BWB planform, > S/b = 0.733
ASPECT_RATIO = SPAN_M**2 / WING_AREA_M2
FUEL_KG = 2.0                     # the paper's 40 min at the nominal cruise's 2.79 kW: BSFC 1.075 kg/kWh (systems/normally_aspirated_engine.xml)
PAYLOAD_KG = MTOW_KG - EMPTY_MASS_KG - FUEL_KG
# Inertia from the geometry with Roskam's non-dimensional radii of gyration (Airplane Design
# Part V, single-engine propeller aircraft: Rx 0.25, Ry 0.34, Rz 0.39):
# Ixx = m (b Rx / 2)^2, Iyy = m (L Ry / 2)^2, Izz = m ((b + L)/2 Rz / 2)^2.
IXX_KGM2 = MTOW_KG * (SPAN_M * 0.25 / 2) ** 2
IYY_KGM2 = MTOW_KG * (FUSELAGE_LENGTH_M * 0.34 / 2) ** 2
IZZ_KGM2 = MTOW_KG * ((SPAN_M + FUSELAGE_LENGTH_M) / 2 * 0.39 / 2) ** 2
CG_X_M = 1.05                     # from the nose, structural frame (x aft)

# ---------------------------------------------------------------------------------------------
# Longitudinal aerodynamics.
# Lift-curve slope: Helmbold's low-aspect-ratio formula with a 2 pi section slope,
# a = 2 pi A / (2 + sqrt(A^2 + 4)); 3.92 /rad at A = 4.1.
CL_ALPHA = 2 * math.pi * ASPECT_RATIO / (2 + math.sqrt(ASPECT_RATIO**2 + 4))
CL0 = 0.15                        # reflexed BWB section: Wisnoe et al. (2017) best L/D near 3 deg
# Stall: Beard and McLain (2012), Eqs. 4.9-4.10, sigmoid blend from attached flow to a flat plate.
# alpha0 = 0.34 rad (not the 0.47 of the Aerosonde set, which gives CLmax ~ 2.4) gives
# CLmax 1.09 at 15.8 deg, typical of a cambered low-aspect-ratio wing; M = 30 makes the stall
# progressive rather than a step.
STALL_ALPHA0_RAD = 0.34
STALL_M = 30.0
CL_Q = 2.2                        # tail contribution 2 eta V_H a_t (Etkin and Reid): 2*0.9*0.3*4.1
# Split elevators on the horizontal tail between the booms. Totals from Beard and McLain (2012)
# newer Aerosonde set CLde 0.13 and book set Cmde -0.5; each elevator carries half. Positive
# deflection is trailing edge down (nose down).
CL_DE = 0.13
# Drag: parabolic polar before stall (Beard and McLain Eq. 4.11 form) with e = 0.85 and a
# parasite drag of 0.035 (Wisnoe et al. BWB CDmin < 0.03, plus booms, tails and engine);
# past stall a flat plate, CDmax = 1.11 + 0.018 A (Viterna and Corrigan 1982).
CD_P = 0.035
OSWALD_E = 0.85
CD_MAX = 1.11 + 0.018 * ASPECT_RATIO
CD_DE = 0.0135                    # Beard and McLain newer set, per rad of |elevator|
CD_BETA2 = 0.148                  # Skywalker X8, Gryte et al. (2018), CD ~ beta^2
# Pitching moment about the CG. Cm_alpha = -0.38 /rad (Beard and McLain book set; a static margin
# of ~10 % of the chord for this CL_alpha); Cm0 sets the trim elevator near zero at the nominal
# point; Cmq -3.6 (book set; with c/2V scaling) matches the tail estimate 2 eta V_H (l_t/c) a_t.
CM0 = 0.02
CM_ALPHA = -0.38
CM_Q = -3.6
CM_DE = -0.5
# Post-stall pitching moment: normal force acting near mid-chord, Cm = -0.55 sin(alpha) (Selig
# 2014 flat-plate component model: centre of pressure moves to ~0.5 c at 90 deg).
CM_FLATPLATE = -0.55

# ---------------------------------------------------------------------------------------------
# Lateral-directional aerodynamics: Beard and McLain (2012) book set (Aerosonde), non-dimensional
# on span b, applied to this geometry. Full-range beta shapes: CY and Cl ~ sin(beta), Cn ~
# sin(beta) cos(beta) (weathercock moment vanishes broadside).
CY_BETA = -0.98
CY_DR = 0.17                      # rudder positive trailing edge left -> side force to the right
CL_BETA = -0.12                   # rolling moment (lower-case l)
CL_P = -0.26
CL_R = 0.14
CL_DA = 0.08                      # total of both ailerons; positive = right roll
CL_DR = 0.105 * 0.1               # twin rudders on booms sit near the CG height: 10 % of the book value
CN_BETA = 0.25
CN_P = 0.022
CN_R = -0.35
CN_DA = 0.06
CN_DR = -0.032 * 2.0              # two rudders: twice the single-fin value of the book set
CY_P = 0.0
CY_R = 0.0
# Split elevators give a small rolling moment when deflected differentially: half the tail lift
# acting at the elevator's mid-span (0.4 m) over the span b.
ELEVATOR_ARM_M = 0.4

ALPHA_DEG = np.concatenate([
    np.arange(-180, -30, 10), np.arange(-30, -10, 2), np.arange(-10, 25, 1),
    np.arange(25, 40, 2.5), np.arange(40, 181, 10)]).astype(float)
BETA_DEG = np.array([-90, -60, -45, -30, -20, -15, -10, -5, 0, 5, 10, 15, 20, 30, 45, 60, 90], float)


def blend(alpha_rad):
    """Beard and McLain (2012) Eq. 4.10 sigmoid: 0 in attached flow, 1 past stall."""
    a0, m = STALL_ALPHA0_RAD, STALL_M
    num = 1 + np.exp(-m * (alpha_rad - a0)) + np.exp(m * (alpha_rad + a0))
    den = (1 + np.exp(-m * (alpha_rad - a0))) * (1 + np.exp(m * (alpha_rad + a0)))
    return num / den


def lift_coefficient(alpha_rad):
    s = blend(alpha_rad)
    attached = CL0 + CL_ALPHA * alpha_rad
    plate = 2 * np.sign(alpha_rad) * np.sin(alpha_rad) ** 2 * np.cos(alpha_rad)
    return (1 - s) * attached + s * plate


def drag_coefficient(alpha_rad):
    s = blend(alpha_rad)
    attached = CD_P + (CL0 + CL_ALPHA * alpha_rad) ** 2 / (math.pi * OSWALD_E * ASPECT_RATIO)
    plate = CD_P + CD_MAX * np.sin(alpha_rad) ** 2
    return (1 - s) * attached + s * plate


def pitch_coefficient(alpha_rad):
    s = blend(alpha_rad)
    attached = CM0 + CM_ALPHA * alpha_rad
    plate = CM_FLATPLATE * np.sin(alpha_rad)
    return (1 - s) * attached + s * plate


def control_effectiveness(alpha_rad):
    """Tail-surface effectiveness: 1 in attached flow, 0.3 past stall, in the wake of the stalled
    wing (Selig 2014 reduces tail dynamic pressure behind a stalled wing); same blend as lift."""
    s = blend(alpha_rad)
    return (1 - s) * 1.0 + s * 0.3


def table1(var, xs, ys, fmt="%.5f"):
    rows = "\n".join(f"            {x:9.4f} {fmt % y}" for x, y in zip(xs, ys))
    return (f"<table>\n          <independentVar lookup=\"row\">{var}</independentVar>\n"
            f"          <tableData>\n{rows}\n          </tableData>\n        </table>")


def fn(name, description, factors, table=None, indent="      "):
    parts = "".join(f"\n{indent}    <property>{p}</property>" for p in factors if not p.startswith("<"))
    parts += "".join(f"\n{indent}    {p}" for p in factors if p.startswith("<"))
    if table is not None:
        parts += f"\n{indent}    " + table
    return (f"{indent}<function name=\"{name}\">\n{indent}  <description>{description}</description>\n"
            f"{indent}  <product>{parts}\n{indent}  </product>\n{indent}</function>\n")


def value(v):
    return f"<value>{v:.6g}</value>"


def aerodynamics_xml():
    a = np.radians(ALPHA_DEG)
    b = np.radians(BETA_DEG)
    eff = control_effectiveness(a)
    cl = lift_coefficient(a)
    cd = drag_coefficient(a)
    cm = pitch_coefficient(a)
    alpha = "aero/alpha-rad"
    beta = "aero/beta-rad"
    qs = "aero/qbar-area"
    out = []
    out.append("  <aerodynamics>\n")
    out.append("    <!-- Attached-flow alpha range, used by JSBSim's trimmer as its alpha search bounds:\n"
               "         from the zero-lift angle's mirror to CLmax. -->\n")
    out.append(f"    <alphalimits unit=\"DEG\">\n      <min>-15</min>\n      <max>{math.degrees(STALL_ALPHA0_RAD) - 3:.1f}</max>\n    </alphalimits>\n")
    out.append("    <!-- Reduced rates and effectiveness. -->\n")
    out.append("    <function name=\"aero/function/tail-effectiveness\">\n"
               "      <description>Tail surface effectiveness against alpha (1 attached, 0.3 past stall)</description>\n"
               "      " + table1(alpha, a, eff, "%.4f").replace("\n", "\n  ") + "\n    </function>\n")
    out.append("    <function name=\"aero/function/lift-beta-factor\">\n"
               "      <description>cos^2(beta): lift of the wing in sideslip</description>\n"
               "      " + table1(beta, b, np.cos(b) ** 2, "%.4f").replace("\n", "\n  ") + "\n    </function>\n")
    lat_eff = "aero/function/tail-effectiveness"

    # LIFT
    out.append("    <axis name=\"LIFT\">\n")
    out.append(f"      <!-- CL(alpha) over +-180 deg: CL0 {CL0}, CLalpha {CL_ALPHA:.3f}/rad (Helmbold, A = {ASPECT_RATIO:.2f}),\n"
               f"           Beard and McLain (2012) Eq. 4.9-4.10 blend, alpha0 {STALL_ALPHA0_RAD} rad, M {STALL_M},\n"
               f"           flat plate 2 sign(a) sin^2(a) cos(a) past stall; times cos^2(beta). -->\n")
    out.append(fn("aero/coefficient/CL_alpha", "Lift due to alpha",
                  [qs, "aero/function/lift-beta-factor"], table1(alpha, a, cl).replace("\n", "\n    ")))
    out.append("      <!-- CLq: tail estimate 2 eta V_H a_t (Etkin and Reid), c/2V scaling. -->\n")
    out.append(fn("aero/coefficient/CL_q", "Lift due to pitch rate",
                  [qs, "aero/ci2vel", "velocities/q-aero-rad_sec", value(CL_Q)]))
    out.append(f"      <!-- Elevators: total CLde {CL_DE} (Beard and McLain newer Aerosonde set), half per side. -->\n")
    for side in ("left", "right"):
        out.append(fn(f"aero/coefficient/CL_de_{side}", f"Lift due to the {side} elevator",
                      [qs, f"fcs/elevator-{side}-pos-rad", lat_eff, f"fault/elevator-{side}-effectiveness",
                       value(CL_DE / 2)]))
    out.append("    </axis>\n")

    # DRAG
    out.append("    <axis name=\"DRAG\">\n")
    out.append(f"      <!-- CD(alpha): CDp {CD_P} + CL^2/(pi e A), e {OSWALD_E} (Beard and McLain Eq. 4.11 form) before stall,\n"
               f"           flat plate CDp + CDmax sin^2(a), CDmax = 1.11 + 0.018 A = {CD_MAX:.3f} (Viterna) after. -->\n")
    out.append(fn("aero/coefficient/CD_alpha", "Drag due to alpha", [qs], table1(alpha, a, cd).replace("\n", "\n    ")))
    out.append(f"      <!-- CD ~ beta^2: {CD_BETA2} sin^2(beta) (Skywalker X8, Gryte et al. 2018). -->\n")
    out.append(fn("aero/coefficient/CD_beta", "Drag due to sideslip", [qs],
                  table1(beta, b, CD_BETA2 * np.sin(b) ** 2).replace("\n", "\n    ")))
    out.append(f"      <!-- CDde {CD_DE} per rad of |deflection| (Beard and McLain newer set), half per side. -->\n")
    for side in ("left", "right"):
        out.append(fn(f"aero/coefficient/CD_de_{side}", f"Drag due to the {side} elevator",
                      [qs, f"<abs><property>fcs/elevator-{side}-pos-rad</property></abs>", value(CD_DE / 2)]))
    out.append("    </axis>\n")

    # SIDE
    out.append("    <axis name=\"SIDE\">\n")
    out.append(f"      <!-- CY: CYbeta {CY_BETA} (Beard and McLain book set) as CYbeta sin(beta) over +-90 deg; CYdr {CY_DR}. -->\n")
    out.append(fn("aero/coefficient/CY_beta", "Side force due to sideslip", [qs],
                  table1(beta, b, CY_BETA * np.sin(b)).replace("\n", "\n    ")))
    out.append(fn("aero/coefficient/CY_dr", "Side force due to the rudders",
                  [qs, "fcs/rudder-pos-rad", lat_eff, value(CY_DR)]))
    out.append("    </axis>\n")

    # ROLL
    out.append("    <axis name=\"ROLL\">\n")
    out.append(f"      <!-- Beard and McLain (2012) book set: Clbeta {CL_BETA}, Clp {CL_P}, Clr {CL_R}, Clda {CL_DA} (half per\n"
               f"           aileron, left positive TE down, right positive TE down), Cldr {CL_DR:.4f} (twin rudders near the CG\n"
               f"           height: 10 % of the book value). Split elevators: half-tail lift at {ELEVATOR_ARM_M} m. -->\n")
    out.append(fn("aero/coefficient/Cl_beta", "Roll due to sideslip", [qs, "metrics/bw-ft"],
                  table1(beta, b, CL_BETA * np.sin(b)).replace("\n", "\n    ")))
    out.append(fn("aero/coefficient/Cl_p", "Roll damping", [qs, "metrics/bw-ft", "aero/bi2vel",
                                                            "velocities/p-aero-rad_sec", value(CL_P)]))
    out.append(fn("aero/coefficient/Cl_r", "Roll due to yaw rate", [qs, "metrics/bw-ft", "aero/bi2vel",
                                                                    "velocities/r-aero-rad_sec", value(CL_R)]))
    out.append(fn("aero/coefficient/Cl_da_left", "Roll due to the left aileron",
                  [qs, "metrics/bw-ft", "fcs/aileron-left-pos-rad", value(CL_DA / 2)]))
    out.append(fn("aero/coefficient/Cl_da_right", "Roll due to the right aileron",
                  [qs, "metrics/bw-ft", "fcs/aileron-right-pos-rad", value(-CL_DA / 2)]))
    out.append(fn("aero/coefficient/Cl_dr", "Roll due to the rudders",
                  [qs, "metrics/bw-ft", "fcs/rudder-pos-rad", lat_eff, value(CL_DR)]))
    arm = ELEVATOR_ARM_M / SPAN_M
    out.append(fn("aero/coefficient/Cl_de_left", "Roll due to the left elevator (left tail lift rolls right)",
                  [qs, "metrics/bw-ft", "fcs/elevator-left-pos-rad", lat_eff, "fault/elevator-left-effectiveness",
                   value(CL_DE / 2 * arm)]))
    out.append(fn("aero/coefficient/Cl_de_right", "Roll due to the right elevator",
                  [qs, "metrics/bw-ft", "fcs/elevator-right-pos-rad", lat_eff, "fault/elevator-right-effectiveness",
                   value(-CL_DE / 2 * arm)]))
    out.append("    </axis>\n")

    # PITCH
    out.append("    <axis name=\"PITCH\">\n")
    out.append(f"      <!-- Cm(alpha) over +-180 deg: Cm0 {CM0}, Cmalpha {CM_ALPHA} (Beard and McLain book set) attached,\n"
               f"           {CM_FLATPLATE} sin(a) past stall (normal force at mid-chord, Selig 2014), same blend as lift.\n"
               f"           Cmq {CM_Q} (book set), Cmde {CM_DE} total, half per elevator. -->\n")
    out.append(fn("aero/coefficient/Cm_alpha", "Pitch due to alpha", [qs, "metrics/cbarw-ft"],
                  table1(alpha, a, cm).replace("\n", "\n    ")))
    out.append("      <!-- fault/pitch-damping-factor (1 when healthy) scales Cmq: a loss of pitch damping. -->\n")
    out.append(fn("aero/coefficient/Cm_q", "Pitch damping", [qs, "metrics/cbarw-ft", "aero/ci2vel",
                                                             "velocities/q-aero-rad_sec", "fault/pitch-damping-factor",
                                                             value(CM_Q)]))
    for side in ("left", "right"):
        out.append(fn(f"aero/coefficient/Cm_de_{side}", f"Pitch due to the {side} elevator",
                      [qs, "metrics/cbarw-ft", f"fcs/elevator-{side}-pos-rad", lat_eff,
                       f"fault/elevator-{side}-effectiveness", value(CM_DE / 2)]))
    out.append("    </axis>\n")

    # YAW
    out.append("    <axis name=\"YAW\">\n")
    out.append(f"      <!-- Beard and McLain (2012) book set: Cnbeta {CN_BETA} (as sin(b) cos(b)), Cnp {CN_P}, Cnr {CN_R},\n"
               f"           Cnda {CN_DA} (half per aileron), Cndr {CN_DR:.3f} (two rudders: twice the single-fin value). -->\n")
    out.append(fn("aero/coefficient/Cn_beta", "Yaw due to sideslip", [qs, "metrics/bw-ft"],
                  table1(beta, b, CN_BETA * np.sin(b) * np.cos(b)).replace("\n", "\n    ")))
    out.append(fn("aero/coefficient/Cn_p", "Yaw due to roll rate", [qs, "metrics/bw-ft", "aero/bi2vel",
                                                                    "velocities/p-aero-rad_sec", value(CN_P)]))
    out.append(fn("aero/coefficient/Cn_r", "Yaw damping", [qs, "metrics/bw-ft", "aero/bi2vel",
                                                           "velocities/r-aero-rad_sec", value(CN_R)]))
    out.append(fn("aero/coefficient/Cn_da_left", "Yaw due to the left aileron",
                  [qs, "metrics/bw-ft", "fcs/aileron-left-pos-rad", value(CN_DA / 2)]))
    out.append(fn("aero/coefficient/Cn_da_right", "Yaw due to the right aileron",
                  [qs, "metrics/bw-ft", "fcs/aileron-right-pos-rad", value(-CN_DA / 2)]))
    out.append(fn("aero/coefficient/Cn_dr", "Yaw due to the rudders",
                  [qs, "metrics/bw-ft", "fcs/rudder-pos-rad", lat_eff, value(CN_DR)]))
    out.append("    </axis>\n")
    out.append("  </aerodynamics>\n")
    return "".join(out)


def location(x_m, y_m, z_m, name=None, indent="      "):
    n = f" name=\"{name}\"" if name else ""
    return (f"{indent}<location{n} unit=\"IN\">\n{indent}  <x>{x_m * M_TO_IN:.2f}</x>\n"
            f"{indent}  <y>{y_m * M_TO_IN:.2f}</y>\n{indent}  <z>{z_m * M_TO_IN:.2f}</z>\n{indent}</location>\n")


def contact(name, x, y, z):
    return (f"    <contact type=\"BOGEY\" name=\"{name}\">\n" + location(x, y, z) +
            "      <static_friction>0.8</static_friction>\n      <dynamic_friction>0.5</dynamic_friction>\n"
            "      <rolling_friction>0.02</rolling_friction>\n"
            "      <spring_coeff unit=\"LBS/FT\">600</spring_coeff>\n"
            "      <damping_coeff unit=\"LBS/FT/SEC\">60</damping_coeff>\n"
            "      <max_steer unit=\"DEG\">0</max_steer>\n      <brake_group>NONE</brake_group>\n"
            "      <retractable>0</retractable>\n    </contact>\n")


def model_xml():
    empty_lb = EMPTY_MASS_KG * KG_TO_LB
    head = f"""<?xml version="1.0"?>
<!-- GENERATED by make_bwb_uav.py: edit the script, not this file. -->
<fdm_config name="bwb_uav" version="2.0" release="BETA"
            xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
            xsi:noNamespaceSchemaLocation="http://jsbsim.sourceforge.net/JSBSim.xsd">
  <fileheader>
    <author>acrc-jsb</author>
    <description>Blended-wing-body pusher UAV with twin vertical tails on booms: the test bed of
      Shin, Min and Tahk, "Retrofit Flight Control Using an Adaptive Chebyshev Function
      Approximator", J. Aerosp. Eng. (Table 1, Fig. 23). Full-envelope aerodynamics.</description>
    <reference refID="Shin-Min-Tahk" author="S.-S. Shin, B.-M. Min, M.-J. Tahk" title="Retrofit Flight Control Using an Adaptive Chebyshev Function Approximator" date="2012"/>
    <reference refID="Beard-McLain" author="R. W. Beard, T. W. McLain" title="Small Unmanned Aircraft: Theory and Practice" date="2012"/>
    <reference refID="Selig" author="M. S. Selig" title="Modeling Full-Envelope Aerodynamics of Small UAVs in Realtime, AIAA 2010-7635; J. Aircraft 51(6)" date="2014"/>
    <reference refID="Wisnoe" author="W. Wisnoe et al." title="Wind tunnel experiments of a blended wing body UAV" date="2017"/>
    <reference refID="Gryte" author="K. Gryte et al." title="Aerodynamic modeling of the Skywalker X8 fixed-wing UAV, ICUAS" date="2018"/>
    <reference refID="Roskam" author="J. Roskam" title="Airplane Design Part V: component weight estimation (radii of gyration)" date="1985"/>
  </fileheader>

  <!-- Table 1: span {SPAN_M} m, fuselage {FUSELAGE_LENGTH_M} m, height {HEIGHT_M} m. Wing area {WING_AREA_M2} m^2 chosen
       from the three flight points (see make_bwb_uav.py); aspect ratio {ASPECT_RATIO:.2f}. -->
  <metrics>
    <wingarea unit="FT2">{WING_AREA_M2 * M_TO_FT**2:.4f}</wingarea>
    <wingspan unit="FT">{SPAN_M * M_TO_FT:.4f}</wingspan>
    <chord unit="FT">{MAC_M * M_TO_FT:.4f}</chord>
    <htailarea unit="FT2">{0.30 * M_TO_FT**2:.4f}</htailarea>
    <htailarm unit="FT">{1.2 * M_TO_FT:.4f}</htailarm>
    <vtailarea unit="FT2">{0.16 * M_TO_FT**2:.4f}</vtailarea>
    <vtailarm unit="FT">{1.2 * M_TO_FT:.4f}</vtailarm>
{location(CG_X_M, 0, 0, "AERORP", "    ")}{location(0.3, 0, 0.1, "EYEPOINT", "    ")}{location(CG_X_M, 0, 0, "VRP", "    ")}  </metrics>

  <!-- Table 1: empty {EMPTY_MASS_KG} kg, maximum take-off {MTOW_KG} kg = empty + {PAYLOAD_KG} kg payload + {FUEL_KG} kg fuel.
       Inertia at {MTOW_KG} kg from Roskam's radii of gyration: Ixx {IXX_KGM2:.2f}, Iyy {IYY_KGM2:.2f}, Izz {IZZ_KGM2:.2f} kg m^2. -->
  <mass_balance>
    <ixx unit="SLUG*FT2">{IXX_KGM2 * KGM2_TO_SLUGFT2:.4f}</ixx>
    <iyy unit="SLUG*FT2">{IYY_KGM2 * KGM2_TO_SLUGFT2:.4f}</iyy>
    <izz unit="SLUG*FT2">{IZZ_KGM2 * KGM2_TO_SLUGFT2:.4f}</izz>
    <ixz unit="SLUG*FT2">0.0</ixz>
    <emptywt unit="LBS">{empty_lb:.3f}</emptywt>
{location(CG_X_M, 0, 0, "CG", "    ")}    <pointmass name="payload">
      <weight unit="LBS">{PAYLOAD_KG * KG_TO_LB:.3f}</weight>
{location(CG_X_M, 0, 0, None, "      ")}    </pointmass>
  </mass_balance>

  <ground_reactions>
{contact("NOSE", 0.35, 0.0, -0.30)}{contact("LEFT_MAIN", 1.15, -0.45, -0.30)}{contact("RIGHT_MAIN", 1.15, 0.45, -0.30)}  </ground_reactions>

  <!-- Pusher propeller at the tail of the fuselage, thrust line through the CG. -->
  <propulsion>
    <engine file="bwb_uav_engine">
      <feed>0</feed>
      <thruster file="bwb_uav_prop">
        <sense>1</sense>
{location(FUSELAGE_LENGTH_M - 0.05, 0, 0, None, "        ")}        <orient unit="DEG">
          <roll>0.0</roll>
          <pitch>0.0</pitch>
          <yaw>0.0</yaw>
        </orient>
      </thruster>
    </engine>
    <tank type="FUEL">
{location(CG_X_M, 0, 0, None, "      ")}      <capacity unit="LBS">{FUEL_KG * KG_TO_LB:.3f}</capacity>
      <contents unit="LBS">{FUEL_KG * KG_TO_LB:.3f}</contents>
    </tank>
  </propulsion>

  <!-- The piston engine's power lapse with altitude and its fuel burn (systems/normally_aspirated_engine.xml),
       then the actuators: every surface 20/(s + 20), +-30 deg, +-60 deg/s (the paper); throttle lag. -->
  <system file="normally_aspirated_engine"/>
  <system file="split_surface_actuators"/>

"""
    return head + aerodynamics_xml() + "</fdm_config>\n"


def main():
    (HERE / "bwb_uav.xml").write_text(model_xml())


if __name__ == "__main__":
    main()
