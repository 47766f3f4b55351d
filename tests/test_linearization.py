"""The finite-difference linearization with the propeller's rpm as a state (acrc_jsb.sim.linearization),
against JSBSim's own where JSBSim's is right, and against the propeller's physics where it is not."""
import numpy as np
import pytest

from acrc_jsb.sim import properties as P
from acrc_jsb.sim.jsbsim_adapter import Simulator
from acrc_jsb.sim.linearization import STATES


@pytest.fixture(scope="module")
def both():
    sim = Simulator()
    sim.trim(200.0, 120.0)
    Aj, Bj, nj, ij = sim.linearize_jsbsim()
    sim.trim(200.0, 120.0)
    A, B, n, i = sim.linearize()
    order = [nj.index(s if s != "Rpm" else "Rpm0") for s in n]
    return sim, A, B, Aj[np.ix_(order, order)], Bj[order]


def test_the_airframe_rows_agree_with_jsbsim_away_from_the_propeller(both):
    _, A, B, Aj, Bj = both
    s = STATES.index
    # aerodynamic and kinematic derivatives within each axis (across the axes the propeller's torque,
    # which JSBSim takes at its steady state, couples them)
    for rows, cols in ((("Alpha", "Q"), ("Alpha", "Q")), (("P", "R"), ("Beta", "P", "R"))):
        for row, col in ((r, c) for r in rows for c in cols):
            a, b = A[s(row), s(col)], Aj[s(row), s(col)]
            assert a == pytest.approx(b, rel=0.02, abs=2e-3), (row, col, a, b)
    assert A[s("Vt"), s("Theta")] == pytest.approx(-9.78, abs=0.01)          # -g
    # the surfaces' effects (elevator, aileron, rudder columns), actuators bypassed in both
    for row in ("Q", "P", "R"):
        for col in (1, 2, 3):
            assert B[s(row), col] == pytest.approx(Bj[s(row), col], rel=0.02, abs=1e-3), (row, col)


def test_the_propeller_is_a_state_with_its_physical_mode(both):
    _, A, B, Aj, Bj = both
    k = STATES.index("Rpm")
    # JSBSim's own rpm row is numerical noise: it drives the propeller to steady state after every
    # perturbation (+0.009 /s on this model); the torque balance's is about -1.2 /s (0.8 s)
    assert Aj[k, k] > 0
    assert -1.5 < A[k, k] < -0.9
    assert 5000 < B[k, 0] < 7000                       # rpm/s per unit throttle
    assert 0.001 < A[STATES.index("Vt"), k] < 0.0015   # m/s^2 per rpm: the thrust through the propeller
    assert abs(B[STATES.index("Vt"), 0]) < 0.05         # an electric motor's throttle acts only on the rpm
    assert A[k, STATES.index("Vt")] > 50                 # faster flight unloads the propeller


def test_the_rpm_survives_an_initial_condition_and_the_model_is_left_at_the_trim(both):
    sim = both[0]
    v, rpm = sim.get(P.AIRSPEED), sim.get(P.ENGINE_RPM)
    assert v == pytest.approx(120 / 3.6, abs=1e-6) and rpm == pytest.approx(5221.4, abs=1.0)
    sim.step()
    assert sim.get(P.ENGINE_RPM) == pytest.approx(rpm, abs=0.05)        # still in equilibrium
