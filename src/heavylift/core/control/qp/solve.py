"""The QP controller's solver call (:mod:`heavylift.core.control.qp.controller`): one dense QP a tick.

The problem comes in the two-sided form the assembly fills in place,

    min_x ½·xᵀ·H·x + fᵀ·x   s.t.   lower[:n] ≤ x ≤ upper[:n],   lower[n:] ≤ A·x ≤ upper[n:]

(rows whose lower bound is −∞, here the ZMP rows, are one-sided). ``daqp`` takes exactly this
form, so it is called directly (qpsolvers' wrapper would rebuild these arrays every tick and
double the torque rows into G·x ≤ h), warm-started with the previous tick's active set through
its multipliers (``dual_start``): daqp starts with the constraints whose multiplier is nonzero
active (``daqp_dual_init_active``: |λ| > 1e-12), so after a solve with no active constraint
(every λ = 0, as in free motion) the warm start would set nothing and is skipped, which gives
the same solve without its extra work (a copy of ``sense``, the multipliers' conversion, the
start-up pass; tests/test_qp_controller.py compares the two). Every other name goes through ``qpsolvers.solve_qp`` with
G = [A; −A] (the rows with a finite lower bound), warm-started with the previous solution.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import NDArray

#: A lower bound at or below this is no bound (−∞) [-].
NO_BOUND = -1e30

# ndarray.any goes through a Python wrapper (numpy._core._methods); the ufunc reduction does not
_any = np.logical_or.reduce


class QpSolver:
    """Solve the two-sided QP with the back-end ``name`` (``daqp`` direct, else through qpsolvers).

    Args:
        name: qpsolvers back-end name (``daqp``, ``quadprog``, ``proxqp``, ...).
        n: number of variables (the first ``n`` bounds are simple bounds on x).
        rows: number of general constraint rows of A.
        equalities: the first ``equalities`` rows of A are equalities (their lower and upper bounds
            equal; daqp's sense 5, an equality it never drops: the floating-base QP's dynamics).
    """

    def __init__(self, name: str, n: int, rows: int, equalities: int = 0) -> None:
        import qpsolvers

        self.name = name
        self.n, self.rows = n, rows
        self.equalities = equalities
        self._x_prev: NDArray[np.float64] | None = None
        self._dual_prev: NDArray[np.float64] | None = None
        self._solve: Callable[..., Any]
        if name == "daqp":
            import daqp

            self._solve = daqp.solve
            self._sense = np.zeros(n + rows, dtype=np.intc)
        else:
            self._solve = qpsolvers.solve_qp

    def reset(self) -> None:
        """Forget the warm start (after a failed tick)."""
        self._x_prev = None
        self._dual_prev = None

    def solve(self, H: NDArray[np.float64], f: NDArray[np.float64], A: NDArray[np.float64],
              lower: NDArray[np.float64], upper: NDArray[np.float64]) -> NDArray[np.float64] | None:
        """The minimiser x, or None if the back-end found none (infeasible, failed)."""
        n = self.n
        if self.name == "daqp":
            self._sense.fill(0)  # daqp writes the active set into it
            if self.equalities:
                self._sense[n:n + self.equalities] = 5
            dual = self._dual_prev
            if dual is None:  # nothing active at the last solve (or none yet): a warm start adds nothing
                x, _, exitflag, info = self._solve(H, f, A, upper, lower, self._sense)
            else:
                x, _, exitflag, info = self._solve(H, f, A, upper, lower, self._sense, dual_start=dual)
            if exitflag <= 0:
                return None
            lam = info["lam"]
            self._dual_prev = lam if _any(lam) else None
            return x
        two = lower[n:] > NO_BOUND
        G = np.vstack([A, -A[two]])
        h = np.concatenate([upper[n:], -lower[n:][two]])
        x = self._solve(H, f, G, h, lb=lower[:n], ub=upper[:n], solver=self.name, initvals=self._x_prev)
        if x is None:
            return None
        self._x_prev = x
        return np.asarray(x)
