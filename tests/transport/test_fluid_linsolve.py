"""The compiled linear solvers of the fluid: AMG-preconditioned CG and Jacobi BiCGSTAB (``fluid._linsolve``)."""

import numba
import numpy as np
import pytest
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from transport.fluid import _linsolve as K
from transport.fluid.amg import ScheduledAMG


def _laplacian(n):
    """7-point Laplacian on an n^3 grid with Dirichlet walls (SPD), CSR."""
    d = sp.diags([-1.0, 2.0, -1.0], [-1, 0, 1], shape=(n, n))
    eye = sp.identity(n)
    return (sp.kron(sp.kron(d, eye), eye) + sp.kron(sp.kron(eye, d), eye) + sp.kron(sp.kron(eye, eye), d)).tocsr()


def _convection_diffusion(n, peclet=2.0):
    """Upwind convection-diffusion on an n^3 grid: non-symmetric, diagonally dominant."""
    A = _laplacian(n).tolil()
    N = n ** 3
    for i in range(N):
        if i % n:  # flow in +x: upwind neighbour i - 1
            A[i, i - 1] -= peclet
            A[i, i] += peclet
    return A.tocsr()


@pytest.fixture(scope="module")
def poisson():
    A = _laplacian(24)  # 13 824 unknowns: three AMG levels
    b = A @ np.random.default_rng(1).standard_normal(A.shape[0])
    amg = ScheduledAMG(10)
    amg.for_step(A, 0)
    return A, b, amg


def test_pcg_solves_poisson_to_tolerance(poisson):
    A, b, amg = poisson
    x, its = amg.solve(A, b, np.zeros_like(b), rtol=1e-10)
    exact = spla.spsolve(A.tocsc(), b)
    assert np.linalg.norm(A @ x - b) <= 1e-10 * np.linalg.norm(b)
    assert np.linalg.norm(x - exact) <= 1e-8 * np.linalg.norm(exact)
    assert len(amg.ml.levels) >= 2 and its < 30  # a V-cycle worth its name: mesh-independent-ish iterations


def test_vcycle_is_symmetric(poisson):
    """CG needs a symmetric preconditioner: u . M v = v . M u (forward sweep before, backward after)."""
    A, _, amg = poisson
    rng = np.random.default_rng(2)
    u, v = rng.standard_normal((2, A.shape[0]))
    a, b = u @ amg.vcycle(v), v @ amg.vcycle(u)
    assert abs(a - b) <= 1e-12 * max(abs(a), 1.0) * np.sqrt(A.shape[0])
    assert u @ amg.vcycle(u) > 0  # and positive definite on a sample


def test_pcg_reports_no_convergence(poisson):
    A, b, amg = poisson
    with pytest.raises(FloatingPointError, match="did not converge in 2"):
        amg.solve(A, b, np.zeros_like(b), rtol=1e-14, maxiter=2)


def test_bicgstab_solves_nonsymmetric():
    A = _convection_diffusion(16)
    b = np.random.default_rng(3).standard_normal(A.shape[0])
    x = np.zeros_like(b)
    its = K.bicgstab(A.indptr.astype(np.uint64), A.indices.astype(np.uint32), A.data, b, x, 1.0 / A.diagonal(),
                     1e-10, 500)
    assert 0 < its < 500
    assert np.linalg.norm(A @ x - b) <= 1e-10 * np.linalg.norm(b) * 1.001


def test_same_bits_at_one_and_two_threads(poisson):
    """Blocked dot products and rows summed on one thread each: the thread count cannot change a bit."""
    A, b, amg = poisson
    B = _convection_diffusion(16)
    c = np.random.default_rng(4).standard_normal(B.shape[0])
    out = []
    before = numba.get_num_threads()
    try:
        for threads in (1, min(2, numba.config.NUMBA_NUM_THREADS)):
            numba.set_num_threads(threads)
            x, its = amg.solve(A, b, np.zeros_like(b), rtol=1e-10)
            y = np.zeros_like(c)
            K.bicgstab(B.indptr.astype(np.uint64), B.indices.astype(np.uint32), B.data, c, y, 1.0 / B.diagonal(),
                       1e-10, 500)
            out.append((x, its, y))
    finally:
        numba.set_num_threads(before)
    assert np.array_equal(out[0][0], out[1][0]) and out[0][1] == out[1][1]
    assert np.array_equal(out[0][2], out[1][2])


def test_hierarchy_is_reproducible_and_leaves_random_state(poisson):
    """Rebuilt hierarchies match bit for bit (a resumed run rebuilds the same preconditioner), and building
    one leaves the caller's np.random state alone (smoothed aggregation, tried, drew from it)."""
    A, _, amg = poisson
    np.random.seed(123)
    state = np.random.get_state()[1].copy()
    other = ScheduledAMG(10)
    other.for_step(A, 0)
    assert np.array_equal(np.random.get_state()[1], state)
    for a, b in zip(amg._levels, other._levels):
        assert a.dtype == b.dtype and np.array_equal(a, b)


def test_dot_same_bits_at_any_thread_count():
    """A threaded reduction would add the block sums in a thread-dependent order; ours adds them in block order."""
    a = np.random.default_rng(5).standard_normal(200_000) * np.logspace(-8, 8, 200_000)
    before = numba.get_num_threads()
    try:
        sums = []
        for threads in (1, min(2, numba.config.NUMBA_NUM_THREADS)):
            numba.set_num_threads(threads)
            sums.append(K.dot(a, a[::-1].copy()))
    finally:
        numba.set_num_threads(before)
    assert sums[0] == sums[1]
