"""Derivatives assembled from a mapped interval function equal CasADi's own of the whole NLP."""

import casadi as ca
import numpy as np

from racebench.mintime.config import parse_options
from racebench.mintime.nlp import Transcription
from racebench.mintime.sparse_map import build_mapped_nlp
from tests.mintime.helpers import circle


def _reference(mapped):
    w = mapped.w
    f, g = mapped.f_and_g
    lam_f, lam_g = ca.MX.sym("lf"), ca.MX.sym("lg", g.size1())
    jac = ca.Function("j", [w], [ca.jacobian(g, w)])
    grad = ca.Function("gr", [w], [ca.gradient(f, w)])
    hess = ca.Function("h", [w, lam_f, lam_g], [ca.triu(ca.hessian(lam_f * f + ca.dot(lam_g, g), w)[0])])
    return grad, jac, hess


def _compare(mapped, w0, lam_g):
    grad, jac, hess = _reference(mapped)
    _f, gr = mapped.grad_f(w0, [])
    _g, jg = mapped.jac_g(w0, [])
    hl = mapped.hess_lag(w0, [], 0.7, lam_g)
    assert np.allclose(np.asarray(gr).ravel(), np.asarray(grad(w0)).ravel(), rtol=1e-10, atol=1e-12)
    assert np.allclose(ca.DM(jg).full(), jac(w0).full(), rtol=1e-10, atol=1e-12)
    assert np.allclose(ca.DM(hl).full(), hess(w0, 0.7, lam_g).full(), rtol=1e-9, atol=1e-10)


def test_toy_chain_with_shared_and_periodic_variables():
    # interval k sees w[k], w[k+1] (periodic) and w[k-1]: shared entries must be summed
    z, p = ca.SX.sym("z", 3), ca.SX.sym("p", 1)
    local = ca.Function("l", [z, p], [ca.vertcat(ca.sin(z[0] * z[1]) + p, z[1] ** 3 - z[2]), z[0] ** 2 * z[2] + p * z[1]])
    n = 6
    k = np.arange(n)
    idx = np.stack([k, (k + 1) % n, (k - 1) % n], axis=1)
    mapped = build_mapped_nlp(local, idx, np.linspace(0.1, 0.6, n)[None, :], n,
                              (np.array([0, 1]), np.array([2, 4])))
    rng = np.random.default_rng(1)
    _compare(mapped, rng.normal(size=n), rng.normal(size=2 * n + 2))


def test_mintime_transcription_derivatives(tum_racecar):
    track = circle(40.0, 5.0, 8.0)
    cfg = parse_options({"step_m": "8"}, tum_racecar)
    tr = Transcription(track, tum_racecar, cfg)
    from racebench.mintime.sparse_map import build_mapped_nlp as build
    params = np.vstack([tr.grid.kappa_colloc().T, track.kappa_radpm[None, :]])
    mapped = build(tr._local_function(), tr.local_index(), params, tr.n_vars)
    rng = np.random.default_rng(2)
    w0 = np.clip(np.where(np.isfinite(tr.lbx), tr.lbx, -1) + 0.5, tr.lbx, tr.ubx) + 0.01 * rng.normal(size=tr.n_vars)
    w0 = np.clip(w0, -2, 2)
    w0[0::tr.BLOCK] = 0.6  # a positive speed everywhere
    _compare(mapped, w0, rng.normal(size=len(tr.lbg)))
    assert tr.n_vars == tr.grid.n * tr.BLOCK
