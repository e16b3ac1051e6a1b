"""Steady flow by a coupled (direct) solve of momentum and Rhie–Chow continuity together.

The same discrete equations as the segregated SIMPLEC/PISO path (whose fixed
point they are), written as one sparse system in ``(U_x, U_y, U_z, p)``::

    A U_c + alpha V G_c p = b_c                                  (c = x, y, z)
    sum_f m_f(U, p) = 0,  m_f = rho alpha_f [S_f . (U + D G p)_f - D_f grad(p)_f . S_f]

with ``D = alpha V / a_P`` and ``grad(p)_f`` the compact face gradient with its
non-orthogonal correction. Explicit parts of ``b`` (deferred corrections, lagged
symmetry values) and the convecting fluxes are updated by Picard iteration;
at Re << 1 on an orthogonal mesh it converges in two or three solves, where
SIMPLE-type iterations need O(N^2) sweeps for N cells across a slot.
A sparse LU of 4 n unknowns: meant for meshes up to some 10^5 cells.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

__all__ = ["solve_coupled"]


def _operators(s, diag):
    m = s.mesh
    n, ni, nf = m.n_cells, m.n_internal_faces, m.n_faces
    nb = nf - ni
    rho = s.rho
    w = m.weight
    own, nei, ob = s.own_i, s.nei, s.own_b
    fi = np.arange(ni)
    Wi = sp.csr_matrix((np.concatenate([w, 1.0 - w]), (np.concatenate([fi, fi]), np.concatenate([own, nei]))),
                       shape=(ni, n))
    Dn = sp.csr_matrix((np.concatenate([-np.ones(ni), np.ones(ni)]), (np.concatenate([fi, fi]),
                        np.concatenate([own, nei]))), shape=(ni, n))  # p_N - p_P
    Div = sp.csr_matrix((np.concatenate([np.ones(ni), -np.ones(ni)]), (np.concatenate([own, nei]),
                         np.concatenate([fi, fi]))), shape=(n, ni))
    bi = np.arange(nb)
    Divb = sp.csr_matrix((np.ones(nb), (ob, bi)), shape=(n, nb))
    E = sp.csr_matrix((np.ones(nb), (bi, ob)), shape=(nb, n))
    # pressure gradient: grad = Gc p + Gb p_b, p_b = p_P (zero gradient) or fixed
    zg = ~s.is_p
    Ez = sp.csr_matrix((np.ones(int(zg.sum())), (bi[zg], ob[zg])), shape=(nb, n))
    Gfull = (s.grad_p.cells + s.grad_p.boundary @ Ez).tocsr()
    pfix = np.where(s.is_p, s.bc.pressure, 0.0)
    g0 = (s.grad_p.boundary @ pfix).reshape(n, 3)
    G = [Gfull[k::3] for k in range(3)]
    a_int, a_b = s._alpha_faces()
    D = s.alpha * m.cell_volume / diag
    Df = Wi @ D
    S = m.face_area[:ni]
    Sb = m.face_area[ni:]
    k = s.k_int
    rf = rho * a_int
    Fu = [sp.diags(rf * S[:, c]) @ Wi for c in range(3)]
    Fp = sp.diags(-rf * Df * s.coef_int) @ Dn
    f0 = np.zeros(ni)
    for c in range(3):
        Fp = Fp + sp.diags(rf * S[:, c]) @ Wi @ sp.diags(D) @ G[c] - sp.diags(rf * Df * k[:, c]) @ Wi @ G[c]
        f0 += rf * (S[:, c] * (Wi @ (D * g0[:, c])) - Df * k[:, c] * (Wi @ g0[:, c]))
    pm = s.is_p.astype(float)
    rb = rho * a_b * pm
    Db = D[ob]
    Fub = [sp.diags(rb * Sb[:, c]) @ E for c in range(3)]
    Fpb = sp.diags(rb * Db * s.coef_b) @ E
    f0b = -rb * Db * s.coef_b * pfix
    for c in range(3):
        Fpb = Fpb + sp.diags(rb * Sb[:, c] * Db) @ E @ G[c]
        f0b += rb * Sb[:, c] * Db * g0[ob, c]
    vel = s.is_vel
    f0b = f0b + np.where(vel, rho * a_b * np.einsum("ij,ij->i", s.bc.velocity, Sb), 0.0)
    return dict(G=G, g0=g0, Fu=Fu, Fp=Fp.tocsr(), f0=f0, Fub=Fub, Fpb=Fpb.tocsr(), f0b=f0b, Div=Div, Divb=Divb)


def solve_coupled(s, *, max_iterations: int = 20, tol: float = 1e-10):
    """Picard iterations of the coupled system on solver ``s`` (a :class:`FluidSolver`); returns (iterations, change)."""
    m = s.mesh
    n, ni = m.n_cells, m.n_internal_faces
    V = m.cell_volume
    change = np.inf
    for it in range(1, max_iterations + 1):
        diag, upper, lower, b = s._assemble_momentum(None)
        A = s.pattern.matrix(diag, upper, lower)
        op = _operators(s, diag)
        aV = sp.diags(s.alpha * V)
        Z = sp.csr_matrix((n, n))
        # symmetry planes implicitly, in their component-coupled form Gamma_b n_c n_d U_d
        sym = s.is_sym
        gam = s._viscosity_faces()[1][sym] * s.alpha[s.own_b[sym]] * s.coef_b[sym]
        nrm = s.normal_b[sym]
        osym = s.own_b[sym]
        rows = []
        for c in range(3):
            blocks = [Z, Z, Z, aV @ op["G"][c]]
            for d in range(3):
                T = sp.csr_matrix((gam * nrm[:, c] * nrm[:, d], (osym, osym)), shape=(n, n))
                blocks[d] = (A + T) if c == d else T
            rows.append(blocks)
        cont_u = [op["Div"] @ op["Fu"][c] + op["Divb"] @ op["Fub"][c] for c in range(3)]
        cont_p = op["Div"] @ op["Fp"] + op["Divb"] @ op["Fpb"]
        rows.append(cont_u + [cont_p])
        K = sp.bmat(rows, format="csc")
        rhs = np.concatenate([b[:, c] - s.alpha * V * op["g0"][:, c] for c in range(3)]
                             + [-(op["Div"] @ op["f0"] + op["Divb"] @ op["f0b"])])
        x = spla.spsolve(K, rhs)
        U = x[:3 * n].reshape(3, n).T
        p = x[3 * n:]
        scale = max(np.abs(U).max(), 1e-300)
        change = float(np.abs(U - s.U).max() / scale)
        s.U, s.p = U, p
        flux = s.mass_flux.copy()
        flux[:ni] = sum(op["Fu"][c] @ U[:, c] for c in range(3)) + op["Fp"] @ p + op["f0"]
        fb = sum(op["Fub"][c] @ U[:, c] for c in range(3)) + op["Fpb"] @ p + op["f0b"]
        flux[ni:] = np.where(s.is_p | s.is_vel, fb, 0.0)
        s.mass_flux = flux
        if not np.all(np.isfinite(U)):
            raise FloatingPointError(f"coupled solve gave non-finite velocities at Picard iteration {it}")
        if change < tol:
            return it, change
    return max_iterations, change
