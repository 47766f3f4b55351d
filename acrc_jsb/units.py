"""Unit conversions. SI inside the project; JSBSim's feet, slugs and pounds only at the adapter."""
import math

FT_PER_M = 1.0 / 0.3048
M_PER_FT = 0.3048
KMH_PER_MPS = 3.6
MPS_PER_KMH = 1.0 / 3.6
DEG_PER_RAD = 180.0 / math.pi
RAD_PER_DEG = math.pi / 180.0
W_PER_HP = 745.699872
LB_PER_KG = 2.2046226218              # JSBSim's masses are in pounds (avoirdupois: 0.45359237 kg)
KG_PER_LB = 0.45359237
M_PER_IN = 0.0254
KG_M2_PER_SLUG_FT2 = 14.593902937 * 0.3048 ** 2     # a slug is 14.5939 kg: 1.35582 kg m^2
STANDARD_GRAVITY_MPS2 = 9.80665


def wrap_deg(angle_deg):
    """Wrap an angle to [-180, 180) deg."""
    return (angle_deg + 180.0) % 360.0 - 180.0
