"""The baseline's linear design at the nominal point: stable closed loop, margins, step shape."""
import math

import numpy as np
import pytest
from scipy.signal import StateSpace, lsim

from acrc_jsb.control import design as D
from acrc_jsb.control.baseline import BaselineGains


def test_nominal_closed_loop_is_stable(design):
    A, _ = D.closed_loop(design.airframe, BaselineGains())
    assert np.max(np.linalg.eigvals(A).real) < -0.01


def test_margins_meet_classical_targets(design):
    m = D.loop_margins(design.airframe, BaselineGains())
    for loop in ("thr_norm", "de_norm", "da_norm"):
        assert m[loop]["phase_margin_deg"] >= 45, (loop, m[loop])
        assert m[loop]["delay_margin_s"] >= 0.05, (loop, m[loop])
    assert m["dr_norm"]["gain_margin_db"] >= 6


def test_linear_altitude_step_overshoot_within_20_percent(design):
    A, B = D.closed_loop(design.airframe, BaselineGains())
    t = np.arange(0, 80, 0.02)
    u = np.zeros((len(t), 3))
    u[:, 0] = 20.0
    _, y, _ = lsim(StateSpace(A, B, np.eye(len(A)), np.zeros((len(A), 3))), u, t)
    h = y[:, D.IDX["h_m"]] / 20.0
    assert h.max() < 1.2 and abs(h[-1] - 1) < 0.02


def test_integrators_can_be_switched_off(design):
    g = BaselineGains(altitude_integrator=False, speed_integrator=False)
    A, _ = D.closed_loop(design.airframe, g)
    assert np.max(np.linalg.eigvals(A).real) < 1e-9
    assert not np.any(A[D.IDX["int_h_m_s"]]) and not np.any(A[D.IDX["int_v_m"]])


def test_gain_override_rejects_unknown_names():
    from acrc_jsb.errors import ScenarioError

    with pytest.raises(ScenarioError, match=r"k_thetaa.*did you mean 'k_theta'"):
        BaselineGains().with_overrides({"k_thetaa": 1.0}, "case.toml", "controllers.baseline.gains.")


# The margins at the design point as the hand-written frequency sweep and eigenvalue search gave them
# before python-control computed them (acrc-jsb design --no-check at commit 98b7430): phase margin
# [deg], crossover [rad/s], delay margin [s], upper and lower gain margins [dB] (inf: none within x100).
HAND_WRITTEN_MARGINS = {
    "thr_norm": (47.51956594912676, 0.6381679338512469, 1.2996154161581048, 23.13971376214909, float("inf")),
    "de_norm": (58.11998993863915, 10.798027971616339, 0.09394170753415716, float("inf"), 39.45478970187747),
    "da_norm": (51.45133325829394, 9.275182012925281, 0.09681698630244717, float("inf"), float("inf")),
}


def test_python_control_margins_agree_with_the_hand_written_ones(design):
    m = D.loop_margins(design.airframe, BaselineGains())
    for loop, (pm_deg, wc_radps, delay_s, gm_db, lower_db) in HAND_WRITTEN_MARGINS.items():
        got = m[loop]
        assert got["phase_margin_deg"] == pytest.approx(pm_deg, abs=0.5), loop
        assert got["delay_margin_s"] == pytest.approx(delay_s, abs=0.002), loop
        assert got["crossover_radps"] == pytest.approx(wc_radps, rel=0.01), loop   # the old sweep's grid: 0.5 %
        assert got["gain_margin_db"] == pytest.approx(gm_db, abs=0.1), loop
        assert got["lower_gain_margin_db"] == pytest.approx(lower_db, abs=0.1), loop
    rudder = m["dr_norm"]              # no crossover: the yaw damper's loop gain is below 1 everywhere
    assert math.isinf(rudder["phase_margin_deg"]) and math.isnan(rudder["crossover_radps"])
    assert math.isinf(rudder["delay_margin_s"]) and math.isinf(rudder["gain_margin_db"])
