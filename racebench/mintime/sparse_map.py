"""NLP derivatives assembled from one small function mapped over the intervals.

A transcribed optimal-control problem is a sum of identical pieces: interval k sees only a few
local variables z_k = w[idx[k]] and contributes constraint rows g_k(z_k, p_k) and an objective
term f_k(z_k, p_k). Differentiating the small SX function once and mapping its Jacobian and
Hessian over the N intervals builds in a fraction of a second what CasADi's whole-NLP SX
differentiation builds in tens of seconds, and evaluates as fast.

The functions follow CasADi's nlpsol conventions so they can be given as the ``grad_f``,
``jac_g`` and ``hess_lag`` options: (x, p) → (f, ∇f); (x, p) → (g, ∂g/∂x);
(x, p, λ_f, λ_g) → upper triangle of ∇²(λ_f f + λ_gᵀ g). CasADi's fatrop interface calls its
oracles with other outputs, so ``full_hessian=True`` adds them: (x, p) → ∇f alone and
(x, p, λ_f, λ_g) → (∇ₓL, the whole symmetric ∇²L), L = λ_f f + λ_gᵀ g.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np
import scipy.sparse as sps

from racebench.mintime.codegen import CompiledFunctions, compile_functions


@dataclass
class MappedNlp:
    """The NLP's functions; ``g`` is vec(G) (interval rows, interval by interval) then linear rows."""

    f_and_g: tuple  # (f MX, g MX) in terms of ``w``
    w: ca.MX
    grad_f: ca.Function
    jac_g: ca.Function
    hess_lag: ca.Function
    compiled: CompiledFunctions | None = None
    """The compiled local functions (None: CasADi's virtual machine evaluates them)."""
    grad_f_only: ca.Function | None = None
    """(x, p) → ∇f (``full_hessian``: the gradient oracle fatrop calls)."""
    hess_lag_full: ca.Function | None = None
    """(x, p, λ_f, λ_g) → (∇ₓL, symmetric ∇²L) (``full_hessian``: fatrop's Hessian oracle)."""


def _sparse_dm(rows, cols, vals, shape) -> ca.DM:
    m = sps.csc_matrix((vals, (rows, cols)), shape=shape)
    m.sort_indices()
    sp = ca.Sparsity(shape[0], shape[1], m.indptr.tolist(), m.indices.tolist())
    return ca.DM(sp, m.data.tolist())


def build_mapped_nlp(local: ca.Function, idx: np.ndarray, params: np.ndarray, n_vars: int,
                     linear_rows: tuple | None = None,
                     compile: bool = False, full_hessian: bool = False) -> MappedNlp:
    """Assemble the NLP of ``local(z, p) -> (g_k, f_k)`` over intervals k.

    ``idx``: (N, nz) global indices of z_k (distinct within a row); ``params``: (np, N);
    ``linear_rows``: optional (row_of_entry, col_of_entry[, value_of_entry]) of extra linear rows
    g = A w after the interval rows (rows numbered 0..; values 1 where not given, distinct
    (row, col) pairs); ``full_hessian``: also the fatrop signatures (module docstring);
    ``compile``: the local functions
    generated to C and compiled (:mod:`racebench.mintime.codegen`; the virtual machine when no
    compiler runs), the mapping and scattering around them stay CasADi's.
    """
    n, nz = idx.shape
    z = ca.SX.sym("z", nz)
    p = ca.SX.sym("p", local.size1_in(1))
    g_loc, f_loc = local(z, p)
    ng = g_loc.size1()
    lam = ca.SX.sym("lam", ng)
    sigma = ca.SX.sym("sigma")

    jac = ca.jacobian(g_loc, z)
    j_rows, j_cols = jac.sparsity().get_triplet()
    grad = ca.gradient(f_loc, z)
    hess = ca.hessian(sigma * f_loc + ca.dot(lam, g_loc), z)[0]
    h_rows, h_cols = (np.asarray(a) for a in hess.sparsity().get_triplet())
    h_nz = ca.vertcat(*hess.nonzeros()) if hess.nnz() else ca.SX(0, 1)
    cse = {"cse": True}
    g_fn = ca.Function("g_local", [z, p], [g_loc], cse)
    f_fn = ca.Function("f_local", [z, p], [f_loc], cse)
    jac_fn = ca.Function("jac_local", [z, p], [g_loc, ca.vertcat(*jac.nonzeros())], cse)
    grad_fn = ca.Function("grad_local", [z, p], [grad], cse)
    hess_fn = ca.Function("hess_local", [z, p, sigma, lam], [h_nz], cse)
    local_fns = [g_fn, f_fn, jac_fn, grad_fn, hess_fn]
    names = ["g_local", "f_local", "jac_local", "grad_local", "hess_local"]
    if full_hessian:  # fatrop: the whole Hessian and the gradient of the Lagrangian
        hess_full = ca.hessian(sigma * f_loc + ca.dot(lam, g_loc), z)
        hf_rows, hf_cols = (np.asarray(a) for a in hess_full[0].sparsity().get_triplet())
        hf_nz = ca.vertcat(*hess_full[0].nonzeros()) if hess_full[0].nnz() else ca.SX(0, 1)
        local_fns.append(ca.Function("hess_full_local", [z, p, sigma, lam], [hf_nz, hess_full[1]], cse))
        names.append("hess_full_local")
    compiled = compile_functions(local_fns, ("g_local", "f_local")) if compile else None
    if compiled is not None:
        local_fns = [compiled.functions[k] for k in names]
    g_fn, f_fn, jac_fn, grad_fn, hess_fn = local_fns[:5]

    w = ca.MX.sym("w", n_vars)
    Z = _gather(w, idx)
    P = ca.DM(params)
    G = g_fn.map(n)(Z, P)
    F = f_fn.map(n)(Z, P)
    g = ca.vec(G)
    n_lin = 0
    lin_cols = np.zeros(0, int)
    lin_rows = lin_vals = np.zeros(0)
    if linear_rows is not None and len(linear_rows[0]):
        lin_rows, lin_cols = (np.asarray(a, int) for a in linear_rows[:2])
        lin_vals = np.asarray(linear_rows[2], float) if len(linear_rows) > 2 else np.ones(len(lin_rows))
        n_lin = int(lin_rows.max()) + 1
        A_lin = _sparse_dm(lin_rows, lin_cols, lin_vals, (n_lin, n_vars))
        g = ca.vertcat(g, ca.mtimes(A_lin, w))
    f = ca.sum2(F)
    ng_total = ng * n + n_lin

    # gradient of f: scatter-add the local gradients
    GJ, JNZ = jac_fn.map(n)(Z, P)
    GR = grad_fn.map(n)(Z, P)
    A_grad = _sparse_dm(idx.ravel(), np.arange(n * nz), np.ones(n * nz), (n_vars, n * nz))
    grad_f = ca.Function("nlp_grad_f", [w, ca.MX.sym("p", 0)], [f, ca.mtimes(A_grad, ca.vec(GR))],
                         ["x", "p"], ["f", "grad_f_x"])

    # Jacobian of g: every entry belongs to exactly one interval row block
    j_rows, j_cols = np.asarray(j_rows), np.asarray(j_cols)
    nnz_j = len(j_rows)
    k = np.repeat(np.arange(n), nnz_j)
    rows = (k * ng + np.tile(j_rows, n))
    cols = idx[k, np.tile(j_cols, n)]
    vals_src = np.arange(n * nnz_j)
    if n_lin:
        rows = np.concatenate([rows, ng * n + lin_rows])
        cols = np.concatenate([cols, lin_cols])
        vals_src = np.concatenate([vals_src, n * nnz_j + np.arange(len(lin_rows))])
    order = np.lexsort((rows, cols))
    sp_j = _sparsity(rows[order], cols[order], (ng_total, n_vars))
    jnz = ca.vec(JNZ)
    if n_lin:
        jnz = ca.vertcat(jnz, ca.DM(lin_vals))
    g_j = ca.vec(GJ)
    if n_lin:
        g_j = ca.vertcat(g_j, ca.mtimes(A_lin, w))
    jac_g = ca.Function("nlp_jac_g", [w, ca.MX.sym("p", 0)],
                        [g_j, ca.MX(sp_j, jnz[vals_src[order].tolist()])], ["x", "p"], ["g", "jac_g_x"])

    # Hessian of the Lagrangian: keep local entries that land in the global upper triangle
    kk = np.repeat(np.arange(n), len(h_rows))
    gi = idx[kk, np.tile(h_rows, n)]
    gj = idx[kk, np.tile(h_cols, n)]
    src = np.arange(n * len(h_rows))
    sel = gi <= gj
    gi, gj, src = gi[sel], gj[sel], src[sel]
    pairs = np.stack([gj, gi], axis=1)
    uniq, inverse = np.unique(pairs, axis=0, return_inverse=True)  # sorted by column, then row
    inverse = inverse.ravel()
    A_h = _sparse_dm(inverse, src, np.ones(len(src)), (len(uniq), n * len(h_rows)))
    sp_h = _sparsity(uniq[:, 1], uniq[:, 0], (n_vars, n_vars))
    lam_f = ca.MX.sym("lam_f")
    lam_g = ca.MX.sym("lam_g", ng_total)
    LAM = ca.reshape(lam_g[:ng * n], ng, n)
    HNZ = hess_fn.map(n)(Z, P, lam_f, LAM)
    hnz = ca.mtimes(A_h, ca.vec(HNZ))
    hess_lag = ca.Function("nlp_hess_l", [w, ca.MX.sym("p", 0), lam_f, lam_g], [ca.MX(sp_h, hnz)],
                           ["x", "p", "lam_f", "lam_g"], ["triu_hess_gamma_x_x"])
    out = MappedNlp(f_and_g=(f, g), w=w, grad_f=grad_f, jac_g=jac_g, hess_lag=hess_lag, compiled=compiled)
    if full_hessian:
        out.grad_f_only = ca.Function("nlp_grad_f", [w, ca.MX.sym("p", 0)], [ca.mtimes(A_grad, ca.vec(GR))],
                                      ["x", "p"], ["grad_f_x"])
        HF, GL = local_fns[5].map(n)(Z, P, lam_f, LAM)
        grad_l = ca.mtimes(A_grad, ca.vec(GL))
        if n_lin:
            grad_l = grad_l + ca.mtimes(A_lin.T, lam_g[ng * n:])
        fi = idx[np.repeat(np.arange(n), len(hf_rows)), np.tile(hf_rows, n)]
        fj = idx[np.repeat(np.arange(n), len(hf_cols)), np.tile(hf_cols, n)]
        uniq_f, inv_f = np.unique(np.stack([fj, fi], axis=1), axis=0, return_inverse=True)
        A_hf = _sparse_dm(inv_f.ravel(), np.arange(len(fi)), np.ones(len(fi)), (len(uniq_f), len(fi)))
        sp_hf = _sparsity(uniq_f[:, 1], uniq_f[:, 0], (n_vars, n_vars))
        out.hess_lag_full = ca.Function("nlp_hess_l", [w, ca.MX.sym("p", 0), lam_f, lam_g],
                                        [grad_l, ca.MX(sp_hf, ca.mtimes(A_hf, ca.vec(HF)))],
                                        ["x", "p", "lam_f", "lam_g"], ["grad_gamma_x", "hess_gamma_x_x"])
    return out


def _gather(w: ca.MX, idx: np.ndarray) -> ca.MX:
    """Z[:, k] = w[idx[k]] as an (nz, N) MX."""
    n, nz = idx.shape
    return ca.reshape(w[idx.ravel().tolist()], nz, n)


def _sparsity(rows, cols, shape) -> ca.Sparsity:
    """CCS sparsity of entries already sorted by column, then row (no duplicates)."""
    colind = np.zeros(shape[1] + 1, int)
    np.add.at(colind, np.asarray(cols) + 1, 1)
    colind = np.cumsum(colind)
    return ca.Sparsity(shape[0], shape[1], colind.tolist(), np.asarray(rows).tolist())
