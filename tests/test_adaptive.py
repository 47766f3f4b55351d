"""The adaptive laws: convergence on a scalar plant, the network's gradient, b+ b on the real b,
and the retrofit flown on the paper's cases."""
import numpy as np
import pytest

from acrc_jsb.control import reference_model
from acrc_jsb.control.element import make
from acrc_jsb.outputs import metrics
from acrc_jsb.studies import runner, scenario


def fly_scalar_plant(sign, duration_s, a=-1.0, b=2.0, d=0.7, dt=0.001):
    """x_dot = a x + b (u + d), d unknown; model x_L_dot = a x_L; e = x - x_L; s = e / b (the matched
    part for a scalar plant); law Theta_dot = sign gamma phi s with u_ad = -Theta^T phi."""
    approx = make("acrc", {"intervals": [[-1.0, 1.0], [-1.0, 1.0]], "order": 3, "gamma": [20.0, 20.0]})
    x = xl = 0.0
    for _ in range(int(duration_s / dt)):
        u_ad = approx.evaluate(np.array([0.0, 0.0]))[0]
        approx.update(np.array([sign * (x - xl) / b, 0.0]), dt, np.array([1.0, 0.0]))
        x += dt * (a * x + b * (u_ad + d))
        xl += dt * (a * xl)
    return approx, x - xl


def test_chebyshev_law_learns_a_constant_uncertainty_on_a_scalar_plant():
    approx, e = fly_scalar_plant(+1.0, 20.0)
    assert -approx.evaluate(np.array([0.0, 0.0]))[0] == pytest.approx(0.7, rel=1e-3)
    assert abs(e) < 1e-3


def test_the_papers_sign_diverges_on_the_same_plant():
    _, e = fly_scalar_plant(-1.0, 5.0)          # Theta_dot = -gamma phi e, as the paper writes it
    assert abs(e) > 10.0


def test_network_weight_law_uses_the_true_gradient():
    net = make("nn", {"hidden": 4, "v_init_std": 0.5, "seed": 3})
    net.W[:] = np.random.default_rng(0).normal(size=net.W.shape)
    x = np.array([30.0, 0.2])
    s = np.array([0.3, -0.2])

    def objective():
        return float(net.forward(x) @ s)

    # the V update (without e-modification) is Gamma_V times the gradient of s^T W^T sigma_bar wrt V
    objective()
    analytic = np.outer(net.xbar, (net.W[1:] @ s) * net.dsig)
    num = np.zeros_like(net.V)
    h = 1e-6
    for i in range(net.V.shape[0]):
        for j in range(net.V.shape[1]):
            net.V[i, j] += h
            up = objective()
            net.V[i, j] -= 2 * h
            dn = objective()
            net.V[i, j] += h
            num[i, j] = (up - dn) / (2 * h)
    assert np.allclose(analytic, num, rtol=1e-5, atol=1e-8)
    # and the law applies exactly that (kappa = 0, gains 1, no linearisation term at z = 0 is not
    # assumed: the W step subtracts sigma_bar' V^T x_bar as the Calise form does)
    r = net.record[0]
    r.kappa, r.gamma_v, r.gamma_w = 0.0, 1.0, 0.0
    objective()
    V0 = net.V.copy()
    net.update(s, 1.0, np.ones(2))
    assert np.allclose(net.V - V0, analytic, rtol=1e-9)


def test_pseudo_inverse_of_the_real_b(design):
    model = reference_model.build(design.airframe, 0.01)
    b = model.b
    assert np.allclose(model.b_pinv @ b, np.eye(2), atol=1e-9)      # b has full column rank
    L = model.matched_gain()
    assert np.allclose(L @ b, np.eye(2), atol=1e-9)                  # the matched projection keeps b
    n = len(model.states)
    assert np.max(np.linalg.eigvals(model.A - model.k_obs * np.eye(n)).real) < 0   # Assumption 2


def test_unknown_acrc_key_is_rejected():
    from acrc_jsb.errors import ScenarioError

    with pytest.raises(ScenarioError, match=r"controllers.acrc.gama = 3: unknown key; did you mean 'gamma'"):
        make("acrc", {"gama": 3}, source="case.toml")


@pytest.mark.slow
@pytest.mark.parametrize("case", ["case1", "case2"])
def test_retrofit_beats_the_baseline_and_stays_bounded(case, design):
    sc = scenario.load(case)
    res = {c: runner.fly(sc, c, dp=design) for c in ("baseline", "acrc", "nn")}
    m = {c: metrics.summarize(r.timeseries) for c, r in res.items()}
    assert all(r.status == "ok" for r in res.values())
    assert m["acrc"]["altitude_error_rms_m"] < m["baseline"]["altitude_error_rms_m"]
    assert m["acrc"]["altitude_error_final_abs_m"] < 1.0
    norm = res["acrc"].timeseries.adaptive_param_norm.to_numpy()
    assert np.all(np.isfinite(norm)) and norm[-1] < 1.0
    last = norm[len(norm) // 2:]
    assert last.max() - last.min() < 0.05 * max(last.max(), 1e-6) + 1e-3   # settled in the second half


@pytest.mark.slow
@pytest.mark.parametrize("case", ["case1", "case2"])
def test_the_papers_two_channels_fly(case):
    """Elevator and throttle both adapting (the paper's Fig. 12): altitude-error RMS within 5 % of the
    elevator-only retrofit's, airspeed deviation no larger than the baseline's."""
    import dataclasses

    sc = scenario.load(case)
    dp = runner.design_point(sc)
    base = metrics.summarize(runner.fly(sc, "baseline", dp=dp).timeseries)
    for c in ("acrc", "nn"):
        one = metrics.summarize(runner.fly(sc, c, dp=dp).timeseries)
        st = {k: dict(v) for k, v in sc.settings.items()}
        st[c]["channels"] = ["elevator", "throttle"]
        r = runner.fly(dataclasses.replace(sc, settings=st), c, dp=dp)
        two = metrics.summarize(r.timeseries)
        assert r.status == "ok"
        assert two["altitude_error_rms_m"] <= 1.05 * one["altitude_error_rms_m"], (c, two, one)
        assert two["airspeed_max_dev_kmh"] <= base["airspeed_max_dev_kmh"], (c, two, base)
        assert abs(r.timeseries.u_ad_throttle_norm).max() > 1e-4            # the throttle channel did act
