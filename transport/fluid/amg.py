"""The AMG preconditioner of the pressure equation, rebuilt on a fixed step schedule.

Classical (Ruge–Stüben) AMG from pyamg with one forward Gauss–Seidel sweep before
and one backward sweep after each coarse-grid correction: a symmetric V-cycle, so
a valid preconditioner for CG. On the 50k-cell benchmark it solved to 1e-10 in
58 ms against 104–123 ms for smoothed aggregation (benchmarks/fluid_piso_step.py).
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

__all__ = ["ScheduledAMG"]


def _hierarchy(A):
    import pyamg

    return pyamg.ruge_stuben_solver(A, max_coarse=500, coarse_solver="splu",
                                    presmoother=("gauss_seidel", {"sweep": "forward"}),
                                    postsmoother=("gauss_seidel", {"sweep": "backward"}))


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
            self.ml = _hierarchy(A)
            self.built_at = int(step)
        return self.vcycle

    def vcycle(self, b: np.ndarray, level: int = 0) -> np.ndarray:
        """One V-cycle from a zero guess (pyamg's cycle without its residual norms, which call threaded BLAS)."""
        levels = self.ml.levels
        if level == len(levels) - 1:
            return self.ml.coarse_solver(levels[level].A, b)
        lv = levels[level]
        x = np.zeros_like(b)
        lv.presmoother(lv.A, x, b)
        x += lv.P @ self.vcycle(lv.R @ (b - lv.A @ x), level + 1)
        lv.postsmoother(lv.A, x, b)
        return x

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
            self.ml = _hierarchy(A)
