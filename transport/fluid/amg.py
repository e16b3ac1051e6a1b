"""The AMG preconditioner of the pressure equation, rebuilt on a fixed step schedule.

Classical (Ruge–Stüben) AMG from pyamg builds the hierarchy (coarsening, P, R, coarse
matrices); the V-cycle and the CG around it run compiled (``_linsolve``): one forward
Gauss–Seidel sweep before and one backward sweep after each coarse-grid correction, a
symmetric V-cycle and so a valid preconditioner for CG, and a dense inverse on the coarsest
level (at most ``max_coarse`` = 500 rows). Tried and dropped (docs/performance.md, session 5):
smoothed aggregation, whose cheaper cycle won on the 50k-cell hexahedral benchmark but needed
35–230 CG iterations per solve on the layered fracture mesh (thin prisms: strongly anisotropic);
and a hybrid Gauss–Seidel over row blocks (Jacobi between blocks, for threads), which on that
mesh (strongly coupled cells far apart in the cell order) made a 3-D fluid step 20× slower.
The hierarchy is built from the matrix of one step and reused for the next
``rebuild_every - 1`` steps (an older hierarchy only costs iterations, never
accuracy), or sooner when a solve with it needs more than 100 CG iterations (the
solver then rebuilds from the current matrix and solves again); the matrix it was
built from travels in checkpoints, so a resumed run rebuilds the very same
preconditioner.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from . import _linsolve as K

__all__ = ["ScheduledAMG"]


def _hierarchy(A):
    import pyamg

    return pyamg.ruge_stuben_solver(A, max_coarse=500)


def _flatten(ml):
    """The hierarchy as the flat arrays ``_linsolve.vcycle`` takes, then its work vectors: two tuples in
    its argument order."""
    levels = ml.levels
    lv_n = np.array([lv.A.shape[0] for lv in levels], dtype=np.uint64)

    def pack(mats):
        ptr, idx, val, po, no = [], [], [], [0], [0]
        for m in mats:
            m = sp.csr_matrix(m)
            ptr.append(m.indptr.astype(np.uint64))
            idx.append(m.indices.astype(np.uint32))
            val.append(m.data.astype(np.float64))
            po.append(po[-1] + len(m.indptr))
            no.append(no[-1] + m.nnz)
        cat = (lambda a, t: np.concatenate(a) if a else np.zeros(0, t))
        return (cat(ptr, np.uint64), cat(idx, np.uint32), cat(val, np.float64),
                np.array(po[:-1] or [0], dtype=np.uint64), np.array(no[:-1] or [0], dtype=np.uint64))

    A = pack([lv.A for lv in levels])
    P = pack([lv.P for lv in levels[:-1]])
    R = pack([lv.R for lv in levels[:-1]])
    coarse = np.ascontiguousarray(np.linalg.inv(levels[-1].A.toarray())).ravel()
    diag = np.concatenate([lv.A.diagonal() for lv in levels])
    dinv = np.divide(1.0, diag, out=np.zeros_like(diag), where=diag != 0.0)  # for the smoother
    vofs = np.concatenate([[0], np.cumsum(lv_n)[:-1]]).astype(np.uint64)
    work = tuple(np.zeros(int(lv_n.sum())) for _ in range(3))
    return (lv_n, *A, *P, *R, coarse, dinv, vofs), work


class ScheduledAMG:
    """A V-cycle preconditioner ``M(r)`` rebuilt when ``step - built_at >= rebuild_every``."""

    def __init__(self, rebuild_every: int):
        self.rebuild_every = int(rebuild_every)
        self.ml = None
        self.built_at = -1
        self.matrix = None

    def for_step(self, A: sp.csr_matrix, step: int, *, force: bool = False):
        """The preconditioner to use at ``step`` for matrix ``A`` (building it if the schedule says so, or ``force``)."""
        if force or self.ml is None or step - self.built_at >= self.rebuild_every:
            self.matrix = (A.data.copy(), A.indices.copy(), A.indptr.copy())
            self._set(_hierarchy(A))
            self.built_at = int(step)
        return self.vcycle

    def _set(self, ml) -> None:
        self.ml = ml
        self._levels, self._work = _flatten(ml)

    def vcycle(self, b: np.ndarray) -> np.ndarray:
        """``M b``: one V-cycle from a zero guess."""
        z = np.empty(len(b))
        K.vcycle(np.ascontiguousarray(b, dtype=np.float64), z, *self._levels, *self._work)
        return z

    def solve(self, A: sp.csr_matrix, b: np.ndarray, x0: np.ndarray, *, rtol: float, atol: float = 0.0,
              maxiter: int = 1000) -> tuple[np.ndarray, int]:
        """CG on ``A x = b`` preconditioned by the current hierarchy; ``(x, iterations)``.

        Stops at ``|r| <= max(rtol |b|, atol)``; raises FloatingPointError when ``maxiter`` is reached.
        """
        x = np.array(x0, dtype=np.float64)
        its = K.pcg(A.indptr.astype(np.uint64), A.indices.astype(np.uint32), A.data, np.ascontiguousarray(b, float), x,
                    float(rtol), float(atol), int(maxiter), *self._levels, *self._work)
        if its < 0:
            raise FloatingPointError(f"CG did not converge in {maxiter} iterations")
        return x, its

    def state(self) -> dict:
        out = {"amg_built_at": self.built_at}
        if self.ml is not None:
            out["amg_data"], out["amg_indices"], out["amg_indptr"] = (a.copy() for a in self.matrix)
        return out

    def restore(self, state: dict, n: int) -> None:
        self.built_at = int(state["amg_built_at"])
        self.ml, self.matrix = None, None
        if "amg_data" in state:
            A = sp.csr_matrix((np.asarray(state["amg_data"]), np.asarray(state["amg_indices"]),
                               np.asarray(state["amg_indptr"])), shape=(n, n))
            self.matrix = (A.data.copy(), A.indices.copy(), A.indptr.copy())
            self._set(_hierarchy(A))
