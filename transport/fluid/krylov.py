"""Preconditioned Krylov solvers whose vector work avoids threaded BLAS.

scipy's ``cg`` and ``bicgstab`` take their dot products from BLAS, which on a
machine whose cores are busy can spin threads and run ten times slower (measured
on the shared 2-core development machine, ``benchmarks/fluid_piso_step.py``).
These use ``einsum`` reductions instead; the algorithms are the textbook ones
(Saad 2003, *Iterative Methods for Sparse Linear Systems*, algs. 9.1 and 7.7).
"""

from __future__ import annotations

import numpy as np

__all__ = ["cg", "bicgstab"]


def _dot(a, b) -> float:
    return float(np.einsum("i,i->", a, b))


def cg(A, b, x0, precondition, *, rtol: float, atol: float = 0.0, maxiter: int = 1000):
    """Preconditioned conjugate gradients for SPD ``A``; stops at ``|r| <= max(rtol |b|, atol)``.

    Returns ``(x, iterations)``; raises FloatingPointError when ``maxiter`` is reached.
    """
    x = np.array(x0, dtype=np.float64)
    r = b - A @ x
    tol = max(rtol * np.sqrt(_dot(b, b)), atol)
    if np.sqrt(_dot(r, r)) <= tol:
        return x, 0
    z = precondition(r)
    p = z.copy()
    rz = _dot(r, z)
    for k in range(1, maxiter + 1):
        Ap = A @ p
        alpha = rz / _dot(p, Ap)
        x += alpha * p
        r -= alpha * Ap
        if np.sqrt(_dot(r, r)) <= tol:
            return x, k
        z = precondition(r)
        rz_new = _dot(r, z)
        p *= rz_new / rz
        p += z
        rz = rz_new
    raise FloatingPointError(f"CG did not reach {tol:.3g} in {maxiter} iterations (residual {np.sqrt(_dot(r, r)):.3g})")


def bicgstab(A, b, x0, inv_diag, *, rtol: float, maxiter: int = 500):
    """Jacobi-preconditioned BiCGSTAB; returns ``(x, iterations)``, iterations -1 on breakdown."""
    x = np.array(x0, dtype=np.float64)
    r = b - A @ x
    tol = rtol * np.sqrt(_dot(b, b))
    if np.sqrt(_dot(r, r)) <= tol:
        return x, 0
    rhat = r.copy()
    rho = alpha = omega = 1.0
    v = np.zeros_like(x)
    p = np.zeros_like(x)
    for k in range(1, maxiter + 1):
        rho_new = _dot(rhat, r)
        if rho_new == 0.0 or omega == 0.0:
            return x, -1
        p = r + (rho_new / rho) * (alpha / omega) * (p - omega * v)
        ph = inv_diag * p
        v = A @ ph
        alpha = rho_new / _dot(rhat, v)
        s = r - alpha * v
        if np.sqrt(_dot(s, s)) <= tol:
            return x + alpha * ph, k
        sh = inv_diag * s
        t = A @ sh
        tt = _dot(t, t)
        omega = _dot(t, s) / tt if tt > 0 else 0.0
        x += alpha * ph + omega * sh
        r = s - omega * t
        if np.sqrt(_dot(r, r)) <= tol:
            return x, k
        rho = rho_new
    return x, -1
