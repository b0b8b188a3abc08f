"""Legendre collocation coefficients reproduce polynomials exactly."""

import numpy as np
import pytest

from racebench.mintime.collocation import legendre


def test_quadrature_is_exact_to_degree_5():
    col = legendre(3)
    assert col.B[0] == pytest.approx(0.0, abs=1e-12)  # Gauss points: the left end carries no weight
    for p in range(6):
        assert np.dot(col.B[1:], col.tau[1:] ** p) == pytest.approx(1.0 / (p + 1), rel=1e-12)


def test_continuity_and_derivative_of_cubics():
    col = legendre(3)
    rng = np.random.default_rng(0)
    c = rng.normal(size=4)
    poly = np.polynomial.Polynomial(c)
    vals = poly(col.tau)
    assert np.dot(col.D, vals) == pytest.approx(poly(1.0), rel=1e-12)
    deriv = poly.deriv()(col.tau)
    assert np.allclose(vals @ col.C, deriv, atol=1e-10)


def test_basis_interpolates_at_the_nodes():
    col = legendre(3)
    assert np.allclose(col.basis(col.tau), np.eye(4), atol=1e-12)
    assert np.allclose(col.basis(np.linspace(0, 1, 7)).sum(axis=1), 1.0)
