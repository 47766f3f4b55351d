"""The Chebyshev basis (Eqs. 6-11) and the discrete filter: pure numpy, no JSBSim."""
import numpy as np
import pytest
from numpy.polynomial import chebyshev as C

from acrc_jsb.control.chebyshev import SeparableBasis, chebyshev_t, from_unit_interval, nodes, to_unit_interval
from acrc_jsb.control.filters import FirstOrderLag, zoh


@pytest.mark.parametrize("t", np.linspace(-1, 1, 17))
def test_recurrence_matches_numpy_and_the_cosine_form(t):
    T = chebyshev_t(t, 10)
    for n in range(11):
        assert T[n] == pytest.approx(C.chebval(t, [0] * n + [1]), abs=1e-12)
        assert T[n] == pytest.approx(np.cos(n * np.arccos(t)), abs=1e-12)


@pytest.mark.parametrize("n", range(1, 11))
def test_nodes_are_the_zeros_of_the_next_polynomial(n):
    tk = nodes(n)
    assert len(tk) == n + 1
    assert np.allclose([chebyshev_t(t, n + 1)[n + 1] for t in tk], 0.0, atol=1e-12)
    assert np.all(np.diff(tk) > 0)                       # ascending with k, inside (-1, 1)


def test_interval_mapping_round_trip_and_clamping():
    a, b = 20.0, 45.0
    x = np.array([20.0, 32.5, 45.0])
    assert np.allclose(to_unit_interval(x, a, b), [-1, 0, 1])
    assert np.allclose(from_unit_interval(to_unit_interval(x, a, b), a, b), x)
    assert to_unit_interval(100.0, a, b) == 1.0 and to_unit_interval(-5.0, a, b) == -1.0
    assert np.allclose(from_unit_interval(nodes(4), a, b), (b - a) / 2 * nodes(4) + (a + b) / 2)   # Eq. 11


def test_separable_basis_layout():
    basis = SeparableBasis([(20.0, 45.0), (-0.6, 0.6)], 5)
    phi = basis(np.array([32.5, 0.3]))
    assert basis.size == 11 and phi[0] == 1.0
    assert np.allclose(phi[1:6], chebyshev_t(0.0, 5)[1:])
    assert np.allclose(phi[6:11], chebyshev_t(0.5, 5)[1:])
    assert np.all(np.abs(basis(np.array([1e3, -1e3]))) <= 1.0)   # clamped inputs keep |T| <= 1


def test_discrete_filter_matches_the_analytic_step_response_at_every_sample():
    lam, dt = 10.0, 0.01
    f = FirstOrderLag(lam, dt, 1)
    y = np.array([f.step(np.array([1.0]))[0] for _ in range(200)])
    t = dt * np.arange(1, 201)
    assert np.allclose(y, 1 - np.exp(-lam * t), atol=1e-12)


def test_zoh_of_an_integrator_and_a_lag():
    A = np.array([[0.0, 1.0], [0.0, -2.0]])
    B = np.array([[0.0], [2.0]])
    Ad, Bd = zoh(A, B, 0.1)
    e = np.exp(-0.2)
    assert np.allclose(Ad, [[1, (1 - e) / 2], [0, e]])
    assert np.allclose(Bd[:, 0], [0.1 - (1 - e) / 2, 1 - e])
