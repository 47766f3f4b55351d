"""systems/split_surface_actuators.xml: every surface is 20/(s + 20), +-30 deg, +-60 deg/s.

Checked on a minimal rig aircraft with nothing but the system file (as JSBSim's own tests do) and
again on the UAV, where the same file drives the real surfaces.
"""
import math

import numpy as np
import pytest

from acrc_jsb.sim import properties as P
from acrc_jsb.sim.jsbsim_adapter import Simulator

from .conftest import RIG_DIR

DT = 0.01
SURFACES = {  # command property, position property, sign of the position for a positive command
    "elevator_left": (P.ELEVATOR_CMD, P.ELEVATOR_LEFT_POS, 1.0),
    "elevator_right": (P.ELEVATOR_CMD, P.ELEVATOR_RIGHT_POS, 1.0),
    "aileron_left": (P.AILERON_CMD, P.AILERON_LEFT_POS, 1.0),
    "aileron_right": (P.AILERON_CMD, P.AILERON_RIGHT_POS, -1.0),
    "rudder": (P.RUDDER_CMD, P.RUDDER_POS, 1.0),
}


def rig():
    sim = Simulator("actuator_rig", RIG_DIR, DT)
    sim.set_initial_condition(1000.0, 100.0)
    sim.run_ic()
    return sim


def uav():
    sim = Simulator("bwb_uav", None, DT)
    sim.trim(200.0, 120.0)
    sim.move_trim_to_commands()
    for prop in (P.ELEVATOR_CMD, P.AILERON_CMD, P.RUDDER_CMD):
        sim.set(prop, 0.0)
    for _ in range(100):    # let every surface settle at zero before the test command
        sim.step()
    return sim


def response(sim, cmd, pos, command_norm, n):
    sim.set(cmd, command_norm)
    out = []
    for _ in range(n):
        sim.step()
        out.append(math.degrees(sim.get(pos)))
    return np.array(out)


@pytest.mark.parametrize("make", [rig, uav], ids=["rig", "uav"])
@pytest.mark.parametrize("surface", list(SURFACES))
def test_small_step_is_first_order_lag_of_20(make, surface):
    cmd, pos, sign = SURFACES[surface]
    sim = make()
    y0 = math.degrees(sim.get(pos))
    y = response(sim, cmd, pos, 1.0 / 30.0, 60)      # 1 deg: far from the rate limit (20 deg/s < 60)
    target = sign * 1.0
    err = target - (y - y0)
    # discrete pole of the Tustin lag: error ratio per step is (2 - a dt)/(2 + a dt) ~ exp(-a dt)
    ratio = err[5:40] / err[4:39]
    assert np.allclose(ratio, math.exp(-20 * DT), rtol=2e-3)
    # time constant: 63.2 % reached at 0.05 s, within one step
    t = (np.arange(len(y)) + 1) * DT
    t63 = t[np.argmax(np.abs(y - y0) >= 0.632)]
    assert abs(t63 - 0.05) <= DT + 1e-9
    assert abs((y[-1] - y0) - target) < 1e-3


@pytest.mark.parametrize("make", [rig, uav], ids=["rig", "uav"])
@pytest.mark.parametrize("surface", list(SURFACES))
def test_large_step_rate_and_position_limits(make, surface):
    cmd, pos, sign = SURFACES[surface]
    sim = make()
    y = response(sim, cmd, pos, 2.0, 150)             # asks for 60 deg: beyond the stop
    rate = np.abs(np.diff(y)) / DT
    assert rate.max() == pytest.approx(60.0, rel=1e-6)
    assert np.all(rate <= 60.0 + 1e-6)
    assert np.max(np.abs(y)) == pytest.approx(30.0, abs=1e-9)
    assert y[-1] == pytest.approx(sign * 30.0, abs=1e-9)
    # and back: the clipped command does not leave the lag state wound up beyond the stop
    y_back = response(sim, cmd, pos, 0.0, 10)
    assert abs(y_back[0]) < 30.0


def test_throttle_lag_and_limits():
    sim = rig()
    y = []
    sim.set(P.THROTTLE_CMD, 0.5)
    for _ in range(100):
        sim.step()
        y.append(sim.get(P.THROTTLE_POS))
    err = 0.5 - np.array(y)
    assert np.allclose(err[5:50] / err[4:49], math.exp(-10 * DT), rtol=2e-3)
    sim.set(P.THROTTLE_CMD, 3.0)
    for _ in range(300):
        sim.step()
    assert sim.get(P.THROTTLE_POS) == pytest.approx(1.0, abs=1e-9)
    sim.set(P.THROTTLE_CMD, -2.0)
    for _ in range(300):
        sim.step()
    assert sim.get(P.THROTTLE_POS) == pytest.approx(0.0, abs=1e-9)


def test_time_step_set_before_loading_keeps_the_rate_limit_at_other_rates():
    sim = Simulator("actuator_rig", RIG_DIR, 0.005)
    sim.set_initial_condition(1000.0, 100.0)
    sim.run_ic()
    sim.set(P.ELEVATOR_CMD, 2.0)
    y = []
    for _ in range(200):
        sim.step()
        y.append(math.degrees(sim.get(P.ELEVATOR_LEFT_POS)))
    assert np.max(np.diff(y)) / 0.005 == pytest.approx(60.0, rel=1e-6)
