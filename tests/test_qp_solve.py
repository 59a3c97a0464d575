"""The QP controller's solver call (heavylift.core.qp_solve): daqp direct and qpsolvers agree."""

from __future__ import annotations

import numpy as np
import pytest

from heavylift.core.qp_solve import NO_BOUND, QpSolver


def _problem(rng: np.random.Generator, n: int = 8, rows: int = 6) -> tuple[np.ndarray, ...]:
    """A strictly convex QP whose unconstrained minimiser violates some bounds and rows."""
    L = rng.normal(size=(n, n))
    H = L @ L.T + n * np.eye(n)
    f = rng.normal(scale=20.0, size=n)
    A = rng.normal(size=(rows, n))
    lower = np.concatenate([np.full(n, -1.0), np.full(rows // 2, -0.5), np.full(rows - rows // 2, NO_BOUND)])
    upper = np.concatenate([np.full(n, 1.0), np.full(rows, 0.5)])
    return H, f, A, lower, upper


@pytest.mark.parametrize("name", ["quadprog", "proxqp"])
def test_daqp_direct_matches_qpsolvers_back_ends(name: str) -> None:
    rng = np.random.default_rng(7)
    for _ in range(5):
        H, f, A, lower, upper = _problem(rng)
        n = len(f)
        x_free = np.linalg.solve(H, -f)
        assert np.any(np.abs(x_free) > 1.0)  # the bounds matter
        x = QpSolver("daqp", n, len(A)).solve(H, f, A, lower, upper)
        y = QpSolver(name, n, len(A)).solve(H, f, A, lower, upper)
        assert x is not None and y is not None
        z = A @ x
        assert np.all(x >= lower[:n] - 1e-6) and np.all(x <= upper[:n] + 1e-6)
        assert np.all(z >= lower[n:] - 1e-6) and np.all(z <= upper[n:] + 1e-6)
        assert np.allclose(x, y, atol=1e-4), np.abs(x - y).max()


def test_warm_started_solves_give_the_same_answer_and_infeasible_is_none() -> None:
    rng = np.random.default_rng(11)
    H, f, A, lower, upper = _problem(rng)
    n = len(f)
    solver = QpSolver("daqp", n, len(A))
    cold = solver.solve(H, f, A, lower, upper)
    warm = solver.solve(H, f, A, lower, upper)  # now with the previous active set
    assert cold is not None and warm is not None and np.allclose(cold, warm, atol=1e-9)
    lower[n] = 1.0  # row 0 asks 1 <= a·x <= 0.5: empty
    assert solver.solve(H, f, A, lower, upper) is None
    assert QpSolver("quadprog", n, len(A)).solve(H, f, A, lower, upper) is None
