"""The QP controller's solver call (:mod:`heavylift.core.qp_controller`): one dense QP a tick.

The problem comes in the two-sided form the assembly fills in place,

    min_x ½·xᵀ·H·x + fᵀ·x   s.t.   lower[:n] ≤ x ≤ upper[:n],   lower[n:] ≤ A·x ≤ upper[n:]

(rows whose lower bound is −∞, here the ZMP rows, are one-sided). ``daqp`` takes exactly this
form, so it is called directly (qpsolvers' wrapper would rebuild these arrays every tick and
double the torque rows into G·x ≤ h), warm-started with the previous tick's active set through
its multipliers (``dual_start``). Every other name goes through ``qpsolvers.solve_qp`` with
G = [A; −A] (the rows with a finite lower bound), warm-started with the previous solution.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import NDArray

#: A lower bound at or below this is no bound (−∞) [-].
NO_BOUND = -1e30


class QpSolver:
    """Solve the two-sided QP with the back-end ``name`` (``daqp`` direct, else through qpsolvers).

    Args:
        name: qpsolvers back-end name (``daqp``, ``quadprog``, ``proxqp``, ...).
        n: number of variables (the first ``n`` bounds are simple bounds on x).
        rows: number of general constraint rows of A.
    """

    def __init__(self, name: str, n: int, rows: int) -> None:
        import qpsolvers

        self.name = name
        self.n, self.rows = n, rows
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
            self._sense[:] = 0  # daqp writes the active set into it
            x, _, exitflag, info = self._solve(H, f, A, upper, lower, self._sense, dual_start=self._dual_prev)
            if exitflag <= 0:
                return None
            self._dual_prev = info["lam"]
            return np.asarray(x)
        two = lower[n:] > NO_BOUND
        G = np.vstack([A, -A[two]])
        h = np.concatenate([upper[n:], -lower[n:][two]])
        x = self._solve(H, f, G, h, lb=lower[:n], ub=upper[:n], solver=self.name, initvals=self._x_prev)
        if x is None:
            return None
        self._x_prev = x
        return np.asarray(x)
