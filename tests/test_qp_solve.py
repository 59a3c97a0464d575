"""The QP controller's solver call (heavylift.core.control.qp.solve): daqp direct and qpsolvers agree."""

from __future__ import annotations

import numpy as np
import pytest

from heavylift.core.control.qp.solve import NO_BOUND, QpSolver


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


def test_no_active_constraint_skips_the_warm_start_and_solves_the_same_bits() -> None:
    """After a solve with every multiplier 0 the next solve goes without ``dual_start``: daqp's
    warm start would activate nothing (|λ| > 1e-12 only), so the minimiser is the same, bit for bit,
    as the warm-started call with λ = 0; with a constraint active the multipliers are kept."""
    import daqp

    rng = np.random.default_rng(3)
    H, f, A, lower, upper = _problem(rng)
    n = len(f)
    upper[:] = 1e3  # nothing binds: the unconstrained minimiser is inside
    lower[lower > NO_BOUND] = -1e3
    solver = QpSolver("daqp", n, len(A))
    first = solver.solve(H, f, A, lower, upper)
    assert first is not None and solver._dual_prev is None  # every λ = 0: no warm start kept
    f2 = f + rng.normal(scale=1.0, size=n)
    skipped = solver.solve(H, f2, A, lower, upper)
    sense = np.zeros(n + len(A), dtype=np.intc)
    warm, _, flag, _ = daqp.solve(H, f2, A, upper, lower, sense, dual_start=np.zeros(n + len(A)))
    assert flag > 0 and skipped is not None and np.array_equal(skipped, warm)
    assert np.allclose(skipped, np.linalg.solve(H, -f2), atol=1e-9)
    upper[0] = 0.9 * skipped[0] if skipped[0] > 0 else 0.0  # now the first bound binds
    lower[0] = min(lower[0], upper[0] - 1.0)
    bound = solver.solve(H, f2, A, lower, upper)
    assert bound is not None and bound[0] == pytest.approx(upper[0], abs=1e-9)
    assert solver._dual_prev is not None and solver._dual_prev[0] != 0.0  # kept for the next tick
