"""The baseline's linear design at the nominal point: stable closed loop, margins, step shape."""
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
        BaselineGains().with_overrides({"k_thetaa": 1.0}, "case.toml: controllers.baseline.gains")
